"""``python -m reactdsl``: the same command line as the ``reactdsl`` console script."""

from reactdsl.cli import main

main()

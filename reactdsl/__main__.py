"""``python -m reactdsl``: the same command line as the ``reactdsl`` console script."""

from reactdsl.cli import main

if __name__ == "__main__":  # importing the module (a package walk) must not run the CLI
    main()

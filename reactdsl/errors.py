"""The one base class of every error reactdsl reports to a user.

Every exception that means "this input cannot be used" (a task file, a policy file, a start
file, a build that fails) derives from ``ReactdslError``; the command line catches this base
class and prints the message on one line with exit code 2, never a traceback. Anything else
that escapes is a bug in reactdsl.
"""

from __future__ import annotations


class ReactdslError(Exception):
    """Bad input or a failed build: the message is for the user and says what to do."""

"""The one exception type of the code generator."""

from __future__ import annotations

from ..errors import ReactdslError


class CodegenError(ReactdslError):
    """Generating, compiling or loading a C library failed.

    The message is meant for a user and says what was run and why it failed (for a compile
    error: the command line and the tail of the compiler's stderr); the CLI prints it as is,
    without a traceback.
    """

"""C code generation: CasADi functions → one C file → gcc → a cached, checked shared
library whose functions are called through ``ctypes`` with preallocated buffers.

Entry point: :func:`build_library`; see :class:`Library` and :class:`CompiledFunction`.
"""

from .build import Functions, build_library, default_cache_root
from .c_compiler import DEFAULT_FLAGS, Compiler
from .cache_key import cache_key, canonical
from .compiled_function import CompiledFunction
from .errors import CodegenError
from .library import Library, StaleLibrary
from .manifest import MANIFEST_NAME, Manifest
from .names import sanitize_file_stem, sanitize_identifier, unique_c_names
from .source import generate_c
from .sparsity import Sparsity

__all__ = [
    "DEFAULT_FLAGS", "MANIFEST_NAME", "CodegenError", "CompiledFunction", "Compiler",
    "Functions", "Library", "Manifest", "Sparsity", "StaleLibrary", "build_library",
    "cache_key", "canonical", "default_cache_root", "generate_c", "sanitize_file_stem",
    "sanitize_identifier", "unique_c_names",
]

"""Turning names from task files into safe C identifiers and file names.

Task files name modes, constraints and robots freely (spaces, dashes, unicode, leading
digits, ``int``...). Before such a name reaches generated C it is mapped to an identifier
that

* matches ``[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*_?`` (what CasADi accepts as a function
  name: a letter first, no leading or doubled underscores),
* is no C keyword, no C library name used by the generated code (``sin``, ``main``, ...)
  and does not start with ``casadi`` (CasADi's own macros and symbols),
* is at most :data:`MAX_IDENTIFIER` characters long (longer names are cut and get a short
  hash of the original, so that two long names stay distinct),
* is distinct from every other chosen name *and* from every symbol CasADi derives from
  another name (``NAME_work``, ``NAME_n_in``, ...), so two functions never collide in one
  library.
"""

from __future__ import annotations

import hashlib
import re
import unicodedata
from collections.abc import Iterable

MAX_IDENTIFIER = 48
"""Longest identifier produced (CasADi appends up to 16 characters for derived symbols)."""

MAX_FILE_STEM = 64
"""Longest file stem produced by :func:`sanitize_file_stem`."""

DERIVED_SUFFIXES = (
    "", "_alloc_mem", "_init_mem", "_free_mem", "_checkout", "_release", "_incref",
    "_decref", "_n_in", "_n_out", "_default_in", "_name_in", "_name_out", "_sparsity_in",
    "_sparsity_out", "_diff_in", "_diff_out", "_work", "_work_bytes", "_jac_sparsity",
    "_n_instructions", "_instruction_id", "_instruction_input", "_instruction_constant",
    "_instruction_output", "_nz_in", "_nz_out", "_numel_in", "_numel_out",
)
"""Suffixes of the symbols CasADi's generated C exports per function ``NAME``."""

C_KEYWORDS = frozenset("""
auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef
union unsigned void volatile while _Alignas _Alignof _Atomic _Bool _Complex _Generic
_Imaginary _Noreturn _Static_assert _Thread_local alignas alignof bool constexpr false
nullptr static_assert thread_local true typeof typeof_unqual asm fortran
""".split())

C_LIBRARY_NAMES = frozenset("""
main abs labs llabs div exit abort atexit malloc calloc realloc free memcpy memmove memset
memcmp strlen strcpy strcmp printf fprintf sprintf snprintf puts errno assert NULL
acos acosh asin asinh atan atan2 atanh cbrt ceil copysign cos cosh erf erfc exp exp2 expm1
fabs fdim floor fma fmax fmin fmod frexp hypot ilogb ldexp lgamma llrint llround log log10
log1p log2 logb lrint lround modf nan nearbyint nextafter pow remainder remquo rint round
scalbln scalbn sin sinh sqrt tan tanh tgamma trunc isnan isinf isfinite signbit fpclassify
INFINITY NAN HUGE_VAL
""".split())

RESERVED_PREFIXES = ("casadi", "rdcg_")
"""Lower-cased prefixes user names may not start with: CasADi's symbols and macros, and
the internal prefix of the generated module (see :data:`reactdsl.codegen.source.MODULE`)."""

_NOT_ALNUM = re.compile(r"[^A-Za-z0-9]+")


def _ascii_words(name: str) -> str:
    """``name`` folded to ASCII letters/digits separated by single underscores."""
    folded = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    return _NOT_ALNUM.sub("_", folded).strip("_")


def _short_hash(name: str) -> str:
    return hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]


def _is_reserved(ident: str) -> bool:
    low = ident.lower()
    return (ident in C_KEYWORDS or ident in C_LIBRARY_NAMES
            or any(low.startswith(p) for p in RESERVED_PREFIXES))


def sanitize_identifier(name: str, prefix: str = "f") -> str:
    """One name as a valid C identifier (not yet made unique; see :func:`unique_c_names`).

    Non-ASCII letters are folded (``ü`` → ``u``), every other run of characters outside
    ``[A-Za-z0-9]`` becomes one ``_``; a name that is empty, starts with a digit or is
    reserved gets ``prefix + "_"`` in front; a name longer than :data:`MAX_IDENTIFIER` is
    cut and ends in ``_`` plus 8 hex digits of the original's sha256.
    """
    ident = _ascii_words(name)
    if not ident or not ident[0].isalpha() or _is_reserved(ident):
        ident = f"{prefix}_{ident}" if ident else prefix
    if len(ident) > MAX_IDENTIFIER:
        ident = ident[: MAX_IDENTIFIER - 9].rstrip("_") + "_" + _short_hash(name)
    return ident


def unique_c_names(names: Iterable[str], prefix: str = "f") -> dict[str, str]:
    """Map each original name to a distinct C identifier, in order.

    Duplicates after sanitising (``"a-b"`` and ``"a b"``) get ``_2``, ``_3``...; a name is
    also skipped if it or one of its CasADi-derived symbols (:data:`DERIVED_SUFFIXES`)
    equals a symbol of an earlier name (``f`` and ``f_work``). Repeated originals are an
    error (the mapping would be ambiguous).
    """
    used: set[str] = set()
    out: dict[str, str] = {}
    for name in names:
        if name in out:
            raise ValueError(f"duplicate function name {name!r}")
        base = sanitize_identifier(name, prefix)
        cand, k = base, 1
        while _clashes(cand, used):
            k += 1
            tail = f"_{k}"
            cand = base[: MAX_IDENTIFIER - len(tail)].rstrip("_") + tail
        used.update(cand + s for s in DERIVED_SUFFIXES)
        out[name] = cand
    return out


def _clashes(cand: str, used: set[str]) -> bool:
    return any(cand + s in used for s in DERIVED_SUFFIXES)


def sanitize_file_stem(name: str, prefix: str = "lib") -> str:
    """A file-name stem for ``name``: ``[A-Za-z0-9_-]`` only, no leading dot or dash,
    at most :data:`MAX_FILE_STEM` characters (cut names end in a short hash)."""
    folded = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    stem = re.sub(r"[^A-Za-z0-9_-]+", "_", folded).strip("_-")
    if not stem or not stem[0].isalnum():
        stem = f"{prefix}_{stem}" if stem else prefix
    if len(stem) > MAX_FILE_STEM:
        stem = stem[: MAX_FILE_STEM - 9].rstrip("_-") + "_" + _short_hash(name)
    return stem


def task_folder_name(name: str) -> str:
    """The build folder's name for task ``name``: :func:`sanitize_file_stem`, plus ``-`` and
    8 hex digits of the name's sha256 whenever sanitising changed it, so that distinct tasks
    never share a folder (``lever`` → ``lever``; ``lever_``, ``lever-``, ``lever ü`` → three
    other folders). A name that already ends like that (``x-0123abcd``) gets one too, so it
    cannot meet a sanitised one."""
    stem = sanitize_file_stem(name, prefix="task")
    plain = stem == name and not _HASHED.search(name)
    return stem if plain else f"{stem}-{_short_hash(name)}"


_HASHED = re.compile(r"-[0-9a-f]{8}$")

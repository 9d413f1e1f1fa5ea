"""Build (or fetch from the cache) one shared library for a set of CasADi functions.

Steps, each skipped on a cache hit:

1. key: :func:`.cache_key.cache_key` from the caller's key parts (no C generated), or
   from the generated C source when no key parts are given;
2. look up ``<cache_root>/<key>/`` (or the explicit ``out_dir``) and :meth:`Library.open`
   it; a valid entry is returned as is (``from_cache=True``, no CasADi, no compiler);
3. otherwise generate C (:mod:`.source`), compile it (:mod:`.compiler`) in a fresh
   temporary folder next to the destination, write the manifest last, and publish:

   * cache entries: ``os.rename`` of the whole temporary folder to ``<key>/``; if another
     builder got there first its (valid) entry is used and ours discarded; an invalid one
     is moved aside and replaced;
   * an explicit ``out_dir``: each file is moved in with ``os.replace`` (the library file
     name carries the key, so a process that has the old library loaded keeps working,
     and the manifest, written last, switches readers over).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import casadi as ca

from ..files import atomic_write_text
from .c_compiler import Compiler
from .cache_key import KeyParts, cache_key, environment, file_sha256
from .compiled_function import CompiledFunction
from .errors import CodegenError
from .library import Library, StaleLibrary, _dlclose
from .lock import build_lock, clean_stale
from .manifest import FunctionEntry, Manifest
from .names import sanitize_file_stem, unique_c_names
from .source import generate_c

Functions = Sequence[ca.Function] | Mapping[str, ca.Function]
"""Functions to compile: a sequence (named by ``Function.name()``) or original name →
function (names from task files, sanitised for C)."""

Progress = Callable[[str], None]


def default_cache_root() -> Path:
    """``$REACTDSL_CACHE``, else ``$XDG_CACHE_HOME/reactdsl``, else ``~/.cache/reactdsl``."""
    env = os.environ.get("REACTDSL_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "reactdsl"


def build_library(
    functions: Functions | Callable[[], Functions],
    *,
    name: str = "reactdsl",
    key_parts: KeyParts | None = None,
    out_dir: str | Path | None = None,
    cache_root: str | Path | None = None,
    compiler: Compiler | str | None = None,
    flags: Sequence[str] | None = None,
    progress: Progress | None = None,
) -> Library:
    """Compile ``functions`` into one shared library and load it, using the cache.

    ``functions`` may be a zero-argument callable returning them: with ``key_parts`` it is
    only called on a cache miss, so a hit costs neither building the CasADi expressions
    nor generating C. ``name`` names the library (sanitised for the file name).
    ``compiler`` is a :class:`Compiler` or a command string (default ``$CC`` or ``gcc``);
    ``flags`` replaces its optimisation flags (default ``-O1``). ``progress`` is called
    with a short message before each slow step. Raises :class:`CodegenError`.
    """
    say = progress or (lambda _msg: None)
    timings: dict[str, float] = {}
    if not isinstance(compiler, Compiler):
        compiler = Compiler(compiler) if flags is None else Compiler(compiler, tuple(flags))
    elif flags is not None:
        compiler = Compiler(compiler.command, tuple(flags), compiler.timeout_s)

    t0 = time.perf_counter()
    source: str | None = None
    named: list[tuple[str, str, ca.Function]] | None = None
    if key_parts is None:
        named = _named(functions)
        say("generating C")
        source = generate_c([(c, f) for _, c, f in named])
        timings["codegen"] = time.perf_counter() - t0
    key = cache_key(compiler, key_parts=key_parts, source=source, extra={"library": name})
    timings["key"] = time.perf_counter() - t0 - timings.get("codegen", 0.0)

    dest = Path(out_dir) if out_dir is not None else (
        Path(cache_root) if cache_root is not None else default_cache_root()) / key
    if out_dir is not None:
        check_build_folder(dest, name)
    lock = dest / ".lock" if out_dir is not None else dest.parent / f".lock-{key[:24]}"
    with build_lock(lock, say):
        clean_stale(dest if out_dir is not None else dest.parent)
        return _open_or_build(functions, name, key, key_parts, dest, out_dir is not None,
                              compiler, named, source, timings, say)


def _own_entry(entry: str, stem: str) -> bool:
    """Whether ``entry`` is a name a build of library ``stem`` writes into its folder: the
    lock, temporary and moved-aside folders, the manifest (and its temporary file), the C
    source, the library (its name carries the key) and the compiler's ``graph.json``."""
    return (entry in (".lock", "manifest.json", "graph.json", f"{stem}.c")
            or entry.startswith((".tmp-", ".trash-", ".manifest.json."))
            or (entry.startswith(f"{stem}-") and entry.endswith(".so")))


def check_build_folder(folder: Path, name: str) -> None:
    """Refuse (:class:`CodegenError`) an explicit output folder that is not a build folder.

    A build folder is one that does not exist yet, is empty, holds a reactdsl manifest (a
    finished build: what else is there, runs and reports written beside it, stays), or holds
    only names a build of this library writes (a build killed before its manifest). Anything
    else (``-o .`` in a project, a folder of one's own files) would be filled with build
    files and have its ``graph.json``/``manifest.json`` overwritten, so it is refused."""
    try:
        entries = sorted(e.name for e in folder.iterdir())
    except FileNotFoundError:
        return
    except NotADirectoryError:
        raise CodegenError(f"output folder '{folder}' is a file; name a folder (it is "
                           f"created if missing)") from None
    except OSError:
        return  # unreadable: creating or writing in it reports the reason
    if not entries:
        return
    if "manifest.json" in entries:
        try:
            Manifest.read(folder)
            return
        except (OSError, ValueError, KeyError, TypeError):
            pass  # a manifest.json that is not reactdsl's: someone else's folder
    stem = sanitize_file_stem(name)
    foreign = [e for e in entries if not _own_entry(e, stem) or e == "manifest.json"]
    if not foreign:
        return
    shown = ", ".join(repr(e) for e in foreign[:3]) + (", ..." if len(foreign) > 3 else "")
    raise CodegenError(
        f"output folder '{folder}' is not a reactdsl build folder: it holds {len(foreign)} "
        f"other file(s) ({shown}) that the build would sit among or overwrite; name a new or "
        f"empty folder, for example '{folder / stem}'")


def _open_or_build(functions: Functions | Callable[[], Functions], name: str, key: str,
                   key_parts: KeyParts | None, dest: Path, explicit: bool, compiler: Compiler,
                   named: list[tuple[str, str, ca.Function]] | None, source: str | None,
                   timings: dict[str, float], say: Progress) -> Library:
    """The library at ``dest`` if it is valid, else built and published there (locked)."""
    t1 = time.perf_counter()
    try:
        lib = Library.open(dest, key)
        lib.from_cache = True
        timings["load"] = time.perf_counter() - t1
        lib.timings_s = timings
        return lib
    except StaleLibrary as exc:
        if dest.exists():
            say(f"rebuilding: {exc}")

    if named is None:
        named = _named(functions)
    if source is None:
        say("generating C")
        t2 = time.perf_counter()
        source = generate_c([(c, f) for _, c, f in named])
        timings["codegen"] = time.perf_counter() - t2

    dest.parent.mkdir(parents=True, exist_ok=True)
    stem = sanitize_file_stem(name)
    # the pid in the name lets a later build tell a killed build's folder (clean_stale)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{key[:12]}-p{os.getpid()}-", dir=dest.parent
                                if not explicit else _mkdir(dest)))
    os.chmod(tmp, 0o755)
    try:
        manifest = _compile_into(tmp, stem, key, key_parts is None, name, source, named,
                                 compiler, say, timings)
        lib = _publish(tmp, dest, manifest, key, in_cache=not explicit)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    lib.timings_s = timings
    return lib


def _mkdir(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    return path


def _named(functions: Functions | Callable[[], Functions]) -> list[tuple[str, str, ca.Function]]:
    """``(original name, C name, function)`` triples, in the given order."""
    if callable(functions) and not isinstance(functions, ca.Function):
        functions = functions()
    if isinstance(functions, Mapping):
        pairs = list(functions.items())
    else:
        pairs = [(f.name(), f) for f in functions]
    for original, f in pairs:
        if not isinstance(f, ca.Function):
            raise CodegenError(f"{original!r} is a {type(f).__name__}, not a casadi.Function")
    c_names = unique_c_names([n for n, _ in pairs])
    return [(n, c_names[n], f) for n, f in pairs]


def _compile_into(folder: Path, stem: str, key: str, source_keyed: bool, name: str,
                  source: str, named: list[tuple[str, str, ca.Function]], compiler: Compiler,
                  say: Progress, timings: dict[str, float]) -> Manifest:
    """Write the source, compile, load once to record signatures, write the manifest."""
    c_file = folder / f"{stem}.c"
    so_file = folder / f"{stem}-{key[:16]}.so"
    c_file.write_text(source, encoding="utf-8")
    say(f"compiling {c_file.name}")
    timings["compile"] = compiler.compile(c_file, so_file)
    handle = ctypes_load(so_file)
    try:
        entries = []
        for original, c_name, _ in named:
            f = CompiledFunction(handle, c_name, original)
            sig = f.signature()
            f.close()
            entries.append(FunctionEntry(original, c_name, sig["inputs"], sig["outputs"]))
    finally:
        _dlclose(handle)
    manifest = Manifest(
        key=key, key_mode="source" if source_keyed else "parts", name=name,
        library=so_file.name, library_sha256=file_sha256(so_file),
        source=c_file.name, source_sha256=hashlib.sha256(source.encode()).hexdigest(),
        functions=entries, environment=environment(compiler),
        compile_command=compiler.compile_command(c_file.relative_to(folder),
                                                 so_file.relative_to(folder)),
        timings_s=dict(timings),
    )
    with open(so_file, "rb") as fh:
        os.fsync(fh.fileno())
    manifest.write(folder)
    return manifest


def ctypes_load(path: Path) -> ctypes.CDLL:
    """``ctypes.CDLL`` of ``path``, as :class:`CodegenError` on failure."""
    try:
        return ctypes.CDLL(str(path.resolve()))
    except OSError as exc:
        raise CodegenError(f"cannot load the compiled library {path}: {exc}") from exc


def _publish(tmp: Path, dest: Path, manifest: Manifest, key: str, in_cache: bool) -> Library:
    """Move the finished build in ``tmp`` to ``dest`` atomically and open it there."""
    if in_cache:
        for _attempt in range(3):
            try:
                os.rename(tmp, dest)
                break
            except OSError:
                if not dest.exists():
                    raise
            try:  # someone else published first: use theirs if it is valid
                lib = Library.open(dest, key)
                lib.from_cache = False
                return lib
            except StaleLibrary:
                trash = dest.with_name(f".trash-{key[:12]}-p{os.getpid()}-{os.urandom(4).hex()}")
                try:
                    os.rename(dest, trash)
                except OSError:
                    continue
                shutil.rmtree(trash, ignore_errors=True)
        else:
            raise CodegenError(f"could not publish the build to {dest}")
    else:
        old: Manifest | None
        try:
            old = Manifest.read(dest)
        except (OSError, ValueError, KeyError, TypeError):
            old = None
        for fname in (manifest.library, manifest.source):
            os.replace(tmp / fname, dest / fname)
        atomic_write_text(dest / "manifest.json", manifest.to_json())
        if old is not None and old.library != manifest.library:
            (dest / old.library).unlink(missing_ok=True)
    try:
        return Library.open(dest, key)
    except StaleLibrary as exc:
        raise CodegenError(f"the library just built does not load: {exc}") from exc

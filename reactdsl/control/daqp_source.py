"""DAQP's C sources for the native core (``native_core``), fetched at install time.

The ``daqp`` wheel holds only its Python extension; the core compiles DAQP's plain C
sources (the same version as the installed package, ``DAQP_VERSION``) with the flags of
DAQP's own setup (``DAQP_FLAGS``). ``python -m reactdsl.control.daqp_source`` downloads the
package's source distribution with pip (from the configured index, by package name) and
unpacks its ``csrc/`` into ``<cache root>/native/daqp-<version>/``; ``make install`` runs it.
Nothing is fetched at run time: without the sources the core is unavailable and the Python
controller runs.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from ..codegen import default_cache_root
from .qp.daqp_backend import DAQP_VERSION

DAQP_FILES = ("api.c", "auxiliary.c", "avi.c", "bnb.c", "daqp.c", "daqp_prox.c",
              "eq_elim.c", "factorization.c", "hierarchical.c", "presolve.c", "utils.c")
DAQP_FLAGS = ("-O3", "-DPROFILING", "-fassociative-math", "-fno-signed-zeros",
              "-fno-trapping-math")
"""The flags of DAQP's setup.py for its extension."""


def folder() -> Path:
    return default_cache_root() / "native" / f"daqp-{DAQP_VERSION}"


def daqp_sources() -> Path | None:
    """The ``csrc`` folder (``include/``, ``src/``), or None when not fetched."""
    root = folder() / "csrc"
    if all((root / "src" / f).is_file() for f in DAQP_FILES) and (root / "include").is_dir():
        return root
    return None


def fetch(quiet: bool = True) -> Path:
    """Download and unpack DAQP's sources (idempotent); returns the ``csrc`` folder."""
    have = daqp_sources()
    if have is not None:
        return have
    dest = folder()
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=dest.parent, prefix=".daqp-") as tmp:
        cmd = [sys.executable, "-m", "pip", "download", "--no-deps", "--no-binary", "daqp",
               f"daqp=={DAQP_VERSION}", "-d", tmp]
        proc = subprocess.run(cmd, capture_output=quiet, text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"pip download of daqp=={DAQP_VERSION} failed:\n"
                               f"{(proc.stderr or '')[-2000:]}")
        archive = next(Path(tmp).glob("daqp-*.tar.gz"))
        unpacked = Path(tmp) / "unpacked"
        with tarfile.open(archive) as tar:
            members = [m for m in tar.getmembers()
                       if "/csrc/" in m.name and (m.isfile() or m.isdir())]
            tar.extractall(unpacked, members=members, filter="data")
        src = next(unpacked.glob("daqp-*/csrc"))
        stage = Path(tmp) / "stage"
        stage.mkdir()
        shutil.move(str(src), stage / "csrc")
        try:
            os.replace(stage, dest)            # atomic; a concurrent fetch's copy is as good
        except OSError:
            if daqp_sources() is None:
                raise
    found = daqp_sources()
    if found is None:
        raise RuntimeError(f"daqp=={DAQP_VERSION}'s source distribution has no C sources")
    return found


def main() -> None:
    print(fetch())


if __name__ == "__main__":
    main()

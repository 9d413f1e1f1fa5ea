"""The on-disk data set: shard files, ``metadata.json``, resuming, loading.

A data set folder holds

- ``shard-KKKKK.npz``: the transitions of episodes ``[K·E, min((K+1)·E, episodes))`` (E =
  ``episodes_per_shard``) in episode order, as a pickle-free ``.npz`` (a zip of ``.npy``
  arrays: ``np.load(path, allow_pickle=False)`` reads it). Arrays: ``observations``,
  ``actions``, ``rewards``, ``next_observations``, ``dones``, ``episodes`` (one row per
  transition, see ``EpisodeArrays``) and ``episode_range`` ([first, stop)). The zip entries
  carry a fixed time stamp, so the same data gives the same bytes;
- ``metadata.json``: format version, task name and hash, the env's timing, the generation
  config, the action set, counts, the finished shards (file, episodes, transitions, terminal
  transitions, size, SHA-256) and the wall time of each run;
- ``.lock``: held (``flock``) while a run writes, so that two runs cannot mix.

Every file is written atomically (temporary file, fsync, ``os.replace``): a shard either
exists whole or not at all, and ``metadata.json`` is rewritten after each shard. A run that
is interrupted loses at most the shards in flight; the next run with the same identity (task
hash, env timing, config, actions) keeps every finished shard and makes only the missing ones.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .config import GenerationConfig
from .episodes import EpisodeArrays

if TYPE_CHECKING:
    from ..common.dataset import Transitions

# ``..common`` is imported where it is used: its package pulls in torch, which the data
# workers (importing this package) have no use for (~1.3 s of start-up each).

FORMAT = "reactdsl-offline-data"
FORMAT_VERSION = 1
METADATA = "metadata.json"
LOCK = ".lock"
IDENTITY_KEYS = ("format_version", "controller", "task", "env", "config", "actions")
"""Metadata entries that must match for a run to continue an existing data set."""

_SHARD_RE = re.compile(r"^shard-(\d{5,})\.npz$")
# temporary files of atomic_write (".<name>.<random><suffix>") left by a killed run
_TEMP_RE = re.compile(r"^\.(shard-\d{5,}\.npz|metadata\.json)\..+$")
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def shard_name(shard: int) -> str:
    return f"shard-{shard:05d}.npz"


# ---- shard files ---------------------------------------------------------------------------
def encode_shard(data: EpisodeArrays, episodes: range) -> bytes:
    """The ``.npz`` bytes of a shard: uncompressed ``.npy`` entries, fixed time stamps."""
    arrays = {**data.arrays(),
              "episode_range": np.array([episodes.start, episodes.stop], dtype=np.int64)}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for key, arr in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_TIME)
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


def _write_bytes(path: Path, blob: bytes) -> None:
    from ...files import atomic_write_bytes

    atomic_write_bytes(path, blob)  # 0644 like any new file: a data set is read by others too


def write_shard(path: str | Path, data: EpisodeArrays, episodes: range) -> dict[str, Any]:
    """Write a shard atomically; return its metadata entry."""
    if len(data) and not np.all((data.episodes >= episodes.start)
                                & (data.episodes < episodes.stop)):
        raise ValueError(f"transitions outside episodes {episodes.start}..{episodes.stop - 1}")
    path = Path(path)
    blob = encode_shard(data, episodes)
    _write_bytes(path, blob)
    return {"file": path.name, "episodes": [episodes.start, episodes.stop],
            "transitions": len(data), "terminal": data.terminal, "bytes": len(blob),
            "sha256": hashlib.sha256(blob).hexdigest()}


def read_shard(path: str | Path) -> tuple[EpisodeArrays, range]:
    """A shard's transitions and its episode range; ``ValueError`` if it is not a shard."""
    path = Path(path)
    try:
        # np.load would take a file that is not a zip for a pickle (and refuse it obscurely)
        if not zipfile.is_zipfile(path):
            raise ValueError("not an .npz file")
        with np.load(path, allow_pickle=False) as npz:
            names = set(npz.files)
            wanted = set(EpisodeArrays.FIELDS) | {"episode_range"}
            arrays = ({name: npz[name] for name in EpisodeArrays.FIELDS}
                      if wanted <= names else None)
            first, stop = (int(v) for v in npz["episode_range"]) if arrays else (0, 0)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise ValueError(f"{path}: cannot read the shard ({e})") from e
    if arrays is None:
        raise ValueError(f"{path}: not a data shard (missing {sorted(wanted - names)})")
    for name, arr in arrays.items():
        if arr.dtype != np.dtype(EpisodeArrays.DTYPES[name]):
            raise ValueError(f"{path}: {name} has dtype {arr.dtype}, "
                             f"expected {np.dtype(EpisodeArrays.DTYPES[name])}")
    return EpisodeArrays(**arrays), range(first, stop)


def shard_entry(path: Path, data: EpisodeArrays, episodes: range) -> dict[str, Any]:
    """The metadata entry of a shard already on disk."""
    blob = path.read_bytes()
    return {"file": path.name, "episodes": [episodes.start, episodes.stop],
            "transitions": len(data), "terminal": data.terminal, "bytes": len(blob),
            "sha256": hashlib.sha256(blob).hexdigest()}


# ---- metadata ------------------------------------------------------------------------------
def read_metadata(out_dir: str | Path) -> dict[str, Any]:
    path = Path(out_dir) / METADATA
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise ValueError(f"{out_dir}: no {METADATA}: not a reactdsl data set") from e
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot read it ({e})") from e
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{path}: not the metadata of a reactdsl data set")
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: data format version {meta.get('format_version')}, this "
                         f"reactdsl reads version {FORMAT_VERSION}")
    return meta


def write_metadata(out_dir: str | Path, meta: dict[str, Any]) -> None:
    _write_bytes(Path(out_dir) / METADATA,
                 (json.dumps(meta, indent=1, sort_keys=True) + "\n").encode())


def _canonical(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists, …), for comparisons."""
    return json.loads(json.dumps(value))


def check_identity(meta: dict[str, Any], identity: dict[str, Any], out_dir: str | Path) -> None:
    """Raise ``ValueError`` unless the existing data set ``meta`` was made with ``identity``."""
    differ = [key for key in IDENTITY_KEYS
              if _canonical(meta.get(key)) != _canonical(identity.get(key))]
    if differ:
        details = []
        for key in differ:
            old, new = _canonical(meta.get(key)), _canonical(identity.get(key))
            if isinstance(old, dict) and isinstance(new, dict):
                sub = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
                details.append(f"{key} ({', '.join(sub)})")
            else:
                details.append(key)
        raise ValueError(
            f"{out_dir} holds a data set made with a different {', '.join(details)}; "
            "choose another output directory, or delete this one to start over")


# ---- the folder ----------------------------------------------------------------------------
def _ours(name: str) -> bool:
    return name in (METADATA, LOCK) or bool(_SHARD_RE.match(name) or _TEMP_RE.match(name))


def prepare_dir(out_dir: str | Path) -> dict[str, Any] | None:
    """Check ``out_dir`` can hold a data set; its metadata if it holds one, else None.

    Creates the folder. ``ValueError`` if it is a file, or a non-empty folder that is not a
    data set (nothing is ever overwritten there).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: exists and is not a directory; choose another output "
                         "directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"{out}: cannot create the output directory ({e.strerror})") from e
    if not os.access(out, os.W_OK):
        raise ValueError(f"{out}: the output directory is not writable")
    if (out / METADATA).exists():
        return read_metadata(out)
    foreign = sorted(p.name for p in out.iterdir() if not _ours(p.name))
    if foreign or any(_SHARD_RE.match(p.name) for p in out.iterdir()):
        shown = ", ".join(foreign[:3]) or "shard files"
        raise ValueError(f"{out}: not empty and not a reactdsl data set (holds {shown}); "
                         "choose another output directory")
    return None


def remove_stale_temporaries(out_dir: str | Path) -> None:
    """Delete temporary files of writes that a killed run left behind (hold the lock)."""
    for p in Path(out_dir).iterdir():
        if _TEMP_RE.match(p.name):
            p.unlink(missing_ok=True)


@contextlib.contextmanager
def locked(out_dir: str | Path) -> Iterator[None]:
    """Hold ``out_dir/.lock`` exclusively; ``ValueError`` if another run holds it."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock, as before
        yield
        return
    with open(Path(out_dir) / LOCK, "a+b") as f:
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as e:
            raise ValueError(f"{out_dir}: another run is writing this data set") from e
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


def finished_shards(out_dir: str | Path, config: GenerationConfig,
                    listed: list[dict[str, Any]]) -> dict[int, dict[str, Any]]:
    """Shards of ``config`` already on disk, as {shard: metadata entry}.

    A shard listed in the metadata counts when its file has the listed size (writes are
    atomic, so a file is whole or absent). A shard file that is not listed — the run stopped
    between writing it and the metadata — is read and checked; a file that is not the right
    shard is not counted (and will be overwritten).
    """
    out = Path(out_dir)
    by_file = {e["file"]: e for e in listed}
    found: dict[int, dict[str, Any]] = {}
    for k in range(config.n_shards):
        path = out / shard_name(k)
        if not path.is_file():
            continue
        entry = by_file.get(path.name)
        expected = config.shard_episodes(k)
        if (entry is not None and entry.get("bytes") == path.stat().st_size
                and entry.get("episodes") == [expected.start, expected.stop]):
            found[k] = entry
            continue
        try:
            data, episodes = read_shard(path)
        except ValueError:
            continue
        if episodes == expected and len(data) and set(np.unique(data.episodes)) == set(expected):
            found[k] = shard_entry(path, data, episodes)
    return found


# ---- loading -------------------------------------------------------------------------------
def load_arrays(out_dir: str | Path) -> tuple[EpisodeArrays, dict[str, Any]]:
    """All transitions of a finished data set in episode order (with episode indices)."""
    out = Path(out_dir)
    meta = read_metadata(out)
    if not meta.get("complete"):
        raise ValueError(f"{out}: the data set is not finished "
                         f"({meta['counts']['episodes']} of {meta['config']['episodes']} "
                         "episodes); run the generation again to complete it")
    parts = []
    for entry in sorted(meta["shards"], key=lambda e: e["episodes"][0]):
        path = out / entry["file"]
        try:
            blob = path.read_bytes()
        except OSError as e:
            raise ValueError(f"{path}: cannot read the shard ({e.strerror}); run the "
                             "generation again to regenerate it") from e
        if hashlib.sha256(blob).hexdigest() != entry["sha256"]:
            raise ValueError(f"{path}: its contents differ from what {METADATA} recorded")
        data, _ = read_shard(path)
        parts.append(data)
    return EpisodeArrays.concatenate(parts), meta


def load_dataset(out_dir: str | Path) -> tuple[Transitions, dict[str, Any]]:
    """The data set as ``Transitions`` (every shard, in episode order) and its metadata."""
    from ..common.dataset import Transitions

    data, meta = load_arrays(out_dir)
    return Transitions(observations=data.observations, actions=data.actions,
                       rewards=data.rewards, next_observations=data.next_observations,
                       dones=data.dones), meta

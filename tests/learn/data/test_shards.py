"""Shard files and metadata: round trip, same bytes, atomic writes, identity, resume scan."""

from __future__ import annotations

import hashlib
import json
import stat
import zipfile

import numpy as np
import pytest

from reactdsl.learn.data import EpisodeArrays, GenerationConfig, load_arrays, read_shard
from reactdsl.learn.data.shards import (
    FORMAT,
    FORMAT_VERSION,
    METADATA,
    check_identity,
    encode_shard,
    finished_shards,
    locked,
    prepare_dir,
    read_metadata,
    remove_stale_temporaries,
    shard_name,
    write_metadata,
    write_shard,
)


def arrays(episodes: range, steps: int = 3, obs_dim: int = 5, seed: int = 0) -> EpisodeArrays:
    rng = np.random.default_rng(seed)
    n = len(episodes) * steps
    dones = np.zeros(n, bool)
    dones[steps - 1] = True
    return EpisodeArrays(observations=rng.normal(size=(n, obs_dim)),
                         actions=rng.integers(0, 9, n), rewards=-np.ones(n),
                         next_observations=rng.normal(size=(n, obs_dim)), dones=dones,
                         episodes=np.repeat(np.array(episodes), steps))


def test_round_trip_is_pickle_free_and_exact(tmp_path):
    data = arrays(range(4, 6))
    entry = write_shard(tmp_path / shard_name(2), data, range(4, 6))
    path = tmp_path / "shard-00002.npz"
    assert entry == {"file": path.name, "episodes": [4, 6], "transitions": 6, "terminal": 1,
                     "bytes": path.stat().st_size,
                     "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
    back, episodes = read_shard(path)
    assert episodes == range(4, 6)
    for name in EpisodeArrays.FIELDS:
        assert getattr(back, name).dtype == getattr(data, name).dtype
        assert np.array_equal(getattr(back, name), getattr(data, name))
    with np.load(path, allow_pickle=False) as npz:  # a plain .npz
        assert set(npz.files) == set(EpisodeArrays.FIELDS) | {"episode_range"}
    # whole files only: no temporary left, readable by others
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_same_data_same_bytes():
    a = encode_shard(arrays(range(2)), range(2))
    b = encode_shard(arrays(range(2)), range(2))
    assert a == b
    assert encode_shard(arrays(range(2), seed=1), range(2)) != a


def test_shard_contents_are_checked(tmp_path):
    with pytest.raises(ValueError, match="outside episodes"):
        write_shard(tmp_path / "s.npz", arrays(range(3)), range(1, 3))
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="not a data shard"):
        read_shard(tmp_path / "other.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="cannot read"):
        read_shard(tmp_path / "junk.npz")
    with zipfile.ZipFile(tmp_path / "pickled.npz", "w") as zf:  # an object array: pickled
        with zf.open("observations.npy", "w") as f:
            np.lib.format.write_array(f, np.array([{}], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError):
        read_shard(tmp_path / "pickled.npz")


def meta(**over) -> dict:
    base = {"format": FORMAT, "format_version": FORMAT_VERSION, "controller": 1,
            "task": {"name": "lever", "hash": "ab"}, "env": {"horizon_s": 60.0},
            "config": GenerationConfig(4, 3, (0, 2), 7, 1).to_json(),
            "actions": {"modes": ["a"], "configs": [[0.0]]}}
    return {**base, **over}


def test_identity_mismatch_names_what_differs(tmp_path):
    check_identity(meta(), meta(), tmp_path)
    other = meta(config=GenerationConfig(4, 3, (0, 2), 8, 1).to_json())
    with pytest.raises(ValueError, match=r"different config \(seed\).*another output directory"):
        check_identity(meta(), other, tmp_path)
    with pytest.raises(ValueError, match=r"task \(hash\)"):
        check_identity(meta(), meta(task={"name": "lever", "hash": "cd"}), tmp_path)
    with pytest.raises(ValueError, match="actions"):
        check_identity(meta(), meta(actions={"modes": ["a"], "configs": [[0.5]]}), tmp_path)
    with pytest.raises(ValueError, match="different controller;"):
        check_identity(meta(), meta(controller=99), tmp_path)


def test_metadata_round_trip_and_refusals(tmp_path):
    write_metadata(tmp_path, meta())
    assert read_metadata(tmp_path) == meta()
    (tmp_path / METADATA).write_text(json.dumps(meta(format_version=99)))
    with pytest.raises(ValueError, match="format version 99"):
        read_metadata(tmp_path)
    (tmp_path / METADATA).write_text("{")
    with pytest.raises(ValueError, match="cannot read"):
        read_metadata(tmp_path)
    with pytest.raises(ValueError, match="no metadata.json"):
        read_metadata(tmp_path / "elsewhere")


def test_output_directory_checks(tmp_path):
    assert prepare_dir(tmp_path / "new" / "data") is None
    assert (tmp_path / "new" / "data").is_dir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        prepare_dir(tmp_path / "file")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("x")
    with pytest.raises(ValueError, match="not empty and not a reactdsl data set"):
        prepare_dir(tmp_path / "busy")
    (tmp_path / "orphans").mkdir()
    write_shard(tmp_path / "orphans" / shard_name(0), arrays(range(1)), range(1))
    with pytest.raises(ValueError, match="not a reactdsl data set"):
        prepare_dir(tmp_path / "orphans")
    # what a killed first run leaves (lock, temporaries) is no obstacle
    (tmp_path / "killed").mkdir()
    (tmp_path / "killed" / ".lock").touch()
    (tmp_path / "killed" / ".shard-00000.npz.abc123.npz").touch()
    assert prepare_dir(tmp_path / "killed") is None
    remove_stale_temporaries(tmp_path / "killed")
    assert [p.name for p in (tmp_path / "killed").iterdir()] == [".lock"]


def test_one_writer_at_a_time(tmp_path):
    with locked(tmp_path):
        with pytest.raises(ValueError, match="another run"):
            with locked(tmp_path):
                pass
    with locked(tmp_path):  # released
        pass


def test_finished_shards_trusts_listed_files_and_checks_others(tmp_path):
    cfg = GenerationConfig(episodes=5, max_steps=3, repeat=(0, 0), seed=0, episodes_per_shard=2)
    e0 = write_shard(tmp_path / shard_name(0), arrays(range(0, 2)), range(0, 2))
    e1 = write_shard(tmp_path / shard_name(1), arrays(range(2, 4)), range(2, 4))
    # shard 2 holds the wrong episodes; listed-but-missing shards do not count
    write_shard(tmp_path / shard_name(2), arrays(range(0, 1)), range(0, 1))
    listed = [e0, {**e1, "file": shard_name(3)}]
    found = finished_shards(tmp_path, cfg, listed)
    assert sorted(found) == [0, 1]
    assert found[0] == e0 and found[1] == e1  # shard 1 read back: same entry


def test_loading_needs_a_finished_intact_data_set(tmp_path):
    entry = write_shard(tmp_path / shard_name(0), arrays(range(2)), range(2))
    m = meta(complete=False, counts={"episodes": 2}, shards=[entry])
    m["config"]["episodes"] = 4
    write_metadata(tmp_path, m)
    with pytest.raises(ValueError, match="not finished.*2 of 4"):
        load_arrays(tmp_path)
    write_metadata(tmp_path, {**m, "complete": True})
    data, _ = load_arrays(tmp_path)
    assert len(data) == 6
    write_shard(tmp_path / shard_name(0), arrays(range(2), seed=3), range(2))
    with pytest.raises(ValueError, match="differ"):
        load_arrays(tmp_path)

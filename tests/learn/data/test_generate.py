"""The driver: the same bytes whatever the workers, executor or interruptions; refusals."""

from __future__ import annotations

import importlib
import json
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from reactdsl.control.revision import CONTROLLER_REVISION
from reactdsl.env import ActionSet
from reactdsl.learn.data import generate, load_arrays, load_dataset, read_metadata
from reactdsl.learn.data.shards import METADATA, shard_name

# the module, not the function of the same name that the package exports
gen_module = importlib.import_module("reactdsl.learn.data.generate")


def run(lever, out, config, **kw):
    return generate(lever.path, out, config, lever.actions, build_dir=lever.build_dir,
                    progress=False, **kw)


def counts(out: Path) -> dict:
    meta = read_metadata(out)
    return {k: meta[k] for k in ("counts", "shards", "complete")}


def test_reference_data_set(reference, tiny, lever):
    data, meta = load_dataset(reference)
    arrays, _ = load_arrays(reference)
    assert meta["complete"] and meta["n_shards"] == 4
    assert meta["counts"] == {"episodes": 4, "transitions": len(data),
                              "terminal": int(data.dones.sum())}
    assert meta["task"]["name"] == "lever" and len(meta["task"]["hash"]) == 64
    assert meta["config"] == tiny.to_json()
    stored = ActionSet.from_json(meta["actions"])
    assert stored.modes == lever.actions.modes
    assert np.array_equal(stored.configs, lever.actions.configs)
    # the paper's observation (t in it): the identity data sets have had from the start
    assert meta["env"] == {"starts": "any", "decision_hz": 1.0, "horizon_s": 60.0}
    assert data.obs_dim == meta["observation_dim"]
    assert [e["file"] for e in meta["shards"]] == [shard_name(k) for k in range(4)]
    assert meta["wall_s"] > 0 and meta["runs"][0]["finished"]
    # in episode order; within an episode s' is the next s; rewards −1; ≤ max_steps each
    assert np.all(np.diff(arrays.episodes) >= 0)
    assert set(arrays.episodes.tolist()) == {0, 1, 2, 3}
    for i in range(4):
        ep = arrays.episodes == i
        assert 1 <= ep.sum() <= tiny.max_steps
        assert np.array_equal(data.next_observations[ep][:-1], data.observations[ep][1:])
        assert not data.dones[ep][:-1].any()
    assert np.all(data.rewards == -1)
    assert data.actions.max() < len(lever.actions)


def test_data_without_t_have_their_own_identity(tiny, lever):
    # no lever frame moves: 'auto' leaves t out, and the identity says so
    learning = lever.compiled.task.learning.model_copy(update={"observe_time": "auto"})
    untimed = replace(lever.compiled,
                      task=lever.compiled.task.model_copy(update={"learning": learning}))
    ident = gen_module.identity(untimed, tiny, lever.actions)
    assert ident["env"] == {"starts": "any", "decision_hz": 1.0, "horizon_s": 60.0,
                            "time": False}
    assert gen_module.identity(lever.compiled, tiny, lever.actions) != ident


def test_two_workers_make_the_same_bytes(reference, tiny, lever, digests, tmp_path):
    info = run(lever, tmp_path / "data", tiny, workers=2)
    assert (info.workers, info.generated_shards, info.skipped_shards) == (2, 4, 0)
    assert info.transitions == info.generated_transitions > 0
    assert digests(tmp_path / "data") == digests(reference)
    assert counts(tmp_path / "data") == counts(reference)


def test_resume_makes_only_missing_shards(reference, tiny, lever, digests, tmp_path):
    out = tmp_path / "data"
    shutil.copytree(reference, out)
    for k in (2, 3):
        (out / shard_name(k)).unlink()
    (out / ".shard-00002.npz.x1y2z3.npz").write_bytes(b"half")  # a killed write's temporary
    info = run(lever, out, tiny, workers=1)
    assert (info.generated_shards, info.skipped_shards) == (2, 2)
    assert digests(out) == digests(reference)
    assert counts(out) == counts(reference)
    assert not list(out.glob(".shard-*"))
    # all there: nothing to do, no worker started
    again = run(lever, out, tiny, workers=2)
    assert (again.generated_shards, again.skipped_shards, again.workers) == (0, 4, 0)
    assert len(read_metadata(out)["runs"]) == 3


def test_ctrl_c_keeps_finished_shards_and_stops_workers(reference, tiny, lever, digests,
                                                        tmp_path, monkeypatch):
    out = tmp_path / "data"
    written = []
    real_write = gen_module.write_shard

    def write_then_interrupt(*args, **kwargs):
        entry = real_write(*args, **kwargs)
        written.append(entry["file"])
        if len(written) == 2:
            raise KeyboardInterrupt  # as Ctrl-C would, in the driver
        return entry

    monkeypatch.setattr(gen_module, "write_shard", write_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        run(lever, out, tiny, workers=2)
    assert multiprocessing.active_children() == []
    meta = read_metadata(out)
    assert not meta["complete"] and not meta["runs"][0]["finished"]
    # the second shard is on disk, only the metadata missed it; nothing half-written
    assert len(meta["shards"]) == 1
    assert sorted(p.name for p in out.iterdir() if p.name.startswith("shard-")) == sorted(written)
    assert not [p for p in out.iterdir() if p.name.startswith(".shard")]
    with pytest.raises(ValueError, match="not finished"):
        load_dataset(out)
    monkeypatch.setattr(gen_module, "write_shard", real_write)
    info = run(lever, out, tiny, workers=2)
    assert (info.generated_shards, info.skipped_shards) == (2, 2)
    assert digests(out) == digests(reference)
    assert counts(out) == counts(reference)


KILL_SCRIPT = """
import sys
from reactdsl.control.revision import CONTROLLER_REVISION
from reactdsl.env import ActionSet
from reactdsl.learn.data import GenerationConfig, generate
config, actions, task, out, build = sys.argv[1:]
generate(task, out, GenerationConfig.from_json(__import__("json").loads(config)),
         ActionSet.from_json(__import__("json").loads(actions)), workers=1, build_dir=build,
         progress=False)
"""


def test_killed_run_resumes_to_the_same_bytes(reference, tiny, lever, digests, tmp_path):
    out = tmp_path / "data"
    proc = subprocess.Popen(
        [sys.executable, "-c", KILL_SCRIPT, json.dumps(tiny.to_json()),
         json.dumps(lever.actions.to_json()), str(lever.path), str(out), str(lever.build_dir)],
        start_new_session=True)
    deadline = time.monotonic() + 120
    try:
        while not list(out.glob("shard-*.npz")) and proc.poll() is None:
            assert time.monotonic() < deadline, "the generating process made no shard"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its worker, mid-run
        proc.wait()
    present = len(list(out.glob("shard-*.npz")))
    assert 1 <= present < 4, "the run finished before it could be killed"
    info = run(lever, out, tiny, workers=2)
    assert info.generated_shards == 4 - info.skipped_shards
    assert info.skipped_shards >= present - 1  # the newest may be unlisted, but it is checked
    assert digests(out) == digests(reference)
    assert counts(out) == counts(reference)


def test_killed_worker_is_a_clear_error(tiny, lever, digests, tmp_path):
    # 40 one-episode shards: a worker cannot write them all before the killer, polling
    # every 10 ms, sees the first (with TINY's 4 it sometimes did, and nothing was killed)
    big = replace(tiny, episodes=40)
    out = tmp_path / "data"
    stop = threading.Event()

    def kill_worker_after_first_shard() -> None:
        while not stop.is_set():
            if list(out.glob("shard-*.npz")):
                for child in multiprocessing.active_children():
                    os.kill(child.pid, signal.SIGKILL)
                return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_worker_after_first_shard, daemon=True)
    killer.start()
    try:
        with pytest.raises(RuntimeError, match="run again to resume"):
            run(lever, out, big, workers=1)
    finally:
        stop.set()
        killer.join()
    assert not read_metadata(out)["complete"]
    info = run(lever, out, big, workers=1)
    assert info.skipped_shards >= 1
    whole = tmp_path / "whole"
    run(lever, whole, big, workers=1)
    assert digests(out) == digests(whole)


def test_mismatch_is_refused(reference, tiny, lever, tmp_path):
    out = tmp_path / "data"
    shutil.copytree(reference, out)
    before = (out / METADATA).read_bytes()
    with pytest.raises(ValueError, match=r"different config \(seed\).*delete this one"):
        run(lever, out, replace(tiny, seed=8))
    with pytest.raises(ValueError, match=r"config \(episodes_per_shard\)"):
        run(lever, out, replace(tiny, episodes_per_shard=2))
    other = ActionSet(lever.actions.modes, lever.actions.configs + 0.1)
    with pytest.raises(ValueError, match="different actions"):
        generate(lever.path, out, tiny, other, build_dir=lever.build_dir, progress=False)
    meta = json.loads(before)
    meta["task"]["hash"] = "0" * 64
    (out / METADATA).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"different task \(hash\)"):
        run(lever, out, tiny)
    # a data set of an older controller (before revisions were recorded: no entry)
    meta = json.loads(before)
    assert meta["controller"] == CONTROLLER_REVISION
    del meta["controller"]
    (out / METADATA).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"different controller;"):
        run(lever, out, tiny)


def test_bad_arguments_are_value_errors(tiny, lever, tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        run(lever, tmp_path / "file", tiny)
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "a.txt").write_text("x")
    with pytest.raises(ValueError, match="not empty"):
        run(lever, tmp_path / "notes", tiny)
    with pytest.raises(ValueError, match="executor"):
        run(lever, tmp_path / "d", tiny, executor="dask")
    with pytest.raises(ValueError, match="workers"):
        run(lever, tmp_path / "d", tiny, workers=0)
    with pytest.raises(ValueError, match="address"):
        run(lever, tmp_path / "d", tiny, address="auto")
    bad = ActionSet(lever.actions.modes[:-1], lever.actions.configs)
    with pytest.raises(ValueError, match="modes"):
        generate(lever.path, tmp_path / "d", tiny, bad, build_dir=lever.build_dir,
                 progress=False)


def test_ray_makes_the_same_bytes(reference, tiny, lever, digests, tmp_path):
    ray = pytest.importorskip("ray")
    info = run(lever, tmp_path / "data", tiny, executor="ray", workers=2)
    assert (info.executor, info.workers, info.generated_shards) == ("ray", 2, 4)
    assert not ray.is_initialized()  # the local instance it started is shut down
    assert digests(tmp_path / "data") == digests(reference)
    assert counts(tmp_path / "data") == counts(reference)

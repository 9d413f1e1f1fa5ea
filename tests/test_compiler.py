"""The whole compiler: every shipped task compiles; compiled C agrees with the CasADi VM;
an unchanged task is served from the cache in under a second."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import _functions, compile_task

TASKS = Path(__file__).resolve().parents[1] / "tasks"


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("compiled")


@pytest.mark.parametrize("name", ["lever", "dual", "delta", "pr2"])
def test_compiles_and_matches_the_vm(out: Path, name: str) -> None:
    done = compile_task(TASKS / f"{name}.yaml", out / name)
    vm = _functions(done.symbols, done.graph, done.constraints)
    assert set(vm) == set(done.library.functions)
    rng = np.random.default_rng(0)
    nq = done.world.nq
    for fname, f in vm.items():
        q = done.world.neutral() + rng.uniform(-0.5, 0.5, nq)
        qd = rng.uniform(-1, 1, nq)
        t = float(rng.uniform(0, 10))
        expect = [np.asarray(x) for x in f.call([q, qd, t])]
        got = done.library[fname](q, qd, np.array([t]))
        for e, g in zip(expect, got, strict=True):
            np.testing.assert_allclose(np.asarray(g).reshape(e.shape), e, rtol=0, atol=1e-12)
    graph = json.loads((out / name / "graph.json").read_text())
    assert len(graph["modes"]) == len(done.graph.modes)
    assert (out / name / "manifest.json").is_file()


def test_second_compile_is_cached(out: Path) -> None:
    compile_task(TASKS / "pr2.yaml", out / "pr2-again")
    t0 = time.perf_counter()
    done = compile_task(TASKS / "pr2.yaml", out / "pr2-again")
    elapsed = time.perf_counter() - t0
    assert done.library.from_cache
    assert elapsed < 1.0
    assert len(done.graph.modes) == 20


def test_changed_task_is_rebuilt(out: Path, tmp_path: Path) -> None:
    text = (TASKS / "lever.yaml").read_text()
    task = tmp_path / "lever.yaml"
    task.write_text(text)
    first = compile_task(task, out / "edit")
    task.write_text(text.replace("open: {q: [0.6]}", "open: {q: [0.7]}"))
    second = compile_task(task, out / "edit")
    assert not second.library.from_cache
    assert first.library.key != second.library.key


def test_default_output_is_build_in_the_current_folder(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Without -o the library goes to ./build/<task name>, not next to the task file (the task
    may live in a read-only folder; builds stay where the command runs, like make's)."""
    fixtures = Path(__file__).resolve().parent / "fixtures" / "good"
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    done = compile_task(fixtures / "frame_loop.yaml")
    assert done.folder == Path("build") / "frame_loop"
    assert (work / "build" / "frame_loop" / "graph.json").is_file()
    assert not (fixtures / "build").exists()

"""The lever compiled once per session, its action set, a tiny data config and one reference
data set made with one local worker (the other tests compare against its bytes)."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import pytest

from reactdsl.compiler import CompiledTask, compile_task
from reactdsl.env import ActionSet
from reactdsl.learn.data import GenerationConfig, generate

ROOT = Path(__file__).resolve().parents[3]
LEVER = ROOT / "tasks" / "lever.yaml"

TINY = GenerationConfig(episodes=4, max_steps=3, repeat=(0, 2), seed=7, episodes_per_shard=1)
"""4 shards of one episode of ≤ 3 decisions: ~1 s of simulation."""


@dataclass(frozen=True)
class Lever:
    path: Path
    build_dir: Path
    compiled: CompiledTask
    actions: ActionSet


@pytest.fixture(scope="session")
def lever(tmp_path_factory: pytest.TempPathFactory) -> Lever:
    build = tmp_path_factory.mktemp("data-compiled") / "lever"
    compiled = compile_task(LEVER, build)
    return Lever(LEVER, build, compiled, ActionSet.from_task(compiled, 0))


@pytest.fixture(scope="session")
def reference(lever: Lever, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """TINY made by one local worker, uninterrupted (do not modify: copy it)."""
    out = tmp_path_factory.mktemp("data-reference") / "data"
    generate(lever.path, out, TINY, lever.actions, workers=1, build_dir=lever.build_dir,
             progress=False)
    return out


def _shard_digests(out: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(out.glob("shard-*.npz"))}


@pytest.fixture(scope="session")
def digests():
    """``digests(out)``: SHA-256 of every shard file in ``out``, by name."""
    return _shard_digests


@pytest.fixture(scope="session")
def tiny() -> GenerationConfig:
    return TINY

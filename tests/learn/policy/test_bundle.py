"""The policy file: JSON + pickle-free arrays; refuses another task, old and crafted files."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, ObservationMap, TaskEnv
from reactdsl.learn.common.task_hash import task_hash
from reactdsl.learn.dqn.offline import OfflineConfig, make_model
from reactdsl.learn.policy import Decider, Policy, PolicyError, RolloutConfig

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def lever(tmp_path_factory):
    return compile_task(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("bundle"))


def _policy(compiled, time: bool | None = None, observation: dict | None = None) -> Policy:
    acts = ActionSet.from_task(compiled, 0, 4)
    obs = ObservationMap(compiled, 60.0, time)
    from gymnasium import spaces

    model = make_model(OfflineConfig(epochs=1, seed=3), obs.space, spaces.Discrete(len(acts)))
    return Policy(model, acts, compiled.task.name, task_hash(compiled),
                  obs.to_json() if observation is None else observation, {"note": "untrained"})


def test_the_policy_brings_its_observation_to_run_and_evaluate(lever, tmp_path) -> None:
    assert Policy.load(_policy(lever).save(tmp_path / "default.zip"), lever).observes_time
    new = Policy.load(_policy(lever, False).save(tmp_path / "new.zip"), lever)
    assert new.observes_time is False  # the file records that t is left out
    # a file from before t could be left out: no 'time' key, and its network takes t
    record = ObservationMap(lever, 60.0, time=True).to_json()
    del record["time"]
    old = Policy.load(_policy(lever, True, record).save(tmp_path / "old.zip"), lever)
    assert old.observes_time is True
    Decider(old, TaskEnv(lever, actions=old.actions), RolloutConfig())  # the default: t
    with pytest.raises(PolicyError, match="observe_time=True"):
        Decider(old, TaskEnv(lever, actions=old.actions, observe_time=False), RolloutConfig())
    with pytest.raises(PolicyError, match="observe_time=False"):
        Decider(new, TaskEnv(lever, actions=new.actions), RolloutConfig())
    cli = subprocess.run([sys.executable, "-m", "reactdsl", "run", str(lever.path), "-p",
                          str(tmp_path / "old.zip"), "--no-rollout", "-t",
                          str(tmp_path / "r.npz")],
                         capture_output=True, text=True, timeout=300)
    # exit 1: the untrained policy misses the goal; the episode ran to its end
    assert cli.returncode in (0, 1) and "Traceback" not in cli.stderr, cli.stderr
    assert (tmp_path / "r.npz").is_file()


@pytest.mark.parametrize("change, match", [({"time": "yes"}, "true or false"),
                                           ({"time": False}, "network takes"),
                                           ({"n_modes": 2.5}, "integer")])
def test_a_record_that_does_not_fit_the_network_is_refused(lever, tmp_path, change, match
                                                           ) -> None:
    record = {**ObservationMap(lever, 60.0).to_json(), **change}
    path = _policy(lever, observation=record).save(tmp_path / "bad.zip")
    with pytest.raises(PolicyError, match=match):
        Policy.load(path, lever)


def test_round_trip_keeps_weights_actions_and_metadata(lever, tmp_path) -> None:
    pol = _policy(lever)
    path = pol.save(tmp_path / "p" / "policy.zip")
    assert not [p for p in path.parent.iterdir() if p.name.startswith(".")]  # no temp left
    again = Policy.load(path, lever)
    obs = np.random.default_rng(0).uniform(-1, 1, (5, again.model.observation_space.shape[0]))
    np.testing.assert_array_equal(pol.q_values(obs.astype(np.float32)),
                                  again.q_values(obs.astype(np.float32)))
    np.testing.assert_array_equal(again.actions.configs, pol.actions.configs)
    assert again.training == {"note": "untrained"}
    assert again.greedy(obs[0]) == int(np.argmax(again.q_values(obs[0])))


def test_refuses_a_changed_task(lever, tmp_path) -> None:
    path = _policy(lever).save(tmp_path / "policy.zip")
    task = (ROOT / "tasks" / "lever.yaml").read_text().replace("margin: 0.02", "margin: 0.03")
    other_dir = tmp_path / "tasks"
    other_dir.mkdir()
    (other_dir / "lever.yaml").write_text(task)
    other = compile_task(other_dir / "lever.yaml", tmp_path / "other-build")
    with pytest.raises(PolicyError, match="the task changed since training"):
        Policy.load(path, other)


def test_learning_settings_do_not_change_the_hash(lever, tmp_path) -> None:
    task = (ROOT / "tasks" / "lever.yaml").read_text() + "learning: {epochs: 7}\n"
    d = tmp_path / "tasks"
    d.mkdir()
    (d / "lever.yaml").write_text(task)
    assert task_hash(compile_task(d / "lever.yaml", tmp_path / "b")) == task_hash(lever)


def test_rejects_files_that_are_not_policies(tmp_path) -> None:
    bad = tmp_path / "x.zip"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(PolicyError, match="pickle"):
        Policy.load(bad)
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("policy.json", "[1, 2]")
    with pytest.raises(PolicyError, match="expected a JSON object"):
        Policy.load(bad)
    (tmp_path / "y.zip").write_text("garbage")
    with pytest.raises(PolicyError):
        Policy.load(tmp_path / "y.zip")
    with pytest.raises(PolicyError, match="no such policy"):
        Policy.load(tmp_path / "missing.zip")
    shutil.rmtree(tmp_path)


def test_file_holds_only_json_and_npy(lever, tmp_path) -> None:
    path = _policy(lever).save(tmp_path / "policy.zip")
    names = zipfile.ZipFile(path).namelist()
    assert "policy.json" in names and "data" not in names
    assert all(n == "policy.json" or (n.startswith("arrays/") and n.endswith(".npy"))
               for n in names)


def test_tampered_weights_are_refused(lever, tmp_path) -> None:
    path = _policy(lever).save(tmp_path / "policy.zip")
    bad = tmp_path / "bad.zip"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(bad, "w") as dst:
        for info in src.infolist():
            if info.filename.endswith("head.value.bias.npy"):
                continue  # a weight missing
            dst.writestr(info, src.read(info))
    with pytest.raises(PolicyError, match="missing"):
        Policy.load(bad)


def test_convert_v1_keeps_the_q_values(lever, tmp_path) -> None:
    import json

    from reactdsl.learn.policy.bundle import convert_v1

    pol = _policy(lever)
    old = tmp_path / "old.zip"
    pol.model.save(old)  # what format 1 was: SB3's save plus reactdsl/policy.json
    with zipfile.ZipFile(old, "a") as z:
        z.writestr("reactdsl/policy.json", json.dumps({
            "format": 1, "task": {"name": pol.task_name, "hash": pol.task_hash},
            "actions": pol.actions.to_json(), "observation": pol.observation,
            "training": {"config": {"seed": 3}}}))
    with pytest.raises(PolicyError, match="convert-policy"):
        Policy.load(old, lever)
    new = convert_v1(old, tmp_path / "new.zip")
    again = Policy.load(new, lever)
    obs = np.random.default_rng(1).uniform(-1, 1, (4, again.model.observation_space.shape[0]))
    np.testing.assert_array_equal(pol.q_values(obs.astype(np.float32)),
                                  again.q_values(obs.astype(np.float32)))

"""Crafted policy files (tests/fixtures/policies/): their payload runs under SB3's loader,
and reactdsl refuses each of them without running it."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest

from reactdsl.learn.policy import Policy, PolicyError

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures" / "policies"
CRAFTED = ["sb3-payload.zip", "v2-with-data.zip", "pickled-npy.zip"]


@pytest.fixture
def marker(tmp_path, monkeypatch) -> Path:
    path = tmp_path / "pwned"
    monkeypatch.setenv("REACTDSL_PWNED", str(path))
    return path


def test_the_fixture_really_runs_code_when_unpickled(marker) -> None:
    from stable_baselines3.common.save_util import json_to_data

    with zipfile.ZipFile(FIXTURES / "sb3-payload.zip") as z:
        json_to_data(z.read("data").decode())  # what SB3's DQN.load does with 'data'
    assert marker.read_text() == "pwned"


@pytest.mark.parametrize("name", CRAFTED)
def test_reactdsl_refuses_it_and_nothing_runs(name, marker) -> None:
    with pytest.raises(PolicyError) as exc:
        Policy.load(FIXTURES / name)
    assert not marker.exists()
    assert "pickle" in str(exc.value) or "unexpected entry" in str(exc.value) \
        or "not a plain .npy" in str(exc.value)


@pytest.mark.parametrize("name", CRAFTED)
def test_a_crafted_checkpoint_is_refused_and_nothing_runs(name, marker, tmp_path) -> None:
    """Checkpoints (``train`` resumes from them) are read like policies: the same crafted
    entries as a checkpoint of the current format, and nothing runs."""
    from reactdsl.learn.dqn.offline import CHECKPOINT_FORMAT, STATE_FILE, load_checkpoint

    ckpt = tmp_path / "checkpoints"
    ckpt.mkdir()
    with zipfile.ZipFile(FIXTURES / name) as src, \
            zipfile.ZipFile(ckpt / "epoch-0001.zip", "w") as z:
        for entry in src.namelist():  # the policy header stands in for the checkpoint's
            target = "checkpoint.json" if entry.endswith("policy.json") else entry
            z.writestr(target, src.read(entry))
    (ckpt / STATE_FILE).write_text(json.dumps({"format": CHECKPOINT_FORMAT, "epoch": 1,
                                               "model": "epoch-0001.zip"}))
    with pytest.raises(ValueError) as exc:
        load_checkpoint(ckpt)
    assert not marker.exists()
    assert "pickle" in str(exc.value) or "unexpected entry" in str(exc.value) \
        or "not a plain .npy" in str(exc.value), str(exc.value)

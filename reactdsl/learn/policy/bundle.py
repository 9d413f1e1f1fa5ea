"""A trained policy as one file: the SB3 model zip with reactdsl's metadata inside it.

``<name>.zip`` is what ``DoubleDQN.save`` writes (SB3 ignores entries it does not know) plus
the entry ``reactdsl/policy.json``:

- ``format``: this file's version (``FORMAT``);
- ``task``: name and hash (``learn.common.task_hash``: the spec without ``learning:`` and
  the URDFs) — a policy refuses to run on a task whose hash differs;
- ``actions``: the action set (mode labels and the random targets q'_i, rad or m);
- ``observation``: the normalisation (limits, velocity bounds, horizon);
- ``training``: how it was made (data counts, epochs, seed, wall times).

Saved atomically: the zip is written to a temporary file beside the target and renamed.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ...compiler import CompiledTask
from ...env.actions import ActionSet
from ..common.checkpoint import atomic_write
from ..common.task_hash import task_hash
from ..dqn.double_dqn import DoubleDQN

FORMAT = 1
ENTRY = "reactdsl/policy.json"


class PolicyError(ValueError):
    """The policy file cannot be used (unreadable, wrong format, another task)."""


@dataclass
class Policy:
    """Greedy action values of a trained dueling double DQN, with its action set."""

    model: DoubleDQN
    actions: ActionSet
    task_name: str
    task_hash: str
    observation: dict[str, Any]
    training: dict[str, Any] = field(default_factory=dict)

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """Q(s, ·) for one observation (n_actions,) or a batch (B, n_actions)."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        single = x.ndim == 1
        with torch.no_grad():
            q = self.model.q_net(x[None] if single else x).cpu().numpy()
        return q[0] if single else q

    def greedy(self, obs: np.ndarray) -> int:
        return int(np.argmax(self.q_values(obs)))

    def check_task(self, compiled: CompiledTask) -> None:
        h = task_hash(compiled)
        if h != self.task_hash:
            raise PolicyError(
                f"this policy was trained on task '{self.task_name}' (hash "
                f"{self.task_hash[:12]}), not on {compiled.path} (hash {h[:12]}): the task "
                f"changed since training (robots, objects, constraints, controller); "
                f"train again with 'reactdsl train {compiled.path}'")

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {"format": FORMAT, "task": {"name": self.task_name, "hash": self.task_hash},
                "actions": self.actions.to_json(), "observation": self.observation,
                "training": self.training}

        def write(tmp: str) -> None:
            self.model.save(tmp)
            with zipfile.ZipFile(tmp, "a") as z:
                z.writestr(ENTRY, json.dumps(meta, indent=1))

        return atomic_write(path, write)

    @classmethod
    def load(cls, path: str | Path, compiled: CompiledTask | None = None) -> Policy:
        """Load a policy file; with ``compiled``, also check that it belongs to that task."""
        path = Path(path)
        if not path.is_file():
            raise PolicyError(f"{path}: no such policy file")
        try:
            with zipfile.ZipFile(path) as z:
                meta = json.loads(z.read(ENTRY))
        except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, OSError) as exc:
            raise PolicyError(f"{path}: not a reactdsl policy file ({exc})") from None
        if meta.get("format") != FORMAT:
            raise PolicyError(f"{path}: policy format {meta.get('format')!r}, this reactdsl "
                              f"reads format {FORMAT}")
        model = DoubleDQN.load(path, device="cpu")
        model.policy.set_training_mode(False)
        policy = cls(model, ActionSet.from_json(meta["actions"]), meta["task"]["name"],
                     meta["task"]["hash"], meta["observation"], meta.get("training", {}))
        if compiled is not None:
            policy.check_task(compiled)
        return policy

"""A trained policy as one file of data: JSON metadata plus pickle-free weight arrays.

``<name>.zip`` is an array zip (``learn.common.array_zip``: JSON entries and ``.npy`` arrays,
read with ``allow_pickle=False``; nothing in it is unpickled or executed) holding

- ``policy.json``: ``format`` (``FORMAT``), ``task`` (name and hash, ``learn.common.task_hash``:
  the spec without ``learning:`` and the URDFs — a policy refuses a task whose hash differs),
  ``actions`` (mode labels and the random targets q'_i, rad or m), ``observation`` (the
  normalisation, and ``time``: whether the observation has the t entry, absent in files
  written before it could be left out, which all have it: ``env.observation.time_entry``),
  ``network`` (what rebuilds the SB3 model: ``dqn.model_state``) and
  ``training`` (data counts, epochs, seed, wall times);
- ``arrays/policy.*.npy``: the online and target networks' weights; ``arrays/space.*.npy``: the
  observation space's bounds.

Format 1 (reactdsl ≤ 0.1) was an SB3 ``save``: its ``data`` entry is unpickled by SB3's
``load`` with cloudpickle, so a crafted file ran code. It is refused; ``convert_v1`` turns a
file one trusts into format 2 (reading only its JSON and, through torch's ``weights_only``
loader, its tensors — not ``data``). Saved atomically (temporary file, then rename).
"""

from __future__ import annotations

import io
import json
import pickle  # only for the error type of torch's weights_only loader
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ...compiler import CompiledTask
from ...env.actions import ActionSet
from ...env.observation import time_entry
from ...errors import ReactdslError
from ..common.array_zip import ArrayZipError, read_array_zip, write_array_zip
from ..common.task_hash import task_hash
from ..dqn.double_dqn import DoubleDQN
from ..dqn.model_state import ModelStateError, build_model, model_arrays, network_json

FORMAT = 2
V1_ENTRY = "reactdsl/policy.json"


class PolicyError(ReactdslError, ValueError):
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

    @property
    def observes_time(self) -> bool:
        """Whether the policy's observation has the time entry (``env.observation``)."""
        return time_entry(self.observation)

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """Q(s, ·) for one observation (n_actions,) or a batch (B, n_actions)."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        single = x.ndim == 1
        with torch.no_grad():
            q = self.model.q_net(x[None] if single else x).cpu().numpy()
        return q[0] if single else q

    def masked_q(self, obs: np.ndarray) -> np.ndarray:
        """Q(s, ·) with −inf at the actions the action mask forbids in s (``q_values``
        when the policy has no mask)."""
        q = self.q_values(obs)
        return q if self.actions.mask is None else self.actions.mask.apply(q, obs)

    def greedy(self, obs: np.ndarray) -> int:
        """argmax over the allowed actions."""
        return int(np.argmax(self.masked_q(obs)))

    def check_task(self, compiled: CompiledTask) -> None:
        h = task_hash(compiled)
        if h != self.task_hash:
            raise PolicyError(
                f"this policy was trained on task '{self.task_name}' (hash "
                f"{self.task_hash[:12]}), not on {compiled.path} (hash {h[:12]}): the task "
                f"changed since training (robots, objects, constraints, controller); "
                f"train again with 'reactdsl train {compiled.path}'")

    def check_observation(self, shape: tuple[int, ...]) -> None:
        """Refuse an env whose observations (``shape``) the network does not take."""
        mine = tuple(self.model.observation_space.shape)
        if tuple(shape) != mine:
            raise PolicyError(
                f"this policy takes observations of shape {mine}, the env makes {tuple(shape)}"
                f"; build the env with observe_time={self.observes_time} (the policy "
                f"{'observes' if self.observes_time else 'does not observe'} t)")

    def save(self, path: str | Path) -> Path:
        meta = {"format": FORMAT, "task": {"name": self.task_name, "hash": self.task_hash},
                "actions": self.actions.to_json(), "observation": self.observation,
                "network": network_json(self.model), "training": self.training}
        arrays, _ = model_arrays(self.model)
        return write_array_zip(path, {"policy": meta}, arrays)

    @classmethod
    def untrained(cls, compiled: CompiledTask) -> Policy:
        """A freshly initialised network over the task's own action set (targets seed 0), for
        timing decisions: a decision costs the same whatever the weights."""
        from gymnasium import spaces

        from ...env.observation import ObservationMap
        from ..dqn.offline import OfflineConfig, make_model

        acts = ActionSet.from_task(compiled, 0)
        obs = ObservationMap(compiled, compiled.task.learning.horizon_s)
        model = make_model(OfflineConfig(), obs.space, spaces.Discrete(len(acts)))
        return cls(model, acts, compiled.task.name, task_hash(compiled), obs.to_json())

    @classmethod
    def load(cls, path: str | Path, compiled: CompiledTask | None = None) -> Policy:
        """Load a policy file; with ``compiled``, also check that it belongs to that task.

        Reads data only (JSON and ``.npy`` arrays); raises ``PolicyError`` for anything else,
        a format-1 (SB3 pickle) file included."""
        path = Path(path)
        if not path.is_file():
            raise PolicyError(f"{path}: no such policy file")
        _refuse_v1(path)
        try:
            docs, arrays = read_array_zip(path, ("policy",))
        except ArrayZipError as exc:
            raise PolicyError(f"not a reactdsl policy file: {exc}") from None
        meta = docs["policy"]
        if meta.get("format") != FORMAT:
            raise PolicyError(f"{path}: policy format {meta.get('format')!r}, this reactdsl "
                              f"reads format {FORMAT}")
        try:
            model = build_model(meta.get("network"), arrays)
            actions = ActionSet.from_json(meta["actions"])
            task = meta["task"]
            name, digest = task["name"], task["hash"]
            observation, training = meta["observation"], meta.get("training", {})
            if not (isinstance(name, str) and isinstance(digest, str)
                    and isinstance(observation, dict) and isinstance(training, dict)):
                raise TypeError("task.name/task.hash must be strings, observation and "
                                "training objects")
            _check_observation(observation, int(model.observation_space.shape[0]))
        except ModelStateError as exc:
            raise PolicyError(f"{path}: {exc}") from None
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise PolicyError(f"{path}: malformed policy.json ({type(exc).__name__}: {exc})"
                              ) from None
        if len(actions) != int(model.action_space.n):
            raise PolicyError(f"{path}: {len(actions)} actions but the network has "
                              f"{model.action_space.n} outputs")
        policy = cls(model, actions, name, digest, observation, training)
        if compiled is not None:
            policy.check_task(compiled)
        return policy


def _check_observation(observation: dict[str, Any], obs_dim: int) -> None:
    """The recorded layout (q, q̇, t if ``time``, one-hot mode) has the network's input size."""
    nq, n_modes = len(observation["lo"]), observation["n_modes"]
    if not isinstance(n_modes, int) or isinstance(n_modes, bool):
        raise TypeError(f"observation.n_modes must be an integer, not {n_modes!r}")
    expected = 2 * nq + int(time_entry(observation)) + n_modes
    if expected != obs_dim:
        raise ValueError(f"the observation holds {expected} entries ({nq} coordinates, "
                         f"{n_modes} modes, time {time_entry(observation)}) but the network "
                         f"takes {obs_dim}")


def _is_v1(path: Path) -> bool:
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
    except Exception:  # noqa: BLE001 - any damage: read_array_zip says what is wrong
        return False
    return "data" in names or V1_ENTRY in names


def _refuse_v1(path: Path) -> None:
    if _is_v1(path):
        raise PolicyError(
            f"{path}: a format-1 policy or Stable-Baselines3 file (a pickle); it is not loaded "
            f"because "
            f"unpickling a file can run arbitrary code. If you made this file yourself or "
            f"trust where it came from, convert it with 'reactdsl convert-policy {path}'; "
            f"otherwise train again with 'reactdsl train'")


def convert_v1(path: str | Path, out: str | Path) -> Path:
    """Rewrite a trusted format-1 policy as format 2, without unpickling its ``data``.

    Reads ``reactdsl/policy.json`` (JSON) and ``policy.pth`` through ``torch.load(...,
    weights_only=True)`` (torch's restricted loader: tensors and plain containers only);
    the network's width and blocks are read off the weight shapes."""
    path, out = Path(path), Path(out)
    try:
        with zipfile.ZipFile(path) as z:
            meta = json.loads(z.read(V1_ENTRY))
            state = torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu",
                               weights_only=True)
        if not isinstance(meta, dict) or meta.get("format") != 1:
            raise ValueError("reactdsl/policy.json is not a format-1 header")
        trunk = sorted(k for k in state if k.startswith("q_net.q_net.trunk.")
                       and k.endswith(".weight"))
        first = state["q_net.q_net.trunk.0.weight"]
        width, obs_dim = int(first.shape[0]), int(first.shape[1])
        n_actions = int(state["q_net.q_net.head.advantage.weight"].shape[0])
        cfg = meta.get("training", {}).get("config", {})
        net = {"width": width, "blocks": (len(trunk) - 1) // 2,
               "gamma": float(cfg.get("gamma", 0.95)),
               "batch_size": int(cfg.get("batch_size", 320)),
               "learning_rate": float(cfg.get("learning_rate", 1e-4)),
               "max_grad_norm": float(cfg.get("max_grad_norm", 10.0)),
               "seed": int(cfg.get("seed", 0)), "obs_dim": obs_dim, "n_actions": n_actions}
        inf = np.full(obs_dim, np.inf, dtype=np.float32)
        arrays = {f"policy.{k}": v.numpy() for k, v in state.items()}
        arrays.update({"space.low": -inf, "space.high": inf})
        model = build_model(net, arrays)
        policy = Policy(model, ActionSet.from_json(meta["actions"]), meta["task"]["name"],
                        meta["task"]["hash"], meta["observation"], meta.get("training", {}))
    except (OSError, KeyError, TypeError, ValueError, AttributeError, RuntimeError,
            zipfile.BadZipFile, json.JSONDecodeError, ModelStateError,
            pickle.UnpicklingError) as exc:
        raise PolicyError(f"{path}: cannot convert as a format-1 policy ({type(exc).__name__}:"
                          f" {exc})") from None
    return policy.save(out)

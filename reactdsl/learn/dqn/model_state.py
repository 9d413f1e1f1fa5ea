"""A ``DoubleDQN`` as data: JSON that rebuilds it, arrays that fill it (no pickle anywhere).

``network_json`` is what ``make_model`` needs (widths, gamma, learning rate, seed,
observation width, number of actions); ``model_arrays`` holds the policy's ``state_dict``
(online and target networks, ``policy.<name>``) and the observation space's bounds
(``space.low``/``space.high``); with ``optimizer=True`` also Adam's tensors
(``optimizer.<param index>.<name>``) and, in the returned JSON, its scalar state and
parameter groups. ``build_model`` reverses it and checks every name and shape first, so a
file that does not match the network it describes is refused, not half-loaded. Tensors go
through NumPy bit for bit (float32 stays float32), so a resumed run is bitwise the one that
was not interrupted.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from ...errors import ReactdslError
from .double_dqn import DoubleDQN

LIMITS = {"width": 4096, "blocks": 64, "obs_dim": 1 << 16, "n_actions": 1 << 16}
"""Largest network a file may describe (a file is data, it must not allocate without end)."""
_INTS = ("width", "blocks", "batch_size", "seed", "obs_dim", "n_actions")
_FLOATS = ("gamma", "learning_rate", "max_grad_norm")


class ModelStateError(ReactdslError, ValueError):
    """The JSON and arrays do not describe a valid network."""


def network_json(model: DoubleDQN) -> dict[str, Any]:
    """Everything ``build_model`` needs besides the arrays."""
    pol = model.policy
    return {"width": int(pol.width), "blocks": int(pol.blocks), "gamma": float(model.gamma),
            "batch_size": int(model.batch_size),
            "learning_rate": float(model.learning_rate),
            "max_grad_norm": float(model.max_grad_norm), "seed": int(model.seed or 0),
            "obs_dim": int(model.observation_space.shape[0]),
            "n_actions": int(model.action_space.n), "activation": "ELU"}


def model_arrays(model: DoubleDQN, optimizer: bool = False
                 ) -> tuple[dict[str, np.ndarray], dict[str, Any] | None]:
    """(arrays, optimizer JSON or None): the weights, the space bounds, Adam's state."""
    arrays = {f"policy.{k}": v.detach().cpu().numpy() for k, v in
              model.policy.state_dict().items()}
    arrays["space.low"] = np.asarray(model.observation_space.low, dtype=np.float32)
    arrays["space.high"] = np.asarray(model.observation_space.high, dtype=np.float32)
    if not optimizer:
        return arrays, None
    sd = model.policy.optimizer.state_dict()
    scalars: dict[str, dict[str, Any]] = {}
    for idx, st in sd["state"].items():
        scalars[str(idx)] = {}
        for name, v in st.items():
            if isinstance(v, torch.Tensor):
                arrays[f"optimizer.{idx}.{name}"] = v.detach().cpu().numpy()
            else:
                scalars[str(idx)][name] = v
    groups = [{k: (list(v) if isinstance(v, tuple) else v) for k, v in g.items()}
              for g in sd["param_groups"]]
    return arrays, {"state": scalars, "param_groups": groups}


def build_model(net: Any, arrays: dict[str, np.ndarray],
                optimizer: dict[str, Any] | None = None) -> DoubleDQN:
    """A ``DoubleDQN`` rebuilt from ``network_json`` output and filled from ``arrays``."""
    from .offline import OfflineConfig, make_model  # offline imports this module

    if not isinstance(net, dict):
        raise ModelStateError("network: expected a JSON object")
    values: dict[str, Any] = {}
    for key in _INTS + _FLOATS:
        v = net.get(key)
        ok = (isinstance(v, int) and not isinstance(v, bool)) if key in _INTS else \
            (isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v))
        if not ok:
            what = "an integer" if key in _INTS else "a finite number"
            raise ModelStateError(f"network.{key}: expected {what}, got {v!r}")
        if key in LIMITS and not 0 <= v <= LIMITS[key]:
            raise ModelStateError(f"network.{key}: {v} outside 0..{LIMITS[key]}")
        values[key] = v
    if net.get("activation", "ELU") != "ELU":
        raise ModelStateError(f"network.activation: {net.get('activation')!r}, expected 'ELU'")
    obs_dim, n_actions = values.pop("obs_dim"), values.pop("n_actions")
    if obs_dim < 1 or n_actions < 1:
        raise ModelStateError("network: obs_dim and n_actions must be ≥ 1")
    low, high = arrays.get("space.low"), arrays.get("space.high")
    if low is None or high is None or low.shape != (obs_dim,) or high.shape != (obs_dim,):
        raise ModelStateError(f"space.low/space.high: expected two arrays of shape ({obs_dim},)")
    try:
        box = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        model = make_model(OfflineConfig(epochs=1, **values), box, spaces.Discrete(n_actions))
    except (ValueError, TypeError, AssertionError) as exc:
        raise ModelStateError(f"network: {exc}") from None
    want = model.policy.state_dict()
    got = {k[len("policy."):]: v for k, v in arrays.items() if k.startswith("policy.")}
    if set(got) != set(want):
        extra, lack = sorted(set(got) - set(want)), sorted(set(want) - set(got))
        raise ModelStateError(f"weights do not match the network (unexpected: {extra[:3]}, "
                              f"missing: {lack[:3]})")
    for k, t in want.items():
        if got[k].shape != tuple(t.shape) or got[k].dtype != np.float32:
            raise ModelStateError(f"weights {k}: shape {got[k].shape} {got[k].dtype}, the "
                                  f"network needs {tuple(t.shape)} float32")
    model.policy.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in got.items()})
    if optimizer is not None:
        _restore_optimizer(model, optimizer, arrays)
    model.policy.set_training_mode(False)
    return model


def _restore_optimizer(model: DoubleDQN, opt: Any, arrays: dict[str, np.ndarray]) -> None:
    if not isinstance(opt, dict) or not isinstance(opt.get("state"), dict) or \
            not isinstance(opt.get("param_groups"), list):
        raise ModelStateError("optimizer: expected {'state': {...}, 'param_groups': [...]}")
    state: dict[int, dict[str, Any]] = {}
    try:
        for idx, scalars in opt["state"].items():
            state[int(idx)] = dict(scalars)
        for key, arr in arrays.items():
            if key.startswith("optimizer."):
                _, idx, name = key.split(".", 2)
                state.setdefault(int(idx), {})[name] = torch.from_numpy(np.array(arr))
        model.policy.optimizer.load_state_dict({"state": state,
                                                "param_groups": opt["param_groups"]})
    except (ValueError, TypeError, KeyError, RuntimeError) as exc:
        raise ModelStateError(f"optimizer state does not fit the network: {exc}") from None

"""The Gymnasium environment generated from a compiled task (paper §IV-B;
docs/architecture.md, "Environment").

- action a ∈ Discrete(|Σ| + N_r): run controller a (``actions.ActionSet``) for one decision
  period Δ = 1 / ``learning.decision_hz`` (1 s by default), i.e. Δ · rate_hz control steps
  (200 at 200 Hz), stopping early when the goal set is reached;
- observation: ``observation.ObservationMap`` (normalised q, q̇, t, one-hot mode; the t entry
  as ``observe_time`` says, None: the task's ``learning.observe_time``);
- reward −1 per decision; terminated in the goal set (``goal.GoalSet``); truncated once
  t ≥ ``learning.horizon_s`` (60 s by default);
- ``info``: ``mode`` (index) and ``mode_label``, ``t`` (s), the decision's QP events
  (``braked``, ``clipped`` steps), ``min_distance`` (m, smallest collision distance the
  controller saw, inf when no pair was active), ``violation`` (largest hard-row violation of
  the tracked mode, m or rad), ``switches`` (mode switches in the decision), ``is_success``.

``add_obstacle`` makes an obstacle appear for the rest of the episode (its collision rows enter
every controller at once). Resets draw a valid random state in the start mode
(``starts="start"``) or in a random mode (``starts="any"``, for offline data);
``reset(options={"state": State})`` starts from a given state instead, and
``options={"world": World}`` avoids that world's obstacles (a rollout copy mirroring an env
with run-time obstacles). Arguments are checked (``sim.arguments``): an action is a Python or
NumPy integer in range, never a float, bool or string; states, modes, options and obstacles are
refused with a ``ValueError`` before anything changes. Registered as ``reactdsl/Task-v0``:
``gymnasium.make("reactdsl/Task-v0", task="tasks/lever.yaml")``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..compiler import CompiledTask, compile_task
from ..control.controller import Controller
from ..sim import arguments
from ..sim.arguments import ArgumentError
from ..sim.obstacles import add_to_controller, parse_obstacle
from ..sim.safety import violation
from ..sim.simulator import Simulator
from ..sim.state import State
from ..spec.obstacle import Obstacle
from ..world.assemble import World
from .actions import ActionSet
from .goal import GoalSet
from .observation import ObservationMap
from .starts import StartSampler


class TaskEnv(gym.Env[np.ndarray, np.int64]):
    metadata = {"render_modes": []}

    def __init__(self, task: str | Path | CompiledTask, *, actions: ActionSet | None = None,
                 targets_seed: int | None = None, starts: Literal["start", "any"] = "start",
                 build_dir: str | Path | None = None, solver: str | None = None,
                 render_mode: None = None, observe_time: bool | None = None):
        compiled = task if isinstance(task, CompiledTask) else compile_task(task, build_dir)
        self.compiled = compiled
        learning = compiled.task.learning
        seed = learning.seed if targets_seed is None else targets_seed
        self.actions = actions if actions is not None else ActionSet.from_task(compiled, seed)
        if actions is not None and actions.configs.shape[1:] != (compiled.world.nq,):
            raise ValueError(f"the action set's targets have {actions.configs.shape[1]} "
                             f"coordinates, the task has {compiled.world.nq}")
        if starts not in ("start", "any"):
            raise ValueError(f"starts must be 'start' or 'any', not {starts!r}")
        self.starts = starts
        self.obs_map = ObservationMap(compiled, learning.horizon_s, observe_time)
        self.goal = GoalSet(compiled)
        self.horizon = learning.horizon_s
        self.controller = Controller(compiled, solver=solver)
        self.steps_per_decision = max(1, round(compiled.task.controller.rate_hz
                                               / learning.decision_hz))
        self.observation_space = self.obs_map.space
        self.action_space = spaces.Discrete(len(self.actions))
        self.render_mode = render_mode
        self._sampler: StartSampler | None = None
        self.sim: Simulator | None = None
        self.recorder: list[tuple[float, np.ndarray, np.ndarray, int]] | None = None
        """Set to a list to record (t, q, q̇, mode) after every control step."""
        self.world = compiled.world
        """The world the controllers avoid (the task's plus run-time obstacles)."""
        self.obstacles_added: tuple[Obstacle, ...] | None = ()
        """The run-time obstacles of ``world``, in order (``add_obstacle``); None once it
        avoids a world given whole (``use_world``, ``reset``'s option), whose obstacles it
        does not know."""

    @property
    def sampler(self) -> StartSampler:
        if self._sampler is None:
            self._sampler = StartSampler(self.compiled)
        return self._sampler

    @property
    def state(self) -> State:
        if self.sim is None:
            raise RuntimeError("call reset() first")
        return self.sim.state

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        options = self._check_options(options)
        super().reset(seed=seed)
        if "state" in options:
            state = options["state"]
        elif self.starts == "any" and options.get("mode") is None:
            state = self.sampler.sample_any(self.np_random)
        else:
            state = self.sampler.sample(self.np_random, options.get("mode"))
        # run-time obstacles end with the episode, unless options["world"] says otherwise
        self.use_world(options.get("world", self.compiled.world))
        self.controller.reset()
        self.sim = Simulator(self.compiled, self.controller, state)
        self.sim.world = self.world
        return self.observe(), self._info(0, 0, 0, np.inf)

    def _check_options(self, options: Any) -> dict[str, Any]:
        """``reset``'s options, checked: known keys, a valid state or mode, a World."""
        if options is None:
            return {}
        if not isinstance(options, dict):
            raise ArgumentError(f"options must be a dict, got {type(options).__name__}")
        unknown = sorted(set(map(str, options)) - {"state", "mode", "world"})
        if unknown:
            raise ArgumentError(f"unknown reset option(s) {unknown}; expected 'state', 'mode'"
                                f" or 'world'")
        out = dict(options)
        if "state" in out:
            out["state"] = arguments.state(self.compiled, out["state"])
        if out.get("mode") is not None:
            out["mode"] = arguments.mode(self.compiled, out["mode"])
        if "world" in out and not isinstance(out["world"], World):
            raise ArgumentError(f"options['world'] must be a reactdsl World, got "
                                f"{type(out['world']).__name__}")
        return out

    def observe(self) -> np.ndarray:
        return self.obs_map(self.state)

    def step(self, action: int | np.integer) -> tuple[np.ndarray, float, bool, bool,
                                                      dict[str, Any]]:
        sim = self.sim
        if sim is None:
            raise RuntimeError("call reset() first")
        target = self.actions.target(arguments.integer("action", action, len(self.actions)))
        braked0, clipped0, switches0 = sim.events.braked, sim.events.clipped, \
            len(sim.events.switches)
        adv = sim.advance(target, self.steps_per_decision, goal=self.goal,
                          record=self.recorder)
        reached, min_d = adv.reached, adv.min_distance
        truncated = not reached and sim.state.t >= self.horizon - 1e-9
        info = self._info(sim.events.braked - braked0, sim.events.clipped - clipped0,
                          len(sim.events.switches) - switches0, min_d)
        info["is_success"] = reached
        return self.observe(), -1.0, reached, truncated, info

    def _info(self, braked: int, clipped: int, switches: int, min_d: float) -> dict[str, Any]:
        s = self.state
        return {"mode": s.mode, "mode_label": self.compiled.graph.modes[s.mode].label,
                "t": s.t, "braked": braked, "clipped": clipped, "switches": switches,
                "min_distance": float(min_d), "violation": violation(self.sim)[0],
                "is_success": self.goal.reached(s)}

    def add_obstacle(self, description: dict[str, Any]) -> None:
        """An obstacle appears for the rest of the episode (task-file syntax); the next
        ``reset`` returns to the task's obstacles."""
        if self.sim is None:
            raise RuntimeError("call reset() first")
        if not isinstance(description, dict | Obstacle):
            raise ArgumentError(f"obstacle must be a mapping in task-file syntax, got "
                                f"{type(description).__name__}")
        obstacle = parse_obstacle(description)
        self.sim.add_obstacle(obstacle)
        self.world = self.sim.world
        if self.obstacles_added is not None:
            self.obstacles_added = (*self.obstacles_added, obstacle)

    def use_world(self, world) -> None:
        """Avoid ``world``'s obstacles from now on."""
        if world is not self.world:
            self.world = world
            add_to_controller(self.controller, world)
            self.obstacles_added = () if world is self.compiled.world else None
        if self.sim is not None:
            self.sim.world = world

    def clone_state(self) -> State:
        """A copy of the simulator state (for rollouts: ``reset(options={"state": …})``)."""
        return self.state.copy()

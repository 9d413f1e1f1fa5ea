"""The reactivity protocol: the undisturbed evaluation, then each disturbance, same starts.

Trial i of every run starts from the same valid random state (``default_rng([seed, i])``)
and uses the same policy and decisions. The undisturbed run comes first: its trial
durations time the obstacle and the pushes (uniform in [0.1, 0.9] of it), so they happen
while the robot is working. Each run reports success, execution time, the smallest
true-shape clearance, penetrations, unchecked touching pairs passing through each other and
the largest hard-row violation (``measure``), and how
often the disturbance happened (a drop needs a grasp that lasts ``drop_after_s``; an
episode can end first), with success counted over those trials too.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..evaluate import Evaluation, TrialOptions, evaluate
from . import DisturbSpec


def _stat(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "median": None, "min": None, "max": None}
    return {"mean": float(np.mean(values)), "median": float(np.median(values)),
            "min": float(np.min(values)), "max": float(np.max(values))}


def summarise(ev: Evaluation, kind: str) -> dict[str, Any]:
    """The protocol's figures of one run (``kind``: 'none' or a disturbance)."""
    trials = ev.trials
    m = [r.extra["measure"] for r in trials]
    out: dict[str, Any] = {
        "disturbance": kind, "trials": len(trials), "success_rate": ev.success_rate,
        "time_s": _stat([r.time_s for r in trials if r.success]),
        "min_clearance_m": float(min(x["min_clearance_m"] for x in m)),
        "episodes_with_penetration": int(sum(x["penetration_steps"] > 0 for x in m)),
        "max_penetration_m": float(max(x["max_penetration_m"] for x in m)),
        "episodes_below_margin": int(sum(x["below_margin_steps"] > 0 for x in m)),
        "max_violation": float(max(x["max_violation"] for x in m)),
        # unchecked (touching) pairs overlapping: a held part through its support
        "episodes_passing_through": int(sum(x.get("pass_through_steps", 0) > 0 for x in m)),
        "max_contact_depth_m": float(max(x.get("max_contact_depth_m", 0.0) for x in m)),
        "wall_s": ev.wall_s, "workers": ev.workers,
    }
    if kind == "none":
        return out
    d = [r.extra[kind] for r in trials]
    applied = [i for i, x in enumerate(d) if x["applied"]]
    out["applied"] = len(applied)
    out["success_when_applied"] = (float(np.mean([trials[i].success for i in applied]))
                                   if applied else None)
    if kind == "drop":
        gaps = [x["drop_to_regrasp_s"] for x in d if x["drop_to_regrasp_s"] is not None]
        out["regrasped"] = len(gaps)
        out["drop_to_regrasp_s"] = _stat(gaps)
    elif kind == "obstacle":
        # on a held part's path the sphere can block the only way to the goal (a lever's arc)
        held = [i for i in applied if d[i]["while_holding"]]
        out["applied_while_holding"] = len(held)
        out["success_when_applied_while_holding"] = (
            float(np.mean([trials[i].success for i in held])) if held else None)
        free = [i for i in applied if not d[i]["while_holding"]]
        out["success_when_applied_free"] = (
            float(np.mean([trials[i].success for i in free])) if free else None)
        # clear_path: candidates refused because they blocked a forced path to the goal
        out["trials_with_path_rejections"] = int(sum(x.get("rejected_on_path", 0) > 0
                                                     for x in d))
        out["never_placed_because_blocked"] = int(sum(
            not x["applied"] and x.get("rejected_on_path", 0) > 0 for x in d))
    elif kind == "push":
        out["pushes"] = int(sum(x["applied"] for x in d))
        out["applied"] = int(sum(x["applied"] > 0 for x in d))
        hit = [i for i, x in enumerate(d) if x["applied"] > 0]
        out["success_when_applied"] = (float(np.mean([trials[i].success for i in hit]))
                                       if hit else None)
    return out


def run_protocol(task: str | Path, policy: str | Path, kinds: list[str], *, trials: int,
                 seed: int = 0, rollout=None, workers: int | None = None,
                 spec: DisturbSpec | None = None, html_failures: Path | None = None,
                 progress: bool = True, say=print, rollout_workers: int = 1,
                 report: Path | None = None) -> dict[str, Any]:
    """{'undisturbed': figures, <kind>: figures, ...} and each run's trials; ``report``: the
    report's path, beside which each run keeps a journal (``learn.journal``; removed once
    the report is written, by the caller)."""
    from ..journal import journal_path

    def book(kind: str) -> Path | None:
        return None if report is None else journal_path(report, kind)

    base_spec = spec or DisturbSpec()
    html = None if html_failures is None else str(html_failures)
    say("undisturbed")
    base = evaluate(task, policy, trials=trials, seed=seed, rollout=rollout, workers=workers,
                    progress=progress, rollout_workers=rollout_workers,
                    options=[TrialOptions(DisturbSpec("none"), 60.0, html)] * trials,
                    journal=book("undisturbed"), say=say)
    refs = [r.time_s for r in base.trials]
    runs = {"undisturbed": summarise(base, "none")}
    per_trial = {"undisturbed": [r.to_json() for r in base.trials]}
    for kind in kinds:
        say(kind)
        s = replace(base_spec, kind=kind)
        ev = evaluate(task, policy, trials=trials, seed=seed, rollout=rollout, workers=workers,
                      progress=progress, rollout_workers=rollout_workers,
                      options=[TrialOptions(s, refs[i], html) for i in range(trials)],
                      journal=book(kind), say=say)
        runs[kind] = summarise(ev, kind)
        per_trial[kind] = [r.to_json() for r in ev.trials]
    return {"task": str(task), "policy": str(policy), "seed": seed, "trials": trials,
            "rollout": base.rollout, "settings": {
                "drop_after_s": base_spec.drop_after_s,
                "obstacle_radius_m": base_spec.obstacle_radius,
                "obstacle_placement": base_spec.obstacle_placement,
                "pushes": base_spec.pushes}, "summary": runs, "per_trial": per_trial}

"""Probe the failures of an evaluation where they got stuck: rank and force the switches that
lead on towards the goal.

For every failed trial of an evaluation report (``reactdsl evaluate``'s JSON, with the modes
and actions of every decision), the episode is replayed: the same start (trial i of seed s:
``rng([s, i])`` of the start-mode sampler) and the recorded actions up to ``--last``
decisions before its end, where the stuck part began. The replay is checked against the
record (the modes it passes through must be the record's, in order; a diverging replay is
reported and skipped). From that state, for the tracked mode σ:

- the candidates are σ's neighbours one transition closer to the goal modes (breadth-first
  distance in the mode graph);
- reported per candidate: its rank in the greedy Q(s, ·) (1 = argmax over the allowed
  actions), and whether, forced for up to ``--decisions`` decisions, it switches the mode
  (and in how many decisions);
- and the policy's own choice there: greedy, and with the roll-out of the evaluation
  (``learning.rollout`` as recorded in the report), with the roll-out scores G(a).

This tells a controller that does not switch from there (forced, no switch) from a ranking
or a roll-out that does not try it (forced, it switches). With ``--detours R1,R2,..``, a
candidate that does not switch is tried again after a detour: each random-target controller
for R decisions, then the candidate for up to ``--decisions``; the detours after which it
switches are listed (random target, R, decisions to the switch). Prints JSON (and writes it with
``--out``)::

    python benchmarks/stuck_probe.py tasks/pr2.yaml RUN/evaluation-seed0.json \
        [--policy RUN/policy.zip] [--last 10] [--decisions 10] [--detours 1,3] [--out F]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np


def rank(q: np.ndarray, action: int) -> int | None:
    """1-based rank of ``action`` in Q (None where the mask forbids it)."""
    if not np.isfinite(q[action]):
        return None
    return int(np.sum(q > q[action])) + 1


def forced(env, state, action: int, decisions: int, mode: int) -> int | None:
    """Decisions until ``action``, run from ``state``, leaves ``mode`` (None: not within
    ``decisions``)."""
    env.reset(options={"state": state})
    for n in range(decisions):
        env.step(action)
        if int(env.state.mode) != mode:
            return n + 1
    return None


def detours(env, state, action: int, decisions: int, mode: int,
            lengths: tuple[int, ...]) -> list[dict]:
    """The random-target detours (target held for R decisions, still in ``mode``) after
    which ``action`` switches within ``decisions``."""
    found = []
    for j in range(env.actions.n_modes, len(env.actions)):
        for r in lengths:
            env.reset(options={"state": state})
            for _ in range(r):
                env.step(j)
            if int(env.state.mode) != mode:
                continue
            n = forced(env, env.clone_state(), action, decisions, mode)
            if n is not None:
                found.append({"target": j - env.actions.n_modes, "for": r, "switched_in": n})
    return found


def probe_trial(env, policy, decider, graph, dist, trial: dict, i: int, seed: int,
                last: int, decisions: int, lengths: tuple[int, ...] = ()) -> dict:
    """One failed trial: replayed, checked, then its candidates ranked and forced. ``dist``:
    mode switches to the nearest goal mode (``plan.goal_distances``); ``decider``: the
    evaluation's roll-out."""
    actions = trial["actions"]
    k = max(0, len(actions) - last)
    start = env.sampler.sample(np.random.default_rng([seed, i]))
    obs, info = env.reset(options={"state": start})
    trail = [info["mode_label"]]
    for a in actions[:k]:
        obs, _, _, _, info = env.step(a)
        if info["mode_label"] != trail[-1]:
            trail.append(info["mode_label"])
    if trail != trial["modes"][:len(trail)]:
        return {"trial": i, "replay": "diverged", "modes": trail}
    state = env.clone_state()
    mode = int(state.mode)
    q = np.asarray(policy.masked_q(obs), dtype=float)
    rolled = decider.decide(obs)
    out = {"trial": i, "t_s": float(state.t), "mode": graph.modes[mode].label,
           "mode_index": mode,
           "stay_rank": rank(q, mode), "greedy": int(np.argmax(q)),
           "rollout_choice": int(rolled.action),
           "rollout_scores": {str(a): round(g, 3) for a, g in rolled.scores.items()},
           "q_top": [round(float(v), 3) for v in np.sort(q[np.isfinite(q)])[::-1][:3]],
           "candidates": []}
    closer = [n for n in graph.neighbours(mode) if n in dist and dist[n] < dist.get(mode, 0)]
    for c in closer:
        switched = forced(env, state, c, decisions, mode)
        row = {"action": int(c), "rank": rank(q, c), "switched_in": switched,
               "to": graph.modes[int(env.state.mode)].label if switched else None}
        if switched is None and lengths:
            row["detours"] = detours(env, state, c, decisions, mode, lengths)
        out["candidates"].append(row)
    return out


def summarise(rows: list[dict]) -> dict:
    """Counts per (stuck mode, candidate): ranked first, and switched when forced."""
    table: Counter = Counter()
    detoured = Counter()
    for r in rows:
        for c in r.get("candidates", []):
            table[(r["mode_index"], c["action"], c["rank"] == 1, c["switched_in"] is not None)] += 1
            if "detours" in c:
                detoured[bool(c["detours"])] += 1
    return {"probed": sum("candidates" in r for r in rows),
            "stalled_candidates_tried_with_detours": sum(detoured.values()),
            "switched_after_a_detour": detoured[True],
            "diverged": sum(r.get("replay") == "diverged" for r in rows),
            "rollout_chose_stay": sum(r.get("rollout_choice") == r.get("mode_index")
                                      for r in rows),
            "by_mode_and_candidate": [
                {"mode": m, "action": a, "ranked_first": first, "switched": sw, "trials": n}
                for (m, a, first, sw), n in sorted(table.items())]}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("task", type=Path)
    p.add_argument("evaluation", type=Path, help="a report of 'reactdsl evaluate'")
    p.add_argument("--policy", type=Path, help="[default: the report's policy]")
    p.add_argument("--last", type=int, default=10, help="decisions before the end that the "
                   "probe starts at")
    p.add_argument("--decisions", type=int, default=10, help="how long a candidate is forced")
    p.add_argument("--detours", default="", help="comma-separated decisions R: retry a "
                   "candidate that does not switch after each random target held for R "
                   "decisions [default: none]")
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)

    from reactdsl.compiler import compile_task
    from reactdsl.env.task_env import TaskEnv
    from reactdsl.learn.policy import Decider, Policy, PolicyError, RolloutConfig, parse_detours
    from reactdsl.plan import goal_distances

    try:
        lengths = parse_detours(args.detours) if args.detours.strip() else ()
    except ValueError as e:
        print(f"error: --detours: {e}", file=sys.stderr)
        return 2
    try:
        report = json.loads(args.evaluation.read_text())
        summary, trials = report["summary"], report["trials"]
        seed = int(summary["seed"])
        cfg = summary.get("rollout_config") or {}
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"error: {args.evaluation}: not an evaluation report ({e})", file=sys.stderr)
        return 2
    compiled = compile_task(args.task)
    try:
        pol = Policy.load(args.policy or summary["policy"], compiled)
    except (OSError, PolicyError) as e:
        print(f"error: policy: {e}", file=sys.stderr)
        return 2
    env = TaskEnv(compiled, actions=pol.actions, observe_time=pol.observes_time)
    rollout = Decider(pol, env, RolloutConfig.from_spec(
        compiled.task.learning, actions=cfg.get("actions"), steps=cfg.get("steps"),
        avoid_repeats=cfg.get("avoid_repeats"), standstill=cfg.get("standstill", 0.0),
        detours=tuple(cfg.get("detours", ()))))
    graph, dist = compiled.graph, goal_distances(compiled)
    rows = [probe_trial(env, pol, rollout, graph, dist, t, i, seed, args.last,
                        args.decisions, lengths)
            for i, t in enumerate(trials) if not t["success"]]
    result = {"task": str(args.task), "evaluation": str(args.evaluation), "last": args.last,
              "decisions": args.decisions, "detours": list(lengths),
              "summary": summarise(rows), "trials": rows}
    text = json.dumps(result, indent=1)
    if args.out:
        tmp = args.out.with_suffix(args.out.suffix + ".tmp")
        tmp.write_text(text)
        tmp.replace(args.out)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

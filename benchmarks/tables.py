"""The paper's protocol (§V-B) as one command: Tables I and II for the benchmarks.

Per task: K policies trained with seeds 0..K−1 (random targets, data and initial weights all
change with the seed; ``reactdsl train --preset P --seed s``), each evaluated from the same
``--trials`` valid random starts of the start mode (trial i: ``rng([seed, i])``, ``--seed``)
with roll-out on and the task's horizon (60 s); then the constraint planner (``reactdsl
evaluate --planner``) over the same starts. Reported per task: max / median / mean / min
success rate and mean execution time over the K policies, back-and-forth switches per
episode, the planner's success, execution time, planning time and planning + execution.

    .venv/bin/python benchmarks/tables.py [TASK ...] [--k 10] [--trials 100] [--preset quick]
        [--planner-budget-s 60] [--out benchmarks/results] [--workers N]

``--kept-only`` builds the tables from the JSON files already under ``--out`` (the committed
ones: ``policy-seed<s>.json`` for s < K, ``policy-seed<s>-masked.json`` with ``--action-mask
reachable``, ``…-untimed.json`` for policies without t in the observation (``--observe-time
auto`` or ``never``; by default t is observed, as in the paper), ``…-standstill`` and
``…-detours1-3`` for the roll-out's standstills and detours (``learning.rollout``; on by
default since session 12, so ``--standstill 0 --detours none`` finds the earlier reports of
the paper's roll-out), ``planner.json`` or ``planner-evaluation.json``)
without training, evaluating or planning anything; K is then the number of policy files
found, which may be fewer than ``--k``.

Resumable: every finished policy (``policy.zip``), policy evaluation
(``OUT/<task>/policy-seed<s>.json``), trial of an unfinished evaluation (its journal
``….json.partial.jsonl``, ``learn.journal``) and planner trial (``OUT/<task>/planner.json``,
written after every trial) is kept and not redone when the command runs again. Progress goes to
stderr; the tables (Markdown) to stdout and, with every figure, to ``OUT/tables.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TASKS = ("dual", "delta", "pr2")


def say(msg: str) -> None:
    print(f"[tables {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def _write(path: Path, data: dict) -> None:
    from reactdsl.files import atomic_write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(data, indent=1) + "\n")


class RecipeMismatch(ValueError):
    """A kept policy or evaluation was made with another recipe than the one asked for."""


def _check_recipe(where: Path, kept: dict | None, wanted: dict) -> None:
    """Refuse a kept ``train.preset`` (the recipe as applied) that differs from ``wanted``:
    the run folders and report names do not encode episodes or epochs, so keeping it would
    put another recipe's policy in the table."""
    if kept is None:
        return
    # the observation is compared as what it resolves to (_check_time): 'auto' and 'always'
    # are the same where a frame moves, and files before the setting existed lack it
    differ = sorted(k for k in wanted.keys() | kept.keys() if k != "observe_time"
                    and json.dumps(kept.get(k)) != json.dumps(wanted.get(k)))
    if differ:
        what = ", ".join(f"{k} {kept.get(k)!r}, asked {wanted.get(k)!r}" for k in differ)
        raise RecipeMismatch(f"{where} was made with another recipe ({what}); give the same "
                             "options as that run, or another --out / --runs")


def _check_time(where: Path, kept: bool, timed: bool) -> None:
    """Refuse a kept policy or report whose observation has (or lacks) t where the asked one
    does not (``env.observation``)."""
    if kept != timed:
        raise RecipeMismatch(f"{where} was made {'with' if kept else 'without'} t in the "
                             f"observation, asked {'with' if timed else 'without'}; give "
                             f"--observe-time {'always' if kept else 'never'}, or another "
                             "--out / --runs")


def _check_revision(where: Path, revision: object, world) -> None:
    """Refuse a kept policy whose data older controllers made, where a change since then
    reaches this task (``control.revision.same_results``): its transitions are not this
    revision's. It is never deleted; the user trains again elsewhere."""
    from reactdsl.control.revision import CONTROLLER_REVISION, same_results

    if not same_results(revision, world):
        raise RecipeMismatch(f"{where} was trained on data of controller revision {revision}, "
                             f"whose results on this task revision {CONTROLLER_REVISION} "
                             "changed; train again in another --runs folder")


def _revision(data: dict) -> object:
    """The controller revision a kept report or run was made with (None: unknown)."""
    return data.get("controller_revision", (data.get("summary") or {}).get(
        "controller_revision"))


def _rollout_tag(rollout) -> str:
    """'-standstill' and '-detours1-3' for the roll-out's options beyond the paper's."""
    if not rollout.enabled:
        return ""
    return (("-standstill" if rollout.standstill > 0 else "")
            + (f"-detours{'-'.join(map(str, rollout.detours))}" if rollout.detours else ""))


def _check_rollout(where: Path, kept: dict | None, wanted: dict) -> None:
    """Refuse a kept report whose roll-out differs from the one asked for (reports from
    before the roll-out was recorded are taken as they are)."""
    if kept is not None and kept != wanted:
        raise RecipeMismatch(f"{where} was evaluated with another roll-out ({kept}, asked "
                             f"{wanted}); give the same roll-out options, or another --out")


def _adopted(run: Path, args, rollout, world) -> dict | None:
    """A report ``reactdsl evaluate`` left beside the policy (``evaluation-seed<N>*.json``:
    the default name, or one given with ``-o``) if it is the evaluation this protocol would
    make: of ``run/policy.zip`` and written after it, from the same starts (trials, seed),
    with the same roll-out, by controllers that give this revision's results on ``world``
    (``control.revision.same_results``); else None."""
    for path in sorted(run.glob(f"evaluation-seed{args.seed}*.json")):
        data = _same_evaluation(path, run / "policy.zip", args, rollout, world)
        if data is not None:
            return data
    return None


def _same_evaluation(path: Path, policy: Path, args, rollout, world) -> dict | None:
    from reactdsl.control.revision import same_results

    try:
        data = json.loads(path.read_text())
        s = data["summary"]
        same = (Path(s["policy"]).resolve() == policy.resolve()
                and path.stat().st_mtime >= policy.stat().st_mtime
                and (s["trials"], s["seed"], s["rollout"]) == (args.trials, args.seed,
                                                               args.rollout)
                and s.get("rollout_config") == rollout.to_json()
                and same_results(s.get("controller_revision"), world))
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return data if same else None


def policy_runs(task: Path, args, out: Path) -> list[dict]:
    """Train (or keep) and evaluate (or keep) the K policies; their summaries."""
    from dataclasses import replace

    from reactdsl.compiler import compile_task
    from reactdsl.control.revision import same_results
    from reactdsl.env.observation import observes_time
    from reactdsl.learn.evaluate import evaluate
    from reactdsl.learn.journal import journal_path
    from reactdsl.learn.policy import Policy, RolloutConfig
    from reactdsl.learn.train import PRESETS, default_out_dir, train

    compiled = compile_task(task)
    overrides = {k: v for k, v in (("episodes", args.episodes), ("epochs", args.epochs),
                                   ("max_steps", args.max_steps)) if v is not None}
    masked = args.action_mask == "reachable"
    if masked:
        overrides["action_mask"] = "reachable"
    if args.observe_time is not None:
        overrides["observe_time"] = args.observe_time
    timed = observes_time(compiled, args.observe_time)
    # masked policies and those without t in the observation, and their reports, sit beside
    # the paper's kind, never in their place
    tag = ("-masked" if masked else "") + ("" if timed else "-untimed")
    rollout = RolloutConfig.from_spec(compiled.task.learning, enabled=args.rollout,
                                      standstill=args.standstill, detours=args.detours)
    # a roll-out beyond the paper's gets reports of its own (the policies are the same)
    rtag = _rollout_tag(rollout)
    # the recipe as train() applies it (preset, the task's learning block, the overrides)
    wanted = json.loads(json.dumps(
        replace(PRESETS[args.preset].for_task(compiled.task), **overrides).to_json()))
    summaries = []
    for s in range(args.k):
        report = out / f"policy-seed{s}{tag}{rtag}.json"
        kept = json.loads(report.read_text())["summary"] if report.is_file() else None
        stale = kept is not None and not same_results(kept.get("controller_revision"),
                                                      compiled.world)
        if stale and not args.kept_only:
            say(f"{task.stem}: policy seed {s}: {report} was made by controller revision "
                f"{kept.get('controller_revision')}, whose results on this task changed: "
                "made again")
            kept = None
        if kept is not None and (kept["seed"], kept["trials"]) == (args.seed, args.trials):
            if stale:
                say(f"{task.stem}: policy seed {s}: kept as it is, but made by controller "
                    f"revision {kept.get('controller_revision')} (--kept-only)")
            _check_recipe(report, (kept.get("train") or {}).get("preset"), wanted)
            _check_time(report, (kept.get("train") or {}).get("observe_time", True), timed)
            _check_rollout(report, kept.get("rollout_config"), rollout.to_json())
            say(f"{task.stem}: policy seed {s}: evaluation kept ({report})")
            summaries.append(kept)
            continue
        if args.kept_only:
            say(f"{task.stem}: policy seed {s}: no evaluation of {args.trials} trials at "
                f"seed {args.seed} in {report}; left out (--kept-only)")
            continue
        run = (args.runs / task.stem / f"policy-seed{s}-{args.preset}{tag}" if args.runs
               else default_out_dir(compiled, s, args.preset + tag))
        train_json = run / "train.json"
        if (run / "policy.zip").is_file() and train_json.is_file():
            _check_recipe(run, json.loads(train_json.read_text()).get("preset"), wanted)
            # the policy file says what it observes (older train.json files do not)
            _check_time(run, Policy.load(run / "policy.zip").observes_time, timed)
            meta = run / "data" / "metadata.json"
            if meta.is_file():
                _check_revision(run, json.loads(meta.read_text()).get("controller"),
                                compiled.world)
            say(f"{task.stem}: policy seed {s}: trained policy kept ({run})")
        else:
            say(f"{task.stem}: policy seed {s}: training ({args.preset}) -> {run}")
            train(task, out_dir=run, seed=s, preset=PRESETS[args.preset], overrides=overrides,
                  workers=args.workers, progress=not args.quiet, say=say)
        trained = json.loads(train_json.read_text())
        data = _adopted(run, args, rollout, compiled.world)
        if data is not None:
            say(f"{task.stem}: policy seed {s}: evaluation by 'reactdsl evaluate' adopted "
                f"({run})")
        else:
            say(f"{task.stem}: policy seed {s}: evaluating {args.trials} starts "
                f"(rollout {'on' if args.rollout else 'off'})")
            # a stopped protocol resumes mid-evaluation too (learn.journal)
            data = evaluate(task, run / "policy.zip", trials=args.trials, seed=args.seed,
                            rollout=rollout, workers=args.workers, progress=not args.quiet,
                            journal=journal_path(report), say=say).to_json()
        data["summary"]["train"] = {k: trained[k] for k in
                                    ("transitions", "episodes", "data_s", "train_s", "epochs")}
        data["summary"]["train"]["preset"] = trained.get("preset")
        data["summary"]["train"]["action_mask"] = args.action_mask
        # files from before t could be left out have no such key and all observed t
        data["summary"]["train"]["observe_time"] = timed
        _write(report, data)
        journal_path(report).unlink(missing_ok=True)
        say(f"{task.stem}: policy seed {s}: success "
            f"{100 * data['summary']['success_rate']:.0f} %")
        summaries.append(data["summary"])
    return summaries


def planner_run(task: Path, args, out: Path) -> dict:
    from reactdsl.compiler import compile_task
    from reactdsl.control.revision import CONTROLLER_REVISION, same_results
    from reactdsl.plan import PlannerConfig
    from reactdsl.plan.protocol import PlannerTrial, evaluate_planner

    path = out / "planner.json"
    n = args.planner_trials or args.trials
    if args.kept_only:
        for kept in (path, out / "planner-evaluation.json"):
            if kept.is_file():
                say(f"{task.stem}: planner: kept ({kept})")
                return json.loads(kept.read_text()).get("summary", {})
        say(f"{task.stem}: planner: no kept run in {out}; left out (--kept-only)")
        return {}
    done: list[PlannerTrial] = []
    if path.is_file():
        old = json.loads(path.read_text())
        same = same_results(_revision(old), compile_task(task).world)
        if not same:
            say(f"{task.stem}: planner: {path} was made by controller revision "
                f"{_revision(old)}, whose results on this task changed: planned again")
        elif (old.get("budget_s"), old.get("seed", 0)) == (args.planner_budget_s, args.seed):
            done = [PlannerTrial(**t) for t in old["trials"]][:n]
    if len(done) >= n:
        say(f"{task.stem}: planner: {len(done)} trials kept ({path})")
        kept_summary = old.get("summary") or {}
        if kept_summary.get("trials") == n:
            # as it was: its wall time is the run's, not this check's
            return kept_summary
    else:
        say(f"{task.stem}: planner: trials {len(done)}..{n - 1} "
            f"(budget {args.planner_budget_s:g} s)")
    trials = list(done)

    def keep(i: int, trial: PlannerTrial) -> None:
        if i >= len(trials):
            trials.append(trial)
        _write(path, {"budget_s": args.planner_budget_s, "seed": args.seed,
                      "controller_revision": CONTROLLER_REVISION,
                      "trials": [t.__dict__ for t in trials]})

    cfg = PlannerConfig(budget_s=args.planner_budget_s,
                        **({"max_nodes": args.planner_nodes} if args.planner_nodes else {}))
    ev = evaluate_planner(task, trials=n, seed=args.seed, config=cfg,
                          workers=args.workers,
                          progress=not args.quiet, on_trial=keep, done=done)
    summary = ev.summary()
    _write(path, {"budget_s": args.planner_budget_s, "seed": args.seed,
                  "controller_revision": CONTROLLER_REVISION, "summary": summary,
                  "trials": [t.__dict__ for t in ev.trials]})
    return summary


def _stats(xs: list[float]) -> dict | None:
    xs = [x for x in xs if x is not None]
    if not xs:
        return None
    return {"max": max(xs), "median": statistics.median(xs), "mean": statistics.fmean(xs),
            "min": min(xs)}


def _preset_name(summary: dict, default: str) -> str:
    """The preset a policy was trained with (its evaluation's ``train.preset``), with its
    episodes and epochs where they differ from the named preset's, and ", masked" for the
    reachable-action mask."""
    from reactdsl.learn.train import PRESETS

    train = summary.get("train") or {}
    preset = train.get("preset")
    name = str(preset["name"]) if isinstance(preset, dict) and preset.get("name") else default
    named = PRESETS.get(name)
    if isinstance(preset, dict) and named is not None:
        for key in ("episodes", "epochs"):
            if preset.get(key) is not None and preset.get(key) != getattr(named, key):
                name += f", {preset[key]} {key}"
    roll = summary.get("rollout_config") or {}
    return name + (", masked" if train.get("action_mask") == "reachable" else "") + \
        ("" if train.get("observe_time", True) else ", t not observed") + \
        (f", standstill {roll['standstill']:g}" if roll.get("standstill") else "") + \
        (f", detours {','.join(map(str, roll['detours']))}" if roll.get("detours") else "")


def table(rows: dict[str, dict]) -> str:
    """Tables I and II as Markdown, one column per task (K and the preset in its head)."""
    names = list(rows)
    heads = [f"{n} (K = {rows[n]['k']}, {rows[n]['preset']})" for n in names]
    f_pct = (lambda v: "-" if v is None else f"{100 * v:.1f} %")  # noqa: E731
    f_s = (lambda v: "-" if v is None else f"{v:.2f}")  # noqa: E731
    head = "| | " + " | ".join(heads) + " |\n|---|" + "---|" * len(names) + "\n"
    out = ["Table I: success rate (K policies, roll-out on; constraint planner)\n", head]
    for k in ("max", "median", "mean", "min"):
        out.append(f"| policies {k} | " + " | ".join(
            f_pct((rows[n]["success"] or {}).get(k)) for n in names) + " |\n")
    def f_plan(n: str) -> str:
        pl = rows[n]["planner"]
        if pl.get("success_rate") is None:
            return "-"
        starts = pl.get("trials")
        return f_pct(pl["success_rate"]) + (
            f" ({starts} starts)" if starts not in (None, rows[n]["trials"]) else "")

    out.append("| constraint planner | " + " | ".join(f_plan(n) for n in names) + " |\n")
    out.append("\nTable II: mean execution time (s) of the successful episodes\n\n" + head)
    for k in ("max", "median", "mean", "min"):
        out.append(f"| policies {k} | " + " | ".join(
            f_s((rows[n]["execution_time_s"] or {}).get(k)) for n in names) + " |\n")
    for key, label in (("execution_time_s", "planner execution"),
                       ("planning_time_s", "planner planning (wall)"),
                       ("planning_cpu_s", "planner planning (CPU s)"),
                       ("planning_plus_execution_s", "planner planning + execution")):
        out.append(f"| {label} | " + " | ".join(
            f_s(rows[n]["planner"].get(key)) for n in names) + " |\n")
    out.append("| back-and-forth switches per episode (policies, mean) | " + " | ".join(
        f_s(rows[n]["back_and_forth_per_episode"]) for n in names) + " |\n")
    return "".join(out)


def _detour_list(text: str) -> tuple[int, ...]:
    from reactdsl.learn.policy import parse_detours

    try:
        return parse_detours(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def main(argv: list[str] | None = None) -> int:
    from reactdsl.env.action_mask import MASKS
    from reactdsl.learn.train import PRESETS

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("tasks", nargs="*", default=list(DEFAULT_TASKS),
                   help="task names under tasks/ or YAML paths [default: dual delta pr2]")
    p.add_argument("--k", type=int, default=10, help="policies per task (seeds 0..K-1)")
    p.add_argument("--trials", type=int, default=100, help="random starts per evaluation")
    p.add_argument("--seed", type=int, default=0, help="seed of the starts (trial i: "
                   "rng([seed, i]), the same for every policy and the planner)")
    p.add_argument("--preset", default="quick", choices=sorted(PRESETS))
    p.add_argument("--episodes", type=int, help="override the preset's data episodes")
    p.add_argument("--epochs", type=int, help="override the preset's epochs")
    p.add_argument("--max-steps", type=int, help="override the preset's decisions per episode")
    p.add_argument("--action-mask", default="none", choices=MASKS,
                   help="learning.action_mask of the policies (reachable: policy-seed<s>-"
                   "masked.json and run folders ending in -masked)")
    p.add_argument("--observe-time", choices=("auto", "always", "never"),
                   help="learning.observe_time of the policies (without t: policy-seed<s>"
                   "[-masked]-untimed.json and run folders ending in -untimed) [default: the "
                   "task's]")
    p.add_argument("--rollout", action=argparse.BooleanOptionalAction, default=True)
    p.add_argument("--standstill", type=float, help="learning.rollout.standstill of the "
                   "evaluations (reports policy-seed<s>…-standstill.json) [default: the "
                   "task's]")
    p.add_argument("--detours", type=_detour_list, help="learning.rollout.detours, e.g. 1,3 "
                   "(reports …-detours1-3.json); 'none': off [default: the task's]")
    p.add_argument("--planner", action=argparse.BooleanOptionalAction, default=True)
    p.add_argument("--planner-budget-s", type=float, default=60.0)
    p.add_argument("--planner-nodes", type=int, help="node budget of each plan")
    p.add_argument("--planner-trials", type=int, help="the planner's starts (the first N of "
                   "the policies' starts) [default: --trials]")
    p.add_argument("--workers", type=int, help="worker processes [default: all cores]")
    p.add_argument("--runs", type=Path, help="where policies are trained "
                   "[default: build/<task>/policy-seed<s>-<preset>]")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--kept-only", action="store_true", help="only the evaluations and planner "
                   "runs already under --out (train, evaluate and plan nothing)")
    args = p.parse_args(argv)
    if args.k < 1 or args.trials < 1:
        p.error("--k and --trials must be at least 1")
    rows: dict[str, dict] = {}
    for name in args.tasks:
        task = Path(name) if name.endswith((".yaml", ".yml")) else ROOT / "tasks" / f"{name}.yaml"
        if not task.is_file():
            p.error(f"no task file {task}")
        out = args.out / task.stem
        try:
            pols = policy_runs(task, args, out)
        except RecipeMismatch as e:
            p.error(str(e))
        planner = planner_run(task, args, out) if args.planner else {}
        presets = sorted({_preset_name(s, args.preset) for s in pols}) or [args.preset]
        rows[task.stem] = {
            "k": len(pols), "trials": args.trials, "preset": ", ".join(presets),
            "success": _stats([s["success_rate"] for s in pols]),
            "execution_time_s": _stats([s["time_s"]["mean"] for s in pols]),
            "back_and_forth_per_episode": statistics.fmean(
                s["back_and_forth_per_episode"] for s in pols) if pols else None,
            "train_s": _stats([s["train"]["data_s"] + s["train"]["train_s"] for s in pols
                               if "train" in s]),
            "policies": pols, "planner": planner,
        }
    merged_path = args.out / "tables.json"   # earlier runs' tasks stay in it
    merged = json.loads(merged_path.read_text()) if merged_path.is_file() else {}
    merged.update(rows)
    _write(merged_path, merged)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())

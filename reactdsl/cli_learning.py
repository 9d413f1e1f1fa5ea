"""The learning commands of the ``reactdsl`` command line: train, run, evaluate."""

from __future__ import annotations

import json
from contextlib import contextmanager
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from .cli import EXIT_INVALID, app, err, out, output_folder, user_errors
from .files import atomic_write_text

if TYPE_CHECKING:
    from .compiler import CompiledTask
    from .learn.policy import RolloutConfig


class Executor(StrEnum):
    local = "local"
    ray = "ray"


class Disturb(StrEnum):
    drop = "drop"
    obstacle = "obstacle"
    push = "push"


class ObstaclePlacement(StrEnum):
    clear_path = "clear-path"
    ahead = "ahead"


class ActionMaskChoice(StrEnum):
    none = "none"
    reachable = "reachable"


class ObserveTimeChoice(StrEnum):
    auto = "auto"
    always = "always"
    never = "never"


class Meshes(StrEnum):
    collision = "collision"
    visual = "visual"


@contextmanager
def _user_errors(file: Path):
    """Bad input of any kind: a clear message and exit code 2, never a traceback; a Ray
    cluster that is not there or a worker that died: exit code 1."""
    try:
        with user_errors(file):
            yield
    except (typer.Exit, typer.Abort):  # RuntimeErrors in recent typer: not a worker's death
        raise
    except ConnectionError as exc:  # before OSError: no Ray cluster at that address
        err.print(f"{file}: failed: {exc}", markup=False, soft_wrap=True)
        raise typer.Exit(1) from None
    except ValueError as exc:  # data/checkpoint mismatches from the learning pipeline
        err.print(f"{file}: error: {exc}", markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None
    except RuntimeError as exc:  # a worker died
        err.print(f"{file}: failed: {exc}", markup=False, soft_wrap=True)
        raise typer.Exit(1) from None


RUN_ENTRIES = ("data", "checkpoints", "logs", "policy.zip", "train.json")
"""What ``train`` writes into its run folder (``learn.train``)."""


def _run_folder(path: Path | None) -> None:
    """Refuse (exit 2) a ``train -o`` folder that exists, holds files and none of a run's.

    A run folder is missing, empty, or an earlier run's (``train`` resumes it); any other
    folder (``-o .`` in a project) would get data, checkpoints and logs mixed into it."""
    if path is None:
        return
    try:
        entries = sorted(e.name for e in path.iterdir()) if path.is_dir() else []
    except OSError:
        return  # unreadable: creating or writing in it reports the reason
    if not entries or any(e in RUN_ENTRIES for e in entries):
        return
    shown = ", ".join(repr(e) for e in entries[:3]) + (", ..." if len(entries) > 3 else "")
    err.print(f"--output: '{path}' is not a run folder of 'reactdsl train': it holds "
              f"{len(entries)} other file(s) ({shown}); name a new or empty folder, or an "
              f"earlier run's to resume it", markup=False, soft_wrap=True)
    raise typer.Exit(EXIT_INVALID)


Task = Annotated[Path, typer.Argument(help="Task file (YAML).")]
PolicyOpt = Annotated[Path, typer.Option("--policy", "-p", help="Policy file written by "
                                         "'reactdsl train' (policy.zip).")]
RolloutOpt = Annotated[bool, typer.Option(
    "--rollout/--no-rollout", help="Roll out the top actions before deciding (the task's "
    "learning.rollout: top 4 actions x 4 decisions by default).")]
RepeatsOpt = Annotated[bool | None, typer.Option(
    "--avoid-repeats/--allow-repeats", help="Leave out the actions already taken from a "
    "matching earlier state of the episode (breaks cycles of controllers taking turns) "
    "[default: the task's learning.rollout.avoid_repeats].", show_default=False)]
RolloutActionsOpt = Annotated[int | None, typer.Option(
    "--rollout-actions", min=1, help="Roll out this many top actions (k) instead of the "
    "task's learning.rollout.actions.")]
RolloutStepsOpt = Annotated[int | None, typer.Option(
    "--rollout-steps", min=1, help="Roll each out for this many decisions (n) instead of the "
    "task's learning.rollout.steps.")]
StandstillOpt = Annotated[float | None, typer.Option(
    "--standstill", min=0.0, max=1.0, help="Value a roll-out that ends where it began (same "
    "mode, the observation unchanged within this, t aside; no moving frame) by the best "
    "roll-out that moves, not by Q; 0 turns it off [default: the task's "
    "learning.rollout.standstill].", show_default=False)]
DetoursOpt = Annotated[str | None, typer.Option(
    "--detours", help="Comma-separated decisions R: where the best switch does not leave "
    "the mode in its roll-out, also roll out each random target for R decisions, then the "
    "switch; 'none' turns them off [default: the task's learning.rollout.detours].",
    show_default=False)]

RolloutWorkersOpt = Annotated[int, typer.Option(
    "--rollout-workers", min=1, help="Run each decision's roll-outs in this many worker "
    "processes (the same decisions; less wall time per decision where cores are free); the "
    "default 1 runs them in-process.")]


def _detours(text: str | None) -> tuple[int, ...] | None:
    """``--detours``: None (the task's) or ``parse_detours``."""
    if text is None:
        return None
    from .learn.policy import parse_detours

    try:
        return parse_detours(text)
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="'--detours'") from None


@app.command()
def train(
    file: Task,
    quick: Annotated[bool, typer.Option("--quick", help="Alias of --preset quick: finishes in "
                                        "minutes (800 data episodes of <= 15 decisions, 8 "
                                        "random targets, 300 epochs of batch 64 at lr 1e-3).")
                     ] = False,
    preset: Annotated[str | None, typer.Option(
        help="Named settings: 'paper' (§V-A as written: 10^4 episodes of <= 1000 decisions, "
        "repeats 0-10, N_r 20, gamma 0.95, Adam 1e-4, batch 320, 100 epochs), 'quick', or "
        "'bench' (quick with 1000 episodes of <= 30 decisions, repeats 0-5, 150 epochs: "
        "for the benchmarks' chains of 4-6 switches). "
        "Values the task file's learning: block sets explicitly win.")] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of targets, data and network "
                                             "[default: learning.seed].")] = None,
    workers: Annotated[int | None, typer.Option(help="Data-generation workers [default: "
                                                "all cores].")] = None,
    executor: Annotated[Executor, typer.Option(help="Where data is generated: local "
                                               "processes or a Ray cluster.")] = Executor.local,
    address: Annotated[str | None, typer.Option(help="Ray cluster address (with --executor "
                                                "ray) [default: start a local Ray].")] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Run folder: data/, "
                      "checkpoints/, logs/, policy.zip [default: build/<task>/policy-seed<N>]."
                      )] = None,
    episodes: Annotated[int | None, typer.Option(help="Override the number of data "
                                                 "episodes.")] = None,
    epochs: Annotated[int | None, typer.Option(help="Override the number of epochs.")] = None,
    action_mask: Annotated[ActionMaskChoice | None, typer.Option(
        help="Override learning.action_mask: 'reachable' offers in each mode only its own "
        "switch, those to its neighbours and the random targets; 'none' every action (the "
        "paper). A masked run's default folder ends in -masked.")] = None,
    observe_time: Annotated[ObserveTimeChoice | None, typer.Option(
        help="Override learning.observe_time: 'always' puts t in the observation on every task "
        "(the paper, the default), 'auto' only when a frame moves, 'never' nowhere.")] = None,
    tensorboard: Annotated[bool | None, typer.Option(
        "--tensorboard/--no-tensorboard", help="TensorBoard event files in logs/ [default: "
        "when tensorboard is installed].")] = None,
) -> None:
    """Generate offline data and train the switching policy (dueling double DQN).

    Running it again resumes: finished data shards and epochs are kept."""
    from .learn.train import PRESETS, Preset
    from .learn.train import train as run_train

    if quick and preset not in (None, "quick"):
        err.print(f"error: --quick is --preset quick; it contradicts --preset {preset}",
                  markup=False)
        raise typer.Exit(EXIT_INVALID)
    name = "quick" if quick else preset
    if name is not None and name not in PRESETS:
        err.print(f"error: --preset: unknown preset {name!r}; expected one of "
                  f"{', '.join(sorted(PRESETS))}", markup=False)
        raise typer.Exit(EXIT_INVALID)
    chosen = PRESETS[name] if name else Preset()
    overrides = {k: v for k, v in (("episodes", episodes), ("epochs", epochs),
                                   ("action_mask", action_mask and action_mask.value),
                                   ("observe_time", observe_time and observe_time.value))
                 if v is not None}
    output_folder("--output", output)
    _run_folder(output)
    with _user_errors(file):
        res = run_train(file, out_dir=output, seed=seed, workers=workers,
                        executor=executor.value, address=address, preset=chosen,
                        overrides=overrides, tensorboard=tensorboard,
                        say=lambda m: err.print(m, markup=False))
    out.print(f"policy: {res.policy}  ({res.transitions} transitions from {res.episodes} "
              f"episodes in {res.data_s:.0f} s, {res.epochs} epochs in {res.train_s:.0f} s, "
              f"final loss {res.final_loss:.4f})", markup=False, soft_wrap=True)


@app.command()
def run(
    file: Task,
    policy: PolicyOpt,
    seed: Annotated[int, typer.Option(help="Seed of the random start state.")] = 0,
    trial: Annotated[int, typer.Option(min=0, help="Start from the start of evaluate's trial "
                                       "N with the same --seed (rng([seed, N])): a failed "
                                       "trial replayed.")] = 0,
    start: Annotated[Path | None, typer.Option(help="Start state file (YAML: mode, q, qd) "
                                               "instead of a random start.")] = None,
    rollout: RolloutOpt = True,
    rollout_actions: RolloutActionsOpt = None,
    rollout_steps: RolloutStepsOpt = None,
    avoid_repeats: RepeatsOpt = None,
    standstill: StandstillOpt = None,
    detours: DetoursOpt = None,
    rollout_workers: RolloutWorkersOpt = 1,
    trajectory: Annotated[Path | None, typer.Option(
        "--trajectory", "-t", help="Write the trajectory (t, q, qd, mode per control step) "
        "as .npz [default: <policy folder>/run-seed<N>.npz].")] = None,
    plot: Annotated[Path | None, typer.Option(help="Draw the episode (.png or .svg) "
                                              "[default: beside the trajectory].")] = None,
    html: Annotated[Path | None, typer.Option(
        "--html", help="Write a 3D replay: one self-contained HTML file (robot, objects, "
        "obstacles, the animated episode, a timeline of mode and controller); opens offline "
        "in any browser. The timeline and mode-path pictures go beside it.")] = None,
    html_meshes: Annotated[Meshes, typer.Option(
        help="Robot meshes of the replay: the URDFs' collision meshes (small files) or "
        "their visual meshes.")] = Meshes.collision,
) -> None:
    """Run the policy for one episode: success, time, mode sequence, trajectory file, and
    pictures of the run (timeline: mode, controller, Q-values, minimum distance; the mode
    graph with the path taken)."""
    from .learn.policy import Decider, Policy, RolloutConfig

    with _user_errors(file):
        pol = Policy.load(policy)  # a bad policy file fails before the compile
    # the simulator, the episode and the pictures load only for a policy that can run
    import numpy as np

    from .compiler import compile_task
    from .env.task_env import TaskEnv
    from .learn.disturb import Measure
    from .learn.disturb.measure import CONTACT_DEPTH_TOL
    from .learn.episode import run_episode
    from .learn.start_file import load_start
    from .viz.trajectory import plot_episode

    with _user_errors(file):
        compiled = compile_task(file)
        pol.check_task(compiled)
        env = TaskEnv(compiled, actions=pol.actions, observe_time=pol.observes_time)
        state = load_start(start, compiled) if start is not None else \
            env.sampler.sample(np.random.default_rng([seed, trial]))
        decider = Decider(pol, env, RolloutConfig.from_spec(
            compiled.task.learning, enabled=rollout, actions=rollout_actions,
            steps=rollout_steps, avoid_repeats=avoid_repeats, standstill=standstill,
            detours=_detours(detours)), workers=rollout_workers)
        try:
            with err.status("running the episode", spinner="dots"):
                res = run_episode(env, decider, start=state, record=True,
                                  probes=[Measure(series=True)])
        finally:
            decider.close()
    stem = f"run-{start.stem}" if start is not None else \
        f"run-seed{seed}" + (f"-trial{trial}" if trial else "")
    traj_path = trajectory or policy.parent / f"{stem}.npz"
    names = [c.name for c in compiled.world.coordinates]
    robot = np.array([c.owner != "object" for c in compiled.world.coordinates])
    plot_path = plot or traj_path.with_suffix(".png")
    verdict = "goal reached" if res.success else "goal NOT reached"
    with _user_errors(file):
        res.trajectory.save(traj_path, actions=np.array(res.actions, dtype=np.int64))
        plot_episode(plot_path, res.trajectory.t, res.trajectory.q, res.trajectory.mode, names,
                     [m.label for m in compiled.graph.modes],
                     f"{compiled.task.name}: {verdict} at t = {res.time_s:.1f} s", robot)
    out.print(f"{verdict} after {res.time_s:.1f} s simulated, {res.decisions} decisions"
              f" (rollout {decider.config.describe()}), "
              f"{res.back_and_forth} back-and-forth switches", markup=False)
    out.print("modes: " + " -> ".join(res.modes), markup=False, soft_wrap=True)
    out.print("actions: " + ", ".join(pol.actions.label(a) for a in res.actions), markup=False,
              soft_wrap=True)
    meas = (res.extra or {}).get("measure", {})
    if meas:
        out.print(f"true shapes: min clearance {1000 * meas['min_clearance_m']:.1f} mm "
                  f"({meas['closest_pair']}); touching pairs overlap at most "
                  f"{1000 * meas['max_contact_depth_m']:.1f} mm ({meas['contact_depth_pair']}"
                  f", {meas['pass_through_steps']} steps deeper than "
                  f"{1000 * CONTACT_DEPTH_TOL:g} mm)", markup=False, soft_wrap=True)
    if res.decide_s:
        late = sum(d > res.period_s for d in res.decide_s)
        out.print(f"decision wall time: median {np.median(res.decide_s):.3f} s, max "
                  f"{max(res.decide_s):.3f} s, {late} of {len(res.decide_s)} over the "
                  f"{res.period_s:g} s period ({rollout_workers} roll-out worker"
                  f"{'s' if rollout_workers > 1 else ''})", markup=False)
    stall = None
    if not res.success and res.actions:
        from .sim.stall import episode_stall

        a = res.actions[-1]
        stall = episode_stall(compiled, env.state, pol.actions.target(a), pol.actions.label(a),
                              res.trajectory.t, res.trajectory.qd)
        if stall is not None:  # docs/dsl.md, "When a controller stalls"
            out.print(stall.describe(), markup=False, soft_wrap=True)
    out.print(f"trajectory: {traj_path}   picture: {plot_path}", markup=False)
    pictures = _run_pictures(compiled, pol, res, file, html, html_meshes,
                             traj_path.with_name(traj_path.stem), stall)
    out.print("  ".join(f"{k}: {v}" for k, v in pictures.items()), markup=False,
              soft_wrap=True)
    if not res.success:
        raise typer.Exit(1)


def _run_pictures(compiled, pol, res, file: Path, html: Path | None, meshes: Meshes,
                  stem: Path, stall=None) -> dict[str, Path]:
    """Timeline and mode-path pictures (beside the replay, else beside the trajectory) and
    the replay page when asked for; a stall is an event of the record from its start."""
    from .viz.modegraph import render
    from .viz.replay import write_replay
    from .viz.run_record import Event, RunRecord
    from .viz.timeline import plot_timeline

    rec = RunRecord.from_episode(compiled, pol.actions, res)
    if stall is not None:
        rec.events.append(Event(stall.since if stall.since is not None else stall.t, "stall",
                                stall.describe()))
    base = html.with_name(html.stem) if html is not None else stem
    done: dict[str, Path] = {}
    done["timeline"] = plot_timeline(Path(f"{base}-timeline.png"), rec,
                                     compiled.task.collision.margin)
    modes = Path(f"{base}-modes.png")
    render(compiled.graph, modes, f"{compiled.task.name}: modes taken", rec.mode_path())
    done["mode path"] = modes
    if html is not None:
        with err.status("writing the replay", spinner="dots"):
            done["replay"] = write_replay(html, compiled, rec, meshes=meshes.value,
                                          task_dir=file.resolve().parent)
    return done


@app.command()
def evaluate(
    file: Task,
    policy: Annotated[Path | None, typer.Option(
        "--policy", "-p", help="Policy file written by 'reactdsl train' (policy.zip).")] = None,
    planner: Annotated[bool, typer.Option("--planner", help="Evaluate the constraint planner "
                                          "instead of a policy (plan from one random start, "
                                          "execute from another in the same mode).")] = False,
    budget_s: Annotated[float, typer.Option("--budget-s", min=0.1, help="With --planner: "
                                            "planning budget per trial (CPU s).")] = 60.0,
    trials: Annotated[int, typer.Option(min=1, help="Random starts in the start mode.")] = 100,
    seed: Annotated[int, typer.Option(help="Seed of the starts (trial i: rng([seed, i])).")
                    ] = 0,
    rollout: RolloutOpt = True,
    rollout_actions: RolloutActionsOpt = None,
    rollout_steps: RolloutStepsOpt = None,
    avoid_repeats: RepeatsOpt = None,
    standstill: StandstillOpt = None,
    detours: DetoursOpt = None,
    workers: Annotated[int | None, typer.Option(help="Worker processes [default: all "
                                                "cores].")] = None,
    rollout_workers: RolloutWorkersOpt = 1,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="JSON report "
                      "[default: <policy folder>/evaluation-seed<N>.json, with --disturb "
                      "reactivity-seed<N>.json].")] = None,
    disturb: Annotated[list[Disturb] | None, typer.Option(
        "--disturb", help="Also run the trials under a disturbance (repeat for several), "
        "beside the undisturbed run from the same starts: drop (the held part falls back to "
        "its start placement), obstacle (a sphere appears in front of the moving gripper), "
        "push (velocity impulses on random joints).")] = None,
    drop_after: Annotated[float, typer.Option(min=0.0, help="drop: seconds from the first "
                                              "grasp to the drop.")] = 2.0,
    obstacle_radius: Annotated[float, typer.Option(min=0.001, help="obstacle: sphere radius "
                                                   "(m).")] = 0.05,
    pushes: Annotated[int, typer.Option(min=1, help="push: impulses per episode.")] = 3,
    obstacle_placement: Annotated[ObstaclePlacement, typer.Option(
        help="obstacle: clear-path refuses a sphere that blocks the only path a 1-DOF object "
        "(and the gripper holding it) must sweep to the goal, which no controller could "
        "pass, or that a moving frame (conveyor, turntable) would carry an object into, one "
        "resting on it or one held that may be put on it; ahead is the earlier rule "
        "(anywhere ahead of the gripper).")] = (
        ObstaclePlacement.clear_path),
    html_failures: Annotated[Path | None, typer.Option(
        "--html-failures", help="Write a 3D replay page (HTML) of every failed trial into "
        "this folder.")] = None,
) -> None:
    """Success rate and execution time from random valid starts (60 s limit by default);
    with --disturb, the reactivity protocol (success, time, clearance, violations)."""
    if planner:
        from .cli_plan import evaluate_planner_command

        evaluate_planner_command(file, trials=trials, seed=seed, budget_s=budget_s,
                                 workers=workers, output=output)
        return
    if policy is None:
        err.print("error: give --policy FILE (or --planner)", markup=False)
        raise typer.Exit(EXIT_INVALID)
    from .compiler import compile_task
    from .learn.policy import Policy, RolloutConfig

    with _user_errors(file):
        Policy.load(policy)  # a bad policy file fails before the compile and the workers
        compiled = compile_task(file)
        cfg = RolloutConfig.from_spec(compiled.task.learning, enabled=rollout,
                                      actions=rollout_actions, steps=rollout_steps,
                                      avoid_repeats=avoid_repeats, standstill=standstill,
                                      detours=_detours(detours))
    if disturb:
        _evaluate_disturbed(file, compiled, policy, trials, seed, rollout, cfg, workers, output,
                            list(dict.fromkeys(disturb)), drop_after, obstacle_radius, pushes,
                            html_failures, obstacle_placement.value.replace("-", "_"),
                            rollout_workers)
        return
    from .learn.evaluate import TrialOptions
    from .learn.evaluate import evaluate as run_evaluate
    from .learn.journal import journal_path

    path = output or policy.parent / f"evaluation-seed{seed}{'' if rollout else '-greedy'}.json"
    with _user_errors(file):
        opts = None if html_failures is None else \
            [TrialOptions(None, 60.0, str(html_failures))] * trials
        ev = run_evaluate(file, policy, trials=trials, seed=seed, rollout=cfg, workers=workers,
                          options=opts, rollout_workers=rollout_workers,
                          journal=journal_path(path),
                          say=lambda m: err.print(m, markup=False, soft_wrap=True))
    s = ev.summary()
    with _user_errors(file):
        atomic_write_text(path, json.dumps(ev.to_json(), indent=1) + "\n")
        journal_path(path).unlink(missing_ok=True)
    table = Table(title=f"{compiled.task.name}: {s['trials']} random starts, rollout "
                  f"{cfg.describe()}", title_justify="left")
    table.add_column("measure")
    table.add_column("value", justify="right")
    t = s["time_s"]
    fmt = (lambda v: "-" if v is None else f"{v:.1f}")  # noqa: E731
    table.add_row("success", f"{100 * s['success_rate']:.1f} %")
    table.add_row("execution time mean / median (s)", f"{fmt(t['mean'])} / {fmt(t['median'])}")
    table.add_row("execution time min / max (s)", f"{fmt(t['min'])} / {fmt(t['max'])}")
    table.add_row("decisions per episode (mean)", f"{s['decisions_mean']:.1f}")
    table.add_row("back-and-forth switches per episode",
                  f"{s['back_and_forth_per_episode']:.2f}")
    table.add_row("braked / clipped controller steps",
                  f"{s['braked_steps']} / {s['clipped_steps']}")
    if s.get("stalled_trials"):  # failures at rest: what held them (evaluation JSON: all)
        top = s["stalled_by"][0] if s["stalled_by"] else None
        held = f", most often {top['blocker']} ({top['trials']})" if top else ""
        table.add_row("stalled failures", f"{s['stalled_trials']}{held}")
    if s.get("decide_s"):  # the real-time budget: one decision per period
        d = s["decide_s"]
        table.add_row("decision wall time median / max (s)",
                      f"{d['median']:.3f} / {d['max']:.3f} ({d['late']} over "
                      f"{d['period_s']:g} s)")
    table.add_row("wall time (s)", f"{s['wall_s']:.0f} on {s['workers']} worker(s)")
    out.print(table)
    out.print(f"report: {path}", markup=False)


@app.command(name="convert-policy")
def convert_policy(
    old: Annotated[Path, typer.Argument(help="A format-1 policy.zip (an SB3 save) you trust.")],
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Where to write the "
                      "format-2 file [default: replace OLD].")] = None,
) -> None:
    """Rewrite a policy of reactdsl <= 0.1 (an SB3 pickle) as data-only format 2.

    Reads only the file's JSON header and, through torch's weights-only loader, its tensors;
    SB3's pickled 'data' entry is never loaded. Run it on files you made or trust."""
    from .learn.policy.bundle import convert_v1

    with _user_errors(old):
        path = convert_v1(old, output or old)
    out.print(f"wrote {path} (policy format 2)", markup=False)


def _evaluate_disturbed(file: Path, compiled: CompiledTask, policy: Path, trials: int,
                        seed: int, rollout: bool, cfg: RolloutConfig, workers: int | None,
                        output: Path | None, kinds: list[Disturb], drop_after: float,
                        obstacle_radius: float, pushes: int, html_failures: Path | None,
                        obstacle_placement: str = "clear_path", rollout_workers: int = 1
                        ) -> None:
    """The reactivity protocol; ``rollout``: the command's flag (names the report), ``cfg``:
    the roll-out it runs with."""
    from .learn.disturb import DisturbSpec
    from .learn.disturb.protocol import run_protocol
    from .learn.journal import journal_path

    path = output or policy.parent / f"reactivity-seed{seed}{'' if rollout else '-greedy'}.json"
    names = ["undisturbed", *(k.value for k in kinds)]
    with _user_errors(file):
        spec = DisturbSpec("none", drop_after, obstacle_radius, pushes, obstacle_placement)
        rep = run_protocol(file, policy, names[1:], trials=trials, seed=seed,
                           rollout=cfg, workers=workers, spec=spec, html_failures=html_failures,
                           say=lambda m: err.print(f"run: {m}", markup=False),
                           rollout_workers=rollout_workers, report=path)
        atomic_write_text(path, json.dumps(rep, indent=1) + "\n")
        for name in names:
            journal_path(path, name).unlink(missing_ok=True)
    runs = rep["summary"]
    table = Table(title=f"{compiled.task.name}: {trials} random starts, rollout "
                  f"{cfg.describe()}, same starts in every column, obstacle "
                  f"placement {spec.obstacle_placement.replace('_', '-')}",
                  title_justify="left")
    table.add_column("measure")
    for name in runs:
        table.add_column(name, justify="right")
    fmt = (lambda v, f="{:.1f}": "-" if v is None else f.format(v))  # noqa: E731
    rows = [
        ("success", lambda r: f"{100 * r['success_rate']:.1f} %"),
        ("disturbed trials / success among them", lambda r: "-" if "applied" not in r else
         f"{r['applied']} / " + fmt(None if r["success_when_applied"] is None
                                   else 100 * r["success_when_applied"], "{:.1f} %")),
        ("execution time mean / median (s)",
         lambda r: f"{fmt(r['time_s']['mean'])} / {fmt(r['time_s']['median'])}"),
        ("min clearance, true shapes (m)", lambda r: f"{r['min_clearance_m']:.4f}"),
        ("episodes with penetration (max depth m)",
         lambda r: f"{r['episodes_with_penetration']} ({r['max_penetration_m']:.4f})"),
        ("episodes closer than the margin", lambda r: str(r["episodes_below_margin"])),
        ("episodes passing a touching pair through (max depth m)",
         lambda r: "-" if "episodes_passing_through" not in r
         else f"{r['episodes_passing_through']} ({r['max_contact_depth_m']:.4f})"),
        ("max hard-row violation", lambda r: f"{r['max_violation']:.2e}"),
        ("drop to re-grasp mean / max (s)", lambda r: "-" if "drop_to_regrasp_s" not in r
         else f"{fmt(r['drop_to_regrasp_s']['mean'])} / {fmt(r['drop_to_regrasp_s']['max'])}"),
        ("obstacle: trials with a refused path-blocking sphere / never placed",
         lambda r: "-" if "trials_with_path_rejections" not in r
         else f"{r['trials_with_path_rejections']} / {r['never_placed_because_blocked']}"),
        ("wall time (s)", lambda r: f"{r['wall_s']:.0f}"),
    ]
    for label, cell in rows:
        table.add_row(label, *(cell(r) for r in runs.values()))
    out.print(table)
    out.print(f"report: {path}", markup=False)

"""Every command over a fuzz corpus: no traceback, exit code 0 or 2, ever (issue 14).

The corpus: mutated task files (keys deleted, values replaced, unknown keys, truncation,
random bytes, YAML 1.1-isms, surrogates, odd encodings), odd-but-valid files (CRLF, a BOM,
flow style, names that need sanitising), bad paths and options for every command, bad policy
files (truncated, bit-flipped, entries dropped or renamed, metadata of the wrong types, weights
of the wrong dtype or shape, pickles) and bad start files. Commands run in-process through
typer's ``CliRunner`` with the click command built once (a subprocess per input would take
minutes: ~0.7 s of imports each, 2-3 s for the learning commands; typer's runner rebuilds the
command from every signature on each call, which was half of this module's time); a few real
subprocesses check the console script and ``python -m reactdsl``. Every command runs in a
temporary current folder (tests/conftest.py and ``chdir`` here), so default outputs never
land in the repository. Deterministic: ``REACTDSL_CLI_FUZZ=N`` multiplies the corpus by N and
``REACTDSL_CLI_FUZZ_SEED`` picks other inputs.
"""

from __future__ import annotations

import io
import json
import os
import random
import subprocess
import sys
import zipfile
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
import typer.main
import typer.testing
import yaml
from typer.testing import CliRunner

from reactdsl.cli import app

ROOT = Path(__file__).resolve().parents[1]
LEVER = ROOT / "tasks" / "lever.yaml"
LEVER_TEXT = LEVER.read_text()
LEVER_DATA = yaml.safe_load(LEVER_TEXT)
SCALE = int(os.environ.get("REACTDSL_CLI_FUZZ", "1"))
SEED = int(os.environ.get("REACTDSL_CLI_FUZZ_SEED", "14"))
COMMAND = typer.main.get_command(app)
"""The click command the console script builds once per process (``app()`` in ``cli.main``)."""


class _Runner(CliRunner):
    """typer's ``CliRunner`` on :data:`COMMAND` instead of a command rebuilt per call."""

    def invoke(self, app, args=None, **kw):  # noqa: ANN001, ANN201 - typer's signature
        with mock.patch.object(typer.testing, "_get_command", lambda _app: COMMAND):
            return super().invoke(app, args, **kw)


runner = _Runner()
COUNTS: dict[str, int] = {}
DONE: set[str] = set()

ODD_SCALARS = [None, True, False, 0, -1, 10**40, 1e400, float("nan"), "", " ", "1:30", "0x10",
               "0o17", "yes", "~", ".nan", "-.inf", "2024-01-01", "\ud800", "x" * 300,
               "lever", "arm/hand", "world", [], {}, [1, 2, 3], {"a": 1}, "a\nb", "\t", "é"]
YAMLISMS = ["1:30", "0x10", "0o17", "010", "yes", "off", ".inf", ".NaN", "1e400", "1_000",
            "!!str 1", "!!int x", '"\\ud800"', '"\\udc00x"', "&a [1]", "*a", "<<: {}", "|\n  x",
            "[1, 2", "{a: 1", "'", "\t", "- -", "? x"]


def _invoke(kind: str, args: list[str]) -> int:
    COUNTS[kind] = COUNTS.get(kind, 0) + 1
    res = runner.invoke(app, args, catch_exceptions=True)
    crashed = res.exception is not None and not isinstance(res.exception, SystemExit)
    text = res.output
    args = [a if len(a) < 200 else a[:60] + f"...({len(a)} chars)" for a in args]
    assert not crashed, f"{args}: {type(res.exception).__name__}: {str(res.exception)[:500]}"
    assert "Traceback" not in text, f"{args}:\n{text}"
    # 1 is a verdict, not an error, for 'schema --check' (out of date) alone
    ok = (0, 1, 2) if args[:1] == ["schema"] and "--check" in args else (0, 2)
    assert res.exit_code in ok, f"{args}: exit {res.exit_code}\n{text}"
    return res.exit_code


# ---- task files --------------------------------------------------------------------------
def _paths(node, path=()):
    out = [path]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*path, i))
    return out


PATHS = _paths(LEVER_DATA)


def _mutate_data(rng: random.Random) -> str:
    import copy

    data = copy.deepcopy(LEVER_DATA)
    for _ in range(rng.randint(1, 3)):
        path = rng.choice(PATHS[1:])
        try:
            parent = data
            for part in path[:-1]:
                parent = parent[part]
            op = rng.random()
            if op < 0.3:
                del parent[path[-1]]
            elif op < 0.8:
                parent[path[-1]] = rng.choice(ODD_SCALARS)
            elif isinstance(parent, dict):
                parent[rng.choice(["colour", "joints", "mesh", "xyz", "q", "name"])] = \
                    rng.choice(ODD_SCALARS)
        except (KeyError, IndexError, TypeError):
            continue
    return yaml.safe_dump(data, allow_unicode=True, sort_keys=False)


def _mutate_text(rng: random.Random) -> str | bytes:
    text = LEVER_TEXT
    op = rng.randrange(6)
    if op == 0:
        return text[: rng.randrange(len(text))]
    if op == 1:
        at = rng.randrange(len(text))
        raw = text.encode()
        return raw[:at] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 8))) + raw[at:]
    lines = text.splitlines()
    i = rng.randrange(len(lines))
    if op == 2:  # a value replaced by a YAML 1.1-ism or broken syntax
        if ":" in lines[i]:
            key = lines[i].split(":", 1)[0]
            lines[i] = f"{key}: {rng.choice(YAMLISMS)}"
    elif op == 3:
        lines.insert(i, lines[rng.randrange(len(lines))])  # a duplicate line
    elif op == 4:
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        lines[i] = " " * rng.randint(1, 3) + lines[i]  # indentation broken
    return "\n".join(lines) + "\n"


def _odd_valid(rng: random.Random) -> str | bytes:
    op = rng.randrange(4)
    if op == 0:
        return LEVER_TEXT.replace("\n", "\r\n")
    if op == 1:
        return b"\xef\xbb\xbf" + LEVER_TEXT.encode()
    if op == 2:
        return yaml.safe_dump(LEVER_DATA, default_flow_style=True, width=60)
    return "# " + "ü" * rng.randint(1, 50) + "\n" + LEVER_TEXT


def _write(folder: Path, name: str, content: str | bytes) -> Path:
    p = folder / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content, encoding="utf-8", errors="surrogatepass")
    return p


def test_task_file_commands(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    rng = random.Random(SEED)
    n, batch = 300 * SCALE, 6
    paths = []
    for k in range(n):
        kind = k % 10
        content = _odd_valid(rng) if kind == 0 else (
            _mutate_data(rng) if kind < 6 else _mutate_text(rng))
        paths.append(_write(tmp_path, f"t{k}.yaml", content))
    others = ("info", "compile", "graph", "train", "run", "evaluate")
    extra = {"compile": ["-o", str(tmp_path / "b")], "graph": ["-o", str(tmp_path / "g.dot")],
             "train": ["-o", str(tmp_path / "r")], "run": ["--policy", str(tmp_path / "n.zip")],
             "evaluate": ["--policy", str(tmp_path / "n.zip")]}
    single = paths[::3]  # validated alone, then given to another command
    grouped = [p for k, p in enumerate(paths) if k % 3]
    for i in range(0, len(grouped), batch):  # several files per 'validate', as a user would
        group = grouped[i:i + batch]
        _invoke("validate", ["validate", *map(str, group)])
        COUNTS["validate"] += len(group) - 1
    for k, path in enumerate(single):
        code = _invoke("validate", ["validate", str(path)])
        cmd = others[k % len(others)] if code == 2 else "info"
        _invoke(cmd, [cmd, str(path), *extra.get(cmd, [])])
    DONE.add("task_file_commands")


# ---- paths and options ---------------------------------------------------------------------
def test_bad_paths_and_options(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # default outputs (build/, graph.svg) land here
    bad_task = _write(tmp_path, "bad.yaml", LEVER_TEXT.replace("name: lever", "name: [x]"))
    (tmp_path / "afile").write_text("x")
    (tmp_path / "bin.yaml").write_bytes(bytes(range(256)))
    (tmp_path / "dir.yaml").mkdir()
    bad_paths = [str(tmp_path / "missing.yaml"), str(tmp_path / "dir.yaml"), "/dev/null",
                 str(tmp_path / "bin.yaml"), "x" * 5000, str(tmp_path / "afile" / "below"),
                 "/proc/self/mem", "", "-", "~nobody/x.yaml", "\u00e9\u00e9.yaml"]
    task = str(LEVER)
    outs = [str(tmp_path / "afile"), str(tmp_path / "afile" / "x"), "/proc/nope/x", "", ".",
            "x" * 5000, str(tmp_path / "o.bmp"), str(tmp_path / "o")]
    cases: list[list[str]] = []
    for p in bad_paths:
        cases += [["validate", p], ["info", p], ["compile", p], ["graph", p, "-o",
                  str(tmp_path / "g.dot")], ["run", p, "--policy", p], ["evaluate", p,
                  "--policy", p], ["train", p, "-o", str(tmp_path / "r")],
                  ["schema", "--check", "-o", p], ["convert-policy", p, "-o",
                  str(tmp_path / "c.zip")]]
    for o in outs:
        cases += [["compile", task, "-o", o], ["graph", task, "-o", o], ["schema", "-o", o],
                  ["train", str(bad_task), "-o", o]]
    options = [["--trials", "0"], ["--trials", "x"], ["--seed", "abc"], ["--seed", "-1"],
               ["--workers", "0"], ["--workers", "-3"], ["--executor", "nope"],
               ["--episodes", "-1"], ["--epochs", "0"], ["--flag", ""], ["--nope"], ["-o"],
               ["--start", str(tmp_path / "missing.yaml")], ["--start", str(tmp_path)],
               ["--plot", str(tmp_path / "p.bmp")], ["--trajectory"], ["--policy"],
               ["--rollout", "1"], ["--quick=3"], ["--address", "nowhere:1"]]
    for cmd in ("validate", "info", "compile", "graph", "train", "run", "evaluate", "schema",
                "convert-policy"):
        # the real task only where an accepted option costs a compile at most (cached)
        target = task if cmd in ("validate", "info", "compile", "schema") else str(bad_task)
        for opt in options:
            cases.append([cmd, target, *opt])
            cases.append([cmd, *opt])
    cases += [[], ["--help"], ["--version"], ["nosuch"], ["validate"], ["run", task],
              ["compile", "--help"], ["evaluate", "--help"]]
    for args in cases * SCALE:
        _invoke("options", args)
    assert len(cases) >= 250
    DONE.add("bad_paths_and_options")


# ---- policy files --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """lever, compiled once for the module's loaders."""
    from reactdsl.compiler import compile_task

    return compile_task(LEVER, tmp_path_factory.mktemp("fuzz-build") / "lever")


@pytest.fixture(scope="module")
def good_policy(compiled, tmp_path_factory) -> bytes:
    from gymnasium import spaces

    from reactdsl.env import ActionSet, ObservationMap
    from reactdsl.learn.common.task_hash import task_hash
    from reactdsl.learn.dqn.offline import OfflineConfig, make_model
    from reactdsl.learn.policy import Policy

    folder = tmp_path_factory.mktemp("fuzz-policy")
    acts = ActionSet.from_task(compiled, 0, 2)
    obs = ObservationMap(compiled, 60.0)
    model = make_model(OfflineConfig(epochs=1, width=8, blocks=1), obs.space,
                       spaces.Discrete(len(acts)))
    path = Policy(model, acts, compiled.task.name, task_hash(compiled), obs.to_json(),
                  {}).save(folder / "policy.zip")
    return path.read_bytes()


def _entries(raw: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(raw)) as z:
        return {n: z.read(n) for n in z.namelist()}


def _zip(entries: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for n, b in entries.items():
            z.writestr(n, b)
    return buf.getvalue()


def _npy(arr) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asarray(arr), allow_pickle=True)
    return buf.getvalue()


def _mutate_policy(raw: bytes, rng: random.Random) -> bytes:
    entries = _entries(raw)
    names = sorted(entries)
    arrays = [n for n in names if n.endswith(".npy")]
    op = rng.randrange(10)
    if op == 0:
        return raw[: rng.randrange(len(raw))]
    if op == 1:
        b = bytearray(raw)
        for _ in range(rng.randint(1, 20)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    if op == 2:
        entries.pop(rng.choice(names))
    elif op == 3:
        n = rng.choice(names)
        entries[n.replace("arrays/", "arrays/x").replace(".json", ".txt")] = entries.pop(n)
    elif op in (4, 5):
        meta = json.loads(entries["policy.json"])
        key = rng.choice(["format", "task", "actions", "observation", "network", "training"])
        sub = meta.get(key)
        if isinstance(sub, dict) and sub and rng.random() < 0.7:
            sub[rng.choice(sorted(sub))] = rng.choice(ODD_SCALARS[:18] + [10**9, -5, 1.5])
        else:
            meta[key] = rng.choice(ODD_SCALARS[:18])
        if rng.random() < 0.1:
            meta = [meta]
        entries["policy.json"] = json.dumps(meta).encode("utf-8", "surrogatepass")
    elif op == 6:
        a = rng.choice(arrays)
        arr = np.lib.format.read_array(io.BytesIO(entries[a]))
        entries[a] = _npy(rng.choice([arr.astype(np.float64), arr.astype(np.int32),
                                      arr.reshape(-1), arr[..., :1], np.zeros(0),
                                      np.array(["s"]), np.array([{}], dtype=object)]))
    elif op == 7:
        entries[rng.choice(["data", "policy.pth", "arrays/../x.npy", "extra.json",
                            "arrays/a b.npy"])] = b"{}"
    elif op == 8:
        entries[rng.choice(arrays)] = rng.choice([b"", b"\x93NUMPY", b"junk" * 10])
    else:
        entries["policy.json"] = rng.choice([b"", b"[]", b"null", b"{", b"\xff\xfe",
                                             b'{"format": 2}', b"1e999"])
    return _zip(entries)


def test_policy_files(good_policy: bytes, tmp_path: Path) -> None:
    from reactdsl.learn.policy import Policy, PolicyError

    rng = random.Random(SEED)
    good = tmp_path / "good.zip"
    good.write_bytes(good_policy)
    Policy.load(good)  # the corpus's seed is a valid policy
    n = 300 * SCALE
    refused = 0
    for k in range(n):
        path = tmp_path / f"p{k}.zip"
        path.write_bytes(_mutate_policy(good_policy, rng))
        COUNTS["policy"] = COUNTS.get("policy", 0) + 1
        try:
            Policy.load(path)
        except PolicyError:
            refused += 1
            # every command that reads a policy says the same, before compiling anything
            cmd = ("run", "evaluate", "convert-policy")[refused % 3]
            args = [cmd, str(LEVER), "--policy", str(path)] if cmd != "convert-policy" \
                else [cmd, str(path), "-o", str(tmp_path / "c.zip")]
            _invoke(cmd, args)
    assert refused > n // 2
    DONE.add("policy_files")


# ---- start files ---------------------------------------------------------------------------
def test_start_files(compiled, tmp_path: Path) -> None:
    from reactdsl.learn.start_file import StartFileError, load_start

    rng = random.Random(SEED)
    names = [c.name for c in compiled.world.coordinates]
    n = 60 * SCALE
    for k in range(n):
        doc: dict = {}
        if rng.random() < 0.6:
            doc["mode"] = rng.choice([{"lever": "closed"}, {"lever": "nope"}, "closed", None,
                                      {"lever": rng.choice(ODD_SCALARS[:12])}])
        for key in ("q", "qd"):
            if rng.random() < 0.6:
                doc[key] = {rng.choice(names + ["nope", 3]): rng.choice(ODD_SCALARS[:12])}
        text = yaml.safe_dump(doc) if rng.random() < 0.9 else rng.choice(YAMLISMS)
        path = _write(tmp_path, f"s{k}.yaml", text)
        COUNTS["start"] = COUNTS.get("start", 0) + 1
        try:
            load_start(path, compiled)
        except StartFileError:
            pass
    DONE.add("start_files")


# ---- real subprocesses ---------------------------------------------------------------------
def test_console_script_on_a_few_inputs(tmp_path: Path) -> None:
    """The real entry points: the console script (and ``python -m reactdsl``), exit codes
    through ``cli.main`` rather than the runner."""
    exe = Path(sys.executable).with_name("reactdsl")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "reactdsl"]
    bad = _write(tmp_path, "bad.yaml", LEVER_TEXT.replace("velocity: 1.5", "velocity: 1:30"))
    crafted = ROOT / "tests" / "fixtures" / "policies" / "sb3-payload.zip"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # ~0.7 s of start-up each (2-3 s for run, which loads torch): a handful, not a corpus
    for prefix, args in ((cmd, ["validate", str(bad)]),
                         (cmd, ["compile", str(LEVER), "-o", "."]),  # cwd holds bad.yaml
                         (cmd, ["run", str(LEVER), "--policy", str(crafted)]),
                         ([sys.executable, "-m", "reactdsl"], ["info", str(bad)])):
        r = subprocess.run([*prefix, *args], capture_output=True, text=True, timeout=120,
                           env=env, cwd=tmp_path)
        COUNTS["subprocess"] = COUNTS.get("subprocess", 0) + 1
        assert "Traceback" not in r.stderr + r.stdout, r.stderr
        assert r.returncode == 2, (args, r.stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]  # nothing written
    DONE.add("console_script_on_a_few_inputs")


def test_corpus_size() -> None:
    """Runs last in this module: at least 1000 inputs went through the commands (the policy
    and start files' direct loader calls, ``policy`` and ``start``, not counted there)."""
    total = sum(COUNTS.values())
    direct = COUNTS.get("policy", 0) + COUNTS.get("start", 0)
    print(f"cli fuzz: {total} inputs, {total - direct} through the commands "
          f"{dict(sorted(COUNTS.items()))}")
    if len(DONE) == 5:  # the whole module ran (not a -k selection)
        assert total - direct >= 1000 * SCALE, COUNTS

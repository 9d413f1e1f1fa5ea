"""Build folders: distinct per task, one build at a time, left-overs of killed builds cleaned."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from reactdsl.codegen.lock import ORPHAN_S, STALE_S, build_lock, clean_stale
from reactdsl.codegen.names import task_folder_name
from reactdsl.compiler import default_output
from reactdsl.spec import load_text

ROOT = Path(__file__).resolve().parents[2]


def test_distinct_task_names_get_distinct_folders() -> None:
    names = ["lever", "lever_", "lever-", "lever ", "Lever", "lever-2cbaf73f", "lever_u",
             "lever ü", "", ".lever"]
    folders = [task_folder_name(n) for n in names]
    assert len(set(folders)) == len(names), folders
    assert task_folder_name("lever") == "lever" and task_folder_name("pr2") == "pr2"
    text = (ROOT / "tasks" / "lever.yaml").read_text()
    outs = {default_output(load_text(text.replace("name: lever", f'name: "{n}"', 1), "t.yaml",
                                     ROOT / "tasks")) for n in ("lever", "lever_", "lever-")}
    assert len(outs) == 3


def test_stale_temporary_folders_are_removed(tmp_path: Path) -> None:
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    keep_alive = tmp_path / f".tmp-0123abcd-p{os.getpid()}-a"
    gone_owner = tmp_path / f".tmp-0123abcd-p{dead.pid}-b"
    old_legacy = tmp_path / ".tmp-0123abcd-c"
    new_legacy = tmp_path / ".tmp-0123abcd-d"
    very_old = tmp_path / f".trash-0123abcd-p{os.getpid()}-e"
    other = tmp_path / "lever-0123abcd.so"
    for p in (keep_alive, gone_owner, old_legacy, new_legacy, very_old):
        p.mkdir()
        (p / "x.c").write_text("int x;")
    other.write_text("")
    now = time.time()
    os.utime(old_legacy, (now - STALE_S - 5, now - STALE_S - 5))
    os.utime(very_old, (now - ORPHAN_S - 5, now - ORPHAN_S - 5))
    removed = clean_stale(tmp_path)
    assert sorted(p.name for p in removed) == sorted([gone_owner.name, old_legacy.name,
                                                      very_old.name])
    assert keep_alive.is_dir() and new_legacy.is_dir() and other.is_file()


def test_lock_is_exclusive_and_released_when_the_holder_is_killed(tmp_path: Path) -> None:
    lock = tmp_path / ".lock"
    code = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from pathlib import Path
        from reactdsl.codegen.lock import build_lock
        with build_lock(Path({str(lock)!r})):
            print("held", flush=True)
            time.sleep(60)
    """)
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    said: list[str] = []
    import threading

    got = threading.Event()

    def take() -> None:
        with build_lock(lock, said.append):
            got.set()

    t = threading.Thread(target=take)
    t.start()
    time.sleep(0.5)
    assert not got.is_set() and said == ["waiting for another compile of this task to finish"]
    holder.kill()  # SIGKILL: the kernel drops its lock
    holder.wait()
    t.join(timeout=10)
    assert got.is_set()


SLOW_CC = """#!/bin/sh
sleep 2
exec gcc "$@"
"""

BUILD = """
import sys
sys.path.insert(0, {root!r})
sys.path.insert(0, {tests!r})
from conftest import controller_function
from reactdsl.codegen import Compiler, build_library
lib = build_library([controller_function()], name="m", key_parts={{"v": 1}},
                    out_dir={out!r}, compiler=Compiler({cc!r}))
print("cache" if lib.from_cache else "built", lib["m3"].n_in, flush=True)
"""


def test_two_concurrent_builds_do_the_work_once(tmp_path: Path) -> None:
    cc = tmp_path / "slowcc"
    cc.write_text(SLOW_CC)
    cc.chmod(0o755)
    out = tmp_path / "out"
    code = BUILD.format(root=str(ROOT), tests=str(Path(__file__).parent), out=str(out),
                        cc=str(cc))
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [p.communicate(timeout=180) for p in procs]
    assert all(p.returncode == 0 for p in procs), [r[1][-2000:] for r in results]
    said = sorted(r[0].split()[0] for r in results)
    assert said == ["built", "cache"], results
    assert len(list(out.glob("*.so"))) == 1 and not list(out.glob(".tmp-*"))

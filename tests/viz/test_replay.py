"""The 3D replay page: self-contained, the scene it carries, and a headless-Chromium look at it."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from reactdsl.viz.replay import timeline, write_replay

BACKGROUND = np.array([245, 245, 245])
CHROMIUM = next((p for p in (shutil.which(n) for n in ("chromium", "chromium-browser",
                                                          "google-chrome")) if p), None)


@pytest.fixture(scope="module")
def page(lever_run, tmp_path_factory) -> Path:
    compiled, _actions, _res, record = lever_run
    return write_replay(tmp_path_factory.mktemp("replay") / "run.html", compiled, record)


def _commands(text: str) -> list[dict]:
    scene = re.search(r"const SCENE = \[\n(.*?)\n\];", text, re.S)
    assert scene is not None
    return [umsgpack.unpackb(base64.b64decode(json.loads(s.rstrip(","))))
            for s in scene.group(1).split("\n")]


def test_page_is_one_self_contained_file(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    # nothing to fetch: no external scripts, styles, images or frames
    assert not re.search(r"<(script|link|img|iframe)[^>]*\s(src|href)=", text)
    assert "MeshCat" in text and "timeline-data" in text


def test_scene_holds_every_body_and_the_animation(page: Path, lever_run) -> None:
    compiled = lever_run[0]
    cmds = _commands(page.read_text(encoding="utf-8"))
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    for g in compiled.world.geometry.geometryObjects:
        kind = "object" if g.name.startswith("lever/") else \
            "obstacle" if g.name.startswith("wall/") else "robot"
        assert f"/meshcat/{kind}/{g.name}/part0" in objects, g.name
    assert "/meshcat/obstacle/appearing_sphere/geom0/part0" in objects  # added at run time
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1
    paths = {a["path"] for a in anim[0]["animations"]}
    assert "/meshcat/robot/arm/forearm_link_0" in paths
    sphere = next(a for a in anim[0]["animations"]
                  if a["path"] == "/meshcat/obstacle/appearing_sphere/geom0")
    vis = next(t for t in sphere["clip"]["tracks"] if t["name"] == ".visible")
    assert [k["value"] for k in vis["keys"]][:2] == [False, True]  # hidden until it appears


def test_timeline_data_follows_the_record(lever_run) -> None:
    compiled, _a, res, record = lever_run
    data = timeline(record, compiled.task.collision.margin)
    assert data["duration"] == pytest.approx(record.t[-1])
    assert [data["mode_labels"][v] for v in data["modes"]["v"]] == res.modes
    assert len(data["actions"]["t"]) >= 2 and data["dist"]["margin"] == 0.02
    assert any(e["kind"] == "obstacle" for e in data["events"])


def _chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
           "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1000,700",
           "--hide-scrollbars", f"--user-data-dir={profile}", "--virtual-time-budget=5000",
           *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def robot_drawn(png: Path, box: list[float]) -> tuple[bool, float]:
    """Whether the robot's screen box is mostly not background; the share that is not."""
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    x0, y0, x1, y1 = (int(round(v)) for v in box)
    region = img[y0:y1, x0:x1]
    if region.size == 0:
        return False, 0.0
    differs = np.abs(region - BACKGROUND).sum(axis=2) > 40
    share = float(differs.mean())
    return share > 0.12, share


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (Debian: apt-get "
                    "install chromium; .ci/run installs it): the replay page is not looked at")
def test_chromium_draws_the_robot(page: Path, tmp_path: Path) -> None:
    url = f"file://{page}#t=3"
    dom = _chromium(["--dump-dom", url], tmp_path / "p1")
    found = re.search(r'<pre id="replay-status"[^>]*>(.*?)</pre>', dom.stdout, re.S)
    assert found, f"no status in the page (chromium said: {dom.stderr[-2000:]})"
    status = json.loads(found.group(1))
    assert status["ready"] and status["webgl"] and status["errors"] == [], status
    box = status["robot_box"]
    assert box is not None and box[2] - box[0] > 50 and box[3] - box[1] > 50, box
    shot = tmp_path / "shot.png"
    _chromium([f"--screenshot={shot}", url], tmp_path / "p2")
    assert shot.is_file(), "chromium wrote no screenshot"
    drawn, share = robot_drawn(shot, box)
    assert drawn, f"only {share:.0%} of the robot's screen box differs from the background"
    # the check can fail: a page of bare background in the same box is not a robot
    blank = tmp_path / "blank.html"
    blank.write_text("<html><body style='margin:0;background:#f5f5f5'></body></html>")
    shot2 = tmp_path / "blank.png"
    _chromium([f"--screenshot={shot2}", f"file://{blank}"], tmp_path / "p3")
    assert not robot_drawn(shot2, box)[0]

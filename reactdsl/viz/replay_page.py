"""The replay page: one HTML file with meshcat's viewer, the scene and a timeline, inlined.

Everything is in the file: meshcat's ``main.min.js`` (three.js inside), the scene commands as
base64 MessagePack decoded synchronously in order, and the timeline data as JSON. It loads
nothing and needs no server: it opens from disk in any WebGL browser.

Below the 3D view a timeline shows the tracked mode and the running controller over time
(coloured bands), the smallest true-shape distance (line), the disturbances (marks) and a
cursor at the animation time; a click or drag on it seeks. ``#t=<seconds>`` in the address
opens the page paused at that time (the test's screenshots use it).

``#replay-status`` (hidden) holds JSON for tests: ``ready``, ``errors`` (uncaught script
errors), ``webgl`` and ``robot_box``, the robot's bounding box on the screen in CSS pixels
(x0, y0, x1, y1).
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

_HEAD = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
<script>
window.replayErrors = [];
window.addEventListener("error", e => window.replayErrors.push(String(e.message)));
</script>
<style>
body {{ margin: 0; font: 13px/1.3 sans-serif; background: #f5f5f5; overflow: hidden; }}
#meshcat-pane {{ position: absolute; left: 0; top: 0; right: 0; bottom: 150px;
  overflow: hidden; }}
#timeline {{ position: absolute; left: 0; right: 0; bottom: 0; height: 150px;
  background: #fff; border-top: 1px solid #bbb; }}
#tl-text {{ padding: 4px 8px; height: 18px; white-space: nowrap; overflow: hidden; }}
#tl-canvas {{ display: block; width: 100%; height: 124px; cursor: pointer; }}
#title {{ position: absolute; left: 8px; top: 6px; padding: 3px 6px;
  background: rgba(255,255,255,0.8); border-radius: 3px; }}
</style></head><body>
<div id="meshcat-pane"></div>
<div id="title">{title}</div>
<div id="timeline"><div id="tl-text"></div><canvas id="tl-canvas"></canvas></div>
<pre id="replay-status" hidden>{{"ready": false}}</pre>
"""

_PLAYER = r"""
const TL = JSON.parse(document.getElementById("timeline-data").textContent);
const status = {ready: false, errors: window.replayErrors, webgl: false, robot_box: null};
function b64(s) {
  const bin = atob(s), out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}
const pane = document.getElementById("meshcat-pane");
const viewer = new MeshCat.Viewer(pane);
// meshcat sizes its canvas to the window's height; this page keeps the bottom for the timeline
const setSize = viewer.set_3d_pane_size.bind(viewer);
viewer.set_3d_pane_size = (w, h) => setSize(w === undefined ? pane.clientWidth : w,
                                            h === undefined ? pane.clientHeight : h);
viewer.set_3d_pane_size();
status.webgl = !!viewer.renderer.getContext();
for (const c of SCENE) viewer.handle_command_bytearray(b64(c));
const hash = /[#&]t=([0-9.]+)/.exec(location.hash);
if (hash) {
  const t = Math.min(parseFloat(hash[1]), TL.duration);
  viewer.animator.pause();
  viewer.animator.seek(t);
  viewer.animator.display_progress(t);
}
const PALETTE = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948",
                 "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"];
const canvas = document.getElementById("tl-canvas"), text = document.getElementById("tl-text");
function segIndex(times, t) {  // last index with times[i] <= t
  let lo = 0, hi = times.length - 1;
  if (hi < 0 || t < times[0]) return -1;
  while (lo < hi) { const m = (lo + hi + 1) >> 1; if (times[m] <= t) lo = m; else hi = m - 1; }
  return lo;
}
function drawTimeline(t) {
  const w = canvas.clientWidth, h = canvas.clientHeight, dpr = window.devicePixelRatio || 1;
  if (canvas.width !== w * dpr) { canvas.width = w * dpr; canvas.height = h * dpr; }
  const g = canvas.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  const L = 90, R = w - 10, X = s => L + (R - L) * s / Math.max(TL.duration, 1e-9);
  const rows = [["mode", TL.modes, TL.mode_labels, 4], ["controller", TL.actions,
                TL.action_labels, 30]];
  g.font = "11px sans-serif"; g.textBaseline = "middle";
  for (const [name, segs, labels, y] of rows) {
    g.fillStyle = "#333"; g.fillText(name, 6, y + 11);
    for (let i = 0; i < segs.t.length; i++) {
      const x0 = X(segs.t[i]), x1 = X(i + 1 < segs.t.length ? segs.t[i + 1] : TL.duration);
      g.fillStyle = PALETTE[segs.v[i] % PALETTE.length];
      g.globalAlpha = 0.55; g.fillRect(x0, y, Math.max(1, x1 - x0), 22); g.globalAlpha = 1;
      if (x1 - x0 > 40) {
        g.save(); g.beginPath(); g.rect(x0, y, x1 - x0, 22); g.clip();
        g.fillStyle = "#111"; g.fillText(labels[segs.v[i]], x0 + 3, y + 11); g.restore();
      }
    }
  }
  const y0 = 58, y1 = 104;
  g.fillStyle = "#333"; g.fillText("min dist", 6, (y0 + y1) / 2);
  g.strokeStyle = "#ccc"; g.strokeRect(L, y0, R - L, y1 - y0);
  if (TL.dist && TL.dist.t.length) {
    const top = Math.max(TL.dist.top, 1e-6), Y = d => y1 - (y1 - y0) * Math.min(d, top) / top;
    g.fillStyle = "#666"; g.fillText(top.toFixed(2) + " m", R - 48, y0 + 7);
    g.strokeStyle = "#c0392b"; g.setLineDash([3, 3]); g.beginPath();
    g.moveTo(L, Y(TL.dist.margin)); g.lineTo(R, Y(TL.dist.margin)); g.stroke();
    g.setLineDash([]); g.strokeStyle = "#222"; g.beginPath();
    TL.dist.t.forEach((s, i) => {
      const d = TL.dist.d[i];
      if (d === null) return;
      if (i === 0) g.moveTo(X(s), Y(d)); else g.lineTo(X(s), Y(d));
    });
    g.stroke();
  }
  for (const e of TL.events) {
    g.strokeStyle = "#c2339e"; g.beginPath(); g.moveTo(X(e.t), 2); g.lineTo(X(e.t), y1);
    g.stroke(); g.fillStyle = "#c2339e"; g.fillText(e.kind, X(e.t) + 2, y1 + 10);
  }
  g.strokeStyle = "#000"; g.lineWidth = 2; g.beginPath();
  g.moveTo(X(t), 0); g.lineTo(X(t), h); g.stroke(); g.lineWidth = 1;
  const mi = segIndex(TL.modes.t, t), ai = segIndex(TL.actions.t, t);
  const di = TL.dist ? segIndex(TL.dist.t, t) : -1;
  const d = di >= 0 ? TL.dist.d[di] : null;
  text.textContent = "t = " + t.toFixed(2) + " s   mode: " +
    (mi >= 0 ? TL.mode_labels[TL.modes.v[mi]] : "-") + "   controller: " +
    (ai >= 0 ? TL.action_labels[TL.actions.v[ai]] : "-") +
    (d !== null ? "   min distance: " + d.toFixed(3) + " m" : "") + "   " + TL.verdict;
}
function seekFrom(ev) {
  const r = canvas.getBoundingClientRect(), L = 90, R = r.width - 10;
  const t = Math.max(0, Math.min(TL.duration, (ev.clientX - r.left - L) / (R - L) * TL.duration));
  viewer.animator.seek(t); viewer.animator.display_progress(t);
}
let dragging = false;
canvas.addEventListener("mousedown", e => { dragging = true; seekFrom(e); });
window.addEventListener("mouseup", () => { dragging = false; });
canvas.addEventListener("mousemove", e => { if (dragging) seekFrom(e); });
function robotBox() {
  const node = viewer.scene_tree.find(["meshcat", "robot"]).object;
  const box = new MeshCat.THREE.Box3().setFromObject(node);
  if (box.isEmpty()) return null;
  const el = viewer.renderer.domElement, W = el.clientWidth, H = el.clientHeight;
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const cx of [box.min.x, box.max.x]) for (const cy of [box.min.y, box.max.y])
    for (const cz of [box.min.z, box.max.z]) {
      const v = new MeshCat.THREE.Vector3(cx, cy, cz).project(viewer.camera);
      const px = (v.x + 1) / 2 * W, py = (1 - v.y) / 2 * H;
      x0 = Math.min(x0, px); x1 = Math.max(x1, px); y0 = Math.min(y0, py); y1 = Math.max(y1, py);
    }
  return [Math.max(0, x0), Math.max(0, y0), Math.min(W, x1), Math.min(H, y1)];
}
function tick() {
  drawTimeline(Math.min(viewer.animator.time || 0, TL.duration));
  requestAnimationFrame(tick);
}
requestAnimationFrame(() => {
  viewer.render();
  status.robot_box = robotBox();
  status.ready = true;
  document.getElementById("replay-status").textContent = JSON.stringify(status);
  tick();
});
"""


def _script_json(data: Any) -> str:
    """JSON that is safe inside <script>: no '</script>' or '<!--' can be formed."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")


def viewer_js() -> str:
    import meshcat

    return (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(
        encoding="utf-8")


def page(title: str, commands: list[bytes], timeline: dict[str, Any]) -> str:
    """The whole HTML text."""
    js = viewer_js().replace("</script", "<\\/script")
    scene = ",\n".join(json.dumps(base64.b64encode(c).decode("ascii")) for c in commands)
    return "".join([
        _HEAD.format(title=html.escape(title)),
        f"<script>\n{js}\n</script>\n",
        f'<script type="application/json" id="timeline-data">{_script_json(timeline)}'
        "</script>\n",
        f"<script>\nconst SCENE = [\n{scene}\n];\n{_PLAYER}</script>\n</body></html>\n",
    ])

"""The timeline picture of one run: what the policy saw, chose and how close things came.

Four panels over time t (s): the tracked mode (bands), the chosen controller (bands), the
Q-values Q(s, a) at each decision of the actions that were among the top ``top`` at some
decision (the chosen one marked), and the smallest true-shape distance (m) with the collision
margin dashed. Disturbances are vertical lines across all panels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import atomic_write
from .run_record import RunRecord


def _bands(ax, times: np.ndarray, values: np.ndarray, labels: list[str], end: float) -> None:
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    if not len(values):
        return
    keep = np.concatenate([[0], np.flatnonzero(np.diff(values)) + 1])
    # characters of 7-pt text per second of band (DejaVu Sans averages ~0.55 em a character):
    # long labels (delta's three-box modes) ran into each other
    fig = ax.get_figure()
    axes_px = ax.get_position().width * fig.get_figwidth() * fig.dpi
    per_s = axes_px / max(end, 1e-9) / (0.55 * 7 / 72 * fig.dpi)
    for n, k in enumerate(keep):
        t0 = float(times[k])
        t1 = float(times[keep[n + 1]]) if n + 1 < len(keep) else end
        v = int(values[k])
        ax.axvspan(t0, t1, color=cmap(v % 10), alpha=0.55, lw=0)
        text = _fit(labels[v], int((t1 - t0) * per_s) - 1)
        if text:
            ax.text(0.5 * (t0 + t1), 0.5, text, ha="center", va="center", fontsize=7,
                    clip_on=True)
    ax.set_yticks([])


def _fit(label: str, width: int) -> str:
    """``label`` cut to ``width`` characters with an ellipsis ('' where not even 3 fit)."""
    if len(label) <= width:
        return label
    return label[:width - 1] + "…" if width >= 3 else ""


def plot_timeline(path: str | Path, record: RunRecord, margin: float, *, top: int = 3) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = Path(path)
    end = float(record.t[-1]) if len(record.t) else 0.0
    fig = Figure(figsize=(10, 6.5), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [1, 1, 3, 2.2]})
    ax_mode, ax_ctrl, ax_q, ax_d = axes
    verdict = (f"goal reached at {record.time_s:.1f} s" if record.success
               else f"goal NOT reached ({record.time_s:.1f} s)")
    ax_mode.set_title(f"{record.task}: {verdict}", fontsize=10)
    _bands(ax_mode, record.t, record.mode, record.mode_labels, end)
    ax_mode.set_ylabel("mode", rotation=0, ha="right", va="center", fontsize=8)
    dec_t = np.array([d.t for d in record.decisions])
    dec_a = np.array([d.action for d in record.decisions], dtype=int)
    _bands(ax_ctrl, dec_t, dec_a, record.action_labels, end)
    ax_ctrl.set_ylabel("controller", rotation=0, ha="right", va="center", fontsize=8)

    if record.decisions:
        q = np.array([d.q_values for d in record.decisions], dtype=float)
        # a masked action (−inf) is left out of its decision's line, not drawn at −inf
        q = np.where(np.isfinite(q), q, np.nan)
        shown = sorted({int(a) for row in q for a in np.argsort(-row, kind="stable")[:top]})
        for a in shown:
            line, = ax_q.step(dec_t, q[:, a], where="post", lw=1.2,
                              label=record.action_labels[a])
            chosen = dec_a == a
            ax_q.plot(dec_t[chosen], q[chosen, a], "o", ms=4, color=line.get_color())
        ax_q.legend(fontsize=7, ncol=2, loc="best")
    ax_q.set_ylabel(f"Q(s, a)\ntop {top}\n(dot: chosen)", fontsize=8)
    ax_q.grid(alpha=0.3)

    if record.min_distance is not None and len(record.min_distance):
        d = np.where(np.isfinite(record.min_distance), record.min_distance, np.nan)
        ax_d.plot(record.t[:len(d)], d, lw=1.0, color="#222222", label="true shapes")
        ax_d.axhline(margin, color="#c0392b", ls="--", lw=1.0, label=f"margin {margin} m")
        ax_d.axhline(0.0, color="#888888", lw=0.8)
        ax_d.legend(fontsize=7, loc="upper right")
    else:
        ax_d.text(0.5, 0.5, "not measured", transform=ax_d.transAxes, ha="center")
    ax_d.set_ylabel("min distance (m)", fontsize=8)
    ax_d.set_xlabel("t (s)")
    ax_d.grid(alpha=0.3)
    for e in record.events:
        for ax in axes:
            ax.axvline(e.t, color="#c2339e", lw=1.2)
        ax_mode.text(e.t, 1.02, e.kind, transform=ax_mode.get_xaxis_transform(),
                     color="#c2339e", fontsize=7, ha="left", va="bottom")
    ax_d.set_xlim(0, max(end, 1e-3))
    fig.tight_layout()
    suffix = path.suffix.lower().lstrip(".") or "png"
    atomic_write(path, lambda f: fig.savefig(f, format=suffix), binary=True)
    return path

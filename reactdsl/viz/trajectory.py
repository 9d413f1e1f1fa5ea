"""A picture of one episode: the robot coordinates over time, with the tracked mode as bands.

Top panel: every robot coordinate q_i(t) (rad or m); bottom strip: which mode was tracked when
(one colour per mode, labelled), with the policy's decisions as ticks.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_episode(path: str | Path, t: np.ndarray, q: np.ndarray, mode: np.ndarray,
                 coordinate_names: list[str], mode_labels: list[str], title: str,
                 robot: np.ndarray | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..files import atomic_write

    path = Path(path)
    keep = np.ones(q.shape[1], bool) if robot is None else robot
    fig, (ax, strip) = plt.subplots(2, 1, figsize=(9, 5), sharex=True,
                                    gridspec_kw={"height_ratios": [5, 1]})
    for i in np.flatnonzero(keep):
        ax.plot(t, q[:, i], lw=1.2, label=coordinate_names[i])
    ax.set_ylabel("q (rad or m)")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=3, loc="upper right")
    ax.grid(alpha=0.3)
    colours = plt.get_cmap("tab10")
    if len(t):
        edges = np.flatnonzero(np.diff(mode)) + 1
        starts = np.concatenate([[0], edges])
        ends = np.concatenate([edges, [len(t) - 1]])
        for s, e in zip(starts, ends, strict=True):
            m = int(mode[s])
            strip.axvspan(t[s], t[e], color=colours(m % 10), alpha=0.6)
            strip.text(0.5 * (t[s] + t[e]), 0.5, mode_labels[m], ha="center", va="center",
                       fontsize=7, clip_on=True)
    strip.set_yticks([])
    strip.set_xlabel("t (s)")
    fig.tight_layout()
    suffix = path.suffix.lower().lstrip(".") or "png"
    atomic_write(path, lambda f: fig.savefig(f, format=suffix, dpi=110), binary=True)
    plt.close(fig)
    return path

"""Draw the mode graph that :func:`reactdsl.graph.modes.expand` derived from a task.

Two outputs:

- :func:`to_dot` gives Graphviz DOT text (for users who have Graphviz, or for diffing);
- :func:`render` writes ``.dot``, ``.svg`` or ``.png`` (chosen by the path's suffix). SVG and
  PNG are drawn with matplotlib, so Graphviz need not be installed.

Layout of the picture (deterministic; the DOT text gets the same layers as ``rank=same``
groups and leaves the order within them to Graphviz): modes are put in layers by their number
of grasps (0 = every object placed, 1 = one object held, 2 = two grasps, e.g. a handover),
drawn as columns from left to right. Every transition is one pick, place or regrasp event, so it
changes the number of grasps by exactly one and joins neighbouring layers. Within a layer,
modes start in index order and are reordered by barycentre sweeps, then by adjacent swaps,
to reduce edge crossings; ties keep the earlier order, so the same graph always gives the
same picture.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..files import atomic_write
from ..graph.modes import Mode, ModeGraph, ObjectState

SUPPORTED = (".dot", ".png", ".svg")
"""Suffixes :func:`render` can write."""

# Colours shared by the DOT text and the matplotlib picture.
_START_EDGE = "#1f4fbf"
_START_FILL = "#dde7fb"
_GOAL_EDGE = "#1b7a1b"
_GOAL_FILL = "#c9efc9"
_NODE_EDGE = "#555555"
_NODE_FILL = "#ffffff"
_HELD_TEXT = "#a04000"
_EDGE = "#8a8a8a"
_REGRASP_EDGE = "#8e44ad"
_PATH = "#e67e22"
"""Transitions (and modes) an episode took."""


def path_edges(path: Sequence[int]) -> dict[tuple[int, int], list[int]]:
    """Undirected transition -> the step numbers (1, 2, …) at which a mode path took it."""
    out: dict[tuple[int, int], list[int]] = {}
    step = 0
    for a, b in zip(path, path[1:], strict=False):
        if a != b:
            step += 1
            out.setdefault((min(a, b), max(a, b)), []).append(step)
    return out


# --------------------------------------------------------------------------- labels


def state_text(state: ObjectState) -> str:
    """``closed`` for a placement, ``held (left_top + right_side)`` for a grasp set."""
    if isinstance(state, frozenset):
        return f"held ({' + '.join(sorted(state))})"
    return state


def object_lines(mode: Mode) -> list[str]:
    """One ``object: state`` line per object of the mode (in the graph's object order)."""
    return [f"{obj}: {state_text(s)}" for obj, s in mode.states] or ["(no objects)"]


def _header(graph: ModeGraph, i: int) -> str:
    marks = [m for m, on in (("start", i == graph.start), ("goal", i in graph.goal)) if on]
    return f"mode {i}" + (f" — {', '.join(marks)}" if marks else "")


def _is_regrasp(graph: ModeGraph, a: int, b: int) -> bool:
    """Whether the transition a–b changes a grasp set into another (a handover step)."""
    for (_, sa), (_, sb) in zip(graph.modes[a].states, graph.modes[b].states, strict=True):
        if sa != sb:
            return isinstance(sa, frozenset) and isinstance(sb, frozenset)
    return False


# --------------------------------------------------------------------------- layout


def layer_of(mode: Mode) -> int:
    """The layer of a mode: its number of grasps."""
    return len(mode.grasps())


def layers(graph: ModeGraph, sweeps: int = 12) -> list[list[int]]:
    """Mode indices per layer (layer k = modes with k grasps; empty layers dropped), each
    layer ordered to reduce edge crossings. Deterministic."""
    ranks = sorted({layer_of(m) for m in graph.modes})
    order = [[m.index for m in graph.modes if layer_of(m) == r] for r in ranks]
    if len(order) < 2:
        return order
    nbrs: dict[int, set[int]] = {m.index: set() for m in graph.modes}
    for a, b in graph.transitions:
        nbrs[a].add(b)
        nbrs[b].add(a)
    layer_index = {i: k for k, layer in enumerate(order) for i in layer}

    def coords(layer: list[int]) -> dict[int, float]:
        # centred positions, so that layers of different sizes line up
        mid = (len(layer) - 1) / 2
        return {i: p - mid for p, i in enumerate(layer)}

    def reorder(k: int, ref: int) -> None:
        here, there = coords(order[k]), coords(order[ref])

        def key(i: int) -> tuple[float, float]:
            near = [there[j] for j in nbrs[i] if layer_index[j] == ref]
            return (sum(near) / len(near) if near else here[i], here[i])

        order[k] = sorted(order[k], key=key)

    best = [list(layer) for layer in order]
    best_cross = crossings(graph, best)
    for _ in range(sweeps):
        for k in range(1, len(order)):
            reorder(k, k - 1)
        for k in range(len(order) - 2, -1, -1):
            reorder(k, k + 1)
        c = crossings(graph, order)
        if c < best_cross:
            best, best_cross = [list(layer) for layer in order], c
        if best_cross == 0:
            break
    # greedy adjacent transpositions, first improvement, until none helps
    improved = True
    while improved and best_cross > 0:
        improved = False
        for layer in best:
            for p in range(len(layer) - 1):
                layer[p], layer[p + 1] = layer[p + 1], layer[p]
                c = crossings(graph, best)
                if c < best_cross:
                    best_cross, improved = c, True
                else:
                    layer[p], layer[p + 1] = layer[p + 1], layer[p]
    return best


def crossings(graph: ModeGraph, order: Sequence[Sequence[int]]) -> int:
    """Number of pairwise crossings of the straight edges between neighbouring layers."""
    where = {i: (k, p) for k, layer in enumerate(order) for p, i in enumerate(layer)}
    spans: dict[int, list[tuple[int, int]]] = {}
    for a, b in graph.transitions:
        (ka, pa), (kb, pb) = where[a], where[b]
        if ka == kb:
            continue
        if ka > kb:
            (ka, pa), (kb, pb) = (kb, pb), (ka, pa)
        spans.setdefault(ka, []).append((pa, pb))
    total = 0
    for edges in spans.values():
        for x in range(len(edges)):
            for y in range(x + 1, len(edges)):
                (a1, b1), (a2, b2) = edges[x], edges[y]
                if (a1 - a2) * (b1 - b2) < 0:
                    total += 1
    return total


def _layer_title(graph: ModeGraph, layer: list[int]) -> str:
    k = layer_of(graph.modes[layer[0]])
    if k == 0:
        text = "all placed"
    else:
        text = f"{k} grasp{'s' if k != 1 else ''}"
        handover = any(isinstance(s, frozenset) and len(s) > 1
                       for i in layer for _, s in graph.modes[i].states)
        if handover:
            text += " (handover)"
    return f"{text} · {len(layer)} mode{'s' if len(layer) != 1 else ''}"


# --------------------------------------------------------------------------- DOT


def _dot_quote(text: str) -> str:
    """A DOT double-quoted string: backslashes and quotes escaped, newlines as ``\\n``."""
    body = (text.replace("\\", "\\\\").replace('"', '\\"')
            .replace("\r\n", "\n").replace("\r", "\n").replace("\n", "\\n"))
    return f'"{body}"'


def to_dot(graph: ModeGraph, title: str, path: Sequence[int] = ()) -> str:
    """Graphviz DOT text of the mode graph: one box per mode labelled with its object states
    (one line per object), the start mode bold and blue, goal modes double-bordered and
    green, undirected edges (handover steps dashed purple), one ``rank=same`` group per
    layer."""
    out = [
        f"// mode graph: {len(graph.modes)} modes, {len(graph.transitions)} transitions,"
        f" start {graph.start}, goal {sorted(graph.goal)}",
        f"graph {_dot_quote(title)} {{",
        f"  label={_dot_quote(title)}; labelloc=t; fontsize=18; rankdir=LR;"
        " nodesep=0.25; ranksep=1.2;",
        '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=11,'
        f' color="{_NODE_EDGE}", fillcolor="{_NODE_FILL}"];',
        f'  edge [color="{_EDGE}"];',
    ]
    for layer in layers(graph):
        out.append(f"  {{ rank=same; {' '.join(f'm{i};' for i in layer)} }}"
                   f"  // {_layer_title(graph, layer)}")
    for mode in graph.modes:
        i = mode.index
        attrs = [f"label={_dot_quote(chr(10).join([_header(graph, i), *object_lines(mode)]))}"]
        if i in graph.goal:
            attrs += ["peripheries=2", f'color="{_GOAL_EDGE}"', f'fillcolor="{_GOAL_FILL}"']
        if i == graph.start:
            attrs += ["penwidth=3", f'color="{_START_EDGE}"']
            if i not in graph.goal:
                attrs.append(f'fillcolor="{_START_FILL}"')
        out.append(f"  m{i} [{', '.join(attrs)}];")
    taken = path_edges(path)
    for a, b in graph.transitions:
        extra = f' [style=dashed, color="{_REGRASP_EDGE}"]' if _is_regrasp(graph, a, b) else ""
        steps = taken.get((min(a, b), max(a, b)))
        if steps:
            extra = (f' [color="{_PATH}", penwidth=3, '
                     f'label={_dot_quote(",".join(map(str, steps)))}]')
        out.append(f"  m{a} -- m{b}{extra};")
    out.append("}")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- picture


def _font_size(n_modes: int) -> float:
    """Label font size in points: larger for small graphs (the figure grows with the
    graph, so 20+ modes stay readable at 9 pt)."""
    if n_modes <= 6:
        return 11.0
    if n_modes <= 16:
        return 10.0
    if n_modes <= 40:
        return 9.0
    return 8.0


def _figure(graph: ModeGraph, title: str, path: Sequence[int] = ()):  # -> Figure
    # Object-oriented matplotlib API: a Figure with an Agg canvas, no pyplot, so no
    # display and no change of the process-wide backend.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.font_manager import FontProperties
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyBboxPatch, Patch
    from matplotlib.textpath import TextToPath

    order = layers(graph)
    fs = _font_size(len(graph.modes))
    measure = TextToPath()

    def width_in(text: str, bold: bool = False, size: float = fs) -> float:
        prop = FontProperties(family="DejaVu Sans", size=size,
                              weight="bold" if bold else "normal")
        return measure.get_text_width_height_descent(text, prop, ismath=False)[0] / 72

    line_h = fs * 1.45 / 72
    pad_x, pad_y = 0.14, 0.09
    labels = {m.index: object_lines(m) for m in graph.modes}
    text_w = max(max(width_in(_header(graph, i), bold=True),
                     *(width_in(t, bold=True) for t in labels[i])) for i in labels)
    n_lines = 1 + max(len(v) for v in labels.values())
    bw, bh = text_w + 2 * pad_x, n_lines * line_h + 2 * pad_y
    tallest = max(len(layer) for layer in order)
    vgap = max(0.22, 0.35 * bh)
    col_gap = min(4.0, max(1.6, 0.55 + 0.2 * tallest)) if len(order) > 1 else 0.0
    margin = 0.35

    # legend entries (only the kinds that occur)
    regrasp = any(_is_regrasp(graph, a, b) for a, b in graph.transitions)
    start_is_goal = graph.start in graph.goal
    handles = [
        Patch(facecolor=_GOAL_FILL if start_is_goal else _START_FILL, edgecolor=_START_EDGE,
              linewidth=2.5, label="start mode" + (" (also a goal)" if start_is_goal else "")),
        Patch(facecolor=_GOAL_FILL, edgecolor=_GOAL_EDGE, linewidth=1.5,
              label=f"goal mode{'s' if len(graph.goal) != 1 else ''} (double border)"),
        Line2D([], [], color=_EDGE, linewidth=1.4, label="pick / place"),
    ]
    if regrasp:
        handles.append(Line2D([], [], color=_REGRASP_EDGE, linewidth=1.4, linestyle="--",
                              label="regrasp (handover step)"))
    taken = path_edges(path)
    if path:
        handles.append(Line2D([], [], color=_PATH, linewidth=3.5,
                              label="path taken (step numbers)"))
    handles.append(Line2D([], [], color=_HELD_TEXT, marker="s", linestyle="none",
                          label="held object (bold)"))
    legend_fs = fs
    entry_w = [width_in(h.get_label(), size=legend_fs) + 0.75 for h in handles]

    graph_w = len(order) * bw + (len(order) - 1) * col_gap
    title_fs = fs + 5
    width = max(graph_w, width_in(title, bold=True, size=title_fs)) + 2 * margin
    # legend in one row if it fits, otherwise in two columns
    ncol = len(handles) if sum(entry_w) <= width - 2 * margin else 2
    if ncol == 2:
        width = max(width, max(entry_w) * 2 + 2 * margin)
    legend_rows = -(-len(handles) // ncol)
    title_h = title_fs * 1.6 / 72
    legend_h = legend_rows * legend_fs * 1.9 / 72 + 0.1
    head_h = fs * 1.8 / 72
    body_h = tallest * bh + (tallest - 1) * vgap
    height = margin + title_h + legend_h + head_h + body_h + margin

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_axis_off()

    ax.text(width / 2, height - margin, title, ha="center", va="top", fontsize=title_fs,
            fontweight="bold", gid="title")
    legend_top = height - margin - title_h
    ax.legend(handles=handles, loc="upper center", ncol=ncol, fontsize=legend_fs,
              frameon=False, bbox_to_anchor=(width / 2, legend_top),
              bbox_transform=ax.transData, handlelength=2.0, columnspacing=1.6,
              borderaxespad=0.0)

    x0 = (width - graph_w) / 2 + bw / 2
    body_top = legend_top - legend_h - head_h
    centre: dict[int, tuple[float, float]] = {}
    for k, layer in enumerate(order):
        x = x0 + k * (bw + col_gap)
        ax.text(x, body_top + head_h * 0.35, _layer_title(graph, layer), ha="center",
                va="bottom", fontsize=fs, color="#444444", fontstyle="italic")
        # shorter layers spread over the full height (equal slots): flatter edges
        slot = (body_h + vgap) / len(layer)
        for p, i in enumerate(layer):
            centre[i] = (x, body_top - (p + 0.5) * slot + vgap / 2)

    where = {i: k for k, layer in enumerate(order) for i in layer}
    for a, b in graph.transitions:
        (xa, ya), (xb, yb) = centre[a], centre[b]
        if where[a] != where[b]:  # from the facing sides of the two boxes
            sa = 1 if xb > xa else -1
            xa, xb = xa + sa * bw / 2, xb - sa * bw / 2
        rg = _is_regrasp(graph, a, b)
        ax.add_line(Line2D([xa, xb], [ya, yb], color=_REGRASP_EDGE if rg else _EDGE,
                           linewidth=1.2, linestyle="--" if rg else "-", zorder=1,
                           gid=f"edge-{a}-{b}"))
        steps = taken.get((min(a, b), max(a, b)))
        if steps:
            ax.add_line(Line2D([xa, xb], [ya, yb], color=_PATH, linewidth=3.5, alpha=0.85,
                               zorder=1.5, gid=f"path-{a}-{b}"))
            ax.text((xa + xb) / 2, (ya + yb) / 2, ",".join(map(str, steps)), ha="center",
                    va="center", fontsize=fs, color="white", fontweight="bold", zorder=5,
                    bbox={"boxstyle": "round,pad=0.2", "facecolor": _PATH, "edgecolor": "none"})

    visited = set(path)
    for mode in graph.modes:
        i = mode.index
        x, y = centre[i]
        if i in visited:  # a halo behind the modes the episode was in
            d = 0.1
            ax.add_patch(FancyBboxPatch((x - bw / 2 - d, y - bh / 2 - d), bw + 2 * d,
                                        bh + 2 * d, boxstyle="round,pad=0,rounding_size=0.12",
                                        facecolor=_PATH, edgecolor="none", alpha=0.45,
                                        zorder=1.8, gid=f"visited-{i}"))
        goal, start = i in graph.goal, i == graph.start
        face = _GOAL_FILL if goal else _START_FILL if start else _NODE_FILL
        edge = _START_EDGE if start else _GOAL_EDGE if goal else _NODE_EDGE
        if goal:  # outer ring of the double border
            d = 0.05
            ax.add_patch(FancyBboxPatch((x - bw / 2 - d, y - bh / 2 - d), bw + 2 * d,
                                        bh + 2 * d, boxstyle="round,pad=0,rounding_size=0.09",
                                        facecolor="none", edgecolor=_GOAL_EDGE,
                                        linewidth=1.3, zorder=2))
        ax.add_patch(FancyBboxPatch((x - bw / 2, y - bh / 2), bw, bh,
                                    boxstyle="round,pad=0,rounding_size=0.06",
                                    facecolor=face, edgecolor=edge,
                                    linewidth=2.8 if start else 1.3, zorder=3,
                                    gid=f"mode-{i}"))
        ty = y + bh / 2 - pad_y - line_h / 2
        ax.text(x - bw / 2 + pad_x, ty, _header(graph, i), ha="left", va="center",
                fontsize=fs, fontweight="bold", zorder=4,
                color=_START_EDGE if start else _GOAL_EDGE if goal else "#222222")
        for t, (_, s) in zip(labels[i], mode.states or [(None, "")], strict=True):
            ty -= line_h
            held = isinstance(s, frozenset)
            ax.text(x - bw / 2 + pad_x, ty, t, ha="left", va="center", fontsize=fs,
                    fontweight="bold" if held else "normal",
                    color=_HELD_TEXT if held else "#222222", zorder=4)
    return fig


def render(graph: ModeGraph, path: Path, title: str, mode_path: Sequence[int] = ()) -> None:
    """Write the mode graph to ``path``; its suffix picks the format: ``.dot`` (the text of
    :func:`to_dot`), ``.svg`` or ``.png`` (drawn with matplotlib). The file is written
    atomically (a temporary file in the same folder, then renamed); missing parent folders
    are created. Any other suffix raises ``ValueError``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED:
        raise ValueError(f"{path}: unsupported suffix {path.suffix or '(none)'!r}; "
                         f"supported: {', '.join(SUPPORTED)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".dot":
        text = to_dot(graph, title, mode_path)
        atomic_write(path, lambda f: f.write(text))
        return
    import matplotlib

    rc = {"svg.fonttype": "none",   # SVG text stays text (searchable, selectable)
          "svg.hashsalt": "reactdsl-modegraph",  # stable clip-path ids
          "font.family": "DejaVu Sans", "path.simplify": False}
    with matplotlib.rc_context(rc):
        fig = _figure(graph, title, mode_path)
        fmt = suffix[1:]
        meta = {"Date": None} if fmt == "svg" else {"Software": None}
        atomic_write(path, lambda f: fig.savefig(f, format=fmt, dpi=120, metadata=meta,
                                                  facecolor="white"), binary=True)

"""The report's figures, PNG only: few lines a panel, each with its own colour, marker and line
style, the legend outside the data, log axes where sizes span decades, labels placed apart, the
device and commit in the figure's title line. Every function returns the path written, or None
where there is nothing to plot."""

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

# Log axes' ticks as plain numbers (0.1, 10, 300), not powers.
_PLAIN = FuncFormatter(lambda v, _: f"{v:g}")

DPI = 90
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*", "<", ">"]
LINES = ["-", "--", "-.", ":"]
# PNG files with no date or software stamp: the same results give the same bytes.
METADATA = {"Software": None}


def style(i):
    """The i-th series' colour, marker and line style: consecutive series differ in all three."""
    return {"color": COLOURS[i % len(COLOURS)], "marker": MARKERS[i % len(MARKERS)], "linestyle": LINES[i % len(LINES)]}


def _save(fig, path):
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=DPI, metadata=METADATA)
    plt.close(fig)
    return path


def _log2_ticks(ax, xs):
    """Sizes as 1K, 4K, 1M on a log axis of base 2."""
    ax.set_xscale("log", base=2)
    lo, hi = min(xs), max(xs)
    ticks = [2**k for k in range(int(math.log2(lo)), int(math.log2(hi)) + 1) if lo <= 2**k <= hi]
    if len(ticks) > 8:
        ticks = ticks[:: math.ceil(len(ticks) / 8)]
    ax.set_xticks(ticks)
    ax.set_xticklabels([size_label(t) for t in ticks])
    ax.minorticks_off()


def size_label(n):
    n = int(n)
    if n >= 1 << 20 and n % (1 << 20) == 0:
        return f"{n >> 20}M"
    if n >= 1 << 10 and n % (1 << 10) == 0:
        return f"{n >> 10}K"
    return str(n)


def lines(path, panels, title, figsize=None):
    """Line charts side by side. panels: [{"title", "xlabel", "ylabel", "series": {label: [(x, y)]},
    "sizes": x are object counts (log 2 axis), "ylog": log y, "reference": {label: [(x, y)]}}].
    One legend for the figure, right of the panels."""
    panels = [p for p in panels if any(p["series"].values())]
    if not panels:
        return None
    labels = []
    for p in panels:
        labels += [label for label in list(p["series"]) + list(p.get("reference", {})) if label not in labels]
    # Margins in inches, fixed (a layout engine would cost a draw more a figure): the axes, then the
    # legend's column to their right.
    width, height, panel = 4.3 * len(panels) + 3.1, 3.6, 4.3
    fig, axes = plt.subplots(1, len(panels), figsize=figsize or (width, height), squeeze=False)
    fig.subplots_adjust(
        left=0.8 / width,
        right=(panel * len(panels) - 0.2) / width,
        bottom=0.55 / height,
        top=1 - 0.55 / height,
        wspace=1.0 / (panel - 1.0),
    )
    for ax, p in zip(axes[0], panels):
        xs = []
        for label, points in p["series"].items():
            if not points:
                continue
            x, y = zip(*sorted(points))
            xs += x
            ax.plot(x, y, label=label, markersize=5, linewidth=1.4, **style(labels.index(label)))
        for label, points in p.get("reference", {}).items():
            x, y = zip(*sorted(points))
            ax.plot(x, y, label=label, color="black", linestyle=(0, (6, 2)), linewidth=1.2, marker="|", markersize=8)
        if p.get("sizes", True):
            _log2_ticks(ax, xs)
        elif p.get("xlog2"):
            ax.set_xscale("log", base=2)
            ax.set_xticks(sorted(set(xs)))
            ax.set_xticklabels([str(int(x)) for x in sorted(set(xs))])
            ax.minorticks_off()
        if p.get("ylog", True):
            ax.set_yscale("log")
            ys = [y for points in p["series"].values() for _, y in points if y > 0]
            if ys and math.log10(max(ys) / min(ys)) <= 2:  # a narrow range: 1, 2, 5 a decade
                ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            ax.yaxis.set_major_formatter(_PLAIN)
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_title(p.get("title", ""), fontsize=10)
        ax.set_xlabel(p.get("xlabel", "objects N"))
        ax.set_ylabel(p.get("ylabel", ""))
        ax.grid(True, which="major", alpha=0.3)
    handles = {}
    for ax in axes[0]:
        for h, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, h)
    fig.legend(
        handles.values(),
        handles.keys(),
        loc="upper left",
        fontsize=8,
        frameon=False,
        bbox_to_anchor=((panel * len(panels) - 0.05) / width, 1 - 0.45 / height),
    )
    fig.suptitle(title, fontsize=9, x=0.01, ha="left")
    return _save(fig, path)


def bars(path, panels, title):
    """Horizontal bars, one panel each with its own log axis (a 4096-object frame and a 1M one never
    share an axis), coloured by group. panels: [{"title", "xlabel", "bars": [(label, value, group)]}]."""
    panels = [p for p in panels if p["bars"]]
    if not panels:
        return None
    height = max(len(p["bars"]) for p in panels)
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.6 * len(panels) + 2.2, 0.9 + 0.26 * height), layout="constrained", squeeze=False
    )
    for ax, p in zip(axes[0], panels):
        labels = [b[0] for b in p["bars"]]
        values = [b[1] for b in p["bars"]]
        groups = sorted({b[2] for q in panels for b in q["bars"]})
        ax.barh(
            range(len(values)),
            values,
            color=[COLOURS[groups.index(b[2]) % len(COLOURS)] for b in p["bars"]],
            height=0.65,
        )
        ax.set_yticks(range(len(values)))
        ax.set_yticklabels(labels, fontsize=8)
        ax.invert_yaxis()
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(_PLAIN)
        ax.set_xlim(min(values) / 1.6, max(values) * 2.2)
        for i, v in enumerate(values):
            ax.text(v * 1.06, i, f"{v:.3g}", va="center", fontsize=7)
        ax.set_title(p.get("title", ""), fontsize=10)
        ax.set_xlabel(p.get("xlabel", ""))
        ax.grid(True, axis="x", which="major", alpha=0.3)
    fig.suptitle(title, fontsize=9, x=0.01, ha="left")
    return _save(fig, path)


def dots(path, rows, xlabel, title):
    """A dot plot: one line a row (a precision and the errors it makes, say), one marker a series on
    it (a narrow phase) at its value on a log x axis; the row's label names it, the legend the
    series: no label is printed inside the axes, so none overprints another.
    rows: [(row label, {series label: x})], top row first."""
    rows = [(label, points) for label, points in rows if points]
    if not rows:
        return None
    names = []
    for _, points in rows:
        names += [n for n in points if n not in names]
    fig, ax = plt.subplots(figsize=(9.5, 0.9 + 0.42 * len(rows)), layout="constrained")
    for y, (_, points) in enumerate(rows):
        ax.axhline(y, color="0.85", linewidth=0.8, zorder=1)
        for name, x in points.items():
            i = names.index(name)
            # Each series a little above or below the row's line: equal times stay apart.
            dy = 0.28 * (i / max(1, len(names) - 1) - 0.5)
            ax.scatter(
                [x],
                [y + dy],
                color=COLOURS[i % len(COLOURS)],
                marker=MARKERS[i % len(MARKERS)],
                s=40,
                zorder=3,
                label=name,
            )
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([label for label, _ in rows], fontsize=8)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(_PLAIN)
    ax.set_xlabel(xlabel)
    ax.grid(True, axis="x", which="major", alpha=0.3)
    handles = {}
    for h, label in zip(*ax.get_legend_handles_labels()):
        handles.setdefault(label, h)
    fig.legend(handles.values(), handles.keys(), loc="outside right upper", fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=9, x=0.01, ha="left")
    return _save(fig, path)

"""Figures with matplotlib, each written as PNG and SVG. Every function returns the paths written,
or an empty list when the rows hold nothing to plot."""
import os
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
# The same results give the same files: fixed SVG ids, no dates (regenerating changes no figure).
matplotlib.rcParams["svg.hashsalt"] = "collide-lab"
import matplotlib.pyplot as plt  # noqa: E402

from .results import BASELINE  # noqa: E402


def _save(fig, folder, stem):
    os.makedirs(folder, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        path = os.path.join(folder, f"{stem}.{ext}")
        fig.savefig(path, dpi=120, bbox_inches="tight", metadata={"Date": None} if ext == "svg" else None)
        paths.append(path)
    plt.close(fig)
    return paths


def _series(rows, x_of, y_of):
    series = defaultdict(list)
    for r in rows:
        y = y_of(r)
        if y is not None:
            series[r.label].append((x_of(r), y))
    return {label: sorted(points) for label, points in sorted(series.items()) if points}


def _line_plot(series, xlabel, ylabel, title, folder, stem, loglog=True):
    if not series:
        return []
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, points in series.items():
        xs, ys = zip(*points)
        ax.plot(xs, ys, marker="o", label=label)
    if loglog:
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, folder, stem)


def time_against_objects(rows, folder, stem="time_vs_objects"):
    return _line_plot(_series(rows, lambda r: r.objects, lambda r: r.ms_per_frame), "objects N", "ms per frame",
                      "Time per frame against N (log-log)", folder, stem)


def time_against_triangles(rows, folder, stem="time_vs_triangles"):
    return _line_plot(_series(rows, lambda r: r.triangles, lambda r: r.ms_per_frame), "triangles per object T",
                      "ms per frame", "Time per frame against T (log-log)", folder, stem)


def cost_per_object(rows, folder, stem="cost_per_object"):
    return _line_plot(_series(rows, lambda r: r.objects, lambda r: 1e3 * r.us_per_frame / r.objects), "objects N",
                      "ns per object per frame", "Cost per object against N", folder, stem)


def speedup_against_objects(rows, folder, stem="speedup_vs_objects"):
    base = {(r.scene, r.objects, r.triangles): r.us_per_frame for r in rows if r.pair == BASELINE and r.precision == "double"}
    series = _series([r for r in rows if r.pair != BASELINE], lambda r: r.objects,
                     lambda r: base[(r.scene, r.objects, r.triangles)] / r.us_per_frame
                     if (r.scene, r.objects, r.triangles) in base else None)
    return _line_plot(series, "objects N", "speedup over linked-list + obb-tree", "Speedup against N", folder, stem)


def phase_bars(rows, folder, stem="broad_narrow"):
    """Broad, narrow and transfer time per frame, stacked, one bar per strategy pair and size."""
    if not rows:
        return []
    rows = sorted(rows, key=lambda r: (r.scene, r.objects, r.triangles, r.label))
    labels = [f"{r.label}\n{r.scene} N={r.objects} T={r.triangles}" for r in rows]
    fig, ax = plt.subplots(figsize=(max(6, 0.45 * len(rows)), 5))
    bottom = [0.0] * len(rows)
    for key, name in (("broad_ms", "broad"), ("narrow_ms", "narrow"), ("transfer_ms", "transfer")):
        values = [r.counters.get(key, 0.0) for r in rows]
        ax.bar(range(len(rows)), values, bottom=bottom, label=name)
        bottom = [b + v for b, v in zip(bottom, values)]
    ax.set_xticks(range(len(rows)))
    ax.set_xticklabels(labels, rotation=90, fontsize=6)
    ax.set_ylabel("ms per frame")
    ax.set_title("Broad, narrow and transfer time per frame")
    ax.legend()
    return _save(fig, folder, stem)


def block_size_sweep(rows, folder, stem="block_size"):
    """Time against threads per block, for rows carrying a block_size counter (GPU strategies)."""
    rows = [r for r in rows if "block_size" in r.counters]
    return _line_plot(_series(rows, lambda r: r.counters["block_size"], lambda r: r.ms_per_frame), "threads per block",
                      "ms per frame", "Block-size sweep", folder, stem)


def time_against_errors(rows, folder, stem="time_vs_errors"):
    """The accuracy study: mean time per frame against errors (false negatives plus positives
    against the exact oracle), one point per narrow phase and precision."""
    points = defaultdict(list)
    for r in rows:
        if "false_negatives" in r.counters:
            points[f"{r.narrow} ({r.mode})"].append(r)
    if not points:
        return []
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, group in sorted(points.items()):
        t = sum(r.us_per_frame for r in group) / len(group)
        e = sum(r.counters["false_negatives"] + r.counters["false_positives"] for r in group)
        ax.scatter([t], [e], label=label)
        ax.annotate(label, (t, e), fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_xlabel("mean us per frame (extreme scenes, two objects)")
    ax.set_ylabel("false negatives + false positives")
    ax.set_title("Speed against accuracy")
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, folder, stem)

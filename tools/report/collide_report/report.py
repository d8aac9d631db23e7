"""Regenerates report/REPORT.md from the newest result file of each suite in results/."""
import argparse
import os

from . import plots, tables
from .results import latest_per_suite

RERUN = """To rerun: on the GPU machine, `scripts/gpu run` (or anywhere, `build/bin/collide bench --suite NAME`)
writes `results/NAME-<device>-<date>.json`; then `python3 scripts/report` regenerates this file."""


def _figure_links(paths, report_dir):
    return "".join(f"![{os.path.basename(p)}]({os.path.relpath(p, report_dir)})\n" for p in paths if p.endswith(".png"))


def _titled(title, intro, table):
    """A table's section (`intro` may be empty), or nothing where the table is empty."""
    return [f"### {title}", ""] + ([intro, ""] if intro else []) + [table] if table else []


def suite_section(result, report_dir):
    out = [f"## Suite `{result.suite}` — {result.context.get('suite_description', '')}", "",
           f"Source: `{os.path.relpath(result.path, os.path.dirname(report_dir))}`. Every number below: {result.provenance()}.",
           ""]
    if result.context.get("filter"):
        out += [f"A partial run: only the benchmarks matching `{result.context['filter']}`.", ""]
    if result.context.get("incomplete"):
        out += [f"**An incomplete run**: {result.context['incomplete']} (killed or failed); "
                "the rows below are those it finished.", ""]
    rows = result.rows
    figures = os.path.join(report_dir, "figures")
    stem = os.path.basename(result.path)[:-5]
    if rows and result.suite == "accuracy":
        out += ["### Errors against the exact oracle", "",
                "Every scene is two objects in one frame (generators/extreme.cpp); the oracle is all-triangles with "
                "CGAL's exact predicates on the double world coordinates.", "", tables.accuracy_summary_markdown(rows),
                "### Scenes where some mode errs", "",
                "miss: a contact the mode did not report; extra: a contact it reported that the oracle does not see.",
                "", tables.accuracy_errors_markdown(rows)]
        paths = plots.time_against_errors(rows, figures, f"{stem}-time_vs_errors")
        if paths:
            out += ["### Figures", "", _figure_links(paths, report_dir)]
    elif rows and result.suite == "mpi":
        out += ["### Strong scaling over MPI ranks", "",
                f"One scene of {rows[0].objects} objects of {rows[0].triangles} triangles, "
                f"{rows[0].broad} + {rows[0].narrow} on every rank (`scripts/mpi_scaling`). Ranks beyond the "
                "machine's cores share them.", "", tables.mpi_scaling_markdown(rows)]
    elif rows and result.suite == "peers":
        out += ["### Our best GPU pipeline against the best peer", "",
                "Peers: FCL (DynamicAABBTreeCollisionManager, BVHModel OBBRSS or OBB meshes) and Bullet (btDbvtBroadphase, "
                "btGImpactMeshShape), both in double, on the same scenes in the same run.", "",
                tables.peers_headline_markdown(rows),
                "### Agreement with the exact oracle", "",
                "Missed: contacts the oracle sees that the pipeline did not report; reported apart: pairs it reported "
                "that the oracle sees apart. Where a pipeline and the oracle disagree, the oracle is right: its answers "
                "are exact predicates' on the same double world coordinates (computed here as obb-tree's filtered "
                "mode, which the tests hold equal to all-triangles' exact mode).", "",
                tables.peers_agreement_markdown(rows),
                "### Every pipeline", "", tables.full_table_markdown(rows)]
    elif rows:
        out += ["### Speedup over the CPU baseline (linked-list + obb-tree)", "", tables.seed_table_markdown(rows),
                "### Every strategy pair", "",
                "Broad ms is the host's wall time of the broad phase; of it, device is the GPU's own work (boxes, "
                "sort, sweep, pair output) and transfer the poses up and pairs down, both timed with CUDA events.", "",
                tables.full_table_markdown(rows)]
        out += _titled("GPU broad phase against a bare CUB radix sort", "", tables.sort_reference_markdown(rows))
        out += _titled("Narrow phases",
                       "Narrow ms is the host's wall time of the narrow phase (and the sort of its output); of it, "
                       "device is the GPU's own work. Throughput is on the narrow phase's wall time. Load imbalance: "
                       "the most tests one pair took over the mean pair's. Chained (the narrow phase queued behind "
                       "the broad phase, one wait a frame), the narrow time holds the broad phase's device work as "
                       "well.",
                       tables.narrow_markdown(rows) if result.suite in ("narrow", "seed", "scaling") else "")
        out += _titled("What chaining the phases saves",
                       "The same strategy pair with the narrow phase queued behind the broad phase on the device "
                       "(one host wait a frame) and with the host waiting for the broad phase's count first "
                       "(`--chain off`).", tables.chaining_markdown(rows))
        out += _titled("What moving the objects on the device saves",
                       "The same strategy pair and scene with the poses replayed from the host (each frame staged in "
                       "pinned memory and uploaded) and with the motion integrated on the device (`simulate "
                       "--motion device`: one kernel moves the objects and writes the poses where the broad phase "
                       "reads them). Moving: the device time of that kernel. The device's frames go on past the "
                       "recorded ones, so the two rows see the same scene at different frames.",
                       tables.motion_markdown(rows))
        out += _titled("gpu-all-triangles' layouts",
                       "A warp a pair (lanes over b's triangles), a thread a pair (every triangle pair in turn), "
                       "batched (a thread a pair whose lanes run their full tests together, across rows), pooled (a "
                       "warp sharing out the surviving rows of its 32 pairs, since 532dfe1; since a9bfc1e the rows "
                       "dealt level by level, every pair's first row before any pair's second, and the full tests "
                       "32 a round), spread (a warp a pair "
                       "sharing out its full tests a lane, since 4361c50), and listed: a thread a pair lists the "
                       "triangle pairs whose boxes overlap, then one full test a thread (`--triangle-layout`); "
                       "\"at most 128 registers\": the kernel capped (`--register-cap 128`, since 3b69dc9). Auto "
                       "picks spread below a few times the threads the card holds at once (since 88950a7; a warp "
                       "a pair from 8c153b5, a thread a pair before), pooled above (since b1b317a; batched before).",
                       tables.layout_markdown(rows))
        out += _titled("The host's side of a GPU frame",
                       "Stage: the frame's poses (and, after a CPU broad phase, its pairs) written into pinned "
                       "memory. Waits: the frame's synchronizations; waited: the time the host sat blocked in them, "
                       "which holds the device work it waited for. The rest is the host's own work between them.",
                       tables.host_side_markdown(rows))
        out += _titled("The device's side of a frame",
                       "With the motion on the device: the phases' device times (each from its first to its last "
                       "operation on its stream), the device's span of the frame from the motion's step to the "
                       "publishing of the hits, what the span holds beyond the phases (the device's gaps between "
                       "them: events, the streams' waits, launches) and what the frame holds beyond the span (the "
                       "device idle while the host launches the frame and takes its hits). Rows with the poses "
                       "resident on the device time the frame once the step has finished (the boxes, the broad and "
                       "narrow phases and the pairs' return: the frame the targets name); their span starts at the "
                       "boxes.",
                       tables.device_span_markdown(rows))
        out += _titled("Launches a frame", "", tables.launches_markdown(rows) if result.suite == "launches" else "")
        paths = []
        by_t = [r for r in rows if r.triangles == 24]
        if len({r.objects for r in by_t}) > 1:
            paths += plots.time_against_objects(by_t, figures, f"{stem}-time_vs_objects")
            paths += plots.speedup_against_objects(by_t, figures, f"{stem}-speedup_vs_objects")
            paths += plots.cost_per_object(by_t, figures, f"{stem}-cost_per_object")
        by_n = [r for r in rows if r.objects == 1024]
        if len({r.triangles for r in by_n}) > 2:
            paths += plots.time_against_triangles(by_n, figures, f"{stem}-time_vs_triangles")
        paths += plots.phase_bars(rows, figures, f"{stem}-broad_narrow")
        paths += plots.block_size_sweep(rows, figures, f"{stem}-block_size")
        if paths:
            out += ["### Figures", "", _figure_links(paths, report_dir)]
        csv_path = os.path.join(report_dir, "tables", f"{stem}.csv")
        os.makedirs(os.path.dirname(csv_path), exist_ok=True)
        with open(csv_path, "w") as f:
            f.write(tables.speedup_csv(rows))
        out += [f"CSV: `{os.path.relpath(csv_path, report_dir)}`.", ""]
    else:
        out += ["No benchmark ran in this suite.", ""]
    if result.skipped:
        out += ["### Not run", ""] + [f"- {s}" for s in result.skipped] + [""]
    return "\n".join(out)


def peers_headline_section(results, report_dir):
    """The users' first question in one table: every peers file run on a GPU machine, merged, each
    size from the newest file that measured it (partial runs cover different sizes)."""
    newest = {}
    for result in results:
        if result.suite != "peers" or result.context.get("gpu_name", "none") == "none":
            continue
        for (scene, n, t), group in tables.by_size(result.rows).items():
            date = result.context.get("date", "")
            if (scene, n, t) not in newest or date > newest[(scene, n, t)][0]:
                newest[(scene, n, t)] = (date, result, group)
    if not newest:
        return ""
    rows = [r for key in sorted(newest, key=lambda k: (k[1], k[2])) for r in newest[key][2]]
    sources = sorted({(os.path.relpath(res.path, os.path.dirname(report_dir)), res.provenance())
                      for _, res, _ in newest.values()})
    return "\n".join(["## Headline: our best GPU pipeline against the best peer", "",
                      "Every size of the peers suite run on a GPU machine, each from the newest file that measured it "
                      "(FCL and Bullet on that machine's CPU, in the same run as ours). Sources:", ""]
                     + [f"- `{path}`: {where}" for path, where in sources]
                     + ["", tables.peers_headline_markdown(rows)])


def build_report(results_dir, report_dir):
    results = latest_per_suite(results_dir)
    os.makedirs(report_dir, exist_ok=True)
    parts = ["# collide-lab benchmark report", "",
             "Generated by `scripts/report` from the committed result files; do not edit by hand. Times are "
             "per frame (one broad plus narrow phase), averaged over the timed frames after a warm-up pass.", "",
             RERUN, ""]
    headline = peers_headline_section(results, report_dir)
    if headline:
        parts.append(headline)
    order = {"seed": 0, "peers": 0.5, "narrow": 1, "accuracy": 2, "movement": 3, "scaling": 4, "launches": 5, "blocksize": 6,
             "quick": 7, "mpi": 8}
    for result in sorted(results, key=lambda r: (order.get(r.suite, 9), r.path)):
        parts.append(suite_section(result, report_dir))
    text = "\n".join(parts)
    path = os.path.join(report_dir, "REPORT.md")
    with open(path, "w") as f:
        f.write(text)
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--results", default="results", help="folder of result JSON files")
    parser.add_argument("--report", default="report", help="folder of the generated report")
    args = parser.parse_args(argv)
    print(build_report(args.results, args.report))

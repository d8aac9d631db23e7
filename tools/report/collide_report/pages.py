"""One page a result file (report/files/<name>.md): every table of the file, and an index of them."""

import os

from . import names, tables

NARROW_INTRO = (
    "Narrow ms is the host's wall time of the narrow phase (and the sort of its output); of it, device is the GPU's "
    "own work. Throughput is on the narrow phase's wall time. Load imbalance: the most tests one pair took over the "
    "mean pair's. Chained (the narrow phase queued behind the broad phase, one wait a frame), the narrow time holds "
    "the broad phase's device work as well."
)
CHAIN_INTRO = (
    "The same strategy pair with the narrow phase queued behind the broad phase on the device (one host wait a "
    "frame) and with the host waiting for the broad phase's count first (`--chain off`)."
)
MOTION_INTRO = (
    "The same strategy pair and scene with the poses replayed from the host (each frame staged in pinned memory and "
    "uploaded) and with the motion integrated on the device (`simulate --motion device`: one kernel moves the "
    "objects and writes the poses where the broad phase reads them). Moving: the device time of that kernel. The "
    "device's frames go on past the recorded ones, so the two rows see the same scene at different frames."
)
LAYOUT_INTRO = (
    "`--triangle-layout`: warp (a warp a pair, lanes over b's triangles), thread (a thread a pair), batched (a "
    "thread a pair whose lanes run their full tests together), pooled (a warp sharing out the surviving rows of its "
    "32 pairs, dealt level by level), spread (a warp a pair sharing out its full tests a lane), listed (the "
    "triangle pairs whose boxes overlap listed, then one full test a thread); `--register-cap`: the kernels' "
    "register cap (auto: the strategy's policy; 0: none)."
)
HOST_INTRO = (
    "Stage: the frame's poses (and, after a CPU broad phase, its pairs) written into pinned memory. Waits: the "
    "frame's synchronizations; waited: the time the host sat blocked in them, which holds the device work it waited "
    "for. The rest is the host's own work between them."
)
SPAN_INTRO = (
    "With the motion on the device: the phases' device times (each from its first to its last operation on its "
    "stream), the device's span of the frame from the motion's step to the publishing of the hits, the gaps between "
    "the phases (events, the streams' waits, launches) and the device idle (the frame less the span). Rows with the "
    "poses resident on the device time the frame once the step has finished; their span starts at the boxes."
)
FULL_INTRO = (
    "Broad ms is the host's wall time of the broad phase; of it, device is the GPU's own work (boxes, sort, sweep, "
    "pair output) and transfer the poses up and pairs down, both timed with CUDA events."
)
ORACLE = (
    "Every scene is two objects in one frame (generators/extreme.cpp); the oracle is all-triangles with CGAL's "
    "exact predicates on the double world coordinates. miss: a contact the mode did not report; extra: a contact it "
    "reported that the oracle does not see."
)


def _titled(title, intro, table):
    """A table's section (`intro` may be empty), or nothing where the table is empty."""
    return [f"## {title}", ""] + ([intro, ""] if intro else []) + [table] if table else []


def header(store, result):
    rel = f"results/{store.rel(result)}".replace(os.sep, "/")
    kind = "canonical run" if store.is_canonical(result) else "archive"
    out = [
        f"# `{rel}`",
        "",
        f"Suite `{result.suite}` ({kind}): {result.description}".rstrip(": ") + ".",
        "",
        f"Every number below: {result.provenance()}.",
        "",
    ]
    if result.filtered:
        out += [f"A partial run: only the benchmarks matching `{names.modern_text(result.context['filter'])}`.", ""]
    if result.incomplete:
        out += [
            f"**An incomplete run**: {result.context['incomplete']} (killed or failed); the rows below are "
            "those it finished.",
            "",
        ]
    return out


def census_page(store, result):
    rel = f"results/{store.rel(result)}".replace(os.sep, "/")
    doc = result.doc
    out = [
        f"# `{rel}`",
        "",
        "`collide census`: a scene's narrow-phase work counted per candidate pair.",
        "",
        "| quantity | value |",
        "|---|---:|",
    ]
    for key, value in doc.items():
        if isinstance(value, dict):
            out += [f"| {key}: {k} | {v:.4g} |" for k, v in value.items()]
        else:
            out.append(f"| {key} | {value:.4g} |" if isinstance(value, float) else f"| {key} | {value} |")
    return "\n".join(out) + "\n"


def file_page(store, result):
    """Every table of one result file."""
    if not result.is_benchmark:
        return census_page(store, result)
    out = header(store, result)
    rows = result.rows
    if not rows:
        out += ["No benchmark ran in this suite.", ""]
    elif result.suite == "accuracy":
        out += [
            "## Errors against the exact oracle",
            "",
            tables.accuracy_summary_markdown(rows),
            "## Scenes where some mode errs",
            "",
            ORACLE,
            "",
            tables.accuracy_errors_markdown(rows),
        ]
    elif result.suite == "mpi":
        out += ["## Strong scaling over MPI ranks", "", tables.mpi_scaling_markdown(rows)]
    elif result.suite == "peers":
        out += [
            "## Our best GPU pipeline against the best peer",
            "",
            tables.peers_headline_markdown(rows),
            "## Agreement with the exact oracle",
            "",
            tables.peers_agreement_markdown(rows),
            "## Every pipeline",
            "",
            tables.full_table_markdown(rows),
        ]
    else:
        out += [
            "## Speedup over the CPU baseline (linked-list + obb-tree)",
            "",
            tables.cuda_port_table_markdown(rows),
            "## Every strategy pair",
            "",
            FULL_INTRO,
            "",
            tables.full_table_markdown(rows),
        ]
        out += _titled("GPU broad phase against a bare CUB radix sort", "", tables.sort_reference_markdown(rows))
        out += _titled("Narrow phases", NARROW_INTRO, tables.narrow_markdown(rows))
        out += _titled("What chaining the phases saves", CHAIN_INTRO, tables.chaining_markdown(rows))
        out += _titled("What moving the objects on the device saves", MOTION_INTRO, tables.motion_markdown(rows))
        out += _titled("gpu-all-triangles' layouts", LAYOUT_INTRO, tables.layout_markdown(rows))
        out += _titled("The host's side of a GPU frame", HOST_INTRO, tables.host_side_markdown(rows))
        out += _titled("The device's side of a frame", SPAN_INTRO, tables.device_span_markdown(rows))
        out += _titled("Launches a frame", "", tables.launches_markdown(rows) if result.suite == "launches" else "")
    if result.skipped:
        out += ["## Not run", ""] + [f"- {s}" for s in result.skipped] + [""]
    return "\n".join(out)


def index_page(store, link):
    """Every result file: the canonical runs by suite and device, then the archive."""
    devices = sorted({d for _, d in store.canonical})
    suites = sorted({s for s, _ in store.canonical})
    out = [
        "# Result files",
        "",
        "`results/<device>/<suite>.json` holds the canonical run of each suite on each device (the newest whole "
        "run); `results/archive/` every other run (older runs, runs of some cases only, the bases and variants "
        "of comparisons, the census), gzipped. One page a file.",
        "",
        "## Canonical runs",
        "",
        "| suite | " + " | ".join(devices) + " |",
        "|---|" + "---|" * len(devices),
    ]
    for suite in suites:
        cells = []
        for device in devices:
            r = store.suite(suite, device)
            cells.append(f"[{r.commit}, {r.date[:10]}]({link(r)})" if r else "—")
        out.append(f"| {suite} | " + " | ".join(cells) + " |")
    out += [
        "",
        "## Archive",
        "",
        "| file | suite | card | commit | date | rows | note |",
        "|---|---|---|---|---|---:|---|",
    ]
    for r in store.archived():
        rel = store.rel(r).replace(os.sep, "/")
        if not r.is_benchmark:
            out.append(f"| [{rel}]({link(r)}) | census | — | — | — | — | |")
            continue
        note = "; ".join(
            n
            for n in (
                "filtered" if r.filtered else "",
                "incomplete" if r.incomplete else "",
                "nothing measured" if not r.rows else "",
            )
            if n
        )
        out.append(
            f"| [{rel}]({link(r)}) | {r.suite} | {r.card} | {r.commit} | {r.date[:10]} | {len(r.rows)} | {note} |"
        )
    return "\n".join(out) + "\n"

"""Markdown tables of result rows. The first, laid out like the earlier CUDA port's: per scene size,
CPU time, GPU time and the speedup over the CPU baseline (V-Collide's linked-list sweep and prune
with RAPID)."""

from collections import defaultdict

from .results import BASELINE, MOTION_LABELS

REGISTER_CAPS = {"auto": "", "0": ", no register cap"}


def by_size(rows):
    sizes = defaultdict(list)
    for r in rows:
        if r.reference:
            continue
        sizes[(r.scene, r.objects, r.triangles)].append(r)
    return dict(sorted(sizes.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2])))


def baseline_of(rows):
    for r in rows:
        if r.pair == BASELINE and r.precision == "double":
            return r
    return None


def speedup_rows(rows):
    """(size key, row, speedup or None) for every row, speedup against the baseline of its size."""
    out = []
    for key, group in by_size(rows).items():
        base = baseline_of(group)
        for r in sorted(group, key=lambda r: r.us_per_frame):
            out.append((key, r, base.us_per_frame / r.us_per_frame if base else None))
    return out


def _fmt_ms(row):
    return "—" if row is None else f"{row.ms_per_frame:.3f}"


def cuda_port_table_markdown(rows):
    """One line per scene size: baseline, best CPU and best GPU strategy pair, their speedups."""
    lines = [
        "| scene | N | T | CPU baseline ms/frame | best CPU pair | ms/frame | speedup | best GPU pair | ms/frame "
        "| speedup |",
        "|---|---:|---:|---:|---|---:|---:|---|---:|---:|",
    ]
    for (scene, n, t), group in by_size(rows).items():
        base = baseline_of(group)
        best = {}
        for device in ("cpu", "gpu"):
            candidates = [r for r in group if r.device == device]
            best[device] = min(candidates, key=lambda r: r.us_per_frame) if candidates else None

        def speed(r, base=base):
            return "—" if r is None or base is None else f"{base.us_per_frame / r.us_per_frame:.2f}x"

        cells = [scene, str(n), str(t), _fmt_ms(base)]
        for device in ("cpu", "gpu"):
            r = best[device]
            cells += ["—" if r is None else r.label, _fmt_ms(r), speed(r)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def full_table_markdown(rows):
    """Every strategy pair at every size, with phase times and work counters."""
    lines = [
        "| scene | N | T | strategy pair | device | ms/frame | speedup | broad ms | of which device "
        "| of which transfer | narrow ms | candidates | colliding |",
        "|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (scene, n, t), r, s in speedup_rows(rows):
        c = r.counters
        device_ms = f"{c['device_ms']:.3f}" if "device_ms" in c else "—"
        lines.append(
            f"| {scene} | {n} | {t} | {r.label} | {r.device} | {r.ms_per_frame:.3f} | "
            f"{'—' if s is None else f'{s:.2f}x'} | {c.get('broad_ms', 0):.3f} | {device_ms} | "
            f"{c.get('transfer_ms', 0):.3f} | {c.get('narrow_ms', 0):.3f} | "
            f"{c.get('candidate_pairs', 0):.1f} | {c.get('colliding_pairs', 0):.1f} |"
        )
    return "\n".join(lines) + "\n"


def sort_reference_markdown(rows):
    """GPU broad phases alone against a bare CUB radix sort of as many (key, value) pairs, measured
    in the same run: their device time (boxes, sort, sweep, pair output) in multiples of the sort."""
    refs = {r.objects: r for r in rows if r.reference}
    lines = [
        "| N | broad phase | device ms/frame | CUB sort ms | device / sort | wall ms (host work and transfers too) "
        "| candidates |",
        "|---:|---|---:|---:|---:|---:|---:|",
    ]
    for r in sorted(rows, key=lambda r: (r.objects, r.counters.get("device_ms", 0))):
        ref = refs.get(r.objects)
        if r.reference or ref is None or r.narrow != "none" or "device_ms" not in r.counters:
            continue
        d = r.counters["device_ms"]
        lines.append(
            f"| {r.objects} | {r.broad} | {d:.3f} | {ref.ms_per_frame:.4f} | {d / ref.ms_per_frame:.1f}x | "
            f"{r.ms_per_frame:.3f} | {r.counters.get('candidate_pairs', 0):.0f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def launches_markdown(rows):
    """Launch-bound frames: device operations and host submissions a frame, with and without graphs."""
    lines = [
        "| N | broad phase | graphs | ms/frame | device ms | transfer ms | device operations | host submissions "
        "| sort passes |",
        "|---:|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in sorted(rows, key=lambda r: (r.objects, r.broad, not r.graphs)):
        c = r.counters
        if "device_operations" not in c:
            continue
        lines.append(
            f"| {r.objects} | {r.broad} | {'on' if r.graphs else 'off'} | {r.ms_per_frame:.3f} | "
            f"{c.get('device_ms', 0):.3f} | {c.get('transfer_ms', 0):.3f} | {c['device_operations']:.1f} | "
            f"{c['host_submissions']:.1f} | {c.get('sort_passes', 0):.1f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def host_side_markdown(rows):
    """The host's side of GPU frames: writing the input into pinned memory, the synchronizations and
    the time blocked in them (which holds the device's work the host waited for), and the rest: the
    host's own work between them (queueing, bookkeeping)."""
    lines = [
        "| N | T | strategy pair | ms/frame | broad stage ms | broad waits | broad waited ms | narrow stage ms "
        "| narrow waits | narrow waited ms | rest of the host ms |",
        "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in sorted(rows, key=lambda r: (r.objects, r.triangles, r.us_per_frame)):
        c = r.counters
        if r.reference or ("host_waits" not in c and "narrow_host_waits" not in c):
            continue
        spent = sum(c.get(k, 0) for k in ("stage_ms", "wait_ms", "narrow_stage_ms", "narrow_wait_ms"))
        cells = [
            f"{c[k]:{fmt}}" if k in c else "—"
            for k, fmt in (
                ("stage_ms", ".3f"),
                ("host_waits", ".1f"),
                ("wait_ms", ".3f"),
                ("narrow_stage_ms", ".3f"),
                ("narrow_host_waits", ".1f"),
                ("narrow_wait_ms", ".3f"),
            )
        ]
        lines.append(
            f"| {r.objects} | {r.triangles} | {r.label} | {r.ms_per_frame:.3f} | {' | '.join(cells)} | "
            f"{r.ms_per_frame - spent:.3f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def device_span_markdown(rows):
    """Where a frame with the motion on the device goes: the phases' device times, the device's span of
    the frame (from the motion's step to the hits' publishing), the gaps between the phases on the
    device (the span less the phases), and the device idle (the frame less the span: the host's
    launches before it, its wake-up and work after it)."""
    lines = [
        "| N | T | strategy pair | ms/frame | moving ms | broad device ms | narrow device ms | device span ms "
        "| gaps between phases ms | device idle ms |",
        "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in sorted(rows, key=lambda r: (r.objects, r.triangles, r.us_per_frame)):
        c = r.counters
        span = c.get("frame_device_ms", 0)
        if r.reference or r.motion not in ("device", "resident") or span <= 0:
            continue
        # Resident: the step ran before the frame's clock started, and its span starts at the boxes.
        moving = c.get("motion_device_ms", 0) if r.motion == "device" else 0
        phases = [c.get(k, 0) for k in ("device_ms", "narrow_device_ms")]
        lines.append(
            f"| {r.objects} | {r.triangles} | {r.label} | {r.ms_per_frame:.3f} | "
            + (f"{moving:.3f}" if r.motion == "device" else "untimed")
            + " | "
            + " | ".join(f"{p:.3f}" for p in phases)
            + f" | {span:.3f} | {span - moving - sum(phases):.3f} | {r.ms_per_frame - span:.3f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def chaining_markdown(rows):
    """What chaining the phases saves: each strategy pair measured chained and unchained in one run."""
    unchained = {(r.objects, r.triangles, r.broad, r.narrow, r.mode): r for r in rows if not r.chained}
    lines = [
        "| N | T | strategy pair | unchained ms/frame | chained ms/frame | saved ms | waits a frame, unchained "
        "| chained |",
        "|---:|---:|---|---:|---:|---:|---:|---:|",
    ]
    waits = lambda r: r.counters.get("host_waits", 0) + r.counters.get("narrow_host_waits", 0)  # noqa: E731
    for r in sorted(rows, key=lambda r: (r.objects, r.triangles, r.us_per_frame)):
        u = unchained.get((r.objects, r.triangles, r.broad, r.narrow, r.mode))
        if (
            not u
            or not r.chained
            or r.reference
            or not r.counters.get("phases_chained")
            or r.motion != "replay"
            or not r.default_policies
        ):
            continue
        lines.append(
            f"| {r.objects} | {r.triangles} | {r.label} | {u.ms_per_frame:.3f} | {r.ms_per_frame:.3f} | "
            f"{u.ms_per_frame - r.ms_per_frame:.3f} | {waits(u):.1f} | {waits(r):.1f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def motion_markdown(rows):
    """What moving the objects on the device saves: each pair with its poses replayed from the host
    (staged, uploaded) beside the same pair and scene with the motion on the device, in one run."""
    replayed = {(r.objects, r.triangles, r.broad, r.narrow, r.mode, r.chained): r for r in rows if r.motion == "replay"}
    lines = [
        "| N | T | strategy pair | poses from the host ms/frame | of which staged + uploaded "
        "| motion on the device ms/frame | of which moving | saved ms |",
        "|---:|---:|---|---:|---:|---:|---:|---:|",
    ]
    for r in sorted(rows, key=lambda r: (r.objects, r.triangles, r.us_per_frame)):
        h = replayed.get((r.objects, r.triangles, r.broad, r.narrow, r.mode, r.chained))
        if r.motion != "device" or not h or not r.default_policies:
            continue
        poses = h.counters.get("stage_ms", 0) + h.counters.get("transfer_ms", 0)
        lines.append(
            f"| {r.objects} | {r.triangles} | {r.label} | {h.ms_per_frame:.3f} | {poses:.3f} | "
            f"{r.ms_per_frame:.3f} | {r.counters.get('motion_device_ms', 0):.3f} | "
            f"{h.ms_per_frame - r.ms_per_frame:.3f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def layout_markdown(rows):
    """gpu-all-triangles' layouts on the same scene in one run: a warp a pair, a thread a pair,
    batched and the listed triangle pairs, beside what auto picked."""
    lines = ["| N | T | strategy pair | layout | ms/frame | narrow device ms |", "|---:|---:|---|---|---:|---:|"]
    shown = [r for r in rows if r.narrow == "gpu-all-triangles" and not r.reference and r.sweep_threads == 0]
    key = lambda r: (r.objects, r.triangles, r.broad, r.mode, r.motion, r.one_block, r.tri_test)  # noqa: E731
    compared = {key(r) for r in shown if r.layout != "auto"}  # auto's rows only beside another layout's
    for r in sorted(shown, key=lambda r: (r.objects, r.triangles, r.motion, r.us_per_frame)):
        if key(r) not in compared:
            continue
        pair = (
            f"{r.broad} + {r.narrow}"
            + ("" if r.motion == "replay" else MOTION_LABELS.get(r.motion, ""))
            + (" (one block)" if r.one_block else "")
            + (" (Moller's test)" if r.tri_test == "moller" else "")
        )
        layout = r.layout + REGISTER_CAPS.get(r.registers, f", at most {r.registers} registers")
        lines.append(
            f"| {r.objects} | {r.triangles} | {pair} | {layout} | {r.ms_per_frame:.3f} | "
            f"{r.counters.get('narrow_device_ms', 0):.3f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def _hand_over(counters):
    if not counters.get("pairs_on_device"):
        return "no"
    return "yes, chained" if counters.get("phases_chained") else "yes"


def narrow_markdown(rows):
    """Narrow phases at work: their time (and the device's part), throughput on their own time, the
    share of candidates that collide, and the load imbalance (slowest pair over mean pair).
    Chained frames' narrow time holds the broad phase's device work too: their rates are low bounds."""
    lines = [
        "| N | T | strategy pair | ms/frame | narrow ms | of which device | box tests/s | triangle tests/s "
        "| colliding share | load imbalance | pairs stay on device |",
        "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in sorted(rows, key=lambda r: (r.objects, r.triangles, r.us_per_frame)):
        c = r.counters
        if r.reference or r.narrow == "none" or "load_imbalance" not in c:
            continue
        device = f"{c['narrow_device_ms']:.3f}" if "narrow_device_ms" in c else "—"
        lines.append(
            f"| {r.objects} | {r.triangles} | {r.label} | {r.ms_per_frame:.3f} | {c.get('narrow_ms', 0):.3f} | "
            f"{device} | {c.get('box_tests_per_s', 0):.3g} | {c.get('triangle_tests_per_s', 0):.3g} | "
            f"{c.get('colliding_share', 0):.2f} | {c['load_imbalance']:.1f} | "
            f"{_hand_over(c)} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def _accuracy_groups(rows):
    """Accuracy rows by narrow phase and precision: (narrow, precision) -> rows."""
    groups = defaultdict(list)
    for r in rows:
        if "false_negatives" in r.counters:
            groups[(r.narrow, r.mode)].append(r)
    return dict(sorted(groups.items()))


def family_of(row):
    return row.scene.split("-", 1)[0]


def accuracy_summary_markdown(rows):
    """Per narrow phase and precision: false negatives and positives against the exact oracle over
    every extreme scene, and the mean time per frame."""
    lines = [
        "| narrow phase | precision | scenes | false negatives | false positives | mean us/frame |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for (narrow, precision), group in _accuracy_groups(rows).items():
        fn = sum(r.counters["false_negatives"] for r in group)
        fp = sum(r.counters["false_positives"] for r in group)
        mean = sum(r.us_per_frame for r in group) / len(group)
        lines.append(f"| {narrow} | {precision} | {len(group)} | {fn:.0f} | {fp:.0f} | {mean:.2f} |")
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def accuracy_errors_markdown(rows):
    """Every scene where some narrow phase and precision disagrees with the oracle."""
    groups = _accuracy_groups(rows)
    keys = list(groups)
    by_scene = defaultdict(dict)
    truth = {}
    for key, group in groups.items():
        for r in group:
            fn, fp = r.counters["false_negatives"], r.counters["false_positives"]
            by_scene[r.scene][key] = "miss" if fn else "extra" if fp else ""
            truth[r.scene] = "collide" if r.counters.get("oracle_pairs", 0) else "apart"
    header = "| scene | oracle | " + " | ".join(f"{n} ({p})" for n, p in keys) + " |"
    lines = [header, "|---|---|" + "---|" * len(keys)]
    for scene in sorted(by_scene):
        cells = [by_scene[scene].get(k, "") for k in keys]
        if any(cells):
            lines.append(f"| {scene} | {truth[scene]} | " + " | ".join(c or "ok" for c in cells) + " |")
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


CPU_PEER_BROADS = ("fcl", "bullet")
GPU_PEER_BROADS = ("warp", "newton-sap", "newton-nxn", "newton-sap-hull")  # bench/peers, on our card
PEER_BROADS = CPU_PEER_BROADS + GPU_PEER_BROADS


def is_peer(row):
    return row.broad in PEER_BROADS


def is_cpu_peer(row):
    return row.broad in CPU_PEER_BROADS


def is_gpu_peer(row):
    return row.broad in GPU_PEER_BROADS and row.device == "gpu"


def is_ours_on_gpu(row):
    """Ours on the GPU, its poses from the host, as the CPU peers take theirs."""
    return row.device == "gpu" and not is_peer(row) and row.motion in ("replay", None)


def is_ours_resident(row):
    """Ours on the GPU from poses resident on the device, as the GPU peers are timed."""
    return row.device == "gpu" and not is_peer(row) and row.motion == "resident"


def errors_of(row):
    """A row's errors against the oracle, as a label's suffix: " [no error]", " [missed M, extra E]",
    or "" where they were not counted."""
    c = row.counters
    if "false_negatives" not in c:
        return ""
    missed, extra = c.get("false_negatives", 0), c.get("false_positives", 0)
    return " [no error]" if not missed and not extra else f" [missed {missed:.0f}, extra {extra:.0f}]"


def peers_headline_markdown(rows):
    """Per scene size: our best GPU pipeline against the best CPU peer (FCL, Bullet), with our CPU
    baseline and best CPU pipeline beside them; and from poses resident on the device (where the
    file has such rows, else as replayed) against the best GPU peer (Warp, Newton). Each pipeline
    with its errors against the oracle where the run counted them."""
    lines = [
        "| N | T | CPU baseline ms | our best CPU | ms | best peer | ms | our best GPU | ms | "
        "GPU speedup over the best peer | best GPU peer | ms | "
        "our best GPU against it (resident poses where run) | ms | GPU speedup over it |",
        "|---:|---:|---:|---|---:|---|---:|---|---:|---:|---|---:|---|---:|---:|",
    ]

    def best(group, pred):
        c = [r for r in group if pred(r)]
        return min(c, key=lambda r: r.us_per_frame) if c else None

    def cell(r):
        return ["—", "—"] if r is None else [r.label + errors_of(r), _fmt_ms(r)]

    for (_, n, t), group in by_size(rows).items():
        base = baseline_of(group)
        cpu = best(group, lambda r: r.device == "cpu" and not is_peer(r))
        peer = best(group, is_cpu_peer)
        gpu = best(group, is_ours_on_gpu)
        gpu_peer = best(group, is_gpu_peer)
        resident = best(group, is_ours_resident) or gpu

        def speedup(them, ours):
            return f"{them.us_per_frame / ours.us_per_frame:.1f}x" if them and ours else "—"

        cells = [str(n), str(t), _fmt_ms(base)] + cell(cpu) + cell(peer) + cell(gpu) + [speedup(peer, gpu)]
        cells += cell(gpu_peer) + cell(resident) + [speedup(gpu_peer, resident)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def peers_agreement_markdown(rows):
    """Every pipeline's errors against the exact oracle, summed over the sizes where it was counted;
    where a row disagrees, the oracle (exact predicates on the double world coordinates) is right."""
    totals = defaultdict(lambda: [0, 0, 0, 0])
    for r in rows:
        c = r.counters
        if "false_negatives" not in c:
            continue
        t = totals[r.label]
        t[0] += 1
        t[1] += c["false_negatives"]
        t[2] += c["false_positives"]
        t[3] += c.get("oracle_pairs", 0)
    lines = [
        "| pipeline | scenes | contacts (oracle, all frames) | missed | reported apart |",
        "|---|---:|---:|---:|---:|",
    ]
    for label, (scenes, fn, fp, truth) in sorted(totals.items()):
        lines.append(f"| {label} | {scenes} | {truth:.0f} | {fn:.0f} | {fp:.0f} |")
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def mpi_scaling_markdown(rows):
    """collide_mpi's strong scaling: time a frame per rank count, speedup and efficiency against
    one rank, and where the time went on rank 0."""
    rows = sorted((r for r in rows if r.ranks), key=lambda r: r.ranks)
    one = next((r for r in rows if r.ranks == 1), None)
    lines = [
        "| ranks | ms/frame | speedup | efficiency | rank 0 exchanging ms | rank 0 detecting ms | ghosts a frame "
        "| migrations | rebalances | owned per rank |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        c = r.counters
        speedup = one.us_per_frame / r.us_per_frame if one else None
        lines.append(
            f"| {r.ranks} | {r.ms_per_frame:.2f} | {'—' if speedup is None else f'{speedup:.2f}x'} | "
            f"{'—' if speedup is None else f'{100 * speedup / r.ranks:.0f}%'} | {c.get('exchange_ms', 0):.2f} | "
            f"{c.get('detect_ms', 0):.2f} | {c.get('ghosts_per_frame', 0):.0f} | {c.get('migrations', 0):.0f} | "
            f"{c.get('rebalances', 0):.0f} | {c.get('owned_min', 0):.0f} to {c.get('owned_max', 0):.0f} |"
        )
    return "\n".join(lines) + "\n" if len(lines) > 2 else ""


def pivot_markdown(rows, row_of, col_of, cell_of, corner, columns=None, row_label=str):
    """A table of one value a cell: a row per row_of(r), a column per col_of(r) (in `columns`'
    order where given), the cell cell_of(r) (text); rows whose key is None are left out."""
    cells, keys, cols = {}, [], list(columns or [])
    for r in rows:
        k, c = row_of(r), col_of(r)
        if k is None or c is None or (columns is not None and c not in columns):
            continue
        if k not in keys:
            keys.append(k)
        if c not in cols:
            cols.append(c)
        cells.setdefault((k, c), cell_of(r))
    if not cells:
        return ""
    cols = [c for c in cols if any((k, c) in cells for k in keys)]
    lines = ["| " + " | ".join([corner] + [str(c) for c in cols]) + " |", "|---|" + "---:|" * len(cols)]
    for k in sorted(keys):
        lines.append("| " + " | ".join([row_label(k)] + [cells.get((k, c), "—") for c in cols]) + " |")
    return "\n".join(lines) + "\n"


def _us(value, unit):
    return f"{value / 1e3:.3f} ms" if unit == "ms" else f"{value:.1f} us"


def readme_targets_markdown(standings):
    """The README's targets: each target once, from its newest measurement on any card (the report
    keeps every card's), then how many are not measured yet; the report says why for each."""
    newest = {}
    for s in standings:
        if s.measured_us is None:
            continue
        kept = newest.get(s.target.key)
        if kept is None or s.result.date > kept.result.date:
            newest[s.target.key] = s
    keys = list(dict.fromkeys(s.target.key for s in standings))
    measured = [newest[k] for k in keys if k in newest]
    text = targets_markdown(measured, numbers_only=True) if measured else ""
    pending = [k for k in keys if k not in newest]
    if pending:
        text += f"\nNot measured yet: {len(pending)} target{'s' if len(pending) > 1 else ''} (the report says why).\n"
    return text


def targets_markdown(standings, link_of=None, numbers_only=False):
    """The targets, one row a target and card: measured, threshold, met or not, the margin (how far
    under the threshold), the card, the commit and (unless numbers_only) the source file."""
    head = ["target", "measured", "threshold", "met", "margin", "card", "commit"]
    if not numbers_only:
        head.append("source")
    lines = [
        "| " + " | ".join(head) + " |",
        "|---|" + "---:|---:|---|---:|---|---|" + ("---|" if not numbers_only else ""),
    ]
    for s in standings:
        t = s.target
        card = s.result.card if s.result else "—"
        commit = s.result.commit if s.result else "—"
        if s.measured_us is None:
            why = t.pending if t.pending and s.result is None else s.problem
            cells = [t.text, "—", "—", "not measured", why, card, commit]
        else:
            threshold = _us(s.threshold_us, t.unit)
            if t.reference is not None:
                reference = f"{s.reference_us:.2f} us" if t.unit == "us" else _us(s.reference_us, t.unit)
                threshold = f"{t.times:g} x {reference} = {threshold}"
            share = 100 * s.margin_us / s.threshold_us
            cells = [
                t.text,
                _us(s.measured_us, t.unit),
                threshold,
                "met" if s.met else "not met",
                f"{_us(s.margin_us, t.unit)} ({share:.1f}%)",
                card,
                commit,
            ]
        if not numbers_only:
            source = f"results/{s.source}"
            cells.append(f"[`{source}`]({link_of(s)})" if link_of and s.result else f"`{source}`")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"

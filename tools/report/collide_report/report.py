"""Regenerates report/REPORT.md (the targets, the headline, one section a question, the method),
one page a result file under report/files/, the figures (PNG) under report/figures/, and the
README's generated blocks, from the result files under results/."""

import argparse
import glob
import os
import sys
import time

from . import pages, plots, readme, tables, targets
from .layout import ARCHIVE, Store
from .results import BASELINE, duplicate_labels

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
MAX_LINES = 600

# The questions' sources beyond the canonical files: the newest full scaling run on a GPU stopped
# before the CUB references and the T sweep, but it holds every N of the GPU pipelines.
SCALING_EXTRA = ("archive/scaling-nvidia-h100-80gb-hbm3-2026-12-21.json.incomplete.gz",)
PEERS_EXTRA = (
    "archive/peers-upto16k-nvidia-h100-80gb-hbm3-2026-12-14.json.gz",
    "archive/peers-65536-nvidia-h100-80gb-hbm3-2026-12-15.json.gz",
    "archive/peers-262144-nvidia-h100-80gb-hbm3-2026-12-15.json.gz",
)
PIPELINES = [
    ("gpu-cell-sweep", "gpu-all-triangles"),
    ("gpu-cell-sweep", "gpu-dfs"),
    ("gpu-cell-sweep", "gpu-bfs"),
    ("gpu-cell-sweep", "gpu-warp"),
    ("sort-sweep", "gpu-all-triangles"),
    ("sort-sweep", "obb-tree"),
    BASELINE,
]
GPU_BROADS = [
    "gpu-cell-sweep",
    "gpu-lbvh",
    "gpu-radix",
    "gpu-merge-path",
    "gpu-odd-even",
    "gpu-merge-port",
    "gpu-brute",
]


def size(n):
    return plots.size_label(n)


def phase_ms(counters, phase):
    """A phase's ms a frame: its device time where it ran on a GPU (`device_ms` is the broad
    phase's, `narrow_device_ms` the narrow phase's), else its host time."""
    device = counters.get("device_ms" if phase == "broad" else "narrow_device_ms")
    if isinstance(device, (int, float)) and device > 0:
        return f"{device:.3f}"
    host = counters.get(f"{phase}_ms")
    return f"{host:.3f}" if isinstance(host, (int, float)) else ""


def plain(r, *allowed):
    """A row of the strategies' defaults (but for the options named), in double, not a reference."""
    return not r.reference and r.precision == "double" and all(k in allowed for k in r.changed())


class Report:
    def __init__(self, store, report_dir):
        self.store = store
        self.dir = report_dir
        self.figures = 0

    # Links and provenance -------------------------------------------------------------------
    def page(self, result):
        return f"files/{self.store.page_name(result)}.md"

    def src(self, result):
        rel = f"results/{self.store.rel(result)}".replace(os.sep, "/")
        return f"[`{rel}`]({self.page(result)})"

    @staticmethod
    def where(result):
        return f"{result.card}, commit {result.commit}, {result.date[:10]}"

    def source_line(self, *results):
        return "Source: " + "; ".join(f"{self.src(r)} ({self.where(r)})" for r in results if r) + "."

    def figure(self, name, written, caption, *results):
        if not written:
            return []
        self.figures += 1
        where = "; ".join(f"{self.where(r)}, {self.src(r)}" for r in results if r)
        return [f"![{caption}](figures/{name}.png)", "", f"*Figure {self.figures}. {caption} ({where}).*", ""]

    def figure_path(self, name):
        return os.path.join(self.dir, "figures", f"{name}.png")

    @staticmethod
    def title(*results):
        """A figure's title line: the card(s) and commit(s) it shows."""
        by_card = {}
        for r in results:
            if r and r.commit not in by_card.setdefault(r.card, []):
                by_card[r.card].append(r.commit)
        return "; ".join(f"{card}, commit{'s' if len(c) > 1 else ''} {', '.join(c)}" for card, c in by_card.items())

    # Choosing files --------------------------------------------------------------------------
    def newest(self, suite, extra=(), gpu=True, having=None):
        """The newest of the canonical runs of `suite` (on a GPU machine, unless gpu is False) and
        the archive files named, of those for which having(result) holds."""
        found = [r for (s, d), r in self.store.canonical.items() if s == suite and (d != "cpu") == gpu]
        found += [self.store.get(x) for x in extra if self.store.get(x)]
        found = [r for r in found if having is None or having(r)]
        return max(found, key=lambda r: r.date) if found else None

    def gpu_runs(self, suite):
        """Every run of `suite` in a GPU device's folder (canonical, tagged or cut short) at the newest
        commit that device's folder holds for the suite: the parts of one suite's measurement, each
        its own run (compare timings within a file). Sorted by device, then by file."""
        by_device = {}
        for rel, r in sorted(self.store.files.items()):
            parts = rel.split(os.sep)
            if len(parts) != 2 or parts[0] in (ARCHIVE, "cpu") or not r.is_benchmark or r.suite != suite:
                continue
            by_device.setdefault(parts[0], []).append(r)
        out = []
        for device in sorted(by_device):
            runs = by_device[device]
            newest = max(runs, key=lambda r: r.date)
            out += [r for r in runs if r.commit == newest.commit and r.rows]
        return out

    # The sections ----------------------------------------------------------------------------
    def targets(self, standings):
        return [
            "## Where the targets stand",
            "",
            "Each target on each card from the newest run that measured it (`collide_report/targets.py` names "
            "the files and cases); margin: how far under the threshold. gpu-cell-sweep + gpu-all-triangles in "
            "double, Brownian objects of 24 triangles, the motion on the device inside the frame's time, every "
            "other option its default.",
            "",
            tables.targets_markdown(standings, link_of=lambda s: self.page(s.result)),
        ]

    def peers_groups(self, peer):
        """Each size of the peers suite run on a GPU machine with a peer that `peer` picks (a row
        predicate), from the newest file that measured one there: {size: (file, its rows there)}."""
        newest = {}
        files = [r for r in self.store.benchmark_files() if r.suite == "peers" and r.device_slug != "cpu"]
        for result in files:
            for key, group in tables.by_size(result.rows).items():
                if any(peer(r) for r in group) and (key not in newest or result.date > newest[key][0].date):
                    newest[key] = (result, group)
        return newest

    def peers_rows(self):
        """Every size of the peers suite run on a GPU machine: the newest file's rows that measured the
        CPU peers there, and the newest's that measured the GPU peers (the same file, or two)."""
        chosen = {}
        for peer in (tables.is_cpu_peer, tables.is_gpu_peer):
            for key, (result, group) in self.peers_groups(peer).items():
                chosen.setdefault(key, {})[result.path] = (result, group)
        rows = [
            r for key in sorted(chosen, key=lambda k: (k[1], k[2])) for _, group in chosen[key].values() for r in group
        ]
        sources = sorted(
            {p: res for files in chosen.values() for p, (res, _) in files.items()}.values(), key=lambda r: r.date
        )
        return rows, sources

    def gpu_peer_speedups(self):
        """Per size (24 triangles), our default GPU pipeline from resident poses against the fastest GPU
        peer that gave the oracle's pairs, in the same run: [((scene, N, T), speedup, peer row, file)]."""
        out = []
        for key, (result, group) in sorted(self.peers_groups(tables.is_gpu_peer).items(), key=lambda kv: kv[0][1]):
            ours = [
                r for r in group if tables.is_ours_resident(r) and r.pair == ("gpu-cell-sweep", "gpu-all-triangles")
            ]
            exact = [
                r
                for r in group
                if tables.is_gpu_peer(r)
                and not r.counters.get("false_negatives")
                and not r.counters.get("false_positives")
            ]
            if ours and exact and key[2] == 24:
                peer = min(exact, key=lambda r: r.us_per_frame)
                out.append((key, peer.us_per_frame / min(o.us_per_frame for o in ours), peer, result))
        return out

    def cpu_peer_rows(self):
        """The sizes where the CPU peers ran on a GPU machine, each from the newest such file."""
        groups = self.peers_groups(tables.is_cpu_peer)
        rows = [r for key in sorted(groups, key=lambda k: (k[1], k[2])) for r in groups[key][1]]
        return rows, sorted({res.path: res for res, _ in groups.values()}.values(), key=lambda r: r.date)

    @staticmethod
    def gpu_peer_sentence(speedups):
        """Our default GPU pipeline against the fastest exact GPU peer: one sentence, or ""."""
        if not speedups:
            return ""
        parts = [f"{s:.1f}x at {size(key[1])}" for key, s, _, _ in speedups]
        listed = ", ".join(parts[:-1]) + (" and " if len(parts) > 1 else "") + parts[-1]
        peers = sorted({"NVIDIA Warp" if p.broad == "warp" else "Newton" for _, _, p, _ in speedups})
        cards = sorted({res.card for _, _, _, res in speedups})
        commits = list(dict.fromkeys(res.commit for _, _, _, res in speedups))
        return (
            f"Against the fastest GPU peer that gave the oracle's pairs ({' or '.join(peers)}), on the same "
            f"{' and '.join(cards)} in the same run, our default GPU pipeline from resident poses is faster a frame "
            f"by {listed} objects of 24 triangles (commits {', '.join(commits)})."
        )

    def headline(self, standings):
        rows, sources = self.cpu_peer_rows()
        out = ["## Headline: our best GPU pipeline against the best peer", ""]
        gpu_speedups = self.gpu_peer_speedups()
        gpu_sentence = self.gpu_peer_sentence(gpu_speedups)
        if gpu_sentence:
            gpu_files = sorted({res.path: res for _, _, _, res in gpu_speedups}.values(), key=lambda r: r.date)
            gpu_rows = [r for _, (res, group) in sorted(self.peers_groups(tables.is_gpu_peer).items()) for r in group]
            out += [gpu_sentence, "", tables.peers_headline_markdown(gpu_rows), self.source_line(*gpu_files), ""]
        if rows:
            speedups = self.peer_speedups(rows)
            if speedups:
                lo, hi = min(s for _, s in speedups), max(s for _, s in speedups)
                out += [
                    f"From {size(speedups[0][0][1])} to {size(speedups[-1][0][1])} objects of 24 triangles our best "
                    f"GPU pipeline takes a frame {lo:.0f}x to {hi:.0f}x faster than the best peer (FCL or Bullet, "
                    "on the same machine's CPU, in the same run); each size from the newest run that measured "
                    "it.",
                    "",
                ]
            out += [tables.peers_headline_markdown(rows), self.source_line(*sources), ""]
        out += self.cpu_headline()
        out += self.scenes_headline()
        big = [s for s in standings if s.target.key == "frame-1m" and s.measured_us is not None]
        for s in big:
            out.append(
                f"- 1M objects of 24 triangles: {s.measured_us / 1e3:.2f} ms a frame on the "
                f"{s.result.card} (commit {s.result.commit}; {self.src(s.result)})."
            )
        return out + [""]

    def scenes_peer_groups(self):
        """Each family and size of the scenes suite that ran with a peer (CPU or GPU), from the newest
        file that has both a peer and our pipelines there: {size: (file, its rows there)}."""
        newest = {}
        for result in self.store.benchmark_files():
            if result.suite != "scenes":
                continue
            for key, group in tables.by_size(result.rows).items():
                if not any(tables.is_peer(r) for r in group) or all(tables.is_peer(r) for r in group):
                    continue
                if key not in newest or result.date > newest[key][0].date:
                    newest[key] = (result, group)
        return newest

    def scenes_headline(self):
        """On the scene families: our best pipeline against the best peer of its side (CPU on every
        core against FCL and Bullet on one thread; GPU from resident poses against Warp and Newton)."""
        groups = self.scenes_peer_groups()
        if not groups:
            return []
        parts = []
        for (scene, n, _), (_, group) in sorted(groups.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            for ours, theirs, side in (
                (lambda r: r.device == "cpu" and not tables.is_peer(r), tables.is_cpu_peer, "CPU"),
                (tables.is_ours_resident, tables.is_gpu_peer, "GPU"),
            ):
                mine = [r for r in group if ours(r)]
                peers = [r for r in group if theirs(r)]
                if mine and peers:
                    best = min(mine, key=lambda r: r.us_per_frame)
                    peer = min(peers, key=lambda r: r.us_per_frame)
                    # A family of N objects and one static (a terrain, a container) reads as N + 1.
                    at = f"{size(n - 1)} + 1" if n > 2 and (n - 1) & (n - 2) == 0 else size(n)
                    parts.append(
                        f"{scene} at {at}, {side}: {peer.us_per_frame / best.us_per_frame:.1f}x "
                        f"({best.label}{tables.errors_of(best)} against {peer.label}{tables.errors_of(peer)})"
                    )
        if not parts:
            return []
        files = sorted({res.path: res for res, _ in groups.values()}.values(), key=lambda r: r.date)
        out = ["On the scene families, our best pipeline against the best peer of its side, in the same run:", ""]
        return out + [f"- {p}" for p in parts] + ["", self.source_line(*files), ""]

    def cpu_headline(self):
        """Our CPU pipeline on every core against the fastest CPU peer (FCL and Bullet run on one
        thread, as they come) in the newest threads run that has both: a sentence, or nothing."""
        runs = [r for (suite, device), r in self.store.canonical.items() if suite == "threads"]
        runs += [
            r
            for rel, r in self.store.files.items()
            if r.suite == "threads" and rel.split(os.sep)[0] != ARCHIVE and not self.store.is_canonical(r)
        ]
        found = []
        for res in sorted(runs, key=lambda r: r.date, reverse=True):
            for n in sorted({r.objects for r in res.rows}):
                at = [r for r in res.rows if r.objects == n and r.narrow not in ("", "none") and not r.reference]
                ours = [r for r in at if not tables.is_peer(r) and (r.threads or 0) > 1]
                peers = [r for r in at if tables.is_peer(r)]
                if ours and peers:
                    best, peer = min(ours, key=lambda r: r.us_per_frame), min(peers, key=lambda r: r.us_per_frame)
                    found.append((n, best, peer, res))
            if found:
                break
        if not found:
            return []
        res = found[0][3]
        parts = [
            f"{size(n)} objects {peer.us_per_frame / best.us_per_frame:.0f}x ({best.label}, "
            f"{best.us_per_frame / 1e3:.1f} ms, against {peer.label}, {peer.us_per_frame / 1e3:.1f} ms)"
            for n, best, peer, _ in found
        ]
        return [
            f"On the CPU, our pipeline on every core of the {res.context.get('hardware_threads', '?')}-thread "
            f"machine against the fastest CPU peer on one thread (as FCL and Bullet run), in the same run: "
            + "; ".join(parts)
            + f". {self.source_line(res)}",
            "",
        ]

    @staticmethod
    def peer_speedups(rows):
        out = []
        for key, group in tables.by_size(rows).items():
            peers = [r for r in group if tables.is_cpu_peer(r)]
            gpu = [r for r in group if tables.is_ours_on_gpu(r)]
            if peers and gpu and key[2] == 24:
                out.append((key, min(p.us_per_frame for p in peers) / min(g.us_per_frame for g in gpu)))
        return sorted(out, key=lambda kv: kv[0][1])

    def scaling(self):
        res = self.newest("scaling", SCALING_EXTRA)
        if res is None:
            return []
        rows = [r for r in res.rows if plain(r) and r.triangles == 24 and r.pair in PIPELINES]
        series = {}
        cost = {}
        for pair in PIPELINES:
            mine = sorted((r for r in rows if r.pair == pair), key=lambda r: r.objects)
            if mine:
                series[mine[0].label] = [(r.objects, r.ms_per_frame) for r in mine]
                cost[mine[0].label] = [(r.objects, 1e3 * r.us_per_frame / r.objects) for r in mine]
        written = plots.lines(
            self.figure_path("scaling"),
            [
                {"title": "time per frame", "ylabel": "ms per frame", "series": series},
                {"title": "cost per object", "ylabel": "ns per object per frame", "series": cost},
            ],
            self.title(res),
        )
        labels = [lab for lab in series]
        table = tables.pivot_markdown(
            rows,
            lambda r: r.objects,
            lambda r: r.label,
            lambda r: f"{r.ms_per_frame:.3f}",
            "N",
            columns=labels,
            row_label=size,
        )
        out = [
            "## How the pipelines scale with N",
            "",
            "Brownian objects of 24 triangles, from 1K to 4M, each pipeline with its defaults in double, the "
            "poses replayed from the host each frame (staged and uploaded inside the frame's time). ms per "
            "frame:",
            "",
            table,
            self.source_line(res),
        ]
        if res.incomplete:
            out[-1] += " The run stopped in the triangle-count rows at 1K objects; every N of the rows here finished."
        other = [r for (s, d), r in self.store.canonical.items() if s == "scaling" and r is not res]
        if other:
            out[-1] += " Also: " + ", ".join(f"{self.src(r)} ({self.where(r)})" for r in other) + "."
        out += [""] + self.figure("scaling", written, "Time per frame and per object against N, log-log", res)
        return out

    def broad(self):
        res = self.newest("scaling", SCALING_EXTRA, having=lambda r: any(x.reference for x in r.rows))
        if res is None:
            return []
        refs = {r.objects: r for r in res.rows if r.reference}
        rows = [r for r in res.rows if plain(r) and r.narrow == "none" and r.triangles == 24]
        device, wall = {}, {}
        for broad in GPU_BROADS + ["cell-sweep", "sort-sweep"]:
            mine = sorted((r for r in rows if r.broad == broad), key=lambda r: r.objects)
            if not mine:
                continue
            if "device_ms" in mine[0].counters:
                device[broad] = [(r.objects, r.counters["device_ms"]) for r in mine]
            wall[broad] = [(r.objects, r.ms_per_frame) for r in mine]
        reference = {"CUB radix sort of N pairs": [(n, r.ms_per_frame) for n, r in sorted(refs.items())]}
        written = plots.lines(
            self.figure_path("broad"),
            [
                {
                    "title": "device time (boxes, sort, sweep, pairs)",
                    "ylabel": "ms per frame",
                    "series": device,
                    "reference": reference,
                },
                {"title": "wall time (with host work and transfers)", "ylabel": "ms per frame", "series": wall},
            ],
            self.title(res),
        )

        def cell(r):
            ref = refs.get(r.objects)
            d = r.counters.get("device_ms")
            if d is None:
                return f"{r.ms_per_frame:.3f} (wall)"
            return f"{d:.3f} ({d / ref.ms_per_frame:.1f}x)" if ref else f"{d:.3f}"

        shown = [r for r in rows if r.broad in GPU_BROADS]
        table = tables.pivot_markdown(
            shown + list(refs.values()),
            lambda r: r.objects,
            lambda r: "CUB sort" if r.reference else r.broad,
            lambda r: f"{r.ms_per_frame:.4f}" if r.reference else cell(r),
            "N",
            columns=["CUB sort"] + GPU_BROADS,
            row_label=size,
        )
        return [
            "## Broad phases against each other and the CUB sort",
            "",
            "Each GPU broad phase alone (`narrow:none`), 24 triangles an object: its device time a frame in ms "
            "and, in brackets, in multiples of a bare CUB radix sort of N (key, value) pairs timed in the same "
            "run. The 1M target's latest measurement is in the targets table above.",
            "",
            table,
            self.source_line(res),
            "",
        ] + self.figure("broad", written, "Broad phases' time against N, log-log", res)

    def narrow(self):
        res = self.newest("narrow")
        if res is None:
            return []
        sizes = (4096, 1048576)
        rows = [
            r
            for r in res.rows
            if plain(r, "motion", "triangle-layout", "register-cap", "tri-test")
            and r.broad == "gpu-cell-sweep"
            and r.motion == "device"
            and r.objects in sizes
            and r.triangles == 24
            and "narrow_device_ms" in r.counters
        ]

        def name(r):
            return r.label_without("motion").replace("gpu-cell-sweep + ", "")

        panels = []
        for n in sizes:
            mine = sorted((r for r in rows if r.objects == n), key=lambda r: r.counters["narrow_device_ms"])
            panels.append(
                {
                    "title": f"{size(n)} objects x 24 triangles",
                    "xlabel": "narrow device ms per frame",
                    "bars": [(name(r), r.counters["narrow_device_ms"], r.narrow) for r in mine],
                }
            )
        written = plots.bars(self.figure_path("narrow"), panels, self.title(res))
        table = tables.pivot_markdown(
            rows,
            name,
            lambda r: f"{size(r.objects)}: ms/frame (narrow device)",
            lambda r: f"{r.ms_per_frame:.3f} ({r.counters['narrow_device_ms']:.3f})",
            "narrow phase after gpu-cell-sweep",
            columns=[f"{size(n)}: ms/frame (narrow device)" for n in sizes],
        )
        return [
            "## Narrow phases and gpu-all-triangles' layouts at 4096 and 1M",
            "",
            "After gpu-cell-sweep, the motion on the device, in double: the frame's time and, in brackets, the "
            "narrow phase's device time, both in ms. " + pages.LAYOUT_INTRO,
            "",
            table,
            self.source_line(res),
            "",
        ] + self.figure(
            "narrow", written, "Narrow phases' device time at 4096 and 1M objects, each on its own log axis", res
        )

    def cuda_port(self):
        found = sorted(
            (r for (s, d), r in self.store.canonical.items() if s == "cuda-port" and d != "cpu"),
            key=lambda r: r.device_slug,
        )
        cpu = self.store.suite("cuda-port", "cpu")
        if not found:
            return []
        out = [
            "## The earlier CUDA port's table",
            "",
            "The earlier CUDA port, which this project reproduces and beats, reported 10x to 172x over the CPU "
            "for 1024 to 4096 objects. Its scenes (Brownian objects, N in 1K, 2K, 4K by T in 8 and 24), every "
            "strategy pair; speedup over the CPU baseline, linked-list + obb-tree, in the same run.",
            "",
        ]
        for res in found:
            out += [
                f"{res.card}, commit {res.commit} ({self.src(res)}):",
                "",
                tables.cuda_port_table_markdown([r for r in res.rows if not r.reference]),
            ]
        if cpu:
            out += [f"On a machine without a GPU: {self.src(cpu)} ({self.where(cpu)}).", ""]
        gpu = max(found, key=lambda r: (len(r.rows), r.date), default=None)
        if gpu is not None:
            series = {}
            for broad in GPU_BROADS:
                points = []
                for (_, n, t), group in tables.by_size(gpu.rows).items():
                    base = tables.baseline_of(group)
                    mine = [r for r in group if r.broad == broad and plain(r)]
                    if base and mine and t == 24:
                        points.append((n, base.us_per_frame / min(r.us_per_frame for r in mine)))
                if points:
                    series[f"{broad} + its best narrow phase"] = points
            written = plots.lines(
                self.figure_path("cuda-port"),
                [
                    {
                        "title": "24 triangles an object",
                        "ylabel": "speedup over linked-list + obb-tree",
                        "series": series,
                    }
                ],
                self.title(gpu),
            )
            out += self.figure("cuda-port", written, "Speedup of each GPU broad phase's best pair against N", gpu)
        return out

    def accuracy(self):
        gpu = self.newest("accuracy")
        cpu = self.newest("accuracy", gpu=False)
        res = gpu or cpu
        if res is None:
            return []
        groups = {}
        for r in res.rows:
            if "false_negatives" in r.counters:
                groups.setdefault((r.narrow, r.mode), []).append(r)
        stats = {}
        for (narrow, mode), g in groups.items():
            fn = sum(r.counters["false_negatives"] for r in g)
            fp = sum(r.counters["false_positives"] for r in g)
            stats[(narrow, mode)] = (fn, fp, sum(r.us_per_frame for r in g) / len(g))
        # The figure: a row for each precision and the errors it makes, a marker a narrow phase.
        lines = {}
        for (narrow, mode), (fn, fp, us) in stats.items():
            lines.setdefault((fn + fp, fn, fp, mode), {})[narrow] = us
        figure_rows = [
            (f"{mode}: {fn:.0f} missed, {fp:.0f} extra", points) for (_, fn, fp, mode), points in sorted(lines.items())
        ]
        written = plots.dots(
            self.figure_path("accuracy"),
            figure_rows,
            "mean us per frame (extreme scenes, two objects)",
            self.title(res),
        )
        modes = sorted({m for _, m in stats}, key=lambda m: (m != "double", m))
        table = ["| narrow phase | " + " | ".join(modes) + " |", "|---|" + "---:|" * len(modes)]
        for narrow in sorted({n for n, _ in stats}):
            cells = []
            for mode in modes:
                s = stats.get((narrow, mode))
                cells.append("—" if s is None else f"{s[2]:.1f} ({s[0]:.0f}/{s[1]:.0f})")
            table.append(f"| {narrow} | " + " | ".join(cells) + " |")
        scenes = max(len(g) for g in groups.values()) if groups else 0
        out = [
            "## Speed against accuracy",
            "",
            f"Each narrow phase at each precision on {scenes} extreme scenes (two objects a scene: gaps "
            "from 2^-10 to 2^-50, touching faces, edges and vertices, coplanar, degenerate and sliver triangles, "
            "nested cubes, far from the origin and at extreme scales, each also rotated), against the exact oracle "
            "(all-triangles with CGAL's exact predicates on the double world coordinates): the mean us a frame "
            "and, in brackets, the contacts missed / the contacts reported that the oracle does not see, over "
            "every scene.",
            "",
            "\n".join(table) + "\n",
            self.source_line(res),
        ]
        if cpu and cpu is not res:
            out[-1] += f" The CPU machine's run: {self.src(cpu)} ({self.where(cpu)})."
        return (
            out
            + [""]
            + self.figure(
                "accuracy",
                written,
                "Mean time a frame of each narrow phase, a row for each precision and the errors it makes",
                res,
            )
        )

    def peers(self):
        rows, sources = self.peers_rows()
        if not rows:
            return []
        series = {}

        def add(name, pick):
            points = []
            for (_, n, t), group in tables.by_size(rows).items():
                mine = [r for r in group if pick(r)]
                if mine and t == 24:
                    points.append((n, min(r.ms_per_frame for r in mine)))
            if points:
                series[name] = points

        add("our best GPU pipeline", tables.is_ours_on_gpu)
        add("our best GPU pipeline, poses on the device", tables.is_ours_resident)
        add("NVIDIA Warp (GPU, best of float and double)", lambda r: tables.is_gpu_peer(r) and r.broad == "warp")
        add("Newton (GPU, best of its routes)", lambda r: tables.is_gpu_peer(r) and r.broad.startswith("newton"))
        add("our best CPU pipeline", lambda r: r.device == "cpu" and not tables.is_peer(r))
        add("linked-list + obb-tree (CPU baseline)", lambda r: r.pair == BASELINE)
        add("FCL (best of its BVHs)", lambda r: r.broad == "fcl")
        add("Bullet", lambda r: r.broad == "bullet")
        written = plots.lines(
            self.figure_path("peers"),
            [{"title": "24 triangles an object", "ylabel": "ms per frame", "series": series}],
            self.title(*sources),
        )
        cpu = self.newest("peers", gpu=False)
        ours = sorted({r.threads or 1 for r in rows if r.has_cpu_phase and not tables.is_peer(r)})
        out = [
            "## Peers: FCL and Bullet",
            "",
            "FCL (DynamicAABBTreeCollisionManager with BVHModel OBBRSS or OBB meshes) and Bullet "
            "(btDbvtBroadphase, btGImpactMeshShape), both in double on the GPU machine's CPU, on the same scenes "
            "in the same runs as ours (times in the headline). FCL and Bullet are single-threaded: their rows ran "
            f"on one thread; our CPU phases here ran on {' or '.join(str(t) for t in ours) or '1'} "
            f"thread{'' if ours in ([], [1]) else 's'} (the threads section below has them on every core). Their "
            "agreement with the exact oracle: missed, "
            "contacts the oracle sees that the pipeline did not report; reported apart, pairs it reported that "
            "the oracle sees apart.",
            "",
            tables.peers_agreement_markdown(rows),
            self.source_line(*sources),
        ]
        if cpu:
            out[-1] += f" On a machine without a GPU: {self.src(cpu)} ({self.where(cpu)})."
        return (
            out
            + [""]
            + self.figure("peers", written, "Time per frame against N: ours and the peers, log-log", *sources)
        )

    def threads(self):
        """The CPU pipeline on one thread and on every hardware thread, beside FCL and Bullet on one:
        each row's frame and phases, and its speedup over the same pipeline's row on one thread."""
        res = self.newest("threads") or self.newest("threads", gpu=False)
        if res is None:
            return []
        rows = [r for r in res.rows if not r.reference]
        one = {(r.objects, r.pair): r for r in rows if r.threads == 1 and not tables.is_peer(r)}
        hardware = res.context.get("hardware_threads", "?")
        # Threads that share their cores with other work wait for them: the run's load says how much.
        load_avg = res.context.get("load_avg") or []
        load = f" The machine's load average as the run began: {load_avg[0]:.1f}." if load_avg else ""
        lines = [
            "## The CPU pipeline on every core",
            "",
            f"`--threads N` (default 0: every hardware thread, {hardware} on this machine) spreads the CPU phases "
            "over threads: the boxes, the sort and the sweep of `cell-sweep` and `sort-sweep`, the candidates of "
            "`obb-tree`, with the same pairs for any N. FCL and Bullet are single-threaded as they come: their "
            "rows ran on one thread." + load,
            "",
            "| N | pipeline | threads | frame ms | broad ms | narrow ms | over one thread |",
            "|---:|---|---:|---:|---:|---:|---:|",
        ]
        for r in sorted(rows, key=lambda r: (r.objects, tables.is_peer(r), r.broad, r.narrow, r.threads or 0)):
            c = r.counters
            base = one.get((r.objects, r.pair))
            speedup = f"{base.us_per_frame / r.us_per_frame:.2f}x" if base is not None and base is not r else ""

            def ms(name, c=c):
                return format(c[name], ".3f") if isinstance(c.get(name), (int, float)) else ""

            lines.append(
                f"| {size(r.objects)} | {r.label_without('threads')} | {r.threads or ''} | "
                f"{r.us_per_frame / 1e3:.3f} | {ms('broad_ms')} | {ms('narrow_ms')} | {speedup} |"
            )
        lines += ["", self.source_line(res), ""]
        return lines

    def launches(self):
        res = self.newest("launches")
        if res is None:
            return []
        rows = [r for r in res.rows if "device_operations" in r.counters and plain(r, "graphs")]
        by = {}
        for r in rows:
            by.setdefault((r.objects, r.broad), {})[r.graphs] = r
        lines = [
            "| N | broad phase | ms/frame, graphs on | graphs off | device operations | host submissions, on | off |",
            "|---:|---|---:|---:|---:|---:|---:|",
        ]
        for (n, broad), pair in sorted(by.items()):
            on, off = pair.get(True), pair.get(False)

            def f(r, key=None, fmt=".3f"):
                if r is None:
                    return "—"
                return format(r.ms_per_frame if key is None else r.counters.get(key, 0), fmt)

            lines.append(
                f"| {size(n)} | {broad} | {f(on)} | {f(off)} | {f(on, 'device_operations', '.0f')} | "
                f"{f(on, 'host_submissions', '.1f')} | {f(off, 'host_submissions', '.1f')} |"
            )
        return [
            "## Launches and CUDA graphs",
            "",
            "The GPU broad phases alone, 24 triangles an object, each frame replayed as one CUDA graph (the "
            "default) or launched kernel by kernel (`--graphs off`): the frame's time, the device operations "
            "a frame and the host's submissions a frame.",
            "",
            "\n".join(lines) + "\n",
            self.source_line(res),
            "",
        ]

    def block_size(self):
        res = self.newest("blocksize")
        if res is None:
            return []
        rows = [r for r in res.rows if plain(r, "block-size") and not r.reference]

        def name(r):
            return r.label_without("block-size").replace(" + none", "")

        series = {}
        for r in sorted(rows, key=lambda r: int(r.option("block-size"))):
            series.setdefault(name(r), []).append((int(r.option("block-size")), r.ms_per_frame))
        written = plots.lines(
            self.figure_path("blocksize"),
            [
                {
                    "title": f"{size(rows[0].objects)} objects x {rows[0].triangles} triangles" if rows else "",
                    "xlabel": "threads per block",
                    "ylabel": "ms per frame",
                    "series": series,
                    "sizes": False,
                    "xlog2": True,
                }
            ],
            self.title(res),
        )
        table = tables.pivot_markdown(
            rows,
            name,
            lambda r: int(r.option("block-size")),
            lambda r: f"{r.ms_per_frame:.3f}",
            "threads per block: ms/frame",
        )
        return [
            "## Block size",
            "",
            "The GPU broad phases' main kernels at each block size (`--block-size`), ms per frame:",
            "",
            table,
            self.source_line(res),
            "",
        ] + self.figure("blocksize", written, "Time per frame against the block size", res)

    def motion(self):
        res = self.newest("narrow", having=lambda r: any(x.motion == "device" for x in r.rows))
        if res is None:
            return []
        rows = [
            r
            for r in res.rows
            if plain(r, "motion") or (r.precision == "float" and all(k == "motion" for k in r.changed()))
        ]
        rows = [r for r in rows if r.broad == "gpu-cell-sweep" and r.triangles == 24]
        return [
            "## Motion on the device",
            "",
            "The same pair and scene with the poses replayed from the host (staged in pinned memory and "
            "uploaded each frame) and with the motion integrated on the device (one kernel moves the objects and "
            "writes the poses where the broad phase reads them).",
            "",
            tables.motion_markdown(rows),
            "Where a frame goes on the device: " + pages.SPAN_INTRO,
            "",
            tables.device_span_markdown(rows),
            self.source_line(res),
            "",
        ]

    def model(self):
        """What a scene lets the pipeline leave out, on and off: each row's frame, the candidates kept
        from the frame before, and the errors against the oracle; a table a run (the GPU runs of the
        newest commit, then the CPU's canonical one), and a figure of time against the errors."""
        runs = self.gpu_runs("model")
        cpu = self.newest("model", gpu=False)
        runs += [cpu] if cpu else []
        if not runs:
            return []
        lines = [
            "## What a scene lets the pipeline leave out",
            "",
            "`--static on`: a pair of two objects whose poses are bit-identical to the frame before keeps that "
            "frame's answer, and their boxes are kept (where the candidates come to the host), on a terrain with "
            "90% of its objects resting on it, fixed. Analytic spheres, capsules, boxes and convex polytopes decided "
            "as themselves (`spheres`, `shapes`, `gpu-spheres`) and as their meshes; the oracle decides the meshes, "
            "so the spheres' and capsules' extra pairs are the contacts of the true shapes that the tessellation "
            "misses (boxes' and polytopes' triangles are the shapes exactly). Errors are counted on replayed frames; "
            "rows from resident poses time the same scene. Broad and narrow ms: a GPU phase's device time, a CPU "
            "phase's host time.",
            "",
        ]
        figure_rows = {}
        # The figure's run: the first whose rows count their errors (replayed frames).
        counted = next((res for res in runs if any("false_negatives" in r.counters for r in res.rows)), None)
        for res in runs:
            rows = [r for r in res.rows if not r.reference and "aggregate_name" not in r.counters]
            lines += [
                f"### {res.card}: `results/{self.store.rel(res).replace(os.sep, '/')}`",
                "",
                "| scene | N | broad | narrow | options | motion | frame ms | broad ms | narrow ms | kept from the "
                "frame before | missed | extra |",
                "|---|---:|---|---|---|---|---:|---:|---:|---:|---:|---:|",
            ]
            for r in sorted(rows, key=lambda r: (r.objects, r.scene, r.broad, r.narrow, r.motion, r.option("static"))):
                c = r.counters

                def num(name, fmt, c=c):
                    return format(c[name], fmt) if isinstance(c.get(name), (int, float)) else ""

                options = ", ".join(f"{k} {v}" for k, v in r.changed().items() if k != "motion")
                lines.append(
                    f"| {r.scene} | {size(r.objects)} | {r.broad} | {r.narrow} | {options} | {r.motion} | "
                    f"{r.us_per_frame / 1e3:.3f} | {phase_ms(c, 'broad')} | {phase_ms(c, 'narrow')} | "
                    f"{num('static_pairs', '.0f')} of {num('candidate_pairs', '.0f')} | "
                    f"{num('false_negatives', '.0f')} | {num('false_positives', '.0f')} |"
                )
                if res is counted and "false_negatives" in c:
                    fn, fp = c["false_negatives"], c.get("false_positives", 0)
                    key = (r.objects, r.scene, fn, fp)
                    label = f"{r.broad} + {r.narrow}" + (f" ({options})" if options else "")
                    figure_rows.setdefault(key, {})[label] = r.us_per_frame / 1e3
            lines += ["", self.source_line(res), ""]
        written = plots.dots(
            self.figure_path("model"),
            [
                (f"{scene} {size(n)}: {fn:.0f} missed, {fp:.0f} extra", points)
                for (n, scene, fn, fp), points in sorted(figure_rows.items())
            ],
            "ms per frame (replayed, errors against the oracle)",
            self.title(counted),
        )
        return lines + self.figure(
            "model",
            written,
            "Time a frame of each simplification and of the mesh it stands for, a row for each scene and the errors",
            counted,
        )

    def scenes(self):
        """The scene families beside the uniform Brownian scene: each pipeline's frame, its phases,
        its candidates per object, its errors against the oracle, and its frame over the uniform
        scene's (same N, pipeline and motion)."""
        runs = self.gpu_runs("scenes")
        cpu = self.newest("scenes", gpu=False)
        runs += [cpu] if cpu else []
        if not runs:
            return []

        lines = [
            "## Scenes users have",
            "",
            "The scene families of `collide generate` beside the uniform Brownian scene of the same size: "
            "mixed sizes over two decades, a fixed terrain under the objects (`ground`), a pile under gravity, "
            "dense clusters, a container (one fixed cube whose box holds every object), and big meshes. "
            "`vs uniform`: the frame over the uniform scene's with the same pipeline, motion and speed. "
            "`vs uniform-like`: over the frame of `uniform-like-<family>`, the uniform scene of the family's "
            "candidate pairs an object, with the same pipeline (a pile's crowding is beyond a uniform scene's "
            "reach: its yardstick is the nearest, whose candidates the table shows). "
            "Errors: missed and extra pairs against the oracle over the replayed frames. Broad and narrow ms: a GPU "
            "phase's device time, a CPU phase's host time.",
            "",
        ]
        for res in runs:
            lines += [f"### {res.card}: `results/{self.store.rel(res).replace(os.sep, '/')}`", ""] + self.scenes_table(
                res
            )
        return lines

    def scenes_table(self, res):
        """One run's table of the scenes section: its rows beside its own uniform rows."""
        rows = [r for r in res.rows if not r.reference and "aggregate_name" not in r.counters]

        # A family's fast variant ("-fast") against the fast uniform scene.
        def speed(scene):
            return "fast" if scene.endswith("-fast") else "slow"

        base = {
            (speed(r.scene), r.objects, r.broad, r.narrow, r.motion, tuple(r.changed().items())): r.us_per_frame
            for r in rows
            if r.scene.startswith("brownian-")
        }
        # A slow family's own yardstick: the uniform scene of its candidate pairs an object.
        like = {
            (r.scene[len("uniform-like-") :], r.objects, r.broad, r.narrow, r.motion, tuple(r.changed().items())): r
            for r in rows
            if r.scene.startswith("uniform-like-")
        }
        lines = [
            "| scene | N | broad | narrow | options | motion | frame ms | broad ms | narrow ms | candidates / object "
            "| missed | extra | vs uniform | vs uniform-like |",
            "|---|---:|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in sorted(rows, key=lambda r: (r.objects, r.scene, r.broad, r.narrow, r.motion)):
            c = r.counters
            # A fixed terrain or container is one object more than the family's N.
            keys = [
                (speed(r.scene), n, r.broad, r.narrow, r.motion, tuple(r.changed().items()))
                for n in (r.objects, r.objects - 1)
            ]
            uniform = next((base[k] for k in keys if k in base), None)
            ratio = (
                ""
                if r.scene.startswith(("brownian-", "uniform-like-")) or uniform is None
                else f"{r.us_per_frame / uniform:.2f}x"
            )
            yardstick = next(
                (
                    like[(r.scene, n, r.broad, r.narrow, r.motion, tuple(r.changed().items()))]
                    for n in (r.objects, r.objects - 1)
                    if (r.scene, n, r.broad, r.narrow, r.motion, tuple(r.changed().items())) in like
                ),
                None,
            )
            like_ratio = "" if yardstick is None else f"{r.us_per_frame / yardstick.us_per_frame:.2f}x"
            options = ", ".join(f"{k} {v}" for k, v in r.changed().items() if k != "motion")
            per_object = c.get("candidate_pairs", 0) / max(r.objects, 1)

            def count(name, c=c):
                return f"{c[name]:.0f}" if isinstance(c.get(name), (int, float)) else ""

            lines.append(
                f"| {r.scene} | {size(r.objects)} | {r.broad} | {r.narrow} | {options} | {r.motion} | "
                f"{r.us_per_frame / 1e3:.3f} | {phase_ms(c, 'broad')} | {phase_ms(c, 'narrow')} | {per_object:.2f} | "
                f"{count('false_negatives')} | {count('false_positives')} | {ratio} | {like_ratio} |"
            )
        lines += ["", self.source_line(res), ""]
        return lines

    # The suites whose scenes `--broad auto --narrow auto` is held to (issue 53's target).
    AUTO_SUITES = ("cuda-port", "scaling", "scenes", "model")

    def auto(self):
        """`--broad auto --narrow auto` against the best pair measured on each scene in the same run:
        the row each run marks as auto's pick (its `auto_pick` counter) over the fastest of ours on
        the same scene, size, motion, precision and model; the worst cases first."""
        runs = []
        for suite in self.AUTO_SUITES:
            runs += self.gpu_runs(suite)
            # Every CPU run of the suite (canonical or tagged): each holds its own scenes' rows.
            runs += [
                r
                for rel, r in sorted(self.store.files.items())
                if rel.split(os.sep)[0] == "cpu" and r.is_benchmark and r.suite == suite and r.rows
            ]
        found = []
        for res in runs:
            groups = {}
            for r in res.rows:
                if r.reference or tables.is_peer(r) or r.narrow in ("", "none") or "aggregate_name" in r.counters:
                    continue
                # A model changes the scene the pipeline sees: auto picks for each model apart.
                groups.setdefault((r.scene, r.objects, r.triangles, r.motion, r.mode, r.option("model")), []).append(r)
            for rows in groups.values():
                picked = [r for r in rows if r.counters.get("auto_pick") == 1]
                if len(picked) != 1 or len(rows) < 2:
                    continue
                best = min(rows, key=lambda r: r.us_per_frame)
                found.append((picked[0].us_per_frame / best.us_per_frame, res, picked[0], best))
        lines = ["## `--broad auto --narrow auto` against the best pair", ""]
        if not found:
            return lines + [
                "No run marks auto's pick yet: result files from this version on say, in each row's `auto_pick`, "
                "whether it is the pair `--broad auto --narrow auto` runs on its scene there.",
                "",
            ]
        within = sum(1 for ratio, *_ in found if ratio <= 1.1)
        lines += [
            f"On {len(found)} scenes (size, motion, precision and model), the pair auto picks was within 10% of "
            f"the fastest pair measured on the scene in the same run on {within}. The worst cases:",
            "",
            "| file | scene | N | T | motion | auto's pair | ms | fastest pair | ms | auto over fastest |",
            "|---|---|---:|---:|---|---|---:|---|---:|---:|",
        ]
        for ratio, res, picked, best in sorted(found, key=lambda x: -x[0])[:12]:
            lines.append(
                f"| {self.src(res)} | {picked.scene} | {size(picked.objects)} | {picked.triangles} | {picked.motion} | "
                f"{picked.label} | {picked.us_per_frame / 1e3:.3f} | {best.label} | {best.us_per_frame / 1e3:.3f} | "
                f"{ratio:.2f}x |"
            )
        return lines + [""]

    @staticmethod
    def method():
        return [
            "## Method",
            "",
            "- `collide bench --suite NAME` runs a suite's cases under Google Benchmark with manual timing: "
            "each case replays a recorded scene (or moves it on the device), one warm-up pass first, then times "
            "its frames; a frame is the broad phase, the narrow phase and the sorted pairs back on the host. "
            "Times are per frame; a case repeated (`--benchmark_repetitions`) shows its repetitions' median.",
            "- Device times (broad, narrow, motion, the frame's span) are CUDA events on the phases' streams; "
            "the wall time is the host's clock around the frame.",
            "- The CUB sort reference (`reference:cub-radix-sort-pairs`) is a bare CUB radix sort of N (key, "
            "value) pairs, timed in the same run as the broad phases it is set beside.",
            "- Accuracy: every mode's pairs against the exact oracle on the extreme scenes; agreement in the "
            "peers suite: each pipeline's pairs against the oracle on every frame.",
            "- Each result file records its machine (card, SMs, driver, CUDA runtime, CPU), build type, commit "
            "and date; every table here names its file. `results/validation.md` lists the tests and "
            "sanitizers run on each card.",
            "- To rerun: build, then `collide bench --suite NAME` on the machine (it writes "
            "`results/<device>/<suite>.json`), then `python3 tools/report/report`.",
            "",
        ]

    def build(self):
        standings = targets.standings(self.store)
        parts = [
            "# collide-lab benchmark report",
            "",
            "Generated by `tools/report/report` from the result files under `results/`; do not edit by hand. "
            "Times are per frame. Every table and figure names its result file, card and commit; "
            "[every result file](files/index.md) has a page of its own with all its tables.",
            "",
        ]
        parts += self.targets(standings)
        parts += self.headline(standings)
        for section in (
            self.scaling,
            self.broad,
            self.narrow,
            self.cuda_port,
            self.accuracy,
            self.peers,
            self.threads,
            self.launches,
            self.block_size,
            self.motion,
            self.scenes,
            self.model,
            self.auto,
        ):
            parts += section()
        parts += self.method()
        return "\n".join(parts), standings


def headline_block(report, standings):
    """The README's headline: 2 to 5 lines."""
    rows, sources = report.cpu_peer_rows()
    speedups = report.peer_speedups(rows)
    lines = []
    gpu_sentence = report.gpu_peer_sentence(report.gpu_peer_speedups())
    if speedups:
        lo, hi = min(s for _, s in speedups), max(s for _, s in speedups)
        cards = sorted({r.card for r in sources})
        commits = list(dict.fromkeys(r.commit for r in sorted(sources, key=lambda r: r.date)))
        lines.append(
            f"On an {' and '.join(cards)}, the best GPU pipeline takes a frame {lo:.0f}x to {hi:.0f}x faster "
            f"than the best peer (FCL or Bullet) for {size(speedups[0][0][1])} to "
            f"{size(speedups[-1][0][1])} objects of 24 triangles (commits {', '.join(commits)})."
        )
    if gpu_sentence:
        lines.append(gpu_sentence)
    for s in standings:
        if s.target.key == "frame-1m" and s.measured_us is not None:
            lines.append(
                f"1M objects of 24 triangles: {s.measured_us / 1e3:.2f} ms a frame on the {s.result.card} "
                f"(commit {s.result.commit})."
            )
            break
    lines.append("Details: [report/REPORT.md](report/REPORT.md).")
    return "\n".join(lines)


def build_report(results_dir, report_dir, readme_path=None):
    store = Store(results_dir)
    os.makedirs(os.path.join(report_dir, "files"), exist_ok=True)
    os.makedirs(os.path.join(report_dir, "figures"), exist_ok=True)
    for old in glob.glob(os.path.join(report_dir, "figures", "*")) + glob.glob(os.path.join(report_dir, "files", "*")):
        os.remove(old)
    report = Report(store, report_dir)
    text, standings = report.build()
    path = os.path.join(report_dir, "REPORT.md")
    with open(path, "w") as f:
        f.write(text)
    for rel, result in store.files.items():
        for scene, n, t, label in duplicate_labels(result.rows):
            print(f"warning: results/{rel}: two rows of {scene} N={n} T={t} read '{label}'", file=sys.stderr)
        with open(os.path.join(report_dir, report.page(result)), "w") as f:
            f.write(pages.file_page(store, result))
    with open(os.path.join(report_dir, "files", "index.md"), "w") as f:
        f.write(pages.index_page(store, lambda r: f"{store.page_name(r)}.md"))
    if readme_path:
        readme.rewrite(
            readme_path,
            {
                "headline": headline_block(report, standings),
                "targets": tables.readme_targets_markdown(standings),
            },
        )
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--results", default=os.path.join(ROOT, "results"), help="folder of result files")
    parser.add_argument("--report", default=os.path.join(ROOT, "report"), help="folder of the generated report")
    parser.add_argument(
        "--readme",
        default=os.path.join(ROOT, "README.md"),
        help="README whose generated blocks to rewrite ('' for none)",
    )
    args = parser.parse_args(argv)
    start = time.monotonic()
    path = build_report(args.results, args.report, args.readme or None)
    with open(path) as f:
        count = sum(1 for _ in f)
    print(f"{path}: {count} lines, in {time.monotonic() - start:.1f} s")
    if count > MAX_LINES:
        print(f"warning: {path} has more than {MAX_LINES} lines", file=sys.stderr)

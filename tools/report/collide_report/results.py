"""Reading result files: one row per benchmark, with the parameters parsed from its name."""
import glob
import json
import os
from dataclasses import dataclass, field

# The CPU pipeline of V-Collide, against which every speedup is computed.
BASELINE = ("linked-list", "obb-tree")
UNIT_TO_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
# A row label's note on where its poses came from (none: replayed from the host).
MOTION_LABELS = {"device": " (motion on the device)", "resident": " (poses resident on the device, the step untimed)"}


@dataclass
class Row:
    suite: str
    scene: str
    objects: int
    triangles: int
    broad: str
    narrow: str
    precision: str
    us_per_frame: float
    counters: dict = field(default_factory=dict)
    graphs: bool = True      # GPU strategies: frames replayed as CUDA graphs
    chained: bool = True     # GPU broad + GPU narrow: the narrow phase queued behind the broad (one wait a frame)
    reference: str = ""      # a yardstick, not a strategy pair (a bare CUB sort)
    frame: str = "object"    # float and double: the frame the narrow phase computed in
    ranks: int = 0           # collide_mpi: the MPI ranks of the run
    # where the poses come from: replayed from the host, moved on the device (the step in the frame's
    # time), or resident there (moved on the device before the frame's clock starts)
    motion: str = "host"
    layout: str = "auto"     # gpu-all-triangles: how triangle pairs spread over threads (warp, thread, batched, listed)
    # gpu-cell-sweep: threads an object's sweep takes (0: the default, auto since 8c153b5 and 1
    # before it; 1: a thread; 5: a column each; 32: a warp)
    sweep_threads: int = 0
    registers: int = 0       # gpu-all-triangles: its kernels' register cap (0: the compiler's choice)
    one_block: bool = False  # gpu-cell-sweep: a frame of up to 4096 objects in one block (--one-block on)
    tri_test: str = "sat"    # the full triangle test (--tri-test): the separating axes or Moller's intervals

    @property
    def default_policies(self):
        """Auto's layout and sweep threads, several kernels, the SAT: the row a comparison of
        something else (chaining, the motion) takes."""
        return self.layout == "auto" and self.sweep_threads == 0 and not self.one_block and self.tri_test == "sat"

    @property
    def mode(self):
        """The precision, and the frame where it is not the default one."""
        return self.precision if self.frame == "object" else f"{self.precision}, world frame"

    @property
    def pair(self):
        return (self.broad, self.narrow)

    @property
    def label(self):
        if self.reference:
            return f"reference: {self.reference}"
        return (f"{self.broad} + {self.narrow}" + ("" if self.mode == "double" else f" ({self.mode})")
                + ("" if self.graphs else " (graphs off)") + ("" if self.chained else " (unchained)")
                + MOTION_LABELS.get(self.motion, "")
                + ("" if self.layout == "auto" else f" (layout {self.layout})")
                + (f" (at most {self.registers} registers)" if self.registers else "")
                + {0: "", 1: " (a thread a sweep)", 5: " (a thread a sweep column)"}.get(self.sweep_threads,
                                                               f" ({self.sweep_threads} threads a sweep)")
                + (" (one block)" if self.one_block else "")
                + (" (Moller's test)" if self.tri_test == "moller" else "")
                + (f" ({self.ranks} ranks)" if self.ranks else ""))

    @property
    def device(self):
        if self.reference:
            return "gpu"
        return "gpu" if self.broad.startswith("gpu-") or self.narrow.startswith("gpu-") else "cpu"

    @property
    def ms_per_frame(self):
        return self.us_per_frame / 1e3


@dataclass
class ResultFile:
    path: str
    context: dict
    rows: list

    @property
    def suite(self):
        return self.context.get("suite", "?")

    @property
    def skipped(self):
        text = self.context.get("skipped", "")
        return [line for line in text.split("\n") if line]

    def provenance(self):
        """Where every number of this file comes from: device, CPU, commit, date."""
        c = self.context
        gpu = c.get("gpu_name", "none")
        device = f"{gpu} ({c.get('gpu_sms', '?')} SMs, driver {c.get('gpu_driver', '?')}, CUDA {c.get('cuda_runtime', '?')})" \
            if gpu != "none" else "no GPU"
        return (f"{device}; CPU {c.get('cpu_model', '?')}; {c.get('build_type', '?')} build; "
                f"commit {c.get('commit', '?')}; run {c.get('date', '?')}")


def parse_name(name):
    """'seed/scene:brownian-slow/N:1024/T:24/broad:b/narrow:n/precision:double/manual_time' -> dict."""
    parts = name.split("/")
    fields = {"suite": parts[0]}
    for part in parts[1:]:
        if ":" in part:
            key, value = part.split(":", 1)
            fields[key] = value
    return fields


def load(path):
    with open(path) as f:
        return load_doc(json.load(f), path)


def measured_runs(benchmarks):
    """Each case's measurement once: its own entry, or for a case repeated
    (--benchmark_repetitions) its repetitions' median, Google Benchmark's aggregate, named as the
    case and counting its repetitions; the other aggregates are dropped."""
    medians = {b.get("run_name"): b for b in benchmarks
               if b.get("run_type") == "aggregate" and b.get("aggregate_name") == "median"}
    out, seen = [], set()
    for b in benchmarks:
        if b.get("run_type", "iteration") != "iteration" or b.get("error_occurred"):
            continue
        run = b.get("run_name", b["name"])
        if b.get("repetitions", 1) > 1 and run in medians:
            if run in seen:
                continue
            seen.add(run)
            b = dict(medians[run], name=b["name"], run_type="iteration", repetitions=b["repetitions"])
        out.append(b)
    return out


def load_doc(doc, path=""):
    """A result file's parsed JSON as rows."""
    rows = []
    for b in measured_runs(doc.get("benchmarks", [])):
        f = parse_name(b["name"])
        counters = {k: v for k, v in b.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        rows.append(Row(suite=f["suite"], scene=f.get("scene", "?"), objects=int(f.get("N", 0)), triangles=int(f.get("T", 0)),
                        broad=f.get("broad", "?"), narrow=f.get("narrow", "?"), precision=f.get("precision", "double"),
                        us_per_frame=b["real_time"] * UNIT_TO_US[b.get("time_unit", "ns")], counters=counters,
                        graphs=f.get("graphs", "on") != "off", chained=f.get("chain", "on") != "off",
                        reference=f.get("reference", ""),
                        frame=f.get("frame", "object"), ranks=int(f.get("ranks", 0)),
                        motion=f.get("motion", "host"), layout=f.get("layout", "auto"),
                        sweep_threads=int(f.get("sweep-threads", 0)), registers=int(f.get("registers", 0)),
                        one_block=f.get("one-block", "off") == "on", tri_test=f.get("tri-test", "sat")))
    return ResultFile(path=path, context=doc.get("context", {}), rows=rows)


INCOMPLETE = ".incomplete"  # a killed run's checkpoint: suite-device-date.incomplete.json


def latest_per_suite(folder):
    """The newest file of each suite and device in a results folder (names: suite-device-date.json);
    of one date, a whole run's file before a killed run's checkpoint."""
    newest = {}
    for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
        stem = os.path.basename(path)[:-5]
        whole = not stem.endswith(INCOMPLETE)
        stem = stem if whole else stem[:-len(INCOMPLETE)]
        suite_device, date = stem.rsplit("-", 3)[0], "-".join(stem.rsplit("-", 3)[1:])
        if suite_device not in newest or (date, whole) >= newest[suite_device][0]:
            newest[suite_device] = ((date, whole), path)
    return [load(path) for _, (_, path) in sorted(newest.items())]

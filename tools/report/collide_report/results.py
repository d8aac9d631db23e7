"""Reading result files (Google Benchmark's JSON, plain or gzipped): one row per benchmark case, its
parameters from the row's `params` where the file has them, else parsed from its name."""

import gzip
import json
import re
from dataclasses import dataclass, field

from . import names

# The CPU pipeline of V-Collide, against which every speedup is computed.
BASELINE = ("linked-list", "obb-tree")
UNIT_TO_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
MOTION_LABELS = names.MOTION_LABELS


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
    options: dict = field(default_factory=dict)  # option name -> value (strings, as on the command line)
    defaults: dict = field(default_factory=dict)  # option name -> default, where the file declares it
    reference: str = ""  # a yardstick, not a strategy pair (a bare CUB sort)
    ranks: int = 0  # collide_mpi: the MPI ranks of the run
    params: dict = field(default_factory=dict)  # the row's `params` as the file has them (new files)

    def default(self, name):
        return self.defaults.get(name, names.DEFAULTS.get(name))

    def option(self, name):
        value = self.options.get(name)
        return self.default(name) if value is None else value

    def changed(self):
        """The options whose value differs from their default, in label order."""
        changed = {k: v for k, v in self.options.items() if v != self.default(k)}
        return {k: changed[k] for k in names.label_order(changed)}

    # The options the tables compare by.
    @property
    def graphs(self):
        return self.option("graphs") != "off"

    @property
    def chained(self):
        return self.option("chain") != "off"

    @property
    def frame(self):
        return self.option("frame")

    @property
    def motion(self):
        """Where the poses come from: 'replay' (from the host), 'device' or 'resident'."""
        return self.option("motion")

    @property
    def layout(self):
        return self.option("triangle-layout")

    @property
    def registers(self):
        """gpu-all-triangles' register cap: 'auto', '0' (none) or a number of registers."""
        return self.option("register-cap")

    @property
    def sweep_threads(self):
        """gpu-cell-sweep's threads a sweep: 0 for auto."""
        value = self.option("sweep-threads")
        return int(value) if value and value.isdigit() else 0

    @property
    def one_block(self):
        return self.option("one-block") == "on"

    @property
    def tri_test(self):
        return self.option("tri-test")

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
    def has_cpu_phase(self):
        return not self.reference and (
            not self.broad.startswith("gpu-") or self.narrow not in ("", "none") and not self.narrow.startswith("gpu-")
        )

    @property
    def threads(self):
        """The threads the row's CPU phases ran on (the `cpu_threads` counter; the peers' rows say 1),
        or None: no CPU phase, or a file from before the counter (whose CPU phases ran on one thread).
        Not the row's `threads`: Google Benchmark's threads running the benchmark, 1 in every file."""
        value = self.counters.get("cpu_threads")
        return int(value) if isinstance(value, (int, float)) and self.has_cpu_phase else None

    def label_without(self, *option_names):
        if self.reference:
            return f"reference: {self.reference}"
        text = f"{self.broad} + {self.narrow}" + ("" if self.mode == "double" else f" ({self.mode})")
        for name, value in self.changed().items():
            # The threads are said as the row ran them (below), not as given (0: every hardware thread).
            if name not in ("frame", "threads") and name not in option_names:
                text += names.describe(name, value)
        if self.threads is not None and "threads" not in option_names:
            text += names.threads_label(self.threads)
        return text + (f" ({self.ranks} ranks)" if self.ranks else "")

    @property
    def label(self):
        """The strategy pair and every option that differs from its default."""
        return self.label_without()

    @property
    def device(self):
        if self.reference:
            return "gpu"
        if "peer_device" in self.params:  # a Python peer: the device its library ran on
            return "gpu" if str(self.params["peer_device"]).startswith("cuda") else "cpu"
        return "gpu" if self.broad.startswith("gpu-") or self.narrow.startswith("gpu-") else "cpu"

    @property
    def ms_per_frame(self):
        return self.us_per_frame / 1e3

    def value(self, counter):
        """A measured value in microseconds: 'real_time' (the frame's) or a counter in ms."""
        if counter == "real_time":
            return self.us_per_frame
        v = self.counters.get(counter)
        return None if v is None else v * 1e3

    def matches(self, case):
        """Whether this row is the case named by `case` (params: sizes, strategies, options), with
        every option `case` leaves out at its default."""
        fields = {
            "suite": self.suite,
            "scene": self.scene,
            "objects": self.objects,
            "triangles": self.triangles,
            "broad": self.broad,
            "narrow": self.narrow,
            "precision": self.precision,
            "reference": self.reference,
        }
        for key, want in case.items():
            have = fields[key] if key in fields else self.option(key)
            if str(have) != str(want):
                return False
        return all(k in case for k in self.changed())


@dataclass
class ResultFile:
    path: str
    context: dict
    rows: list
    doc: dict = field(default_factory=dict)  # the parsed JSON (census files: their whole content)

    @property
    def suite(self):
        return names.suite(self.context.get("suite", "?"))

    @property
    def is_benchmark(self):
        return "benchmarks" in self.doc or bool(self.rows) or "suite" in self.context

    @property
    def device_slug(self):
        gpu = self.context.get("gpu_name") or "none"
        return "cpu" if gpu == "none" else re.sub(r"[^a-z0-9]+", "-", gpu.lower()).strip("-")

    @property
    def card(self):
        """The machine in a few words: 'NVIDIA H100 80GB HBM3', or the CPU's model."""
        gpu = self.context.get("gpu_name") or "none"
        return gpu if gpu != "none" else f"CPU ({self.context.get('cpu_model', '?')})"

    @property
    def commit(self):
        return str(self.context.get("commit", "?"))[:7]

    @property
    def date(self):
        return str(self.context.get("date", ""))

    @property
    def filtered(self):
        return bool(self.context.get("filter"))

    @property
    def incomplete(self):
        return bool(self.context.get("incomplete"))

    @property
    def skipped(self):
        text = self.context.get("skipped", "")
        return [names.modern_text(line) for line in text.split("\n") if line]

    @property
    def description(self):
        return names.modern_text(self.context.get("suite_description", ""))

    @property
    def build_type(self):
        """The project's build type: collide_build_type, or build_type in files written before it;
        never Google Benchmark's library_build_type, which is how its own library was built."""
        c = self.context
        return c.get("collide_build_type") or c.get("build_type") or "?"

    def provenance(self):
        """Where every number of this file comes from: device, CPU, commit, date."""
        c = self.context
        gpu = c.get("gpu_name", "none")
        device = (
            f"{gpu} ({c.get('gpu_sms', '?')} SMs, driver {c.get('gpu_driver', '?')}, CUDA {c.get('cuda_runtime', '?')})"
            if gpu != "none"
            else "no GPU"
        )
        return (
            f"{device}; CPU {c.get('cpu_model', '?')}; {self.build_type} build; "
            f"commit {c.get('commit', '?')}; run {c.get('date', '?')}"
        )


def parse_name(name):
    """'seed/scene:brownian-slow/N:1024/T:24/broad:b/narrow:n/precision:double/manual_time' -> dict."""
    parts = name.split("/")
    fields = {"suite": parts[0]}
    for part in parts[1:]:
        if ":" in part:
            key, value = part.split(":", 1)
            fields[key] = value
    return fields


def read_json(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        return json.load(f)


def load(path):
    return load_doc(read_json(path), path)


def measured_runs(benchmarks):
    """Each case's measurement once: its own entry, or for a case repeated
    (--benchmark_repetitions) its repetitions' median, Google Benchmark's aggregate, named as the
    case and counting its repetitions; the other aggregates are dropped."""
    medians = {
        b.get("run_name"): b
        for b in benchmarks
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") == "median"
    }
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


def strategy_defaults(context, *strategies):
    """The defaults the context's `strategies` declares for these strategies' options."""
    declared = context.get("strategies") or {}
    defaults = {}
    for name in strategies:
        spec = declared.get(name) or {}
        for option in spec.get("options", []):
            default = option.get("default", option.get("default_value"))
            if "name" in option and default is not None:
                defaults[option["name"]] = str(default)
    return defaults


def _row_from_params(b, params, context, us, counters, upload_ahead_default):
    broad, narrow = params.get("broad", "?"), params.get("narrow", "?")
    options = {k: str(v) for k, v in params.items() if k not in names.PARAM_FIELDS}
    return Row(
        suite=names.suite(str(params.get("suite", "?"))),
        scene=str(params.get("scene", "?")),
        objects=int(params.get("objects", 0)),
        triangles=int(params.get("triangles", 0)),
        broad=names.strategy(str(broad)),
        narrow=names.strategy(str(narrow)),
        precision=str(params.get("precision", "double")),
        us_per_frame=us,
        counters=counters,
        options=options,
        defaults=dict(strategy_defaults(context, broad, narrow), **{"upload-ahead": upload_ahead_default}),
        reference=str(params.get("reference", "")),
        ranks=int(params.get("ranks", 0)),
        params=dict(params),
    )


def _row_from_name(b, us, counters):
    f = parse_name(b["name"])
    options = {names.option_of_case_key(k): v for k, v in f.items() if k not in names.NAME_FIELDS and k != "suite"}
    return Row(
        suite=names.suite(f["suite"]),
        scene=f.get("scene", "?"),
        objects=int(f.get("N", 0)),
        triangles=int(f.get("T", 0)),
        broad=names.strategy(f.get("broad", "?")),
        narrow=names.strategy(f.get("narrow", "?")),
        precision=f.get("precision", "double"),
        us_per_frame=us,
        counters=counters,
        options=options,
        reference=f.get("reference", ""),
        ranks=int(f.get("ranks", 0)),
    )


def _upload_ahead_default(context, benchmarks):
    """What a row without an `upload-ahead` param ran with: the file's context says; a file from
    before it does not, and then its rows that name the option name what was not the default."""
    if "upload_ahead_default" in context:
        return str(context["upload_ahead_default"])
    names_off = any(isinstance(b.get("params"), dict) and b["params"].get("upload-ahead") == "off" for b in benchmarks)
    return "on" if names_off else "off"


def load_doc(doc, path=""):
    """A result file's parsed JSON as rows."""
    context = doc.get("context", {}) if isinstance(doc, dict) else {}
    benchmarks = doc.get("benchmarks", []) if isinstance(doc, dict) else []
    upload_ahead_default = _upload_ahead_default(context, benchmarks)
    rows = []
    for b in measured_runs(benchmarks):
        counters = {k: v for k, v in b.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        us = b["real_time"] * UNIT_TO_US[b.get("time_unit", "ns")]
        params = b.get("params")
        if isinstance(params, dict) and params:
            rows.append(_row_from_params(b, params, context, us, counters, upload_ahead_default))
        else:
            rows.append(_row_from_name(b, us, counters))
    return ResultFile(path=path, context=context, rows=rows, doc=doc if isinstance(doc, dict) else {})


def duplicate_labels(rows):
    """(scene, N, T, label) of every label that two rows of one size share: two cases that would read
    alike in a table (an explicit option given its default's name, say)."""
    seen, twice = set(), []
    for r in rows:
        key = (r.scene, r.objects, r.triangles, r.label)
        if key in seen and key not in twice:
            twice.append(key)
        seen.add(key)
    return twice

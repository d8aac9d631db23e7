"""The project's targets as data: what each asks, its threshold, and where its latest measurement
is (a result file under results/ per card, the case by its params, the counter read). A target
prefers a canonical file; it names an archive file where its latest measurement is only there
(a run filtered to the target's cases)."""

from dataclasses import dataclass

# The frame the frame targets name: gpu-cell-sweep + gpu-all-triangles in double, Brownian objects
# of 24 triangles, the motion on the device inside the frame's time, every other option its default.
FRAME = {
    "scene": "brownian-slow",
    "triangles": 24,
    "broad": "gpu-cell-sweep",
    "narrow": "gpu-all-triangles",
    "precision": "double",
    "motion": "device",
}
BROAD_1M = {
    "scene": "brownian-slow",
    "objects": 1048576,
    "triangles": 24,
    "broad": "gpu-cell-sweep",
    "narrow": "none",
    "precision": "double",
}
CUB_SORT_1M = {"reference": "cub-radix-sort-pairs", "objects": 1048576}
# The scenes suite's default GPU pipeline at 1M objects, from poses resident on the device; each
# family against the uniform Brownian scene of its candidate pairs an object (uniform-like-<family>)
# in the same run.
SCENE_1M = {
    "triangles": 24,
    "broad": "gpu-cell-sweep",
    "narrow": "gpu-all-triangles",
    "precision": "double",
    "motion": "resident",
    "objects": 1048576,
}
UNIFORM_1M = dict(SCENE_1M, scene="brownian-slow")
SCENE_SOURCES = (
    "nvidia-h100-80gb-hbm3/scenes.json",
    "nvidia-h200/scenes.json",
    "nvidia-h200/scenes-1m.json",
    "nvidia-h200/scenes-1m-broad.json",
)
# The big meshes' rows of a run that stopped at the next case (a resident case gpu-bfs cannot chain).
BIG_SCENE_SOURCES = (*SCENE_SOURCES, "nvidia-h200/scenes-big.json.incomplete")
SCENES_PENDING = "the scenes suite's 1M rows have not run on a GPU yet (64K: part of a run)"
# gpu-lbvh against the cell sweep on each family at 1M, both in one run.
BROAD_SCENE_SOURCES = (
    "nvidia-h100-80gb-hbm3/scenes.json",
    "nvidia-h200/scenes.json",
    "nvidia-h200/scenes-1m-broad.json",
)
BROAD_SCENES_PENDING = (
    "gpu-lbvh with its large boxes kept out of its walks has not run beside the cell sweep at 1M yet (the walks "
    "before took 1,033 ms on the container and 474 ms on the terrain: nvidia-h200/scenes-1mlbvh.json)"
)
CONTAINER_PENDING = (
    "its yardstick (uniform-like-container, as many candidates an object) has not run on a GPU yet; the "
    "container's frame is in nvidia-h200/scenes-1m.json"
)
# The CPU pipeline at 256K objects of the threads suite, on every hardware thread (the GPU machine's
# 16 cores) against one thread, in the same run.
CPU_PIPELINE_256K = {
    "scene": "brownian-slow",
    "objects": 262144,
    "triangles": 24,
    "broad": "cell-sweep",
    "narrow": "obb-tree",
    "precision": "double",
}


# The model suite at 1M objects, from poses resident on the device: each simplification against the
# same scene without it, in the same run.
MODEL_1M = {"objects": 1048576, "broad": "gpu-cell-sweep", "precision": "double", "motion": "resident"}
MODEL_SOURCES = ("nvidia-h100-80gb-hbm3/model.json", "nvidia-h200/model.json", "nvidia-h200/model-1m.json")
MODEL_PENDING = "the model suite's 1M rows have not run on a GPU yet (64K: nvidia-h200/model-model64k.json)"
# The peers suite: our default GPU pipeline from resident poses against Warp's frame (poses on the
# device to pairs on the device) in the same run.
OURS_RESIDENT = {
    "scene": "brownian-slow",
    "triangles": 24,
    "broad": "gpu-cell-sweep",
    "narrow": "gpu-all-triangles",
    "precision": "double",
    "motion": "resident",
}
# Its frame from poses on its device to pairs there: resident, as the peers' rows say.
WARP = {
    "scene": "brownian-slow",
    "triangles": 24,
    "broad": "warp",
    "narrow": "warp",
    "precision": "float",
    "motion": "resident",
}
PEER_SOURCES = ("nvidia-h100-80gb-hbm3/peers.json", "nvidia-h200/peers.json", "nvidia-h200/peers-gpu.json")
PEERS_PENDING = "the GPU peers have not run on a GPU yet"


@dataclass(frozen=True)
class Target:
    key: str
    text: str  # what it asks, in a few words
    case: dict  # the case to read, by params (old files: parsed from the case's name)
    counter: str  # "real_time": the frame's time; else a counter in ms ("device_ms")
    threshold_us: float = 0.0  # met at or under this many microseconds
    reference: dict = None  # or: met at or under `times` x this row of the same run
    times: float = 0.0
    unit: str = "us"  # how measured values are shown: "us" or "ms"
    # Result files under results/ that measure it: of each card's, the newest run that has the case
    # counts, so that a new canonical run takes over from an older archive file by itself.
    sources: tuple = ()
    # Why no file measures it yet (a target set before its suite has run on a GPU); "" once one does.
    pending: str = ""


def _model_target(key, text, case, reference_change, times):
    """A model suite target at 1M: the case against the same case with `reference_change` applied,
    in the same run."""
    case = dict(MODEL_1M, **case)
    return Target(
        key=key,
        text=text,
        case=case,
        counter="real_time",
        reference=dict(case, **reference_change),
        times=times,
        unit="ms",
        sources=MODEL_SOURCES,
        pending=MODEL_PENDING,
    )


TARGETS = (
    Target(
        key="frame-4096",
        text="4096 x 24, the whole frame (motion, boxes, broad, narrow, pairs on the host)",
        case=dict(FRAME, objects=4096),
        counter="real_time",
        threshold_us=100.0,
        unit="us",
        sources=(
            "nvidia-h100-80gb-hbm3/narrow.json",
            "nvidia-h200/narrow.json",
            "archive/narrow-cell-records-nvidia-h100-80gb-hbm3-2026-12-21.json.gz",
            "archive/narrow-spread-cap-rerun-nvidia-h200-2026-12-21.json.gz",
            "nvidia-h200/narrow-targets.json",
        ),
    ),
    Target(
        key="frame-1m",
        text="1M x 24, the whole frame",
        case=dict(FRAME, objects=1048576),
        counter="real_time",
        threshold_us=2000.0,
        unit="ms",
        sources=(
            "nvidia-h100-80gb-hbm3/narrow.json",
            "nvidia-h200/narrow.json",
            "archive/narrow-cell-records-nvidia-h100-80gb-hbm3-2026-12-21.json.gz",
            # That run measured a change that was reverted: its base's rows, from the same run, stand.
            "archive/base/narrow-object-table-cd10a9f-nvidia-h200-2026-12-21.json.gz",
            "nvidia-h200/narrow-targets.json",
        ),
    ),
    Target(
        key="broad-1m",
        text="1M objects, the broad phase's device time (boxes, sort, sweep, pairs) within 3x a bare CUB radix "
        "sort of 1M (key, value) pairs in the same run",
        case=BROAD_1M,
        counter="device_ms",
        reference=CUB_SORT_1M,
        times=3.0,
        unit="us",
        sources=(
            "nvidia-h100-80gb-hbm3/scaling.json",
            "nvidia-h200/scaling.json",
            "archive/scaling-dependent-launch-rerun-nvidia-h100-80gb-hbm3-2026-12-22.json.gz",
            "archive/scaling-dependent-launch-nvidia-h200-2026-12-22.json.gz",
            "nvidia-h200/scaling-targets.json",
        ),
    ),
    *(
        Target(
            key=f"scene-{family}-1m",
            text=f"{family}, 1M x 24 (gpu-cell-sweep + {extra.get('narrow', 'gpu-all-triangles')} from resident "
            f"poses) within 2x of the frame of {uniform} (gpu-all-triangles) in the same run",
            case=dict(SCENE_1M, scene=family, **extra),
            counter="real_time",
            reference=dict(UNIFORM_1M, scene=uniform),
            times=2.0,
            unit="ms",
            sources=sources,
            pending=pending,
        )
        for family, extra, uniform, sources, pending in (
            ("mixed-sizes", {}, "uniform-like-mixed-sizes", SCENE_SOURCES, SCENES_PENDING),
            ("clusters", {}, "uniform-like-clusters", SCENE_SOURCES, SCENES_PENDING),
            ("pile", {}, "uniform-like-pile", SCENE_SOURCES, SCENES_PENDING),
            # A fixed terrain or container is one object more; the terrain's pairs take a tree walk.
            (
                "ground",
                {"objects": 1048577, "narrow": "gpu-warp"},
                "uniform-like-ground",
                SCENE_SOURCES,
                SCENES_PENDING,
            ),
            # The container's box meets every object's: its yardstick has as many candidates an object,
            # a case the 1M run before it does not hold.
            ("container", {"objects": 1048577}, "uniform-like-container", BROAD_SCENE_SOURCES, CONTAINER_PENDING),
        )
    ),
    *(
        Target(
            key=f"lbvh-{family}-1m",
            text=f"{family}, 1M x 24: gpu-lbvh + {narrow} (resident poses) within 1.5x of gpu-cell-sweep's frame "
            "in the same run",
            case=dict(SCENE_1M, scene=family, objects=objects, narrow=narrow, broad="gpu-lbvh"),
            counter="real_time",
            reference=dict(SCENE_1M, scene=family, objects=objects, narrow=narrow),
            times=1.5,
            unit="ms",
            sources=BROAD_SCENE_SOURCES,
            pending=BROAD_SCENES_PENDING,
        )
        for family, objects, narrow in (
            ("brownian-slow", 1048576, "gpu-all-triangles"),
            ("mixed-sizes", 1048576, "gpu-all-triangles"),
            ("clusters", 1048576, "gpu-all-triangles"),
            ("pile", 1048576, "gpu-all-triangles"),
            ("ground", 1048577, "gpu-warp"),
            ("container", 1048577, "gpu-all-triangles"),
        )
    ),
    Target(
        key="cpu-threads-256k",
        text="256K x 24, the CPU pipeline (cell-sweep + obb-tree) on every core of the 16-core GPU machine within "
        "1/10 of its time on one thread in the same run",
        case=dict(CPU_PIPELINE_256K, threads="0"),
        counter="real_time",
        reference=dict(CPU_PIPELINE_256K, threads="1"),
        times=0.1,
        unit="ms",
        sources=("nvidia-h100-80gb-hbm3/threads.json", "nvidia-h200/threads.json", "nvidia-h200/threads-256k.json"),
        pending="the threads suite has not run on the 16-core GPU machine yet",
    ),
    *(
        Target(
            key=f"peers-warp-{label}",
            text=f"{label} x 24, our default GPU pipeline (resident poses) at least {1 / times:.0f}x faster than "
            "Warp in float in the same run",
            case=dict(OURS_RESIDENT, objects=objects),
            counter="real_time",
            reference=dict(WARP, objects=objects),
            times=times,
            unit="us",
            sources=PEER_SOURCES,
            pending=PEERS_PENDING,
        )
        for label, objects, times in (("4096", 4096, 0.5), ("64K", 65536, 0.2), ("1M", 1048576, 0.2))
    ),
    Target(
        key="replay-1m",
        text="1M x 24 replayed from the host (gpu-cell-sweep + gpu-all-triangles, the next frame's poses uploaded "
        "while this one is detected) within 1.3x of a bare upload of as many poses in the same run (the upload "
        "is the larger of it and the resident frame)",
        case=dict(FRAME, objects=1048576, motion="replay", **{"upload-ahead": "on"}),
        counter="real_time",
        reference={"reference": "pose-upload", "objects": 1048576},
        times=1.3,
        unit="ms",
        sources=("nvidia-h200/narrow.json", "nvidia-h200/narrow-ahead.json", "nvidia-h200/narrow-replay.json"),
    ),
    _model_target(
        "spheres-1m",
        "1M analytic spheres, gpu-spheres (resident poses) at least 10x faster than their 24-triangle meshes "
        "with gpu-all-triangles in the same run",
        dict(scene="brownian-analytic-spheres", triangles=24, narrow="gpu-spheres"),
        dict(narrow="gpu-all-triangles"),
        0.1,
    ),
    _model_target(
        "convex-1m",
        "1M convex polytopes of 24 to 100 faces, gpu-spheres (resident poses) at least 2x faster than their "
        "triangles with gpu-warp in the same run",
        dict(scene="brownian-analytic-convex", triangles=62, narrow="gpu-spheres"),
        dict(narrow="gpu-warp"),
        0.5,
    ),
    _model_target(
        "resting-1m",
        "1M objects on a terrain, 90% at rest: gpu-cell-sweep + gpu-warp (resident poses) with --static at "
        "least 4x faster than without in the same run",
        dict(scene="ground-resting", objects=1048577, triangles=24, narrow="gpu-warp"),
        dict(static="off"),
        0.25,
    ),
    Target(
        key="big-tori",
        text="two linked tori of 10^6 triangles each, near-touching: the narrow phase's device time (trees built "
        "before)",
        case={
            "scene": "big-tori",
            "broad": "gpu-cell-sweep",
            "narrow": "gpu-dfs",
            "precision": "double",
            "motion": "resident",
        },
        counter="narrow_ms",
        threshold_us=1000.0,
        unit="ms",
        sources=BIG_SCENE_SOURCES,
        pending=SCENES_PENDING,
    ),
)


@dataclass
class Standing:
    """One target measured in one file."""

    target: Target
    source: str  # the file, under results/
    result: object = None  # its ResultFile (None: the file is missing)
    measured_us: float = None
    threshold_us: float = None
    reference_us: float = None
    problem: str = ""  # why there is no measurement

    @property
    def met(self):
        return self.measured_us is not None and self.measured_us <= self.threshold_us

    @property
    def margin_us(self):
        """How far under the threshold (negative: over it)."""
        return None if self.measured_us is None else self.threshold_us - self.measured_us


def _one(rows, case):
    found = [r for r in rows if r.matches(case)]
    return found[0] if len(found) == 1 else None, len(found)


def measure(target, store, source):
    """The target's standing in one result file of a Store."""
    result = store.get(source)
    standing = Standing(target, source, result)
    if result is None:
        standing.problem = "file missing"
        return standing
    row, count = _one(result.rows, target.case)
    if row is None:
        standing.problem = f"{count} rows match the case"
        return standing
    standing.measured_us = row.value(target.counter)
    if standing.measured_us is None:
        standing.problem = f"no {target.counter} in the row"
        return standing
    if target.reference is not None:
        ref, count = _one(result.rows, target.reference)
        if ref is None:
            standing.problem = f"{count} reference rows in the run"
            standing.measured_us = None
            return standing
        standing.reference_us = ref.us_per_frame
        standing.threshold_us = target.times * ref.us_per_frame
    else:
        standing.threshold_us = target.threshold_us
    return standing


def standings(store, targets=TARGETS):
    """Each target on each card, from the newest of its sources that measures it (a card with no
    measurement shows the newest source's problem)."""
    out = []
    for target in targets:
        by_card = {}
        for source in target.sources:
            s = measure(target, store, source)
            if s.result is None:
                continue
            card = s.result.device_slug
            best = by_card.get(card)
            rank = (s.measured_us is not None, s.result.date)
            if best is None or rank > (best.measured_us is not None, best.result.date):
                by_card[card] = s
        if by_card:
            out += [by_card[card] for card in sorted(by_card)]
        elif target.sources:
            out.append(measure(target, store, target.sources[0]))
    return out

"""ctest: runs the quick suite once and checks the JSON it writes: the schema, the counters on every
benchmark, and pair counts equal to the pipeline's own answer from `collide run` on the same scene;
then that a run killed part-way leaves what it finished, marked incomplete."""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

COLLIDE = os.environ["COLLIDE"]
CONTEXT_KEYS = ["suite", "gpu_name", "gpu_sms", "gpu_driver", "cuda_runtime", "cpu_model", "collide_build_type",
                "commit", "skipped", "upload_ahead_default"]
BUILD_TYPE = os.environ.get("COLLIDE_BUILD_TYPE")  # the build's, as CMake built it
COUNTERS = ["frames", "objects", "triangles", "candidate_pairs", "colliding_pairs", "broad_ms", "narrow_ms", "transfer_ms",
            "triangle_tests", "box_tests", "candidate_pairs_all_frames", "colliding_pairs_all_frames"]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


with tempfile.TemporaryDirectory() as work:
    bench = subprocess.run([COLLIDE, "bench", "--suite", "quick", "--out-dir", work], capture_output=True, text=True)
    check(bench.returncode == 0, f"collide bench failed: {bench.stderr[-2000:]}")
    written = [os.path.join(d, f) for d, _, names in os.walk(work) for f in names]
    files = [f for f in written if os.path.basename(f) == "quick.json"]
    check(len(files) == 1, f"expected one <device>/quick.json, got {written}")
    # The file is written under .partial and renamed when every case has run: none may be left.
    partial = [f for f in written if f.endswith(".partial") or f.endswith(".incomplete")]
    check(not partial, f"a finished run left {partial}")
    doc = json.load(open(files[0]))
    for key in CONTEXT_KEYS:
        check(key in doc["context"], f"context lacks {key}")
    check(doc["context"].get("suite") == "quick", "context.suite is not quick")
    # What a row without an upload-ahead param ran with (the report reads older files as staged).
    check(doc["context"].get("upload_ahead_default") == "on", "context.upload_ahead_default is not on")
    # The project's build type, whatever Google Benchmark's library_build_type says of its own library.
    check(BUILD_TYPE is None or doc["context"].get("collide_build_type") == BUILD_TYPE,
          f"context.collide_build_type is {doc['context'].get('collide_build_type')!r}, the build is {BUILD_TYPE!r}")
    benchmarks = doc["benchmarks"]
    check(len(benchmarks) >= 6, f"only {len(benchmarks)} benchmarks")

    # The pipeline's own answer on the same scene, through the files a user would replay.
    scene = os.path.join(work, "scene")
    subprocess.run([COLLIDE, "generate", "brownian", "--objects", "256", "--triangles", "24", "--frames", "8",
                    "--speed", "slow", "--seed", "1", "--response", "none", "--out", scene, "-q"], check=True)
    run = subprocess.run([COLLIDE, "run", "--mesh", f"{scene}/mesh.inp", "--trans", f"{scene}/trans", "--objects", "256",
                          "-q"], check=True, capture_output=True, text=True)
    expected_pairs = len(run.stdout.splitlines())
    check(expected_pairs > 0, "the quick scene has no collisions")

    # Exactly one row is what `--broad auto --narrow auto` runs on this scene here, and it is the pair
    # `collide run --broad auto --narrow auto` says it picked.
    picked = [b["name"] for b in benchmarks if b.get("auto_pick") == 1]
    check(all("auto_pick" in b for b in benchmarks), "a row lacks auto_pick")
    check(len(picked) == 1, f"auto_pick marks {picked}")
    told = subprocess.run([COLLIDE, "run", "--mesh", f"{scene}/mesh.inp", "--trans", f"{scene}/trans",
                           "--objects", "256", "--broad", "auto", "--narrow", "auto"], capture_output=True, text=True)
    line = next((x for x in told.stderr.splitlines() if x.startswith("auto:")), "")
    for name in picked:
        broad, narrow = name.split("/broad:")[1].split("/")[0], name.split("/narrow:")[1].split("/")[0]
        check(f"--broad {broad}" in line and f"--narrow {narrow}" in line,
              f"auto_pick marks {name}, auto said {line!r}")

    candidates = set()
    for b in benchmarks:
        name = b["name"]
        for key in COUNTERS:
            check(key in b, f"{name}: counter {key} missing")
        if any(key not in b for key in COUNTERS):
            continue
        check(b["iterations"] > 0 and b["real_time"] > 0, f"{name}: no timed iterations")
        check(b["colliding_pairs_all_frames"] == expected_pairs,
              f"{name}: {b['colliding_pairs_all_frames']} colliding pairs, collide run says {expected_pairs}")
        check(b["frames"] == 8 and b["objects"] == 256, f"{name}: wrong scene size")
        check(b["broad_ms"] > 0 and b["narrow_ms"] >= 0, f"{name}: phase times missing")
        candidates.add(b["candidate_pairs_all_frames"])
    check(len(candidates) == 1, f"strategies disagree on candidate pairs: {candidates}")

    # Every row carries its resolved parameters, defaults included, and the context every strategy's
    # option schema: what the report labels rows by.
    strategies = doc["context"].get("strategies", {})
    for b in benchmarks:
        params = b.get("params")
        check(params is not None, f"{b['name']}: no params")
        if params is None:
            continue
        check(params.get("objects") == 256 and params.get("triangles") == 24, f"{b['name']}: params {params}")
        check(f"/broad:{params.get('broad')}/" in b["name"] and f"/narrow:{params.get('narrow')}/" in b["name"],
              f"{b['name']}: params name other strategies: {params}")
        for phase in ("broad", "narrow"):
            check(params.get(phase) in strategies, f"{b['name']}: context.strategies lacks {params.get(phase)}")
            for option in strategies.get(params.get(phase), {}).get("options", []):
                check(params.get(option["name"]) == option["default"],
                      f"{b['name']}: {option['name']} is {params.get(option['name'])!r}, not its default")
    check(any(o["name"] == "sweep-axis" for o in strategies.get("sort-sweep", {}).get("options", [])),
          "sort-sweep declares no sweep-axis in the context")

# A run killed part-way (as a time limit does) leaves the benchmarks it finished as complete JSON
# marked incomplete, and no file under the result's own name.
with tempfile.TemporaryDirectory() as work:
    # Each benchmark takes at least 2 s: time enough to see the first checkpoint before the second.
    bench = subprocess.Popen([COLLIDE, "bench", "--suite", "quick", "--out-dir", work, "--min-time", "2"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    checkpoints = []
    while not checkpoints and time.monotonic() < deadline and bench.poll() is None:
        time.sleep(0.05)
        checkpoints = [os.path.join(d, f) for d, _, names in os.walk(work) for f in names if f.endswith(".incomplete")]
    bench.send_signal(signal.SIGTERM)
    bench.wait()
    check(len(checkpoints) == 1, f"no checkpoint appeared while the suite ran: {list(os.walk(work))}")
    whole = [f for d, _, names in os.walk(work) for f in names if f.endswith(".json")]
    check(not whole, f"a killed run left {whole}, which reads as the whole suite")
    if checkpoints:
        doc = json.load(open(checkpoints[0]))
        done = [b for b in doc["benchmarks"] if b.get("run_type") == "iteration"]
        check(len(done) >= 1 and all("colliding_pairs_all_frames" in b for b in done),
              f"the checkpoint holds no whole benchmark: {doc['benchmarks']}")
        check(doc["context"].get("suite") == "quick", "the checkpoint's context lacks the suite")
        check(f"after {len(done)} of its " in doc["context"].get("incomplete", ""),
              f"the checkpoint does not say how far the run got: {doc['context'].get('incomplete')!r}")
        check(all("params" in b for b in done), "the checkpoint's rows lack their params")

# Repetitions: Google Benchmark's aggregates (a cv of a counter that is 0 every time is no number)
# still make a result file, and the progress counts each benchmark once.
with tempfile.TemporaryDirectory() as work:
    bench = subprocess.run([COLLIDE, "bench", "--suite", "quick", "--out-dir", work, "--filter",
                            "broad:cell-sweep/narrow:obb-tree/", "--min-time", "0.01",
                            "--benchmark=--benchmark_repetitions=3"], capture_output=True, text=True)
    check(bench.returncode == 0, f"collide bench with repetitions failed: {bench.stderr[-2000:]}")
    files = [os.path.join(d, f) for d, _, names in os.walk(work) for f in names if f.endswith(".json")]
    if len(files) == 1:
        doc = json.load(open(files[0]))
        aggregates = {b.get("aggregate_name") for b in doc["benchmarks"] if b.get("run_type") == "aggregate"}
        check({"mean", "median", "stddev"} <= aggregates, f"aggregates missing: {aggregates}")
        check(all("params" in b for b in doc["benchmarks"]), "a row lacks its params")
    else:
        check(False, f"expected one result file with repetitions, got {files}")
    check("[1/1]" in bench.stderr and "[2/1]" not in bench.stderr and "repetition 3 of 3" in bench.stderr,
          f"the progress does not count benchmarks once: {bench.stderr[-1500:]}")

# A replay of one frame (the accuracy suite's extreme scenes) times that frame afresh each time:
# nothing may come from the frame before (--static), which would time the cache instead.
with tempfile.TemporaryDirectory() as work:
    bench = subprocess.run([COLLIDE, "bench", "--suite", "accuracy", "--out-dir", work, "--filter",
                            "scene:far-1e3-touching/.*broad:brute-force/narrow:obb-tree/precision:exact$",
                            "--min-time", "0.01"], capture_output=True, text=True)
    check(bench.returncode == 0, f"collide bench --suite accuracy failed: {bench.stderr[-2000:]}")
    files = [os.path.join(d, f) for d, _, names in os.walk(work) for f in names if f.endswith(".json")]
    rows = json.load(open(files[0]))["benchmarks"] if len(files) == 1 else []
    check(len(rows) == 1, f"expected one accuracy row, got {files}")
    for b in rows:
        check(b.get("static_pairs") == 0 and b.get("triangle_tests", 0) > 0,
              f"a one-frame replay was answered from the frame before: {b.get('static_pairs')} pairs kept")

for f in failures:
    print("FAIL:", f)
print(f"bench quick: {0 if failures else 1} passed, {1 if failures else 0} failed")
sys.exit(1 if failures else 0)

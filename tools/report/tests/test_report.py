"""The report package on small fixed result files: the tables carry the files' numbers, the labels
come from params (or old names), the results folder's layout picks the canonical runs, the targets
read their files, the report stays short and says where every number comes from."""

import dataclasses
import gzip
import json
import os
import sys
import types

import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from collide_report import layout, names, plots, readme, report, results, tables, targets  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "fixture-old-names.json")  # an old file: suite `seed`, no params
REPO_RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(HERE))), "results")
NARROW = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:{}/precision:double/block:256{}"
ALL_TRIANGLES = NARROW.format("gpu-all-triangles", "{}")


@pytest.fixture
def rows():
    return results.load(FIXTURE).rows


def fixture_doc():
    with open(FIXTURE) as f:
        return json.load(f)


def write(path, doc, gz=False):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    opener = gzip.open if gz else open
    with opener(path, "wt") as f:
        json.dump(doc, f)
    return path


def doc_of(names_and_ms, context=None):
    return {
        "context": context or {},
        "benchmarks": [{"name": n, "real_time": ms, "time_unit": "ms"} for n, ms in names_and_ms],
    }


# Reading ------------------------------------------------------------------------------------------


def test_names_are_parsed_old_names_mapped_and_aggregates_dropped(rows):
    assert len(rows) == 5
    assert {r.suite for r in rows} == {"cuda-port"}  # the file says `seed`
    gpu = [r for r in rows if r.device == "gpu"]
    assert len(gpu) == 1 and gpu[0].broad == "gpu-radix" and gpu[0].narrow == "gpu-dfs"
    assert gpu[0].us_per_frame == pytest.approx(40.0)  # 0.04 ms in the file
    assert {r.objects for r in rows} == {1024, 4096} and {r.triangles for r in rows} == {24}
    assert results.load(FIXTURE).suite == "cuda-port"
    old = "seed/scene:brownian-slow/N:1024/T:24/broad:gpu-merge-seed/narrow:none/precision:double/block:256"
    assert results.load_doc(doc_of([(old, 1.0)])).rows[0].label == "gpu-merge-port + none"


def test_a_gzipped_file_reads_as_the_plain_one(tmp_path):
    plain = results.load(FIXTURE)
    packed = results.load(write(str(tmp_path / "x.json.gz"), fixture_doc(), gz=True))
    assert [(r.label, r.objects, r.us_per_frame) for r in packed.rows] == [
        (r.label, r.objects, r.us_per_frame) for r in plain.rows
    ]
    assert packed.context["commit"] == "0123456789abcdef"


def test_a_repeated_case_is_one_row_of_its_repetitions_median():
    name = "scaling/scene:brownian-slow/N:1048576/T:24/broad:gpu-cell-sweep/narrow:none/precision:double/block:256"
    run = name + "/iterations:2/manual_time"
    reps = [
        {
            "name": run,
            "run_name": run,
            "run_type": "iteration",
            "repetitions": 3,
            "repetition_index": i,
            "real_time": t,
            "time_unit": "us",
            "device_ms": d,
        }
        for i, (t, d) in enumerate([(5.0, 0.27), (7.0, 0.30), (6.0, 0.26)])
    ]
    aggregates = [
        {
            "name": run + "_" + a,
            "run_name": run,
            "run_type": "aggregate",
            "aggregate_name": a,
            "repetitions": 3,
            "real_time": t,
            "time_unit": "us",
            "device_ms": d,
        }
        for a, t, d in (("mean", 6.0, 0.2767), ("median", 6.0, 0.27), ("stddev", 1.0, 0.02))
    ]
    other = {"name": "scaling/reference:cub-radix-sort-pairs/N:4096/manual_time", "real_time": 17.0, "time_unit": "us"}
    rows = results.load_doc({"benchmarks": reps + aggregates + [other]}).rows
    assert len(rows) == 2
    assert rows[0].objects == 1048576 and rows[0].us_per_frame == pytest.approx(6.0)
    assert rows[0].counters["device_ms"] == pytest.approx(0.27) and rows[0].counters["repetitions"] == 3
    assert rows[1].reference == "cub-radix-sort-pairs" and rows[1].us_per_frame == pytest.approx(17.0)


# Labels --------------------------------------------------------------------------------------------


def test_unchained_and_float_rows_are_labelled_apart():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-warp/precision:{}/block:256{}"
    doc = doc_of([(name.format(p, tail), 0.2) for p, tail in (("double", ""), ("double", "/chain:off"), ("float", ""))])
    labels = [r.label for r in results.load_doc(doc).rows]
    assert labels == [
        "gpu-cell-sweep + gpu-warp",
        "gpu-cell-sweep + gpu-warp (unchained)",
        "gpu-cell-sweep + gpu-warp (float)",
    ]


def test_an_explicit_register_cap_of_0_and_auto_read_apart():
    # The duplicate-label regression: `registers:0` (no cap, given) and no register key (auto's
    # default) once both read back as 0, and two rows of one table carried the same label.
    doc = doc_of(
        [
            (ALL_TRIANGLES.format("/motion:device"), 0.15),
            (
                ALL_TRIANGLES.replace("/block:256", "/layout:spread/registers:0/block:256").format("/motion:device"),
                0.17,
            ),
            (ALL_TRIANGLES.replace("/block:256", "/layout:spread/block:256").format("/motion:device"), 0.16),
        ]
    )
    loaded = results.load_doc(doc).rows
    assert [r.registers for r in loaded] == ["auto", "0", "auto"]
    assert loaded[1].label != loaded[2].label
    assert loaded[1].label.endswith("(layout spread) (no register cap)")
    assert results.duplicate_labels(loaded) == []
    twins = results.load_doc(doc_of([(ALL_TRIANGLES.format(""), 0.1), (ALL_TRIANGLES.format(""), 0.2)])).rows
    assert results.duplicate_labels(twins) == [("brownian-slow", 4096, 24, "gpu-cell-sweep + gpu-all-triangles")]


def test_params_give_the_labels_from_the_options_that_differ_from_their_defaults():
    context = {
        "strategies": {
            "gpu-cell-sweep": {
                "phase": "broad",
                "device": "gpu",
                "options": [
                    {"name": "sweep-threads", "default": "auto", "choices": ["auto", "1", "5", "32"]},
                    {"name": "sweep-axis", "default": "-1", "choices": ["-1", "0", "1", "2"]},
                ],
            },
            "gpu-dfs": {
                "phase": "narrow",
                "device": "gpu",
                "options": [{"name": "stack-depth", "default": "24", "min": 1, "max": 64}],
            },
        }
    }
    base = {
        "suite": "narrow",
        "scene": "brownian-slow",
        "objects": 4096,
        "triangles": 24,
        "frames": 10,
        "broad": "gpu-cell-sweep",
        "narrow": "gpu-dfs",
        "precision": "double",
        "motion": "replay",
        "bounds": "cube",
        "tri-test": "sat",
        "frame": "object",
        "block-size": "256",
        "graphs": "on",
        "chain": "on",
        "sweep-threads": "auto",
        "sweep-axis": "-1",
        "stack-depth": "24",
    }
    cases = [
        dict(base),
        dict(base, **{"stack-depth": "8"}),
        dict(base, **{"sweep-threads": "5", "motion": "device"}),
        dict(base, **{"stack-depth": "32"}),
    ]
    # The names say nothing the params do not: the labels must come from the params.
    doc = {
        "context": context,
        "benchmarks": [
            {"name": f"case{i}", "real_time": 0.1, "time_unit": "ms", "params": p} for i, p in enumerate(cases)
        ],
    }
    loaded = results.load_doc(doc).rows
    assert [r.label for r in loaded] == [
        "gpu-cell-sweep + gpu-dfs",
        "gpu-cell-sweep + gpu-dfs (stack-depth 8)",
        "gpu-cell-sweep + gpu-dfs (motion on the device) (a thread a sweep column)",
        # 32 is the built-in guess for stack-depth; this file declares 24, so 32 is a change.
        "gpu-cell-sweep + gpu-dfs (stack-depth 32)",
    ]
    assert loaded[0].objects == 4096 and loaded[0].suite == "narrow" and loaded[2].sweep_threads == 5
    assert loaded[1].matches({"objects": 4096, "stack-depth": "8"})
    assert not loaded[1].matches({"objects": 4096})  # a changed option the case leaves out


def _threads_doc(context=None):
    """A threads suite's rows: cell-sweep + obb-tree on one thread and on every one (16), FCL on one."""
    threads = {"name": "threads", "default": "0", "min": 0, "max": 1024}
    context = dict(context or {}, hardware_threads="16", suite="threads", gpu_name="none")
    context["strategies"] = {
        "cell-sweep": {"phase": "broad", "device": "cpu", "options": [threads]},
        "obb-tree": {"phase": "narrow", "device": "cpu", "options": [threads]},
        "fcl": {"phase": "broad", "device": "cpu", "options": []},
    }
    base = {
        "suite": "threads",
        "scene": "brownian-slow",
        "objects": 262144,
        "triangles": 24,
        "frames": 6,
        "broad": "cell-sweep",
        "narrow": "obb-tree",
        "precision": "double",
    }
    rows = [
        (dict(base, threads="1"), 800.0, 1),
        (dict(base, threads="0"), 70.0, 16),
        (dict(base, broad="fcl", narrow="fcl"), 1500.0, 1),
    ]
    return {
        "context": context,
        "benchmarks": [
            {
                "name": f"case{i}",
                "real_time": ms,
                "time_unit": "ms",
                "params": p,
                "threads": 1,  # Google Benchmark's own, in every row
                "cpu_threads": t,
                "broad_ms": ms / 4,
                "narrow_ms": ms * 3 / 4,
            }
            for i, (p, ms, t) in enumerate(rows)
        ],
    }


def test_cpu_rows_say_their_threads_and_the_threads_section_their_speedup(tmp_path):
    loaded = results.load_doc(_threads_doc()).rows
    assert [r.label for r in loaded] == [
        "cell-sweep + obb-tree (1 thread)",
        "cell-sweep + obb-tree (16 threads)",
        "fcl + fcl (1 thread)",
    ]
    assert loaded[1].matches(dict(targets.CPU_PIPELINE_256K, threads="0"))
    assert not loaded[0].matches(dict(targets.CPU_PIPELINE_256K, threads="0"))
    # A file from before the counter: no thread count, and the label as it was.
    (old,) = results.load_doc(doc_of([("peers/scene:brownian-slow/N:1024/T:24/broad:fcl/narrow:fcl", 1.0)])).rows
    assert old.threads is None and old.label == "fcl + fcl"
    write(str(tmp_path / "cpu" / "threads.json"), _threads_doc({"date": "2026-12-24T00:00:00+00:00"}))
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).threads())
    assert "## The CPU pipeline on every core" in text and "16 on this machine" in text
    assert "FCL and Bullet are single-threaded" in text
    assert "| 256K | cell-sweep + obb-tree | 16 | 70.000 | 17.500 | 52.500 | 11.43x |" in text
    assert "| 256K | fcl + fcl | 1 | 1500.000 |" in text


def test_the_headline_holds_our_cpu_pipeline_on_every_core_to_the_fastest_cpu_peer(tmp_path):
    write(str(tmp_path / "nvidia-h200" / "threads-256k.json"), _threads_doc({"date": "2026-12-24T00:00:00+00:00"}))
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).cpu_headline())
    assert "every core of the 16-thread machine" in text
    assert "256K objects 21x (cell-sweep + obb-tree (16 threads), 70.0 ms, against fcl + fcl" in text
    assert "1500.0 ms" in text


def test_a_family_is_held_to_its_uniform_like_scene_and_to_the_uniform_one(tmp_path):
    pair = "N:{}/T:24/broad:cell-sweep/narrow:obb-tree/precision:double"
    doc = doc_of(
        [
            ("scenes/scene:brownian-slow/" + pair.format(65536), 40.0),
            ("scenes/scene:clusters/" + pair.format(65536), 200.0),
            ("scenes/scene:uniform-like-clusters/" + pair.format(65536), 160.0),
            ("scenes/scene:ground/" + pair.format(65537), 90.0),
            ("scenes/scene:uniform-like-ground/" + pair.format(65536), 100.0),
            ("scenes/scene:clusters-fast/" + pair.format(65536), 220.0),
        ],
        {"date": "2026-12-24T00:00:00+00:00", "suite": "scenes"},
    )
    write(str(tmp_path / "cpu" / "scenes.json"), doc)
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).scenes())
    lines = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert lines["| clusters"].endswith("| 5.00x | 1.25x |")
    # A terrain is one object more than its yardstick; a fast family has none of its own.
    assert lines["| ground"].endswith("| 2.25x | 0.90x |")
    assert lines["| clusters-fast"].endswith("|  |  |")
    assert lines["| uniform-like-clusters"].endswith("|  |  |")


def test_the_upload_ahead_reads_as_the_default_its_file_had():
    def doc(rows, **context):
        benchmarks = [
            {
                "name": f"narrow/case{i}/manual_time",
                "run_type": "iteration",
                "real_time": 1.0,
                "time_unit": "us",
                "params": {"suite": "narrow", "broad": "gpu-cell-sweep", "narrow": "gpu-all-triangles", **extra},
            }
            for i, extra in enumerate(rows)
        ]
        return results.load_doc({"context": context, "benchmarks": benchmarks})

    # Files that say their default: a row that names it reads as the default, the other apart.
    new = doc([{"upload-ahead": "on"}, {"upload-ahead": "off"}], upload_ahead_default="on")
    assert [r.changed() for r in new.rows] == [{}, {"upload-ahead": "off"}]
    # Files from before the switch were staged: a row without the param ran without it.
    old = doc([{}, {"upload-ahead": "on"}])
    assert [r.option("upload-ahead") for r in old.rows] == ["off", "on"]
    assert old.rows[1].changed() == {"upload-ahead": "on"}
    # A file from the time it was briefly on by default names its staged rows off.
    brief = doc([{}, {"upload-ahead": "off"}])
    assert [r.option("upload-ahead") for r in brief.rows] == ["on", "off"]


def test_a_thread_a_sweep_column_is_labelled_and_kept_out_of_the_motion_table():
    doc = doc_of(
        [
            (ALL_TRIANGLES.format(tail), ms)
            for tail, ms in (("", 0.2), ("/motion:device", 0.17), ("/motion:device/sweep-threads:5", 0.15))
        ]
    )
    loaded = results.load_doc(doc).rows
    assert [r.sweep_threads for r in loaded] == [0, 0, 5]
    assert loaded[2].label.endswith("(motion on the device) (a thread a sweep column)")
    motion = tables.motion_markdown(loaded)
    assert "0.170" in motion and "0.150" not in motion


def test_one_block_is_labelled_and_kept_out_of_the_motion_table():
    doc = doc_of(
        [
            (ALL_TRIANGLES.format(tail), ms)
            for tail, ms in (("", 0.2), ("/motion:device", 0.12), ("/motion:device/one-block:on", 0.15))
        ]
    )
    loaded = results.load_doc(doc).rows
    assert [r.one_block for r in loaded] == [False, False, True]
    assert loaded[2].label.endswith("(motion on the device) (one block)")
    motion = tables.motion_markdown(loaded)
    assert "0.120" in motion and "0.150" not in motion


def test_a_register_cap_is_parsed_labelled_and_shown_in_the_layout_table():
    name = (
        "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double"
        "/layout:warp{}/block:256/motion:device"
    )
    loaded = results.load_doc(
        doc_of([(name.format(t), ms) for t, ms in (("", 0.15), ("/registers:128", 0.12), ("/registers:0", 0.14))])
    ).rows
    assert [r.registers for r in loaded] == ["auto", "128", "0"]
    assert loaded[1].label.endswith("(layout warp) (at most 128 registers)")
    layouts = tables.layout_markdown(loaded)
    assert "| warp, at most 128 registers | 0.120 |" in layouts and "| warp | 0.150 |" in layouts
    assert "| warp, no register cap | 0.140 |" in layouts


def test_resident_rows_are_labelled_and_their_span_leaves_the_step_out():
    counters = {"motion_device_ms": 0.014, "device_ms": 0.035, "narrow_device_ms": 0.030}
    doc = {
        "benchmarks": [
            dict(name=ALL_TRIANGLES.format(tail), real_time=ms, time_unit="ms", frame_device_ms=span, **counters)
            for tail, ms, span in (("/motion:device", 0.102, 0.093), ("/motion:resident", 0.090, 0.070))
        ]
    }
    loaded = results.load_doc(doc).rows
    assert [r.motion for r in loaded] == ["device", "resident"]
    assert loaded[1].label == "gpu-cell-sweep + gpu-all-triangles (poses resident on the device, the step untimed)"
    lines = [line for line in tables.device_span_markdown(loaded).splitlines() if line.startswith("| 4096")]
    assert lines[0].endswith("| untimed | 0.035 | 0.030 | 0.070 | 0.005 | 0.020 |")
    assert lines[1].endswith("| 0.014 | 0.035 | 0.030 | 0.093 | 0.014 | 0.009 |")
    assert tables.motion_markdown(loaded) == ""  # a resident row is no device-motion row beside a replayed twin


# Tables --------------------------------------------------------------------------------------------


def test_the_cuda_port_table_has_the_files_numbers(rows):
    text = tables.cuda_port_table_markdown(rows)
    line_1024 = next(line for line in text.splitlines() if "| 1024 |" in line)
    # Baseline 2 ms; best CPU sort-sweep 1.6 ms = 1.25x; best GPU 0.04 ms = 50x.
    assert "| 2.000 |" in line_1024
    assert "sort-sweep + obb-tree | 1.600 | 1.25x" in line_1024
    assert "gpu-radix + gpu-dfs | 0.040 | 50.00x" in line_1024
    line_4096 = next(line for line in text.splitlines() if "| 4096 |" in line)
    assert "linked-list + obb-tree | 8.000 | 1.00x" in line_4096  # the baseline is the best CPU pair here
    assert line_4096.rstrip().endswith("| — | — | — |")  # no GPU row at this size


def test_chaining_table_pairs_each_chained_row_with_its_unchained_twin():
    specs = [
        (NARROW.format("gpu-warp", ""), 0.20, 1, 1),
        (NARROW.format("gpu-warp", "/chain:off"), 0.25, 0, 2),
        (NARROW.format("gpu-dfs", ""), 0.40, 1, 1),
    ]  # no unchained twin: no row
    doc = {
        "benchmarks": [
            {
                "name": n,
                "real_time": t,
                "time_unit": "ms",
                "phases_chained": c,
                "host_waits": w - 1,
                "narrow_host_waits": 1,
            }
            for n, t, c, w in specs
        ]
    }
    table = tables.chaining_markdown(results.load_doc(doc).rows)
    lines = [line for line in table.splitlines() if line.startswith("| 4096")]
    assert lines == ["| 4096 | 24 | gpu-cell-sweep + gpu-warp | 0.250 | 0.200 | 0.050 | 2.0 | 1.0 |"]


def test_motion_table_pairs_device_motion_rows_with_their_replayed_twins():
    specs = [
        (NARROW.format("gpu-warp", ""), 0.20, {"stage_ms": 0.02, "transfer_ms": 0.04}),
        (NARROW.format("gpu-warp", "/motion:device"), 0.15, {"motion_device_ms": 0.01}),
        (NARROW.format("gpu-dfs", "/motion:device"), 0.30, {}),
    ]  # no replayed twin: no row
    doc = {"benchmarks": [dict(name=n, real_time=t, time_unit="ms", phases_chained=1, **c) for n, t, c in specs]}
    loaded = results.load_doc(doc).rows
    assert loaded[1].label == "gpu-cell-sweep + gpu-warp (motion on the device)"
    lines = [line for line in tables.motion_markdown(loaded).splitlines() if line.startswith("| 4096")]
    assert lines == [
        "| 4096 | 24 | gpu-cell-sweep + gpu-warp (motion on the device) | 0.200 | 0.060 | 0.150 | 0.010 | 0.050 |"
    ]
    assert tables.chaining_markdown(loaded) == ""  # a device-motion row is no chained twin of an unchained one


def test_narrow_table_shows_throughput_share_and_imbalance():
    counters = {
        "narrow_ms": 0.5,
        "narrow_device_ms": 0.2,
        "box_tests_per_s": 2e9,
        "triangle_tests_per_s": 4e8,
        "colliding_share": 0.375,
        "load_imbalance": 3.25,
        "pairs_on_device": 1,
    }
    gpu = results.Row("narrow", "brownian-slow", 4096, 24, "gpu-cell-sweep", "gpu-warp", "double", 700.0, counters)
    broad_only = results.Row("narrow", "brownian-slow", 4096, 24, "gpu-radix", "none", "double", 100.0, {})
    text = tables.narrow_markdown([gpu, broad_only])
    line = next(line for line in text.splitlines() if "gpu-warp" in line)
    assert "| 0.700 | 0.500 | 0.200 | 2e+09 | 4e+08 | 0.38 | 3.2 | yes |" in line
    assert "gpu-radix" not in text  # a broad phase alone has no narrow phase to show
    assert tables.narrow_markdown([broad_only]) == ""


def test_host_side_table_leaves_the_rest_after_staging_and_waits():
    counters = {
        "stage_ms": 0.04,
        "host_waits": 1,
        "wait_ms": 0.1,
        "narrow_stage_ms": 0,
        "narrow_host_waits": 2,
        "narrow_wait_ms": 0.06,
    }
    gpu = results.Row("narrow", "brownian-slow", 4096, 24, "gpu-cell-sweep", "gpu-warp", "double", 300.0, counters)
    cpu = results.Row("narrow", "brownian-slow", 4096, 24, "linked-list", "obb-tree", "double", 9000.0, {})
    text = tables.host_side_markdown([gpu, cpu])
    line = next(line for line in text.splitlines() if "gpu-warp" in line)
    # The row's frame less its staging and both phases' waits leaves the host's own work (the last column).
    assert "| 0.300 | 0.040 | 1.0 | 0.100 | 0.000 | 2.0 | 0.060 | 0.100 |" in line
    assert "obb-tree" not in text
    assert tables.host_side_markdown([cpu]) == ""


# Warp and Newton (Python peers) on the card are GPU peers: never "our best GPU pipeline" nor the CPU peers'
# best; on Warp's CPU device it is a CPU peer's row, not ours.
def test_the_gpu_peer_is_compared_apart_from_ours_and_the_cpu_peers():
    def row(broad, narrow, us, **params):
        options = {k: str(v) for k, v in params.items() if k not in names.PARAM_FIELDS}
        return results.Row(
            "peers", "brownian-slow", 4096, 24, broad, narrow, "float", us, {}, options=options, params=params
        )

    ours = row("gpu-cell-sweep", "gpu-all-triangles", 100.0)
    fcl = row("fcl", "fcl", 9000.0)
    baseline = row("linked-list", "obb-tree", 8000.0)
    warp = row("warp", "warp", 50.0, peer="warp", peer_device="cuda:0")
    warp_cpu = row("warp", "warp", 20.0, peer="warp", peer_device="cpu")
    newton = row("newton-sap", "newton-sap", 400.0, peer="newton-sap", peer_device="cuda:0")
    resident = row("gpu-cell-sweep", "gpu-all-triangles", 25.0, motion="resident")
    assert tables.is_ours_resident(resident) and not tables.is_ours_on_gpu(resident)
    assert tables.is_gpu_peer(newton) and not tables.is_ours_on_gpu(newton)
    assert warp.device == "gpu" and warp_cpu.device == "cpu"
    assert tables.is_gpu_peer(warp) and not tables.is_gpu_peer(warp_cpu)
    assert not tables.is_ours_on_gpu(warp) and tables.is_ours_on_gpu(ours)
    line = tables.peers_headline_markdown([ours, fcl, baseline, warp, warp_cpu, newton, resident]).splitlines()[-1]
    cells = [c.strip() for c in line.strip("|").split("|")]
    # our best CPU, the best CPU peer, our best GPU and its speedup, the GPU peer and ours over it
    assert cells[3].startswith("linked-list + obb-tree")
    assert cells[5].startswith("fcl + fcl") and cells[9] == "90.0x"
    assert cells[7].startswith("gpu-cell-sweep + gpu-all-triangles")
    # the GPU peer against ours from resident poses, as both are timed
    assert cells[10].startswith("warp + warp") and cells[12].startswith("gpu-cell-sweep") and cells[14] == "2.0x"
    assert [s for _, s in report.Report.peer_speedups([ours, fcl, warp, resident])] == [90.0]
    # without resident rows, ours as replayed
    line = tables.peers_headline_markdown([ours, fcl, warp]).splitlines()[-1]
    assert [c.strip() for c in line.strip("|").split("|")][14] == "0.5x"


def test_accuracy_tables_count_errors_against_the_oracle():
    def row(scene, narrow, precision, fn, fp, oracle):
        counters = {"false_negatives": fn, "false_positives": fp, "oracle_pairs": oracle}
        return results.Row("accuracy", scene, 2, 24, "brute-force", narrow, precision, 4.0, counters)

    rows = [
        row("gap-2^-30", "obb-tree", "float", 0, 1, 0),
        row("gap-2^-30", "obb-tree", "double", 0, 0, 0),
        row("touching-face", "obb-tree", "float", 0, 0, 1),
        row("touching-face", "obb-tree", "double", 0, 0, 1),
    ]
    summary = tables.accuracy_summary_markdown(rows)
    assert "| obb-tree | float | 2 | 0 | 1 | 4.00 |" in summary
    assert "| obb-tree | double | 2 | 0 | 0 | 4.00 |" in summary
    errors = tables.accuracy_errors_markdown(rows)
    assert "| gap-2^-30 | apart | ok | extra |" in errors  # columns: double, then float
    assert "touching-face" not in errors


def test_a_pivot_puts_each_value_in_its_row_and_column():
    loaded = results.load_doc(
        doc_of(
            [
                (NARROW.format("gpu-warp", ""), 0.2),
                (NARROW.format("gpu-dfs", ""), 0.5),
                (NARROW.format("gpu-warp", "").replace("N:4096", "N:1024"), 0.1),
            ]
        )
    ).rows
    text = tables.pivot_markdown(
        loaded,
        lambda r: r.objects,
        lambda r: r.narrow,
        lambda r: f"{r.ms_per_frame:.2f}",
        "N",
        columns=["gpu-warp", "gpu-dfs"],
        row_label=plots.size_label,
    )
    assert text.splitlines()[0] == "| N | gpu-warp | gpu-dfs |"
    assert "| 1K | 0.10 | — |" in text and "| 4K | 0.20 | 0.50 |" in text


# The results folder ---------------------------------------------------------------------------------


# The headline's GPU peer: our default pipeline from resident poses against the fastest GPU peer
# whose pairs were the oracle's, in the same run (a faster peer that missed pairs does not count).
def test_the_headline_holds_ours_to_the_fastest_exact_gpu_peer(tmp_path):
    ctx = {"suite": "peers", "gpu_name": "NVIDIA H200", "commit": "abcdef0123", "date": "2026-12-24"}
    common = {"suite": "peers", "scene": "brownian-slow", "triangles": 24, "precision": "float"}

    def case(name, us, errors, **params):
        return {
            "name": f"peers/{name}/manual_time",
            "run_type": "iteration",
            "real_time": us,
            "time_unit": "us",
            "false_negatives": errors,
            "false_positives": 0,
            "params": dict(common, **params),
        }

    benchmarks = []
    for n, ours_us in ((4096, 80.0), (65536, 300.0)):
        benchmarks += [
            case(
                f"ours{n}", ours_us, 0, objects=n, broad="gpu-cell-sweep", narrow="gpu-all-triangles", motion="resident"
            ),
            case(f"warp{n}", 4 * ours_us, 0, objects=n, broad="warp", narrow="warp", peer="warp", peer_device="cuda:0"),
            case(
                f"newton{n}",
                ours_us / 2,
                7,
                objects=n,
                broad="newton-sap",
                narrow="newton-sap",
                peer="newton-sap",
                peer_device="cuda:0",
                motion="resident",
            ),
        ]
    write(str(tmp_path / "nvidia-h200" / "peers.json"), {"context": ctx, "benchmarks": benchmarks})
    r = report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report"))
    speedups = r.gpu_peer_speedups()
    assert [(key[1], round(s, 3), peer.broad) for key, s, peer, _ in speedups] == [
        (4096, 4.0, "warp"),
        (65536, 4.0, "warp"),
    ]
    sentence = report.Report.gpu_peer_sentence(speedups)
    assert "(NVIDIA Warp)" in sentence and "by 4.0x at 4K and 4.0x at 64K objects" in sentence, sentence
    assert "NVIDIA H200" in sentence and "(commits abcdef0)" in sentence


def test_every_gpu_run_of_the_newest_commit_has_its_table_with_device_times(tmp_path):
    pair = "N:65536/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double/block:256"

    def doc(ms, commit, date, tag, counters=None):
        d = doc_of(
            [("scenes/scene:brownian-slow/" + pair, ms)],
            {"date": date, "suite": "scenes", "gpu_name": "NVIDIA H200", "commit": commit, "tag": tag},
        )
        d["benchmarks"][0].update(counters or {})
        return d

    gpu = tmp_path / "nvidia-h200"
    # The device time where there is one; the host's where there is not.
    write(
        str(gpu / "scenes-64k.json"),
        doc(0.5, "bbbbbbb", "2026-12-24T02:00:00+00:00", "64k", {"broad_ms": 0.01, "device_ms": 0.2, "narrow_ms": 0.3}),
    )
    write(str(gpu / "scenes-1m.json"), doc(2.0, "bbbbbbb", "2026-12-24T03:00:00+00:00", "1m"))
    write(str(gpu / "scenes-old.json"), doc(9.0, "aaaaaaa", "2026-12-23T00:00:00+00:00", "old"))
    write(
        str(tmp_path / "cpu" / "scenes.json"),
        doc_of(
            [("scenes/scene:brownian-slow/N:65536/T:24/broad:cell-sweep/narrow:obb-tree/precision:double", 40.0)],
            {"date": "2026-12-24T00:00:00+00:00", "suite": "scenes"},
        ),
    )
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).scenes())
    headings = [line for line in text.splitlines() if line.startswith("### ")]
    assert headings[:2] == [
        "### NVIDIA H200: `results/nvidia-h200/scenes-1m.json`",
        "### NVIDIA H200: `results/nvidia-h200/scenes-64k.json`",
    ]
    assert len(headings) == 3 and headings[2].endswith("`results/cpu/scenes.json`")
    assert "scenes-old" not in text  # an older commit's run
    rows = [line for line in text.splitlines() if line.startswith("| brownian-slow | 64K | gpu-cell-sweep")]
    assert len(rows) == 2 and "| 0.500 | 0.200 | 0.300 |" in rows[1]


def test_auto_is_held_to_the_fastest_pair_of_its_scene(tmp_path):
    def row(broad, narrow, ms, picked, n=65536):
        return {
            "name": f"scenes/scene:brownian-slow/N:{n}/T:24/broad:{broad}/narrow:{narrow}/precision:double",
            "real_time": ms,
            "time_unit": "ms",
            "auto_pick": picked,
        }

    doc = {
        "context": {"date": "2026-12-24T00:00:00+00:00", "suite": "scenes"},
        "benchmarks": [
            row("cell-sweep", "obb-tree", 40.0, 1),
            row("sort-sweep", "obb-tree", 32.0, 0),
            row("cell-sweep", "obb-tree", 8.0, 1, n=4096),
            row("sort-sweep", "obb-tree", 8.4, 0, n=4096),
        ],
    }
    write(str(tmp_path / "cpu" / "scenes.json"), doc)
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).auto())
    assert "On 2 scenes" in text and "within 10% of the fastest pair measured on the scene in the same run on 1" in text
    rows = [line for line in text.splitlines() if line.startswith("| [")]
    assert len(rows) == 2 and rows[0].endswith("| 1.25x |") and rows[1].endswith("| 1.00x |")
    # Files from before the counter: nothing marked, and the section says so.
    for b in doc["benchmarks"]:
        del b["auto_pick"]
    write(str(tmp_path / "cpu" / "scenes.json"), doc)
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).auto())
    assert "No run marks auto's pick yet" in text


def _file(path, suite, date, gpu="NVIDIA H100 80GB HBM3", **context):
    doc = fixture_doc()
    doc["context"].update(suite=suite, date=date, gpu_name=gpu, **context)
    return results.load_doc(doc, path)


def test_the_build_type_is_the_projects_not_google_benchmarks():
    # Debian's libbenchmark says "debug" of itself in a Release build of the project.
    new = _file("a", "seed", "2026-12-01", library_build_type="debug", collide_build_type="Release")
    assert new.build_type == "Release" and "; Release build;" in new.provenance()
    old = _file("b", "seed", "2026-12-01", library_build_type="debug", build_type="RelWithDebInfo")
    assert old.build_type == "RelWithDebInfo"
    neither = _file("c", "seed", "2026-12-01", library_build_type="debug")
    neither.context.pop("build_type", None)
    assert neither.build_type == "?"


def test_the_canonical_run_is_the_newest_whole_one_of_each_suite_and_device():
    files = [
        _file("a", "seed", "2026-12-01"),
        _file("b", "seed", "2026-12-03"),
        _file("c", "seed", "2026-12-05", filter="N:4096"),  # newer, but filtered
        _file("d", "seed", "2026-12-06", incomplete="stopped after 1 of 9"),  # newer, but cut short
        _file("e", "seed", "2026-12-02", gpu="NVIDIA H200"),
        _file("f", "seed", "2026-12-09", gpu="none"),
        _file("g", "narrow", "2026-12-04", filter="N:4096"),
    ]  # only a filtered narrow run: no canonical one
    picked = layout.pick_canonical(files)
    assert {k: r.path for k, r in picked.items()} == {
        ("cuda-port", "nvidia-h100-80gb-hbm3"): "b",
        ("cuda-port", "nvidia-h200"): "e",
        ("cuda-port", "cpu"): "f",
    }


def test_the_store_tells_canonical_files_from_archived_and_tagged_ones(tmp_path):
    doc = fixture_doc()
    write(str(tmp_path / "nvidia-h100-80gb-hbm3" / "cuda-port.json"), doc)
    write(str(tmp_path / "nvidia-h100-80gb-hbm3" / "cuda-port-layouts.json"), doc)  # a --tag run: archive
    write(str(tmp_path / "nvidia-h100-80gb-hbm3" / "cuda-port.json.incomplete"), doc)  # a run cut short: archive
    write(str(tmp_path / "archive" / "seed-cpu-2026-12-01.json.gz"), doc, gz=True)
    write(str(tmp_path / "archive" / "census" / "census-x.json.gz"), {"objects": 64, "candidates": 12}, gz=True)
    store = layout.Store(str(tmp_path))
    assert list(store.canonical) == [("cuda-port", "nvidia-h100-80gb-hbm3")]
    assert store.rel(store.suite("cuda-port", "nvidia-h100-80gb-hbm3")) == os.path.join(
        "nvidia-h100-80gb-hbm3", "cuda-port.json"
    )
    archived = sorted(store.rel(r) for r in store.archived())
    assert archived == sorted(
        [
            os.path.join("archive", "census", "census-x.json.gz"),
            os.path.join("archive", "seed-cpu-2026-12-01.json.gz"),
            os.path.join("nvidia-h100-80gb-hbm3", "cuda-port-layouts.json"),
            os.path.join("nvidia-h100-80gb-hbm3", "cuda-port.json.incomplete"),
        ]
    )
    census = store.get("archive/census/census-x.json.gz")
    assert not census.is_benchmark and census.doc["candidates"] == 12
    assert store.page_name(store.get("archive/seed-cpu-2026-12-01.json.gz")) == "seed-cpu-2026-12-01"
    assert store.page_name(store.suite("cuda-port", "nvidia-h100-80gb-hbm3")) == "nvidia-h100-80gb-hbm3-cuda-port"
    names = [store.page_name(r) for r in store.files.values()]
    assert len(set(names)) == len(names)  # one page each: the run cut short does not take the canonical's
    cut_short = store.get("nvidia-h100-80gb-hbm3/cuda-port.json.incomplete")
    assert store.page_name(cut_short) == "nvidia-h100-80gb-hbm3-cuda-port-incomplete"


def test_an_archived_file_keeps_its_folder_and_name_plus_gz():
    assert layout.archive_path("results", "results/base/x-1.json", "results") == os.path.join(
        "results", "archive", "base", "x-1.json.gz"
    )
    assert layout.canonical_path("results", "cuda-port", "cpu") == os.path.join("results", "cpu", "cuda-port.json")


# Targets --------------------------------------------------------------------------------------------


def _targets_store(tmp_path, frame_ms, broad_ms, sort_us):
    frame = ALL_TRIANGLES.format("/motion:device")
    broad = "scaling/scene:brownian-slow/N:1048576/T:24/broad:gpu-cell-sweep/narrow:none/precision:double/block:256"
    sort = "scaling/reference:cub-radix-sort-pairs/N:1048576"
    ctx = {"suite": "narrow", "gpu_name": "NVIDIA H100 80GB HBM3", "commit": "abcdef0123", "date": "2026-12-22"}
    doc = doc_of(
        [
            (frame, frame_ms),
            (frame.replace("/block:256", "/layout:warp/block:256"), frame_ms / 2),
            (frame.replace("motion:device", "motion:resident"), frame_ms / 3),
        ],
        ctx,
    )
    write(str(tmp_path / "nvidia-h100-80gb-hbm3" / "narrow.json"), doc)
    doc = {
        "context": dict(ctx, suite="scaling", filter="N:1048576"),
        "benchmarks": [
            {"name": broad, "real_time": 5.0, "time_unit": "ms", "device_ms": broad_ms},
            {"name": sort, "real_time": sort_us, "time_unit": "us"},
        ],
    }
    write(str(tmp_path / "archive" / "scaling-x-nvidia-h100-80gb-hbm3-2026-12-22.json.gz"), doc, gz=True)
    return layout.Store(str(tmp_path))


def _test_targets():
    frame = targets.Target(
        "f",
        "4096 frame",
        dict(targets.FRAME, objects=4096),
        "real_time",
        threshold_us=100.0,
        sources=("nvidia-h100-80gb-hbm3/narrow.json",),
    )
    broad = targets.Target(
        "b",
        "1M broad",
        targets.BROAD_1M,
        "device_ms",
        reference=targets.CUB_SORT_1M,
        times=3.0,
        sources=("archive/scaling-x-nvidia-h100-80gb-hbm3-2026-12-22.json.gz",),
    )
    return (frame, broad)


def test_targets_read_their_case_and_say_met_with_the_margin(tmp_path):
    store = _targets_store(tmp_path, frame_ms=0.085, broad_ms=0.2698, sort_us=90.6)
    frame, broad = targets.standings(store, _test_targets())
    # The default layout's row, not the warp layout's nor the resident one's.
    assert frame.measured_us == pytest.approx(85.0) and frame.met and frame.margin_us == pytest.approx(15.0)
    assert broad.measured_us == pytest.approx(269.8) and broad.threshold_us == pytest.approx(271.8)
    assert broad.met and broad.margin_us == pytest.approx(2.0)
    text = tables.targets_markdown([frame, broad])
    assert "| 4096 frame | 85.0 us | 100.0 us | met | 15.0 us (15.0%) | NVIDIA H100 80GB HBM3 | abcdef0 |" in text
    assert "3 x 90.60 us = 271.8 us | met | 2.0 us (0.7%)" in text


def test_targets_not_met_show_a_negative_margin_and_missing_ones_say_why(tmp_path):
    store = _targets_store(tmp_path, frame_ms=0.120, broad_ms=0.280, sort_us=90.0)
    frame, broad = targets.standings(store, _test_targets())
    assert not frame.met and frame.margin_us == pytest.approx(-20.0)
    assert not broad.met and broad.margin_us == pytest.approx(-10.0)
    text = tables.targets_markdown([frame, broad], numbers_only=True)
    assert "| not met | -20.0 us (-20.0%) |" in text and "| not met | -10.0 us (-3.7%) |" in text
    assert "results/" not in text  # numbers only: no source column
    gone = targets.Target(
        "g",
        "gone",
        dict(targets.FRAME, objects=8192),
        "real_time",
        threshold_us=1.0,
        sources=("nvidia-h100-80gb-hbm3/narrow.json",),
    )
    (missing,) = targets.standings(store, (gone,))
    assert missing.measured_us is None and not missing.met and missing.problem == "0 rows match the case"


def test_the_projects_targets_name_files_that_exist_and_cases_they_hold():
    store = layout.Store(REPO_RESULTS)
    found = targets.standings(store)
    assert {s.target.key for s in found} == {t.key for t in targets.TARGETS}
    for s in found:
        if s.target.pending and s.result is None:
            continue  # set before its suite ran; once a file exists, it must hold the case
        assert s.measured_us is not None, (s.target.key, s.source, s.problem)


# The README's blocks ---------------------------------------------------------------------------------


def test_the_readme_blocks_are_rewritten_between_their_markers_only(tmp_path):
    before = (
        "# Title\n\nIntro <!-- not a marker -->\n\n<!-- generated:headline -->\nold headline\n"
        "<!-- /generated:headline -->\n\nMiddle text.\n<!-- generated:targets -->\n| old |\n"
        "<!-- /generated:targets -->\nTail without newline"
    )
    path = tmp_path / "README.md"
    path.write_text(before)
    assert readme.rewrite(str(path), {"headline": "new headline", "targets": "| new |\n|---|\n"})
    after = path.read_text()
    assert after == before.replace("old headline", "new headline").replace("| old |", "| new |\n|---|")
    assert not readme.rewrite(str(path), {"headline": "new headline", "targets": "| new |\n|---|\n"})  # unchanged


def test_a_readme_without_markers_is_left_alone(tmp_path):
    path = tmp_path / "README.md"
    text = "# Title\n\n<!-- generated:headline -->\nno closing marker\n"
    path.write_text(text)
    assert not readme.rewrite(str(path), {"headline": "x", "targets": "y"})
    assert path.read_text() == text
    assert not readme.rewrite(str(tmp_path / "absent.md"), {"headline": "x"})
    assert not (tmp_path / "absent.md").exists()


# The report ------------------------------------------------------------------------------------------


def test_figures_are_png_with_their_styles_apart(tmp_path):
    series = {f"s{i}": [(1024, i + 1.0), (4096, i + 2.0)] for i in range(5)}
    path = plots.lines(str(tmp_path / "f.png"), [{"title": "t", "ylabel": "ms", "series": series}], "card, commit x")
    assert path.endswith(".png") and os.path.getsize(path) > 1000
    styles = [tuple(plots.style(i).values()) for i in range(5)]
    assert len({s[0] for s in styles}) == 5 and len({s[1] for s in styles}) == 5
    assert all(styles[i][2] != styles[i + 1][2] for i in range(4))  # neighbours' line styles differ
    assert plots.lines(str(tmp_path / "g.png"), [{"series": {}}], "") is None
    assert plots.dots(str(tmp_path / "d.png"), [("double: 0 missed", {"a": 1.0, "b": 2.0})], "us", "t").endswith(".png")
    assert plots.bars(str(tmp_path / "b.png"), [{"title": "4K", "bars": [("x", 1.0, "g")]}], "t").endswith(".png")


def test_a_report_of_old_files_names_device_commit_and_the_skipped_and_never_says_seed(tmp_path):
    results_dir = tmp_path / "results"
    write(str(results_dir / "nvidia-h100-80gb-hbm3" / "cuda-port.json"), fixture_doc())
    path = report.build_report(str(results_dir), str(tmp_path / "report"), readme_path=None)
    text = open(path).read()
    assert "| 1024 | 24 | 2.000 |" in text
    page = open(tmp_path / "report" / "files" / "nvidia-h100-80gb-hbm3-cuda-port.md").read()
    assert "NVIDIA H100 80GB HBM3 (132 SMs, driver 580.00, CUDA 13.0)" in page
    assert "commit 0123456789abcdef" in page
    assert "too slow for the fixture" in page and "cuda-port/scene:brownian-slow/N:4096" in page
    for name in os.listdir(tmp_path / "report" / "files"):
        assert "seed" not in open(tmp_path / "report" / "files" / name).read().lower()
    assert "seed" not in text.lower()


def test_the_report_of_the_projects_results_is_short_opens_with_the_targets_and_links_what_exists(tmp_path):
    out = tmp_path / "report"
    path = report.build_report(REPO_RESULTS, str(out), readme_path=None)
    lines = open(path).read().splitlines()
    assert len(lines) <= report.MAX_LINES
    headings = [line for line in lines if line.startswith("## ")]
    assert headings[:2] == ["## Where the targets stand", "## Headline: our best GPU pipeline against the best peer"]
    assert "seed" not in "\n".join(lines).lower()
    for line in lines:
        if line.startswith("!["):
            target = line[line.index("(") + 1 : -1]
            assert target.endswith(".png") and os.path.exists(out / target), target
    assert not [f for f in os.listdir(out / "figures") if not f.endswith(".png")]
    assert len(os.listdir(out / "files")) == len(layout.Store(REPO_RESULTS).files) + 1  # and the index


def test_no_cut_short_run_is_named_as_a_result():
    # A glob for *.json or *.json.gz must not take a run cut short for a whole one.
    store = layout.Store(REPO_RESULTS)
    for rel, result in store.files.items():
        if result.incomplete:
            assert rel.endswith((".json.incomplete", ".json.incomplete.gz")), rel


def test_the_readme_keeps_each_targets_newest_measurement_and_counts_the_rest(tmp_path):
    store = _targets_store(tmp_path, frame_ms=0.085, broad_ms=0.2698, sort_us=90.6)
    frame, broad = targets.standings(store, _test_targets())
    older = dataclasses.replace(
        frame, measured_us=120.0, result=types.SimpleNamespace(date="2026-12-01", card="Older card", commit="0ld")
    )
    missing = dataclasses.replace(broad, target=dataclasses.replace(broad.target, key="m"), measured_us=None)
    text = tables.readme_targets_markdown([older, frame, broad, missing])
    assert "| 4096 frame | 85.0 us |" in text and "Older card" not in text
    assert text.count("| 1M broad |") == 1
    assert text.rstrip().endswith("Not measured yet: 1 target (the report says why).")


# The headline names each pipeline's errors against the oracle where the run counted them.
def test_the_headline_names_each_pipelines_errors():
    def row(broad, narrow, us, fn=None, fp=0, **params):
        counters = {} if fn is None else {"false_negatives": fn, "false_positives": fp}
        options = {k: str(v) for k, v in params.items() if k not in names.PARAM_FIELDS}
        return results.Row(
            "peers", "brownian-slow", 4096, 24, broad, narrow, "float", us, counters, options=options, params=params
        )

    ours = row("gpu-cell-sweep", "gpu-all-triangles", 25.0, fn=0, motion="resident")
    newton = row("newton-sap", "newton-sap", 400.0, fn=3, fp=1, peer="newton-sap", peer_device="cuda:0")
    fcl = row("fcl", "fcl", 9000.0)
    line = tables.peers_headline_markdown([ours, newton, fcl]).splitlines()[-1]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[10].endswith("[missed 3, extra 1]") and cells[12].endswith("[no error]")
    assert cells[5].startswith("fcl") and "[" not in cells[5]  # not counted: nothing said


# The scene families in the headline: our best CPU pipeline against the best CPU peer of the same
# file, with the errors each was counted; a family without a peer stays out.
def test_the_headline_holds_our_pipelines_to_the_peers_on_the_scene_families(tmp_path):
    name = "scenes/scene:{}/N:65536/T:24/broad:{}/narrow:{}/precision:double"
    doc = {
        "context": {"date": "2026-12-24T00:00:00+00:00", "suite": "scenes"},
        "benchmarks": [
            {
                "name": name.format("pile", "cell-sweep", "obb-tree"),
                "real_time": 20.0,
                "time_unit": "ms",
                "false_negatives": 0,
                "false_positives": 0,
            },
            {
                "name": name.format("pile", "fcl", "fcl-obb"),
                "real_time": 300.0,
                "time_unit": "ms",
                "false_negatives": 2,
                "false_positives": 0,
            },
            {"name": name.format("pile", "bullet", "bullet"), "real_time": 500.0, "time_unit": "ms"},
            {"name": name.format("clusters", "cell-sweep", "obb-tree"), "real_time": 10.0, "time_unit": "ms"},
        ],
    }
    write(str(tmp_path / "cpu" / "scenes-cpu-peers.json"), doc)
    text = "\n".join(report.Report(layout.Store(str(tmp_path)), str(tmp_path / "report")).scenes_headline())
    assert (
        "- pile at 64K, CPU: 15.0x (cell-sweep + obb-tree [no error] against fcl + fcl-obb [missed 2, extra 0])" in text
    )
    assert "clusters" not in text

"""The report scripts on a small fixed result file: the tables carry the file's numbers, the plots
are written, the report says where every number comes from."""
import csv
import io
import json
import os
import shutil
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from collide_report import plots, report, results, tables  # noqa: E402

FIXTURE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixture-seed.json")


@pytest.fixture
def rows():
    return results.load(FIXTURE).rows


def test_names_are_parsed_and_aggregates_dropped(rows):
    assert len(rows) == 5
    gpu = [r for r in rows if r.device == "gpu"]
    assert len(gpu) == 1 and gpu[0].broad == "gpu-radix" and gpu[0].narrow == "gpu-dfs"
    assert gpu[0].us_per_frame == pytest.approx(40.0)  # 0.04 ms in the file
    assert {r.objects for r in rows} == {1024, 4096} and {r.triangles for r in rows} == {24}


def test_a_repeated_case_is_one_row_of_its_repetitions_median():
    name = "scaling/scene:brownian-slow/N:1048576/T:24/broad:gpu-cell-sweep/narrow:none/precision:double/block:256"
    run = name + "/iterations:2/manual_time"
    reps = [{"name": run, "run_name": run, "run_type": "iteration", "repetitions": 3, "repetition_index": i,
             "real_time": t, "time_unit": "us", "device_ms": d} for i, (t, d) in enumerate([(5.0, 0.27), (7.0, 0.30), (6.0, 0.26)])]
    aggregates = [{"name": run + "_" + a, "run_name": run, "run_type": "aggregate", "aggregate_name": a,
                   "repetitions": 3, "real_time": t, "time_unit": "us", "device_ms": d}
                  for a, t, d in (("mean", 6.0, 0.2767), ("median", 6.0, 0.27), ("stddev", 1.0, 0.02))]
    other = {"name": "scaling/reference:cub-radix-sort-pairs/N:4096/manual_time", "real_time": 17.0, "time_unit": "us"}
    rows = results.load_doc({"benchmarks": reps + aggregates + [other]}).rows
    assert len(rows) == 2
    assert rows[0].objects == 1048576 and rows[0].us_per_frame == pytest.approx(6.0)
    assert rows[0].counters["device_ms"] == pytest.approx(0.27) and rows[0].counters["repetitions"] == 3
    assert rows[1].reference == "cub-radix-sort-pairs" and rows[1].us_per_frame == pytest.approx(17.0)


def test_unchained_and_float_rows_are_labelled_apart():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-warp/precision:{}/block:256{}"
    doc = {"benchmarks": [{"name": name.format(p, tail), "real_time": 0.2, "time_unit": "ms"}
                          for p, tail in (("double", ""), ("double", "/chain:off"), ("float", ""))]}
    labels = [r.label for r in results.load_doc(doc).rows]
    assert labels == ["gpu-cell-sweep + gpu-warp", "gpu-cell-sweep + gpu-warp (unchained)",
                      "gpu-cell-sweep + gpu-warp (float)"]


def test_chaining_table_pairs_each_chained_row_with_its_unchained_twin():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:{}/precision:double/block:256{}"
    rows = [(name.format("gpu-warp", ""), 0.20, 1, 1), (name.format("gpu-warp", "/chain:off"), 0.25, 0, 2),
            (name.format("gpu-dfs", ""), 0.40, 1, 1)]  # no unchained twin: no row
    doc = {"benchmarks": [{"name": n, "real_time": t, "time_unit": "ms", "phases_chained": c,
                           "host_waits": w - 1, "narrow_host_waits": 1} for n, t, c, w in rows]}
    table = tables.chaining_markdown(results.load_doc(doc).rows)
    lines = [line for line in table.splitlines() if line.startswith("| 4096")]
    assert lines == ["| 4096 | 24 | gpu-cell-sweep + gpu-warp | 0.250 | 0.200 | 0.050 | 2.0 | 1.0 |"]


def test_motion_table_pairs_device_motion_rows_with_their_replayed_twins():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:{}/precision:double/block:256{}"
    rows = [(name.format("gpu-warp", ""), 0.20, {"stage_ms": 0.02, "transfer_ms": 0.04}),
            (name.format("gpu-warp", "/motion:device"), 0.15, {"motion_device_ms": 0.01}),
            (name.format("gpu-dfs", "/motion:device"), 0.30, {})]  # no replayed twin: no row
    doc = {"benchmarks": [dict(name=n, real_time=t, time_unit="ms", phases_chained=1, **c) for n, t, c in rows]}
    loaded = results.load_doc(doc).rows
    assert loaded[1].label == "gpu-cell-sweep + gpu-warp (motion on the device)"
    table = tables.motion_markdown(loaded)
    lines = [line for line in table.splitlines() if line.startswith("| 4096")]
    assert lines == ["| 4096 | 24 | gpu-cell-sweep + gpu-warp (motion on the device) | 0.200 | 0.060 | 0.150 | 0.010 | 0.050 |"]
    # A device-motion row is no chained twin of an unchained one.
    assert tables.chaining_markdown(loaded) == ""


def test_seed_table_has_the_files_numbers(rows):
    text = tables.seed_table_markdown(rows)
    line_1024 = next(l for l in text.splitlines() if "| 1024 |" in l)
    # Baseline 2 ms; best CPU sort-sweep 1.6 ms = 1.25x; best GPU 0.04 ms = 50x.
    assert "| 2.000 |" in line_1024
    assert "sort-sweep + obb-tree | 1.600 | 1.25x" in line_1024
    assert "gpu-radix + gpu-dfs | 0.040 | 50.00x" in line_1024
    line_4096 = next(l for l in text.splitlines() if "| 4096 |" in l)
    assert "linked-list + obb-tree | 8.000 | 1.00x" in line_4096  # the baseline is the best CPU pair here
    assert line_4096.rstrip().endswith("| — | — | — |")  # no GPU row at this size


def test_csv_speedups_are_baseline_over_strategy(rows):
    parsed = list(csv.DictReader(io.StringIO(tables.speedup_csv(rows))))
    assert len(parsed) == 5
    by_key = {(int(r["objects"]), r["broad"]): r for r in parsed}
    assert float(by_key[(4096, "sort-sweep")]["speedup_vs_baseline"]) == pytest.approx(0.8)
    assert float(by_key[(1024, "gpu-radix")]["speedup_vs_baseline"]) == pytest.approx(50.0)
    assert float(by_key[(1024, "gpu-radix")]["transfer_ms"]) == pytest.approx(0.005)


def test_plots_are_written_as_png_and_svg(rows, tmp_path):
    written = []
    written += plots.time_against_objects(rows, tmp_path)
    written += plots.speedup_against_objects(rows, tmp_path)
    written += plots.cost_per_object(rows, tmp_path)
    written += plots.phase_bars(rows, tmp_path)
    assert len(written) == 8
    for path in written:
        assert os.path.getsize(path) > 1000
    assert plots.block_size_sweep(rows, tmp_path) == []  # no block_size counter in the fixture


def test_report_names_device_commit_and_what_was_skipped(tmp_path):
    results_dir = tmp_path / "results"
    results_dir.mkdir()
    shutil.copy(FIXTURE, results_dir / "seed-nvidia-h100-80gb-hbm3-2026-12-01.json")
    path = report.build_report(str(results_dir), str(tmp_path / "report"))
    text = open(path).read()
    assert "NVIDIA H100 80GB HBM3 (132 SMs, driver 580.00, CUDA 13.0)" in text
    assert "commit 0123456789abcdef" in text
    assert "too slow for the fixture" in text
    assert "| 1024 | 24 | 2.000 |" in text
    for link in [l for l in text.splitlines() if l.startswith("![")]:
        target = link[link.index("(") + 1:-1]
        assert os.path.exists(os.path.join(tmp_path / "report", target)), target
    assert os.path.exists(tmp_path / "report" / "tables" / "seed-nvidia-h100-80gb-hbm3-2026-12-01.csv")


def test_latest_file_of_each_suite_wins(tmp_path):
    for date in ("2026-11-30", "2026-12-01"):
        shutil.copy(FIXTURE, tmp_path / f"seed-cpu-{date}.json")
    files = results.latest_per_suite(str(tmp_path))
    assert [os.path.basename(f.path) for f in files] == ["seed-cpu-2026-12-01.json"]


def test_a_killed_runs_checkpoint_yields_to_the_whole_run_of_its_date_and_says_it_is_incomplete(tmp_path):
    with open(FIXTURE) as f:
        doc = json.load(f)
    doc["context"]["incomplete"] = "the run stopped after 1 of its 9 benchmarks"
    for name in ("seed-cpu-2026-12-01.incomplete.json", "seed-gpu-2026-12-02.incomplete.json"):
        with open(tmp_path / name, "w") as f:
            json.dump(doc, f)
    shutil.copy(FIXTURE, tmp_path / "seed-cpu-2026-12-01.json")
    shutil.copy(FIXTURE, tmp_path / "seed-gpu-2026-12-01.json")
    files = results.latest_per_suite(str(tmp_path))
    assert [os.path.basename(f.path) for f in files] == ["seed-cpu-2026-12-01.json", "seed-gpu-2026-12-02.incomplete.json"]
    assert "**An incomplete run**: the run stopped after 1 of its 9 benchmarks" in report.suite_section(
        files[1], str(tmp_path / "report"))
    assert "An incomplete run" not in report.suite_section(files[0], str(tmp_path / "report"))


def test_narrow_table_shows_throughput_share_and_imbalance():
    counters = {"narrow_ms": 0.5, "narrow_device_ms": 0.2, "box_tests_per_s": 2e9, "triangle_tests_per_s": 4e8,
                "colliding_share": 0.375, "load_imbalance": 3.25, "pairs_on_device": 1}
    gpu = results.Row("narrow", "brownian-slow", 4096, 24, "gpu-cell-sweep", "gpu-warp", "double", 700.0, counters)
    broad_only = results.Row("narrow", "brownian-slow", 4096, 24, "gpu-radix", "none", "double", 100.0, {})
    text = tables.narrow_markdown([gpu, broad_only])
    line = next(l for l in text.splitlines() if "gpu-warp" in l)
    assert "| 0.700 | 0.500 | 0.200 | 2e+09 | 4e+08 | 0.38 | 3.2 | yes |" in line
    assert "gpu-radix" not in text  # a broad phase alone has no narrow phase to show
    assert tables.narrow_markdown([broad_only]) == ""


def test_host_side_table_leaves_the_rest_after_staging_and_waits():
    counters = {"stage_ms": 0.04, "host_waits": 1, "wait_ms": 0.1, "narrow_stage_ms": 0, "narrow_host_waits": 2,
                "narrow_wait_ms": 0.06}
    gpu = results.Row("narrow", "brownian-slow", 4096, 24, "gpu-cell-sweep", "gpu-warp", "double", 300.0, counters)
    cpu = results.Row("narrow", "brownian-slow", 4096, 24, "linked-list", "obb-tree", "double", 9000.0, {})
    text = tables.host_side_markdown([gpu, cpu])
    line = next(l for l in text.splitlines() if "gpu-warp" in l)
    # 0.300 ms a frame less 0.04 staging and 0.16 waited leaves 0.100 of the host's own work.
    assert "| 0.300 | 0.040 | 1.0 | 0.100 | 0.000 | 2.0 | 0.060 | 0.100 |" in line
    assert "obb-tree" not in text  # a CPU pipeline has no host side to tell apart
    assert tables.host_side_markdown([cpu]) == ""


def test_accuracy_tables_count_errors_against_the_oracle():
    def row(scene, narrow, precision, fn, fp, oracle):
        counters = {"false_negatives": fn, "false_positives": fp, "oracle_pairs": oracle}
        return results.Row("accuracy", scene, 2, 24, "brute-force", narrow, precision, 4.0, counters)
    rows = [row("gap-2^-30", "obb-tree", "float", 0, 1, 0), row("gap-2^-30", "obb-tree", "double", 0, 0, 0),
            row("touching-face", "obb-tree", "float", 0, 0, 1), row("touching-face", "obb-tree", "double", 0, 0, 1)]
    summary = tables.accuracy_summary_markdown(rows)
    assert "| obb-tree | float | 2 | 0 | 1 | 4.00 |" in summary
    assert "| obb-tree | double | 2 | 0 | 0 | 4.00 |" in summary
    errors = tables.accuracy_errors_markdown(rows)
    assert "| gap-2^-30 | apart | ok | extra |" in errors  # columns: double, then float
    assert "touching-face" not in errors  # no mode errs there


def _peers_doc(n, ms_gpu, ms_fcl, date, gpu_name="NVIDIA H100"):
    name = "peers/scene:brownian-slow/N:{}/T:24/broad:{}/narrow:{}/precision:double{}"
    return {"context": {"suite": "peers", "gpu_name": gpu_name, "date": date},
            "benchmarks": [{"name": name.format(n, "gpu-cell-sweep", "gpu-all-triangles", "/block:256"),
                            "real_time": ms_gpu, "time_unit": "ms"},
                           {"name": name.format(n, "fcl", "fcl-obb", ""), "real_time": ms_fcl, "time_unit": "ms"}]}


def test_peers_headline_merges_the_gpu_machines_files_newest_per_size(tmp_path):
    files = [results.load_doc(_peers_doc(65536, 2.0, 200.0, "2026-12-14"), str(tmp_path / "a.json")),
             results.load_doc(_peers_doc(65536, 1.0, 300.0, "2026-12-15"), str(tmp_path / "b.json")),
             results.load_doc(_peers_doc(262144, 4.0, 1000.0, "2026-12-15"), str(tmp_path / "c.json")),
             results.load_doc(_peers_doc(1048576, 9.0, 9000.0, "2026-12-16", gpu_name="none"), str(tmp_path / "d.json"))]
    text = report.peers_headline_section(files, str(tmp_path / "report"))
    lines = [line for line in text.split("\n") if line.startswith("| 65536") or line.startswith("| 262144")
             or line.startswith("| 1048576")]
    assert len(lines) == 2  # the CPU-only file's size is not a GPU machine's
    assert lines[0].endswith("| 300.0x |")  # the newer 65536 file: 300 / 1
    assert lines[1].endswith("| 250.0x |")
    assert "b.json" in text and "c.json" in text and "a.json" not in text


def test_a_thread_a_sweep_column_is_labelled_and_kept_out_of_the_motion_table():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double/block:256{}"
    doc = {"benchmarks": [{"name": name.format(tail), "real_time": ms, "time_unit": "ms"}
                          for tail, ms in (("", 0.2), ("/motion:device", 0.17), ("/motion:device/sweep-threads:5", 0.15))]}
    rows = results.load_doc(doc).rows
    assert [r.sweep_threads for r in rows] == [0, 0, 5]
    assert rows[2].label.endswith("(motion on the device) (a thread a sweep column)")
    motion = tables.motion_markdown(rows)
    assert "0.170" in motion and "0.150" not in motion


def test_one_block_is_labelled_and_kept_out_of_the_motion_table():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double/block:256{}"
    doc = {"benchmarks": [{"name": name.format(tail), "real_time": ms, "time_unit": "ms"}
                          for tail, ms in (("", 0.2), ("/motion:device", 0.12), ("/motion:device/one-block:on", 0.15))]}
    rows = results.load_doc(doc).rows
    assert [r.one_block for r in rows] == [False, False, True]
    assert rows[2].label.endswith("(motion on the device) (one block)")
    motion = tables.motion_markdown(rows)
    assert "0.120" in motion and "0.150" not in motion


def test_the_device_span_splits_a_frame_into_phases_gaps_and_idle():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double/block:256{}"
    counters = {"motion_device_ms": 0.02, "device_ms": 0.03, "narrow_device_ms": 0.04, "frame_device_ms": 0.1}
    doc = {"benchmarks": [dict({"name": name.format("/motion:device"), "real_time": 0.12, "time_unit": "ms"}, **counters),
                          {"name": name.format(""), "real_time": 0.2, "time_unit": "ms"}]}
    table = tables.device_span_markdown(results.load_doc(doc).rows)
    assert len(table.strip().split("\n")) == 3  # the host-motion row has no span
    assert table.strip().split("\n")[2].endswith("| 0.100 | 0.010 | 0.020 |")


def test_a_register_cap_is_parsed_labelled_and_shown_in_the_layout_table():
    name = ("narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double"
            "/layout:warp{}/block:256/motion:device")
    doc = {"benchmarks": [{"name": name.format(tail), "real_time": ms, "time_unit": "ms"}
                          for tail, ms in (("", 0.15), ("/registers:128", 0.12))]}
    rows = results.load_doc(doc).rows
    assert [r.registers for r in rows] == [0, 128]
    assert rows[1].label.endswith("(layout warp) (at most 128 registers)")
    layouts = tables.layout_markdown(rows)
    assert "| warp, at most 128 registers | 0.120 |" in layouts and "| warp | 0.150 |" in layouts


def test_resident_rows_are_labelled_and_their_span_leaves_the_step_out():
    name = "narrow/scene:brownian-slow/N:4096/T:24/broad:gpu-cell-sweep/narrow:gpu-all-triangles/precision:double/block:256{}"
    counters = {"motion_device_ms": 0.014, "device_ms": 0.035, "narrow_device_ms": 0.030}
    doc = {"benchmarks": [dict(name=name.format(tail), real_time=ms, time_unit="ms", frame_device_ms=span, **counters)
                          for tail, ms, span in (("/motion:device", 0.102, 0.093), ("/motion:resident", 0.090, 0.070))]}
    rows = results.load_doc(doc).rows
    assert [r.motion for r in rows] == ["device", "resident"]
    assert rows[1].label == "gpu-cell-sweep + gpu-all-triangles (poses resident on the device, the step untimed)"
    lines = [line for line in tables.device_span_markdown(rows).splitlines() if line.startswith("| 4096")]
    # Fastest first. The resident row's span holds the phases alone; the step's row's gaps are its
    # span less moving and both phases.
    assert lines[0].endswith("| untimed | 0.035 | 0.030 | 0.070 | 0.005 | 0.020 |")
    assert lines[1].endswith("| 0.014 | 0.035 | 0.030 | 0.093 | 0.014 | 0.009 |")
    # A resident row is no device-motion row beside a replayed twin.
    assert tables.motion_markdown(rows) == ""

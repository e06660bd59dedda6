"""The benchmark result format and history (benchmarks/results.py) and the dashboard's build
from it (benchmarks/dashboard/build.py), without a browser: lines it cannot use are
reported with file and line and skipped, machines stay apart, figures keep their values."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
import results  # noqa: E402

BUILD = ROOT / "benchmarks" / "dashboard" / "build.py"


def context(machine, commit="a" * 40, dirty=False, date="2026-12-25T00:00:00+00:00"):
    return {"commit": commit, "dirty": dirty, "dirty_files": int(dirty), "date": date, "cpu_model": "Test CPU",
            "cores": 2, "machine": machine, "isa": "avx2", "supported_isa": "avx2", "compiler": "GNU 12.2.0",
            "build_type": "Release", "load_average": 0.5, "os": "Debian 12", "versions": {"numpy": "2"}}


def run(machine, rate, **kw):
    res = [results.result("rasterizer", "W1_small", "gfxcore", "triangles/s", 2, [rate, rate * 1.1, rate * 0.9],
                          isa="avx2", source="test"),
           results.result("rasterizer", "W1_small", "llvmpipe", "triangles/s", 2, [rate / 4], isa="avx2",
                          ratio=[4.0], source="test")]
    return results.make_run(context(machine, **kw), ["raster"], res)


def test_result_holds_min_median_max_and_the_ratio():
    r = results.result("shading", "W2_ggx", "llvmpipe", "triangles/s", 2, [3.0, 1.0, 2.0], ratio=[4.5, 4.0, 5.0])
    assert r["repetitions"] == {"count": 3, "min": 1.0, "median": 2.0, "max": 3.0}
    assert r["ratio"] == {"of": "gfxcore", "count": 3, "min": 4.0, "median": 4.5, "max": 5.0}
    assert results.result_problem(r) is None
    with pytest.raises(ValueError, match="area"):
        results.result("nowhere", "W", "gfxcore", "x/s", 1, [1.0])


def test_machine_name_from_cpu_model_and_cores():
    assert results.machine_name("AMD EPYC", 2, "f26m2") == "amd-epyc-f26m2-2c"
    assert results.machine_name("AMD EPYC", 2, "f25m1") != results.machine_name("AMD EPYC", 2, "f26m2")
    assert results.machine_name("Intel(R) Xeon(R) Platinum 8375C CPU @ 2.90GHz", 8) == "intel-xeon-platinum-8375c-8c"


def test_google_benchmark_names_become_workloads_with_embree_ratios():
    doc = {"benchmarks": [
        {"name": "BM_raster/W1_small/avx2/threads:2/real_time", "run_type": "iteration", "items_per_second": 8e6},
        {"name": "BM_raster/W2_ggx_one_pass/avx512/threads:1/real_time", "run_type": "iteration",
         "items_per_second": 5e7},
        {"name": "BM_trace/R2_incoherent_native_avx2/threads:2/min_time:0.500/real_time", "run_type": "iteration",
         "items_per_second": 6e6},
        {"name": "BM_trace/R2_incoherent_embree_avx2/threads:2/min_time:0.500/real_time", "run_type": "iteration",
         "items_per_second": 4e6},
        {"name": "BM_build/S1_binned_native/threads:2/iterations:3/real_time", "run_type": "iteration",
         "items_per_second": 4.5e6},
        {"name": "BM_build/S1_embree_avx2/threads:2/iterations:3/real_time", "run_type": "iteration",
         "items_per_second": 5e6},
        {"name": "BM_shade_fullscreen/threads:2/real_time", "run_type": "iteration", "items_per_second": 6e7},
        {"name": "BM_raster/W3_large/avx2/threads:1/real_time", "run_type": "iteration", "error_occurred": True},
        {"name": "BM_raster/W1_small/avx2/threads:2/real_time_mean", "run_type": "aggregate", "items_per_second": 1.0},
    ]}
    by = {(r["workload"], r["system"], r.get("isa"), r["threads"]): r
          for s in ("raster", "bvh") for r in results.from_google_benchmark(doc, s)}
    w1 = by["W1_small", "gfxcore", "avx2", 2]
    assert (w1["area"], w1["unit"], w1["repetitions"]["median"]) == ("rasterizer", "triangles/s", 8e6)
    assert by["W2_ggx_one_pass", "gfxcore", "avx512", 1]["area"] == "shading"
    assert by["shade_fullscreen", "gfxcore", None, 2]["unit"] == "pixels/s"
    assert by["R2_incoherent", "embree", "avx2", 2]["ratio"]["median"] == pytest.approx(1.5)
    assert "ratio" not in by["R2_incoherent", "gfxcore", "avx2", 2]
    assert by["S1_build", "embree", None, 2]["ratio"]["median"] == pytest.approx(0.9)
    assert not any(k[0] == "W3_large" for k in by), "a benchmark that failed has no figure"


def test_truncated_and_malformed_lines_are_reported_with_file_and_line_and_skipped(tmp_path):
    history = tmp_path / "history"
    path = results.append_run(run("amd-epyc-2c", 1e7), history)
    good = json.dumps(run("amd-epyc-2c", 2e7))
    no_reps = run("amd-epyc-2c", 3e7)
    del no_reps["results"][0]["repetitions"]
    with path.open("a") as f:
        f.write(good[: len(good) // 2] + "\n")          # line 2: cut off, as by a full disk
        f.write(json.dumps(no_reps) + "\n")              # line 3: a result without its figure
        f.write("\n")                                    # an empty line is nothing to report
        f.write(good + "\n")                             # line 5
        f.write(json.dumps(run("amd-epyc-2c", 1e7, commit="b" * 40))[:-1] + "\n")  # line 6: no closing brace
    runs, problems = results.read_history(path)
    assert [r["results"][0]["repetitions"]["median"] for r in runs] == [1e7, 2e7]
    assert [p.split(": ")[0] for p in problems] == [f"{path}:2", f"{path}:3", f"{path}:6"]
    assert "not JSON" in problems[0] and "repetitions" in problems[1]
    # The page still builds from the good lines, and says what it skipped, on stderr and on the page.
    out = tmp_path / "page.html"
    done = subprocess.run([sys.executable, str(BUILD), "--history", str(history), "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().endswith(str(out))
    for p in problems:
        assert p in done.stderr
        assert json.dumps(p)[1:-1] in out.read_text()


def test_runs_of_two_machines_stay_separate(tmp_path):
    history = tmp_path / "history"
    a = results.append_run(run("amd-epyc-2c", 1e7), history)
    b = results.append_run(run("intel-xeon-8c", 5e7), history)
    results.append_run(run("intel-xeon-8c", 6e7), history)
    assert (a.name, b.name) == ("amd-epyc-2c.jsonl", "intel-xeon-8c.jsonl")
    with a.open("a") as f:  # a run of the other machine, copied into the wrong file
        f.write(json.dumps(run("intel-xeon-8c", 7e7)) + "\n")
    machines, problems = results.read_histories(history)
    assert {m: [r["results"][0]["repetitions"]["median"] for r in runs] for m, runs in machines.items()} == {
        "amd-epyc-2c": [1e7], "intel-xeon-8c": [5e7, 6e7]}
    assert problems == [f"{a}:2: a run of machine 'intel-xeon-8c' in the history of 'amd-epyc-2c'; line skipped"]
    sys.path.insert(0, str(BUILD.parent))
    import build  # noqa: E402

    goals = json.loads((BUILD.parent / "goals.json").read_text())["goals"]
    views = {m: build.machine_view(m, runs, goals) for m, runs in machines.items()}
    assert [len(v["labels"]) for v in views.values()] == [1, 2]
    ratio = next(c for c in views["intel-xeon-8c"]["charts"] if c["kind"] == "ratio")
    (peer,) = ratio["datasets"]
    assert [p["y"] for p in peer["points"]] == [4.0, 4.0]
    assert [g["ratio"] for g in peer["goals"]] == [10]  # goals.json: W1 against llvmpipe at 2 threads


def test_transform_peer_writes_the_format(tmp_path):
    out = tmp_path / "transform.results.json"
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / "peers" / "transform_numpy.py"), "--rounds", "1",
                    "--results", str(out)], check=True, capture_output=True)
    rows = json.loads(out.read_text())
    assert rows and all(results.result_problem(r) is None for r in rows)
    peers = [r for r in rows if r["system"] == "numpy"]
    assert len(peers) == len(rows) // 2
    for peer in peers:
        ours = next(r for r in rows if r["system"] == "gfxcore" and r["workload"] == peer["workload"]
                    and r["isa"] == peer["isa"])
        # One round: the ratio is gfxcore's rate over NumPy's, both as recorded.
        assert peer["ratio"]["median"] == pytest.approx(ours["repetitions"]["median"] / peer["repetitions"]["median"])


def test_readme_rebuild_command_rebuilds_the_page():
    readme = (ROOT / "README.md").read_text()
    (line,) = [x for x in readme.splitlines() if x.startswith("python3 benchmarks/dashboard/build.py")]
    command = line.split("#")[0].split()
    out = ROOT / "build" / "bench" / "dashboard.html"
    done = subprocess.run([sys.executable, *command[1:]], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == f"dashboard: {out}"
    assert "build/bench/dashboard.html" in line and out.stat().st_size > 100_000  # Chart.js is inside
def test_committed_history_is_in_the_format():
    files = sorted((ROOT / "benchmarks" / "history").glob("*.jsonl"))
    assert files, "benchmarks/history holds the runs bash scripts/bench.sh made"
    for f in files:
        runs, problems = results.read_history(f)
        assert problems == [] and runs
        assert all(r["context"]["machine"] == f.stem for r in runs)

"""The benchmark result format: one shape for every figure the project measures, and the
per-machine history that `bash scripts/bench.sh` appends to.

A result is one figure of one system on one workload:

    {"area": "rasterizer", "workload": "W1_small", "system": "gfxcore", "isa": "avx2",
     "threads": 2, "figure": "throughput", "unit": "triangles/s",
     "repetitions": {"count": 5, "min": ..., "median": ..., "max": ...},
     "ratio": {"of": "gfxcore", "count": 5, "min": ..., "median": ..., "max": ...},
     "source": "raster_llvmpipe.py", "version": "llvmpipe (LLVM 15.0.6, 256 bits)"}

Figures are rates (higher is better). `ratio` appears on a peer's result only: gfxcore's
figure over the peer's, measured in the same run (per round where the script alternates
rounds), so 4.0 means gfxcore does the work four times as fast. On gfxcore's results `isa`
is the variant measured, on a peer's the variant of gfxcore its ratio is against; it is
absent where there is no variant (a build).

A run is one line of benchmarks/history/<machine>.jsonl:

    {"format": 1, "machine": "amd-epyc-f26m2-2c", "context": {...}, "suites": [...], "results": [...]}

with its context: commit, dirty flag, date, CPU model, cores, ISA, compiler and dependency
versions. `read_history` reports a line it cannot use with its file and line and skips it.

    python benchmarks/results.py record DIR [--history DIR] [--suites ...]
        folds the raw outputs in DIR (Google Benchmark JSON bench_<suite>.json, the peers'
        and render_frames.py's result lists *.results.json, context.json) into one run and
        appends it to the machine's history file; prints that file's path
    python benchmarks/results.py context OUT
        writes this machine's and tree's context (taken before the benchmarks run)
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any, Iterable

FORMAT = 1
ROOT = Path(__file__).resolve().parents[1]
HISTORY = ROOT / "benchmarks" / "history"
AREAS = ("vertex stage", "rasterizer", "shading", "ray tracing", "renderers")
RESULT_KEYS = ("area", "workload", "system", "threads", "figure", "unit", "repetitions")
STAT_KEYS = ("count", "min", "median", "max")


def summary(values: Iterable[float]) -> dict[str, float]:
    """count, min, median and max of a figure's repetitions."""
    v = [float(x) for x in values]
    if not v:
        raise ValueError("a figure needs at least one repetition")
    return {"count": len(v), "min": min(v), "median": statistics.median(v), "max": max(v)}


def result(area: str, workload: str, system: str, unit: str, threads: int, values: Iterable[float], *,
           isa: str | None = None, figure: str = "throughput", ratio: Iterable[float] | None = None,
           source: str = "", version: str = "") -> dict[str, Any]:
    """One result in the format; `ratio` (peers only) holds gfxcore's figure over this one's,
    `version` the peer's own version where the run's context does not hold it."""
    if area not in AREAS:
        raise ValueError(f"area {area!r} is none of {AREAS}")
    r: dict[str, Any] = {"area": area, "workload": workload, "system": system}
    if isa:
        r["isa"] = isa
    r.update({"threads": int(threads), "figure": figure, "unit": unit, "repetitions": summary(values)})
    if ratio is not None:
        r["ratio"] = {"of": "gfxcore", **summary(ratio)}
    if source:
        r["source"] = source
    if version:
        r["version"] = version
    return r


def write_results(path: Path | str, results: list[dict[str, Any]]) -> None:
    """A script's results as a JSON list (the `*.results.json` that `record` folds in)."""
    Path(path).write_text(json.dumps(results, indent=1) + "\n")


# ---- context --------------------------------------------------------------------------

def cpu_id() -> tuple[str, str]:
    """The CPU's model name and its family/model numbers ('f26m2'; '' where not reported)."""
    fields: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            fields.setdefault(key.strip(), value.strip())
            if not line.strip():
                break  # the first CPU tells
    except OSError:
        pass
    name = fields.get("model name") or platform.processor() or platform.machine()
    numbers = f"f{fields['cpu family']}m{fields['model']}" if "cpu family" in fields and "model" in fields else ""
    return name, numbers


def machine_name(cpu: str, cores: int, numbers: str = "") -> str:
    """The history file's stem: the CPU model without its trademarks and clock, its family and
    model numbers (VMs report names as vague as "AMD EPYC" for CPUs generations apart), and
    the core count."""
    text = re.sub(r"\((r|tm)\)|\bcpu\b|\bprocessor\b|@.*$", " ", cpu.lower())
    slug = re.sub(r"[^a-z0-9]+", "-", f"{text} {numbers}").strip("-") or "unknown-cpu"
    return f"{slug}-{cores}c"


def _git(*args: str) -> str:
    out = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else ""


def context() -> dict[str, Any]:
    """The run's context. The history folder is left out of the dirty check: a run appends to it."""
    import gfxcore as gc
    import numpy as np

    status = [line for line in _git("status", "--porcelain", "--untracked-files=no").splitlines()
              if not line[3:].startswith("benchmarks/history/")]
    cores = os.cpu_count() or 1
    info = gc.build_info()
    cpu, numbers = cpu_id()
    debian = Path("/etc/debian_version")
    return {
        "commit": _git("rev-parse", "HEAD"),
        "commit_date": _git("show", "-s", "--format=%cI", "HEAD"),
        "subject": _git("show", "-s", "--format=%s", "HEAD"),
        "dirty": bool(status),
        "dirty_files": len(status),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "cpu_model": cpu,
        "cpu_numbers": numbers,
        "cores": cores,
        "machine": machine_name(cpu, cores, numbers),
        "isa": gc.active_isa(),
        "supported_isa": gc.supported_isa(),
        "compiler": info["compiler"],
        "build_type": info["build_type"],
        "load_average": round(os.getloadavg()[0], 2),
        "os": f"Debian {debian.read_text().strip()}" if debian.exists() else platform.platform(),
        "versions": {
            "gfxcore": info["version"], "embree": info["embree"], "tbb": info["tbb"], "glm": info["glm"],
            "openimageio": info["openimageio"], "tinygltf": info["tinygltf"],
            "python": platform.python_version(), "numpy": np.__version__,
        },
    }


# ---- Google Benchmark JSON --------------------------------------------------------------

# Each benchmark function's area and what it counts per item.
FUNCTIONS = {"BM_project": ("vertex stage", "vertices/s"), "BM_raster": ("rasterizer", "triangles/s"),
             "BM_sample": ("shading", "samples/s"), "BM_layout": ("shading", "lookups/s"),
             "BM_shade_fullscreen": ("shading", "pixels/s"), "BM_trace": ("ray tracing", "rays/s"),
             "BM_build": ("ray tracing", "triangles/s")}
SUITE_AREAS = {"transform": "vertex stage", "raster": "rasterizer", "shading": "shading", "bvh": "ray tracing"}
ISAS = ("scalar", "avx2", "avx512")
SHADED_WORKLOADS = ("W2_lambert", "W2_ggx")  # the rasterizer's shading pass: the shading area's peers


def area_of(suite_area: str, workload: str) -> str:
    return "shading" if workload.startswith(SHADED_WORKLOADS) else suite_area


def _parse_name(name: str) -> tuple[str, str, str, str | None, int]:
    """(function, workload, system, isa, threads) from e.g. BM_trace/R1_primary_embree_avx2/threads:2."""
    # Options spelled into the name (min_time:0.5, iterations:3, real_time) are not the workload.
    parts = [p for p in name.split("/") if p.startswith("threads:") or (":" not in p and not p.endswith("_time"))]
    function, threads, isa, words = parts[0], 1, None, []
    for p in parts[1:]:
        if p.startswith("threads:"):
            threads = int(p.split(":", 1)[1])
        elif p in ISAS:
            isa = p
        else:
            words.append(p)
    workload = "/".join(words)
    system = "gfxcore"
    tokens = workload.split("_")
    if tokens and tokens[-1] in ISAS:  # bench_bvh spells the ISA into the name
        isa = tokens.pop()
    if "embree" in tokens:
        system = "embree"
        tokens.remove("embree")
    elif "native" in tokens:
        tokens.remove("native")
    if function == "BM_build":
        method = next((t for t in tokens if t in ("binned", "sweep")), "binned")
        tokens = [t for t in tokens if t not in ("binned", "sweep")] + ["build"]
        if method != "binned":
            tokens.append(method)
        isa = None  # the build has no ISA variant; Embree's is pinned to AVX2
    # A benchmark with no argument but threads is named by its function (BM_shade_fullscreen).
    workload = "_".join(tokens) or function.removeprefix("BM_")
    if function == "BM_project":
        workload = f"project_{workload}"
    return function, workload, system, isa, threads


def from_google_benchmark(doc: dict[str, Any], suite: str) -> list[dict[str, Any]]:
    """Results of one suite's --benchmark_out JSON; repetitions (if any) folded into min/median/max,
    and each Embree figure given its same-run ratio against the native one."""
    groups: dict[tuple, list[float]] = {}
    for b in doc.get("benchmarks", []):
        if b.get("error_occurred") or b.get("run_type", "iteration") != "iteration":
            continue
        rate = b.get("items_per_second")
        if not rate:
            continue
        key = _parse_name(b.get("run_name", b["name"]))
        groups.setdefault(key, []).append(float(rate))
    out = []
    medians = {k: statistics.median(v) for k, v in groups.items()}
    for (function, workload, system, isa, threads), values in groups.items():
        ratio = None
        if system != "gfxcore":
            ours = medians.get((function, workload, "gfxcore", isa, threads))
            if ours is None:
                ours = medians.get((function, workload, "gfxcore", None, threads))
            ratio = [ours / statistics.median(values)] if ours else None
        area, unit = FUNCTIONS.get(function, (SUITE_AREAS[suite], "items/s"))
        out.append(result(area_of(area, workload), workload, system, unit, threads, values, isa=isa, ratio=ratio,
                          source=f"bench_{suite}"))
    return out


# ---- runs and history -------------------------------------------------------------------

def make_run(ctx: dict[str, Any], suites: list[str], results: list[dict[str, Any]]) -> dict[str, Any]:
    return {"format": FORMAT, "machine": ctx["machine"], "context": ctx, "suites": suites, "results": results}


def collect(raw: Path, suites: list[str]) -> dict[str, Any]:
    """One run from a folder of raw outputs (see the module's docstring)."""
    ctx = json.loads((raw / "context.json").read_text())
    results: list[dict[str, Any]] = []
    for suite in suites:
        f = raw / f"bench_{suite}.json"
        if f.exists():
            results += from_google_benchmark(json.loads(f.read_text()), suite)
    for f in sorted(raw.glob("*.results.json")):
        results += json.loads(f.read_text())
    for r in results:
        problem = result_problem(r)
        if problem:
            raise ValueError(f"{raw}: {problem}")
    return make_run(ctx, suites, results)


def append_run(run: dict[str, Any], history: Path = HISTORY) -> Path:
    history.mkdir(parents=True, exist_ok=True)
    path = history / f"{run['machine']}.jsonl"
    with path.open("a") as f:
        f.write(json.dumps(run, separators=(",", ":")) + "\n")
    return path


def _stats_problem(s: Any, what: str) -> str | None:
    if not isinstance(s, dict):
        return f"{what} is not an object"
    for k in STAT_KEYS:
        v = s.get(k)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or v != v or v < 0:
            return f"{what}.{k} is {v!r}, not a number >= 0"
    if not s["min"] <= s["median"] <= s["max"]:
        return f"{what}: min <= median <= max does not hold"
    return None


def result_problem(r: Any) -> str | None:
    """Why a result is not in the format, or None."""
    if not isinstance(r, dict):
        return "a result is not an object"
    missing = [k for k in RESULT_KEYS if k not in r]
    if missing:
        return f"a result lacks {', '.join(missing)}"
    if r["area"] not in AREAS:
        return f"unknown area {r['area']!r}"
    if not isinstance(r["threads"], int) or r["threads"] < 1:
        return f"threads is {r['threads']!r}"
    name = f"{r['workload']}/{r['system']}"
    return _stats_problem(r["repetitions"], f"{name} repetitions") or (
        _stats_problem(r["ratio"], f"{name} ratio") if "ratio" in r else None)


def run_problem(run: Any, machine: str) -> str | None:
    """Why a history line is not a run of this machine, or None."""
    if not isinstance(run, dict):
        return "not a JSON object"
    if run.get("format") != FORMAT:
        return f"format {run.get('format')!r}, not {FORMAT}"
    if run.get("machine") != machine:
        return f"a run of machine {run.get('machine')!r} in the history of {machine!r}"
    ctx = run.get("context")
    if not isinstance(ctx, dict) or not all(k in ctx for k in ("commit", "dirty", "date")):
        return "no context with commit, dirty and date"
    if not isinstance(run.get("results"), list) or not run["results"]:
        return "no results"
    for r in run["results"]:
        problem = result_problem(r)
        if problem:
            return problem
    return None


def read_history(path: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """The runs of one history file, oldest first, and a 'file:line: why' for each line skipped."""
    runs, problems = [], []
    machine = path.stem
    with path.open(encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                run = json.loads(line)
            except json.JSONDecodeError as e:
                problems.append(f"{path}:{number}: not JSON ({e.msg} at column {e.colno}); line skipped")
                continue
            problem = run_problem(run, machine)
            if problem:
                problems.append(f"{path}:{number}: {problem}; line skipped")
                continue
            runs.append(run)
    return runs, problems


def read_histories(history: Path = HISTORY) -> tuple[dict[str, list[dict[str, Any]]], list[str]]:
    """Every machine's runs, by machine, and the problems of all files."""
    machines: dict[str, list[dict[str, Any]]] = {}
    problems: list[str] = []
    for path in sorted(history.glob("*.jsonl")):
        runs, p = read_history(path)
        problems += p
        if runs:
            machines[path.stem] = runs
    return machines, problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("context")
    c.add_argument("out", type=Path)
    r = sub.add_parser("record")
    r.add_argument("raw", type=Path)
    r.add_argument("--history", type=Path, default=HISTORY)
    r.add_argument("--suites", nargs="+", default=["transform", "raster", "shading", "bvh", "render"])
    args = ap.parse_args(argv)
    if args.cmd == "context":
        args.out.write_text(json.dumps(context(), indent=1) + "\n")
        return 0
    print(append_run(collect(args.raw, args.suites), args.history))
    return 0


if __name__ == "__main__":
    sys.exit(main())

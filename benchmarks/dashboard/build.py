"""Builds the benchmark dashboard, one self-contained static HTML file, from the history alone.

    python benchmarks/dashboard/build.py [--history DIR] [--goals FILE] [--out FILE] [--chartjs FILE]

Reads every benchmarks/history/<machine>.jsonl (benchmarks/results.py's format) and the goals
(goals.json beside this file), and writes build/bench/dashboard.html: per machine and area
the throughput over its runs (one chart per unit), the same-run ratio to each peer with the
goal lines, and the latest run as a table; a point's tooltip holds its run's commit and
context. Chart.js is inlined from Debian's libjs-chart.js, so the page needs no network.
History lines it cannot use are printed (file:line: why) and listed on the page; prints
the page's path last.
"""

from __future__ import annotations

import argparse
import fnmatch
import html
import json
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import results  # noqa: E402

# libjs-chart.js's browser (UMD) build: chart.min.js in Debian 12's 3.9; Chart.js 4 names it chart.umd.js.
CHARTJS_DIR = Path("/usr/share/javascript/chart.js")
CHARTJS_NAMES = ("chart.umd.min.js", "chart.umd.js", "chart.min.js", "Chart.min.js")


def find_chartjs(folder: Path = CHARTJS_DIR) -> Path:
    for name in CHARTJS_NAMES:
        if (folder / name).exists():
            return folder / name
    raise FileNotFoundError(f"{folder}: no Chart.js ({', '.join(CHARTJS_NAMES)}); "
                            "bash scripts/install-deps.sh installs Debian's libjs-chart.js")
OUT = results.ROOT / "build" / "bench" / "dashboard.html"


def series_key(r: dict[str, Any]) -> str:
    """A figure's identity across runs; the source tells the C++ suite's figure from a script's."""
    return json.dumps([r["area"], r["unit"], r["workload"], r["system"], r.get("isa"), r["threads"],
                       r.get("source", "")])


def series_label(r: dict[str, Any]) -> str:
    parts = [r["workload"], r["system"], r.get("isa") or "", f"{r['threads']} thr", r.get("source", "")]
    return " · ".join(p for p in parts if p)


def run_label(index: int, ctx: dict[str, Any]) -> str:
    return f"{index + 1}: {ctx['commit'][:7]}{' dirty' if ctx['dirty'] else ''}"


def goals_for(goals: list[dict[str, Any]], r: dict[str, Any]) -> list[dict[str, Any]]:
    return [g for g in goals if g["area"] == r["area"] and g["peer"] == r["system"] and g["threads"] == r["threads"]
            and fnmatch.fnmatchcase(r["workload"], g["workload"])]


def _dataset(r: dict[str, Any], hidden: bool) -> dict[str, Any]:
    return {"key": series_key(r), "label": series_label(r), "hidden": hidden, "points": []}


def machine_view(machine: str, runs: list[dict[str, Any]], goals: list[dict[str, Any]]) -> dict[str, Any]:
    """What the page draws for one machine: charts per area, each dataset's points by run."""
    labels = [run_label(i, run["context"]) for i, run in enumerate(runs)]
    charts: dict[tuple[str, str, str], dict[str, Any]] = {}
    for i, run in enumerate(runs):
        for r in run["results"]:
            peer = r["system"] != "gfxcore"
            kind, unit = ("ratio", "") if peer else ("throughput", r["unit"])
            chart = charts.setdefault((r["area"], kind, unit), {"area": r["area"], "kind": kind,
                                                                "unit": unit or "gfxcore / peer", "datasets": {}})
            if peer and "ratio" not in r:
                continue  # a peer figure with no gfxcore figure of the same run to compare with
            stats = r["ratio"] if peer else r["repetitions"]
            # One legend click away: the scalar lines, and gfxcore as timed by a peer script where a
            # C++ suite times it too (the script's figure is there for its ratio).
            hidden = not peer and (r.get("isa") == "scalar" or (r.get("source", "").endswith(".py")
                                                                and r["area"] != "renderers"))
            ds = chart["datasets"].setdefault(series_key(r), _dataset(r, hidden))
            ds["points"].append({"x": labels[i], "y": stats["median"], "min": stats["min"], "max": stats["max"],
                                 "count": stats["count"], "run": i, "unit": r["unit"], "version": r.get("version", "")})
            if peer:
                ds["goals"] = [{"ratio": g["ratio"], "issue": g["issue"], "note": g.get("note", "")}
                               for g in goals_for(goals, r)]
    # Areas in their order, each's throughput charts before its ratios.
    ordered = sorted(charts.values(), key=lambda c: (results.AREAS.index(c["area"]), c["kind"] == "ratio", c["unit"]))
    out = []
    for c in ordered:
        if not c["datasets"]:
            continue  # only peers without a gfxcore figure to compare with
        out.append({"area": c["area"], "kind": c["kind"], "unit": c["unit"], "datasets": list(c["datasets"].values())})
    return {"machine": machine, "labels": labels, "contexts": [run["context"] for run in runs],
            "charts": out, "latest": latest_rows(runs[-1], goals)}


def latest_rows(run: dict[str, Any], goals: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    def order(r: dict[str, Any]) -> tuple:
        return (results.AREAS.index(r["area"]), r["workload"], r["system"] != "gfxcore", r["system"], r.get("isa") or "",
                r["threads"], r.get("source", ""))

    for r in sorted(run["results"], key=order):
        g = goals_for(goals, r) if "ratio" in r else []
        rows.append({**r, "goal": g[0]["ratio"] if g else None})
    return rows


def goals_without_data(machines: dict[str, list[dict[str, Any]]], goals: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Goals that no peer result of any run matches yet (e.g. a peer still to be written)."""
    peers = [r for runs in machines.values() for run in runs for r in run["results"] if "ratio" in r]
    return [g for g in goals if not any(goals_for([g], r) for r in peers)]


def page(data: dict[str, Any], chartjs: str) -> str:
    """The HTML: Chart.js, the page's script and style, and the data, all inline."""
    payload = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    template = (HERE / "page.html").read_text()
    return (template.replace("/*STYLE*/", (HERE / "page.css").read_text())
            .replace("/*CHARTJS*/", chartjs.replace("</script", "<\\/script"))
            .replace("/*PAGE*/", (HERE / "page.js").read_text())
            .replace("/*DATA*/", payload)
            .replace("<!--TITLE-->", html.escape(data["title"])))


def build(history: Path, goals_path: Path, out: Path, chartjs: Path | None = None) -> tuple[Path, list[str]]:
    """Writes the page; returns its path and the history lines skipped (file:line: why)."""
    machines, problems = results.read_histories(history)
    goals = json.loads(goals_path.read_text())["goals"]
    chartjs = chartjs or find_chartjs()
    view = [machine_view(name, runs, goals) for name, runs in machines.items()]
    data = {"title": "gfxcore benchmarks", "machines": view, "problems": problems,
            "goals_without_data": goals_without_data(machines, goals), "areas": list(results.AREAS)}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page(data, chartjs.read_text()))
    return out, problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--history", type=Path, default=results.HISTORY)
    ap.add_argument("--goals", type=Path, default=HERE / "goals.json")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--chartjs", type=Path, default=None, help="Chart.js's UMD build (default: Debian's)")
    args = ap.parse_args(argv)
    path, problems = build(args.history, args.goals, args.out, args.chartjs)
    for p in problems:
        print(f"dashboard: {p}", file=sys.stderr)
    print(f"dashboard: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

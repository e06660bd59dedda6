"""The benchmark dashboard in a real browser: Debian's chromium, driven by Playwright (PyPI),
no browser download. The page is built from the committed history, plus a second machine and
a truncated line, and must load without a console or page error, draw every series of the
history with one point per run that holds it, at the values of the JSON, list the line it
skipped, and show a point's commit when hovered. Screenshots go to build/."""

import copy
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HISTORY = ROOT / "benchmarks" / "history"
CHROMIUM = Path("/usr/bin/chromium")
PREFIX = {"k": 1e3, "M": 1e6, "G": 1e9, "T": 1e12}


@pytest.fixture(scope="module")
def chromium():
    """Installs Debian's chromium through the project's script where it is missing; skips only
    where it cannot be installed (no root), and never under CI, which must run this test."""
    pytest.importorskip("playwright")
    if not CHROMIUM.exists():
        done = subprocess.run(["bash", str(ROOT / "scripts" / "install-deps.sh"), "--browser"],
                              capture_output=True, text=True)
        if done.returncode != 0 or not CHROMIUM.exists():
            message = f"chromium could not be installed: {done.stdout[-500:]}{done.stderr[-500:]}"
            if os.environ.get("CI"):
                pytest.fail(message)
            pytest.skip(message)
    return CHROMIUM


def valid_runs(f: Path) -> list[dict]:
    runs = []
    for line in f.read_text().splitlines():
        try:
            runs.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # the truncated line the test wrote
    return runs


def expected_series(history: Path) -> dict[str, dict[str, list[float]]]:
    """Per machine, per series key, the medians the page must draw, read straight from the files."""
    out: dict[str, dict[str, list[float]]] = {}
    for f in sorted(history.glob("*.jsonl")):
        series: dict[str, list[float]] = {}
        for run in valid_runs(f):
            for r in run["results"]:
                key = json.dumps([r["area"], r["unit"], r["workload"], r["system"], r.get("isa"), r["threads"],
                                  r.get("source", "")])
                series.setdefault(key, []).append((r["ratio"] if "ratio" in r else r["repetitions"])["median"])
        out[f.stem] = series
    return out


def shown_number(text: str) -> float:
    """'1.23 M' -> 1.23e6: the table's figures read back as a reader would."""
    m = re.fullmatch(r"([0-9.e+-]+)(?: ([kMGT]))?", text.strip())
    assert m, text
    return float(m.group(1)) * PREFIX.get(m.group(2) or "", 1.0)


def make_history(tmp: Path) -> tuple[Path, str]:
    """The committed history, a second machine (a copy of the last run at about half the rates) and a
    truncated line; returns the folder and the problem line the page must list."""
    history = tmp / "history"
    shutil.copytree(HISTORY, history)
    first = sorted(history.glob("*.jsonl"))[0]
    lines = first.read_text().splitlines()
    other = json.loads(lines[-1])
    other = copy.deepcopy(other)
    other["machine"] = other["context"]["machine"] = "test-cpu-64c"
    for r in other["results"]:  # spread apart, so that a table showing the wrong one of them fails
        for k, scale in (("min", 0.45), ("median", 0.5), ("max", 0.55)):
            r["repetitions"][k] *= scale
    (history / "test-cpu-64c.jsonl").write_text(json.dumps(other) + "\n")
    with first.open("a") as f:
        f.write(lines[-1][: len(lines[-1]) // 3] + "\n")
    return history, f"{first}:{len(lines) + 1}: not JSON"


def open_page(browser, path: Path, errors: list[str]):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    return page


CHARTS_JS = """() => [...document.querySelectorAll('canvas')].map(c => {
  const chart = Chart.getChart(c);
  return {machine: c.dataset.machine, kind: c.dataset.kind,
          datasets: chart.data.datasets.filter(d => !d.isGoal).map(d => ({key: d.gfxKey, ys: d.data.map(p => p.y)})),
          goals: chart.data.datasets.filter(d => d.isGoal).length};
})"""


def test_page_in_chromium(chromium, tmp_path):
    from playwright.sync_api import sync_playwright

    history, problem = make_history(tmp_path)
    out = tmp_path / "dashboard.html"
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "dashboard" / "build.py"), "--history",
                           str(history), "--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert problem in done.stderr
    expected = expected_series(history)
    errors: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(chromium), args=["--no-sandbox"])
        try:
            page = open_page(browser, out, errors)
            charts = page.evaluate(CHARTS_JS)
            # Every series of each machine's history is drawn once, with a point per run that holds it.
            for machine, series in expected.items():
                drawn = {d["key"]: d["ys"] for c in charts if c["machine"] == machine for d in c["datasets"]}
                assert drawn == series, machine
            assert {c["machine"] for c in charts} == set(expected)
            assert sum(c["goals"] for c in charts) > 0, "the goal lines are drawn"
            assert problem in page.inner_text("#problems")
            check_latest_table(page, history)
            check_hover(page, history)
            shots = ROOT / "build"
            shots.mkdir(exist_ok=True)
            page.screenshot(path=str(shots / "dashboard-test.png"), full_page=True)
            # The page of the committed history alone, as bash scripts/bench.sh leaves it.
            real = tmp_path / "real.html"
            subprocess.run([sys.executable, str(ROOT / "benchmarks" / "dashboard" / "build.py"), "--out", str(real)],
                           check=True, capture_output=True)
            open_page(browser, real, errors).screenshot(path=str(shots / "dashboard.png"), full_page=True)
        finally:
            browser.close()
    assert errors == []


TABLE_JS = """machine => [...document.querySelectorAll(`table.latest[data-machine="${machine}"] tbody tr`)].map(
  tr => [tr.dataset.key, Object.fromEntries([...tr.querySelectorAll('td[data-field]')].map(
    td => [td.dataset.field, [td.dataset.value, td.innerText]]))])"""


def check_latest_table(page, history: Path) -> None:
    """Each machine's table holds its last run's figures: exact in data-value, to 3 digits as shown."""
    for f in sorted(history.glob("*.jsonl")):
        last = valid_runs(f)[-1]
        rows = page.evaluate(TABLE_JS, f.stem)
        assert len(rows) == len(last["results"])
        by_key = dict(rows)
        for r in last["results"]:
            key = json.dumps([r["area"], r["unit"], r["workload"], r["system"], r.get("isa"), r["threads"],
                              r.get("source", "")], separators=(",", ":"), ensure_ascii=False)
            cells = by_key[key]
            for field in ("median", "min", "max"):
                value, text = cells[field]
                assert float(value) == r["repetitions"][field]
                assert shown_number(text) == pytest.approx(r["repetitions"][field], rel=5e-3)
            if "ratio" in r:
                value, text = cells["ratio"]
                assert float(value) == r["ratio"]["median"]
                assert float(text.split("x")[0]) == pytest.approx(r["ratio"]["median"], rel=5e-3)


def check_hover(page, history: Path) -> None:
    """Hovering a point of the first chart shows its run's commit and CPU in the tooltip."""
    box = page.query_selector("canvas").bounding_box()
    point = page.evaluate("""() => {
      const chart = Chart.getChart(document.querySelector('canvas'));
      const i = chart.data.datasets.findIndex(d => !d.hidden && !d.isGoal);
      const el = chart.getDatasetMeta(i).data[0];
      const ctx = chart.data.datasets[i].data[0];
      return {x: el.x, y: el.y, run: ctx.run, machine: chart.canvas.dataset.machine};
    }""")
    page.mouse.move(box["x"] + point["x"], box["y"] + point["y"])
    page.wait_for_timeout(100)
    lines = page.evaluate("""() => {
      const t = Chart.getChart(document.querySelector('canvas')).tooltip;
      return t.opacity > 0 ? [...t.body.flatMap(b => b.lines), ...t.afterBody] : [];
    }""")
    ctx = valid_runs(history / f"{point['machine']}.jsonl")[point["run"]]["context"]
    text = "\n".join(lines)
    assert f"commit {ctx['commit'][:12]}" in text and ctx["cpu_model"] in text, text

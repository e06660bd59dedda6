"use strict";
// Draws the dashboard from the JSON that build.py put in #data: no network, no other input.
const DATA = JSON.parse(document.getElementById("data").textContent);
const PALETTE = ["#3b6ea5", "#d1495b", "#2a9d8f", "#e9a03b", "#7b5ea7", "#5c946e", "#c8553d", "#4a90b8",
                 "#8d6a9f", "#b8860b", "#2f4858", "#e07a5f", "#3d5a80", "#81b29a", "#9c6644", "#6d597a"];

// Three significant digits with an SI prefix: the page's one number format.
function si(v) {
  if (v === null || v === undefined) return "";
  const a = Math.abs(v);
  const prefixes = [[1e12, "T"], [1e9, "G"], [1e6, "M"], [1e3, "k"]];
  for (const [scale, p] of prefixes) if (a >= scale) return (v / scale).toPrecision(3) + " " + p;
  return v.toPrecision(3);
}

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  for (const c of children) e.append(c);
  return e;
}

function contextLines(ctx) {
  const v = ctx.versions || {};
  return [
    `commit ${ctx.commit.slice(0, 12)}${ctx.dirty ? ` (dirty: ${ctx.dirty_files} files changed)` : ""}` +
      (ctx.subject ? ` ${ctx.subject.slice(0, 60)}` : ""),
    `date ${ctx.date}`,
    `CPU ${ctx.cpu_model}, ${ctx.cores} cores, ISA ${ctx.isa} (supported ${ctx.supported_isa})`,
    `compiler ${ctx.compiler}, ${ctx.build_type}; load average ${ctx.load_average}`,
    `${ctx.os}; ` + Object.entries(v).map(([k, x]) => `${k} ${x}`).join(", "),
  ];
}

// A log axis labelled at 1, 2 and 5 of each decade only: Chart.js would label all nine.
function logTick(v, kind) {
  const mantissa = Math.round(v / 10 ** Math.floor(Math.log10(v)) * 1000) / 1000;
  if (![1, 2, 5].includes(mantissa)) return "";
  return kind === "ratio" ? `${v}x` : si(v);
}

function seriesDatasets(chart, machine) {
  const out = [];
  chart.datasets.forEach((d, i) => {
    const color = PALETTE[i % PALETTE.length];
    out.push({label: d.label, data: d.points, gfxKey: d.key, hidden: d.hidden, borderColor: color,
              backgroundColor: color, pointRadius: 3, borderWidth: 1.5, spanGaps: true});
    for (const g of d.goals || []) {
      out.push({label: `goal ${g.ratio}x (issue ${g.issue}): ${d.label}`, isGoal: true, hidden: d.hidden,
                data: machine.labels.map((x, run) => ({x, y: g.ratio, run, goal: g})),
                // A dash at each run marks the goal even where a machine has one run, and no line yet.
                borderColor: color, borderDash: [6, 4], borderWidth: 1.5, pointStyle: "line", pointRadius: 9,
                pointHitRadius: 4});
    }
  });
  return out;
}

function tooltip(machine, chart) {
  return {
    callbacks: {
      label(item) {
        const p = item.raw;
        if (item.dataset.isGoal) return `${item.dataset.label}${p.goal.note ? " — " + p.goal.note : ""}`;
        const what = chart.kind === "ratio" ? `${p.y.toPrecision(3)}x` : `${si(p.y)} ${p.unit}`;
        const range = chart.kind === "ratio" ? `${p.min.toPrecision(3)}-${p.max.toPrecision(3)}x`
                                             : `${si(p.min)}-${si(p.max)}`;
        return `${item.dataset.label}: ${what} (median of ${p.count}; ${range})` + (p.version ? `; ${p.version}` : "");
      },
      afterBody(items) {
        return items.length ? contextLines(machine.contexts[items[0].raw.run]) : [];
      },
    },
  };
}

function drawChart(machine, chart, box) {
  const canvas = el("canvas", {"data-machine": machine.machine, "data-area": chart.area, "data-kind": chart.kind,
                               "data-unit": chart.unit});
  box.append(canvas);
  new Chart(canvas, {
    type: "line",
    data: {labels: machine.labels, datasets: seriesDatasets(chart, machine)},
    options: {
      animation: false, responsive: true, maintainAspectRatio: false,
      interaction: {mode: "nearest", intersect: true},
      scales: {
        x: {title: {display: true, text: "run: commit"}},
        y: {type: "logarithmic", title: {display: true, text: chart.unit},
            ticks: {callback: (v) => logTick(v, chart.kind)}},
      },
      plugins: {
        // A goal line is drawn in its series' color; the legend lists the series only.
        legend: {position: "bottom", labels: {boxWidth: 10, font: {size: 10},
                                              filter: (item, data) => !data.datasets[item.datasetIndex].isGoal}},
        tooltip: tooltip(machine, chart),
      },
    },
  });
}

function latestTable(machine) {
  const head = ["area", "workload", "system", "isa", "threads", "median", "min", "max", "n", "unit",
                "ratio (gfxcore / peer)", "goal", "source"];
  const table = el("table", {class: "latest", "data-machine": machine.machine});
  table.append(el("thead", {}, el("tr", {}, ...head.map((h) => el("th", {}, h)))));
  const body = el("tbody");
  for (const r of machine.latest) {
    const s = r.repetitions;
    const tr = el("tr", {class: r.ratio ? "peer" : "own", "data-key": JSON.stringify(
      [r.area, r.unit, r.workload, r.system, r.isa ?? null, r.threads, r.source ?? ""])});
    const num = (field, v, text) => el("td", {class: "num", "data-field": field, "data-value": String(v)}, text);
    tr.append(el("td", {}, r.area), el("td", {}, r.workload), el("td", {}, r.system), el("td", {}, r.isa || ""),
              el("td", {class: "num"}, String(r.threads)),
              num("median", s.median, si(s.median)), num("min", s.min, si(s.min)), num("max", s.max, si(s.max)),
              el("td", {class: "num"}, String(s.count)), el("td", {}, r.unit));
    if (r.ratio) {
      tr.append(num("ratio", r.ratio.median, `${r.ratio.median.toPrecision(3)}x ` +
                    `(${r.ratio.min.toPrecision(3)}-${r.ratio.max.toPrecision(3)})`));
    } else {
      tr.append(el("td"));
    }
    const goal = el("td", {class: r.goal === null ? "" : (r.ratio.median >= r.goal ? "met" : "unmet")},
                    r.goal === null ? "" : `${r.goal}x`);
    tr.append(goal, el("td", {}, r.source || ""));
    body.append(tr);
  }
  table.append(body);
  return table;
}

function problems() {
  const box = document.getElementById("problems");
  if (DATA.problems.length) {
    box.append(el("div", {class: "problems"}, el("strong", {}, "History lines skipped:"),
                  el("ul", {}, ...DATA.problems.map((p) => el("li", {}, p)))));
  }
  if (DATA.goals_without_data.length) {
    const n = DATA.goals_without_data.length;
    box.append(el("details", {}, el("summary", {}, `${n} goal${n === 1 ? "" : "s"} without a measurement yet`),
                  el("ul", {}, ...DATA.goals_without_data.map((g) => el("li", {},
                    `${g.area}: ${g.workload} against ${g.peer} at ${g.threads} threads, ` +
                    `${g.ratio}x (issue ${g.issue})`)))));
  }
}

function main() {
  problems();
  const root = document.getElementById("machines");
  if (!DATA.machines.length) root.append(el("p", {}, "No runs in the history yet: bash scripts/bench.sh adds one."));
  for (const m of DATA.machines) {
    const last = m.contexts[m.contexts.length - 1];
    const section = el("section", {"data-machine": m.machine});
    section.append(el("h2", {}, `${m.machine}: ${m.labels.length} run${m.labels.length === 1 ? "" : "s"}`),
                   el("p", {class: "context"}, `Latest run: ${contextLines(last).join("; ")}`));
    for (const area of DATA.areas) {
      const charts = m.charts.filter((c) => c.area === area);
      if (!charts.length) continue;
      const grid = el("div", {class: "charts"});
      section.append(el("h3", {}, area), grid);
      for (const c of charts) {
        // Room for the legend below the plot: long labels take a row each.
        const box = el("div", {class: "chart-box", style: `height: ${250 + 17 * c.datasets.length}px`});
        const title = c.kind === "ratio" ? `${area}: same-run ratio gfxcore / peer (dashed: goals)`
                                         : `${area}: throughput, ${c.unit}`;
        grid.append(el("figure", {}, el("figcaption", {}, title), box));
        drawChart(m, c, box);
      }
    }
    section.append(el("h3", {}, `Latest run (${last.date}, ${last.commit.slice(0, 7)}${last.dirty ? ", dirty" : ""})`),
                   latestTable(m));
    root.append(section);
  }
}

main();

// The MarsTTA results board: renders the page described by window.BOARD (written by
// marstta.board.site) with plain DOM and SVG. No library, no network.
"use strict";

const B = window.BOARD;
const SVGNS = "http://www.w3.org/2000/svg";
const OUTCOME_COLOURS = B.outcome_colours;  // those of the benchmark's plots
const AGENT_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
  "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
// slip 0 -> 1: blue, cyan, yellow, red (the trajectory's colour)
const SLIP_STOPS = [[0, [40, 70, 200]], [0.25, [30, 190, 210]], [0.5, [250, 220, 40]],
  [1, [215, 25, 28]]];

// ---- small helpers -----------------------------------------------------------------
function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "text") node.textContent = v; else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
}

function svg(tag, attrs, parent) {
  const node = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (parent) parent.append(node);
  return node;
}

function num(v, digits = 2) {
  return v === null || v === undefined ? "n/a" : Number(v).toFixed(digits);
}

function slipColour(s) {
  if (s === null || s === undefined) return "#444";
  const v = Math.max(0, Math.min(1, s));
  for (let i = 1; i < SLIP_STOPS.length; i++) {
    const [a, ca] = SLIP_STOPS[i - 1];
    const [b, cb] = SLIP_STOPS[i];
    if (v <= b) {
      const t = (v - a) / (b - a);
      return `rgb(${ca.map((c, j) => Math.round(c + t * (cb[j] - c))).join(",")})`;
    }
  }
  return "rgb(215,25,28)";
}

function nav() {
  const r = B.root;
  return el("nav", {}, el("a", { href: `${r}index.html`, text: "Leaderboard" }), " · ",
    el("a", { href: `${r}failures.html`, text: "Failures" }));
}

function outcomeBadge(outcome) {
  return el("span", { class: "badge", style: `background:${OUTCOME_COLOURS[outcome] || "#444"}`,
    text: outcome.replace("_", " ") });
}

function episodeLink(e) {
  return el("a", { href: `${B.root}episodes/${e.page}.html`,
    text: `${e.agent} · ${e.difficulty} seed ${e.seed}` });
}

// ---- the map: an SVG in world metres (y up) over the map image ---------------------
class MapView {
  constructor(map, focus) {
    this.map = map;
    const [x0, x1, y0, y1] = map.extent;
    this.y1 = y1;
    this.root = svg("svg", { class: "map", "data-testid": "map" });
    this.image = svg("image", { x: 0, y: 0, width: x1 - x0, height: y1 - y0,
      preserveAspectRatio: "none" }, this.root);
    this.layers = svg("g", {}, this.root);
    this.x0 = x0;
    this.full = [0, 0, x1 - x0, y1 - y0];
    this.focus = focus && focus.length ? this.box(focus) : this.full;
    this.zoom(true);
  }
  X(x) { return x - this.x0; }
  Y(y) { return this.y1 - y; }
  box(points) {  // the points' bounding box with a 3 m margin, inside the map
    const xs = points.map((p) => this.X(p[0]));
    const ys = points.map((p) => this.Y(p[1]));
    const [, , w, h] = this.full;
    const lo = [Math.max(0, Math.min(...xs) - 3), Math.max(0, Math.min(...ys) - 3)];
    const hi = [Math.min(w, Math.max(...xs) + 3), Math.min(h, Math.max(...ys) + 3)];
    return [lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1]];
  }
  zoom(focused) {
    const v = focused ? this.focus : this.full;
    this.root.setAttribute("viewBox", v.join(" "));
    this.root.style.aspectRatio = `${v[2]} / ${v[3]}`;
    this.scale = Math.max(v[2], v[3]) / 100;  // marker size: a hundredth of the view
  }
  show(file) { this.image.setAttribute("href", `${B.root}maps/${file}`); }
  group(name) { return svg("g", { class: name }, this.layers); }
  line(g, pts, attrs) {
    return svg("polyline", { points: pts.map((p) => `${this.X(p[0])},${this.Y(p[1])}`).join(" "),
      fill: "none", "stroke-width": 0.6 * this.scale, ...attrs }, g);
  }
  dot(g, p, r, attrs, title) {
    const c = svg("circle", { cx: this.X(p[0]), cy: this.Y(p[1]), r: r * this.scale, ...attrs }, g);
    if (title) svg("title", {}, c).textContent = title;
    return c;
  }
  star(g, p, title) {
    const pts = [];
    for (let i = 0; i < 10; i++) {
      const r = (i % 2 ? 0.8 : 2) * this.scale;
      const a = Math.PI / 2 + (i * Math.PI) / 5;
      pts.push(`${this.X(p[0]) + r * Math.cos(a)},${this.Y(p[1]) - r * Math.sin(a)}`);
    }
    const s = svg("polygon", { points: pts.join(" "), fill: "white", stroke: "black",
      "stroke-width": 0.25 * this.scale }, g);
    svg("title", {}, s).textContent = title;
  }
  cross(g, p, colour, title) {
    const s = this.scale;
    const x = this.X(p[0]);
    const y = this.Y(p[1]);
    const path = svg("path", { d: `M${x - s},${y - s}L${x + s},${y + s}M${x - s},${y + s}L${x + s},${y - s}`,
      stroke: colour, "stroke-width": 0.5 * s }, g);
    svg("title", {}, path).textContent = title;
  }
}

function layerSwitch(view, map, extra) {
  const box = el("div", { class: "controls" });
  const options = [["cost", "TTA-GEP cost", map.cost_png],
    ["classes", "classes and elevation", map.classes_png]];
  for (const [value, label, file] of options) {
    const input = el("input", { type: "radio", name: "layer", value });
    if (value === "cost") input.checked = true;
    input.addEventListener("change", () => view.show(file));
    box.append(el("label", {}, input, ` ${label} `));
  }
  const whole = el("input", { type: "checkbox" });
  whole.addEventListener("change", () => view.zoom(!whole.checked));
  box.append(el("label", {}, whole, " whole map "));
  for (const e of extra || []) box.append(e);
  view.show(map.cost_png);
  return box;
}

function toggle(label, group, checked = true) {
  const input = el("input", { type: "checkbox" });
  input.checked = checked;
  group.style.display = checked ? "" : "none";
  input.addEventListener("change", () => { group.style.display = input.checked ? "" : "none"; });
  return el("label", {}, input, ` ${label} `);
}

function legendSlip() {
  const stops = SLIP_STOPS.map(([v]) => `${slipColour(v)} ${v * 100}%`).join(",");
  return el("div", { class: "legend" }, "slip 0 ",
    el("span", { class: "ramp", style: `background:linear-gradient(to right,${stops})` }), " 1");
}

// ---- pages --------------------------------------------------------------------------
function renderIndex(app) {
  app.append(nav(), el("h1", { text: "MarsTTA results board" }),
    el("p", { class: "code", text: B.code }),
    el("p", { text: `This code: marstta ${B.current.version}` +
      (B.current.commit ? ` at commit ${B.current.commit.slice(0, 10)}` : "") +
      (B.current.changes ? ` with uncommitted changes ${B.current.changes}` : "") +
      `. Results: ${B.folders.join(", ")}.` }));
  const table = el("table", { class: "leaderboard", "data-testid": "leaderboard" });
  const head = el("tr");
  const body = el("tbody");
  let order = { column: null, dir: 1 };
  B.columns.forEach(([key, label]) => {
    const th = el("th", { text: label, title: "sort" });
    th.addEventListener("click", () => {
      order = { column: key, dir: order.column === key ? -order.dir : 1 };
      fill();
    });
    head.append(th);
  });
  head.append(el("th", { text: "code" }));
  table.append(el("thead", {}, head), body);
  function fill() {
    const rows = B.rows.slice();
    if (order.column) {
      rows.sort((a, b) => {
        const [va, vb] = [a.cells[order.column][0], b.cells[order.column][0]];
        if (va === vb) return 0;
        if (va === null) return 1;
        if (vb === null) return -1;
        return (va < vb ? -1 : 1) * order.dir;
      });
    }
    body.replaceChildren();
    for (const row of rows) {
      const tr = el("tr", { id: row.id, class: row.stale || row.mixed ? "marked" : "" });
      for (const [key] of B.columns) {
        const text = row.cells[key][1];
        const td = el("td", { "data-column": key });
        if (key === "failed" && row.cells[key][0] > 0) {
          td.append(el("a", { href: `failures.html#${row.id}`, text }));
        } else td.textContent = text;
        tr.append(td);
      }
      const marks = [];
      if (row.stale) marks.push(`stale: ${row.stale} episodes of other code than this`);
      if (row.mixed) marks.push("mixed code versions");
      tr.append(el("td", { class: "mark", title: row.code, text: marks.join("; ") || "current" }));
      body.append(tr);
    }
  }
  fill();
  app.append(table, el("p", { class: "note", text: "Click a heading to sort. Success is " +
    "the share of episodes that reached the goal with its 95 % Wilson interval; times are " +
    "means with their 95 % Student-t intervals (time to goal over successes), as in " +
    "summary.md. The failed episodes link to their list." }));
  if (B.skipped.length) {
    app.append(el("h2", { text: `Skipped files (${B.skipped.length})` }),
      el("ul", {}, ...B.skipped.map(([path, why]) => el("li", { text: `${path}: ${why}` }))));
  }
  app.append(el("h2", { text: `Tasks (${B.tasks.length})` }),
    el("ul", { class: "tasks" }, ...B.tasks.map((t) =>
      el("li", {}, el("a", { href: `tasks/${t}.html`, text: t })))));
}

function rowLabel(row) {
  const c = row.cells;
  return [c.agent[0], c.perception[0], c.suite[0], c.family[0], c.difficulty[0]]
    .filter(Boolean).join(" · ");
}

function renderFailures(app) {
  app.append(nav(), el("h1", { text: "Failed episodes" }));
  const rows = Object.fromEntries(B.rows.map((r) => [r.id, r]));
  if (!B.failures.length) app.append(el("p", { text: "Every episode reached the goal." }));
  for (const group of B.failures) {
    const section = el("section", { id: group.row },
      el("h2", { text: rowLabel(rows[group.row]) }));
    for (const [outcome, reasons] of Object.entries(group.outcomes)) {
      const n = Object.values(reasons).reduce((s, v) => s + v.length, 0);
      section.append(el("h3", {}, outcomeBadge(outcome), ` ${n} episodes`));
      for (const [reason, members] of Object.entries(reasons)) {
        section.append(el("h4", { text: `last replan: ${reason} (${members.length})` }),
          el("ul", {}, ...members.map((i) => {
            const e = B.episodes[i];
            return el("li", {}, episodeLink(e),
              ` drove ${num(e.driven_m, 1)} m, ended ${num(e.left_m, 1)} m from the goal`,
              e.message ? ` — ${e.message}` : "");
          })));
      }
    }
    app.append(section);
  }
}

function stepXY(trace, step) {  // the traced position nearest ``step``
  let best = 0;
  for (let i = 0; i < trace.step.length; i++) {
    if (Math.abs(trace.step[i] - step) < Math.abs(trace.step[best] - step)) best = i;
  }
  return [trace.x[best], trace.y[best]];
}

function metrics(r) {
  const rows = [["outcome", r.outcome || r.status], ["sim time (s)", num(r.sim_time_s, 1)],
    ["time to goal (s)", num(r.time_to_goal_s, 1)], ["driven (m)", num(r.path_length_m)],
    ["reference path (m)", num(r.reference_length_m)], ["straight line (m)", num(r.straight_line_m)],
    ["left to the goal (m)", num(r.final_distance_m)], ["collisions", r.collisions],
    ["replans", r.replans], ["mean slip", num(r.mean_slip, 3)],
    ["mean sinkage (m)", num(r.mean_sinkage_m, 3)], ["max sinkage (m)", num(r.max_sinkage_m, 3)],
    ["planning time (s)", num(r.planning_time_s)], ["wall time (s)", num(r.wall_time_s)],
    ["steps", r.steps]];
  return el("table", { class: "metrics" }, ...rows.map(([k, v]) =>
    el("tr", {}, el("th", { text: k }), el("td", { text: v === undefined ? "n/a" : String(v) }))));
}

function renderEpisode(app) {
  const r = B.record;
  const spec = r.spec;
  const outcome = r.outcome || r.status;
  app.append(nav(), el("h1", {}, `${spec.agent} · ${spec.difficulty} seed ${spec.seed} · `
    + `${spec.perception} · ${B.family} `, outcomeBadge(outcome)),
  el("p", {}, el("a", { href: `../tasks/${B.task}.html`, text: "every agent on this task" }),
    " · ", el("a", { href: `../failures.html#${B.row}`, text: "this agent's failures" })),
  el("p", { class: B.stale ? "code stale" : "code",
    text: (B.stale ? "Stale: recorded by other code than this. " : "") + B.code }));
  if (r.error) app.append(el("pre", { class: "error", text: r.error }));
  if (B.missing.length) {
    app.append(el("p", { class: "missing", "data-testid": "missing",
      text: `This record predates the board's fields; missing: ${B.missing.join("; ")}.` }));
  }
  const trace = r.trace;
  const columns = el("div", { class: "columns" });
  app.append(columns);
  const left = el("div", { class: "mapcol" });
  const right = el("div", { class: "sidecol" }, metrics(r));
  columns.append(left, right);
  const events = r.replan_events || [];
  if (B.map.extent) {
    const track = trace ? trace.x.map((x, i) => [x, trace.y[i]]) : (r.trajectory || []);
    const plans = r.plans || [];
    const focus = [...track, r.start, r.goal, ...plans.flatMap((p) => p.poses)].filter(Boolean);
    const view = new MapView(B.map, focus);
    const ref = view.group("reference");
    if (B.map.reference) {
      view.line(ref, B.map.reference, { stroke: "white", "stroke-dasharray": `${view.scale} ${view.scale}` });
    }
    const planG = view.group("plans");
    const trackG = view.group("trajectory");
    if (trace) {
      for (let i = 1; i < track.length; i++) {
        view.line(trackG, [track[i - 1], track[i]], { stroke: slipColour(trace.slip[i]),
          "stroke-width": 0.9 * view.scale, "stroke-linecap": "round" });
      }
    } else view.line(trackG, track, { stroke: "#222", "stroke-width": 0.9 * view.scale });
    const marks = view.group("markers");
    if (trace) {
      for (const e of events) {
        const p = stepXY(trace, e.step);
        const text = `step ${e.step}: ${e.reason} -> ${e.result}${e.mode ? ` (${e.mode})` : ""}`
          + (e.message ? `: ${e.message}` : "");
        if (e.result === "backout") {
          view.dot(marks, p, 1.1, { fill: "#ff8c00", stroke: "black", "stroke-width": 0.2 * view.scale,
            class: "backout" }, `back-out, ${text}`);
        } else if (e.result === "failed") view.cross(marks, p, "#d7191c", `failed plan, ${text}`);
        else {
          view.dot(marks, p, e.result === "new" ? 0.7 : 0.45, { fill: e.result === "new" ? "#00e5ff" : "#bbb",
            stroke: "black", "stroke-width": 0.15 * view.scale, class: "replan" }, `replan, ${text}`);
        }
      }
      for (const s of r.collision_steps || []) view.cross(marks, stepXY(trace, s), "black", `collision at step ${s}`);
    }
    if (r.start) view.dot(marks, r.start, 1.2, { fill: "white", stroke: "black", "stroke-width": 0.3 * view.scale }, "start");
    if (r.goal) view.star(marks, r.goal, "goal");
    if (track.length) {
      view.dot(marks, track[track.length - 1], 1.0, { fill: OUTCOME_COLOURS[outcome] || "#444",
        stroke: "white", "stroke-width": 0.3 * view.scale, class: "end" }, `end: ${outcome}`);
    }
    const cursor = view.dot(marks, track[0] || [0, 0], 0.9, { fill: "none", stroke: "magenta",
      "stroke-width": 0.4 * view.scale, class: "cursor" }, "");
    cursor.style.display = "none";
    const controls = [toggle("reference path", ref, Boolean(B.map.reference)),
      toggle("trajectory", trackG), toggle("markers", marks)];
    const slider = el("input", { type: "range", min: 0, max: Math.max(0, plans.length - 1), value: 0,
      "data-testid": "plan-slider" });
    const label = el("span", { class: "planlabel" });
    const all = el("input", { type: "checkbox" });
    function drawPlans() {
      planG.replaceChildren();
      if (!plans.length) { label.textContent = "no adopted plan recorded"; return; }
      const k = Number(slider.value);
      plans.forEach((p, i) => {
        if (i !== k && !all.checked) return;
        const back = events.some((e) => e.step === p.step && e.result === "backout");
        view.line(planG, p.poses, { stroke: i === k ? "#00e5ff" : "rgba(0,229,255,0.4)",
          "stroke-width": (i === k ? 0.7 : 0.4) * view.scale,
          "stroke-dasharray": back ? `${view.scale} ${0.6 * view.scale}` : "none" });
      });
      const p = plans[k];
      const e = events.find((v) => v.step === p.step && (v.result === "new" || v.result === "backout"));
      label.textContent = ` plan ${k + 1} of ${plans.length}, step ${p.step}` +
        (e ? `: ${e.reason}, ${e.result === "backout" ? "back-out" : e.mode}` : "");
      if (trace && moved) {  // where the rover was when it adopted the plan
        const [x, y] = stepXY(trace, p.step);
        cursor.setAttribute("cx", view.X(x));
        cursor.setAttribute("cy", view.Y(y));
        cursor.style.display = "";
      }
    }
    let moved = false;
    slider.addEventListener("input", () => { moved = true; drawPlans(); });
    all.addEventListener("change", drawPlans);
    drawPlans();
    left.append(layerSwitch(view, B.map, controls), view.root,
      el("div", { class: "controls" }, "adopted plans ", slider, label,
        el("label", {}, all, " all plans")), legendSlip(),
      el("p", { class: "note", text: "Start: white disc; goal: star; reference path: white dashes; " +
        "adopted plan: cyan (back-outs dashed); replans: cyan (new) or grey (kept) dots, failed " +
        "plans red crosses, back-outs orange, collisions black crosses; end: the outcome's colour." }));
    if (trace) right.append(timeline(trace, events, view, cursor));
  } else {
    left.append(el("p", { class: "missing", text: B.map.note }));
    if (trace) right.append(timeline(trace, events, null, null));
  }
  if (B.map.note && B.map.extent) left.prepend(el("p", { class: "missing", text: B.map.note }));
  if (B.perceived) app.append(perceivedPanel());
  app.append(replanTable(events, trace ? trace.dt_s : null));
}

const CHANNELS = [["speed", "speed (m/s)", 1], ["slip", "slip", 1], ["sinkage", "sinkage (mm)", 1000],
  ["roll", "roll (deg)", 180 / Math.PI], ["pitch", "pitch (deg)", 180 / Math.PI],
  ["cross_track", "cross-track error (m)", 1]];

function timeline(trace, events, view, cursor) {
  const box = el("div", { class: "timeline", "data-testid": "timeline" }, el("h2", { text: "Timeline" }));
  const t = trace.step.map((s) => s * trace.dt_s);
  const tmax = Math.max(t[t.length - 1] || 1, 1e-6);
  const W = 600;
  const H = 70;
  const readouts = [];
  const cursors = [];
  for (const [name, label, factor] of CHANNELS) {
    const values = (trace[name] || []).map((v) => (v === null ? null : v * factor));
    const finite = values.filter((v) => v !== null);
    const plot = svg("svg", { viewBox: `0 0 ${W} ${H}`, class: "channel", "data-channel": name });
    const lo = finite.length ? Math.min(0, ...finite) : 0;
    const hi = finite.length ? Math.max(...finite, lo + 1e-6) : 1;
    const X = (v) => (v / tmax) * W;
    const Y = (v) => H - 4 - ((v - lo) / (hi - lo)) * (H - 8);
    for (const e of events) {
      svg("line", { x1: X(e.step * trace.dt_s), x2: X(e.step * trace.dt_s), y1: 0, y2: H,
        stroke: e.result === "backout" ? "#ff8c00" : "#9ad", "stroke-width": 1 }, plot);
    }
    if (lo < 0 && hi > 0) svg("line", { x1: 0, x2: W, y1: Y(0), y2: Y(0), stroke: "#ccc" }, plot);
    let run = [];
    const flush = () => {
      if (run.length) svg("polyline", { points: run.join(" "), fill: "none", stroke: "#224", "stroke-width": 1.3 }, plot);
      run = [];
    };
    values.forEach((v, i) => { if (v === null) flush(); else run.push(`${X(t[i])},${Y(v)}`); });
    flush();
    const c = svg("line", { y1: 0, y2: H, stroke: "magenta", "stroke-width": 1 }, plot);
    c.style.display = "none";
    cursors.push(c);
    const readout = el("span", { class: "readout" });
    readouts.push([readout, values]);
    box.append(el("div", { class: "channelrow" },
      el("div", { class: "channellabel" }, el("div", { text: label }),
        el("div", { class: "range", text: finite.length ? `${num(lo)} … ${num(hi)}` : "not recorded" }), readout),
      plot));
    plot.addEventListener("mousemove", (ev) => {
      const rect = plot.getBoundingClientRect();
      const time = ((ev.clientX - rect.left) / rect.width) * tmax;
      let i = 0;
      while (i < t.length - 1 && t[i + 1] <= time) i++;
      for (const line of cursors) {
        line.setAttribute("x1", X(t[i])); line.setAttribute("x2", X(t[i])); line.style.display = "";
      }
      for (const [span, vals] of readouts) span.textContent = ` ${num(vals[i], 3)} at ${num(t[i], 1)} s`;
      if (view && cursor) {
        cursor.setAttribute("cx", view.X(trace.x[i]));
        cursor.setAttribute("cy", view.Y(trace.y[i]));
        cursor.style.display = "";
      }
    });
  }
  box.append(el("p", { class: "note", text: "Time in simulated seconds; vertical lines: replans " +
    "(orange: back-outs). Move the pointer over a plot to read it and to see the rover on the map." }));
  return box;
}

function perceivedPanel() {
  const p = B.perceived;
  const box = el("div", { class: "perceived" }, el("h2", { text: "Navcam map at the end beside the truth" }));
  if (!p.files) { box.append(el("p", { class: "missing", text: p.note })); return box; }
  const row = el("div", { class: "columns" });
  const panes = [["truth: TTA-GEP cost", B.map.cost_png, B.map.extent, true]];
  panes.push(["perceived: TTA-GEP cost (grey unknown)", p.files.cost, p.extent, false]);
  if (p.files.classes) panes.push(["perceived: classes (grey unlabelled)", p.files.classes, p.extent, false]);
  for (const [title, file, extent] of panes) {
    if (!file) continue;
    const view = new MapView({ extent }, null);
    view.show(file);
    const tr = B.record.trace;
    if (tr) view.line(view.group("trajectory"), tr.x.map((x, i) => [x, tr.y[i]]), { stroke: "magenta" });
    row.append(el("figure", {}, view.root, el("figcaption", { text: title })));
  }
  box.append(row);
  return box;
}

function replanTable(events, dt) {
  const box = el("div", {}, el("h2", { text: "Replan record" }));
  if (!events.length) {
    box.append(el("p", { text: B.record.replan_events ? "No replan." : "This agent keeps no replan record." }));
    return box;
  }
  const cols = ["step", "time (s)", "reason", "result", "mode", "length (m)", "cusps", "expansions",
    "search (s)", "message"];
  const table = el("table", { class: "replans" }, el("tr", {}, ...cols.map((c) => el("th", { text: c }))));
  for (const e of events) {
    table.append(el("tr", { class: e.result }, ...[e.step, dt ? num(e.step * dt, 1) : "", e.reason,
      e.result, e.mode, num(e.length_m, 1), e.cusps, e.expansions, num(e.time_s, 3),
      e.message].map((v) => el("td", { text: v === undefined || v === null ? "" : String(v) }))));
  }
  box.append(table);
  return box;
}

function renderTask(app) {
  app.append(nav(), el("h1", { text: `Task ${B.task}` }),
    el("p", { text: `${B.suite ? `suite ${B.suite}, ` : ""}${B.family} tasks; every agent's ` +
      "trajectory over one map." }));
  const cols = el("div", { class: "columns" });
  app.append(cols);
  const left = el("div", { class: "mapcol" });
  const legend = el("ul", { class: "agents" });
  cols.append(left, legend);
  B.episodes.forEach((e, i) => {
    legend.append(el("li", {}, el("span", { class: "swatch", style: `background:${AGENT_COLOURS[i % 10]}` }),
      " ", episodeLink(e), " ", outcomeBadge(e.outcome),
      ` drove ${num(e.driven_m, 1)} m, ended ${num(e.left_m, 1)} m from the goal`));
  });
  if (!B.map.extent) { left.append(el("p", { class: "missing", text: B.map.note })); return; }
  const tracks = B.episodes.map((e) => e.track.x.map((x, j) => [x, e.track.y[j]]));
  const view = new MapView(B.map, [...tracks.flat(), B.start, B.goal].filter(Boolean));
  const ref = view.group("reference");
  if (B.map.reference) view.line(ref, B.map.reference, { stroke: "white", "stroke-dasharray": `${view.scale} ${view.scale}` });
  const g = view.group("trajectory");
  tracks.forEach((t, i) => {
    // the first agents' lines widest, so that a track another agent repeats shows beside it
    const width = (0.6 + (0.5 * (tracks.length - i)) / tracks.length) * view.scale;
    const line = view.line(g, t, { stroke: AGENT_COLOURS[i % 10], "stroke-width": width });
    svg("title", {}, line).textContent = `${B.episodes[i].agent}: ${B.episodes[i].outcome}`;
    if (t.length) view.dot(g, t[t.length - 1], 0.8, { fill: OUTCOME_COLOURS[B.episodes[i].outcome], stroke: "white",
      "stroke-width": 0.3 * view.scale, class: "end" }, `${B.episodes[i].agent}: ${B.episodes[i].outcome}`);
  });
  if (B.start) view.dot(g, B.start, 1.2, { fill: "white", stroke: "black", "stroke-width": 0.3 * view.scale }, "start");
  if (B.goal) view.star(g, B.goal, "goal");
  if (B.map.note) left.append(el("p", { class: "missing", text: B.map.note }));
  left.append(layerSwitch(view, B.map, [toggle("reference path", ref, Boolean(B.map.reference))]), view.root);
}

const app = document.getElementById("app");
({ index: renderIndex, failures: renderFailures, episode: renderEpisode, task: renderTask })[B.kind](app);

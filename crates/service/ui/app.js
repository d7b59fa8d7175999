// accrete dashboard: plain JavaScript, no build step and no libraries, served from the
// binary. Pages (by URL hash): #/ sweeps, #/sweeps/ID a sweep and its outcome map,
// #/runs/ID a run, #/submit the submit form. Pages poll the API every POLL_MS while open.
"use strict";

const POLL_MS = 2000;
const TOKEN_KEY = "accrete-token";
// The figures' vocabulary (axis labels, class colours, viridis), read once from
// /api/v1/vocabulary before the first page is drawn (see loadVocabulary).
const META = { palette: [], fallback: [], viridis: [[0, 0, 0], [0, 0, 0]], axisLabels: {} };

let page = { timer: null, alive: true };

// ---- small helpers -------------------------------------------------------------------

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(e.dataset, v);
    else e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

function svgEl(tag, attrs, ...children) {
  const e = document.createElementNS("http://www.w3.org/2000/svg", tag);
  for (const [k, v] of Object.entries(attrs || {})) if (v !== null && v !== undefined) e.setAttribute(k, v);
  for (const c of children.flat()) if (c !== null && c !== undefined) e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return e;
}

function token() { return sessionStorage.getItem(TOKEN_KEY) || ""; }

async function api(path, options) {
  const opts = Object.assign({ headers: {} }, options || {});
  if (opts.method && opts.method !== "GET" && token()) opts.headers["Authorization"] = "Bearer " + token();
  if (opts.json !== undefined) {
    opts.headers["Content-Type"] = "application/json";
    opts.body = JSON.stringify(opts.json);
  }
  let r;
  try {
    r = await fetch(path, opts);
  } catch (e) {
    return { status: 0, body: { error: "network", message: "the server cannot be reached: " + e.message } };
  }
  let body = null;
  try { body = await r.json(); } catch (_) { body = null; }
  return { status: r.status, body };
}

function fmt(x, digits) {
  if (x === null || x === undefined || (typeof x === "number" && !isFinite(x))) return "–";
  if (typeof x !== "number") return String(x);
  const a = Math.abs(x);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return x.toExponential(2);
  return String(Number(x.toPrecision(digits || 4)));
}

function duration(s) {
  if (s === null || s === undefined) return "–";
  if (s < 1) return "< 1 s";
  if (s < 90) return Math.round(s) + " s";
  if (s < 5400) return Math.round(s / 60) + " min";
  return (s / 3600).toFixed(1) + " h";
}

function localTime(iso) { return iso ? new Date(iso).toLocaleString() : "–"; }

function progressBar(fraction) {
  const pct = Math.round(100 * Math.max(0, Math.min(1, fraction || 0)));
  return el("span", { class: "progress-wrap", dataset: { progress: String(fraction) } },
    el("span", { class: "progress", role: "progressbar", "aria-valuenow": pct, "aria-valuemin": 0, "aria-valuemax": 100 },
      el("span", { style: "width:" + pct + "%" })),
    el("span", { class: "progress-label" }, pct + " %"));
}

function badge(status) { return el("span", { class: "badge " + status }, status); }

// Units of the evidence's fields (SI, as in result.json); fractions and counts have none.
const EVIDENCE_UNITS = {
  total_mass: "kg", relative_speed: "m/s", normal_speed: "m/s", impact_speed: "m/s", gap: "m",
  interaction_range: "m", parent_gap: "m", parent_relative_speed: "m/s", separation: "m",
  relative_velocity: "m/s", pull_speed: "m/s", duration: "s", separation_speed: "m/s",
};

// An evidence value in words: numbers with their unit, yes/no, vectors as a list, nested
// objects (the parts, the test pull) as a small table rather than raw JSON.
function evidenceValue(key, v) {
  const unit = EVIDENCE_UNITS[key] ? " " + EVIDENCE_UNITS[key] : "";
  if (v === null || v === undefined) return "–";
  if (typeof v === "boolean") return v ? "yes" : "no";
  if (Array.isArray(v)) return "(" + v.map(x => (typeof x === "number" ? fmt(x, 4) : String(x))).join(", ") + ")" + unit;
  if (typeof v === "object") {
    return el("table", { class: "nested" }, el("tbody", {}, Object.entries(v).map(([k, x]) =>
      el("tr", {}, el("th", {}, k.replace(/_/g, " ")), el("td", { class: "num" }, evidenceValue(k, x))))));
  }
  return (typeof v === "number" ? fmt(v, 6) : String(v)) + unit;
}

function plural(n, word) { return n + " " + word + (n === 1 ? "" : "s"); }

// "9 runs: 8 succeeded, 1 failed".
function counts(total, c) {
  return el("span", { class: "counts" }, plural(total, "run") + ": ",
    ["pending", "running", "succeeded", "failed", "cancelled"].filter(k => c[k] > 0).map(k => el("span", {}, c[k] + " " + k)));
}

function message(box, ok, text) {
  box.replaceChildren(el("div", { class: "message " + (ok ? "ok" : "error") }, text));
}

function errorText(r) {
  if (r.status === 401) return "Refused: this action needs the service's token (enter it at the top right).";
  const b = r.body || {};
  return (b.message || ("HTTP " + r.status)) + (b.error ? " (" + b.error + ")" : "");
}

function axisLabel(name) { return META.axisLabels[name] || name; }

// ---- colours (same rules as crates/output/src/outcome_map/palette.rs) ----------------

// Fill META from the server's vocabulary; without it the page is drawn in grey with
// plain axis names (and says so).
async function loadVocabulary() {
  const r = await api("/api/v1/vocabulary");
  if (r.status !== 200 || !r.body) return false;
  const v = r.body;
  META.palette = v.classes.concat(v.states);
  META.fallback = v.fallback;
  META.viridis = v.viridis;
  META.axisLabels = Object.fromEntries(v.axes.map(a => [a.name, a.axis_label]));
  return true;
}

function classStyle(cls) { return META.palette.find(s => s.key === cls) || null; }

function classColour(cls) {
  const s = classStyle(cls);
  if (s) return s.colour;
  let sum = 0;
  for (const ch of new TextEncoder().encode(cls)) sum += ch;
  return META.fallback.length ? META.fallback[sum % META.fallback.length] : "#cccccc";
}

function stateColour(key) { const s = META.palette.find(p => p.key === key); return s ? s.colour : "#cccccc"; }

function viridis(t) {
  t = isFinite(t) ? Math.max(0, Math.min(1, t)) : 0;
  const V = META.viridis;
  const x = t * (V.length - 1), k = Math.min(Math.floor(x), V.length - 2), f = x - k;
  const c = V[k].map((a, i) => Math.round(a + f * (V[k + 1][i] - a)));
  return "rgb(" + c.join(",") + ")";
}

const MEASURES = {
  class: { label: "outcome class" },
  q: { label: "Q = E_kin(end) / E_kin(start)", get: c => c.q, log: true },
  density: { label: "largest remnant density [kg/m³]", get: c => c.largest_remnant_density },
  m1: { label: "M₁/M (largest remnant mass fraction)", get: c => c.largest_remnant_mass_fraction, range: [0, 1] },
};

// ---- routing -------------------------------------------------------------------------

function route() {
  clearTimeout(page.timer);
  page.alive = false;
  page = { timer: null, alive: true };
  hideTooltip();
  const main = document.getElementById("main");
  const hash = location.hash || "#/";
  let m;
  if ((m = hash.match(/^#\/sweeps\/(\d+)/))) sweepPage(main, Number(m[1]), page);
  else if ((m = hash.match(/^#\/runs\/(\d+)/))) runPage(main, Number(m[1]), page);
  else if (hash.startsWith("#/submit")) submitPage(main);
  else sweepsPage(main, page);
}

function poll(p, fn) {
  const tick = async () => {
    if (!p.alive) return;
    try { await fn(); } catch (e) { console.error(e); }
    if (p.alive) p.timer = setTimeout(tick, POLL_MS);
  };
  tick();
}

// ---- sweeps list ---------------------------------------------------------------------

function sweepsPage(main, p) {
  const body = el("tbody", { id: "sweeps-body" });
  const note = el("div");
  main.replaceChildren(el("h1", {}, "Sweeps"), note,
    el("table", { id: "sweeps" },
      el("thead", {}, el("tr", {}, ["id", "name", "status", "progress", "ETA", "runs", "created"].map(h => el("th", {}, h)))),
      body));
  poll(p, async () => {
    const r = await api("/api/v1/sweeps?limit=100");
    if (r.status !== 200) return message(note, false, errorText(r));
    note.replaceChildren();
    const sweeps = r.body.sweeps;
    if (!sweeps.length) {
      body.replaceChildren(el("tr", {}, el("td", { colspan: 7, class: "muted" }, "No sweeps yet. ", el("a", { href: "#/submit" }, "Submit one."))));
      return;
    }
    body.replaceChildren(...sweeps.map(s => el("tr", { dataset: { sweep: s.id } },
      el("td", {}, s.id),
      el("td", {}, el("a", { href: "#/sweeps/" + s.id }, s.name)),
      el("td", {}, badge(s.status)),
      el("td", {}, progressBar(s.progress)),
      el("td", {}, s.status === "running" || s.status === "queued" ? duration(s.eta_seconds) : "–"),
      el("td", {}, counts(s.runs, s.counts)),
      el("td", {}, localTime(s.created_at)))));
  });
}

// ---- one sweep: header, actions, outcome map, runs -----------------------------------

function sweepPage(main, id, p) {
  const head = el("div", { class: "card", id: "sweep-head" }, "Loading…");
  const actionsMsg = el("div", { id: "action-message" });
  const controls = el("div", { class: "controls", id: "map-controls" });
  const mapBox = el("div", { id: "map" });
  const legend = el("div", { class: "legend", id: "legend" });
  const links = el("div", { class: "muted", id: "figure-links" });
  const runsBody = el("tbody", { id: "runs-body" });
  const view = { x: null, y: null, fixed: {}, colour: "class", axes: null, lastMap: "" };

  const act = async (path, done) => {
    const r = await api(path, { method: "POST" });
    if (r.status === 200) message(actionsMsg, true, done(r.body));
    else message(actionsMsg, false, errorText(r));
    refresh();
  };
  const actions = el("div", {},
    el("button", { class: "danger", id: "cancel-sweep", onclick: () => act("/api/v1/sweeps/" + id + "/cancel", b => "Cancelled " + b.cancelled + " pending run(s); " + b.stopping + " running run(s) asked to stop.") }, "Cancel sweep"), " ",
    el("button", { id: "retry-failed", onclick: () => act("/api/v1/sweeps/" + id + "/retry-failed", b => "Re-queued " + b.requeued + " failed run(s).") }, "Retry failed runs"));

  main.replaceChildren(el("h1", { id: "sweep-title" }, "Sweep " + id), head, actions, actionsMsg,
    el("h2", {}, "Outcome map"), controls, el("div", { class: "map-wrap" }, mapBox, legend), links,
    el("h2", {}, "Runs"),
    el("table", { id: "runs" }, el("thead", {}, el("tr", {}, ["run", "point", "state", "attempts", "progress", "class", "Q", "error", ""].map(h => el("th", {}, h)))), runsBody));

  const mapQuery = () => {
    const q = new URLSearchParams();
    if (view.x) q.set("x", view.x);
    if (view.y) q.set("y", view.y);
    for (const [k, v] of Object.entries(view.fixed)) if (k !== view.x && k !== view.y) q.set(k, v);
    return q.toString();
  };

  const buildControls = () => {
    const axes = view.axes;
    const names = axes.map(a => a.name);
    const select = (id, value, options, onchange) => {
      const s = el("select", { id, onchange: e => { onchange(e.target.value); buildControls(); refresh(); } },
        options.map(([v, label]) => el("option", { value: v, selected: v === value }, label)));
      return s;
    };
    const parts = [
      el("label", {}, "x axis", select("map-x", view.x, names.map(n => [n, axisLabel(n)]), v => { if (v === view.y) view.y = view.x; view.x = v; })),
      el("label", {}, "y axis", select("map-y", view.y || "", [["", "(none)"]].concat(names.filter(n => n !== view.x).map(n => [n, axisLabel(n)])), v => { view.y = v || null; })),
    ];
    for (const a of axes) {
      if (a.name === view.x || a.name === view.y) continue;
      if (view.fixed[a.name] === undefined) view.fixed[a.name] = String(a.values[0]);
      parts.push(el("label", {}, axisLabel(a.name) + " fixed at",
        select("fix-" + a.name, view.fixed[a.name], a.values.map(v => [String(v), fmt(v, 6)]), v => { view.fixed[a.name] = v; })));
    }
    parts.push(el("label", {}, "colour by", select("map-colour", view.colour, Object.entries(MEASURES).map(([k, m]) => [k, m.label]), v => { view.colour = v; view.lastMap = ""; })));
    controls.replaceChildren(...parts);
  };

  const refresh = async () => {
    const [s, runs] = await Promise.all([api("/api/v1/sweeps/" + id), api("/api/v1/sweeps/" + id + "/runs?limit=1000")]);
    if (s.status !== 200) { head.replaceChildren(errorText(s)); return; }
    const sw = s.body;
    document.getElementById("sweep-title").textContent = "Sweep " + id + ": " + sw.name;
    // Only the actions that can do something: cancel while runs are left, retry failed runs.
    document.getElementById("cancel-sweep").hidden = sw.counts.pending + sw.counts.running === 0 || !!sw.cancelled_at;
    document.getElementById("retry-failed").hidden = sw.counts.failed === 0;
    head.replaceChildren(
      el("div", {}, badge(sw.status), " ", progressBar(sw.progress), " ",
        el("span", { class: "muted" }, sw.status === "running" || sw.status === "queued" ? "ETA " + duration(sw.eta_seconds) : "elapsed " + duration(sw.elapsed_seconds))),
      el("div", {}, counts(sw.runs, sw.counts)),
      el("div", { class: "muted" }, "created " + localTime(sw.created_at) + (sw.base && sw.base.name ? " · base scenario " + sw.base.name : "")));
    if (!view.axes) {
      view.axes = sw.axes;
      view.x = sw.axes[0] ? sw.axes[0].name : null;
      view.y = sw.axes[1] ? sw.axes[1].name : null;
      buildControls();
    }
    if (view.x) {
      const q = mapQuery();
      const m = await api("/api/v1/sweeps/" + id + "/outcomes?" + q);
      if (m.status === 200) {
        const key = JSON.stringify(m.body) + view.colour;
        if (key !== view.lastMap) { view.lastMap = key; drawMap(mapBox, legend, m.body, view.colour); }
      } else message(mapBox, false, errorText(m));
      // The figures are coloured as the page is (`colour` takes the same names).
      const fq = q + (q ? "&" : "") + "colour=" + encodeURIComponent(view.colour);
      links.replaceChildren("Figure of this map: ",
        el("a", { href: "/api/v1/sweeps/" + id + "/outcomes.svg?" + fq, id: "figure-svg" }, "SVG"), " · ",
        el("a", { href: "/api/v1/sweeps/" + id + "/outcomes.png?" + fq, id: "figure-png" }, "PNG"), " · ",
        el("a", { href: "/api/v1/sweeps/" + id + "/outcomes?format=csv&" + q }, "CSV"));
    }
    if (runs.status === 200) {
      const rows = runs.body.runs.map(r => runRow(r, refresh, actionsMsg));
      if (runs.body.next_after) rows.push(el("tr", {}, el("td", { colspan: 9, class: "muted" }, "The first 1000 runs are listed; every point is in the outcome map and its CSV.")));
      runsBody.replaceChildren(...rows);
    }
  };
  poll(p, refresh);
}

function runRow(r, refresh, box) {
  const retry = (r.state === "failed" || r.state === "cancelled")
    ? el("button", { class: "retry-run", onclick: async () => {
      const x = await api("/api/v1/runs/" + r.id + "/retry", { method: "POST" });
      if (x.status === 200) message(box, true, "Run " + r.id + " re-queued."); else message(box, false, errorText(x));
      refresh();
    } }, "Retry") : null;
  const params = Object.entries(r.params || {}).map(([k, v]) => k + " = " + fmt(v, 6)).join(", ");
  return el("tr", { dataset: { run: r.id } },
    el("td", {}, el("a", { href: "#/runs/" + r.id }, r.id)),
    el("td", {}, params),
    el("td", {}, badge(r.state), r.reused ? el("span", { class: "muted" }, " reused") : null),
    el("td", { class: "num" }, r.attempt + " / " + r.max_attempts),
    el("td", {}, progressBar(r.progress)),
    el("td", {}, r.result ? r.result.class : "–"),
    el("td", { class: "num" }, r.result ? fmt(r.result.q) : "–"),
    el("td", {}, r.error ? r.error.kind + ": " + r.error.message : ""),
    el("td", {}, retry));
}

// ---- the outcome map -----------------------------------------------------------------

function cellColour(c, colour, scale) {
  if (c.state === "failed") return stateColour("failed");
  if (c.state !== "succeeded") return stateColour("pending");
  if (colour === "class") return c.class ? classColour(c.class) : stateColour("pending");
  const v = MEASURES[colour].get(c);
  if (v === null || v === undefined || !isFinite(v)) return "#ffffff";
  return viridis(scale(v));
}

function drawMap(box, legend, map, colour) {
  hideTooltip(); // the hovered cell is about to be replaced
  const xs = map.x.values, ys = map.y ? map.y.values : [null];
  const cellW = Math.max(18, Math.min(96, Math.floor(720 / xs.length)));
  const cellH = Math.max(18, Math.min(96, Math.floor(480 / ys.length)));
  const left = map.y ? 92 : 20, top = 10, bottom = 58;
  const width = left + cellW * xs.length + 20, height = top + cellH * ys.length + bottom;
  const svg = svgEl("svg", { width, height, viewBox: "0 0 " + width + " " + height, role: "img", "aria-label": "outcome map" });

  // Continuous colourings share one scale over the cells shown.
  let scale = () => 0, lo = null, hi = null;
  if (colour !== "class") {
    const m = MEASURES[colour];
    const vals = map.cells.filter(c => c.state === "succeeded").map(m.get).filter(v => v !== null && isFinite(v) && (!m.log || v > 0));
    [lo, hi] = m.range || [Math.min(...vals), Math.max(...vals)];
    if (m.log) { lo = Math.log10(lo); hi = Math.log10(hi); }
    const span = hi > lo ? hi - lo : 1;
    scale = v => ((m.log ? Math.log10(v) : v) - lo) / span;
  }
  // A refined map: a point of a coarser level stands for the cell around it along the
  // refined axes (along another it keeps its own value's width); finer points are drawn
  // over it (coarse first), as in the figures (outcomes.svg).
  const level = map.refine ? map.refine.level : 0;
  const refinedAxis = a => !!(a && map.refine && map.refine.axes.includes(a.name));
  const span = (c, a) => refinedAxis(a) ? 2 ** Math.max(0, level - (c.level || 0)) : 1;
  const area = c => span(c, map.x) * span(c, map.y);
  const cells = [...map.cells].sort((a, b) => area(b) - area(a));
  for (const c of cells) {
    const ix = c.ix, iy = map.y ? c.iy : 0, kx = span(c, map.x), ky = span(c, map.y);
    const x0 = Math.max(left, left + (ix + 0.5 - kx / 2) * cellW), x1 = Math.min(left + xs.length * cellW, left + (ix + 0.5 + kx / 2) * cellW);
    const y0 = Math.max(top, top + (ys.length - 1 - iy + 0.5 - (map.y ? ky / 2 : 0.5)) * cellH);
    const y1 = Math.min(top + ys.length * cellH, top + (ys.length - 1 - iy + 0.5 + (map.y ? ky / 2 : 0.5)) * cellH);
    const x = left + ix * cellW, y = top + (ys.length - 1 - iy) * cellH;
    const rect = svgEl("rect", { x: x0 + 1, y: y0 + 1, width: x1 - x0 - 2, height: y1 - y0 - 2, class: "cell",
      fill: cellColour(c, colour, scale), "data-run": c.run_id, "data-class": c.class || c.state, "data-state": c.state });
    rect.addEventListener("mousemove", e => showTooltip(e, c, map));
    rect.addEventListener("mouseleave", hideTooltip);
    rect.addEventListener("click", () => { location.hash = "#/runs/" + c.run_id; });
    svg.append(rect);
    const cx = x + cellW / 2, cy = y + cellH / 2, r = Math.max(3, Math.min(cellW, cellH) / 6);
    if (c.state === "failed") {
      svg.append(svgEl("path", { d: `M${cx - r},${cy - r}L${cx + r},${cy + r}M${cx - r},${cy + r}L${cx + r},${cy - r}`, stroke: "#fff", "stroke-width": 3, "pointer-events": "none" }));
    } else if (c.settled === false) {
      svg.append(svgEl("circle", { cx, cy, r, fill: "#fff", stroke: "#000", "stroke-width": 2, "pointer-events": "none", class: "unsettled" }));
    }
  }
  // Boundaries between classes (refined maps), in index space.
  const at = p => [left + (p[0] + 0.5) * cellW, top + (ys.length - 1 - p[1] + 0.5) * cellH];
  for (const b of map.boundaries || []) {
    const [a, z] = [at(b.index_from), at(b.index_to)];
    svg.append(svgEl("path", { d: `M${a[0]},${a[1]}L${z[0]},${z[1]}`, stroke: "#000", "stroke-width": 3, "pointer-events": "none", class: "boundary" }));
  }
  // Axis ticks and titles; a refined map labels its initial grid's values.
  const step = (n, axis) => map.refine && map.refine.axes.includes(axis.name) ? 2 ** level : Math.max(1, Math.ceil(n / 12));
  xs.forEach((v, i) => { if (i % step(xs.length, map.x) === 0) svg.append(svgEl("text", { x: left + (i + 0.5) * cellW, y: top + ys.length * cellH + 16, "text-anchor": "middle", "font-size": 12 }, fmt(v))); });
  svg.append(svgEl("text", { x: left + xs.length * cellW / 2, y: height - 12, "text-anchor": "middle", "font-size": 13 }, axisLabel(map.x.name)));
  if (map.y) {
    ys.forEach((v, i) => { if (i % step(ys.length, map.y) === 0) svg.append(svgEl("text", { x: left - 6, y: top + (ys.length - 1 - i + 0.5) * cellH + 4, "text-anchor": "end", "font-size": 12 }, fmt(v))); });
    const my = top + ys.length * cellH / 2;
    svg.append(svgEl("text", { x: 14, y: my, transform: `rotate(-90 14 ${my})`, "text-anchor": "middle", "font-size": 13 }, axisLabel(map.y.name)));
  }
  box.replaceChildren(svg);

  // Legend: classes present (palette order), or the colour scale.
  const items = [];
  if (colour === "class") {
    const seen = new Map();
    for (const c of map.cells) {
      let key, label, col;
      if (c.state === "failed") { key = "failed"; label = "failed"; col = stateColour("failed"); }
      else if (c.state !== "succeeded" || !c.class) { key = "pending"; label = META.palette.find(s => s.key === "pending")?.label || "not computed"; col = stateColour("pending"); }
      else { const s = classStyle(c.class); key = s ? s.key : c.class; label = s ? s.label : c.class.replace(/_/g, " "); col = classColour(c.class); }
      if (!seen.has(key)) seen.set(key, [label, col]);
    }
    const order = k => { const i = META.palette.findIndex(s => s.key === k); return i < 0 ? 99 : i; };
    for (const [k, [label, col]] of [...seen.entries()].sort((a, b) => order(a[0]) - order(b[0]))) {
      items.push(el("div", { dataset: { legend: k } }, el("span", { class: "swatch", style: "background:" + col }), label));
    }
  } else {
    const m = MEASURES[colour];
    const stops = META.viridis.map((c, i) => `rgb(${c.join(",")}) ${(100 * i / (META.viridis.length - 1)).toFixed(0)}%`).join(",");
    const show = v => fmt(m.log ? Math.pow(10, v) : v);
    items.push(el("div", {}, m.label));
    items.push(el("div", { class: "gradient", style: `background: linear-gradient(to right, ${stops})` }));
    items.push(el("div", { class: "muted" }, (lo === null || !isFinite(lo) ? "–" : show(lo)) + " … " + (hi === null || !isFinite(hi) ? "–" : show(hi)) + (m.log ? " (log scale)" : "")));
    items.push(el("div", {}, el("span", { class: "swatch", style: "background:" + stateColour("failed") }), "failed"));
    items.push(el("div", {}, el("span", { class: "swatch", style: "background:" + stateColour("pending") }), "not computed (yet)"));
  }
  if (map.cells.some(c => c.settled === false)) {
    items.push(el("div", {}, el("span", { class: "swatch", style: "background:#fff;border-radius:50%;border:2px solid #000;width:14px;height:14px" }), "not settled at the end"));
  }
  legend.replaceChildren(el("strong", {}, "Legend"), ...items);
}

function showTooltip(e, c, map) {
  const t = document.getElementById("tooltip");
  const lines = Object.entries(c.params).map(([k, v]) => axisLabel(k) + ": " + fmt(v, 6));
  lines.push("run " + c.run_id + " · " + c.state);
  if (c.class) lines.push("class: " + c.class + (c.settled === false ? " (not settled)" : ""));
  if (c.state === "succeeded") {
    lines.push("Q: " + fmt(c.q));
    lines.push("M₁/M: " + fmt(c.largest_remnant_mass_fraction));
    lines.push("remnant density: " + fmt(c.largest_remnant_density) + " kg/m³");
    lines.push("fragments: " + fmt(c.fragment_count));
  }
  t.replaceChildren(...lines.map(l => el("div", {}, l)));
  t.hidden = false;
  t.style.left = Math.min(e.clientX + 14, window.innerWidth - 330) + "px";
  t.style.top = (e.clientY + 14) + "px";
}

function hideTooltip() { const t = document.getElementById("tooltip"); if (t) t.hidden = true; }

// ---- one run -------------------------------------------------------------------------

function runPage(main, id, p) {
  const box = el("div", {}, "Loading…");
  main.replaceChildren(el("h1", { id: "run-title" }, "Run " + id), box);
  let shownKey = "";
  poll(p, async () => {
    const r = await api("/api/v1/runs/" + id);
    if (r.status !== 200) { message(box, false, errorText(r)); return; }
    const run = r.body;
    const key = JSON.stringify([run.state, run.attempt, run.progress, run.result && run.result.computed_by]);
    if (key === shownKey) return;
    shownKey = key;
    const a = run.result ? await api("/api/v1/runs/" + id + "/artifacts") : { status: 200, body: { artifacts: [] } };
    const artifacts = a.status === 200 ? a.body.artifacts : [];
    box.replaceChildren(...runView(run, artifacts));
    if (["succeeded", "failed", "cancelled"].includes(run.state)) p.alive = false;
  });
}

function dl(rows) {
  return el("dl", { class: "grid2" }, rows.filter(Boolean).flatMap(([k, v]) => [el("dt", {}, k), el("dd", {}, v)]));
}

// Whether the two bodies are one: the two kinds of evidence side by side (the shape of
// their union and the test pull), and which the classifier followed.
function oneBodyView(e) {
  const sh = e.shape, pr = e.contact_probe;
  if (!sh && !pr) return null;
  const verdict = ok => ok === undefined || ok === null ? "–" : ok ? "one body" : "two bodies";
  const rows = [];
  if (sh) rows.push(el("tr", { dataset: { evidence: "shape" } }, el("th", {}, "shape of the union"),
    el("td", {}, "neck radius " + fmt(sh.neck_radius, 3) + " m against " + fmt(sh.section_radius, 3) + " m: waist " + fmt(sh.waist_depth_spacings, 2) +
      " lattice spacings deep (one body below 1); neck area " + fmt(100 * sh.neck_ratio, 3) + " % of the narrower part's largest section; interpenetration " +
      fmt(100 * Math.max(...sh.interpenetration), 3) + " %"),
    el("td", {}, verdict(sh.one_body))));
  if (pr) rows.push(el("tr", { dataset: { evidence: "pull" } }, el("th", {}, "test pull"),
    el("td", {}, "pulled apart at " + fmt(pr.pull_speed, 3) + " m/s, separated at " + fmt(pr.separation_speed, 3) + " m/s (held below half the pull)"),
    el("td", {}, e.contact_held ? "held" : "did not hold")));
  const decided = e.split_by_probe ? "split into two bodies: the pull did not hold and the union has a waist"
    : (sh && sh.one_body) || e.contact_held ? "kept as one body (either kind of evidence is enough)" : "the bodies are apart or moving: no split needed";
  return el("div", { id: "one-body" }, el("h2", {}, "One body or two?"),
    el("table", {}, el("thead", {}, el("tr", {}, ["evidence", "measured", "says"].map(h => el("th", {}, h)))), el("tbody", {}, rows)),
    el("p", { class: "muted" }, decided));
}

function runView(run, artifacts) {
  const msg = el("div");
  const out = [];
  const retry = (run.state === "failed" || run.state === "cancelled")
    ? el("button", { id: "retry-run", onclick: async () => {
      const x = await api("/api/v1/runs/" + run.id + "/retry", { method: "POST" });
      if (x.status === 200) { message(msg, true, "Re-queued."); setTimeout(route, 500); } else message(msg, false, errorText(x));
    } }, "Retry this run") : null;
  out.push(el("div", { class: "card" },
    dl([
      ["sweep", el("a", { href: "#/sweeps/" + run.sweep_id }, "sweep " + run.sweep_id)],
      ["state", el("span", {}, badge(run.state), run.reused ? " (result reused from run " + run.result.computed_by.run_id + ")" : "")],
      ["attempts", run.attempt + " (failures " + run.failures + " of " + run.max_attempts + " allowed)"],
      ["progress", progressBar(run.progress)],
      ["parameters", Object.entries(run.params || {}).map(([k, v]) => axisLabel(k) + " = " + fmt(v, 6)).join(", ")],
      ["worker", run.worker_id || "–"],
      ["started", localTime(run.started_at)],
      ["finished", localTime(run.finished_at)],
    ]), retry, msg));
  if (run.error) {
    out.push(el("h2", {}, "Error"), el("div", { class: "message error" }, run.error.kind + ": " + run.error.message));
    if (run.error.diagnostics) out.push(el("pre", {}, JSON.stringify(run.error.diagnostics, null, 2)));
  }
  const res = run.result;
  if (res) {
    const outcome = res.outcome || {};
    const d = res.diagnostics || {};
    const settled = res.settled ?? outcome.settled;
    const provisional = res.class === "unresolved" || settled === false;
    out.push(el("h2", {}, "Result"), el("div", { class: "card", id: "result-summary" }, dl([
      ["class", el("span", {}, el("strong", { style: "color:" + classColour(res.class) }, res.class),
        provisional ? el("span", { class: "badge provisional", id: "provisional", title: res.class === "unresolved"
          ? "The collision was not over at the end: no final class." : "The outcome was still changing at the end: this class may not be final." },
          res.class === "unresolved" ? " collision not over" : " provisional") : null)],
      outcome.sub_label ? ["sub-label", outcome.sub_label] : null,
      (res.settled ?? outcome.settled) !== undefined ? ["settled", String(res.settled ?? outcome.settled)] : null,
      ["Q = E_kin(end)/E_kin(start)", fmt(res.q)],
      ["fragments (resolved)", fmt(res.fragment_count)],
      ["M₁/M", fmt(res.largest_remnant_mass_fraction)],
      ["largest remnant density", fmt(res.largest_remnant_density) + " kg/m³"],
      ["restitution", fmt(res.restitution)],
      ["impact speed", fmt(res.impact_speed) + " m/s"],
      ["particles · steps", fmt(d.particles) + " · " + fmt(d.steps)],
      ["wall time", fmt(res.wall_seconds) + " s (" + fmt(res.particle_steps_per_second) + " particle-steps/s)"],
      ["code version", res.code_version],
    ])));
    if (outcome.evidence) out.push(oneBodyView(outcome.evidence));
    if (outcome.evidence) {
      out.push(el("h2", {}, "Evidence"), el("table", { id: "evidence" }, el("tbody", {},
        Object.entries(outcome.evidence).map(([k, v]) => el("tr", {}, el("th", {}, k.replace(/_/g, " ")), el("td", { class: "num" }, evidenceValue(k, v)))))));
    }
    const images = artifacts.filter(x => x.content_type === "image/png");
    if (images.length) {
      out.push(el("h2", {}, "Figures"), el("div", { class: "images" }, images.map(x =>
        el("figure", {}, el("a", { href: x.url }, el("img", { src: x.url, alt: x.name, loading: "lazy", dataset: { artifact: x.name } })), el("figcaption", {}, x.name)))));
    }
    out.push(el("h2", {}, "Downloads"), el("ul", { id: "downloads" }, artifacts.map(x =>
      el("li", {}, el("a", { href: x.url, download: "run-" + run.id + "-" + x.name }, x.name), el("span", { class: "muted" }, " " + x.content_type + ", " + fmt(x.size / 1024, 3) + " KiB" + (x.content_encoding ? " stored " + x.content_encoding : ""))))));
  }
  if (run.scenario) out.push(el("h2", {}, "Scenario"), el("details", {}, el("summary", {}, run.scenario.name || "scenario"), el("pre", {}, JSON.stringify(run.scenario, null, 2))));
  return out;
}

// ---- submit --------------------------------------------------------------------------

const EXAMPLE_AXES = [{ name: "v", kind: "values", text: "10, 20, 30" }, { name: "b", kind: "linear", text: "0, 0.8, 3" }];

async function submitPage(main) {
  const presets = await api("/api/v1/presets");
  const list = presets.status === 200 ? presets.body.presets : [];
  const general = el("div", { id: "submit-message" });
  const axesBox = el("div", { id: "axes" });
  const field = (label, name, input, hint) => el("div", { class: "field", dataset: { field: name } }, label, input, hint ? el("span", { class: "muted" }, hint) : null, el("span", { class: "field-error" }));
  const form = el("form", { class: "submit card", id: "submit-form", novalidate: true },
    el("div", { class: "row" },
      field("name", "name", el("input", { name: "name", size: 40, value: "speed × impact parameter" })),
      field("preset", "base.preset", el("select", { name: "preset" }, list.map(pr => el("option", { value: pr.name, title: pr.description, selected: pr.name === "study-v20-b0" }, pr.name))))),
    el("div", { class: "row" },
      field("particles in the larger body", "base.particles", el("input", { name: "particles", value: "1000", size: 8 })),
      field("t_end after contact [s]", "base.t_end", el("input", { name: "t_end", value: "0.05", size: 8 })),
      field("max attempts", "max_attempts", el("input", { name: "max_attempts", value: "", size: 4, placeholder: "server default" }))),
    el("h2", {}, "Axes"), axesBox,
    el("div", { class: "row" }, el("button", { type: "button", id: "add-axis", onclick: () => addAxis({ name: "", kind: "values", text: "" }) }, "Add axis")),
    el("div", { class: "row" }, el("button", { type: "submit", id: "submit-sweep" }, "Submit sweep")),
    general);
  const addAxis = a => {
    const i = axesBox.children.length;
    const row = el("div", { class: "row axis-row" },
      field("axis", "axes[" + i + "].name", el("input", { name: "axis-name", value: a.name, size: 10, list: "axis-names" })),
      field("given as", "axes[" + i + "]", el("select", { name: "axis-kind" }, [["values", "values"], ["linear", "linear: start, stop, count"], ["log", "log: start, stop, count"]].map(([v, l]) => el("option", { value: v, selected: v === a.kind }, l)))),
      field("values", "axes[" + i + "].values", el("input", { name: "axis-text", value: a.text, size: 24 })),
      el("button", { type: "button", onclick: () => { row.remove(); renumber(); } }, "Remove"));
    row.querySelector("[name=axis-kind]").addEventListener("change", renumber);
    axesBox.append(row);
    renumber();
  };
  // Field paths follow the row order and the chosen kind (axes[1].linear, axes[0].values).
  const renumber = () => {
    [...axesBox.children].forEach((row, i) => {
      const kind = row.querySelector("[name=axis-kind]").value;
      const fields = row.querySelectorAll(".field");
      fields[0].dataset.field = "axes[" + i + "].name";
      fields[1].dataset.field = "axes[" + i + "]";
      fields[2].dataset.field = "axes[" + i + "]." + kind;
    });
  };
  EXAMPLE_AXES.forEach(addAxis);
  main.replaceChildren(el("h1", {}, "Submit a sweep"),
    el("p", { class: "muted" }, "Start from a preset, set the resolution and end time, and list the axes. Short axis names: " + Object.keys(META.axisLabels).join(", ") + ", or any dotted scenario path."),
    el("datalist", { id: "axis-names" }, Object.entries(META.axisLabels).map(([k, l]) => el("option", { value: k }, l))),
    form);

  form.addEventListener("submit", async e => {
    e.preventDefault();
    for (const f of form.querySelectorAll(".field")) { f.classList.remove("invalid"); f.querySelector(".field-error").textContent = ""; }
    general.replaceChildren();
    const num = s => (s.trim() === "" ? undefined : Number(s.trim()));
    const body = {
      name: form.elements["name"].value,
      base: { preset: form.elements["preset"].value },
      axes: [...axesBox.children].map(row => {
        const kind = row.querySelector("[name=axis-kind]").value;
        const parts = row.querySelector("[name=axis-text]").value.split(",").filter(s => s.trim() !== "").map(s => Number(s.trim()));
        const axis = { name: row.querySelector("[name=axis-name]").value.trim() };
        // Numbers that do not parse go as null, so the server names the field.
        const clean = parts.map(v => (isFinite(v) ? v : null));
        if (kind === "values") axis.values = clean;
        else axis[kind] = { start: clean[0] ?? null, stop: clean[1] ?? null, count: clean[2] ?? null };
        return axis;
      }),
    };
    const particles = num(form.elements["particles"].value), tEnd = num(form.elements["t_end"].value), attempts = num(form.elements["max_attempts"].value);
    if (particles !== undefined) body.base.particles = isFinite(particles) ? particles : null;
    if (tEnd !== undefined) body.base.t_end = isFinite(tEnd) ? tEnd : null;
    if (attempts !== undefined) body.max_attempts = isFinite(attempts) ? attempts : null;
    const r = await api("/api/v1/sweeps", { method: "POST", json: body });
    if (r.status === 201 || r.status === 200) { location.hash = "#/sweeps/" + r.body.id; return; }
    const where = r.body && r.body.field ? fieldFor(form, r.body.field) : null;
    if (where && (r.status === 422 || r.status === 400)) {
      where.classList.add("invalid");
      where.querySelector(".field-error").textContent = r.body.message;
      where.scrollIntoView({ block: "center" });
    } else message(general, false, errorText(r));
  });
}

/// The form field whose path is the longest prefix of the server's error field.
function fieldFor(form, path) {
  let best = null;
  for (const f of form.querySelectorAll(".field")) {
    const p = f.dataset.field;
    const prefix = path === p || path.startsWith(p + ".") || path.startsWith(p + "[");
    if (prefix && (!best || p.length > best.dataset.field.length)) best = f;
  }
  return best;
}

// ---- token ---------------------------------------------------------------------------

function showToken() {
  document.getElementById("token-state").textContent = token() ? "token set for this session" : "no token";
}

document.getElementById("token-form").addEventListener("submit", e => {
  e.preventDefault();
  const input = document.getElementById("token");
  if (input.value.trim()) sessionStorage.setItem(TOKEN_KEY, input.value.trim());
  input.value = "";
  showToken();
});
document.getElementById("token-clear").addEventListener("click", () => { sessionStorage.removeItem(TOKEN_KEY); showToken(); });
window.addEventListener("hashchange", route);
showToken();
loadVocabulary().then(ok => {
  route();
  if (!ok) document.getElementById("main").prepend(el("div", { class: "message error" },
    "The figures' axis labels and colours (/api/v1/vocabulary) could not be read: cells are grey; reload the page."));
});

// accrete dashboard, part 1 of 3 (common.js, map.js, app.js; plain scripts sharing one
// global scope, loaded in that order): constants, DOM and API helpers, formatting, and the
// figures' vocabulary (axis labels, class colours, viridis) read from /api/v1/vocabulary.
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

// accrete dashboard, part 3 of 3: the pages. Pages (by URL hash): #/ sweeps, #/sweeps/ID a
// sweep and its outcome map, #/runs/ID a run, #/submit the submit form. Pages poll the API
// every POLL_MS while open. common.js and map.js are loaded before it.
"use strict";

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

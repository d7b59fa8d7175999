// accrete dashboard, part 2 of 3: the outcome map of a sweep drawn as SVG cells, its
// legend and the cell tooltip.
"use strict";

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

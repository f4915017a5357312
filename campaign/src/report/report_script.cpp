// The report page's plotting script. A small hand-written SVG layer instead of a charting library:
// the page must open offline and stay one file, and the figures need only axes (linear and log10),
// lines, markers, a shaded band and two colour maps — about 300 lines, no third-party code to inline.
// The script ends by writing "REPORT-OK plots=N slices=S errors=M" into #report-status, which headless tests
// (and curious users) read; window.onerror counts any script error there.
namespace deflect::campaign::detail {

extern const char* const report_script;
const char* const report_script = R"JS(
"use strict";
const NS = "http://www.w3.org/2000/svg";
const state = { plots: 0, slices: 0, errors: 0, done: false };
function status() {
  const el = document.getElementById("report-status");
  el.textContent = (state.done && state.errors === 0 ? "REPORT-OK" : "REPORT-INCOMPLETE") +
                   " plots=" + state.plots + " slices=" + state.slices + " errors=" + state.errors;
  el.dataset.plots = state.plots; el.dataset.slices = state.slices; el.dataset.errors = state.errors;
}
window.addEventListener("error", function () { state.errors += 1; status(); });

const DATA = JSON.parse(document.getElementById("report-data").textContent);
const CM = 100;  // the page shows ΔV in cm/s (data in m/s)
const target = DATA.campaign.target_delta_v_m_s, tolerance = DATA.campaign.target_tolerance_m_s;
const hasTarget = finite(target) && finite(tolerance) && tolerance > 0;

function el(tag, attrs, parent, text) {
  const node = document.createElementNS(NS, tag);
  for (const k in attrs) node.setAttribute(k, attrs[k]);
  if (text !== undefined) node.textContent = text;
  if (parent) parent.appendChild(node);
  return node;
}
function html(tag, parent, text, cls) {
  const node = document.createElement(tag);
  if (text !== undefined) node.textContent = text;
  if (cls) node.className = cls;
  parent.appendChild(node);
  return node;
}
function finite(x) { return typeof x === "number" && isFinite(x); }
function fmt(x) {
  if (!finite(x)) return "–";
  const a = Math.abs(x);
  return (a !== 0 && (a < 1e-3 || a >= 1e5)) ? x.toExponential(3) : String(Number(x.toPrecision(4)));
}

// --- scales and ticks ------------------------------------------------------------------------------
function extent(values, log) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) if (finite(v) && (!log || v > 0)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (lo > hi) return log ? [1, 10] : [0, 1];
  if (lo === hi) return log ? [lo / 2, hi * 2] : [lo - (Math.abs(lo) || 1) * 0.1, hi + (Math.abs(hi) || 1) * 0.1];
  if (!log) { const pad = (hi - lo) * 0.05; return [lo - pad, hi + pad]; }
  return [lo / 1.3, hi * 1.3];
}
function scale(domain, range, log) {
  const f = log ? Math.log10 : (v => v);
  const d0 = f(domain[0]), d1 = f(domain[1]);
  const s = v => range[0] + (f(v) - d0) / ((d1 - d0) || 1) * (range[1] - range[0]);
  s.domain = domain; s.log = log;
  return s;
}
function ticks(domain, log) {
  const out = [];
  if (log) {
    const a = Math.floor(Math.log10(domain[0])), b = Math.ceil(Math.log10(domain[1]));
    const step = Math.max(1, Math.ceil((b - a) / 6));
    for (let e = a; e <= b; e += step) { const v = Math.pow(10, e); if (v >= domain[0] && v <= domain[1]) out.push(v); }
    return out;
  }
  const span = domain[1] - domain[0], raw = span / 5, mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map(m => m * mag).find(s => span / s <= 6);
  for (let v = Math.ceil(domain[0] / step) * step; v <= domain[1] + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

// --- one plot: frame, axes, labels -----------------------------------------------------------------
function plot(parent, o) {
  const w = o.width || 560, h = o.height || 340, m = o.margin || { l: 64, r: o.right || 16, t: 26, b: 44 };
  const svg = el("svg", { width: w, height: h, viewBox: "0 0 " + w + " " + h, class: "plot", "data-plot": o.name }, parent);
  el("text", { x: m.l, y: 16, class: "title" }, svg, o.title);
  const sx = scale(o.x.domain, [m.l, w - m.r], o.x.log), sy = scale(o.y.domain, [h - m.b, m.t], o.y.log);
  const g = el("g", {}, svg);
  for (const v of ticks(o.x.domain, o.x.log)) {
    el("line", { x1: sx(v), x2: sx(v), y1: m.t, y2: h - m.b, class: "grid" }, g);
    el("text", { x: sx(v), y: h - m.b + 14, class: "tick", "text-anchor": "middle" }, g, fmt(v));
  }
  for (const v of ticks(o.y.domain, o.y.log)) {
    el("line", { x1: m.l, x2: w - m.r, y1: sy(v), y2: sy(v), class: "grid" }, g);
    el("text", { x: m.l - 5, y: sy(v) + 4, class: "tick", "text-anchor": "end" }, g, fmt(v));
  }
  el("rect", { x: m.l, y: m.t, width: w - m.l - m.r, height: h - m.t - m.b, class: "frame" }, g);
  el("text", { x: (m.l + w - m.r) / 2, y: h - 8, class: "label", "text-anchor": "middle" }, g, o.x.label);
  el("text", { x: 14, y: (m.t + h - m.b) / 2, class: "label", "text-anchor": "middle",
               transform: "rotate(-90 14 " + (m.t + h - m.b) / 2 + ")" }, g, o.y.label);
  const clipId = "clip" + state.plots;
  const clip = el("clipPath", { id: clipId }, svg);
  el("rect", { x: m.l, y: m.t, width: w - m.l - m.r, height: h - m.t - m.b }, clip);
  const inner = el("g", { "clip-path": "url(#" + clipId + ")" }, svg);
  state.plots += 1;
  return { svg, g: inner, sx, sy, m, w, h };
}
function line(p, xs, ys, attrs) {
  let d = "";
  for (let k = 0; k < xs.length; ++k) {
    if (!finite(xs[k]) || !finite(ys[k]) || (p.sx.log && xs[k] <= 0) || (p.sy.log && ys[k] <= 0)) continue;
    d += (d ? "L" : "M") + p.sx(xs[k]).toFixed(1) + "," + p.sy(ys[k]).toFixed(1);
  }
  if (d) el("path", Object.assign({ d: d, fill: "none" }, attrs), p.g);
}
function band(p, lo, hi) {
  const y0 = p.sy(hi), y1 = p.sy(lo);
  el("rect", { x: p.m.l, y: y0, width: p.w - p.m.l - p.m.r, height: Math.max(1, y1 - y0), class: "band" }, p.g);
  el("line", { x1: p.m.l, x2: p.w - p.m.r, y1: (y0 + y1) / 2, y2: (y0 + y1) / 2, class: "band-centre" }, p.g);
}

// --- colour maps -----------------------------------------------------------------------------------
function mix(a, b, t) { return a.map((v, k) => Math.round(v + (b[k] - v) * t)); }
function rgb(c) { return "rgb(" + c.join(",") + ")"; }
// (ΔV − target) / tolerance in [−4, 4]: blue below, red above, dark green inside the window.
function missColour(dv) {
  if (!hasTarget || !finite(dv)) return "#999";
  const z = (dv - target) / tolerance;
  if (Math.abs(z) <= 1) return "#1a7f37";
  const t = Math.min(1, (Math.abs(z) - 1) / 3);
  return rgb(z < 0 ? mix([150, 180, 230], [20, 60, 170], t) : mix([240, 170, 150], [180, 20, 20], t));
}
const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function viridis(t) {
  t = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
  const k = Math.min(VIRIDIS.length - 2, Math.floor(t));
  return rgb(mix(VIRIDIS[k], VIRIDIS[k + 1], t - k));
}
function colourBar(p, lo, hi, colour, label) {
  const id = "grad" + state.plots, grad = el("linearGradient", { id: id, x1: 0, x2: 0, y1: 1, y2: 0 }, p.svg);
  for (let k = 0; k <= 10; ++k) el("stop", { offset: k / 10, "stop-color": colour(lo + (hi - lo) * k / 10) }, grad);
  const x = p.w - p.m.r + 12, y = p.m.t, h = p.h - p.m.t - p.m.b;
  el("rect", { x: x, y: y, width: 12, height: h, fill: "url(#" + id + ")", class: "frame" }, p.svg);
  el("text", { x: x + 16, y: y + 8, class: "tick" }, p.svg, fmt(hi));
  el("text", { x: x + 16, y: y + h, class: "tick" }, p.svg, fmt(lo));
  el("text", { x: x + 16, y: y + h / 2, class: "tick" }, p.svg, label);
}

// --- the figures -----------------------------------------------------------------------------------
const runs = DATA.runs;
const withHistory = runs.filter(r => r.history.t.length > 0);
function dvLabel() { return "ΔV [cm/s]"; }
function historyDomain(list) {
  const ts = [], ys = [];
  for (const r of list) {
    ts.push(...r.history.t); ys.push(...r.history.delta_v.map(v => v * CM));
    if (r.fit) { ts.push(...r.fit.t); ys.push(...r.fit.y.map(v => v * CM)); }
  }
  if (hasTarget) ys.push((target - tolerance) * CM, (target + tolerance) * CM);
  return { x: extent(ts.concat([0]), false), y: extent(ys, false) };
}
function drawHistory(p, r, width) {
  const c = missColour(r.delta_v_best_m_s);
  line(p, r.history.t, r.history.delta_v.map(v => v * CM), { stroke: c, "stroke-width": width });
  if (r.fit && r.fit.t.length) {
    line(p, r.fit.t, r.fit.y.map(v => v * CM), { stroke: c, "stroke-width": width, "stroke-dasharray": "5,3", class: "fit" });
  }
}

function figureHistories(parent) {
  const d = historyDomain(withHistory);
  const p = plot(parent, { name: "delta-v-histories", width: 760, height: 400, title: "ΔV(t) of every run (solid) and its fit (dashed)",
                           x: { domain: d.x, label: "simulated time t [s]" }, y: { domain: d.y, label: dvLabel() } });
  if (hasTarget) band(p, (target - tolerance) * CM, (target + tolerance) * CM);
  for (const r of withHistory) drawHistory(p, r, r.successful ? 2 : 1);
}

function figureRunPanels(parent) {
  for (const r of withHistory) {
    const d = historyDomain([r]);
    const p = plot(parent, { name: "run-" + r.id, width: 250, height: 170, margin: { l: 48, r: 8, t: 22, b: 30 },
                             title: "run " + r.id + " · " + r.state + (r.successful ? " ✓" : ""),
                             x: { domain: d.x, label: "t [s]" }, y: { domain: d.y, label: "ΔV [cm/s]" } });
    if (hasTarget) band(p, (target - tolerance) * CM, (target + tolerance) * CM);
    drawHistory(p, r, 1.5);
    if (r.fit && finite(r.fit.asymptote)) {
      el("text", { x: p.w - 10, y: p.h - 34, class: "tick", "text-anchor": "end" }, p.svg,
         "ΔV∞ " + fmt(r.fit.asymptote * CM) + (finite(r.fit.asymptote_stderr) ? " ± " + fmt(r.fit.asymptote_stderr * CM) : "") +
         (r.fit.trustworthy ? "" : " (untrusted)"));
    }
  }
}

function figureParallel(parent) {
  const axes = DATA.axes.map(a => ({ name: a.name, log: a.log, values: runs.map(r => r.parameters[a.name]) }));
  axes.push({ name: "ΔV∞ [cm/s]", log: false, values: runs.map(r => finite(r.delta_v_best_m_s) ? r.delta_v_best_m_s * CM : null) });
  const w = Math.max(640, 110 * axes.length), h = 380, m = { l: 40, r: 120, t: 40, b: 50 };
  const svg = el("svg", { width: w, height: h, viewBox: "0 0 " + w + " " + h, class: "plot", "data-plot": "parallel-coordinates" }, parent);
  state.plots += 1;
  el("text", { x: m.l, y: 16, class: "title" }, svg, "Inputs → ΔV∞, each line a run, coloured by (ΔV∞ − target) / tolerance");
  const xs = axes.map((a, k) => m.l + k * (w - m.l - m.r) / Math.max(1, axes.length - 1));
  const ss = axes.map(a => scale(extent(a.values, a.log), [h - m.b, m.t], a.log));
  const order = runs.map((r, k) => k).sort((a, b) => Number(runs[a].successful) - Number(runs[b].successful));
  for (const k of order) {
    let d = "";
    axes.forEach((a, j) => {
      const v = a.values[k];
      if (!finite(v) || (a.log && v <= 0)) return;
      d += (d ? "L" : "M") + xs[j].toFixed(1) + "," + ss[j](v).toFixed(1);
    });
    const r = runs[k];
    if (d) {
      const path = el("path", { d: d, fill: "none", stroke: missColour(r.delta_v_best_m_s), "stroke-width": r.successful ? 2.2 : 1,
                                "stroke-opacity": r.successful ? 1 : 0.6 }, svg);
      el("title", {}, path, "run " + r.id + ": ΔV∞ = " + fmt(r.delta_v_best_m_s * CM) + " cm/s");
    }
  }
  axes.forEach((a, j) => {
    el("line", { x1: xs[j], x2: xs[j], y1: m.t, y2: h - m.b, class: "axis" }, svg);
    el("text", { x: xs[j], y: h - m.b + 16, class: "label", "text-anchor": "middle" }, svg, a.name + (a.log ? " (log)" : ""));
    const dom = ss[j].domain;
    for (const v of ticks(dom, a.log)) {
      el("line", { x1: xs[j] - 3, x2: xs[j] + 3, y1: ss[j](v), y2: ss[j](v), class: "axis" }, svg);
      el("text", { x: xs[j] + 5, y: ss[j](v) + 3, class: "tick" }, svg, fmt(v));
    }
  });
  if (hasTarget) {
    const p = { svg: svg, w: w, h: h, m: m };
    colourBar(p, -4, 4, z => missColour(target + z * tolerance), "(ΔV∞−target)/tol");
  }
}

function figureDvBeta(parent) {
  const pts = runs.filter(r => finite(r.delta_v_best_m_s) && finite(r.beta_best));
  const hasPorosity = DATA.axes.some(a => a.name === "porosity");
  const por = pts.map(r => r.parameters.porosity).filter(finite);
  const lo = por.length ? Math.min(...por) : 0, hi = por.length ? Math.max(...por) : 1;
  const p = plot(parent, { name: "delta-v-vs-beta", width: 560, height: 360, right: 110,
                           title: "ΔV∞ against β∞" + (hasPorosity ? ", coloured by porosity" : ""),
                           x: { domain: extent(pts.map(r => r.beta_best), false), label: "β∞ [1]" },
                           y: { domain: extent(pts.map(r => r.delta_v_best_m_s * CM), false), label: "ΔV∞ [cm/s]" } });
  if (hasTarget) band(p, (target - tolerance) * CM, (target + tolerance) * CM);
  for (const r of pts) {
    const v = r.parameters.porosity;
    const c = hasPorosity && finite(v) ? viridis((v - lo) / ((hi - lo) || 1)) : "#555";
    const dot = el("circle", { cx: p.sx(r.beta_best), cy: p.sy(r.delta_v_best_m_s * CM), r: r.successful ? 5 : 3.5, fill: c,
                               class: r.successful ? "success" : "" }, p.g);
    el("title", {}, dot, "run " + r.id + ": β∞ " + fmt(r.beta_best) + ", ΔV∞ " + fmt(r.delta_v_best_m_s * CM) + " cm/s, porosity " + fmt(v));
  }
  if (hasPorosity) colourBar(p, lo, hi, v => viridis((v - lo) / ((hi - lo) || 1)), "porosity");
}

function figureCrater(parent) {
  const axis = DATA.axes.find(a => a.name === "Y_s0_Pa");
  const ys0 = r => r.parameters.Y_s0_Pa;
  const width = r => {
    const w = [r.crater_width_x_m, r.crater_width_y_m].filter(finite);
    return w.length ? w.reduce((a, b) => a + b, 0) / w.length : null;
  };
  const pts = runs.filter(r => finite(ys0(r)) && (finite(width(r)) || finite(r.crater_depth_m)));
  const log = axis ? axis.log : true;
  const p = plot(parent, { name: "crater-vs-strength", width: 560, height: 360,
                           title: "Crater size against intact strength Y_s0 (● width, ▲ depth)",
                           x: { domain: extent(pts.map(ys0), log), label: "Y_s0 [Pa]" + (log ? " (log)" : ""), log: log },
                           y: { domain: extent(pts.map(width).concat(pts.map(r => r.crater_depth_m)).concat([0]), false), label: "crater size [m]" } });
  p.sx.log = log;
  for (const r of pts) {
    const c = missColour(r.delta_v_best_m_s), x = p.sx(ys0(r));
    if (finite(width(r))) el("title", {}, el("circle", { cx: x, cy: p.sy(width(r)), r: 4, fill: c }, p.g), "run " + r.id + ": width " + fmt(width(r)) + " m");
    if (finite(r.crater_depth_m)) {
      const y = p.sy(r.crater_depth_m);
      el("title", {}, el("path", { d: "M" + x + "," + (y - 5) + "l4.5,8h-9z", fill: c }, p.g), "run " + r.id + ": depth " + fmt(r.crater_depth_m) + " m");
    }
  }
}

function table(parent, list, caption) {
  const t = html("table", parent);
  html("caption", t, caption);
  const head = html("tr", html("thead", t));
  const cols = ["run", "scan", "state"].concat(DATA.campaign.axis_names)
    .concat(["ΔV∞ [cm/s]", "± [cm/s]", "β∞", "mass [kg]", "crater w [m]", "crater d [m]", "t_sim [s]", "note"]);
  for (const c of cols) html("th", head, c);
  const body = html("tbody", t);
  for (const r of list) {
    const tr = html("tr", body, undefined, r.successful ? "success" : "");
    const w = [r.crater_width_x_m, r.crater_width_y_m].filter(finite);
    const cells = [r.id, r.scan, r.state].concat(DATA.campaign.axis_names.map(n => fmt(r.parameters[n])))
      .concat([fmt(r.delta_v_best_m_s * CM), fmt(r.delta_v_inf_stderr_m_s * CM), fmt(r.beta_best), fmt(r.asteroid_mass_kg),
               w.length ? fmt(w.reduce((a, b) => a + b, 0) / w.length) : "–", fmt(r.crater_depth_m), fmt(r.simulated_time_s),
               r.reason || ""]);
    for (const c of cells) html("td", tr, c === null || c === undefined ? "–" : String(c));
  }
  return t;
}

// The slice pictures are static SVG in the page (drawn by deflect, not here); counted and checked so a
// picture that lost its squares (or a page without the pictures it announces) does not say REPORT-OK.
function checkSlices() {
  const pictures = document.querySelectorAll("svg.slice");
  let drawn = 0;
  for (const svg of pictures) {
    const squares = Array.from(svg.querySelectorAll("g.marks path")).filter(p => (p.getAttribute("d") || "").length > 0);
    const box = svg.getBoundingClientRect();
    if (squares.length > 0 && box.width > 0 && box.height > 0) drawn += 1;
    else state.errors += 1;
  }
  const expected = Number((document.getElementById("slices") || { dataset: {} }).dataset.pictures || 0);
  if (pictures.length !== expected) state.errors += 1;
  state.slices = drawn;
}

function main() {
  const head = document.getElementById("summary");
  const counts = Object.keys(DATA.counts).map(k => DATA.counts[k] + " " + k).join(", ") || "no runs";
  html("p", head, runs.length + " runs (" + counts + "); " + DATA.successful_count + " successful" +
       (hasTarget ? " — target ΔV " + fmt(target * CM) + " ± " + fmt(tolerance * CM) + " cm/s" : " — the campaign has no target"));
  html("p", head, "database " + DATA.db_path + " · generated " + DATA.generated_utc + " · deflect " + DATA.deflect_version, "small");
  figureHistories(document.getElementById("fig-histories"));
  figureParallel(document.getElementById("fig-parallel"));
  figureDvBeta(document.getElementById("fig-scatter"));
  figureCrater(document.getElementById("fig-scatter"));
  figureRunPanels(document.getElementById("fig-panels"));
  table(document.getElementById("tab-success"), runs.filter(r => r.successful), "Successful parameter sets (ΔV∞ within target ± tolerance)");
  table(document.getElementById("tab-all"), runs, "All runs");
  checkSlices();
  state.done = true;
  status();
}
try { main(); } catch (e) { state.errors += 1; status(); throw e; }
)JS";

}  // namespace deflect::campaign::detail

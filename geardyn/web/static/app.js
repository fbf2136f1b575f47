// geardyn explorer: the page. Plain JavaScript over the JSON API of geardyn.web.app and the
// Plotly.js that the plotly package ships (served by geardyn; nothing from the network).
"use strict";

const $ = (id) => document.getElementById(id);
const CLASSES = ["harmonic", "period-one-nonharmonic", "subharmonic", "quasi-periodic",
                 "chaotic", "undetermined", "failed"];
const COLORS = {"harmonic": "#1f77b4", "period-one-nonharmonic": "#2ca02c",
                "subharmonic": "#ff7f0e", "quasi-periodic": "#9467bd", "chaotic": "#d62728",
                "undetermined": "#7f7f7f", "failed": "#000000"};
const REGIMES = ["no impact", "single-sided impact", "double-sided impact", "no contact", "n/a"];
const DIMLESS = ["kappa11", "kappa22", "kappa13", "kappa23", "zeta11", "zeta22", "zeta13",
                 "zeta23", "zeta33", "Fm", "Fah", "FaT", "Fb1", "Fb2", "bh", "bb1", "bb2",
                 "phi_h", "phi_T"];
const SI_DEFAULTS = {m_g1: 1, m_g2: 1, I_g1: 8e-4, I_g2: 8e-4, d_g1: 0.08, d_g2: 0.08,
                     k_h: 2e8, k_hat: 5, zeta_h: 0.05, zeta_b1: 0.01, zeta_b2: 0.01,
                     backlash: 2e-4, clearance1: 0, clearance2: 0, T_mean: 80, T_alt: 0,
                     F_b1: 0, F_b2: 0, e_amp: 5e-6, teeth: "", bearing: "A"};
const SWEEP_PARAMS = ["omega", "Fm", "Fah", "FaT", "k_hat", "bh", "bb", "zeta33", "kappa11",
                      "kappa22"];
const MEASURE_LABEL = {p_a: "p_a", y_g1a: "y_g1a", y_g2a: "y_g2a", dte_a_um: "DTE [\u00b5m]",
                       dynamic_factor: "dynamic factor"};

// -- state (mirrored in the URL) ---------------------------------------------------------------
const state = {
  preset: "fig17", mode: "dimless", set: {}, phys: Object.assign({}, SI_DEFAULTS),
  tab: "response", sel: null,
};
let presetInfo = null, sysInfo = null;
let physicalFields = {};  // name -> {unit, label}, from GET /api (the SI mode's units)
let sweepJob = null, sweepPoints = [], sweepMeta = null, branches = [];
let bfJob = null, bfPoints = [], bfMeta = null;
let mpJob = null, mpPoints = [], mpMeta = null;
let lastInspect = null;
window.geardynTimings = {};

// -- the API -----------------------------------------------------------------------------------
async function api(method, path, body) {
  const opt = {method, headers: {}};
  if (body !== undefined) {
    opt.headers["content-type"] = "application/json";
    opt.body = JSON.stringify(body);
  }
  const r = await fetch(path, opt);
  let data = null;
  try { data = await r.json(); } catch (e) { data = {error: `HTTP ${r.status}`}; }
  if (!r.ok) {
    const err = new Error(data.error || `HTTP ${r.status}`);
    err.field = data.field; err.status = r.status;
    throw err;
  }
  return data;
}

function systemSpec() {
  if (state.mode === "si") {  // (an empty field is left out: teeth unknown, or a default)
    const phys = {};
    for (const [k, v] of Object.entries(state.phys)) if (v !== "" && v !== null) phys[k] = v;
    return {physical: phys};
  }
  return {preset: state.preset, set: Object.assign({}, state.set)};
}

function num(id) {
  const t = $(id).value.trim();
  const v = Number(t);
  return (t === "" || !Number.isFinite(v)) ? t : v;  // a bad text goes to the API as is
}

// -- URL state ---------------------------------------------------------------------------------
const URL_INPUTS = ["sw-start", "sw-stop", "sw-num", "sw-direction", "sw-warm", "sw-transient",
                    "sw-periods", "sw-measure", "bf-parameter", "bf-start", "bf-stop", "bf-num",
                    "bf-omega", "bf-observable", "bf-direction", "bf-warm", "mp-x", "mp-x-start",
                    "mp-x-stop", "mp-x-num", "mp-y", "mp-y-start", "mp-y-stop", "mp-y-num",
                    "mp-omega", "mp-layer", "in-omega", "in-y0", "in-transient", "in-periods",
                    "in-coord"];

function saveUrl() {
  const q = new URLSearchParams();
  q.set("preset", state.preset);
  q.set("mode", state.mode);
  if (Object.keys(state.set).length) q.set("set", JSON.stringify(state.set));
  if (state.mode === "si") q.set("phys", JSON.stringify(state.phys));
  q.set("tab", state.tab);
  for (const id of URL_INPUTS) q.set(id, $(id).value);
  if (state.sel) q.set("sel", JSON.stringify(state.sel));
  history.replaceState(null, "", "#" + q.toString());
}

function loadUrl() {
  const q = new URLSearchParams(location.hash.slice(1));
  const out = {inputs: {}};
  if (q.get("preset")) state.preset = q.get("preset");
  if (q.get("mode")) state.mode = q.get("mode") === "si" ? "si" : "dimless";
  try { if (q.get("set")) state.set = JSON.parse(q.get("set")); } catch (e) { state.set = {}; }
  try { if (q.get("phys")) state.phys = JSON.parse(q.get("phys")); } catch (e) { /* keep */ }
  if (q.get("tab")) state.tab = q.get("tab") === "maps" ? "maps" : "response";
  for (const id of URL_INPUTS) if (q.has(id)) out.inputs[id] = q.get(id);
  try { if (q.get("sel")) out.sel = JSON.parse(q.get("sel")); } catch (e) { /* none */ }
  return out;
}

// -- system panel ------------------------------------------------------------------------------
function fieldRow(container, name, value, onInput, kind, unit) {
  const label = document.createElement("label");
  label.textContent = unit && unit !== "1" ? `${name} [${unit}]` : name;
  label.htmlFor = "f-" + name;
  let input;
  if (kind === "bearing") {
    input = document.createElement("select");
    for (const b of ["A", "B", "roller", "ball"]) input.add(new Option(b, b));
  } else if (kind === "clamp") {
    input = document.createElement("select");
    input.add(new Option("3-DOF", ""));
    input.add(new Option("y_g1 (eq. 11)", "y_g1"));
    input.add(new Option("gear pair", "y_g1,y_g2"));
  } else {
    input = document.createElement("input");
    input.type = "text";
  }
  input.id = "f-" + name;
  input.value = value;
  input.addEventListener(kind ? "change" : "input", () => onInput(name, input));
  const err = document.createElement("span");
  err.className = "field-error";
  err.id = "err-" + name;
  container.append(label, input, err);
}

function buildFields() {
  const dl = $("fields-dimless"), si = $("fields-si");
  dl.innerHTML = ""; si.innerHTML = "";
  const p = presetInfo ? presetInfo.parameters : {};
  if (state.mode !== "si") {  // (only the shown mode's fields: both have a `bearing`)
    for (const k of DIMLESS) {
      const v = k in state.set ? state.set[k] : p[k];
      fieldRow(dl, k, v === undefined ? "" : v, onDimless);
    }
    fieldRow(dl, "bearing", state.set.bearing || p.bearing || "A", onDimless, "bearing");
    fieldRow(dl, "clamp", state.set.clamp !== undefined ? state.set.clamp : (p.clamp || ""),
             onDimless, "clamp");
  } else {
    for (const k of Object.keys(SI_DEFAULTS)) {
      const f = physicalFields[k] || {};
      fieldRow(si, k, state.phys[k] === undefined ? "" : state.phys[k], onSi,
               k === "bearing" ? "bearing" : undefined, f.unit);
      if (f.label) $("f-" + k).title = f.label;
    }
  }
  $("fields-dimless").classList.toggle("hidden", state.mode !== "dimless");
  $("fields-si").classList.toggle("hidden", state.mode !== "si");
}

function parseField(input) {
  const t = input.value.trim();
  if (input.tagName === "SELECT") return input.value;
  const v = Number(t);
  return (t === "" || !Number.isFinite(v)) ? t : v;
}

function onDimless(name, input) {
  const v = parseField(input);
  const base = presetInfo ? presetInfo.parameters[name] : undefined;
  if (v === base) delete state.set[name]; else state.set[name] = v;
  validateSoon();
}

function onSi(name, input) {
  state.phys[name] = parseField(input);
  validateSoon();
}

let validateTimer = null, validateSeq = 0;
function validateSoon() {
  clearTimeout(validateTimer);
  validateTimer = setTimeout(validateSystem, 120);
}

async function validateSystem() {
  const seq = ++validateSeq;
  for (const e of document.querySelectorAll("aside .field-error")) e.textContent = "";
  for (const e of document.querySelectorAll("aside input.bad")) e.classList.remove("bad");
  $("system-error").textContent = "";
  try {
    const info = await api("POST", "/api/system", systemSpec());
    if (seq !== validateSeq) return true;
    sysInfo = info;
    $("frequencies").textContent = info.frequencies.map((f) => f.toFixed(4)).join(", ");
    saveUrl();
    return true;
  } catch (e) {
    if (seq !== validateSeq) return false;
    const where = e.field && $("err-" + e.field);
    if (where) {
      where.textContent = e.message;
      $("f-" + e.field).classList.add("bad");
    } else {
      $("system-error").textContent = e.message;
    }
    $("frequencies").textContent = "-";
    return false;
  }
}

async function selectPreset(name, keepChanges) {
  state.preset = name;
  if (!keepChanges) state.set = {};
  presetInfo = await api("GET", "/api/presets/" + encodeURIComponent(name));
  $("preset").value = name;
  $("preset-description").textContent = presetInfo.description;
  if (!keepChanges) {
    const r = presetInfo.omega_range;
    if (r) { $("sw-start").value = r[0]; $("sw-stop").value = r[1]; }
    const zero = presetInfo.extra && presetInfo.extra.initial_conditions === "zero";
    $("sw-warm").value = zero ? "0" : "1";
    if (presetInfo.omegas && presetInfo.omegas.length) setOmega(presetInfo.omegas[0]);
  }
  buildFields();
  await validateSystem();
}

// -- jobs --------------------------------------------------------------------------------------
function progress(bar, text, snap) {
  const frac = snap.total ? snap.done / snap.total : 0;
  if (bar) $(bar).style.width = (100 * frac).toFixed(1) + "%";
  let t = `${snap.status}: ${snap.done} / ${snap.total} points, ${snap.elapsed_s.toFixed(1)} s`;
  if (snap.eta_s !== null && snap.status === "running") t += `, ETA ${snap.eta_s.toFixed(1)} s`;
  if (snap.error) t += ` (${snap.error})`;
  $(text).textContent = t;
}

async function pollJob(id, onPoints, onEnd, bar, text) {
  let since = 0;
  for (;;) {
    let snap;
    try {
      snap = await api("GET", `/api/jobs/${id}?since=${since}`);
    } catch (e) {
      $(text).textContent = e.message;
      onEnd(null);
      return;
    }
    if (snap.points.length) {
      since += snap.points.length;
      onPoints(snap.points, snap);
    }
    progress(bar, text, snap);
    if (snap.status !== "running") { onEnd(snap); return; }
    await new Promise((res) => setTimeout(res, 120));
  }
}

function showError(id, e) { $(id).textContent = e ? e.message : ""; }

const ERROR_IDS = ["system-error", "sw-error", "br-error", "bf-error", "mp-error", "in-error"];
function clearErrors() { for (const id of ERROR_IDS) $(id).textContent = ""; }

// -- plots -------------------------------------------------------------------------------------
// A plot shows once it has data; until then a one-line hint (#<id>-hint) stands in its place,
// not an empty frame of placeholder axes.
function showPlot(id, on) {
  $(id).classList.toggle("hidden", !on);
  const hint = $(id + "-hint");
  if (hint) hint.classList.toggle("hidden", on);
}

// click handlers of the plots, attached when a plot is first drawn (Plotly's gd.on exists then)
const CLICKS = {};
async function draw(id, traces, layout) {
  showPlot(id, true);
  const gd = $(id), first = !gd.dataset.drawn;
  gd.dataset.drawn = "1";  // (set before the await: redraws come while the first is drawing)
  await Plotly.react(gd, traces, layout, {responsive: true});
  if (first && CLICKS[id]) gd.on("plotly_click", CLICKS[id]);
}

// every quantity here is dimensionless (or in micrometres): tick labels in powers of ten,
// never Plotly's SI prefixes ("100u" for 1e-4 of a dimensionless amplitude)
function axis(title, extra) {
  return Object.assign({title: {text: title}, exponentformat: "power"}, extra || {});
}

// -- the Omega of a clicked point: shown to 6 significant digits, run exactly ----------------
function setOmega(v) {
  const el = $("in-omega"), shown = String(Number(Number(v).toPrecision(6)));
  el.value = shown;
  el.dataset.shown = shown;
  el.dataset.exact = String(v);  // (a sweep's 1.4000000000000001 is run as the sweep ran it)
}

function omegaValue() {
  const el = $("in-omega");
  if (el.dataset.exact !== undefined && el.value === el.dataset.shown) return Number(el.dataset.exact);
  return num("in-omega");  // typed by hand
}

// -- frequency response ------------------------------------------------------------------------
async function runSweep() {
  const t0 = performance.now();
  window.geardynTimings.first_point_ms = null;
  showError("sw-error");
  if (sweepJob) await cancelJob(sweepJob);
  const body = Object.assign(systemSpec(), {
    omega: {start: num("sw-start"), stop: num("sw-stop"), num: num("sw-num")},
    direction: $("sw-direction").value, warm: $("sw-warm").value === "1",
    transient: num("sw-transient"), periods: num("sw-periods"),
  });
  let r;
  try { r = await api("POST", "/api/sweep", body); } catch (e) { showError("sw-error", e); return; }
  sweepJob = r.job; sweepPoints = []; sweepMeta = null; branches = [];
  delete $("progress-text").dataset.status;
  $("sw-cancel").disabled = false;
  $("dl-sweep-nc").disabled = $("dl-sweep-csv").disabled = true;
  drawResponse();
  saveUrl();
  pollJob(r.job, (pts, snap) => {
    sweepMeta = snap.meta;
    sweepPoints.push(...pts);
    drawResponse();
    if (window.geardynTimings.first_point_ms === null) {
      window.geardynTimings.first_point_ms = performance.now() - t0;
    }
  }, (snap) => {
    $("sw-cancel").disabled = true;
    if (snap) sweepMeta = snap.meta;
    if (snap && snap.status === "done") {
      $("dl-sweep-nc").disabled = $("dl-sweep-csv").disabled = false;
    }
    drawResponse();
    $("progress-text").dataset.status = snap ? snap.status : "error";
  }, "progress-bar", "progress-text");
}

async function cancelJob(id) {
  try { await api("DELETE", "/api/jobs/" + id); } catch (e) { /* already gone */ }
}

function measureOf(p, m) { return p.measures[m]; }

//: branch methods: colour, width and the dash of unstable segments, told apart at a glance
const BRANCH_STYLE = {shooting: {name: "shooting", color: "#111", width: 1.5, unstable: "dot"},
                      hb: {name: "harmonic balance", color: "#8c564b", width: 3, unstable: "dash"}};

function drawResponse() {
  if (!sweepJob && !branches.length) { showPlot("plot-response", false); return Promise.resolve(); }
  const m = $("sw-measure").value;
  const traces = [];
  if (sweepMeta && sweepMeta.linear && sweepMeta.linear[m]) {
    traces.push({x: sweepMeta.linear.omega, y: sweepMeta.linear[m], mode: "lines",
                 name: "linear", line: {dash: "dash", color: "#999"}, hoverinfo: "skip"});
  }
  const bif = {x: [], y: [], text: [], color: []}, named = new Set();
  for (const b of branches) {
    const y = b.measures[m];
    if (!y) continue;
    const st = BRANCH_STYLE[b.method] || BRANCH_STYLE.shooting;
    for (const stable of [true, false]) {
      if (!b.stable.some((s) => s === stable)) continue;
      const name = `${st.name} ${stable ? "stable" : "unstable"}`;
      traces.push({x: b.values.map((v, i) => (b.stable[i] === stable ? v : null)),
                   y: y.map((v, i) => (b.stable[i] === stable ? v : null)), mode: "lines",
                   name, legendgroup: name, showlegend: !named.has(name), connectgaps: false,
                   line: {color: st.color, dash: stable ? "solid" : st.unstable, width: st.width}});
      named.add(name);  // one legend entry per method and stability, however many branches
    }
    for (const q of b.bifurcations) {
      bif.x.push(q.value); bif.y.push(interp(b.values, y, q.value));
      bif.text.push(q.kind); bif.color.push(st.color);
    }
  }
  if (bif.x.length) {  // the bifurcations of every branch: one trace, one legend entry
    traces.push({x: bif.x, y: bif.y, mode: "markers+text", text: bif.text,
                 textposition: "top center", name: "bifurcations",
                 marker: {symbol: "diamond", size: 10, color: bif.color}});
  }
  for (const d of ["up", "down"]) {
    const pts = sweepPoints.filter((p) => p.direction === d)
      .sort((a, b) => a.index - b.index);
    if (!pts.length) continue;
    const kinds = pts.map((p) => (p.ok ? p.kind : "failed"));
    traces.push({
      x: pts.map((p) => p.value), y: pts.map((p) => measureOf(p, m)),
      mode: "lines+markers", name: d, line: {width: 0.7, color: d === "up" ? "#bbb" : "#ddd"},
      marker: {symbol: d === "up" ? "triangle-up" : "triangle-down", size: 9,
               color: kinds.map((k) => COLORS[k])},
      customdata: pts.map((p) => [p.direction, p.index]),
      text: pts.map((p) => `${p.kind}, \u03bb=${fmt(p.lyapunov)}`),
      hovertemplate: "\u03a9=%{x:.4f}<br>%{y:.4g}<br>%{text}<extra>%{fullData.name}</extra>",
    });
  }
  for (const k of CLASSES) {  // legend of the classes
    traces.push({x: [null], y: [null], mode: "markers", name: k,
                 marker: {color: COLORS[k], size: 9}, hoverinfo: "skip"});
  }
  const shapes = [], annotations = [];
  // a jump is a warm branch leaving its solution: a cold sweep (each point from rest) has
  // none to draw (the API reports none for it either)
  const jumps = (sweepMeta && sweepMeta.warm && sweepMeta.jumps && sweepMeta.jumps[m]) || [];
  for (const j of jumps) {
    const x = (j.at[0] + j.at[1]) / 2;
    shapes.push({type: "line", x0: x, x1: x, yref: "paper", y0: 0, y1: 1,
                 line: {color: j.direction === "up" ? "#e66" : "#66e", dash: "dot", width: 1}});
    annotations.push({x, y: 1.04, yref: "paper", showarrow: false, font: {size: 12},
                      text: j.direction === "up" ? "\u2192" : "\u2190"});
  }
  $("jumps").textContent = jumps.length
    ? "jumps: " + jumps.map((j) => `${j.direction} ${j.at[0].toFixed(4)}\u2192${j.at[1].toFixed(4)}`).join("; ")
    : "";
  const layout = {margin: {l: 60, r: 10, t: 20, b: 45}, hovermode: "closest",
                  xaxis: axis("\u03a9_h"), yaxis: axis(MEASURE_LABEL[m]),
                  shapes, annotations, legend: {font: {size: 10}}, uirevision: "keep"};
  if (sweepMeta && sweepMeta.frequencies) {
    const vs = sweepMeta.values;
    for (const f of sweepMeta.frequencies.filter((f) => f >= Math.min(...vs) && f <= Math.max(...vs))) {
      shapes.push({type: "line", x0: f, x1: f, yref: "paper", y0: 0, y1: 0.04,
                   line: {color: "#444", width: 2}});
    }
  }
  return draw("plot-response", traces, layout);
}

function interp(xs, ys, x) {
  for (let i = 0; i + 1 < xs.length; i++) {
    const a = xs[i], b = xs[i + 1];
    if ((x - a) * (x - b) <= 0 && a !== b) return ys[i] + (ys[i + 1] - ys[i]) * (x - a) / (b - a);
  }
  return null;
}

function fmt(v, d) { return v === null || v === undefined ? "n/a" : Number(v).toPrecision(d || 4); }

async function runBranch() {
  showError("br-error");
  const lo = Number($("sw-start").value), hi = Number($("sw-stop").value);
  const body = Object.assign(systemSpec(), {
    method: $("br-method").value, period: num("br-period"),
    omega: {start: hi, stop: lo},
  });
  let r;
  try { r = await api("POST", "/api/branch", body); } catch (e) { showError("br-error", e); return; }
  $("br-error").textContent = "continuing...";
  pollJob(r.job, (pts) => {
    for (const p of pts) branches.push(Object.assign({method: body.method}, p));
    drawResponse();
  }, (snap) => {
    $("br-error").textContent = snap && snap.status !== "done" ? `branch ${snap.status}: ${snap.error || ""}` : "";
  }, null, "br-error");
}

// -- point inspection --------------------------------------------------------------------------
function activeState(full) {
  // the sweep's final states are full 3-DOF states; a clamped system's y0 has fewer entries
  const names = (sysInfo && sysInfo.state_names) || [];
  const all = ["y_g1", "y_g2", "p", "y_g1_dot", "y_g2_dot", "p_dot"];
  return names.map((n) => full[all.indexOf(n)]);
}

function inspectSweepPoint(direction, index) {
  const pts = sweepPoints.filter((p) => p.direction === direction);
  const p = pts.find((q) => q.index === index);
  if (!p) return;
  let y0 = "";
  if (sweepMeta && sweepMeta.warm) {  // the point started from its predecessor's final state
    const prev = pts.find((q) => q.index === (direction === "up" ? index - 1 : index + 1));
    if (prev && prev.ok) y0 = activeState(prev.final_state).map(String).join(", ");  // exact
  }
  setOmega(p.value);
  $("in-y0").value = y0;
  $("in-transient").value = sweepMeta ? sweepMeta.settings.transient : $("sw-transient").value;
  $("in-periods").value = sweepMeta ? Math.max(sweepMeta.settings.periods, 16) : $("sw-periods").value;
  state.sel = {from: "sweep", direction, index, omega: p.value, at: {}};
  return inspect(`sweep ${direction}, \u03a9 = ${p.value.toFixed(4)}: ${p.kind}`);
}

let inspectSeq = 0;  // an answer that comes after a newer request (or a reset) is dropped

function clearInspection() {
  inspectSeq++;
  state.sel = null; lastInspect = null;
  for (const id of ["insp-class", "insp-lyap", "insp-regime", "insp-evidence"]) $(id).textContent = "-";
  for (const id of ["insp-period", "insp-lyap-err", "insp-reason", "insp-where"]) $(id).textContent = "";
  $("insp-class").style.color = "";
  delete $("insp-class").dataset.ready;
  delete $("insp-lyap").dataset.value;
  $("in-y0").value = "";
  showPlot("insp-plots", false);
}

async function inspect(where) {
  const t0 = performance.now(), seq = ++inspectSeq;
  showError("in-error");
  const y0t = $("in-y0").value.trim();
  let y0 = null;
  if (y0t) y0 = y0t.split(/[\s,]+/).filter((s) => s).map((s) => (Number.isFinite(Number(s)) ? Number(s) : s));
  const body = Object.assign(systemSpec(), {
    omega: omegaValue(), transient: num("in-transient"), periods: num("in-periods"),
    y0, observable: $("in-coord").value, at: (state.sel && state.sel.at) || {},
  });
  lastInspect = body;
  let r;
  try { r = await api("POST", "/api/simulate", body); } catch (e) {
    if (seq === inspectSeq) showError("in-error", e);
    return;
  }
  if (seq !== inspectSeq) return;
  window.geardynTimings.inspect_fetch_ms = performance.now() - t0;
  $("insp-where").textContent = where || "";
  renderInspection(r);
  await drawInspection(r, t0);
  window.geardynTimings.inspect_ms = performance.now() - t0;
  window.geardynTimings.inspect_compute_s = r.compute_s;
  $("insp-class").dataset.ready = "1";
  saveUrl();
}

function renderInspection(r) {
  if (!r.ok) {
    $("insp-class").textContent = "simulation failed";
    $("insp-reason").textContent = r.message;
    return;
  }
  const c = r["class"];
  $("insp-class").textContent = c.kind;
  $("insp-class").style.color = COLORS[c.kind];
  $("insp-period").textContent = c.period ? `(period ${c.period})` : "";
  $("insp-lyap").textContent = fmt(c.lyapunov);
  $("insp-lyap").dataset.value = c.lyapunov;
  $("insp-lyap-err").textContent = c.lyapunov_stderr !== null ? `\u00b1 ${fmt(c.lyapunov_stderr, 2)}` : "";
  $("insp-regime").textContent = Object.entries(r.regimes)
    .map(([k, v]) => `${k}: ${v.regime} (${fmt(v.impacts_per_period, 3)} impacts/period)`).join("; ");
  $("insp-evidence").textContent = c.evidence;
  $("insp-reason").textContent = c.reason;
}

async function drawInspection(r, t0) {
  if (!r.ok) return;
  showPlot("insp-plots", true);  // (shown before drawing: Plotly sizes a plot by its div)
  const c = $("in-coord").value;
  const m = {margin: {l: 55, r: 10, t: 28, b: 40}, showlegend: false};
  const cfg = {responsive: true};
  const tn = r.time;
  // the orbit first (phase plane with its Poincare points), then the other three
  const phase = () => Plotly.react("plot-phase", [{x: r.phase[c], y: r.phase[c + "_dot"], mode: "lines",
    line: {width: 0.6, color: "#345"}}, {x: r.poincare[c], y: r.poincare[c + "_dot"], mode: "markers",
    marker: {size: 4, color: "#d62728"}}],
    Object.assign({}, m, {title: {text: `phase plane (${c}, ${c}')`, font: {size: 12}},
                          xaxis: axis(c), yaxis: axis(c + "'")}), cfg);
  const time = () => Plotly.react("plot-time", ["y_g1", "y_g2", "p"].filter((k) => tn[k]).map((k) => ({
    x: tn.t, y: tn[k], mode: "lines", name: k, line: {width: k === c ? 1.6 : 0.8}})),
    Object.assign({}, m, {title: {text: "time history", font: {size: 12}}, showlegend: true,
                          xaxis: axis("t / forcing period"), yaxis: axis("")}), cfg);
  const pc = () => Plotly.react("plot-poincare", [{x: r.poincare[c], y: r.poincare[c + "_dot"],
    mode: "markers", marker: {size: 4, color: "#d62728"}}],
    Object.assign({}, m, {title: {text: `Poincare map (${r.poincare[c].length} points)`, font: {size: 12}},
                          xaxis: axis(c), yaxis: axis(c + "'")}), cfg);
  // spectral lines as stems: one path (hundreds of SVG bars would draw slowly)
  const sp = () => {
    const amp = r.spectrum.amplitude, fr = r.spectrum.frequency;
    const top = Math.max(...amp.filter((a) => a > 0), 1e-300), floor = top * 1e-7;
    const sx = [], sy = [];
    fr.forEach((f, i) => { if (amp[i] > floor) { sx.push(f, f, null); sy.push(floor, amp[i], null); } });
    return Plotly.react("plot-spectrum", [{x: sx, y: sy, mode: "lines",
      line: {color: "#345", width: 1.2}}],
      Object.assign({}, m, {title: {text: `spectrum of ${r.spectrum.observable}`, font: {size: 12}},
                            xaxis: axis("frequency / \u03a9_h"),
                            yaxis: axis("amplitude", {type: "log"})}), cfg);
  };
  await phase();
  if (t0 !== undefined) window.geardynTimings.orbit_ms = performance.now() - t0;
  await Promise.all([time(), pc(), sp()]);
}

// -- maps --------------------------------------------------------------------------------------
async function runBifurcation() {
  showError("bf-error");
  if (bfJob) await cancelJob(bfJob);
  const par = $("bf-parameter").value;
  const spec = {start: num("bf-start"), stop: num("bf-stop"), num: num("bf-num")};
  const body = Object.assign(systemSpec(), {
    parameter: par, direction: $("bf-direction").value, warm: $("bf-warm").value === "1",
    observable: $("bf-observable").value, transient: num("sw-transient"),
    periods: num("sw-periods"),
  });
  if (par === "omega") body.omega = spec; else { body.values = spec; body.omega = num("bf-omega"); }
  let r;
  try { r = await api("POST", "/api/sweep", body); } catch (e) { showError("bf-error", e); return; }
  bfJob = r.job; bfPoints = []; bfMeta = null;
  $("bf-cancel").disabled = false;
  $("dl-bf-nc").disabled = $("dl-bf-csv").disabled = true;
  saveUrl();
  pollJob(r.job, (pts, snap) => { bfMeta = snap.meta; bfPoints.push(...pts); drawBifurcation(); },
    (snap) => {
      $("bf-cancel").disabled = true;
      if (snap && snap.status === "done") $("dl-bf-nc").disabled = $("dl-bf-csv").disabled = false;
      drawBifurcation();
    }, "bf-bar", "bf-text");
}

function drawBifurcation() {
  if (!bfJob) { showPlot("plot-bifurcation", false); return Promise.resolve(); }
  const traces = [], seen = new Set();
  const par = bfMeta ? bfMeta.parameter : $("bf-parameter").value;
  for (const d of ["up", "down"]) {
    const pts = bfPoints.filter((p) => p.direction === d && p.ok);
    if (!pts.length) continue;
    const x = [], y = [], col = [], cd = [], txt = [];
    for (const p of pts) {
      seen.add(p.kind);
      for (const v of p.poincare) {
        x.push(p.value); y.push(v); col.push(COLORS[p.kind]); cd.push([d, p.index]); txt.push(p.kind);
      }
    }
    // coloured by class point by point: the class legend below says what the colours are
    traces.push({x, y, mode: "markers", type: "scattergl", name: d, customdata: cd, text: txt,
                 showlegend: false, marker: {size: 3, color: col},
                 hovertemplate: `${par} = %{x:.5g}<br>%{y:.4g}<br>%{text}<extra>${d} sweep</extra>`});
  }
  for (const k of CLASSES) {  // legend of the classes on the diagram
    if (!seen.has(k)) continue;
    traces.push({x: [null], y: [null], mode: "markers", name: k,
                 marker: {color: COLORS[k], size: 9}, hoverinfo: "skip"});
  }
  return draw("plot-bifurcation", traces, {
    margin: {l: 60, r: 10, t: 10, b: 45}, hovermode: "closest", showlegend: true,
    legend: {font: {size: 10}}, xaxis: axis(par), yaxis: axis(`Poincare ${$("bf-observable").value}`),
  });
}

function inspectBifurcation(direction, index) {
  const p = bfPoints.find((q) => q.direction === direction && q.index === index);
  if (!p) return;
  const par = bfMeta.parameter;
  $("in-y0").value = "";
  $("in-transient").value = bfMeta.settings.transient;
  $("in-periods").value = bfMeta.settings.periods;
  if (par === "omega") { setOmega(p.value); state.sel = {from: "bifurcation", omega: p.value, at: {}}; }
  else { $("in-omega").value = $("bf-omega").value; state.sel = {from: "bifurcation", at: {[par]: p.value}}; }
  return inspect(`bifurcation diagram, ${par} = ${fmt(p.value, 5)}: ${p.kind}`);
}

async function runMap() {
  showError("mp-error");
  if (mpJob) await cancelJob(mpJob);
  const body = Object.assign(systemSpec(), {
    x: {name: $("mp-x").value, start: num("mp-x-start"), stop: num("mp-x-stop"), num: num("mp-x-num")},
    y: {name: $("mp-y").value, start: num("mp-y-start"), stop: num("mp-y-stop"), num: num("mp-y-num")},
    omega: num("mp-omega"), transient: num("sw-transient"), periods: num("sw-periods"),
  });
  let r;
  try { r = await api("POST", "/api/map", body); } catch (e) { showError("mp-error", e); return; }
  mpJob = r.job; mpPoints = []; mpMeta = null;
  $("mp-cancel").disabled = false;
  $("dl-mp-nc").disabled = $("dl-mp-csv").disabled = true;
  saveUrl();
  pollJob(r.job, (pts, snap) => { mpMeta = snap.meta; mpPoints.push(...pts); drawMap(); },
    (snap) => {
      $("mp-cancel").disabled = true;
      if (snap && snap.status === "done") $("dl-mp-nc").disabled = $("dl-mp-csv").disabled = false;
      drawMap();
    }, "mp-bar", "mp-text");
}

function drawMap() {
  if (!mpMeta) return Promise.resolve();
  const layer = $("mp-layer").value;
  const xv = mpMeta.x.values, yv = mpMeta.y.values;
  const z = yv.map(() => xv.map(() => null)), text = yv.map(() => xv.map(() => ""));
  for (const p of mpPoints) {
    let v;
    if (layer === "class") v = CLASSES.indexOf(p.ok ? p.kind : "failed");
    else if (layer === "lyapunov") v = p.lyapunov;
    else v = REGIMES.indexOf(p.regime.p);
    z[p.iy][p.ix] = v;
    text[p.iy][p.ix] = `${p.kind}, \u03bb=${fmt(p.lyapunov)}, ${p.regime.p}`;
  }
  let trace = {x: xv, y: yv, z, text, type: "heatmap", hovertemplate: "%{x:.4g}, %{y:.4g}<br>%{text}<extra></extra>"};
  if (layer === "class") {
    const n = CLASSES.length;
    trace.colorscale = CLASSES.flatMap((k, i) => [[i / n, COLORS[k]], [(i + 1) / n, COLORS[k]]]);
    trace.zmin = -0.5; trace.zmax = n - 0.5;
    trace.colorbar = {tickvals: CLASSES.map((_, i) => i), ticktext: CLASSES};
  } else if (layer === "regime") {
    trace.zmin = -0.5; trace.zmax = REGIMES.length - 0.5;
    trace.colorscale = "Viridis";
    trace.colorbar = {tickvals: REGIMES.map((_, i) => i), ticktext: REGIMES};
  } else {
    trace.colorscale = "RdBu"; trace.reversescale = true; trace.zmid = 0;
    trace.colorbar = {title: {text: "\u03bb"}};
  }
  return draw("plot-map", [trace], {
    margin: {l: 60, r: 10, t: 10, b: 45}, xaxis: axis(mpMeta.x.name), yaxis: axis(mpMeta.y.name),
  });
}

function inspectMap(ix, iy) {
  const p = mpPoints.find((q) => q.ix === ix && q.iy === iy);
  if (!p) return;
  const at = {};
  let omega;
  if (mpMeta.x.name === "omega") omega = p.x; else at[mpMeta.x.name] = p.x;
  if (mpMeta.y.name === "omega") omega = p.y; else at[mpMeta.y.name] = p.y;
  if (omega === undefined) $("in-omega").value = $("mp-omega").value; else setOmega(omega);
  $("in-y0").value = "";
  $("in-transient").value = mpMeta.settings.transient;
  $("in-periods").value = mpMeta.settings.periods;
  state.sel = {from: "map", at};
  if (omega !== undefined) state.sel.omega = omega;
  return inspect(`map cell ${mpMeta.x.name} = ${fmt(p.x, 5)}, ${mpMeta.y.name} = ${fmt(p.y, 5)}: ${p.kind}`);
}

// -- downloads ---------------------------------------------------------------------------------
function download(url) {
  const a = document.createElement("a");
  a.href = url; a.download = "";
  document.body.append(a); a.click(); a.remove();
}

async function downloadPoint(fmtName) {
  if (!lastInspect) return;
  const r = await fetch("/api/simulate?format=" + fmtName, {method: "POST",
    headers: {"content-type": "application/json"}, body: JSON.stringify(lastInspect)});
  if (!r.ok) { showError("in-error", new Error((await r.json()).error)); return; }
  const blob = await r.blob();
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = `geardyn-point-${Number(Number(lastInspect.omega).toPrecision(6))}.${fmtName}`;
  document.body.append(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function png(div, name) {
  return Plotly.downloadImage(div, {format: "png", filename: name, width: 1200, height: 600});
}

// -- wiring ------------------------------------------------------------------------------------
function setTab(tab) {
  state.tab = tab;
  for (const b of document.querySelectorAll("nav .tab")) b.classList.toggle("active", b.dataset.tab === tab);
  $("view-response").classList.toggle("hidden", tab !== "response");
  $("view-maps").classList.toggle("hidden", tab !== "maps");
  window.dispatchEvent(new Event("resize"));
  saveUrl();
}

async function main() {
  const restored = loadUrl();
  try {
    for (const f of (await api("GET", "/api")).physical_fields || []) physicalFields[f.name] = f;
  } catch (e) { /* the SI fields without units */ }
  const list = await api("GET", "/api/presets");
  for (const p of list) $("preset").add(new Option(`${p.name}${p.figure ? " (" + p.figure + ")" : ""}`, p.name));
  for (const sel of ["bf-parameter", "mp-x", "mp-y"]) {
    for (const p of SWEEP_PARAMS) $(sel).add(new Option(p, p));
  }
  $("bf-parameter").value = "omega"; $("mp-x").value = "omega"; $("mp-y").value = "Fm";
  $(state.mode === "si" ? "mode-si" : "mode-dimless").checked = true;
  const keep = Object.keys(state.set).length > 0;
  await selectPreset(list.some((p) => p.name === state.preset) ? state.preset : "fig17", keep);
  for (const [id, v] of Object.entries(restored.inputs)) $(id).value = v;
  // a restored point's exact Omega, where the box shows it rounded
  const so = restored.sel && restored.sel.omega;
  if (typeof so === "number" && String(Number(so.toPrecision(6))) === $("in-omega").value) setOmega(so);
  setTab(state.tab);

  // a new preset, or the preset again: the errors and the point shown were of another system
  $("preset").addEventListener("change", () => {
    clearErrors(); clearInspection(); selectPreset($("preset").value, false);
  });
  for (const r of document.querySelectorAll("input[name=mode]")) {
    r.addEventListener("change", () => { state.mode = r.value; buildFields(); validateSystem(); });
  }
  $("reset-system").addEventListener("click", async () => {
    state.phys = Object.assign({}, SI_DEFAULTS);
    clearErrors(); clearInspection();
    await selectPreset(state.preset, false);
    saveUrl();  // (without the point: validateSystem saves only a valid system)
  });
  for (const b of document.querySelectorAll("nav .tab")) b.addEventListener("click", () => setTab(b.dataset.tab));
  $("sw-run").addEventListener("click", runSweep);
  $("sw-cancel").addEventListener("click", () => sweepJob && cancelJob(sweepJob));
  $("sw-measure").addEventListener("change", () => { drawResponse(); saveUrl(); });
  $("br-run").addEventListener("click", runBranch);
  $("in-run").addEventListener("click", () => { state.sel = Object.assign({}, state.sel || {}, {from: "manual"}); inspect("manual"); });
  $("in-coord").addEventListener("change", () => inspect($("insp-where").textContent));
  $("bf-run").addEventListener("click", runBifurcation);
  $("bf-cancel").addEventListener("click", () => bfJob && cancelJob(bfJob));
  $("mp-run").addEventListener("click", runMap);
  $("mp-cancel").addEventListener("click", () => mpJob && cancelJob(mpJob));
  $("mp-layer").addEventListener("change", () => { drawMap(); saveUrl(); });
  $("dl-sweep-nc").addEventListener("click", () => download(`/api/jobs/${sweepJob}/result.nc`));
  $("dl-sweep-csv").addEventListener("click", () => download(`/api/jobs/${sweepJob}/result.csv`));
  $("dl-sweep-png").addEventListener("click", () => png("plot-response", "geardyn-response"));
  $("dl-bf-nc").addEventListener("click", () => download(`/api/jobs/${bfJob}/result.nc`));
  $("dl-bf-csv").addEventListener("click", () => download(`/api/jobs/${bfJob}/result.csv`));
  $("dl-bf-png").addEventListener("click", () => png("plot-bifurcation", "geardyn-bifurcation"));
  $("dl-mp-nc").addEventListener("click", () => download(`/api/jobs/${mpJob}/result.nc`));
  $("dl-mp-csv").addEventListener("click", () => download(`/api/jobs/${mpJob}/result.csv`));
  $("dl-mp-png").addEventListener("click", () => png("plot-map", "geardyn-map"));
  $("dl-pt-nc").addEventListener("click", () => downloadPoint("nc"));
  $("dl-pt-csv").addEventListener("click", () => downloadPoint("csv"));
  for (const id of URL_INPUTS) $(id).addEventListener("change", saveUrl);

  CLICKS["plot-response"] = (ev) => {
    const pt = ev.points.find((p) => p.customdata);
    if (pt) inspectSweepPoint(pt.customdata[0], pt.customdata[1]);
  };
  CLICKS["plot-bifurcation"] = (ev) => {
    const pt = ev.points.find((p) => p.customdata);
    if (pt) inspectBifurcation(pt.customdata[0], pt.customdata[1]);
  };
  CLICKS["plot-map"] = (ev) => {
    const p = ev.points[0];
    if (p && mpMeta) inspectMap(mpMeta.x.values.indexOf(p.x), mpMeta.y.values.indexOf(p.y));
  };
  // no plot is drawn before it has data: each shows its hint until then
  await drawResponse();
  await drawBifurcation();
  // a shared URL with a selection shows that point again (one quick simulation)
  if (restored.sel) { state.sel = restored.sel; inspect("from the URL"); }
  $("status-line").textContent = "ready";
  document.body.dataset.ready = "1";
}

main().catch((e) => { $("status-line").textContent = "error: " + e.message; });

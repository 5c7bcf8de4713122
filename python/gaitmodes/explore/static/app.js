// gaitmodes explore: the page. Everything it shows comes from the server:
// the engine's states and events, its gait analysis, and (in the first
// message) the package's vocabularies, colours and the paper's cases. Plain
// canvas, no libraries: nothing is fetched from anywhere but this server.
// Every panel is drawn by one function into a 2D context: the page's canvases
// (at the screen's pixel ratio), the PNG export, and an SVG context for the
// vector export, so the three are the same drawing.
"use strict";

const PARAMS = ["g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B"];
const SPAN = 20; // time units the scrolling views show
const FONT = "system-ui, -apple-system, 'Segoe UI', sans-serif";
const TEXT = 12; // px: the smallest text drawn
const INK = "#222", MUTED = "#666", RULE = "#bbb", FAINT = "#e6e6e6";
const $ = (id) => document.getElementById(id);

const view = {
  hello: null,
  ws: null,
  queue: [], // what to do with each reply, in the order the messages went
  paused: false,
  waiting: false,
  lastWall: null,
  t: [], theta: [], mu: [],
  touchdowns: [[], [], [], []], liftoffs: [[], [], [], []],
  gait: null, omega: 0.7, time: 0,
  windows: [], // [omega, gait, t] of each completed window
  rows: {}, // preset -> {up: [...], down: [...], held: [...]}, each [omega, gait, t]
  ramp: null, // {preset, t0, up, down} of the ramp running, from the server's reply
  origin: { t0: 0, kind: "start", text: "" }, // where the run shown came from
  ensemble: null,
  frames: 0,
  params: null,
  drawMs: [],
  texts: [], // every text drawn this frame: {panel, text, x0, y0, x1, y1, size}
  exportTitle: null,
  urlStep: null, // the step of the run the URL holds
};
window.gaitmodes = view; // for tests and users' scripts

// ---- the connection ---------------------------------------------------------

function send(msg, then = null) {
  if (!view.ws || view.ws.readyState !== WebSocket.OPEN) return false;
  view.ws.send(JSON.stringify(msg));
  view.queue.push({ type: msg.type, then });
  return true;
}

function setError(text) { $("error").textContent = text || ""; }

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  view.ws = ws;
  ws.onopen = () => { $("status").textContent = "connected"; };
  ws.onclose = () => { $("status").textContent = "disconnected"; };
  ws.onmessage = (ev) => receive(JSON.parse(ev.data));
}

function receive(m) {
  if (m.type === "hello") { start(m); return; }
  // Every message gets one reply, in order: this one answers the oldest.
  const asked = view.queue.shift() || { type: null, then: null };
  if (asked.type === "advance") view.waiting = false;
  if (m.type === "error") { setError(m.error); return; }
  if (m.type === "frame") {
    takeFrame(m);
    if (m.error) setError(m.error);
  } else if (m.type === "ok") {
    setError("");
  }
  if (asked.then) asked.then(m);
}

function start(m) {
  view.hello = m;
  buildFigure1(m.figure1);
  buildLegend();
  $("ramp-hint").textContent = rampHint();
  const fromUrl = readUrl();
  const given = (fromUrl && fromUrl.settings) || {};
  if (given.preset) $("preset").value = given.preset;
  buildParams(m.presets[$("preset").value]);
  view.params = { n: m.presets[$("preset").value].n };
  applySettings(given);
  if (fromUrl && fromUrl.run) {
    send({ type: "load", run: fromUrl.run }, (r) => { if (r.type === "ok") setOrigin("loaded", 0, "a run loaded from the link, replayed to where it was"); });
  } else {
    send({ type: "set", preset: $("preset").value });
    sendControls();
    // A start of its own (e.g. the paper's: every leg at 3π/2, then the ramp).
    const st = fromUrl && fromUrl.start;
    if (st) {
      if (st.seed !== undefined) send({ type: "reset", seed: st.seed, init: st.init ?? null }, (r) => resetDone(r, st.seed, st.init));
      if (st.ramp) send({ type: "ramp", ...st.ramp }, rampDone);
    }
  }
  new ResizeObserver(() => { view.resized = true; }).observe($("views"));
  requestAnimationFrame(tick);
}

function takeFrame(m) {
  view.time = m.time;
  view.omega = m.omega;
  const keep = (arr) => arr.length > 8000 ? arr.splice(0, arr.length - 8000) : null;
  for (let k = 0; k < m.t.length; k++) {
    view.t.push(m.t[k]); view.theta.push(m.theta[k]); view.mu.push(m.mu[k]);
  }
  keep(view.t); keep(view.theta); keep(view.mu);
  for (let i = 0; i < 4; i++) {
    view.touchdowns[i].push(...m.touchdowns[i]);
    view.liftoffs[i].push(...m.liftoffs[i]);
    keep(view.touchdowns[i]); keep(view.liftoffs[i]);
  }
  // Every window this frame completed (several if a frame is longer than a window).
  for (const gw of m.windows || []) {
    const w = [gw.omega, gw.gait, gw.window[1]];
    view.windows.push(w);
    if (view.windows.length > 5000) view.windows.shift();
    addToRows(w);
  }
  view.gait = m.gait;
  view.ensemble = m.ensemble;
  view.ensembleWindow = m.ensemble_window;
  // During a ramp the slider follows ω.
  if (view.ramp && m.time <= view.ramp.down + 1e-9) {
    $("omega").value = m.omega;
    $("omega-value").textContent = fmt(m.omega);
  }
  readout();
}

function addToRows(w) {
  const preset = $("preset").value;
  const rows = view.rows[preset] || (view.rows[preset] = { up: [], down: [], held: [] });
  const r = view.ramp;
  const t = w[2];
  let dir = "held";
  if (r && r.preset === preset && t > r.t0 && t <= r.up + 1e-9) dir = "up";
  else if (r && r.preset === preset && t > r.up && t <= r.down + 1e-9) dir = "down";
  rows[dir].push(w);
  if (rows.held.length > 600) rows.held.shift();
}

const fmt = (x, d = 2) => (x === null || x === undefined || Number.isNaN(Number(x))) ? "–" : Number(x).toFixed(d);

function legsOf(values, d = 2, skipFirst = false) {
  const legs = view.hello.legs;
  return values.map((x, i) => (skipFirst && i === 0) ? null : `${legs[i]} ${fmt(x, d)}`).filter((s) => s).join("  ");
}

function readout() {
  const g = view.gait;
  $("gait-label").textContent = g ? g.gait : "…";
  $("gait-label").style.color = g ? view.hello.colors[g.gait] : "";
  $("sequence").textContent = g && g.sequence ? `(${g.sequence})` : "";
  $("omega-now").textContent = fmt(view.omega, 3);
  $("time").textContent = fmt(view.time - view.origin.t0, 1);
  $("period").textContent = g ? fmt(g.stride_period) : "–";
  $("duty").textContent = g ? legsOf(g.duty_factor) : "–";
  $("lag").textContent = g ? legsOf(g.phase_lag, 2, true) : "–";
  $("lock").textContent = g ? legsOf(g.lock, 2, true) : "–";
}

// ---- where the run came from: the hysteresis note ---------------------------

function setOrigin(kind, t0, text) {
  view.origin = { t0, kind, text };
  const note = $("origin-note");
  note.hidden = true;
  note.textContent = "";
}

function carried(what) {
  // The state carries over: the gait shown may depend on where the run came from.
  const g = view.gait;
  const from = g ? `the ${g.gait} at ω = ${fmt(view.omega)}` : `ω = ${fmt(view.omega)}`;
  const note = $("origin-note");
  note.hidden = false;
  note.textContent = `This run carried on from ${from} (${what}). The gait shown can depend on ` +
    "where it came from: that is the model's hysteresis (Fig. 1i–j). For the gait from random " +
    "phases, press “reset phases” or one of the paper's cases.";
}

function resetDone(r, seed, init) {
  if (r.type !== "ok") return;
  clearTraces();
  const at = view.hello && Math.abs(init - view.hello.ramp.init) < 1e-9 ? "3π/2" : fmt(init, 3);
  const phases = init === null || init === undefined ? `random phases (seed ${seed})` : `every leg at θ = ${at} (seed ${seed})`;
  setOrigin("reset", r.time, phases);
  const note = $("reset-note");
  note.hidden = false;
  note.textContent = `Reset: ${phases}, the body at rest and t from 0. Kept: ω, the model, the method and dt.`;
}

function clearTraces() {
  view.t = []; view.theta = []; view.mu = [];
  view.touchdowns = [[], [], [], []]; view.liftoffs = [[], [], [], []];
}

// ---- controls -------------------------------------------------------------

function sym(name) {
  // "γ_P" as HTML: γ<sub>P</sub>.
  const s = view.hello.symbols[name] || name;
  const [base, sub] = s.split("_");
  const el = document.createElement("span");
  el.className = "name";
  el.append(base);
  if (sub) { const e = document.createElement("sub"); e.textContent = sub; el.append(e); }
  return el;
}

function buildParams(p) {
  const box = $("params");
  box.querySelectorAll("label, table, p").forEach((l) => l.remove());
  for (const name of PARAMS) {
    const label = document.createElement("label");
    label.title = view.hello.meanings[name] || name;
    const left = sym(name);
    const cap = document.createElement("span");
    cap.className = "caption"; cap.textContent = view.hello.meanings[name] || "";
    left.append(cap);
    label.append(left);
    const input = document.createElement("input");
    input.type = "number"; input.step = "0.1"; input.id = "param-" + name; input.value = p[name];
    input.setAttribute("aria-label", name);
    input.addEventListener("change", () => { changed("a parameter changed"); sendControls(); writeUrl(); });
    label.appendChild(input);
    box.appendChild(label);
  }
  // The coupling n: a leg's row, a mode's column.
  const cap = document.createElement("p");
  cap.className = "hint"; cap.textContent = view.hello.meanings.n || "";
  box.appendChild(cap);
  const table = document.createElement("table");
  table.id = "coupling";
  const head = table.insertRow();
  head.insertCell().textContent = "n";
  for (const m of view.hello.modes) head.insertCell().textContent = m;
  view.hello.legs.forEach((leg, i) => {
    const row = table.insertRow();
    row.insertCell().textContent = leg;
    for (let j = 0; j < 3; j++) {
      const input = document.createElement("input");
      input.type = "number"; input.step = "0.5"; input.id = `n-${i}-${j}`; input.value = p.n[i][j];
      input.className = "cell"; input.setAttribute("aria-label", `n ${leg} ${view.hello.modes[j]}`);
      input.addEventListener("change", () => { changed("the coupling changed"); sendControls(); writeUrl(); });
      row.insertCell().appendChild(input);
    }
  });
  box.appendChild(table);
}

function buildFigure1(cases) {
  const box = $("figure1");
  box.textContent = "";
  for (const c of cases) {
    const b = document.createElement("button");
    b.id = "fig-" + c.panel;
    b.dataset.panel = c.panel;
    b.title = `Fig. ${c.panel}: ${c.preset}, ω = ${c.omega}, random phases, read at t ∈ [${c.read[0]}, ${c.read[1]}]; the paper: ${c.gait}`;
    b.append(c.panel);
    const small = document.createElement("small");
    small.textContent = `${c.preset} ${c.omega}`;
    b.append(small);
    b.addEventListener("click", () => paperCase(c));
    box.appendChild(b);
  }
  const c0 = cases[0];
  $("figure1-hint").textContent = `Each starts from random phases (a new seed), with ${c0.method}, dt = ${c0.dt}, σ = 0, runs unseen to t = ${c0.read[0]}, then plays on through the window the paper reads (t ∈ [${c0.read[0]}, ${c0.read[1]}]).`;
}

function paperCase(c) {
  const p = view.hello.presets[c.preset];
  $("preset").value = c.preset;
  buildParams(p);
  applySettings({ omega: c.omega, sigma: c.sigma, method: c.method, dt: c.dt });
  const seed = newSeed();
  view.ramp = null;
  send({ type: "set", preset: c.preset, omega: c.omega, sigma: c.sigma, method: c.method, dt: c.dt });
  send({ type: "reset", seed, init: null }, (r) => resetDone(r, seed, null));
  $("status").textContent = `Fig. ${c.panel}: running to t = ${c.read[0]}…`;
  send({ type: "skip", span: c.read[0] }, (r) => {
    $("status").textContent = "connected";
    if (r.type !== "ok") return;
    clearTraces();
    view.time = r.time;
    view.gait = r.gait || null; // the last window run unseen: the label until the next frame
    readout();
    document.querySelectorAll("#figure1 button").forEach((b) => b.classList.toggle("on", b === $("fig-" + c.panel)));
    const note = $("reset-note");
    note.hidden = false;
    note.textContent = `Fig. ${c.panel}: ${c.preset}, ω = ${c.omega}, from random phases (seed ${seed}), run unseen to t = ${c.read[0]}; the paper reads t ∈ [${c.read[0]}, ${c.read[1]}] and reports a ${c.gait}.`;
  });
  view.params = { n: p.n };
  writeUrl();
}

function newSeed() {
  const seed = Math.floor(Math.random() * 1e6);
  $("seed").value = seed;
  return seed;
}

function rampHint() {
  const r = view.hello.ramp, rate = Number($("ramp-rate").value);
  const times = r.paper_rate > 0 ? rate / r.paper_rate : NaN;
  const span = 2 * (r.hi - r.lo) / rate;
  const [m, e] = r.paper_rate.toExponential(0).split("e");
  const sup = (k) => String(k).replace(/-/g, "⁻").replace(/\d/g, (c) => "⁰¹²³⁴⁵⁶⁷⁸⁹"[c]);
  const paper = (m === "1" ? "" : `${m}·`) + "10" + sup(Number(e));
  return `From every leg at θ = 3π/2 (the seed above), σ = ${r.sigma} and ${r.method} (noise leaves the ` +
    `symmetric start), ω ${r.lo} → ${r.hi} → ${r.lo}: ${fmt(times, times < 10 ? 1 : 0)}× the paper's rate ` +
    `of ${paper}, ${Math.round(span)} time units.`;
}

function startRamp() {
  const r = view.hello.ramp;
  const rate = Number($("ramp-rate").value);
  const seed = Math.max(0, Math.floor(Number($("seed").value) || 0));
  const controls = { sigma: Number($("sigma").value), method: $("method").value };
  if (!(controls.sigma > 0)) controls.sigma = r.sigma;
  if (controls.method === "rk4") controls.method = r.method; // RK4 takes no noise
  applySettings(controls);
  send({ type: "set", ...controls });
  const preset = $("preset").value;
  send({ type: "ramp", lo: r.lo, hi: r.hi, rate, seed, init: r.init }, (m) => {
    if (m.type !== "ok") return;
    rampDone(m, preset);
    resetDone(m, seed, r.init);
    $("reset-note").textContent += ` Ramp at ${rate} a time unit (σ = ${controls.sigma}, ${controls.method}).`;
  });
  writeUrl();
}

function rampDone(m, preset = $("preset").value) {
  if (m.type !== "ok" || !m.ramp) return;
  const [t0, up, down] = m.ramp;
  view.ramp = { preset, t0, up, down };
  // A preset's rows show its latest ramp.
  const rows = view.rows[preset] || (view.rows[preset] = { up: [], down: [], held: [] });
  rows.up = []; rows.down = [];
  view.windows = [];
}

function coupling() {
  return [0, 1, 2, 3].map((i) => [0, 1, 2].map((j) => Number($(`n-${i}-${j}`).value)));
}

function settings() {
  const params = {};
  for (const name of PARAMS) params[name] = Number($("param-" + name).value);
  return {
    preset: $("preset").value, omega: Number($("omega").value), speed: Number($("speed").value),
    sigma: Number($("sigma").value), method: $("method").value, dt: Number($("dt").value), params,
    coupling: coupling(), seed: Number($("seed").value), rampRate: Number($("ramp-rate").value),
  };
}

function applySettings(s) {
  if (s.preset) $("preset").value = s.preset;
  if (s.omega) $("omega").value = s.omega;
  if (s.speed) $("speed").value = s.speed;
  if (s.sigma !== undefined) $("sigma").value = s.sigma;
  if (s.method) $("method").value = s.method;
  if (s.dt) $("dt").value = s.dt;
  if (s.seed !== undefined) $("seed").value = s.seed;
  if (s.rampRate) $("ramp-rate").value = s.rampRate;
  if (s.params) for (const k of PARAMS) if (k in s.params) $("param-" + k).value = s.params[k];
  if (s.coupling) s.coupling.forEach((row, i) => row.forEach((x, j) => { $(`n-${i}-${j}`).value = x; }));
  $("omega-value").textContent = fmt($("omega").value);
  $("speed-value").textContent = $("speed").value;
  if (view.hello) $("ramp-hint").textContent = rampHint();
}

function sendControls() {
  const s = settings();
  send({
    type: "set", omega: s.omega, params: s.params, sigma: s.sigma, method: s.method, dt: s.dt,
    coupling: s.coupling,
  });
  view.params = { n: s.coupling };
}

function changed(what) {
  // A control moved without a reset: the state carries over.
  if (view.ramp && view.time <= view.ramp.down) view.ramp = null; // a hand on ω ends the ramp
  document.querySelectorAll("#figure1 button.on").forEach((b) => b.classList.remove("on"));
  carried(what);
}

function exportRun(cb) {
  send({ type: "export", id: 0 }, (m) => { if (m.type === "run") cb(m.run); });
}

function writeUrl(now = false) {
  // The URL is the run on screen: written at once on a pause (so a link
  // shared right after pausing is the paused run), and otherwise at most once
  // a second (each is an export message). The replies come in the order the
  // exports were sent, so the last one written is of the last one asked for.
  if (now) {
    clearTimeout(view.urlTimer); view.urlTimer = null;
    urlNow();
    return;
  }
  if (view.urlTimer) return;
  view.urlTimer = setTimeout(() => { view.urlTimer = null; urlNow(); }, 1000);
}

function urlNow() {
  view.urlAsked = performance.now();
  exportRun((run) => {
    const state = { settings: settings(), run };  // the run replaces any start
    history.replaceState(null, "", "#" + encodeURIComponent(JSON.stringify(state)));
    view.urlStep = run.step;
  });
}

function readUrl() {
  if (location.hash.length < 2) return null;
  try { return JSON.parse(decodeURIComponent(location.hash.slice(1))); } catch (e) { return null; }
}

function download(name, type, text) {
  const a = document.createElement("a");
  a.href = typeof text === "string" && text.startsWith("data:") ? text
    : URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a); a.click(); a.remove();
}

function wire() {
  $("omega").addEventListener("input", () => {
    $("omega-value").textContent = fmt($("omega").value);
    view.omegaDirty = true; // sent by the loop, at most every 50 ms
    if (!view.omegaNoted) { changed(`ω moved to ${fmt($("omega").value)}`); view.omegaNoted = true; }
  });
  $("omega").addEventListener("change", () => { view.omegaNoted = false; changed(`ω moved to ${fmt($("omega").value)}`); });
  $("speed").addEventListener("input", () => { $("speed-value").textContent = $("speed").value; writeUrl(); });
  $("ramp-rate").addEventListener("input", () => { $("ramp-hint").textContent = rampHint(); });
  $("preset").addEventListener("change", () => {
    buildParams(view.hello.presets[$("preset").value]);
    view.params = { n: view.hello.presets[$("preset").value].n };
    changed(`the preset changed to ${$("preset").value}`);
    send({ type: "set", preset: $("preset").value, omega: Number($("omega").value) });
    writeUrl();
  });
  for (const id of ["sigma", "method", "dt"]) $(id).addEventListener("change", () => { sendControls(); writeUrl(); });
  $("pause").addEventListener("click", () => {
    view.paused = !view.paused; $("pause").textContent = view.paused ? "play" : "pause";
    $("pause").classList.toggle("on", view.paused);
    if (view.paused) writeUrl(true);
  });
  $("kick").addEventListener("click", () => { changed("a kick moved the phases"); send({ type: "kick", size: 1.0 }); writeUrl(); });
  $("reset").addEventListener("click", () => {
    const seed = newSeed();
    view.ramp = null;
    document.querySelectorAll("#figure1 button.on").forEach((b) => b.classList.remove("on"));
    send({ type: "reset", seed }, (r) => resetDone(r, seed, null)); writeUrl();
  });
  $("ramp").addEventListener("click", startRamp);
  $("ensemble-n").addEventListener("change", () => send({ type: "ensemble", n: Number($("ensemble-n").value) }));
  $("export-json").addEventListener("click", () => exportRun((run) =>
    download("gaitmodes-run.json", "application/json", JSON.stringify(run, null, 1))));
  $("export-csv").addEventListener("click", () => download("gaitmodes-events.csv", "text/csv", eventsCsv()));
  $("export-png").addEventListener("click", () => download("gaitmodes-view.png", "image/png", viewPng()));
  $("export-svg").addEventListener("click", () => download("gaitmodes-view.svg", "image/svg+xml", viewSvg()));
  $("export-py").addEventListener("click", () => exportRun((run) =>
    download("gaitmodes_replay.py", "text/x-python", pythonSnippet(run))));
}

function eventsCsv() {
  const legs = view.hello.legs;
  const rows = ["leg,event,time"];
  for (let i = 0; i < 4; i++) {
    for (const t of view.touchdowns[i]) rows.push(`${legs[i]},touchdown,${t}`);
    for (const t of view.liftoffs[i]) rows.push(`${legs[i]},liftoff,${t}`);
  }
  return rows.join("\n") + "\n";
}

function pythonSnippet(run) {
  return [
    "# Replays this explorer run with gaitmodes, bit for bit.",
    "import json",
    "from gaitmodes.explore.session import replay",
    "",
    `RUN = json.loads(${JSON.stringify(JSON.stringify(run))})`,
    "session = replay(RUN)",
    "print(session.labels[-1] if session.labels else None)  # (step, gait) of the last window",
    "",
  ].join("\n");
}

// Every colour from the server's hello: the report's own definitions (gaitmodes.plot),
// with neutral stand-ins until it has come.
function palette() {
  const h = view.hello;
  if (!h || !h.mode_colors) {
    return { modes: ["#888", "#888", "#888"], stance: "#333", swing: "#ccc", gaits: {}, widths: [2, 2, 2] };
  }
  return { modes: h.modes.map((m) => h.mode_colors[m]), stance: h.stance_color, swing: h.swing_color,
           gaits: h.colors, widths: h.mode_widths || [2, 2, 2] };
}

// ---- the legend ----------------------------------------------------------------

function buildLegend() {
  const box = $("legend");
  box.textContent = "";
  const h = view.hello, p = palette();
  const group = (title) => {
    const g = document.createElement("div"); g.className = "group";
    const b = document.createElement("b"); b.textContent = title; g.append(b);
    box.append(g); return g;
  };
  const chip = (g, color, text, cls = "chip") => {
    const k = document.createElement("span"); k.className = "key";
    const c = document.createElement("span"); c.className = cls;
    if (cls === "chip") c.style.background = color; else { c.style.borderTopColor = color; c.style.borderTopWidth = "3px"; }
    c.dataset.color = color;
    k.append(c, text); g.append(k);
  };
  const gaits = group("gait");
  for (const name of h.gaits) chip(gaits, h.colors[name], name);
  const feet = group("feet");
  chip(feet, p.stance, "stance (on the ground)");
  chip(feet, p.swing, "swing (in the air)");
  const modes = group("modes");
  h.modes.forEach((m, j) => {
    const k = document.createElement("span"); k.className = "key";
    const c = document.createElement("span"); c.className = "line";
    c.style.borderTopColor = p.modes[j]; c.style.borderTopWidth = "3px"; c.dataset.color = p.modes[j];
    const s = document.createElement("span"); s.append("μ"); const sub = document.createElement("sub"); sub.textContent = m; s.append(sub);
    k.append(c, s, ` ${({ P: "roll", T: "twist", B: "pitch" })[m] || ""}`); modes.append(k);
  });
  const legs = group("legs");
  for (const leg of h.legs) {
    const k = document.createElement("span"); k.className = "key";
    const c = document.createElement("canvas"); c.width = 14; c.height = 14; c.style.width = "14px"; c.style.height = "14px";
    const g = c.getContext("2d"); marker(g, h.leg_markers[leg], 7, 7, 5, INK, "#fff");
    k.append(c, leg); legs.append(k);
  }
}

// ---- the loop ---------------------------------------------------------------

function tick(now) {
  if (view.omegaDirty && (!view.omegaSent || now - view.omegaSent > 50)) {
    view.omegaDirty = false; view.omegaSent = now;
    send({ type: "set", omega: Number($("omega").value) });
    writeUrl();
  }
  if (view.lastWall !== null && !view.paused && !view.waiting) {
    const wall = Math.min(0.1, (now - view.lastWall) / 1000);
    const dt = Number($("dt").value) || 0.01;
    // Within the server's limits: its span, and the steps one frame may show.
    const lim = view.hello.limits;
    const most = Math.min(lim.span, (lim.frame_steps || Infinity) * dt);
    const span = Math.min(most, Math.max(dt, Number($("speed").value) * wall));
    if (send({ type: "advance", span })) view.waiting = true;
    // While it runs, the URL follows within a second or so.
    if (!view.urlTimer && (!view.urlAsked || now - view.urlAsked > 1000)) writeUrl();
  }
  view.lastWall = now;
  draw();
  view.frames++;
  requestAnimationFrame(tick);
}

// ---- drawing helpers ------------------------------------------------------------

const PANELS = [
  ["body", drawBody], ["phases", drawPhases], ["footfall", drawFootfall],
  ["traces", drawTraces], ["hysteresis", drawHysteresis], ["ensemble", drawEnsemble],
];

function draw() {
  const began = performance.now();
  view.texts = [];
  for (const [id, fn] of PANELS) {
    const c = $(id);
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    if (!w || !h) continue;
    const W = Math.round(w * dpr), H = Math.round(h * dpr);
    if (c.width !== W || c.height !== H) { c.width = W; c.height = H; }
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    g.panel = id;
    fn(g, w, h);
  }
  // The last 240 frames' drawing times (ms): benches/explore.py reads them.
  view.drawMs.push(performance.now() - began);
  if (view.drawMs.length > 240) view.drawMs.shift();
}

function font(size = TEXT, weight = "") { return `${weight} ${size}px ${FONT}`.trim(); }

function text(g, s, x, y, o = {}) {
  // One label: drawn, and its box recorded (the tests measure that none is cut).
  const size = o.size || TEXT;
  g.font = font(size, o.weight || "");
  g.fillStyle = o.color || INK;
  g.textAlign = o.align || "left";
  g.textBaseline = o.baseline || "alphabetic";
  g.fillText(s, x, y);
  const m = g.measureText(s);
  if (g.panel) {
    const x0 = x - (m.actualBoundingBoxLeft || 0), x1 = x + (m.actualBoundingBoxRight || m.width);
    const y0 = y - (m.actualBoundingBoxAscent || size * 0.8), y1 = y + (m.actualBoundingBoxDescent || 0);
    view.texts.push({ panel: g.panel, text: s, x0, y0, x1, y1, size });
  }
  return m.width;
}

function subscripted(g, base, sub, x, y, o = {}) {
  // "μ" with "P" below its baseline: how the paper writes μ_P.
  const w = text(g, base, x, y, o);
  text(g, sub, x + w + 1, y + 4, o);
}

function textWidth(g, s, size = TEXT) { g.font = font(size); return g.measureText(s).width; }

function line(g, a, b) { g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke(); }
function mid(a, b) { return [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2]; }

function marker(g, shape, x, y, r, stroke, fill) {
  g.beginPath();
  if (shape === "s") g.rect(x - r * 0.85, y - r * 0.85, 1.7 * r, 1.7 * r);
  else if (shape === "^") { g.moveTo(x, y - r * 1.1); g.lineTo(x + r, y + r * 0.75); g.lineTo(x - r, y + r * 0.75); g.closePath(); }
  else if (shape === "D") { g.moveTo(x, y - r * 1.15); g.lineTo(x + r, y); g.lineTo(x, y + r * 1.15); g.lineTo(x - r, y); g.closePath(); }
  else g.arc(x, y, r, 0, 2 * Math.PI);
  g.fillStyle = fill; g.fill();
  g.lineWidth = 1.5; g.strokeStyle = stroke; g.stroke();
}

function niceStep(range, count) {
  const raw = range / Math.max(1, count);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 2.5, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function decimals(step) { return Math.max(0, -Math.floor(Math.log10(step) + 1e-9)); }

function timeAxis(g, x0, x1, y, t0, t1, label = "t") {
  // A time axis along y: ticks at round times since the run's start, and the axis' name.
  const off = view.origin.t0;
  t0 -= off; t1 -= off;
  g.strokeStyle = RULE; g.lineWidth = 1; line(g, [x0, y], [x1, y]);
  const step = niceStep(t1 - t0, Math.max(2, Math.floor((x1 - x0) / 90)));
  const x = (t) => x0 + (t - t0) / (t1 - t0) * (x1 - x0);
  const d = decimals(step);
  const lw = textWidth(g, label) + 10;
  for (let t = Math.ceil(t0 / step) * step; t <= t1 + 1e-9; t += step) {
    const px = x(t);
    if (px > x1 - lw - 14) continue; // the axis' name has the right end
    line(g, [px, y], [px, y + 4]);
    text(g, t.toFixed(d), px, y + 16, { align: "center", color: MUTED });
  }
  text(g, label, x1, y + 16, { align: "right", color: MUTED });
}

function firstAtLeast(sorted, x) {
  // The index of the first value >= x in a sorted array (its length if none).
  let a = 0, b = sorted.length;
  while (a < b) { const m = (a + b) >> 1; if (sorted[m] < x) a = m + 1; else b = m; }
  return a;
}

function stanceIntervals(t0, t1) {
  // Stance from each touchdown to the next lift-off (the engine's events),
  // looked up from the view's start only: the events kept grow with the run.
  const out = [];
  for (let i = 0; i < 4; i++) {
    const td = view.touchdowns[i], lo = view.liftoffs[i], iv = [];
    // In stance at t0 when the next event is a lift-off (or, with none after
    // it, when the last before it was a touchdown).
    const j0 = firstAtLeast(td, t0), k0 = firstAtLeast(lo, t0);
    const nextTd = j0 < td.length ? td[j0] : Infinity, nextLo = k0 < lo.length ? lo[k0] : Infinity;
    if (nextLo < nextTd) iv.push([t0, Math.min(nextLo, t1)]);
    else if (nextTd === Infinity && j0 > 0 && (k0 === 0 || td[j0 - 1] > lo[k0 - 1])) iv.push([t0, t1]);
    let k = k0;
    for (let j = j0; j < td.length && td[j] <= t1; j++) {
      const a = td[j];
      while (k < lo.length && lo[k] <= a) k++;
      iv.push([a, k < lo.length ? Math.min(lo[k], t1) : t1]);
    }
    // A leg that has not moved in the view (the legs stop at small ω): as it is now.
    const s = latest();
    if (!iv.length && j0 === td.length && k0 === lo.length && s && Math.sin(s.theta[i]) <= 0
        && !(j0 > 0 && (k0 === 0 || td[j0 - 1] > lo[k0 - 1]))) iv.push([t0, t1]);
    out.push(iv);
  }
  return out;
}

function latest() {
  const k = view.theta.length - 1;
  return k < 0 ? null : { theta: view.theta[k], mu: view.mu[k] };
}

function waiting(g, w, h) {
  text(g, "waiting for the engine…", w / 2, h / 2, { align: "center", color: MUTED });
}

// ---- the panels -------------------------------------------------------------------

function drawBody(g, w, h) {
  const s = latest();
  if (!s || !view.params || !view.hello) { waiting(g, w, h); return; }
  const p = palette();
  const n = view.params.n;
  // Each corner's height: the body modes through the coupling (as N_i feels them).
  const hgt = [0, 1, 2, 3].map((i) => n[i][0] * s.mu[0] + n[i][1] * s.mu[1] + n[i][2] * s.mu[2]);
  const corners = [[-1, 1], [1, 1], [-1, -1], [1, -1]]; // LF RF LH RH: x right, y forward
  const stance = s.theta.map((th) => Math.sin(th) <= 0);
  const lift = s.theta.map((th) => Math.max(0, Math.sin(th)));
  const legs = view.hello.legs;
  // From above: an H, the corners shifted by their heights (a slanted view).
  const top = Math.min(w * 0.42, 260);
  text(g, "from above", 8, 16, { color: MUTED });
  const cx = top / 2 + 10, cy = h / 2 + 8, W = Math.min(top * 0.2, 46), L = Math.min(h * 0.28, 72), k = 7;
  const P = corners.map(([x, y], i) => [cx + W * x + 0.5 * k * hgt[i], cy - L * y - k * hgt[i]]);
  g.strokeStyle = "#555"; g.lineWidth = 6; g.lineCap = "round";
  line(g, P[0], P[1]); line(g, P[2], P[3]);
  line(g, mid(P[0], P[1]), mid(P[2], P[3]));
  text(g, "head ↑", cx, cy - L - 26, { align: "center", color: MUTED });
  for (let i = 0; i < 4; i++) {
    const r = 8 + 7 * lift[i];
    g.fillStyle = stance[i] ? p.stance : p.swing;
    g.beginPath(); g.arc(P[i][0], P[i][1], r, 0, 2 * Math.PI); g.fill();
    g.strokeStyle = INK; g.lineWidth = 1; g.stroke();
    // The name outside the disc, on the body's outer side.
    const left = corners[i][0] < 0;
    text(g, legs[i], P[i][0] + (left ? -1 : 1) * (r + 5), P[i][1] + 4, { align: left ? "right" : "left", weight: "600" });
  }
  // From the side: the left side's shoulder and hip, legs down to the feet.
  const x0 = top + 30, x1 = w - 16;
  if (x1 - x0 < 140) return;
  const ox = (x0 + x1) / 2, oy = h * 0.45, sx = Math.min((x1 - x0) / 2 - 20, 110);
  text(g, "from the side", x0, 16, { color: MUTED });
  const zf = (hgt[0] + hgt[1]) / 2, zh = (hgt[2] + hgt[3]) / 2;
  const sh = [ox + sx, oy - 14 * zf], hp = [ox - sx, oy - 14 * zh];
  g.strokeStyle = "#555"; g.lineWidth = 6; line(g, sh, hp);
  g.lineWidth = 3;
  const ground = oy + 84;
  for (const [i, top0] of [[0, sh], [1, sh], [2, hp], [3, hp]]) {
    const foot = [top0[0] + (i % 2 ? 9 : -9), ground - 40 * lift[i]];
    g.strokeStyle = stance[i] ? p.stance : p.swing;
    line(g, top0, foot);
  }
  g.strokeStyle = RULE; g.lineWidth = 1; line(g, [ox - sx - 40, ground + 2], [ox + sx + 40, ground + 2]);
  text(g, "fore (head)", sh[0], ground + 18, { align: "center", color: MUTED });
  text(g, "hind", hp[0], ground + 18, { align: "center", color: MUTED });
}

function drawPhases(g, w, h) {
  const s = latest();
  const cx = w / 2, cy = h / 2 + 6, r = Math.max(30, Math.min(w, h) / 2 - 40);
  g.strokeStyle = RULE; g.lineWidth = 1; g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
  // Marks at 0, ¼, ½, ¾ of a stride.
  const marks = [[0, "0"], [0.25, "¼"], [0.5, "½"], [0.75, "¾"]];
  for (const [f, name] of marks) {
    const a = 2 * Math.PI * f, ux = Math.sin(a), uy = -Math.cos(a);
    line(g, [cx + (r - 5) * ux, cy + (r - 5) * uy], [cx + (r + 5) * ux, cy + (r + 5) * uy]);
    text(g, name, cx + (r - 16) * ux, cy + (r - 16) * uy + 4, { align: "center", color: MUTED });
  }
  text(g, "lag behind LF", 8, 16, { color: MUTED });
  if (!s || !view.hello) return;
  const p = palette(), legs = view.hello.legs;
  // Legs within 1/24 of a stride are one group: their markers stack inwards
  // and their names share one label outside the circle.
  const frac = s.theta.map((th) => (((th - s.theta[0]) / (2 * Math.PI)) % 1 + 1) % 1);
  const order = [0, 1, 2, 3].sort((a, b) => frac[a] - frac[b]);
  const groups = [];
  for (const i of order) {
    const gp = groups.find((gr) => Math.min(Math.abs(frac[gr[0]] - frac[i]), 1 - Math.abs(frac[gr[0]] - frac[i])) < 1 / 24);
    if (gp) gp.push(i); else groups.push([i]);
  }
  for (const gr of groups) {
    const a = 2 * Math.PI * frac[gr[0]], ux = Math.sin(a), uy = -Math.cos(a);
    gr.forEach((i, k) => {
      const rr = r - k * 13;
      const st = Math.sin(s.theta[i]) <= 0;
      marker(g, view.hello.leg_markers[legs[i]], cx + rr * ux, cy + rr * uy, 6, INK, st ? p.stance : p.swing);
    });
    const names = gr.map((i) => legs[i]).join(" ");
    const lx = cx + (r + 14) * ux, ly = cy + (r + 14) * uy + 4;
    text(g, names, lx, ly, { align: Math.abs(ux) < 0.3 ? "center" : ux > 0 ? "left" : "right", weight: "600" });
  }
}

function drawFootfall(g, w, h) {
  const t1 = view.time, t0 = t1 - SPAN;
  const left = 36, right = w - 10, top = 8, bottom = h - 26;
  const x = (t) => left + (t - t0) / SPAN * (right - left);
  const rowH = (bottom - top) / 4;
  const p = palette();
  const legs = view.hello ? view.hello.legs : ["LF", "RF", "LH", "RH"];
  stanceIntervals(t0, t1).forEach((iv, i) => {
    const y = top + i * rowH;
    g.fillStyle = "#fafafa"; g.fillRect(left, y + 3, right - left, rowH - 6);
    text(g, legs[i], 6, y + rowH / 2 + 4, { weight: "600" });
    g.fillStyle = p.stance;
    for (const [a, b] of iv) g.fillRect(x(a), y + 3, Math.max(1, x(b) - x(a)), rowH - 6);
  });
  timeAxis(g, left, right, bottom + 2, t0, t1);
}

function drawTraces(g, w, h) {
  const t1 = view.time, t0 = t1 - SPAN;
  const left = 44, right = w - 10, top = 22, bottom = h - 26;
  const x = (t) => left + (t - t0) / SPAN * (right - left);
  const p = palette();
  const k0 = firstAtLeast(view.t, t0), n = view.t.length;
  // At most about two samples a pixel (the samples come every dt).
  const every = Math.max(1, Math.floor((n - k0) / (2 * (right - left))));
  let most = 0.1;
  for (let k = k0; k < n; k++) for (const v of view.mu[k]) most = Math.max(most, Math.abs(v));
  const step = niceStep(most, 2), lim = Math.ceil(most / step) * step;
  const y = (v) => (top + bottom) / 2 - v / lim * (bottom - top) / 2;
  // The value axis: ticks, and the zero line.
  g.strokeStyle = RULE; g.lineWidth = 1; line(g, [left, top], [left, bottom]);
  const d = decimals(step);
  for (let v = -lim; v <= lim + 1e-9; v += step) {
    line(g, [left - 4, y(v)], [left, y(v)]);
    text(g, (Math.abs(v) < 1e-12 ? 0 : v).toFixed(d), left - 6, y(v) + 4, { align: "right", color: MUTED });
  }
  g.strokeStyle = "#888"; g.setLineDash([4, 3]); line(g, [left, y(0)], [right, y(0)]); g.setLineDash([]);
  // μ_P first and widest: one on another stays visible (the report's widths).
  for (let j = 0; j < 3; j++) {
    g.strokeStyle = p.modes[j]; g.lineWidth = p.widths[j]; g.beginPath();
    for (let k = k0; k < n; k += every) {
      const px = x(view.t[k]), py = y(view.mu[k][j]);
      if (k === k0) g.moveTo(px, py); else g.lineTo(px, py);
    }
    if (n > k0) g.lineTo(x(view.t[n - 1]), y(view.mu[n - 1][j]));
    g.stroke();
  }
  // The key, inline at the top right.
  let kx = right;
  const modes = view.hello ? view.hello.modes : ["P", "T", "B"];
  for (let j = 2; j >= 0; j--) {
    kx -= textWidth(g, "μ") + textWidth(g, modes[j]) + 1;
    subscripted(g, "μ", modes[j], kx, 14);
    g.fillStyle = p.modes[j]; g.fillRect(kx - 20, 8, 16, 4);
    kx -= 32;
  }
  text(g, "μ", 6, 14, { color: MUTED });
  timeAxis(g, left, right, bottom + 2, t0, t1);
}

function omegaRange() {
  let lo = 0.35, hi = 3.0;
  if (view.hello) { lo = view.hello.ramp.lo; hi = view.hello.ramp.hi; }
  for (const rows of Object.values(view.rows)) for (const list of Object.values(rows)) for (const [w] of list) { lo = Math.min(lo, w); hi = Math.max(hi, w); }
  lo = Math.min(lo, view.omega); hi = Math.max(hi, view.omega);
  return [Math.max(0, lo - 0.05), hi + 0.05];
}

function drawHysteresis(g, w, h) {
  if (!view.hello) return;
  const rows = [];
  for (const preset of Object.keys(view.hello.presets)) {
    const r = view.rows[preset];
    if (!r) continue;
    if (r.up.length) rows.push([`${preset} ↑`, r.up, "up"]);
    if (r.down.length) rows.push([`${preset} ↓`, r.down, "down"]);
    if (r.held.length) rows.push([`${preset}, ω held`, r.held, "held"]);
  }
  const labelW = Math.max(70, ...rows.map(([name]) => textWidth(g, name) + 12));
  const left = labelW, right = w - 10, top = 8, bottom = h - 26;
  const [lo, hi] = omegaRange();
  const x = (v) => left + (v - lo) / (hi - lo) * (right - left);
  if (!rows.length) text(g, "run a ramp, or let windows pass", (left + right) / 2, h / 2, { align: "center", color: MUTED });
  const rowH = Math.min(40, (bottom - top) / Math.max(1, rows.length));
  view.drawnTransitions = [];
  rows.forEach(([name, list, dir], k) => {
    const y = top + k * rowH;
    g.fillStyle = "#fafafa"; g.fillRect(left, y + 2, right - left, rowH - 4);
    text(g, name, 6, y + rowH / 2 + 4, { weight: "600" });
    // Each window a cell of its gait's colour at its ω (the ramp's: ω at its end).
    // A ramp's window spans the ω it swept (from the window before's end to its own).
    list.forEach(([om, gait], i) => {
      g.fillStyle = view.hello.colors[gait] || INK;
      if (dir === "held") { g.fillRect(x(om) - 2.5, y + 6, 5, rowH - 16); return; }
      const prev = i > 0 ? list[i - 1][0] : (list.length > 1 ? 2 * om - list[1][0] : om);
      const a = Math.min(x(prev), x(om)), b = Math.max(x(prev), x(om));
      g.fillRect(a, y + 6, Math.max(2, b - a), rowH - 16);
    });
    if (dir === "held") return;
    // Where the gait changed: a mark between the two windows, ▲ rising, ▼ falling.
    for (let i = 1; i < list.length; i++) {
      if (list[i][1] === list[i - 1][1]) continue;
      const om = (list[i][0] + list[i - 1][0]) / 2;
      view.drawnTransitions.push({ row: name, direction: dir, omega: om, from: list[i - 1][1], to: list[i][1] });
      g.fillStyle = INK; g.beginPath();
      const by = y + rowH - 3;
      if (dir === "up") { g.moveTo(x(om), by - 7); g.lineTo(x(om) + 4, by); g.lineTo(x(om) - 4, by); }
      else { g.moveTo(x(om), by); g.lineTo(x(om) + 4, by - 7); g.lineTo(x(om) - 4, by - 7); }
      g.closePath(); g.fill();
    }
  });
  // The ω axis, and where ω is now.
  g.strokeStyle = RULE; g.lineWidth = 1; line(g, [left, bottom + 2], [right, bottom + 2]);
  const step = niceStep(hi - lo, Math.max(2, Math.floor((right - left) / 70)));
  const d = decimals(step);
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) {
    if (x(v) > right - 24) continue;
    line(g, [x(v), bottom + 2], [x(v), bottom + 6]);
    text(g, v.toFixed(d), x(v), bottom + 18, { align: "center", color: MUTED });
  }
  text(g, "ω", right, bottom + 18, { align: "right", color: MUTED });
  g.strokeStyle = INK; g.setLineDash([3, 3]); line(g, [x(view.omega), top], [x(view.omega), bottom + 2]); g.setLineDash([]);
}

function drawEnsemble(g, w, h) {
  const ew = view.ensembleWindow;
  text(g, ew ? `window t = ${fmt(ew[0] - view.origin.t0, 0)}–${fmt(ew[1] - view.origin.t0, 0)}` : "set N above to run an ensemble", 8, 16, { color: MUTED });
  if (!view.ensemble || !view.hello) return;
  const entries = Object.entries(view.ensemble).sort((a, b) => b[1] - a[1]);
  const total = entries.reduce((s, e) => s + e[1], 0) || 1;
  const labelW = Math.max(...entries.map(([name]) => textWidth(g, name))) + 12;
  const countW = textWidth(g, String(total)) + 10;
  const rowH = Math.min(22, (h - 30) / Math.max(1, entries.length));
  entries.forEach(([name, k], i) => {
    const y = 26 + i * rowH;
    text(g, name, 8, y + rowH / 2 + 4);
    g.fillStyle = view.hello.colors[name] || INK;
    const bw = (w - labelW - countW - 16) * k / total;
    g.fillRect(labelW, y + 2, Math.max(1, bw), rowH - 5);
    text(g, String(k), labelW + bw + 4, y + rowH / 2 + 4, { color: MUTED });
  });
}

// ---- exports: one figure that stands on its own -------------------------------

function figureTitle() {
  const g = view.gait, s = settings(), sy = view.hello.symbols;
  const gait = g ? `${g.gait}${g.sequence ? ` (${g.sequence})` : ""}` : "no window yet";
  const title = `${s.preset}, ω = ${fmt(view.omega, 3)}: ${gait}`;
  const stats = g ? `t = ${fmt(view.time - view.origin.t0, 1)}, stride ${fmt(g.stride_period)}, duty ${legsOf(g.duty_factor)}` : `t = ${fmt(view.time - view.origin.t0, 1)}`;
  const params = PARAMS.map((k) => `${sy[k] || k} = ${s.params[k]}`).join(", ");
  const run = `${s.method}, dt = ${s.dt}, σ = ${s.sigma}, seed ${s.seed}; ${view.origin.text || "the run as played"}`;
  return [title, stats, params, run];
}

const LAYOUT = [
  // [panel, x, y, w, h] in CSS px of a 1200-wide figure, below the title.
  ["body", 0, 0, 760, 250], ["phases", 770, 0, 430, 250],
  ["footfall", 0, 280, 1200, 170], ["traces", 0, 480, 1200, 180],
  ["hysteresis", 0, 690, 760, 230], ["ensemble", 770, 690, 430, 230],
];

function composeFigure(g, W) {
  const lines = figureTitle();
  view.exportTitle = lines[0];
  g.fillStyle = "#fff"; g.fillRect(0, 0, W, 1100);
  text(g, "gaitmodes explore — " + lines[0], 16, 28, { size: 20, weight: "600" });
  lines.slice(1).forEach((l, k) => text(g, l, 16, 50 + 18 * k, { color: "#333", size: 13 }));
  const top = 110;
  const caps = {};
  document.querySelectorAll("#views figure").forEach((f) => { caps[f.querySelector("canvas").id] = f.querySelector("figcaption").textContent.trim(); });
  const shown = LAYOUT.filter(([id]) => id !== "ensemble" || view.ensemble);
  for (const [id, x, y, w, h] of shown) {
    const fn = PANELS.find((p) => p[0] === id)[1];
    g.save(); g.translate(16 + x, top + y);
    g.strokeStyle = FAINT; g.lineWidth = 1; g.strokeRect(0, 0, w, h);
    fn(g, w, h);
    g.restore();
    text(g, caps[id] || "", 16 + x, top + y + h + 15, { color: MUTED, size: 12 });
  }
  return top + 940;
}

function viewPng() {
  const W = 1232, scale = 2;
  const out = document.createElement("canvas");
  out.width = W * scale; out.height = 1060 * scale;
  const g = out.getContext("2d");
  g.scale(scale, scale);
  const used = composeFigure(g, W);
  // Cropped to what was drawn: no blank band.
  const crop = document.createElement("canvas");
  crop.width = W * scale; crop.height = Math.ceil(used * scale);
  crop.getContext("2d").drawImage(out, 0, 0);
  return crop.toDataURL("image/png");
}

// A 2D context that writes SVG: the subset of the canvas API the panels use.
class SvgContext {
  constructor() {
    this.out = []; this.stack = []; this.path = ""; this.dash = [];
    this.tx = 0; this.ty = 0;
    this.fillStyle = "#000"; this.strokeStyle = "#000"; this.lineWidth = 1; this.lineCap = "butt";
    this.font = font(); this.textAlign = "left"; this.textBaseline = "alphabetic";
    this.measure = document.createElement("canvas").getContext("2d");
  }
  save() { this.stack.push([this.tx, this.ty, this.fillStyle, this.strokeStyle, this.lineWidth, this.font, this.dash]); }
  restore() { [this.tx, this.ty, this.fillStyle, this.strokeStyle, this.lineWidth, this.font, this.dash] = this.stack.pop(); }
  translate(x, y) { this.tx += x; this.ty += y; }
  setTransform() {}
  scale() {}
  clearRect() {}
  setLineDash(d) { this.dash = d; }
  p(x, y) { return `${(x + this.tx).toFixed(2)} ${(y + this.ty).toFixed(2)}`; }
  beginPath() { this.path = ""; }
  moveTo(x, y) { this.path += `M${this.p(x, y)}`; }
  lineTo(x, y) { this.path += `L${this.p(x, y)}`; }
  closePath() { this.path += "Z"; }
  rect(x, y, w, h) { this.path += `M${this.p(x, y)}h${w.toFixed(2)}v${h.toFixed(2)}h${(-w).toFixed(2)}Z`; }
  arc(x, y, r) { // whole circles only (the panels draw no other arc)
    this.path += `M${this.p(x + r, y)}A${r} ${r} 0 1 0 ${this.p(x - r, y)}A${r} ${r} 0 1 0 ${this.p(x + r, y)}Z`;
  }
  stroke() {
    const dash = this.dash.length ? ` stroke-dasharray="${this.dash.join(" ")}"` : "";
    this.out.push(`<path d="${this.path}" fill="none" stroke="${this.strokeStyle}" stroke-width="${this.lineWidth}" stroke-linecap="${this.lineCap}"${dash}/>`);
  }
  fill() { this.out.push(`<path d="${this.path}" fill="${this.fillStyle}"/>`); }
  fillRect(x, y, w, h) { this.out.push(`<rect x="${(x + this.tx).toFixed(2)}" y="${(y + this.ty).toFixed(2)}" width="${w.toFixed(2)}" height="${h.toFixed(2)}" fill="${this.fillStyle}"/>`); }
  strokeRect(x, y, w, h) { this.out.push(`<rect x="${(x + this.tx).toFixed(2)}" y="${(y + this.ty).toFixed(2)}" width="${w}" height="${h}" fill="none" stroke="${this.strokeStyle}"/>`); }
  measureText(s) { this.measure.font = this.font; return this.measure.measureText(s); }
  fillText(s, x, y) {
    const anchor = { left: "start", center: "middle", right: "end", start: "start", end: "end" }[this.textAlign];
    const size = (this.font.match(/(\d+(?:\.\d+)?)px/) || [0, TEXT])[1];
    const weight = /\b[6-9]00\b|bold/.test(this.font) ? ' font-weight="600"' : "";
    const esc = String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;");
    this.out.push(`<text x="${(x + this.tx).toFixed(2)}" y="${(y + this.ty).toFixed(2)}" font-family="${FONT.replace(/'/g, "")}" font-size="${size}"${weight} text-anchor="${anchor}" fill="${this.fillStyle}">${esc}</text>`);
  }
}

function viewSvg() {
  const W = 1232;
  const g = new SvgContext();
  const used = composeFigure(g, W);
  return [`<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${Math.ceil(used)}" viewBox="0 0 ${W} ${Math.ceil(used)}">`,
    `<title>${view.exportTitle.replace(/&/g, "&amp;").replace(/</g, "&lt;")}</title>`,
    ...g.out, "</svg>"].join("\n");
}

wire();
connect();

// gaitmodes explore: the page. Everything it shows comes from the server:
// the engine's states and events, its gait analysis, and (in the first
// message) the package's vocabularies and colours. Plain canvas, no
// libraries: nothing is fetched from anywhere but this server.
"use strict";

const PARAMS = ["g", "gamma_P", "gamma_T", "gamma_B", "k_P", "k_T", "k_B"];
const SPAN = 20; // time units the scrolling views show
const $ = (id) => document.getElementById(id);

const view = {
  hello: null,
  ws: null,
  paused: false,
  waiting: false,
  lastWall: null,
  t: [], theta: [], mu: [],
  touchdowns: [[], [], [], []], liftoffs: [[], [], [], []],
  gait: null, omega: 0.7, time: 0,
  windows: [], // [omega, gait] of each completed window (the hysteresis trace)
  ensemble: null,
  frames: 0,
  params: null,
  pending: new Map(), // export id -> what to do with the run
  nextExport: 0,
  urlStep: null, // the step of the run the URL holds
};
window.gaitmodes = view; // for tests and users' scripts

function send(msg) {
  if (view.ws && view.ws.readyState === WebSocket.OPEN) view.ws.send(JSON.stringify(msg));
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
  if (m.type === "hello") {
    view.hello = m;
    const fromUrl = readUrl();
    const given = (fromUrl && fromUrl.settings) || {};
    if (given.preset) $("preset").value = given.preset;
    buildParams(m.presets[$("preset").value]);
    view.params = { n: m.presets[$("preset").value].n };
    applySettings(given);
    if (fromUrl && fromUrl.run) {
      send({ type: "load", run: fromUrl.run });
    } else {
      send({ type: "set", preset: $("preset").value });
      sendControls();
      // A start of its own (e.g. the paper's: every leg at 3π/2, then the ramp).
      const start = fromUrl && fromUrl.start;
      if (start) {
        if (start.seed !== undefined) send({ type: "reset", seed: start.seed, init: start.init ?? null });
        if (start.ramp) send({ type: "ramp", ...start.ramp });
      }
    }
    requestAnimationFrame(tick);
    return;
  }
  if (m.type === "frame") {
    view.waiting = false; takeFrame(m);
    if (m.error) setError(m.error);
    return;
  }
  if (m.type === "error") { view.waiting = false; setError(m.error); return; }
  if (m.type === "run") {
    const cb = view.pending.get(m.id);
    view.pending.delete(m.id);
    if (cb) cb(m.run);
    return;
  }
  if (m.type === "ok") { setError(""); }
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
  if (m.gait && (!view.gait || m.gait.window[1] !== view.gait.window[1])) {
    view.windows.push([m.gait.omega, m.gait.gait, m.gait.window[1]]);
    if (view.windows.length > 5000) view.windows.shift();
  }
  view.gait = m.gait;
  view.ensemble = m.ensemble;
  view.ensembleWindow = m.ensemble_window;
  readout();
}

const fmt = (x, d = 2) => (x === null || x === undefined || Number.isNaN(x)) ? "–" : Number(x).toFixed(d);

function readout() {
  const g = view.gait;
  $("gait-label").textContent = g ? g.gait : "…";
  $("gait-label").style.color = g ? view.hello.colors[g.gait] : "";
  $("sequence").textContent = g && g.sequence ? `(${g.sequence})` : "";
  $("omega-now").textContent = fmt(view.omega, 3);
  $("time").textContent = fmt(view.time, 1);
  $("period").textContent = g ? fmt(g.stride_period) : "–";
  $("duty").textContent = g ? g.duty_factor.map((x) => fmt(x)).join(" ") : "–";
  $("lock").textContent = g ? g.lock.map((x) => fmt(x)).join(" ") : "–";
}

// ---- controls -------------------------------------------------------------

function buildParams(p) {
  const box = $("params");
  box.querySelectorAll("label, table").forEach((l) => l.remove());
  for (const name of PARAMS) {
    const label = document.createElement("label");
    label.textContent = name + " ";
    const input = document.createElement("input");
    input.type = "number"; input.step = "0.1"; input.id = "param-" + name; input.value = p[name];
    input.addEventListener("change", () => { sendControls(); writeUrl(); });
    label.appendChild(input);
    box.appendChild(label);
  }
  // The coupling n: a leg's row, a mode's column.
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
      input.className = "cell";
      input.addEventListener("change", () => { sendControls(); writeUrl(); });
      row.insertCell().appendChild(input);
    }
  });
  box.appendChild(table);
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
    coupling: coupling(),
  };
}

function applySettings(s) {
  if (s.preset) $("preset").value = s.preset;
  if (s.omega) $("omega").value = s.omega;
  if (s.speed) $("speed").value = s.speed;
  if (s.sigma !== undefined) $("sigma").value = s.sigma;
  if (s.method) $("method").value = s.method;
  if (s.dt) $("dt").value = s.dt;
  if (s.params) for (const k of PARAMS) if (k in s.params) $("param-" + k).value = s.params[k];
  if (s.coupling) s.coupling.forEach((row, i) => row.forEach((x, j) => { $(`n-${i}-${j}`).value = x; }));
  $("omega-value").textContent = fmt($("omega").value);
  $("speed-value").textContent = $("speed").value;
}

function sendControls() {
  const s = settings();
  send({
    type: "set", omega: s.omega, params: s.params, sigma: s.sigma, method: s.method, dt: s.dt,
    coupling: s.coupling,
  });
  view.params = { n: s.coupling };
}

function exportRun(cb) {
  const id = view.nextExport++;
  view.pending.set(id, cb);
  send({ type: "export", id });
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
  });
  $("speed").addEventListener("input", () => { $("speed-value").textContent = $("speed").value; writeUrl(); });
  $("preset").addEventListener("change", () => {
    buildParams(view.hello.presets[$("preset").value]);
    view.params = { n: view.hello.presets[$("preset").value].n };
    send({ type: "set", preset: $("preset").value, omega: Number($("omega").value) });
    writeUrl();
  });
  for (const id of ["sigma", "method", "dt"]) $(id).addEventListener("change", () => { sendControls(); writeUrl(); });
  $("pause").addEventListener("click", () => {
    view.paused = !view.paused; $("pause").textContent = view.paused ? "play" : "pause";
    if (view.paused) writeUrl(true);
  });
  $("kick").addEventListener("click", () => { send({ type: "kick", size: 1.0 }); writeUrl(); });
  $("reset").addEventListener("click", () => {
    send({ type: "reset", seed: Math.floor(Math.random() * 1e9) }); writeUrl();
  });
  $("ramp").addEventListener("click", () => {
    view.windows = [];
    send({ type: "ramp", lo: 0.35, hi: 3.0, rate: 0.01 }); writeUrl();
  });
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

function viewPng() {
  const ids = ["body", "phases", "footfall", "traces", "hysteresis", "ensemble"];
  const cs = ids.map($);
  const w = Math.max(...cs.map((c) => c.width)), h = cs.reduce((s, c) => s + c.height, 0);
  const out = document.createElement("canvas"); out.width = w; out.height = h;
  const g = out.getContext("2d"); g.fillStyle = "#fff"; g.fillRect(0, 0, w, h);
  let y = 0; for (const c of cs) { g.drawImage(c, 0, y); y += c.height; }
  return out.toDataURL("image/png");
}

// Every colour from the server's hello: the report's own definitions (gaitmodes.plot),
// with neutral stand-ins until it has come.
function palette() {
  const h = view.hello;
  if (!h || !h.mode_colors) {
    return { modes: ["#888", "#888", "#888"], legs: ["#888", "#888", "#888", "#888"],
             stance: "#333", swing: "#ccc" };
  }
  return { modes: h.modes.map((m) => h.mode_colors[m]), legs: h.legs.map((l) => h.leg_colors[l]),
           stance: h.stance_color, swing: h.swing_color };
}

function viewSvg() {
  // The footfall diagram and the mode traces as vectors.
  const W = 980, H = 260, t1 = view.time, t0 = t1 - SPAN, x = (t) => 40 + (t - t0) / SPAN * 760;
  const parts = [`<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}">`,
    `<rect width="${W}" height="${H}" fill="white"/>`];
  stanceIntervals(t0, t1).forEach((iv, i) => {
    parts.push(`<text x="4" y="${20 + i * 26}" font-size="11">${view.hello.legs[i]}</text>`);
    for (const [a, b] of iv) parts.push(`<rect x="${x(a)}" y="${10 + i * 26}" width="${x(b) - x(a)}" height="16" fill="${palette().stance}"/>`);
  });
  const colors = palette().modes;
  for (let j = 0; j < 3; j++) {
    const pts = [];
    for (let k = 0; k < view.t.length; k++) if (view.t[k] >= t0) pts.push(`${x(view.t[k])},${195 - 40 * view.mu[k][j]}`);
    parts.push(`<polyline fill="none" stroke="${colors[j]}" points="${pts.join(" ")}"/>`);
  }
  // The body from above, as drawn on the page.
  const s = latest();
  if (s && view.params) {
    const n = view.params.n;
    const h = [0, 1, 2, 3].map((i) => n[i][0] * s.mu[0] + n[i][1] * s.mu[1] + n[i][2] * s.mu[2]);
    const corners = [[-1, 1], [1, 1], [-1, -1], [1, -1]];
    const P = corners.map(([cx, cy], i) => [890 + 30 * cx + 4 * h[i], 110 - 40 * cy - 8 * h[i]]);
    const seg = (a, b) => `<line x1="${a[0]}" y1="${a[1]}" x2="${b[0]}" y2="${b[1]}" stroke="#444" stroke-width="5" stroke-linecap="round"/>`;
    const m = (a, b) => [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2];
    parts.push(seg(P[0], P[1]), seg(P[2], P[3]), seg(m(P[0], P[1]), m(P[2], P[3])));
    P.forEach((p, i) => {
      const stance = Math.sin(s.theta[i]) < 0, lift = Math.max(0, Math.sin(s.theta[i]));
      parts.push(`<circle cx="${p[0]}" cy="${p[1]}" r="${6 + 5 * lift}" fill="${stance ? palette().stance : palette().swing}"/>`);
    });
  }
  parts.push("</svg>");
  return parts.join("\n");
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
    view.waiting = true;
    send({ type: "advance", span });
    // While it runs, the URL follows within a second or so.
    if (!view.urlTimer && (!view.urlAsked || now - view.urlAsked > 1000)) writeUrl();
  }
  view.lastWall = now;
  draw();
  view.frames++;
  requestAnimationFrame(tick);
}

// ---- drawing ----------------------------------------------------------------

function stanceIntervals(t0, t1) {
  // Stance from each touchdown to the next lift-off (the engine's events).
  const out = [];
  for (let i = 0; i < 4; i++) {
    const td = view.touchdowns[i], lo = view.liftoffs[i], iv = [];
    for (const a of td) {
      const b = lo.find((x) => x > a);
      const end = b === undefined ? t1 : b;
      if (end >= t0 && a <= t1) iv.push([Math.max(a, t0), Math.min(end, t1)]);
    }
    // A stance already open at the first lift-off seen.
    if (lo.length && (!td.length || lo[0] < td[0]) && lo[0] >= t0) iv.push([t0, lo[0]]);
    out.push(iv);
  }
  return out;
}

function ctx(id) {
  const c = $(id), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  return [c, g];
}

function draw() {
  drawBody(); drawPhases(); drawFootfall(); drawTraces(); drawHysteresis(); drawEnsemble();
}

function latest() {
  const k = view.theta.length - 1;
  return k < 0 ? null : { theta: view.theta[k], mu: view.mu[k] };
}

function drawBody() {
  const [c, g] = ctx("body");
  const s = latest();
  if (!s || !view.params) { g.fillText("waiting for the engine…", 20, 20); return; }
  const n = view.params.n;
  // Each corner's height: the body modes through the coupling (as N_i feels them).
  const h = [0, 1, 2, 3].map((i) => n[i][0] * s.mu[0] + n[i][1] * s.mu[1] + n[i][2] * s.mu[2]);
  const corners = [[-1, 1], [1, 1], [-1, -1], [1, -1]]; // LF RF LH RH: x right, y forward
  const stance = s.theta.map((th) => Math.sin(th) < 0);
  const lift = s.theta.map((th) => Math.max(0, Math.sin(th)));
  // From above: an H, the corners shifted by their heights (a slanted view).
  const cx = 140, cy = 130, W = 50, L = 80, k = 8;
  const P = corners.map(([x, y], i) => [cx + W * x + 0.5 * k * h[i], cy - L * y - k * h[i]]);
  g.strokeStyle = "#444"; g.lineWidth = 6; g.lineCap = "round";
  line(g, P[0], P[1]); line(g, P[2], P[3]);
  line(g, mid(P[0], P[1]), mid(P[2], P[3]));
  for (let i = 0; i < 4; i++) {
    g.fillStyle = stance[i] ? palette().stance : palette().swing;
    g.beginPath(); g.arc(P[i][0], P[i][1], 9 + 8 * lift[i], 0, 2 * Math.PI); g.fill();
    g.fillStyle = "#000"; g.font = "11px sans-serif";
    g.fillText(view.hello.legs[i], P[i][0] + 14, P[i][1] + 4);
  }
  g.fillText("from above", 10, 14);
  // From the side: the left side's shoulder and hip, legs down to the feet.
  const ox = 330, oy = 150, sx = 90;
  const zs = [(h[0] + h[1]) / 2, (h[2] + h[3]) / 2];
  const sh = [ox + sx, oy - 14 * zs[0]], hp = [ox - sx, oy - 14 * zs[1]];
  g.lineWidth = 6; line(g, sh, hp);
  g.lineWidth = 3;
  for (const [i, top] of [[0, sh], [1, sh], [2, hp], [3, hp]]) {
    const foot = [top[0] + (i % 2 ? 8 : -8), oy + 80 - 40 * lift[i]];
    g.strokeStyle = stance[i] ? palette().stance : palette().swing;
    line(g, top, foot);
  }
  g.strokeStyle = "#999"; g.lineWidth = 1; line(g, [ox - 150, oy + 82], [ox + 150, oy + 82]);
  g.fillStyle = "#000"; g.fillText("from the side (fore right)", ox - 60, 14);
}

function line(g, a, b) { g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke(); }
function mid(a, b) { return [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2]; }

function drawPhases() {
  const [c, g] = ctx("phases");
  const s = latest();
  const cx = c.width / 2, cy = c.height / 2, r = 90;
  g.strokeStyle = "#aaa"; g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
  g.fillStyle = "#000"; g.font = "11px sans-serif"; g.fillText("phase against LF", 8, 14);
  if (!s) return;
  const colors = palette().legs;
  for (let i = 0; i < 4; i++) {
    const a = s.theta[i] - s.theta[0];
    const x = cx + r * Math.sin(a), y = cy - r * Math.cos(a);
    g.fillStyle = colors[i]; g.beginPath(); g.arc(x, y, 7, 0, 2 * Math.PI); g.fill();
    g.fillText(view.hello.legs[i], x + 9, y - 9 + 4 * i);
  }
}

function drawFootfall() {
  const [c, g] = ctx("footfall");
  const t1 = view.time, t0 = t1 - SPAN;
  const x = (t) => 40 + (t - t0) / SPAN * (c.width - 50);
  g.font = "11px sans-serif";
  stanceIntervals(t0, t1).forEach((iv, i) => {
    g.fillStyle = "#000"; g.fillText(view.hello ? view.hello.legs[i] : "", 6, 22 + i * 28);
    g.fillStyle = palette().stance;
    for (const [a, b] of iv) g.fillRect(x(a), 10 + i * 28, Math.max(1, x(b) - x(a)), 18);
  });
}

function drawTraces() {
  const [c, g] = ctx("traces");
  const t1 = view.time, t0 = t1 - SPAN;
  const x = (t) => 40 + (t - t0) / SPAN * (c.width - 50);
  const colors = palette().modes;
  g.font = "11px sans-serif";
  for (let j = 0; j < 3; j++) {
    g.strokeStyle = colors[j]; g.beginPath();
    let first = true;
    for (let k = 0; k < view.t.length; k++) {
      if (view.t[k] < t0) continue;
      const y = c.height / 2 - 40 * view.mu[k][j];
      if (first) { g.moveTo(x(view.t[k]), y); first = false; } else g.lineTo(x(view.t[k]), y);
    }
    g.stroke();
    g.fillStyle = colors[j]; g.fillText("μ_" + (view.hello ? view.hello.modes[j] : ""), 6, 16 + 14 * j);
  }
}

function drawHysteresis() {
  const [c, g] = ctx("hysteresis");
  if (!view.hello) return;
  const gaits = view.hello.gaits;
  const x = (w) => 40 + (w - 0.2) / 4.8 * (c.width - 50);
  const y = (name) => 12 + gaits.indexOf(name) * ((c.height - 24) / (gaits.length - 1));
  g.font = "10px sans-serif"; g.fillStyle = "#000";
  gaits.forEach((name) => g.fillText(name.slice(0, 5), 2, y(name) + 3));
  for (const [w, name] of view.windows) {
    g.fillStyle = view.hello.colors[name] || "#000";
    g.fillRect(x(w) - 2, y(name) - 2, 4, 4);
  }
  g.strokeStyle = "#999"; line(g, [x(view.omega), 0], [x(view.omega), c.height]);
}

function drawEnsemble() {
  const [c, g] = ctx("ensemble");
  g.font = "11px sans-serif"; g.fillStyle = "#000";
  const w = view.ensembleWindow;
  g.fillText(w ? `ensemble, window t = ${fmt(w[0], 0)}–${fmt(w[1], 0)}` : "ensemble", 6, 14);
  if (!view.ensemble || !view.hello) return;
  const entries = Object.entries(view.ensemble).sort((a, b) => b[1] - a[1]);
  const total = entries.reduce((s, e) => s + e[1], 0) || 1;
  entries.forEach(([name, k], i) => {
    g.fillStyle = view.hello.colors[name] || "#000";
    g.fillRect(90, 24 + i * 18, (c.width - 100) * k / total, 14);
    g.fillStyle = "#000"; g.fillText(`${name.slice(0, 12)} ${k}`, 4, 35 + i * 18);
  });
}

wire();
connect();

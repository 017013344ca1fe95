// SAM-A operator station: desktop (keyboard, gamepad) and WebXR (headset, two controllers).
// Speaks protocol v1 of samavatar.teleop.protocol; no external scripts (works offline).
"use strict";

const VERSION = 1;
const INPUT_HZ = 50; // operator input rate, as on the real robot
const LINK_STALE_MS = 1000; // no telemetry for this long: the link is lost
const ARM_HOLD_MS = 1000; // A + X held this long in the headset: reset an e-stop, then arm
const $ = (id) => document.getElementById(id);
const logBox = $("log");
function log(text) {
  logBox.textContent = (new Date().toISOString().slice(11, 19) + " " + text + "\n" + logBox.textContent).slice(0, 4000);
}

// ------------------------------------------------------------------ link
const params = new URLSearchParams(location.search);
const token = params.get("token");
if (token) {
  // the server has set the token as an HttpOnly cookie with this page: keep it out of the address bar
  history.replaceState(null, "", location.pathname + location.hash);
}
const wsUrl = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" +
  (token ? "?token=" + encodeURIComponent(token) : "");
let ws = null;
let seq = 0;
const stats = {
  rttMs: null, offsetS: null, frames: 0, lastFrameAgeMs: null, frameAges: [], telemetry: null, role: "",
  errors: 0, errorCodes: {}, events: [], glErrors: [], xrFrames: 0, xrInputs: 0, inputsSent: 0, lastTelemetryMs: 0,
  linkLost: true, warnings: [],
};
window.samavatar = stats; // tests and curious operators can read it

function send(obj) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(Object.assign({ v: VERSION }, obj)));
}
function nowMs() { return performance.timeOrigin + performance.now(); }
function estop(from) { send({ type: "estop" }); log("E-STOP sent (" + from + ")"); }

function connect() {
  ws = new WebSocket(wsUrl);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => {
    $("link").textContent = "connected"; $("link").className = "good";
    send({ type: "hello", role: "operator", client: "web" });
  };
  ws.onclose = () => {
    $("link").textContent = "disconnected: retrying"; $("link").className = "bad";
    stats.role = ""; $("role").textContent = "";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data !== "string") { onFrame(ev.data); return; }
    const m = JSON.parse(ev.data);
    if (m.type === "telemetry") onTelemetry(m);
    else if (m.type === "pong") {
      const rtt = nowMs() - m.t_client_ms;
      stats.rttMs = rtt;
      stats.offsetS = m.t_robot_s - (m.t_client_ms + rtt / 2) / 1000; // robot clock - client clock
    } else if (m.type === "welcome") { stats.role = m.role; $("role").textContent = "role: " + m.role; }
    else if (m.type === "error") {
      stats.errors++;
      stats.errorCodes[m.code] = (stats.errorCodes[m.code] || 0) + 1;
      log("error " + m.code + ": " + m.text);
    } else if (m.type === "event") { stats.events.push(m.text); log(m.text); hudDirty = true; }
  };
}
setInterval(() => send({ type: "ping", t_client_ms: nowMs() }), 1000);

// ----------------------------------------------------------------- video
const canvas = $("video");
const ctx2d = canvas.getContext("2d");
let latestBitmap = null, videoDirty = false;
async function onFrame(buf) {
  const view = new DataView(buf);
  const n = view.getUint32(0);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const jpeg = new Blob([new Uint8Array(buf, 4 + n)], { type: "image/jpeg" });
  const bmp = await createImageBitmap(jpeg);
  if (latestBitmap) latestBitmap.close();
  latestBitmap = bmp;
  videoDirty = true;
  stats.frames++;
  stats.lastFrameSeq = header.seq;
  if (stats.offsetS !== null) {
    stats.lastFrameAgeMs = (nowMs() / 1000 + stats.offsetS - header.t_capture_s) * 1000;
    stats.frameAges.push(stats.lastFrameAgeMs);
    if (stats.frameAges.length > 4000) stats.frameAges.shift();
  }
  if (canvas.width !== bmp.width || canvas.height !== bmp.height) { canvas.width = bmp.width; canvas.height = bmp.height; }
  ctx2d.drawImage(bmp, 0, 0);
  $("frame-info").textContent = `frame ${header.seq}, ${header.width}x${header.height} (left | right)`;
}

// -------------------------------------------------------- mode and warnings
const MODES = {
  flying: ["FLYING", "mode-flying"],
  hold: ["HOLD", "mode-hold"],
  estop: ["E-STOP", "mode-estop"],
  idle: ["IDLE", "mode-idle"],
};
const WARNING_TEXT = {
  loop_late: (m) => `robot loop late (${m.lag_ticks} late ticks)`,
  autopilot_saturated: () => "autopilot command at its limit",
  workspace_left: () => "left hand target clamped to its reach",
  workspace_right: () => "right hand target clamped to its reach",
  video_degraded: (m) => "video degraded" + (m.video && m.video.note ? ": " + m.video.note : ""),
  land_requested: () => "LAND: a rotor is lost, bring the robot down",
  input_rate_limited: () => "your input is over the rate limit: some dropped",
  input_stale: () => "your input arrives late (over 100 ms): dropped",
};
// the onboard health monitor's fault codes (samavatar.control.health), by prefix
const FAULT_TEXT = [
  ["mocap_dropped", () => "MOTION CAPTURE lost the body: level on the autopilot, arms frozen"],
  ["mocap_invalid", () => "MOTION CAPTURE pose invalid: level on the autopilot, arms frozen"],
  ["mocap_stale", () => "MOTION CAPTURE stream stopped: level on the autopilot, arms frozen"],
  ["mocap_jump", () => "MOTION CAPTURE pose jumped: level on the autopilot, arms frozen"],
  ["gyro_", () => "GYRO bad: level on the autopilot's own loop"],
  ["encoder_", (c) => `ENCODER bad (${c.split("_")[1]}): not driven`],
  ["motor_stalled_", (c) => `${c.split("_")[2]} arm MOTOR stalled: arm not driven`],
  ["hand_stuck_", (c) => `${c.split("_")[2]} hand stuck (fingers caught?): not driven`],
  ["rotor_out_", (c) => `ROTOR ${c.split("_")[2]} OUT: holding on the rest`],
  ["rotor_degraded_", (c) => `ROTOR ${c.split("_")[2]} weak: holding`],
  ["rotor_stuck_", (c) => `ROTOR ${c.split("_")[2]} STUCK at full: holding`],
  ["tether_slack", () => "TETHER slack: holding on thrust alone"],
  ["tether_cut", () => "TETHER CUT: holding on thrust alone"],
  ["tether_overload", () => "TETHER overload: no descent"],
  ["tether_rigid", () => "TETHER rigid (counterweight jammed?): holding where it is"],
  ["tether_invalid", () => "tether load cell bad"],
  ["ahrs_bias", () => "autopilot AHRS biased: corrected by motion capture"],
  ["link_delayed", () => "operator input arrives stale: dropped"],
  ["tick_error", () => "onboard error: holding"],
];
function warningText(code, m) {
  if (WARNING_TEXT[code]) return WARNING_TEXT[code](m);
  for (const [prefix, f] of FAULT_TEXT) if (code.startsWith(prefix)) return f(code);
  return code;
}
// The hands' contact forces: a bar full at the arm's rated 30 N, red from 20 N. The headset's
// controllers pulse with them: strength |f| / HAPTIC_FULL_N, never above HAPTIC_CAP, nothing under
// HAPTIC_MIN_N (the estimate's noise); the page's "headset haptics" box turns it off.
const FORCE_BAR_FULL_N = 30, FORCE_HIGH_N = 20;
const HAPTIC_FULL_N = 20, HAPTIC_CAP = 0.6, HAPTIC_MIN_N = 1.5, HAPTIC_PULSE_MS = 60, HAPTIC_PERIOD_MS = 100;
function handForce(m, side) {
  if (!m || !m.hand_forces_B || !m.hand_force_valid || !m.hand_force_valid[side]) return null;
  const f = m.hand_forces_B[side];
  return Math.hypot(f[0], f[1], f[2]);
}
function hapticStrength(force) {
  if (force === null || force < HAPTIC_MIN_N || !$("haptics").checked) return 0;
  return Math.min(force / HAPTIC_FULL_N, HAPTIC_CAP);
}
let lastPulseMs = 0;
function pulseControllers(sources, time) {
  if (time - lastPulseMs < HAPTIC_PERIOD_MS || stats.linkLost) return;
  lastPulseMs = time;
  for (const src of sources) {
    const side = src.handedness === "left" ? 0 : src.handedness === "right" ? 1 : -1;
    if (side < 0 || !src.gamepad) continue;
    const act = (src.gamepad.hapticActuators && src.gamepad.hapticActuators[0]) || src.gamepad.vibrationActuator;
    const s = hapticStrength(handForce(stats.telemetry, side));
    if (act && s > 0 && act.pulse) {
      act.pulse(s, HAPTIC_PULSE_MS);
      stats.hapticPulses = (stats.hapticPulses || 0) + 1;
    }
  }
}

function fmt(x, d) { return x === null || x === undefined ? "–" : Number(x).toFixed(d); }

function modeText(m) {
  if (stats.linkLost) return ["NO LINK", "mode-dead", "no telemetry from the robot: it holds by itself after 0.4 s without input"];
  const [word, cls] = MODES[m.mode] || [m.mode.toUpperCase(), "mode-idle"];
  let text = "";
  if (m.mode === "estop") text = "latched: thrust zero. reset leaves it into hold (disarmed)";
  else if (m.mode === "hold") {
    const faults = Object.keys(m.faults || {});
    if (faults.length) text = "holding: " + faults.map((c) => warningText(c, m).split(":")[0]).join(", ");
    else text = m.armed ? "holding altitude and heading: no operator input" : "disarmed: press ARM to fly";
  }
  else if (m.mode === "flying") text = m.lease ? "you drive" : "someone else drives";
  else if (m.mode === "idle") text = "rotors at zero thrust";
  if (stats.role === "watcher") text += " · you are watching";
  return [word, cls, text];
}

function currentWarnings(m) {
  const out = [];
  if (stats.linkLost) out.push({ code: "link_lost", text: "LINK LOST", severe: true });
  if (m) {
    const faults = m.faults || {};
    for (const w of m.warnings || []) {
      out.push({ code: w, text: warningText(w, m), severe: w === "loop_late" || w === "land_requested" || w in faults });
    }
  }
  return out;
}

function showState() {
  const m = stats.telemetry;
  const [word, cls, text] = m ? modeText(m) : ["NO LINK", "mode-dead", "connecting…"];
  $("banner").className = cls;
  $("banner-mode").textContent = word;
  $("banner-text").textContent = text + (m && m.mode_cause ? " · " + m.mode_cause : "");
  const warns = currentWarnings(m);
  stats.warnings = warns.map((w) => w.code);
  const box = $("warnings");
  box.replaceChildren(...warns.map((w) => {
    const s = document.createElement("span");
    s.textContent = w.text; s.dataset.code = w.code; if (w.severe) s.className = "severe";
    return s;
  }));
  const operator = stats.role === "operator";
  $("reset").hidden = !(m && operator && m.mode === "estop");
  $("arm").hidden = !(m && operator && m.mode === "hold" && !m.armed);
  $("take").hidden = !(m && stats.role === "watcher" && m.lease_free);
  $("release").hidden = !(m && stats.role === "operator");
  $("recenter").hidden = !operator;
  hudDirty = true;
}

function onTelemetry(m) {
  stats.telemetry = m;
  stats.lastTelemetryMs = performance.now();
  stats.linkLost = false;
  $("t-mode").textContent = m.mode + (m.armed ? "" : " (disarmed)") + (m.lease ? " (you drive)" : " (watching)");
  $("t-att").textContent = m.attitude_deg.map((a) => fmt(a, 2)).join(" / ") + " deg";
  $("t-alt").textContent = fmt(m.altitude_m, 3) + " m";
  $("t-tether").textContent = fmt(m.tether_n, 1) + " N";
  $("t-thrust").textContent = fmt(100 * m.thrust_fraction, 1) + " %";
  $("t-hands").textContent = m.hands.map((h) => fmt(h, 2)).join(" / ");
  for (const [i, side] of [[0, "l"], [1, "r"]]) {  // the hands' contact forces (the robot's estimate)
    const f = handForce(m, i), bar = $("f-" + side);
    $("t-force-" + side).textContent = f === null ? "–" : fmt(f, 1) + " N";
    bar.style.width = (f === null ? 0 : Math.min(f / FORCE_BAR_FULL_N, 1) * 100) + "%";
    bar.className = f !== null && f > FORCE_HIGH_N ? "high" : "";
  }
  $("t-target-l").textContent = m.hand_targets_B[0].map((h) => fmt(h, 3)).join(", ") + " m";
  $("t-target-r").textContent = m.hand_targets_B[1].map((h) => fmt(h, 3)).join(", ") + " m";
  $("t-neck").textContent = m.neck_rad ? m.neck_rad.map((a) => fmt(a * 180 / Math.PI, 1)).join(" / ") + " deg" : "–";
  $("t-rtt").textContent = fmt(stats.rttMs, 1) + " ms";
  $("t-i2c").textContent = fmt(m.input_to_command_ms, 1) + " ms";
  $("t-lag").textContent = m.lag_ticks;
  $("t-video").textContent = m.video ? `${m.video.width}x${m.video.height} per eye, ${fmt(m.video.fps, 1)} frames/s` +
    (m.video.note ? " · " + m.video.note : "") : "–";
  $("t-age").textContent = fmt(stats.lastFrameAgeMs, 0) + " ms";
  $("t-rej").textContent = m.rejected;
  $("t-drop").textContent = m.input_dropped === undefined ? "–" : m.input_dropped;
  if (m.task) {  // a task scene: what the referee has seen
    $("task-row").hidden = false;
    const seen = m.task.events.map(([t, e]) => `${e} ${fmt(t, 1)} s`).join(", ");
    $("t-task").textContent = `${m.task.name}: ${m.task.success ? "DONE" : "in progress"}${seen ? " (" + seen + ")" : ""}`;
  }
  showState();
}
setInterval(() => {
  const stale = performance.now() - stats.lastTelemetryMs > LINK_STALE_MS;
  if (stale !== stats.linkLost) { stats.linkLost = stale; if (stale) log("link lost: no telemetry"); showState(); }
}, 200);

// -------------------------------------------------------- desktop input
// Buttons never keep the focus, and Enter or Space never presses one: a stray key after a
// click must not release an e-stop or arm the robot.
for (const b of document.querySelectorAll("button")) {
  b.addEventListener("mousedown", (e) => e.preventDefault());
  b.addEventListener("click", () => b.blur());
}
$("estop").onclick = () => estop("button");
$("reset").onclick = () => send({ type: "reset" });
$("arm").onclick = () => send({ type: "arm" });
$("take").onclick = () => send({ type: "hello", role: "operator", client: "web" });
$("release").onclick = () => send({ type: "release" });
$("recenter").onclick = () => send({ type: "recenter" });

// The keyboard drives virtual controllers in the OpenXR frame (x right, y up, -z forward).
const keys = new Set();
const virt = {
  head: { yaw: 0, pitch: 0 },
  left: { p: [-0.2, 1.0, -0.3], closed: 0 },
  right: { p: [0.2, 1.0, -0.3], closed: 0 },
};
const HAND_SPEED = 0.15; // m/s of the virtual controller
addEventListener("keydown", (e) => {
  if (e.code === "Escape") { estop("Esc key"); e.preventDefault(); return; }
  if (e.code === "Enter" || e.code === "NumpadEnter") { e.preventDefault(); return; }
  if (e.code === "KeyC" && !e.repeat) send({ type: "recenter" });
  if (e.code === "Space") {
    e.preventDefault();
    if (!e.repeat) { const h = e.shiftKey ? virt.left : virt.right; h.closed = h.closed > 0.5 ? 0 : 1; }
  }
  keys.add(e.code);
  if (e.code.startsWith("Arrow")) e.preventDefault();
}, true);
addEventListener("keyup", (e) => { keys.delete(e.code); if (e.code === "Space") e.preventDefault(); }, true);

function quatYawPitch(yaw, pitch) {
  // OpenXR: yaw about +y, then pitch about the new +x (looking down is negative pitch here)
  const cy = Math.cos(yaw / 2), sy = Math.sin(yaw / 2), cp = Math.cos(pitch / 2), sp = Math.sin(pitch / 2);
  return [cy * cp, cy * sp, sy * cp, -sy * sp];
}

let gamepadEstopWas = false;
function desktopInput(dt) {
  const k = (c) => (keys.has(c) ? 1 : 0);
  const moveHand = (h, fwd, back, left, right, up, down) => {
    const v = [k(right) - k(left), k(up) - k(down), -(k(fwd) - k(back))];
    for (let i = 0; i < 3; i++) h.p[i] += v[i] * HAND_SPEED * dt;
    return v.some((x) => x !== 0);
  };
  const rMoving = moveHand(virt.right, "KeyI", "KeyK", "KeyJ", "KeyL", "KeyU", "KeyO");
  const lMoving = moveHand(virt.left, "KeyT", "KeyG", "KeyF", "KeyH", "KeyR", "KeyY");
  virt.head.yaw += (k("ArrowLeft") - k("ArrowRight")) * 0.8 * dt;
  virt.head.pitch += (k("ArrowUp") - k("ArrowDown")) * 0.8 * dt;
  let climb = k("KeyW") - k("KeyS");
  let yaw = k("KeyD") - k("KeyA");
  let trigL = virt.left.closed, trigR = virt.right.closed;
  let estopNow = false;
  for (const gp of navigator.getGamepads ? navigator.getGamepads() : []) {
    if (!gp) continue;
    if (Math.abs(gp.axes[1]) > 0.1) climb = -gp.axes[1];
    if (gp.axes.length > 2 && Math.abs(gp.axes[2]) > 0.1) yaw = gp.axes[2];
    if (gp.buttons[6]) trigL = Math.max(trigL, gp.buttons[6].value);
    if (gp.buttons[7]) trigR = Math.max(trigR, gp.buttons[7].value);
    if (gp.buttons[8] && gp.buttons[8].pressed) estopNow = true; // Back / Select: e-stop
  }
  if (estopNow && !gamepadEstopWas) estop("gamepad Back");
  gamepadEstopWas = estopNow;
  const ctrl = (h, moving, trigger, stick) => ({
    pose: { p: h.p.slice(), q: [1, 0, 0, 0] }, grip: moving ? 1 : 0, trigger, stick, a: false, b: false,
  });
  return {
    head: { p: [0, 1.6, 0], q: quatYawPitch(virt.head.yaw, virt.head.pitch) },
    left: ctrl(virt.left, lMoving, trigL, [0, climb]),
    right: ctrl(virt.right, rMoving, trigR, [yaw, 0]),
  };
}

function sendInput(input) {
  if (stats.role !== "operator") return; // a watcher never drives
  send(Object.assign({ type: "input", seq: seq++, t_client_ms: nowMs() }, input));
  stats.inputsSent++;
}

let lastTick = performance.now();
setInterval(() => {
  if (xrSession) return; // the XR frame loop sends instead
  const t = performance.now();
  const input = desktopInput((t - lastTick) / 1000);
  lastTick = t;
  sendInput(input);
}, 1000 / INPUT_HZ);

// ----------------------------------------------------------------- WebXR
let xrSession = null, xrRef = null, gl = null, glProg = null, glQuad = null, videoTex = null, hudTex = null;
let lastXrSend = 0, hudDirty = true, xrButtons = { estopWas: false, armSince: null, armDone: false };
const hud = document.createElement("canvas");
hud.width = 640; hud.height = 200;

async function setupXrButton() {
  if (!navigator.xr) return;
  if (!(await navigator.xr.isSessionSupported("immersive-vr"))) return;
  const b = $("xr");
  b.hidden = false;
  b.onclick = startXr;
}

function glFail(what, detail) {
  const text = `headset view: ${what}: ${detail || "(no log)"}`;
  stats.glErrors.push(text);
  log(text);
  console.error(text);
}

function initGl(glc) {
  // one program draws a textured rectangle: the video (one half of the stereo frame per eye) and the HUD
  const vs = `attribute vec2 a_p; uniform vec4 u_dst; uniform vec4 u_src; varying vec2 v_uv;
    void main() { v_uv = mix(u_src.xy, u_src.zw, a_p); gl_Position = vec4(mix(u_dst.xy, u_dst.zw, a_p), 0.0, 1.0); }`;
  const fs = `precision mediump float; varying vec2 v_uv; uniform sampler2D u_img;
    void main() { gl_FragColor = texture2D(u_img, v_uv); }`;
  const sh = (type, src, name) => {
    const s = glc.createShader(type);
    glc.shaderSource(s, src);
    glc.compileShader(s);
    if (!glc.getShaderParameter(s, glc.COMPILE_STATUS)) glFail(name + " shader does not compile", glc.getShaderInfoLog(s));
    return s;
  };
  const prog = glc.createProgram();
  glc.attachShader(prog, sh(glc.VERTEX_SHADER, vs, "vertex"));
  glc.attachShader(prog, sh(glc.FRAGMENT_SHADER, fs, "fragment"));
  glc.linkProgram(prog);
  if (!glc.getProgramParameter(prog, glc.LINK_STATUS)) { glFail("program does not link", glc.getProgramInfoLog(prog)); return false; }
  glProg = prog;
  glQuad = glc.createBuffer();
  glc.bindBuffer(glc.ARRAY_BUFFER, glQuad);
  glc.bufferData(glc.ARRAY_BUFFER, new Float32Array([0, 0, 1, 0, 0, 1, 1, 1]), glc.STATIC_DRAW);
  const tex = () => {
    const t = glc.createTexture();
    glc.bindTexture(glc.TEXTURE_2D, t);
    glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_MIN_FILTER, glc.LINEAR);
    glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_MAG_FILTER, glc.LINEAR);
    glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_WRAP_S, glc.CLAMP_TO_EDGE);
    glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_WRAP_T, glc.CLAMP_TO_EDGE);
    return t;
  };
  videoTex = tex();
  hudTex = tex();
  return true;
}

function drawHud() {
  // head-locked panel: the mode as a coloured banner, then tether, altitude, warnings, task events
  const c = hud.getContext("2d"), m = stats.telemetry;
  const [word, cls, text] = m ? modeText(m) : ["NO LINK", "mode-dead", "connecting…"];
  const colours = { "mode-flying": "#17692b", "mode-hold": "#b87a00", "mode-estop": "#c0141c", "mode-idle": "#4a4d52", "mode-dead": "#5b1a6e" };
  c.clearRect(0, 0, hud.width, hud.height);
  c.fillStyle = "rgba(0, 0, 0, 0.55)";
  c.fillRect(0, 0, hud.width, hud.height);
  c.fillStyle = colours[cls] || "#444";
  c.fillRect(0, 0, hud.width, 62);
  c.fillStyle = "#fff";
  c.font = "bold 44px sans-serif";
  c.fillText(word, 14, 48);
  c.font = "20px sans-serif";
  c.fillText(text.slice(0, 44), 230, 40);
  c.font = "24px sans-serif";
  if (m) c.fillText(`tether ${fmt(m.tether_n, 0)} N   altitude ${fmt(m.altitude_m, 2)} m   pitch ${fmt(m.attitude_deg[1], 1)}°`, 14, 96);
  const warns = currentWarnings(m);
  c.fillStyle = warns.length ? "#ffb020" : "#8c8";
  c.fillText(warns.length ? "⚠ " + warns.map((w) => w.text).join(" · ").slice(0, 60) : "no warnings", 14, 132);
  c.fillStyle = "#ddd";
  c.font = "20px sans-serif";
  const ev = m && m.task ? `${m.task.name}: ${m.task.success ? "DONE" : "in progress"} ` +
    m.task.events.slice(-3).map(([, e]) => e).join(", ") : (stats.events.length ? stats.events[stats.events.length - 1] : "");
  c.fillText(ev.slice(0, 40), 14, 168);
  for (const [i, name] of [[0, "L"], [1, "R"]]) {  // the hands' forces: a bar each, right of the events
    const f = handForce(m, i), x = 380 + 130 * i;
    c.fillStyle = "#333";
    c.fillRect(x + 22, 152, 100, 18);
    c.fillStyle = f !== null && f > FORCE_HIGH_N ? "#e05a3b" : "#3b9be0";
    c.fillRect(x + 22, 152, f === null ? 0 : 100 * Math.min(f / FORCE_BAR_FULL_N, 1), 18);
    c.fillStyle = "#ddd";
    c.fillText(name, x, 168);
    c.fillText(f === null ? "–" : fmt(f, 0) + " N", x + 30, 192);
  }
  c.fillStyle = "#ddd";
  c.fillText("B/Y: E-STOP   A+X hold: reset / arm", 14, 194);
  stats.hudDraws = (stats.hudDraws || 0) + 1;
}

async function startXr() {
  xrSession = await navigator.xr.requestSession("immersive-vr", { optionalFeatures: ["local-floor"] });
  const c = document.createElement("canvas");
  gl = c.getContext("webgl", { xrCompatible: true });
  if (!initGl(gl)) log("the headset view cannot be drawn (see the error above)");
  await xrSession.updateRenderState({ baseLayer: new XRWebGLLayer(xrSession, gl) });
  try { xrRef = await xrSession.requestReferenceSpace("local-floor"); }
  catch (e) { xrRef = await xrSession.requestReferenceSpace("local"); }
  xrSession.addEventListener("end", () => { xrSession = null; log("immersive session ended"); });
  send({ type: "recenter" });
  videoDirty = hudDirty = true;
  xrSession.requestAnimationFrame(onXrFrame);
  log("immersive session started");
}
window.samavatarStartXr = startXr;

function poseOf(p) {
  const t = p.transform;
  return { p: [t.position.x, t.position.y, t.position.z], q: [t.orientation.w, t.orientation.x, t.orientation.y, t.orientation.z] };
}

function xrSafetyButtons(sources) {
  // B or Y: e-stop at once. A and X held together for a second: reset an e-stop, or arm a disarmed hold.
  let bPressed = false, a = false, x = false;
  for (const src of sources) {
    if (!src.gamepad) continue;
    const pressed = (i) => !!(src.gamepad.buttons[i] && src.gamepad.buttons[i].pressed);
    if (pressed(5)) bPressed = true;
    if (pressed(4) && src.handedness === "right") a = true;
    if (pressed(4) && src.handedness === "left") x = true;
  }
  if (bPressed && !xrButtons.estopWas) estop("headset B/Y");
  xrButtons.estopWas = bPressed;
  if (a && x) {
    if (xrButtons.armSince === null) xrButtons.armSince = performance.now();
    if (!xrButtons.armDone && performance.now() - xrButtons.armSince >= ARM_HOLD_MS) {
      const m = stats.telemetry;
      if (m && m.mode === "estop") { send({ type: "reset" }); log("reset sent (headset A+X)"); }
      else if (m && m.mode === "hold" && !m.armed) { send({ type: "arm" }); log("arm sent (headset A+X)"); }
      xrButtons.armDone = true; // release both to do it again
    }
  } else { xrButtons.armSince = null; xrButtons.armDone = false; }
}

function drawRect(dst, src, tex) {
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.uniform4fv(gl.getUniformLocation(glProg, "u_dst"), dst);
  gl.uniform4fv(gl.getUniformLocation(glProg, "u_src"), src);
  gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
}

function onXrFrame(time, frame) {
  const session = frame.session;
  session.requestAnimationFrame(onXrFrame);
  const viewer = frame.getViewerPose(xrRef);
  xrSafetyButtons(session.inputSources);
  pulseControllers(session.inputSources, time);
  if (time - lastXrSend >= 1000 / INPUT_HZ - 1) {
    lastXrSend = time;
    const msg = { head: viewer ? poseOf(viewer) : null, left: null, right: null };
    for (const src of session.inputSources) {
      if (!src.gripSpace || !src.gamepad || (src.handedness !== "left" && src.handedness !== "right")) continue;
      const gp = src.gamepad, pose = frame.getPose(src.gripSpace, xrRef);
      const b = (i) => (gp.buttons[i] ? gp.buttons[i].value : 0);
      const ax = (i) => (gp.axes.length > i ? gp.axes[i] : 0);
      msg[src.handedness] = {
        pose: pose ? poseOf(pose) : null, trigger: b(0), grip: b(1),
        stick: [Math.max(-1, Math.min(1, ax(2))), Math.max(-1, Math.min(1, -ax(3)))],
        a: b(4) > 0.5, b: b(5) > 0.5,
      };
    }
    stats.xrInputs++;
    sendInput(msg);
  }
  // draw: the left half of the stereo frame to the left eye, the right half to the right eye, the HUD over both
  const layer = session.renderState.baseLayer;
  gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
  gl.clearColor(0, 0, 0, 1);
  gl.clear(gl.COLOR_BUFFER_BIT);
  if (!viewer || !glProg) return;
  gl.useProgram(glProg);
  gl.bindBuffer(gl.ARRAY_BUFFER, glQuad);
  const loc = gl.getAttribLocation(glProg, "a_p");
  gl.enableVertexAttribArray(loc);
  gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
  gl.uniform1i(gl.getUniformLocation(glProg, "u_img"), 0);
  gl.activeTexture(gl.TEXTURE0);
  if (videoDirty && latestBitmap) {
    gl.bindTexture(gl.TEXTURE_2D, videoTex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, latestBitmap);
    videoDirty = false;
    stats.xrVideoUploads = (stats.xrVideoUploads || 0) + 1;
  }
  if (hudDirty) {
    drawHud();
    gl.bindTexture(gl.TEXTURE_2D, hudTex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, hud);
    hudDirty = false;
  }
  for (const view of viewer.views) {
    const vp = layer.getViewport(view);
    gl.viewport(vp.x, vp.y, vp.width, vp.height);
    gl.disable(gl.BLEND);
    if (stats.xrVideoUploads) {
      const u0 = view.eye === "right" ? 0.5 : 0.0;
      drawRect([-1, -1, 1, 1], [u0, 1, u0 + 0.5, 0], videoTex);
    }
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    drawRect(HUD_RECT, [0, 1, 1, 0], hudTex);
  }
  gl.disable(gl.BLEND);
  const err = gl.getError();
  if (err !== gl.NO_ERROR) glFail("WebGL error", "0x" + err.toString(16));
  stats.xrFrames++;
}
// where the HUD sits in each eye (clip space x0, y0, x1, y1): upper middle, clear of the hands below
const HUD_RECT = [-0.55, 0.42, 0.55, 0.86];
window.samavatarHudRect = HUD_RECT;

showState();
$("estop").hidden = false; // the script runs: the e-stop works
connect();
setupXrButton();

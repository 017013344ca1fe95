// SAM-A operator station: desktop (keyboard, gamepad) and WebXR (headset, two controllers).
// Speaks protocol v1 of samavatar.teleop.protocol; no external scripts (works offline).
"use strict";

const VERSION = 1;
const INPUT_HZ = 50; // operator input rate, as on the real robot
const $ = (id) => document.getElementById(id);
const logBox = $("log");
function log(text) {
  logBox.textContent = (new Date().toISOString().slice(11, 19) + " " + text + "\n" + logBox.textContent).slice(0, 4000);
}

// ------------------------------------------------------------------ link
const params = new URLSearchParams(location.search);
const wsUrl = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" +
  (params.get("token") ? "?token=" + encodeURIComponent(params.get("token")) : "");
let ws = null;
let seq = 0;
const stats = { rttMs: null, offsetS: null, frames: 0, lastFrameAgeMs: null, telemetry: null, role: "", errors: 0 };
window.samavatar = stats; // tests and curious operators can read it

function send(obj) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(Object.assign({ v: VERSION }, obj)));
}
function nowMs() { return performance.timeOrigin + performance.now(); }

function connect() {
  ws = new WebSocket(wsUrl);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => {
    $("link").textContent = "connected"; $("link").className = "good";
    send({ type: "hello", role: "operator", client: "web" });
  };
  ws.onclose = () => {
    $("link").textContent = "disconnected: retrying"; $("link").className = "bad";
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
    else if (m.type === "error") { stats.errors++; log("error " + m.code + ": " + m.text); }
    else if (m.type === "event") log(m.text);
  };
}
setInterval(() => send({ type: "ping", t_client_ms: nowMs() }), 1000);

// ----------------------------------------------------------------- video
const canvas = $("video");
const ctx2d = canvas.getContext("2d");
let latestBitmap = null;
async function onFrame(buf) {
  const view = new DataView(buf);
  const n = view.getUint32(0);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const jpeg = new Blob([new Uint8Array(buf, 4 + n)], { type: "image/jpeg" });
  const bmp = await createImageBitmap(jpeg);
  if (latestBitmap) latestBitmap.close();
  latestBitmap = bmp;
  stats.frames++;
  if (stats.offsetS !== null) stats.lastFrameAgeMs = (nowMs() / 1000 + stats.offsetS - header.t_capture_s) * 1000;
  if (canvas.width !== bmp.width) { canvas.width = bmp.width; canvas.height = bmp.height; }
  ctx2d.drawImage(bmp, 0, 0);
  $("frame-info").textContent = `frame ${header.seq}, ${header.width}x${header.height} (left | right)`;
}

function fmt(x, d) { return x === null || x === undefined ? "–" : Number(x).toFixed(d); }
function onTelemetry(m) {
  stats.telemetry = m;
  $("t-mode").textContent = m.mode + (m.lease ? " (you drive)" : " (watching)");
  $("t-att").textContent = m.attitude_deg.map((a) => fmt(a, 2)).join(" / ") + " deg";
  $("t-alt").textContent = fmt(m.altitude_m, 3) + " m";
  $("t-tether").textContent = fmt(m.tether_n, 1) + " N";
  $("t-thrust").textContent = fmt(100 * m.thrust_fraction, 1) + " %";
  $("t-hands").textContent = m.hands.map((h) => fmt(h, 2)).join(" / ");
  $("t-target").textContent = m.hand_targets_B[1].map((h) => fmt(h, 3)).join(", ") + " m";
  $("t-rtt").textContent = fmt(stats.rttMs, 1) + " ms";
  $("t-i2c").textContent = fmt(m.input_to_command_ms, 1) + " ms";
  $("t-age").textContent = fmt(stats.lastFrameAgeMs, 0) + " ms";
  $("t-rej").textContent = m.rejected;
  if (m.task) {  // a task scene: what the referee has seen
    $("task-row").hidden = false;
    const seen = m.task.events.map(([t, e]) => `${e} ${fmt(t, 1)} s`).join(", ");
    $("t-task").textContent = `${m.task.name}: ${m.task.success ? "DONE" : "in progress"}${seen ? " (" + seen + ")" : ""}`;
  }
}

// -------------------------------------------------------- desktop input
// The keyboard drives virtual controllers in the OpenXR frame (x right, y up, -z forward).
const keys = new Set();
const virt = {
  head: { yaw: 0, pitch: 0 },
  left: { p: [-0.2, 1.0, -0.3], closed: 0 },
  right: { p: [0.2, 1.0, -0.3], closed: 0 },
};
const HAND_SPEED = 0.15; // m/s of the virtual controller
addEventListener("keydown", (e) => {
  if (e.code === "Escape") { send({ type: "estop" }); e.preventDefault(); return; }
  if (e.code === "KeyC") send({ type: "recenter" });
  if (e.code === "Space") {
    const h = e.shiftKey ? virt.left : virt.right;
    h.closed = h.closed > 0.5 ? 0 : 1;
    e.preventDefault();
  }
  keys.add(e.code);
  if (e.code.startsWith("Arrow")) e.preventDefault();
});
addEventListener("keyup", (e) => keys.delete(e.code));
$("estop").onclick = () => send({ type: "estop" });
$("reset").onclick = () => send({ type: "reset" });
$("recenter").onclick = () => send({ type: "recenter" });

function quatYawPitch(yaw, pitch) {
  // OpenXR: yaw about +y, then pitch about the new +x (looking down is negative pitch here)
  const cy = Math.cos(yaw / 2), sy = Math.sin(yaw / 2), cp = Math.cos(pitch / 2), sp = Math.sin(pitch / 2);
  return [cy * cp, cy * sp, sy * cp, -sy * sp];
}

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
  for (const gp of navigator.getGamepads ? navigator.getGamepads() : []) {
    if (!gp) continue;
    if (Math.abs(gp.axes[1]) > 0.1) climb = -gp.axes[1];
    if (gp.axes.length > 2 && Math.abs(gp.axes[2]) > 0.1) yaw = gp.axes[2];
    if (gp.buttons[6]) trigL = Math.max(trigL, gp.buttons[6].value);
    if (gp.buttons[7]) trigR = Math.max(trigR, gp.buttons[7].value);
  }
  const ctrl = (h, moving, trigger, stick) => ({
    pose: { p: h.p.slice(), q: [1, 0, 0, 0] }, grip: moving ? 1 : 0, trigger, stick, a: false, b: false,
  });
  return {
    head: { p: [0, 1.6, 0], q: quatYawPitch(virt.head.yaw, virt.head.pitch) },
    left: ctrl(virt.left, lMoving, trigL, [0, climb]),
    right: ctrl(virt.right, rMoving, trigR, [yaw, 0]),
  };
}

let lastTick = performance.now();
setInterval(() => {
  if (xrSession) return; // the XR frame loop sends instead
  const t = performance.now();
  const input = desktopInput((t - lastTick) / 1000);
  lastTick = t;
  send(Object.assign({ type: "input", seq: seq++, t_client_ms: nowMs() }, input));
}, 1000 / INPUT_HZ);

// ----------------------------------------------------------------- WebXR
let xrSession = null, xrRef = null, gl = null, glProg = null, glTex = null, lastXrSend = 0;
async function setupXrButton() {
  if (!navigator.xr) return;
  if (!(await navigator.xr.isSessionSupported("immersive-vr"))) return;
  const b = $("xr");
  b.hidden = false;
  b.onclick = startXr;
}

function initGl(glc) {
  const vs = `attribute vec2 p; varying vec2 uv; uniform float half;
    void main() { uv = vec2((p.x * 0.5 + 0.5) * 0.5 + half, 0.5 - p.y * 0.5); gl_Position = vec4(p, 0.0, 1.0); }`;
  const fs = `precision mediump float; varying vec2 uv; uniform sampler2D img;
    void main() { gl_FragColor = texture2D(img, uv); }`;
  const sh = (type, src) => { const s = glc.createShader(type); glc.shaderSource(s, src); glc.compileShader(s); return s; };
  glProg = glc.createProgram();
  glc.attachShader(glProg, sh(glc.VERTEX_SHADER, vs));
  glc.attachShader(glProg, sh(glc.FRAGMENT_SHADER, fs));
  glc.linkProgram(glProg);
  const buf = glc.createBuffer();
  glc.bindBuffer(glc.ARRAY_BUFFER, buf);
  glc.bufferData(glc.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), glc.STATIC_DRAW);
  glTex = glc.createTexture();
  glc.bindTexture(glc.TEXTURE_2D, glTex);
  glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_MIN_FILTER, glc.LINEAR);
  glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_WRAP_S, glc.CLAMP_TO_EDGE);
  glc.texParameteri(glc.TEXTURE_2D, glc.TEXTURE_WRAP_T, glc.CLAMP_TO_EDGE);
}

async function startXr() {
  xrSession = await navigator.xr.requestSession("immersive-vr", { optionalFeatures: ["local-floor"] });
  const c = document.createElement("canvas");
  gl = c.getContext("webgl", { xrCompatible: true });
  initGl(gl);
  await xrSession.updateRenderState({ baseLayer: new XRWebGLLayer(xrSession, gl) });
  try { xrRef = await xrSession.requestReferenceSpace("local-floor"); }
  catch (e) { xrRef = await xrSession.requestReferenceSpace("local"); }
  xrSession.addEventListener("end", () => { xrSession = null; });
  send({ type: "recenter" });
  xrSession.requestAnimationFrame(onXrFrame);
  log("immersive session started");
}
window.samavatarStartXr = startXr;

function poseOf(p) {
  const t = p.transform;
  return { p: [t.position.x, t.position.y, t.position.z], q: [t.orientation.w, t.orientation.x, t.orientation.y, t.orientation.z] };
}

function onXrFrame(time, frame) {
  const session = frame.session;
  session.requestAnimationFrame(onXrFrame);
  const viewer = frame.getViewerPose(xrRef);
  if (time - lastXrSend >= 1000 / INPUT_HZ - 1) {
    lastXrSend = time;
    const msg = { type: "input", seq: seq++, t_client_ms: nowMs(), head: viewer ? poseOf(viewer) : null, left: null, right: null };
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
    stats.xrInputs = (stats.xrInputs || 0) + 1;
    send(msg);
  }
  // draw: the left half of the stereo frame to the left eye, the right half to the right eye
  const layer = session.renderState.baseLayer;
  gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
  gl.clearColor(0, 0, 0, 1);
  gl.clear(gl.COLOR_BUFFER_BIT);
  if (!viewer || !latestBitmap) return;
  gl.bindTexture(gl.TEXTURE_2D, glTex);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, latestBitmap);
  gl.useProgram(glProg);
  const loc = gl.getAttribLocation(glProg, "p");
  gl.enableVertexAttribArray(loc);
  gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
  for (const view of viewer.views) {
    const vp = layer.getViewport(view);
    gl.viewport(vp.x, vp.y, vp.width, vp.height);
    gl.uniform1f(gl.getUniformLocation(glProg, "half"), view.eye === "right" ? 0.5 : 0.0);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
  }
  stats.xrFrames = (stats.xrFrames || 0) + 1;
}

connect();
setupXrButton();

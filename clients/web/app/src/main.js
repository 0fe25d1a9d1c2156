// rtbush cockpit (clients/web/app): the 3D view, head-up display, plots and input of the
// browser cockpit; data from rtbush-web over a WebSocket (JSON text frames, one per LCM
// message, "type" first), input to it as binary frames (clients/web/web_msg.h).
// World and chassis axes are ISO 8855 (x forward, y left, z up): the scene uses them as they
// are, with z up for every camera.
import * as THREE from 'three';
import { mergeGeometries } from 'three/examples/jsm/utils/BufferGeometryUtils.js';
import { buildRoad, roadAt } from './road.js';

const C = (window.cockpit = {
  connected: false, vs: null, timing: null, status: null, bridge: null, track: null,
  fps: 0, frames: 0, cam: 'driver', sent: 0, drawn: 0,
});
const q = (id) => document.getElementById(id);
const num = (v, d = NaN) => (typeof v === 'number' && isFinite(v) ? v : d);
const params = new URLSearchParams(location.search);

// ---- scene ---------------------------------------------------------------------------------
// The software renderer (SwiftShader) is the floor this page must run on: no lights and no
// lit materials (the light is baked into vertex colours), no shadows, an opaque canvas without
// stencil or preserved buffer (the compositor copies nothing and blends nothing), one draw call
// per road tile, per instanced cone set, per merged horizon; drawn road first so that the depth
// test rejects the grass and the hills behind it (clients/web/README.md, "Frame rate").
const ROAD_COLOR = 0x555555, GRASS_COLOR = 0x3f7a2e, SKY_COLOR = 0x8ec5ff, CAR_COLOR = 0xd01818;
// ?exp=...: what a frame costs, by parts (tools/cockpit_fps.sh): norender (no 3D frames), empty
// (the sky only), nohud, noplots, nooverlay (HUD, plots and help hidden)
const EXP = params.get('exp') || '';
const renderer = new THREE.WebGLRenderer({ antialias: false, alpha: false, stencil: false,
  preserveDrawingBuffer: false });
renderer.setPixelRatio(1);
q('view').appendChild(renderer.domElement);
if (EXP.includes('nooverlay')) for (const id of ['hud', 'plots', 'help']) q(id).style.display = 'none';
const scene = (C.scene = new THREE.Scene());
scene.background = new THREE.Color(SKY_COLOR);

const LIGHT_DIR = new THREE.Vector3(-0.35, 0.45, 0.82).normalize();
// a geometry's colour with the light baked in per vertex from its normals
function baked(geo, color) {
  const c = new THREE.Color(color), n = geo.attributes.normal, v = new THREE.Vector3();
  const col = new Float32Array(n.count * 3);
  for (let i = 0; i < n.count; i++) {
    v.fromBufferAttribute(n, i);
    const l = 0.55 + 0.45 * Math.max(0, v.dot(LIGHT_DIR));
    col[3 * i] = c.r * l, col[3 * i + 1] = c.g * l, col[3 * i + 2] = c.b * l;
  }
  geo.setAttribute('color', new THREE.BufferAttribute(col, 3));
  return geo;
}
const vcol = new THREE.MeshBasicMaterial({ vertexColors: true });
const flat = (c) => new THREE.MeshBasicMaterial({ color: c });
function planeGeo(x0, x1, y0, y1, z) {
  const g = new THREE.PlaneGeometry(x1 - x0, y1 - y0);
  g.translate((x0 + x1) / 2, (y0 + y1) / 2, z);
  return g;
}
// the road: the bridge's /road.json (its --road or --scenario: OpenDRIVE lanes and markings, or
// the YAML road's heights and bumps: road.js); without one, a flat plane at z = 0 with two
// 3.5 m lanes from y = -1.75 to 5.25, white edge lines and a dashed centre line
const X0 = -200, X1 = 2000;
let roadGroup = null;
C.road = { source: 'none', tiles: 0, triangles: 0 };
function flatRoad() {
  const g = new THREE.Group();
  const grass = new THREE.Mesh(planeGeo(X0, X1, -400, 400, -0.02), flat(GRASS_COLOR));
  grass.renderOrder = 5;
  const parts = [planeGeo(X0, X1, -2.5, 6.0, 0)];
  const marks = [planeGeo(X0, X1, -1.85, -1.70, 0.005), planeGeo(X0, X1, 5.20, 5.35, 0.005)];
  for (let x = X0; x < X1; x += 12) marks.push(planeGeo(x, x + 3, 1.67, 1.83, 0.005));
  g.add(new THREE.Mesh(mergeGeometries(marks), flat(0xf2f2f2)));
  g.add(new THREE.Mesh(mergeGeometries(parts), flat(ROAD_COLOR)));
  g.add(grass);
  return g;
}
function setRoad(g) {
  if (roadGroup) { scene.remove(roadGroup); roadGroup.traverse((o) => o.geometry && o.geometry.dispose()); }
  roadGroup = g;
  scene.add(g);
}
setRoad(flatRoad());
fetch('road.json').then((r) => (r.ok ? r.json() : null)).then((m) => {
  if (!m || !Array.isArray(m.strips)) { C.road.source = 'flat (the bridge has no --road)'; return; }
  const b = buildRoad(m, vcol, flat(GRASS_COLOR));
  setRoad(b.group);
  C.road = { source: m.file, format: m.format, tiles: b.tiles.length, triangles: b.tris, groundZ: b.groundZ, built: b };
  if (C.track) buildTrack(C.track); // the cones onto the road's surface
}).catch((e) => { C.road.source = 'error: ' + e; });
C.roadAt = (x, y) => (C.road.built ? roadAt(C.road.built.tiles, x, y) : null);
// a horizon of distant hills so that roll and pitch read at a glance (one mesh)
const hills = [];
for (let i = 0; i < 24; i++) {
  const a = (i / 24) * Math.PI * 2, r = 600;
  const g = new THREE.ConeGeometry(60 + (i % 5) * 15, 40 + (i % 3) * 25, 8);
  g.rotateX(Math.PI / 2);
  g.translate(Math.cos(a) * r, Math.sin(a) * r, 10);
  hills.push(g);
}
const hillMesh = new THREE.Mesh(mergeGeometries(hills), flat(0x5f8f55));
hillMesh.renderOrder = 6;
scene.add(hillMesh); // follows the car: always on the horizon

// ISO 3888-2 cones from the track frame: both edges of every section, at both ends and at most
// cone_spacing apart (config/tracks/iso3888_2.yaml)
let cones = null;
const coneGeo = new THREE.ConeGeometry(0.15, 0.5, 8);
coneGeo.rotateX(Math.PI / 2);
baked(coneGeo, 0xff7a00);
const coneMat = new THREE.MeshBasicMaterial({ vertexColors: true }); // its own: an instanced mesh's program
function buildTrack(t) {
  if (cones) { scene.remove(cones); cones.dispose(); cones = null; }
  if (!t || !Array.isArray(t.sections)) return;
  const sp = num(t.cone_spacing, 3);
  const at = [];
  for (const s of t.sections) {
    const x0 = num(s.x0), len = num(s.length), w = num(s.width), yc = num(s.y_center, 0);
    if (![x0, len, w].every(isFinite)) continue;
    const k = Math.max(1, Math.ceil(len / sp));
    for (let i = 0; i <= k; i++)
      for (const y of [yc - w / 2, yc + w / 2]) at.push([x0 + (len * i) / k, y]);
  }
  cones = new THREE.InstancedMesh(coneGeo, coneMat, at.length); // one draw call
  const m = new THREE.Matrix4();
  // on the road surface drawn (its z where the road is known, else the flat road's 0)
  at.forEach(([x, y], i) => { const h = C.roadAt(x, y); cones.setMatrixAt(i, m.makeTranslation(x, y, (h ? h.z : 0) + 0.25)); });
  C.cones = at.length;
  scene.add(cones);
}

// the car: boxes and four wheels, placed from VEHICLE_STATE (position of the centre of mass,
// orientation, road-wheel angles, wheel spin)
const CG_H = 0.5, WB_F = 1.2, WB_R = 1.45, TRACK = 1.5, R_WHEEL = 0.31;
const car = new THREE.Group();
scene.add(car);
const body = new THREE.Mesh(baked(new THREE.BoxGeometry(4.3, 1.75, 0.6), CAR_COLOR), vcol);
body.position.set(-0.1, 0, -0.05);
car.add(body);
const cabin = new THREE.Mesh(baked(new THREE.BoxGeometry(2.1, 1.5, 0.5), 0x992020), vcol);
cabin.position.set(-0.4, 0, 0.5);
car.add(cabin);
const wheelGeo = baked(new THREE.CylinderGeometry(R_WHEEL, R_WHEEL, 0.22, 12), 0x202020);
const wheelMat = vcol;
const wheels = [];
for (const [x, y] of [[WB_F, TRACK / 2], [WB_F, -TRACK / 2], [-WB_R, TRACK / 2], [-WB_R, -TRACK / 2]]) {
  const hub = new THREE.Group();
  hub.position.set(x, y, R_WHEEL - CG_H);
  const w = new THREE.Mesh(wheelGeo, wheelMat); // cylinder axis = y = the axle
  hub.add(w);
  car.add(hub);
  wheels.push({ hub, w, spin: 0 });
}

// cameras
const camera = new THREE.PerspectiveCamera(60, 16 / 9, 0.1, 900); // the hills at 600 m; road tiles beyond culled
camera.up.set(0, 0, 1);
const CAMS = ['driver', 'chase', 'top'];
C.cam = CAMS.includes(params.get('cam')) ? params.get('cam') : 'driver';
const tmpV = new THREE.Vector3(), tmpT = new THREE.Vector3();
function placeCamera() {
  const p = car.position, qq = car.quaternion;
  hillMesh.position.set(p.x, p.y, 0);
  if (C.cam === 'driver') {
    tmpV.set(-0.35, 0.38, 0.72).applyQuaternion(qq).add(p);
    tmpT.set(20, 0.38, 0.5).applyQuaternion(qq).add(p);
    camera.up.set(0, 0, 1).applyQuaternion(qq);
  } else if (C.cam === 'chase') {
    const yaw = num(C.vs?.rpy?.[2], 0);
    tmpV.set(p.x - 9 * Math.cos(yaw), p.y - 9 * Math.sin(yaw), p.z + 3.2);
    tmpT.set(p.x + 4 * Math.cos(yaw), p.y + 4 * Math.sin(yaw), p.z);
    camera.up.set(0, 0, 1);
  } else {
    tmpV.set(p.x + 0.01, p.y, p.z + 45);
    tmpT.copy(p);
    camera.up.set(1, 0, 0);
  }
  camera.position.copy(tmpV);
  camera.lookAt(tmpT);
}

// render scale: ?scale=1 (or any fixed factor) or auto (default): below 20 frames/s the
// drawing buffer shrinks (down to 0.35 of the window's pixels) and grows back above 45, so that
// a software renderer keeps the page and its input responsive
let scaleMode = params.get('scale') || 'auto';
let scale = scaleMode === 'auto' ? 1 : Math.min(1, Math.max(0.1, Number(scaleMode) || 1));
C.setScale = (m) => { scaleMode = String(m); if (scaleMode !== 'auto') scale = Number(m); resize(); };
function adaptScale() {
  if (scaleMode !== 'auto') return;
  if (C.fps < 20 && scale > 0.35) { scale = Math.max(0.35, scale * 0.7); resize(); }
  else if (C.fps > 45 && scale < 1) { scale = Math.min(1, scale / 0.7); resize(); }
}
function resize() {
  const w = window.innerWidth, h = window.innerHeight;
  renderer.setPixelRatio(scale);
  C.scale = scale;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

function applyState(vs) {
  const pos = vs.position, o = vs.orientation;
  if (Array.isArray(pos)) car.position.set(num(pos[0], 0), num(pos[1], 0), num(pos[2], CG_H));
  if (Array.isArray(o)) car.quaternion.set(num(o[1], 0), num(o[2], 0), num(o[3], 0), num(o[0], 1)).normalize();
  const rw = Array.isArray(vs.road_wheel_angle) ? vs.road_wheel_angle : [0, 0];
  for (let i = 0; i < 4; i++) {
    wheels[i].hub.rotation.z = i < 2 ? num(rw[i], 0) : 0;
  }
}

// ---- head-up display ---------------------------------------------------------------------------
const GEARS = { '-1': 'R', 0: 'N', 1: 'D' };
// a DOM text is written only when it changed: each write costs a paint and a composite
const shown = new Map();
function setText(id, text, cls) {
  if (shown.get(id) === text) return;
  shown.set(id, text);
  const el = q(id);
  el.textContent = text;
  if (cls !== undefined) el.className = cls;
}
function hud() {
  const vs = C.vs;
  if (vs) {
    const s = num(vs.speed);
    setText('speed', isFinite(s) ? (s * 3.6).toFixed(1) : '--.-');
    setText('simtime', (num(vs.utime, 0) / 1e6).toFixed(3));
    setText('steer', isFinite(num(vs.steering_wheel_angle)) ? (vs.steering_wheel_angle * 180 / Math.PI).toFixed(0) : '--');
    // fields the server may or may not have (engine speed and gear of the powertrain)
    const rpm = num(vs.engine_speed_rpm, num(vs.engine_rpm, isFinite(num(vs.engine_speed)) ? vs.engine_speed * 30 / Math.PI : NaN));
    setText('rpm', isFinite(rpm) ? rpm.toFixed(0) : '--');
    const g = vs.gear ?? vs.current_gear ?? inputState.gear;
    setText('gear', GEARS[g] ?? String(g));
  }
  const t = C.timing;
  if (t) {
    const health = ['ok', 'DEGRADED', 'FAULT'][num(t.health, 0)] ?? t.health;
    setText('timing', `${t.rate_hz} Hz, rtf ${num(t.real_time_factor, 0).toFixed(3)}, ` +
      `p99 ${(num(t.window_compute_p99_ns, 0) / 1e3).toFixed(0)} us, overruns ${t.window_tick_overruns}, ${health}`);
  }
  const st = C.status;
  if (st) setText('state', ['INIT', 'READY', 'RUNNING', 'PAUSED', 'FAULT', 'STOPPED'][st.state] ?? st.state);
  const b = C.bridge;
  if (b) {
    setText('inputstate', b.allow_input
      ? `allowed${b.signed ? ', signed' : ''}${b.driver ? ' (you drive)' : ''}, ${b.input_accepted} sent`
      : `refused by the bridge (no --allow-input): ${b.input_refused} refused`, b.allow_input ? '' : 'refused');
  }
  setText('cam', C.cam);
  setText('fps', `${C.fps.toFixed(1)} (x${scale.toFixed(2)})`);
}

// ---- plots: 10 s of lateral acceleration, yaw rate and each bushing's load --------------------
const WINDOW_S = 10, NMAX = 4000;
function series() { return { t: new Float64Array(NMAX), v: new Float64Array(NMAX), n: 0, head: 0 }; }
function push(s, t, v) { s.t[s.head] = t; s.v[s.head] = v; s.head = (s.head + 1) % NMAX; if (s.n < NMAX) s.n++; }
const ay = series(), r = series();
const loads = []; // per bushing
let loadNames = [];
let lastPlotT = -1;
// willReadFrequently: a CPU canvas (a GPU one goes through the same software renderer as the 3D
// view and costs it frames)
const pc = q('plots'), pctx = pc.getContext('2d', { willReadFrequently: true });
const PALETTE = ['#ff6b6b', '#ffd93d', '#6bcB77', '#4d96ff', '#c77dff', '#ff9f1c', '#2ec4b6', '#e71d36'];
function drawSeries(ss, y0, h, title, unit, colors) {
  const W = pc.width, now = lastPlotT;
  let lo = Infinity, hi = -Infinity;
  for (const s of ss) for (let k = 0; k < s.n; k++) { const i = (s.head - 1 - k + NMAX) % NMAX; if (now - s.t[i] > WINDOW_S) break; lo = Math.min(lo, s.v[i]); hi = Math.max(hi, s.v[i]); }
  if (!isFinite(lo)) { lo = -1; hi = 1; }
  if (hi - lo < 1e-6) { hi += 0.5; lo -= 0.5; }
  pctx.fillStyle = '#fff';
  pctx.fillText(`${title} [${lo.toFixed(2)} .. ${hi.toFixed(2)}] ${unit}`, 6, y0 + 11);
  ss.forEach((s, j) => {
    pctx.strokeStyle = colors[j % colors.length];
    pctx.beginPath();
    let first = true;
    const step = Math.max(1, Math.ceil(s.n / 400)); // at most ~400 points a line
    for (let k = 0; k < s.n; k += step) {
      const i = (s.head - 1 - k + NMAX) % NMAX;
      const age = now - s.t[i];
      if (age > WINDOW_S) break;
      const x = W - 6 - (age / WINDOW_S) * (W - 12);
      const y = y0 + h - 4 - ((s.v[i] - lo) / (hi - lo)) * (h - 18);
      if (first) { pctx.moveTo(x, y); first = false; } else pctx.lineTo(x, y);
    }
    pctx.stroke();
  });
}
function drawPlots() {
  if (pc.hidden || document.hidden) return;
  pctx.clearRect(0, 0, pc.width, pc.height);
  pctx.font = '11px sans-serif';
  drawSeries([ay], 0, 100, 'lateral acceleration', 'm/s²', ['#4d96ff']);
  drawSeries([r], 105, 100, 'yaw rate', 'rad/s', ['#ffd93d']);
  drawSeries(loads, 210, 120, `bushing force |F| (${loadNames.length})`, 'N', PALETTE);
}

// ---- input: keyboard and Gamepad API -------------------------------------------------------------
const inputState = { steer: 0, throttle: 0, brake: 0, gear: 1, active: false };
const keys = new Set();
window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement) return;
  if (['ArrowLeft', 'ArrowRight', 'ArrowUp', 'ArrowDown'].includes(e.key)) {
    keys.add(e.key); inputState.active = true; e.preventDefault();
  } else if (e.key === 'c' || e.key === 'C') {
    C.cam = CAMS[(CAMS.indexOf(C.cam) + 1) % CAMS.length];
  } else if (e.key === 'g' || e.key === 'G') {
    openCalib();
  } else if (e.key === 'p' || e.key === 'P') {
    pc.hidden = !pc.hidden; // hidden plots are not drawn
  }
});
window.addEventListener('keyup', (e) => keys.delete(e.key));
window.addEventListener('blur', () => keys.clear());

const CAL_KEY = 'rtbush.gamepad';
const CAL_DEFAULT = { steer: 0, steerInv: false, range: 180, thr: -1, thrInv: false, brk: -1, brkInv: false, rest: 0 };
function loadCal() {
  try { return { ...CAL_DEFAULT, ...JSON.parse(localStorage.getItem(CAL_KEY) || '{}') }; } catch { return { ...CAL_DEFAULT }; }
}
let cal = loadCal();
function pedal(gp, axis, inv, button) {
  if (axis < 0) return gp.buttons[button] ? num(gp.buttons[button].value, 0) : 0;
  let v = num(gp.axes[axis], cal.rest);
  if (inv) v = -v;
  const u = cal.rest === -1 ? (v + 1) / 2 : v; // wheel pedals rest at -1, triggers and sticks at 0
  return Math.min(1, Math.max(0, u));
}
function firstPad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const p of pads) if (p && p.connected !== false) return p;
  return null;
}
const STEER_RATE = 4.0, STEER_MAX = 2.0; // rad/s and rad of the hand wheel, keyboard
function updateInput(dt) {
  const gp = firstPad();
  if (gp) {
    inputState.active = true;
    let s = num(gp.axes[cal.steer], 0);
    if (cal.steerInv) s = -s;
    inputState.steer = -s * (cal.range * Math.PI / 180); // axis right (+) turns right: negative
    inputState.throttle = pedal(gp, cal.thr, cal.thrInv, 7);
    inputState.brake = pedal(gp, cal.brk, cal.brkInv, 6);
    return;
  }
  const l = keys.has('ArrowLeft'), rr = keys.has('ArrowRight');
  if (l && !rr) inputState.steer = Math.min(STEER_MAX, inputState.steer + STEER_RATE * dt);
  else if (rr && !l) inputState.steer = Math.max(-STEER_MAX, inputState.steer - STEER_RATE * dt);
  else inputState.steer *= Math.exp(-dt / 0.25); // back to centre
  inputState.throttle = keys.has('ArrowUp') ? 1 : 0;
  inputState.brake = keys.has('ArrowDown') ? 1 : 0;
}
function sendDrive() {
  if (!ws || ws.readyState !== 1 || !inputState.active) return;
  const b = new ArrayBuffer(26), v = new DataView(b);
  v.setUint8(0, 0x44);
  v.setFloat64(1, inputState.steer, true);
  v.setFloat64(9, inputState.throttle, true);
  v.setFloat64(17, inputState.brake, true);
  v.setInt8(25, inputState.gear);
  ws.send(b);
  C.sent++;
}
function sendControl(cmd) {
  if (!ws || ws.readyState !== 1) return;
  ws.send(new Uint8Array([0x43, cmd]));
}
[['b-start', 0], ['b-pause', 1], ['b-resume', 2], ['b-reset', 3]].forEach(([id, c]) => (q(id).onclick = () => sendControl(c)));
let inT = performance.now();
setInterval(() => { // 50 Hz, on the real time elapsed (a starved timer still steers at the rate)
  const t = performance.now();
  updateInput(Math.min(0.1, (t - inT) / 1000));
  inT = t;
  sendDrive();
}, 20);

// calibration page
let calibTimer = null;
function openCalib() {
  q('calib').hidden = false;
  const set = (id, v) => { const e = q(id); if (e.type === 'checkbox') e.checked = v; else e.value = v; };
  set('c-steer', cal.steer); set('c-steer-inv', cal.steerInv); set('c-range', cal.range);
  set('c-thr', cal.thr); set('c-thr-inv', cal.thrInv); set('c-brk', cal.brk); set('c-brk-inv', cal.brkInv);
  set('c-rest', cal.rest);
  clearInterval(calibTimer);
  calibTimer = setInterval(() => {
    const gp = firstPad();
    q('pads').textContent = gp
      ? `${gp.id}: axes ${Array.from(gp.axes, (a, i) => `${i}:${a.toFixed(2)}`).join(' ')} | buttons pressed ${gp.buttons.map((b, i) => (b.pressed ? i : null)).filter((i) => i !== null).join(',') || 'none'}`
      : 'no gamepad: press a button on it';
  }, 100);
}
q('c-close').onclick = () => { q('calib').hidden = true; clearInterval(calibTimer); };
q('c-save').onclick = () => {
  const n = (id) => Number(q(id).value), b = (id) => q(id).checked;
  cal = { steer: n('c-steer'), steerInv: b('c-steer-inv'), range: n('c-range'), thr: n('c-thr'), thrInv: b('c-thr-inv'),
          brk: n('c-brk'), brkInv: b('c-brk-inv'), rest: n('c-rest') };
  localStorage.setItem(CAL_KEY, JSON.stringify(cal));
  q('c-msg').textContent = 'saved';
};

// ---- the connection ---------------------------------------------------------------------------------
let ws = null;
function connect() {
  ws = new WebSocket(`ws://${location.host}/`, 'rtbush');
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => { C.connected = true; q('conn').textContent = `connected to ${location.host}`; };
  ws.onclose = () => { C.connected = false; q('conn').textContent = 'disconnected: retrying'; setTimeout(connect, 1000); };
  ws.onmessage = (ev) => {
    if (typeof ev.data !== 'string') return;
    let m;
    try { m = JSON.parse(ev.data); } catch { return; }
    switch (m.type) {
      case 'vehicle_state': {
        C.vs = m;
        applyState(m);
        const t = num(m.utime, 0) / 1e6;
        if (t < lastPlotT) { ay.n = r.n = 0; loads.forEach((s) => (s.n = 0)); } // a reset
        lastPlotT = t;
        push(ay, t, num(m.acceleration?.[1], 0));
        push(r, t, num(m.angular_velocity?.[2], 0));
        break;
      }
      case 'bushing_loads': {
        const t = num(m.utime, 0) / 1e6;
        loadNames = m.name || [];
        while (loads.length < loadNames.length) loads.push(series());
        (m.force || []).forEach((f, i) => push(loads[i], t, Math.hypot(num(f[0], 0), num(f[1], 0), num(f[2], 0))));
        break;
      }
      case 'timing': C.timing = m; break;
      case 'sim_status': C.status = m; break;
      case 'bridge': C.bridge = m; break;
      case 'track': C.track = m.track; buildTrack(m.track); break;
    }
  };
}
connect();

// ---- the frame loop ------------------------------------------------------------------------------------
let fpsT0 = performance.now(), fpsN = 0;
const emptyScene = new THREE.Scene();
emptyScene.background = new THREE.Color(SKY_COLOR);
function frame(now) {
  placeCamera();
  if (EXP.includes('empty')) renderer.render(emptyScene, camera);
  else if (!EXP.includes('norender')) renderer.render(scene, camera);
  C.frames++;
  fpsN++;
  if (now - fpsT0 >= 1000) { C.fps = (fpsN * 1000) / (now - fpsT0); fpsT0 = now; fpsN = 0; adaptScale(); }
  requestAnimationFrame(frame);
}
// the HUD and the plots on their own clock, whatever the frame rate
// (10 Hz and 5 Hz: on the software renderer every DOM or 2D-canvas change is a raster and a
// composite of its layer that the 3D view's frames wait for)
if (!EXP.includes('nohud')) setInterval(hud, 100);
if (!EXP.includes('noplots')) setInterval(drawPlots, 200);
// the view's pixels, for the tests: rendered and read in one task (the drawing buffer is not
// preserved after it is composited)
C.readPixels = () => {
  placeCamera();
  renderer.render(scene, camera);
  const gl = renderer.getContext(), W = gl.drawingBufferWidth, H = gl.drawingBufferHeight;
  const px = new Uint8Array(W * H * 4);
  gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, px);
  return { W, H, px };
};
C.renderInfo = () => ({ calls: renderer.info.render.calls, triangles: renderer.info.render.triangles });
requestAnimationFrame(frame);

// test_browser.mjs URL MODE OUTDIR: the cockpit page in Debian's chromium (headless, SwiftShader
// software WebGL), driven by playwright-core from app/node_modules (nothing downloaded), against
// a bridge and a real server that test_browser_netns.sh started. MODE:
//   input   the page connects; the speed and sim time shown are sampled (checked against the LCM
//           log by check_browser.py); the chase view is drawn (the canvas's pixels: road grey
//           below the horizon, the red car body in the middle, sky above; a screenshot saved);
//           the frame rate at 1280x720 measured; the keyboard (left, then right arrow) and a fake
//           gamepad (navigator.getGamepads, injected before the page loads, plugged in after the
//           keyboard part) turn the car the
//           right way (yaw rate sign of VEHICLE_STATE, with the bridge's input_seq applied)
//           The road drawn is the scenario's (flat, z0 = -0.4904): the built geometry under the
//           car is at that height.
//   refuse  (a bridge without --allow-input) the arrows are sent, refused and counted by the
//           bridge, shown as refused on the page; the server applies no input. The road drawn
//           is the OpenDRIVE country road: the built geometry passes through the points of
//           RB_ROAD_POINTS (rtbush-road --st: x, y, z, lane_type) within 1 cm, in their lanes.
// Prints one JSON line of results ("RESULT {...}") and exits 1 on a failed check.
import { createRequire } from 'module';
import fs from 'fs';
const require = createRequire(new URL('./app/package.json', import.meta.url));
const { chromium } = require('playwright-core');

const [url, mode, outdir] = process.argv.slice(2);
const res = { mode };
const fail = (msg) => { console.error('FAIL: ' + msg); console.log('RESULT ' + JSON.stringify(res)); process.exit(1); };
const T0 = Date.now();
const stage = (what) => console.error(`[${((Date.now() - T0) / 1000).toFixed(1)} s] ${what}`);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const browser = await chromium.launch({
  executablePath: process.env.RB_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
stage('chromium started');
try {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  // a fake gamepad (navigator.getGamepads), absent until the test plugs it in
  await ctx.addInitScript(() => {
    window.__pad = { id: 'fake wheel (test)', index: 0, connected: true, mapping: '', timestamp: 0,
      axes: [0, 0, 0, 0],
      buttons: Array.from({ length: 12 }, (_, i) => ({ pressed: i === 7, touched: false, value: i === 7 ? 0.4 : 0 })) };
    window.__padOn = false;
    navigator.getGamepads = () => (window.__padOn ? [window.__pad] : []);
  });
  const page = await ctx.newPage();
  page.on('pageerror', (e) => console.error('page error: ' + e.message));
  await page.goto(url + '?cam=chase&scale=1'); // full resolution for the frame rate and the view
  stage('page loaded');
  await page.waitForFunction(() => window.cockpit && window.cockpit.connected && window.cockpit.vs && window.cockpit.bridge,
                             null, { timeout: 15000 }).catch(() => fail('the page did not connect and receive VEHICLE_STATE'));
  stage('connected');
  res.webgl = await page.evaluate(() => {
    const gl = document.querySelector('#view canvas').getContext('webgl2');
    const d = gl.getExtension('WEBGL_debug_renderer_info');
    return d ? gl.getParameter(d.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  });
  if (mode === 'input') {
    // the speed shown, with the sim time of the state it came from (one HUD update)
    res.samples = [];
    for (let i = 0; i < 5; i++) {
      await sleep(150);
      res.samples.push(await page.evaluate(() => ({ speed: document.getElementById('speed').textContent,
                                                     t: document.getElementById('simtime').textContent })));
    }
    // the frame rate at 1280x720 (3 s)
    const f0 = await page.evaluate(() => window.cockpit.frames);
    const t0 = Date.now();
    await sleep(2000);
    const f1 = await page.evaluate(() => window.cockpit.frames);
    res.fps = ((f1 - f0) * 1000) / (Date.now() - t0);
    // the chase view: classify the canvas's pixels
    await page.screenshot({ path: `${outdir}/cockpit_chase.png` });
    const classify = () => page.evaluate(() => {
      const { W, H, px } = window.cockpit.readPixels(); // rendered and read in one task
      const count = (x0, x1, y0, y1, f) => { // fractions of the width/height, y from the top
        let n = 0, t = 0;
        for (let y = Math.floor(y0 * H); y < Math.floor(y1 * H); y += 2)
          for (let x = Math.floor(x0 * W); x < Math.floor(x1 * W); x += 2) {
            const i = ((H - 1 - y) * W + x) * 4, r = px[i], g = px[i + 1], b = px[i + 2];
            t++; if (f(r, g, b)) n++;
          }
        return n / t;
      };
      const grey = (r, g, b) => Math.abs(r - g) < 12 && Math.abs(g - b) < 12 && r > 40 && r < 140;
      const red = (r, g, b) => r > 110 && g < 70 && b < 70;
      const sky = (r, g, b) => b > 180 && b > r + 30;
      const at = (x, y) => Array.from(px.slice(((H - 1 - y) * W + x) * 4, ((H - 1 - y) * W + x) * 4 + 3));
      return { bottom_px: at(W >> 1, H - 5), road_bottom: count(0.3, 0.7, 0.85, 1.0, grey), car_centre: count(0.4, 0.6, 0.45, 0.75, red),
               sky_top: count(0.0, 1.0, 0.0, 0.12, sky), red_top: count(0.0, 1.0, 0.0, 0.12, red) };
    });
    // (up to three reads, 0.5 s apart: the first frames after a resize may still be blank)
    for (let k = 0; k < 3; k++) {
      res.pixels = await classify();
      const p = res.pixels;
      if (p.road_bottom > 0.5 && p.car_centre > 0.1 && p.sky_top > 0.5) break;
      await sleep(500);
    }
    const p = res.pixels;
    if (!(p.road_bottom > 0.5)) fail(`no road below the car: ${JSON.stringify(p)}`);
    if (!(p.car_centre > 0.1)) fail(`no car in the middle of the chase view: ${JSON.stringify(p)}`);
    if (!(p.sky_top > 0.5 && p.red_top < 0.01)) fail(`no sky above: ${JSON.stringify(p)}`);

    stage('view checked');
    // the scenario's road as drawn: under the car, at the flat road's z0
    res.road = await page.evaluate(() => { const p = window.cockpit.vs.position, c = window.cockpit;
      return { format: c.road.format, tiles: c.road.tiles, under_car: c.roadAt(p[0], p[1]), lane_left: c.roadAt(p[0] + 30, 3.5) }; });
    if (res.road.format !== 'yaml') fail(`the scenario's road was not drawn: ${JSON.stringify(res.road)}`);
    if (!(res.road.under_car && Math.abs(res.road.under_car.z - -0.4904) < 0.002 && res.road.under_car.type === 'driving'))
      fail(`the road under the car: ${JSON.stringify(res.road)}, expected driving at z = -0.4904`);
    await page.evaluate(() => window.cockpit.setScale(0.25)); // then a small buffer: responsive input on a loaded machine
    // the keyboard: left arrow (with throttle) turns left, right arrow right
    // hold until the yaw rate has the expected sign (at most 10 s), then read the state
    const state = () => page.evaluate(() => ({ r: window.cockpit.vs.angular_velocity[2], seq: window.cockpit.vs.input_seq,
                                               sw: window.cockpit.vs.steering_wheel_angle, speed: window.cockpit.vs.speed }));
    const until = (sign) => page.waitForFunction((sg) => sg * window.cockpit.vs.angular_velocity[2] > 0.05 && window.cockpit.vs.input_seq > 0,
                                                 sign, { timeout: 10000, polling: 100 }).catch(() => {});
    const yawAfter = async (key, sign) => {
      await page.keyboard.down('ArrowUp');
      await page.keyboard.down(key);
      await until(sign);
      const v = await state();
      await page.keyboard.up(key);
      await page.keyboard.up('ArrowUp');
      return v;
    };
    res.key_left = await yawAfter('ArrowLeft', 1);
    res.key_right = await yawAfter('ArrowRight', -1);
    if (!(res.key_left.seq > 0)) fail('the server applied no input from the page');
    if (!(res.key_left.r > 0.05)) fail(`left arrow: yaw rate ${res.key_left.r}, expected > 0.05`);
    if (!(res.key_right.r < -0.05)) fail(`right arrow: yaw rate ${res.key_right.r}, expected < -0.05`);
    stage('keyboard done');
    // the fake gamepad: axis 0 left (-0.4) turns left, right (+0.4) turns right
    const padState = () => page.evaluate(() => ({ r: window.cockpit.vs.angular_velocity[2], seq: window.cockpit.vs.input_seq, sw: window.cockpit.vs.steering_wheel_angle }));
    await page.evaluate(() => { window.__pad.axes[0] = -0.4; window.__padOn = true; });
    await until(1);
    res.pad_left = await padState();
    await page.evaluate(() => { window.__pad.axes[0] = 0.4; });
    await until(-1);
    res.pad_right = await padState();
    stage('gamepad done');
    if (!(res.pad_left.r > 0.05 && res.pad_left.sw > 0)) fail(`gamepad left: ${JSON.stringify(res.pad_left)}`);
    if (!(res.pad_right.r < -0.05 && res.pad_right.sw < 0)) fail(`gamepad right: ${JSON.stringify(res.pad_right)}`);
    if (!(res.pad_right.seq > res.key_right.seq)) fail('the gamepad input was not applied after the keyboard');
  } else {
    // the OpenDRIVE road as drawn against the road library's points
    await page.waitForFunction(() => window.cockpit.road.tiles > 0, null, { timeout: 10000 })
      .catch(() => fail('the OpenDRIVE road was not built'));
    const pts = JSON.parse(process.env.RB_ROAD_POINTS || '[]');
    if (pts.length < 6) fail('no reference points (RB_ROAD_POINTS)');
    res.road_points = await page.evaluate((pts) => pts.map((p) => ({ s: p.s, t: p.t, lane_type: p.lane_type, z: p.z,
      drawn: window.cockpit.roadAt(p.x, p.y) })), pts);
    res.road_format = await page.evaluate(() => window.cockpit.road.format);
    for (const p of res.road_points) {
      const want = p.lane_type === 'none' ? 'verge' : p.lane_type; // beyond the last lane: the verge drawn
      const zw = want === 'verge' ? p.z - 0.02 : p.z; // (drawn 2 cm low: road.js VERGE_DROP)
      if (!p.drawn || Math.abs(p.drawn.z - zw) > 0.01 || p.drawn.type !== want)
        fail(`the road drawn at s ${p.s}, t ${p.t}: ${JSON.stringify(p.drawn)}, expected ${want} at z ${p.z}`);
    }
    res.road_off = await page.evaluate((p) => window.cockpit.roadAt(p.x + 200, p.y - 200), pts[0]);
    if (res.road_off) fail(`a road drawn 280 m from the road: ${JSON.stringify(res.road_off)}`);
    stage('OpenDRIVE road checked');
    const seq0 = await page.evaluate(() => window.cockpit.vs.input_seq);
    await page.keyboard.down('ArrowLeft');
    await sleep(800);
    await page.keyboard.up('ArrowLeft');
    await page.waitForFunction(() => window.cockpit.bridge.input_refused > 0, null, { timeout: 5000 })
      .catch(() => fail('the bridge did not report refused input'));
    await sleep(600);
    res.refused = await page.evaluate(() => ({ refused: window.cockpit.bridge.input_refused, accepted: window.cockpit.bridge.input_accepted,
      shown: document.getElementById('inputstate').textContent, seq: window.cockpit.vs.input_seq, sent: window.cockpit.sent }));
    res.refused.seq0 = seq0;
    if (res.refused.accepted !== 0) fail('input accepted without --allow-input');
    if (!/refused/.test(res.refused.shown)) fail(`the page does not show the refusal: ${res.refused.shown}`);
    if (res.refused.seq !== seq0) fail(`the server applied input: seq ${seq0} -> ${res.refused.seq}`);
  }
} finally {
  await browser.close();
}
console.log('RESULT ' + JSON.stringify(res));

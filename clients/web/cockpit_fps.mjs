// cockpit_fps.mjs URL [SECONDS] [QUERY]: the cockpit page's frame rate in headless chromium at
// 1280x720 on the software renderer (SwiftShader), the way test_browser.mjs measures it (the
// page's frame counter over the window), plus the distribution of frame intervals and the time
// spent in the page's frame callback (requestAnimationFrame wrapped before the page loads).
// tools/cockpit_fps.sh starts the server and the bridge for it. Prints one JSON line.
import { createRequire } from 'module';
const require = createRequire(new URL('./app/package.json', import.meta.url));
const { chromium } = require('playwright-core');
const [url, secs = '6', query = '?cam=chase&scale=1'] = process.argv.slice(2);
const browser = await chromium.launch({ executablePath: process.env.RB_CHROMIUM || '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'] });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
import fs from 'fs';
// CPU seconds of chromium's processes by --type (gpu-process: SwiftShader and the compositor's
// drawing; renderer: the page's JavaScript, layout, paint and raster; browser), from /proc
function cpuByType() {
  const out = {};
  for (const d of fs.readdirSync('/proc')) {
    if (!/^[0-9]+$/.test(d)) continue;
    try {
      const cmd = fs.readFileSync(`/proc/${d}/cmdline`, 'utf8');
      if (!cmd.includes('chrom')) continue;
      const m = /--type=([a-z-]+)/.exec(cmd), type = m ? m[1] : 'browser';
      const st = fs.readFileSync(`/proc/${d}/stat`, 'utf8').split(') ')[1].split(' ');
      out[type] = (out[type] || 0) + (Number(st[11]) + Number(st[12])) / 100; // utime + stime, ticks of 10 ms
    } catch { /* gone */ }
  }
  return out;
}
try {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  await ctx.addInitScript(() => {
    const raf = window.requestAnimationFrame.bind(window);
    window.__fr = { t: [], cb: [] };
    window.requestAnimationFrame = (f) => raf((now) => {
      const a = performance.now();
      f(now);
      window.__fr.t.push(now);
      window.__fr.cb.push(performance.now() - a);
    });
  });
  const page = await ctx.newPage();
  await page.goto(url + query);
  await page.waitForFunction(() => window.cockpit && window.cockpit.connected && window.cockpit.vs, null, { timeout: 20000 });
  await sleep(2000); // shaders compiled, the road loaded
  await page.evaluate(() => { window.__fr.t.length = 0; window.__fr.cb.length = 0; });
  const c0 = cpuByType();
  const f0 = await page.evaluate(() => window.cockpit.frames), t0 = Date.now();
  await sleep(Number(secs) * 1000);
  const f1 = await page.evaluate(() => window.cockpit.frames), t1 = Date.now();
  const c1 = cpuByType(), cpu = {};
  for (const k of Object.keys(c1)) cpu[k] = Number(((c1[k] - (c0[k] || 0)) / ((t1 - t0) / 1000)).toFixed(2)); // cores
  const r = await page.evaluate(() => {
    const t = window.__fr.t, cb = window.__fr.cb.slice().sort((a, b) => a - b);
    const dt = []; for (let i = 1; i < t.length; i++) dt.push(t[i] - t[i - 1]);
    dt.sort((a, b) => a - b);
    const q = (a, p) => (a.length ? a[Math.min(a.length - 1, Math.floor(p * a.length))] : NaN);
    return { interval_ms_median: q(dt, 0.5), interval_ms_p90: q(dt, 0.9), callback_ms_median: q(cb, 0.5),
             callback_ms_p90: q(cb, 0.9), scale: window.cockpit.scale, info: window.cockpit.renderInfo ? window.cockpit.renderInfo() : null };
  });
  if (process.env.RB_FPS_SHOT) await page.screenshot({ path: process.env.RB_FPS_SHOT });
  r.road = await page.evaluate(() => { const { built, ...rest } = window.cockpit.road || {}; return rest; });
  const load = (await import('os')).loadavg()[0];
  // CPU per frame: what the frame costs, whatever share of the cores the machine's load leaves
  const fps = ((f1 - f0) * 1000) / (t1 - t0), tot = Object.values(cpu).reduce((a, b) => a + b, 0);
  console.log(JSON.stringify({ fps, cpu_ms_per_frame: (tot * 1000) / fps, gpu_ms_per_frame: ((cpu['gpu-process'] || 0) * 1000) / fps,
                               ...r, cpu_cores: cpu, loadavg1: load, query }));
} finally {
  await browser.close();
}

// Drives headless Chromium over Saffron replay pages.
//
//   node check.mjs check REPLAY.html OUT_DIR
//     Opens the replay, seeks with the time slider to t = 0, the landing (the impact) and the
//     end, screenshots each (OUT_DIR/<name>-<moment>.png) and checks that the time display
//     follows the slider, that robot-coloured pixels fill the middle of the view around where
//     the camera aims (the CoM), that play advances time and the step button moves one frame,
//     and that the console shows no error. Exit code 1 on any failed check.
//   node check.mjs screenshot REPLAY.html OUT.png [t0|impact|after-impact|end]
//     One screenshot at that moment (default: impact), for the documentation.
//
// Playwright starts Chromium with a fresh profile of its own. Chromium is /usr/bin/chromium (Debian's `chromium`; CHROMIUM overrides). When it is missing
// the check is skipped with a message, unless SAFFRON_REQUIRE_CHROMIUM=1 (CI), which fails.
import { chromium } from 'playwright-core';
import { existsSync, mkdirSync } from 'node:fs';
import { basename, join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const executable = process.env.CHROMIUM || '/usr/bin/chromium';
const [mode, replay, out, moment = 'impact'] = process.argv.slice(2);
if (!['check', 'screenshot'].includes(mode) || !replay || !out) {
  console.error('usage: node check.mjs check REPLAY.html OUT_DIR | screenshot REPLAY.html OUT.png [t0|impact|after-impact|end]');
  process.exit(2);
}
if (!existsSync(executable)) {
  const message = `replay browser test skipped: ${executable} not found (apt-get install chromium)`;
  if (process.env.SAFFRON_REQUIRE_CHROMIUM === '1') {
    console.error(message.replace('skipped', 'failed'));
    process.exit(1);
  }
  console.log(message);
  process.exit(0);
}
if (!existsSync(replay)) {
  console.error(`${replay}: not found`);
  process.exit(2);
}

// Documentation screenshots are smaller than the checked ones (the PNGs are committed).
const VIEWPORT = mode === 'screenshot' ? { width: 800, height: 500 } : { width: 960, height: 600 };
const browser = await chromium.launch({
  executablePath: executable,
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync'],
});
const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

try {
  const context = await browser.newContext({ viewport: VIEWPORT });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  const requests = [];
  page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) requests.push(r.url()); });
  await page.goto(pathToFileURL(resolve(replay)).href);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 30000 });
  const info = await page.evaluate(() => ({
    frames: window.saffronReplay.frames,
    times: window.saffronReplay.times,
    landing: window.saffronReplay.landing,
  }));
  const frameAt = (t) => {
    let best = 0;
    info.times.forEach((x, i) => { if (Math.abs(x - t) < Math.abs(info.times[best] - t)) best = i; });
    return best;
  };
  const moments = {
    t0: 0,
    impact: info.landing === null || info.landing === undefined ? Math.floor(info.frames / 2) : frameAt(info.landing),
    end: info.frames - 1,
  };
  // Just after the landing: the impact's ground forces are drawn.
  moments['after-impact'] = Math.min(info.frames - 1, info.landing === null || info.landing === undefined
    ? moments.impact : frameAt(info.landing + 0.05));

  // Seeks with the slider as a user would; the display must show that frame's time.
  async function seek(frame) {
    await page.locator('#time-slider').fill(String(frame));
    const expected = `t = ${info.times[frame].toFixed(3)} s`;
    try {
      await page.waitForFunction((e) => document.getElementById('time-display').textContent === e, expected, { timeout: 5000 });
    } catch (_) { /* reported below */ }
    const shown = await page.textContent('#time-display');
    return { expected, shown };
  }

  // Robot-coloured pixels (saffron: red high, blue low) in the screenshot, counted in a blank
  // page, in the middle of the view, and their centroid.
  async function robotPixels(png) {
    const analyser = await context.newPage();
    const result = await analyser.evaluate(async (dataUrl) => {
      const image = new Image();
      image.src = dataUrl;
      await image.decode();
      const canvas = document.createElement('canvas');
      canvas.width = image.width;
      canvas.height = image.height;
      const g = canvas.getContext('2d');
      g.drawImage(image, 0, 0);
      const { data, width, height } = g.getImageData(0, 0, image.width, image.height);
      const region = { x0: 0.2 * width, x1: 0.8 * width, y0: 0.08 * height, y1: 0.85 * height };
      let inside = 0, outside = 0, sx = 0, sy = 0;
      for (let y = 0; y < height; y++) {
        for (let x = 0; x < width; x++) {
          const k = 4 * (y * width + x);
          const r = data[k], gr = data[k + 1], b = data[k + 2];
          const saffron = r > 80 && r - b > 60 && gr > 0.4 * r && gr < 0.85 * r && b < 0.4 * r;
          if (!saffron) continue;
          if (x >= region.x0 && x < region.x1 && y >= region.y0 && y < region.y1) {
            inside++; sx += x; sy += y;
          } else {
            outside++;
          }
        }
      }
      return { inside, outside, cx: inside ? sx / inside / width : 0, cy: inside ? sy / inside / height : 0 };
    }, `data:image/png;base64,${png.toString('base64')}`);
    await analyser.close();
    return result;
  }

  if (mode === 'screenshot') {
    const frame = moments[moment];
    if (frame === undefined) throw new Error(`moment ${moment}: not t0, impact, after-impact or end`);
    await seek(frame);
    await page.screenshot({ path: out });
    console.log(`${out}: ${basename(replay)} at t = ${info.times[frame].toFixed(3)} s`);
  } else {
    mkdirSync(out, { recursive: true });
    const name = basename(replay, '.html');
    check(info.frames > 100, `${info.frames} frames`);
    for (const label of ['t0', 'impact', 'end']) {
      const frame = moments[label];
      const { expected, shown } = await seek(frame);
      check(shown === expected, `${label}: slider at frame ${frame}, display "${shown}" (expected "${expected}")`);
      const png = await page.screenshot({ path: join(out, `${name}-${label}.png`) });
      const p = await robotPixels(png);
      const centred = Math.abs(p.cx - 0.5) < 0.15 && Math.abs(p.cy - 0.5) < 0.3;
      check(p.inside > 1500 && p.inside > 5 * p.outside && centred,
        `${label}: ${p.inside} robot-coloured pixels in the middle of the view (${p.outside} outside), centroid at (${p.cx.toFixed(2)}, ${p.cy.toFixed(2)}) of the view`);
    }
    // Frame stepping and playback.
    await seek(0);
    await page.click('#step-forward');
    const next = `t = ${info.times[1].toFixed(3)} s`;
    await page.waitForFunction((e) => document.getElementById('time-display').textContent === e, next, { timeout: 5000 }).catch(() => {});
    const stepped = await page.textContent('#time-display');
    check(stepped === next, `step forward: display "${stepped}" (expected "${next}")`);
    await page.selectOption('#speed', '0.5');
    const start = await page.evaluate(() => window.saffronReplay.time());
    const before = Date.now();
    await page.click('#play');
    await page.waitForTimeout(600);
    await page.click('#play');
    const wall = (Date.now() - before) / 1000;
    const played = await page.evaluate(() => window.saffronReplay.time()) - start;
    check(played > 0.1 && played < 0.5 * wall + 0.1,
      `play at 0.5×: ${played.toFixed(3)} s of the run in ${wall.toFixed(3)} s`);
    check(requests.length === 0, `no network requests (${requests.length})`);
    check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
  }
} finally {
  await browser.close();
}
if (failures.length) {
  console.error(`${failures.length} check(s) failed`);
  process.exit(1);
}

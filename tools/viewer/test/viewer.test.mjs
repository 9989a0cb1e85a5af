#!/usr/bin/env node
// Browser test of the viewer: builds the template, fills it with a data JSON (default: the committed
// sample), opens the page in headless Chromium (playwright-core, system browser) and checks behaviour
// through window.duetViewer and the DOM. Also saves a screenshot.
//
// Usage: node test/viewer.test.mjs [data.json] [out.html] [--screenshot out.png] [--template tpl.html]
//        node test/viewer.test.mjs --page page.html [--trajectory trajectory.json] [--screenshot out.png]
//   data.json     viewer data (default: test/sample_data.json)
//   out.html      where the filled page is written (default: <tmp>/duet_viewer_test/viewer_test.html)
//   --screenshot  PNG path (default: $DUET_VIEWER_SCREENSHOT, else viewer_screenshot.png next to the page)
//   --template    use an already built template instead of building one
//   --page        test an already filled page (e.g. written by the duet program) instead of filling one;
//                 the expected counts are then read from the page's own data. The template's own
//                 robustness test (bare template, malformed data) is left to the sample-data run then,
//                 unless --template is given
//   --trajectory  the trajectory JSON the duet program wrote with the page: the expected plot series and
//                 time span come from it instead (one series per joint name, two residual series), and
//                 the page must show that trajectory (joint names, status, time span)
// Environment: DUET_CHROMIUM = browser executable (default /usr/bin/chromium).
import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { parseArgs } from 'node:util';
import { chromium } from 'playwright-core';
import { buildTemplateText, fillTemplate } from '../build.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const { values: opts, positionals } = parseArgs({
  allowPositionals: true,
  options: {
    screenshot: { type: 'string' },
    template: { type: 'string' },
    page: { type: 'string' },
    trajectory: { type: 'string' },
  },
});
const dataPath = path.resolve(positionals[0] || path.join(here, 'sample_data.json'));
const htmlPath = path.resolve(opts.page || positionals[1] || path.join(os.tmpdir(), 'duet_viewer_test', 'viewer_test.html'));
const shotPath = path.resolve(opts.screenshot || process.env.DUET_VIEWER_SCREENSHOT || path.join(path.dirname(htmlPath), 'viewer_screenshot.png'));
const chromiumPath = process.env.DUET_CHROMIUM || '/usr/bin/chromium';
const kLaunchArgs = [
  '--headless',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--enable-unsafe-swiftshader', // software WebGL without a GPU (newer Chromium asks for this explicitly)
];

let browser;
let page;
let data;
let trajectory = null; // --trajectory: the exported trajectory JSON (duet-trajectory-1)
let templateText;
const consoleErrors = [];
const foreignRequests = [];

before(async () => {
  assert.ok(existsSync(chromiumPath), `no browser at ${chromiumPath} (set DUET_CHROMIUM)`);
  if (opts.trajectory) trajectory = JSON.parse(await readFile(opts.trajectory, 'utf8'));
  if (opts.template) templateText = await readFile(opts.template, 'utf8');
  else if (!opts.page) templateText = await buildTemplateText();
  if (!opts.page) {
    const jsonText = await readFile(dataPath, 'utf8');
    data = JSON.parse(jsonText);
    await mkdir(path.dirname(htmlPath), { recursive: true });
    await writeFile(htmlPath, fillTemplate(templateText, jsonText));
  }

  browser = await chromium.launch({ executablePath: chromiumPath, args: kLaunchArgs, timeout: 20000 });
  page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  page.on('console', (m) => {
    if (m.type() === 'error') consoleErrors.push(m.text());
  });
  page.on('pageerror', (e) => consoleErrors.push(`uncaught: ${e.message}`));
  page.on('request', (r) => {
    if (!/^(file|data|blob):/.test(r.url())) foreignRequests.push(r.url());
  });
  await page.goto(pathToFileURL(htmlPath).href, { waitUntil: 'load' });
  await page.waitForFunction(() => window.duetViewer && window.duetViewer.ready, null, { timeout: 30000 });
  if (opts.page) data = await page.evaluate(() => window.DUET_VIEWER_DATA);
  assert.ok(data && Array.isArray(data.bodies), 'the page has viewer data');
});

after(async () => {
  if (browser) await browser.close();
});

const nextFrames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

test('the page loads without console errors or network requests and has WebGL', async () => {
  await nextFrames();
  assert.deepEqual(consoleErrors, []);
  assert.deepEqual(foreignRequests, []);
  assert.equal(await page.evaluate(() => window.duetViewer.webgl), true);
  assert.deepEqual(await page.evaluate(() => window.duetViewer.warnings()), []);
});

test('playing advances the time and pausing stops it', async () => {
  const [t0, t1] = await page.evaluate(() => window.duetViewer.duration());
  assert.ok(t1 > t0, 'the data has a time span');
  await page.evaluate(() => {
    window.duetViewer.pause();
    window.duetViewer.setTime(window.duetViewer.duration()[0]);
    window.duetViewer.play();
  });
  await page.waitForFunction((t) => window.duetViewer.time() > t + 0.05, t0, { timeout: 5000 });
  await page.evaluate(() => window.duetViewer.pause());
  const paused = await page.evaluate(() => window.duetViewer.time());
  await page.waitForTimeout(200);
  assert.equal(await page.evaluate(() => window.duetViewer.time()), paused);
  assert.equal(await page.evaluate(() => window.duetViewer.playing()), false);
});

test('moving the scrubber moves the arms and the time', async () => {
  const moving = data.bodies.filter((b) => ['leader', 'follower', 'gripper_leader', 'gripper_follower'].includes(b.group)).map((b) => b.name);
  assert.ok(moving.length > 0, 'the data has arm bodies');
  const scrub = (fraction) =>
    page.evaluate(
      ({ fraction, names }) => {
        const s = document.getElementById('scrubber');
        const lo = Number(s.min);
        const hi = Number(s.max);
        s.value = String(lo + fraction * (hi - lo));
        s.dispatchEvent(new Event('input', { bubbles: true }));
        return { value: Number(s.value), time: window.duetViewer.time(), positions: names.map((n) => window.duetViewer.bodyPosition(n)) };
      },
      { fraction, names: moving },
    );
  const a = await scrub(0);
  const b = await scrub(0.5);
  assert.ok(Math.abs(a.time - a.value) < 1e-9 && Math.abs(b.time - b.value) < 1e-9, 'time follows the scrubber');
  assert.ok(b.time > a.time);
  let maxMove = 0;
  a.positions.forEach((p, i) => {
    assert.ok(Array.isArray(p) && p.length === 3, `bodyPosition(${moving[i]})`);
    maxMove = Math.max(maxMove, Math.hypot(...p.map((v, k) => v - b.positions[i][k])));
  });
  assert.ok(maxMove > 1e-3, `an arm body moved (max displacement ${maxMove} m)`);
});

test('clicking a plot seeks to that time and moves the scrubber', async () => {
  const names = await page.evaluate(() => window.duetViewer.plotNames());
  if (!names.length) return;
  const canvas = page.locator(`#plot-${names[0]} canvas`);
  const box = await canvas.boundingBox();
  const before = await page.evaluate(() => window.duetViewer.time());
  await canvas.click({ position: { x: box.width * 0.8, y: box.height / 2 } });
  const after = await page.evaluate(() => ({ t: window.duetViewer.time(), s: Number(document.getElementById('scrubber').value) }));
  assert.notEqual(after.t, before);
  assert.ok(Math.abs(after.t - after.s) < 1e-9);
});

// Expected plot series: from the trajectory JSON when given (what the program exported), else from the
// page's own data.
function expectedSeries() {
  if (trajectory) {
    const nj = trajectory.joint_names.length;
    const has = (key) => Array.isArray(trajectory[key]) && trajectory[key].length > 0;
    const nres = ['max_residual_position_m', 'max_residual_rotation_rad'].filter((k) => k in trajectory).length;
    return { positions: has('positions') ? nj : 0, velocities: has('velocities') ? nj : 0, accelerations: has('accelerations') ? nj : 0, residual: nres };
  }
  const p = data.plots || {};
  const nj = Array.isArray(p.joint_names) ? p.joint_names.length : 0;
  const nres = (p.residual_position ? 1 : 0) + (p.residual_rotation ? 1 : 0);
  return { positions: p.positions ? nj : 0, velocities: p.velocities ? nj : 0, accelerations: p.accelerations ? nj : 0, residual: nres };
}

test('the plots have one series per joint and two residual series', async () => {
  const expected = expectedSeries();
  const count = (n) => page.evaluate((name) => window.duetViewer.seriesCount(name), n);
  for (const [key, n] of Object.entries(expected)) assert.equal(await count(key), n, key);
  if (trajectory) assert.ok(expected.positions > 0 && expected.residual === 2, 'the trajectory JSON has joints and residuals');
});

test('the page shows the trajectory it was exported with', { skip: !opts.trajectory && 'no --trajectory given' }, async () => {
  const p = data.plots || {};
  assert.deepEqual(p.joint_names, trajectory.joint_names, 'joint names and their order');
  assert.equal(data.summary.status, trajectory.status, 'status');
  assert.equal(data.summary.setup, trajectory.setup, 'setup');
  assert.equal(data.summary.constraint, trajectory.constraint, 'constraint');
  const [t0, t1] = await page.evaluate(() => window.duetViewer.duration());
  const times = trajectory.time;
  const tol = 1e-6 * (1 + Math.abs(times[times.length - 1]));
  assert.ok(Math.abs(t0 - times[0]) <= tol && Math.abs(t1 - times[times.length - 1]) <= tol,
    `time span [${t0}, ${t1}] vs the trajectory's [${times[0]}, ${times[times.length - 1]}]`);
  assert.ok(Math.abs(t1 - trajectory.duration_s) <= tol, 'duration');
  // Every joint of the trajectory moves some bodies: the leader and follower arms both have moving bodies.
  const groups = new Set(data.bodies.map((b) => b.group));
  for (const g of ['leader', 'follower', 'object']) assert.ok(groups.has(g), `bodies of group ${g}`);
});

// --- Data-side helpers: what the page should show, computed from the data itself. ---

const kMovingGroups = ['leader', 'follower', 'gripper_leader', 'gripper_follower', 'object'];

/** World position of body b at time t, interpolated from the data's frames (null if not in the frames). */
function dataPosition(b, t) {
  const F = data.frames;
  const n = F.time.length;
  let i = 0;
  while (i + 1 < n && F.time[i + 1] <= t) ++i;
  const j = Math.min(i + 1, n - 1);
  const p = F.poses[i][b];
  const q = F.poses[j][b];
  if (!p || !q) return null;
  const a = F.time[j] > F.time[i] ? Math.min(Math.max((t - F.time[i]) / (F.time[j] - F.time[i]), 0), 1) : 0;
  return [0, 1, 2].map((k) => p[k] + a * (q[k] - p[k]));
}

/** Everything the motion sweeps, as points: moving bodies' frame origins at every frame, the ee paths. */
function sweptPoints() {
  const pts = [];
  data.bodies.forEach((body, b) => {
    if (!kMovingGroups.includes(body.group)) return;
    for (const row of data.frames.poses) if (row[b]) pts.push(row[b].slice(0, 3));
  });
  for (const path of Object.values(data.ee_paths || {})) pts.push(...path);
  return pts;
}

/** Normalised device coordinates of the points through a column-major view-projection matrix. */
function project(m, pts) {
  return pts.map(([x, y, z]) => {
    const w = m[3] * x + m[7] * y + m[11] * z + m[15];
    return { x: (m[0] * x + m[4] * y + m[8] * z + m[12]) / w, y: (m[1] * x + m[5] * y + m[9] * z + m[13]) / w, w };
  });
}

/** How the swept points sit in the view: all in front and inside, and the fraction of width / height. */
async function framing(p = page) {
  const cam = await p.evaluate(() => window.duetViewer.camera());
  const ndc = project(cam.viewProjection, sweptPoints());
  const xs = ndc.map((v) => v.x);
  const ys = ndc.map((v) => v.y);
  return {
    cam,
    inFront: ndc.every((v) => v.w > 0),
    reach: Math.max(...xs.map(Math.abs), ...ys.map(Math.abs)),
    width: (Math.max(...xs) - Math.min(...xs)) / 2,
    height: (Math.max(...ys) - Math.min(...ys)) / 2,
  };
}

// The viewer frames the swept shapes' bounds to 80 % of the tighter dimension; the body origins and
// paths tested here lie inside those bounds, so they reach at least this fraction (the old default
// camera gave 0.1 to 0.3).
const kMinFill = 0.55;

function assertFramed(f, what) {
  const fill = Math.max(f.width, f.height);
  assert.ok(f.inFront, `${what}: everything swept is in front of the camera`);
  assert.ok(f.reach <= 1, `${what}: everything swept is inside the view (largest |ndc| ${f.reach.toFixed(3)})`);
  assert.ok(fill >= kMinFill, `${what}: the motion fills ${(100 * f.width).toFixed(0)} % of the view's width, ${(100 * f.height).toFixed(0)} % of its height (need ${100 * kMinFill} % of one)`);
}

test('the 3-D view frames the whole motion, re-frames on resize until the user moves the camera, and F frames again', async () => {
  const view = page.locator('#view3d');
  const size = page.viewportSize();
  const settle = async () => {
    await page.waitForTimeout(100); // the ResizeObserver runs after layout
    await nextFrames();
  };
  const start = await framing();
  assert.equal(start.cam.userMoved, false);
  assertFramed(start, 'at start');
  console.log(`# framing: ${(100 * start.width).toFixed(0)} % of the width, ${(100 * start.height).toFixed(0)} % of the height`);

  // A view about a fifth as wide: the start camera would leave the motion's sides outside it.
  await page.setViewportSize({ width: 560, height: size.height });
  await settle();
  const narrow = await framing();
  assert.ok(narrow.cam.width < start.cam.width / 3, `the view got narrower (${start.cam.width} -> ${narrow.cam.width} px)`);
  assert.ok(Math.hypot(...narrow.cam.position.map((v, k) => v - start.cam.position[k])) > 1e-3, 'the resize moved the camera');
  assertFramed(narrow, 'after a resize');
  await page.setViewportSize(size);
  await settle();

  // Orbit with the mouse: the camera is the user's now, and a resize keeps it.
  const box = await view.boundingBox();
  await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.6);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width * 0.3, box.y + box.height * 0.4, { steps: 5 });
  await page.mouse.up();
  const moved = await page.evaluate(() => window.duetViewer.camera());
  assert.equal(moved.userMoved, true, 'dragging in the view counts as moving the camera');
  assert.ok(Math.hypot(...moved.position.map((v, k) => v - start.cam.position[k])) > 1e-3, 'the drag moved the camera');
  await page.setViewportSize({ width: 560, height: size.height });
  await settle();
  const kept = await page.evaluate(() => window.duetViewer.camera());
  assert.deepEqual(kept.position, moved.position, 'a resize after the user moved the camera keeps it');
  await page.setViewportSize(size);
  await settle();

  await page.keyboard.press('f');
  const again = await framing();
  assert.equal(again.cam.userMoved, false);
  assertFramed(again, 'after F');
  assert.ok(Math.hypot(...again.cam.position.map((v, k) => v - start.cam.position[k])) < 1e-6, 'F gives the start framing back');
  // The button does the same.
  await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.6);
  await page.mouse.wheel(0, -400);
  await page.waitForFunction(() => window.duetViewer.camera().userMoved, null, { timeout: 2000 });
  await page.locator('#frame').click();
  assertFramed(await framing(), 'after the frame button');
});

// CIE L*a*b* colour difference (1976) of '#rrggbb' colours, optionally after a colour-vision-deficiency
// simulation (Machado et al. 2009, severity 1).
const kDeficiency = {
  deuteranopia: [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.01182, 0.04294, 0.968881]],
  protanopia: [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]],
};
const toLinear = (c) => (c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4);
function lab(hexColor, deficiency) {
  assert.match(hexColor, /^#[0-9a-f]{6}$/i);
  let rgb = [1, 3, 5].map((i) => toLinear(parseInt(hexColor.slice(i, i + 2), 16) / 255));
  if (deficiency) rgb = kDeficiency[deficiency].map((row) => Math.min(Math.max(row[0] * rgb[0] + row[1] * rgb[1] + row[2] * rgb[2], 0), 1));
  const [r, g, b] = rgb;
  const f = (t) => (t > 216 / 24389 ? Math.cbrt(t) : ((24389 / 27) * t + 16) / 116);
  const X = f((0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047);
  const Y = f(0.2126 * r + 0.7152 * g + 0.0722 * b);
  const Z = f((0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883);
  return [116 * Y - 16, 500 * (X - Y), 200 * (Y - Z)];
}
const deltaE = (a, b, deficiency) => Math.hypot(...lab(a, deficiency).map((v, k) => v - lab(b, deficiency)[k]));

test('the joint legend and plots tell arms apart by line style and joints by colour', async () => {
  const names = (data.plots || {}).joint_names || [];
  if (!names.length) return;
  const styles = await page.evaluate(() => window.duetViewer.seriesStyles('positions'));
  assert.deepEqual(styles.map((s) => s.name), names);
  const armOf = (n) => n.split('/')[0];
  const arms = [...new Set(names.map(armOf))];
  const byArm = Object.fromEntries(arms.map((a) => [a, styles.filter((s) => armOf(s.name) === a)]));
  for (const a of arms) {
    assert.equal(new Set(byArm[a].map((s) => JSON.stringify(s.dash))).size, 1, `one line style for all of ${a}'s joints`);
  }
  if (arms.includes('left') && arms.includes('right')) {
    assert.deepEqual(byArm.left[0].dash, [], 'left arm solid');
    assert.ok(byArm.right[0].dash.length >= 2, 'right arm dashed');
    const n = Math.min(byArm.left.length, byArm.right.length);
    for (let k = 0; k < n; ++k) assert.equal(byArm.left[k].color, byArm.right[k].color, `joint ${k + 1}: the same colour on both arms`);
  }
  for (const s of styles) assert.notDeepEqual(s.limitDash, s.dash, `${s.name}: its limits are drawn unlike its series`);
  for (const a of arms) {
    const colors = byArm[a].map((s) => s.color);
    for (let i = 0; i < colors.length; ++i) {
      for (let j = i + 1; j < colors.length; ++j) {
        const what = `${a}: joints ${i + 1} (${colors[i]}) and ${j + 1} (${colors[j]})`;
        assert.ok(deltaE(colors[i], colors[j]) >= 20, `${what} differ (ΔE ${deltaE(colors[i], colors[j]).toFixed(1)})`);
        for (const d of Object.keys(kDeficiency)) {
          assert.ok(deltaE(colors[i], colors[j], d) >= 15, `${what} differ under ${d} (ΔE ${deltaE(colors[i], colors[j], d).toFixed(1)})`);
        }
      }
    }
  }
  // The legend shows each joint with the colour and dash its series is drawn with, and says what they mean.
  const legend = await page.evaluate(() => ({
    items: [...document.querySelectorAll('#joint-legend .item')].map((el) => {
      const line = el.querySelector('line');
      return { joint: el.dataset.joint, stroke: line.getAttribute('stroke'), dash: line.getAttribute('stroke-dasharray') };
    }),
    text: document.getElementById('joint-legend').textContent,
  }));
  assert.deepEqual(legend.items.map((i) => i.joint).sort(), [...names].sort());
  for (const it of legend.items) {
    const s = styles.find((x) => x.name === it.joint);
    assert.equal(it.stroke, s.color, `${it.joint}: legend colour`);
    assert.equal(it.dash, s.dash.length ? s.dash.join(' ') : null, `${it.joint}: legend dash`);
  }
  if (arms.includes('left') && arms.includes('right')) {
    assert.match(legend.text, /same on both arms/);
    assert.match(legend.text, /solid left/);
    assert.match(legend.text, /dashed right/);
  }
  assert.match(legend.text, /dotted: limits/);
});

/** Opens the page at `suffix` (e.g. "#t=0.5") in a new tab; returns it with its console output. */
async function openAt(suffix) {
  const p = await browser.newPage({ viewport: { width: 1000, height: 800 } });
  const log = { errors: [], warnings: [] };
  p.on('console', (m) => (m.type() === 'error' ? log.errors : m.type() === 'warning' ? log.warnings : []).push(m.text()));
  p.on('pageerror', (e) => log.errors.push(`uncaught: ${e.message}`));
  await p.goto(pathToFileURL(htmlPath).href + suffix, { waitUntil: 'load' });
  await p.waitForFunction(() => window.duetViewer && window.duetViewer.ready, null, { timeout: 30000 });
  await p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  return { p, log };
}

const shown = (p) =>
  p.evaluate(() => ({
    time: window.duetViewer.time(),
    scrubber: Number(document.getElementById('scrubber').value),
    readout: document.getElementById('time-readout').textContent,
    playing: window.duetViewer.playing(),
  }));

test('#t= and ?t= open the page at that time (clamped; a bad value is ignored with a warning)', async () => {
  const [t0, t1] = await page.evaluate(() => window.duetViewer.duration());
  const t = Number((t0 + 0.37 * (t1 - t0)).toFixed(4));
  // The body that moves most between t0 and t: its position tells whether the page went to t.
  let body = -1;
  let moved = 0;
  data.bodies.forEach((b, i) => {
    const a = dataPosition(i, t0);
    const c = dataPosition(i, t);
    if (!kMovingGroups.includes(b.group) || !a || !c) return;
    const d = Math.hypot(...a.map((v, k) => v - c[k]));
    if (d > moved) [body, moved] = [i, d];
  });
  assert.ok(moved > 1e-3, 'some body moves between the start and t');
  const name = data.bodies[body].name;
  const expected = dataPosition(body, t);

  const { p, log } = await openAt(`#t=${t}`);
  const at = await shown(p);
  assert.ok(Math.abs(at.time - t) < 1e-9, `time ${at.time} is #t=${t}`);
  assert.ok(Math.abs(at.scrubber - t) < 1e-9, `scrubber ${at.scrubber}`);
  assert.ok(at.readout.startsWith(t.toFixed(3)), `readout "${at.readout}"`);
  assert.equal(at.playing, false);
  const pos = await p.evaluate((n) => window.duetViewer.bodyPosition(n), name);
  assert.ok(Math.hypot(...pos.map((v, k) => v - expected[k])) < 1e-6, `${name} at ${pos}, expected ${expected} (the data at t)`);
  // Changing the fragment seeks too; a bad value there leaves the time alone, with a warning.
  const later = t0 + 0.8 * (t1 - t0);
  await p.evaluate((tt) => (location.hash = `t=${tt}`), later);
  await p.waitForFunction((tt) => Math.abs(window.duetViewer.time() - tt) < 1e-9, later, { timeout: 2000 });
  assert.deepEqual([log.errors, log.warnings], [[], []], '#t: no errors or warnings');
  for (const bad of ['', 'NaN', '1e999', '0.5s']) {
    const n = log.warnings.length;
    await p.evaluate((v) => (location.hash = `t=${v}`), bad);
    for (let waited = 0; log.warnings.length === n && waited < 2000; waited += 20) await p.waitForTimeout(20);
    assert.ok(Math.abs((await p.evaluate(() => window.duetViewer.time())) - later) < 1e-9, `#t=${bad}: the time stays`);
    assert.ok(log.warnings.length === n + 1 && log.warnings[n].includes('ignored'), `#t=${bad}: a warning (${log.warnings.slice(n)})`);
  }
  await p.close();
  assert.deepEqual(log.errors, [], '#t: no errors');

  const late = await openAt(`?t=${t1 + 100}`);
  const clamped = await shown(late.p);
  await late.p.close();
  assert.equal(clamped.time, t1, '?t past the end is clamped to the end');
  assert.equal(clamped.scrubber, t1);
  assert.ok(late.log.warnings.some((w) => w.includes('outside')), `a warning says it was clamped (${late.log.warnings})`);
  assert.deepEqual(late.log.errors, []);

  const bad = await openAt('#t=abc');
  const s = await shown(bad.p);
  await bad.p.close();
  assert.equal(s.time, t0, '#t=abc: the page starts at the start');
  assert.equal(s.scrubber, t0);
  assert.ok(bad.log.warnings.some((w) => w.includes('#t="abc"') && w.includes('ignored')), `#t=abc: a warning (${bad.log.warnings})`);
  assert.deepEqual(bad.log.errors, [], '#t=abc: no errors');
});

test('the screenshot is not blank', async () => {
  await page.evaluate(() => {
    const d = window.duetViewer.duration();
    window.duetViewer.setTime(d[0] + 0.4 * (d[1] - d[0]));
  });
  await nextFrames();
  await mkdir(path.dirname(shotPath), { recursive: true });
  const full = await page.screenshot({ path: shotPath, fullPage: true });
  const view = await page.locator('#view3d').screenshot();
  const probe = await browser.newPage();
  const distinct = (png) =>
    probe.evaluate(async (b64) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width;
      c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const px = g.getImageData(0, 0, c.width, c.height).data;
      const set = new Set();
      for (let i = 0; i < px.length; i += 4) set.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]);
      return set.size;
    }, png.toString('base64'));
  const nFull = await distinct(full);
  const nView = await distinct(view);
  await probe.close();
  console.log(`# screenshot ${shotPath}: ${nFull} distinct colours (3-D view alone: ${nView})`);
  assert.ok(nView > 200, `3-D view has ${nView} distinct colours`);
  assert.ok(nFull > 500, `page has ${nFull} distinct colours`);
  assert.deepEqual(consoleErrors, [], 'no console errors during the whole run');
});

test('the bare template and partial or malformed data load without errors', { skip: Boolean(opts.page && !opts.template) && 'a --page run without --template' }, async () => {
  const body = { name: 'b</script>', group: 'leader', shapes: [{ type: 'box', size: [0.1, 0.1, 0.1] }] };
  const cases = {
    bare: null,
    bodies_only: { bodies: [body] },
    malformed: {
      summary: { status: 'failed' },
      bodies: [body, 7, { name: 'm', group: 'nonsense', shapes: [{ type: 'mesh', vertices: [0, 0, 0], faces: [0, 1, 2] }, { type: 'torus' }] }],
      frames: { time: [0, 1, 2], poses: [[[0, 0, 0, 1, 0, 0, 0]], [null, 'x'], []] },
      ee_paths: { left: [[0, 0, 0], [1, 1, 1]], right: 'nope' },
      plots: { time: [0, 1, 2], joint_names: ['a', 'b'], positions: [[0, 1], [1, 2], [2, null]], velocities: [[1]], residual_position: [0, 1e-12, 1e-13] },
    },
  };
  const dir = path.join(os.tmpdir(), 'duet_viewer_test');
  await mkdir(dir, { recursive: true });
  for (const [name, value] of Object.entries(cases)) {
    const file = path.join(dir, `viewer_case_${name}.html`);
    await writeFile(file, value === null ? templateText : fillTemplate(templateText, JSON.stringify(value)));
    const p = await browser.newPage({ viewport: { width: 900, height: 700 } });
    const errors = [];
    p.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
    p.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
    await p.goto(pathToFileURL(file).href, { waitUntil: 'load' });
    await p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    if (value === null) {
      assert.equal(await p.locator('#load').isVisible(), true, 'bare template offers to open a file');
    } else {
      const hook = await p.evaluate(() => ({
        ready: window.duetViewer.ready,
        pos: window.duetViewer.bodyPosition('b</script>'),
        positions: window.duetViewer.seriesCount('positions'),
        velocities: window.duetViewer.seriesCount('velocities'),
        residual: window.duetViewer.seriesCount('residual'),
        warnings: window.duetViewer.warnings().length,
      }));
      assert.equal(hook.ready, true, name);
      assert.deepEqual(hook.pos, [0, 0, 0], `${name}: body with a hostile name is found`);
      if (name === 'malformed') {
        assert.deepEqual([hook.positions, hook.velocities, hook.residual], [2, 0, 1]);
        assert.ok(hook.warnings >= 5, `malformed parts are reported (${hook.warnings} warnings)`);
      }
    }
    await p.close();
    assert.deepEqual(errors, [], `${name}: no console errors`);
  }
});

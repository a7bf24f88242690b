// Opens the report of `kinefit demo`  in
// headless Chromium and checks what a person would: it renders without console errors
// or network requests, has the expected plots and series, the 3D canvas shows the model,
// the slider moves the 3D pose and every plot's playhead, dropouts are shaded. Also an
// orientation-only penalty-solver run, and a run with a marker dropout whose report
// `kinefit report` rewrites with a calibration.json. Saves screenshots.
//
// Usage: node report_browser_test.mjs --kinefit BIN --modules NODE_MODULES --work DIR --shots DIR
// Exit: 0 passed, 1 failed, 77 skipped (no Chromium; scripts/install-deps installs it).
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const arg = (name) => {
  const i = args.indexOf(name);
  if (i < 0 || i + 1 >= args.length) {
    console.error(`usage: node report_browser_test.mjs --kinefit BIN --modules DIR --work DIR --shots DIR (missing ${name})`);
    process.exit(2);
  }
  return resolve(args[i + 1]);
};
const kinefit = arg('--kinefit');
const modules = arg('--modules');
const work = arg('--work');
const shots = arg('--shots');
const chromiumPath = process.env.KINEFIT_CHROMIUM || '/usr/bin/chromium';

if (!existsSync(chromiumPath)) {
  console.log(`SKIP: no Chromium at ${chromiumPath} (scripts/install-deps installs Debian's chromium)`);
  process.exit(77);
}
const { chromium } = createRequire(join(modules, 'noop.js'))('playwright-core');

let passed = 0;
const failures = [];
const tStart = Date.now();
function check(ok, what, detail = '') {
  if (ok) passed++;
  else failures.push(`${what}${detail ? `: ${detail}` : ''}`);
  console.log(`${String(Date.now() - tStart).padStart(6)} ${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? ` (${detail})` : ''}`);
}

// kinefit runs in the work directory with relative paths, as a person would type them
// (and so the report's paths read "demo/ik", not the build directory's).
function run(cmd, argv) {
  execFileSync(cmd, argv, { cwd: work, stdio: ['ignore', 'ignore', 'inherit'] });
}

// The JSON the C++ side inlined: the expectations come from it, not from the page.
function embeddedData(html) {
  const m = html.match(/<script id="kinefit-data" type="application\/json">([\s\S]*?)<\/script>/);
  return JSON.parse(m[1]);
}

rmSync(work, { recursive: true, force: true });
mkdirSync(work, { recursive: true });
mkdirSync(shots, { recursive: true });
run(kinefit, ['demo', '-o', 'demo']);
// Orientation-only sensors (one combined sensor on the pelvis) with the thesis's penalty
// solver: no measured positions for most sensors.
run(kinefit, ['synth', '--sensors', 'v2-orientation', '--motion', 'sit-down', '--rate', '50', '--noise-deg', '0.5',
  '-o', 'orient-data']);
run(kinefit, ['ik', '--sensors', 'v2-orientation', '--solver', 'penalty', '--data', 'orient-data', '-o', 'orient-ik']);
// A marker dropout: shaded intervals and empty error cells.
run(kinefit, ['synth', '--sensors', 'v1-markers', '--motion', 'sit-down', '--rate', '50', '--noise-mm', '1',
  '--dropout', 'LThigh1:1.0-1.6', '-o', 'dropout-data']);
run(kinefit, ['ik', '--sensors', 'v1-markers', '--data', 'dropout-data', '-o', 'dropout-ik']);
// A walk: the gait-cycle section (cycles detected from the tracked feet).
run(kinefit, ['synth', '--sensors', 'v1-markers', '--motion', 'walk', '--rate', '50', '--noise-mm', '1', '-o', 'walk-data']);
run(kinefit, ['ik', '--sensors', 'v1-markers', '--data', 'walk-data', '-o', 'walk-ik']);
// `kinefit report DIR` again, now with a calibration.json beside the run (the fields the
// calibration module writes may change: the page renders whatever they are).
const calibration = {
  kinefit_calibration: 1,
  generic_model: 'lower-limb',
  joints: ['LHip', 'LKnee'].map((name) => ({ name, verdict: 'ok', centre_parent_m: [0.07, 0, 0], delta_max_m: 0.004, singular_values: [3, 2, 1, 0.5, 0.2, 0.01], range_of_motion_deg: [60, 30, 20] })),
  segments: [{ name: 'LThigh', length_m: 0.41 }],
};
writeFileSync(join(work, 'dropout-ik', 'calibration.json'), JSON.stringify(calibration));
run(kinefit, ['report', 'dropout-ik']);

const userData = mkdtempSync(join(tmpdir(), 'kinefit-report-chromium-'));
const context = await chromium.launchPersistentContext(userData, {
  executablePath: chromiumPath,
  headless: true,
  viewport: { width: 1440, height: 1000 },
  // No network here: without these Chromium keeps trying to reach its services.
  // SwiftShader gives WebGL without a GPU.
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});

async function openReport(file) {
  const url = pathToFileURL(file).href;
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => { if (r.url() !== url && !r.url().startsWith('data:')) requests.push(r.url()); });
  const t0 = Date.now();
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 20000 });
  const wallMs = Date.now() - t0;
  const timing = await page.evaluate(() => ({
    paintMs: (performance.getEntriesByName('first-contentful-paint')[0] || {}).startTime,
    readyMs: window.kinefitReport.readyMs,
  }));
  return { page, errors, requests, wallMs, ...timing };
}

// Pixels of the 3D canvas unlike its background, and a coarse hash of the picture.
function canvasStats(page) {
  return page.evaluate(() => {
    const c = document.querySelector('#view3d canvas');
    if (!c) return null;
    const off = document.createElement('canvas');
    off.width = c.width;
    off.height = c.height;
    const ctx = off.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const px = ctx.getImageData(0, 0, off.width, off.height).data;
    const bg = [0xf3, 0xf5, 0xf8];
    let differing = 0, hash = 0;
    const colours = new Set();
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 30) differing++;
      colours.add(((px[i] >> 4) << 8) | ((px[i + 1] >> 4) << 4) | (px[i + 2] >> 4));
      hash = (hash * 31 + px[i] + 7 * px[i + 1] + 13 * px[i + 2]) >>> 0;
    }
    return { fraction: differing / (px.length / 4), colours: colours.size, hash };
  });
}

function expectedPlots(data) {
  const refs = data.angles.reference ? data.angles.reference.filter(Boolean).length : 0;
  return { angles: data.angles.labels.length, sensors: data.sensor_errors.length, refs };
}

async function checkCommon(name, file, data) {
  const { page, errors, requests, wallMs, paintMs, readyMs } = await openReport(file);
  check(errors.length === 0, `${name}: no console errors`, errors.join(' | '));
  check(requests.length === 0, `${name}: no network requests`, requests.slice(0, 3).join(' '));
  console.log(`     ${name}: first paint ${Math.round(paintMs)} ms, everything drawn ${Math.round(readyMs)} ms after navigation ` +
    `(${wallMs} ms wall, ${(statSync(file).size / 1024).toFixed(0)} KiB)`);
  // The page shows its summary first and draws the 3D view and plots after. The
  // requirement is 2 s; CI shares its 2 cores with the other tests, so the bound on the
  // whole drawing is looser there.
  check(paintMs < 2000, `${name}: shows its content within 2 s`, `${Math.round(paintMs)} ms`);
  check(readyMs < 8000, `${name}: draws everything in time`, `${Math.round(readyMs)} ms`);

  const plots = await page.evaluate(() => window.kinefitReport.plots);
  const bySection = (s) => plots.filter((p) => p.section === s);
  const exp = expectedPlots(data);
  check(bySection('angles').length === exp.angles, `${name}: one joint-angle plot per coordinate`, `${bySection('angles').length} of ${exp.angles}`);
  check(bySection('sensors').length === exp.sensors, `${name}: one error plot per sensor`, `${bySection('sensors').length} of ${exp.sensors}`);
  check(bySection('diagnostics').length >= 3, `${name}: diagnostics plots`, `${bySection('diagnostics').length}`);
  const withRef = bySection('angles').filter((p) => p.series === 3).length;
  check(withRef === exp.refs, `${name}: kinefit, reference and difference series where a reference exists`, `${withRef} of ${exp.refs}`);
  const wantSensorSeries = data.sensor_errors.map((e) => (e.position_mm ? 1 : 0) + (e.orientation_deg ? 1 : 0));
  check(JSON.stringify(bySection('sensors').map((p) => p.series)) === JSON.stringify(wantSensorSeries), `${name}: sensor plots have their error series`);
  // What uPlot drew: its legend has one row per series plus the time.
  const drawn = await page.evaluate(() => [...document.querySelectorAll('.plot')].map((p) => p.querySelectorAll('.u-legend .u-series').length - 1));
  check(drawn.length === plots.length && drawn.every((n, k) => n === plots[k].series), `${name}: uPlot drew every plot with its series`, `${drawn.length} plots`);

  const canvas = await canvasStats(page);
  check(canvas && canvas.fraction > 0.005 && canvas.colours > 8, `${name}: the 3D canvas shows the model`,
    canvas ? `${(canvas.fraction * 100).toFixed(1)}% non-background pixels, ${canvas.colours} colours` : 'no canvas');
  return page;
}

try {
  // --- The demo's report ---------------------------------------------------------------
  const demoFile = join(work, 'demo', 'ik', 'report.html');
  check(existsSync(demoFile), 'kinefit demo wrote ik/report.html');
  const demoHtml = readFileSync(demoFile, 'utf8');
  check(statSync(demoFile).size < 4 * 1024 * 1024, 'the demo report is under 4 MB', `${(statSync(demoFile).size / 1024).toFixed(0)} KiB`);
  check(!/<script[^>]+src=|<link[^>]+href="(?!data:)/i.test(demoHtml), 'the report references no external script or style');
  const demo = embeddedData(demoHtml);
  check(demo.angles.reference && demo.reference_path.endsWith('truth.mot'), 'the demo report compares with truth.mot');
  const page = await checkCommon('demo', demoFile, demo);

  // The slider: a real click on it moves the 3D pose and the plots' playheads.
  const before = await page.evaluate(() => ({ probe: window.kinefitReport.view(), left: window.kinefitReport.playheadLeft(0) }));
  const beforeCanvas = await canvasStats(page);
  const box = await page.locator('#time-slider').boundingBox();
  await page.mouse.click(box.x + box.width * 0.7, box.y + box.height / 2);
  await page.waitForFunction((r) => window.kinefitReport.view().renders > r, before.probe.renders, { timeout: 5000 });
  const after = await page.evaluate(() => ({
    probe: window.kinefitReport.view(),
    left: window.kinefitReport.playheadLeft(0),
    times: window.kinefitReport.playheadTimes(),
    slider: Number(document.querySelector('#time-slider').value),
    label: document.querySelector('.player .time').textContent,
  }));
  const afterCanvas = await canvasStats(page);
  const moved = Math.hypot(...after.probe.position.map((v, k) => v - before.probe.position[k]));
  const wantFrame = Math.round(0.7 * (demo.time_s.length - 1));
  check(Math.abs(after.probe.frame - wantFrame) <= 3, 'the slider click selects the frame under the pointer', `frame ${after.probe.frame}, expected about ${wantFrame}`);
  check(after.slider === after.probe.frame && after.label.includes(`frame ${after.probe.frame + 1} `), 'slider, time readout and 3D view agree');
  check(moved > 0.01, 'the slider moves the 3D pose', `the last segment moved ${(moved * 1000).toFixed(0)} mm`);
  check(afterCanvas.hash !== beforeCanvas.hash, 'the 3D canvas was redrawn');
  check(after.left > before.left + 50, 'the plot cursor (playhead) follows the slider', `${before.left.toFixed(0)} px -> ${after.left.toFixed(0)} px`);
  const step = demo.time_s[1] - demo.time_s[0];
  const tNow = demo.time_s[after.probe.frame];
  const off = after.times.filter((t) => Math.abs(t - tNow) > step);
  check(off.length === 0, 'every plot\'s playhead is at the current time', `${after.times.length - off.length} of ${after.times.length} at t = ${tNow} s`);

  // Clicking a plot moves the current frame there.
  const firstPlot = page.locator('.plot .u-over').first();
  await firstPlot.scrollIntoViewIfNeeded();
  const over = await firstPlot.boundingBox();
  await page.mouse.click(over.x + over.width * 0.25, over.y + over.height / 2);
  const clicked = await page.evaluate(() => window.kinefitReport.view().frame);
  const wantClicked = Math.round(0.25 * (demo.time_s.length - 1));
  check(Math.abs(clicked - wantClicked) <= 3, 'a click on a plot moves the current frame', `frame ${clicked}, expected about ${wantClicked}`);

  // Play, then pause.
  await page.locator('#play').click();
  await page.waitForTimeout(400);
  await page.locator('#play').click();
  const played = await page.evaluate(() => window.kinefitReport.view().frame);
  check(played > clicked, 'play advances the frames', `${clicked} -> ${played}`);

  // The picture for docs/ and CI: the top of the page at the middle of the trial, with
  // the mouse away from the plots (their hover cursor would show).
  await page.mouse.move(2, 2);
  await page.evaluate((f) => { window.scrollTo(0, 0); window.kinefitReport.timeline.setFrame(f); }, Math.round(0.55 * (demo.time_s.length - 1)));
  await page.waitForTimeout(150);
  // Tall enough for the first rows of joint-angle plots under the summary and 3D view.
  await page.screenshot({ path: join(shots, 'report-screenshot.png'), fullPage: true, clip: { x: 0, y: 0, width: 1440, height: 1560 } });
  await page.screenshot({ path: join(shots, 'report-full.png'), fullPage: true });
  console.log(`     screenshots: ${join(shots, 'report-screenshot.png')}, report-full.png`);

  // Orbit: dragging on the 3D view turns the camera.
  await page.locator('#view3d canvas').scrollIntoViewIfNeeded();
  const viewBox = await page.locator('#view3d canvas').boundingBox();
  const orbitBefore = (await canvasStats(page)).hash;
  await page.mouse.move(viewBox.x + viewBox.width * 0.5, viewBox.y + viewBox.height * 0.5);
  await page.mouse.down();
  await page.mouse.move(viewBox.x + viewBox.width * 0.7, viewBox.y + viewBox.height * 0.5, { steps: 5 });
  await page.mouse.up();
  await page.waitForTimeout(100);
  check((await canvasStats(page)).hash !== orbitBefore, 'dragging orbits the camera');

  // --- Orientation sensors and the penalty solver ------------------------------------
  const orientFile = join(work, 'orient-ik', 'report.html');
  const orient = embeddedData(readFileSync(orientFile, 'utf8'));
  check(orient.summary.solver === 'penalty', 'the orientation run used the penalty solver');
  check(orient.sensor_errors.filter((e) => e.position_mm).length === 1, 'orientation-only set: only the combined sensor has position errors');
  const orientPage = await checkCommon('orientation/penalty', orientFile, orient);
  await orientPage.screenshot({ path: join(shots, 'report-orientation.png') });

  // --- A dropout ------------------------------------------------------------------------
  const dropFile = join(work, 'dropout-ik', 'report.html');
  const drop = embeddedData(readFileSync(dropFile, 'utf8'));
  const lthigh = drop.sensor_errors.find((e) => e.name === 'LThigh1');
  check(lthigh.missing_frames >= 29 && lthigh.missing_frames <= 32, 'the dropout leaves LThigh1 without samples for 0.6 s', `${lthigh.missing_frames} frames`);
  const dropPage = await checkCommon('dropout', dropFile, drop);
  const bands = await dropPage.evaluate(() => window.kinefitReport.plots.map((p) => ({ title: p.title, dropouts: p.dropouts })));
  const lthighPlot = bands.find((p) => p.title.startsWith('LThigh1 '));
  check(lthighPlot && lthighPlot.dropouts === 1, 'the LThigh1 error plot shades its dropout', JSON.stringify(lthighPlot));
  check(bands.filter((p) => p.title.startsWith('RThigh1 ')).every((p) => p.dropouts === 0), 'other sensors\' plots are not shaded');
  check(bands.filter((p) => p.dropouts === 1).length >= drop.angles.labels.length + 1, 'the joint-angle and diagnostics plots shade the dropout');
  const calRows = await dropPage.evaluate(() => [...document.querySelectorAll('#calibration table.calibration')].map((t) => t.tBodies[0].rows.length));
  check(JSON.stringify(calRows) === '[2,1]', 'with calibration.json: its joints and segments tables', JSON.stringify(calRows));
  check((await orientPage.locator('#calibration').count()) === 0, 'without calibration.json: no calibration section');
  // The main job calibrates before it tracks: its report shows the real calibration table.
  const demoCal = await page.evaluate(() => [...document.querySelectorAll('#calibration table.calibration')].map((t) => t.tBodies[0].rows.length));
  check(demoCal.length >= 1 && demoCal[0] === 6, 'the demo report shows the calibration of its 6 joints', JSON.stringify(demoCal));

  // --- Gait cycles ----------------------------------------------------------------------
  check((await page.locator('#gait').count()) === 0, 'the sit-down demo has no gait-cycle section');
  const walkFile = join(work, 'walk-ik', 'report.html');
  const walk = embeddedData(readFileSync(walkFile, 'utf8'));
  check(walk.gait && walk.gait.source === 'detected', 'the walk\'s gait cycles are detected from its feet', JSON.stringify(walk.gait && walk.gait.source));
  const walkPage = await checkCommon('walk', walkFile, walk);
  const g = await walkPage.evaluate(() => ({
    probe: window.kinefitReport.gait,
    rows: document.querySelectorAll('#gait table.gait-cycles tr').length - 1,
    canvases: [...document.querySelectorAll('#gait .cycle-plot')].filter((b) => b.querySelector('canvas')).length,
    note: (document.querySelector('#gait .note') || {}).textContent || '',
  }));
  const degLabels = walk.angles.units.filter((u) => u === 'deg').length;
  check(g.probe && g.probe.cycles.left === 5 && g.probe.cycles.right === 4, 'the walk has 5 left and 4 right cycles', JSON.stringify(g.probe));
  check(g.rows === 9, 'the cycle table lists every cycle', `${g.rows} rows`);
  check(g.probe && g.probe.plots === degLabels && g.canvases === degLabels, 'one cycle plot per joint angle, drawn', `${g.canvases} of ${degLabels}`);
  check(/Cadence 10\d\.\d steps\/min/.test(g.note), 'the section states the cadence (about 109 steps/min)', g.note);
  await walkPage.locator('#gait').scrollIntoViewIfNeeded();
  await walkPage.locator('#gait').screenshot({ path: join(shots, 'report-gait.png') });
} catch (e) {
  check(false, 'the browser test ran to its end', e && e.stack ? e.stack : String(e));
} finally {
  await context.close();
  rmSync(userData, { recursive: true, force: true });
}

console.log(`report browser test: ${passed} passed, ${failures.length} failed`);
process.exit(failures.length ? 1 : 0);

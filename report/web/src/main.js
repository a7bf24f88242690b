// kinefit's run report: reads the JSON the C++ side inlined (docs/report.md) and builds
// the page: summary, 3D view, joint angles, gait cycles, sensor errors, diagnostics, calibration.
// One current frame (the timeline) links the slider, the 3D pose and every plot's playhead.
import 'uplot/dist/uPlot.min.css';
import './style.css';
import { BAND_STYLES, PALETTE, PlotSet, intervals } from './plots.js';
import { angleSection } from './angles.js';
import { calibrationSection, el, largestErrorTables, sensorTable, summaryTable } from './tables.js';
import { gaitSection } from './gait.js';
import { createView } from './view3d.js';
import { unpackReportData } from './packed.js';

class Timeline {
  constructor(time) {
    this.time = time;
    this.frame = 0;
    this.listeners = [];
  }
  onChange(fn) {
    this.listeners.push(fn);
  }
  setFrame(i) {
    const f = Math.max(0, Math.min(this.time.length - 1, Math.round(i)));
    if (f === this.frame) return;
    this.frame = f;
    for (const fn of this.listeners) fn(f);
  }
  setTime(t) {
    this.setFrame(this.indexAt(t));
  }
  // The frame nearest to time t.
  indexAt(t) {
    const ts = this.time;
    let lo = 0, hi = ts.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid;
      else hi = mid;
    }
    return Math.abs(ts[hi] - t) < Math.abs(ts[lo] - t) ? hi : lo;
  }
}

async function main() {
  const t0 = performance.now();
  const raw = JSON.parse(document.getElementById('kinefit-data').textContent);
  const tParsed = performance.now();
  // The title first: a long trial's data take a moment to unpack.
  document.title = raw.title;
  const app = document.getElementById('app');
  const loading = el('p', { class: 'note loading' }, 'Unpacking the data\u2026');
  app.append(el('header', { class: 'top' }, el('h1', {}, raw.title), el('div', { class: 'sub' }, `run directory: ${raw.dir}`)), loading);
  await new Promise((resolve) => requestAnimationFrame(() => setTimeout(resolve, 0)));
  const data = await unpackReportData(raw);
  const tUnpacked = performance.now();
  loading.remove();
  const nf = data.time_s.length;
  const timeline = new Timeline(data.time_s);
  const player = makePlayer(data, timeline);
  app.append(player.el);
  const mainEl = el('main');
  app.append(mainEl);

  // Overview: the summary beside the 3D view.
  const viewBox = el('div', { class: 'view3d', id: 'view3d' });
  const overview = el('section', { id: 'overview' }, el('h2', {}, 'Summary and 3D view'));
  overview.append(el('div', { class: 'overview' }, summaryTable(data), viewBox));
  mainEl.append(overview);

  const plots = new PlotSet(timeline);
  const frames = data.frames;
  const flag = (name) => (frames[name] ?? []).map((v) => v > 0);
  const anyMissing = frames.missing_sensors.map((n) => n > 0);
  const runBands = [
    { kind: 'dropout', intervals: intervals(anyMissing, data.time_s) },
    { kind: 'reinitialised', intervals: intervals(flag('reinitialised'), data.time_s) },
    { kind: 'poor', intervals: intervals(flag('poor'), data.time_s) },
    { kind: 'failed', intervals: intervals(flag('failed'), data.time_s) },
  ];
  angleSection(mainEl, data, plots, runBands);
  const gait = data.gait ? gaitSection(mainEl, data) : null;
  sensorSection(mainEl, data, plots);
  diagnosticsSection(mainEl, data, plots);
  if (data.calibration) {
    const sec = el('section', { id: 'calibration' }, el('h2', {}, 'Calibration'));
    sec.append(el('p', { class: 'note' }, 'From calibration.json in the run directory.'));
    sec.append(calibrationSection(data.calibration));
    mainEl.append(sec);
  }
  player.update(timeline.frame);
  const tBuilt = performance.now();

  // The text and tables are on the page now; after their first paint, the 3D view and
  // then the plots on the screen are drawn (the page is then ready), the others after.
  requestAnimationFrame(() =>
    setTimeout(guarded(() => {
      const view = createView(viewBox, data, timeline);
      const tView = performance.now();
      plots.build(guarded(() => {
        const tPlots = performance.now();
        if (gait) gait.draw();
        window.kinefitReport = {
          gait: gait ? gait.probe() : null,
          frames: nf,
          timeline,
          plots: plots.plots.map((p) => ({
            section: p.section, title: p.title, series: p.seriesCount, dropouts: p.dropouts, labels: p.labels, colors: p.colors, dashed: p.dashed,
          })),
          // Each plot's shown time span (zoom).
          spans: () => plots.plots.map((p) => [p.u.scales.x.min, p.u.scales.x.max]),
          screenOfSensor: view.screenOfSensor,
          playheadLeft: (k) => parseFloat(plots.plots[k].playhead.style.left),
          // The time under each plot's playhead, read back through that plot's own scale.
          playheadTimes: () => plots.plots.map((p) => p.u.posToVal(parseFloat(p.playhead.style.left), 'x')),
          view: view.probe,
          viewAvailable: view.state.available,
          readyMs: performance.now(), // since navigation started
          scriptMs: performance.now() - t0,
          // Where the time went (ms since navigation): data parsed, unpacked, page built.
          stages: { parsed: tParsed, unpacked: tUnpacked, built: tBuilt, view: tView, plots: tPlots },
        };
        document.body.dataset.ready = '1';
      }), () => {
        // Every plot drawn, also those below the screen (drawn in the background).
        window.kinefitReport.drawnMs = performance.now();
        document.body.dataset.drawn = '1';
      });
    }), 0),
  );
}

// Shown on the page and logged, so a broken report is never silently blank.
function showFatal(err) {
  const p = document.createElement('p');
  p.className = 'fatal';
  p.textContent = `The report could not be drawn: ${err && err.message ? err.message : err}`;
  document.body.prepend(p);
  console.error(err);
}

function guarded(fn) {
  return (...args) => {
    try {
      const r = fn(...args);
      if (r && typeof r.catch === 'function') r.catch(showFatal);
    } catch (err) {
      showFatal(err);
    }
  };
}

function sensorSection(parent, data, plots) {
  const sec = el('section', { id: 'sensors' }, el('h2', {}, 'Sensor errors'));
  parent.append(sec);
  sec.append(
    el('p', { class: 'note' }, 'Distance between each measured sensor and its body sensor on the model (position, mm) and the angle between their orientations (deg), over the frames where the sensor had a sample. Shaded: that sensor\u2019s dropouts.'),
  );
  if (data.lowpass_hz) {
    sec.append(el('p', { class: 'note' }, `The markers were low-pass filtered at ${data.lowpass_hz} Hz before tracking (--lowpass): the errors are from the filtered markers, and \u201clow-pass shift\u201d is how far the filter moved each one from its raw position. The 3D view shows the raw markers in grey.`));
  }
  sec.append(sensorTable(data));
  const worst = largestErrorTables(data);
  if (worst) sec.append(worst);
  const grid = el('div', { class: 'plot-grid cols-4' });
  sec.append(grid);
  for (const e of data.sensor_errors) {
    const series = [];
    if (e.position_mm) series.push({ label: 'position mm', values: e.position_mm, color: PALETTE[0] });
    if (e.orientation_deg) {
      series.push({ label: 'orientation deg', values: e.orientation_deg, color: PALETTE[1], scale: e.position_mm ? 'y2' : 'y' });
    }
    if (e.lowpass_shift_mm) series.push({ label: 'low-pass shift mm', values: e.lowpass_shift_mm, color: PALETTE[3] });
    const missing = (e.position_mm ?? e.orientation_deg).map((v, f) => v === null && (e.orientation_deg ?? e.position_mm)[f] === null);
    plots.add({
      container: grid,
      section: 'sensors',
      title: `${e.name} (${e.kind}, ${e.segment})`,
      series,
      axes: { y: e.position_mm ? 'mm' : 'deg', y2: e.position_mm && e.orientation_deg ? 'deg' : undefined },
      bands: [{ kind: 'dropout', intervals: intervals(missing, data.time_s) }],
      height: 140,
    });
  }
}

function diagnosticsSection(parent, data, plots) {
  const f = data.frames;
  const t = data.time_s;
  const sec = el('section', { id: 'diagnostics' }, el('h2', {}, 'Per-frame diagnostics'));
  parent.append(sec);
  const kinds = [
    ['dropout', f.missing_sensors.map((n) => n > 0)],
    ['gap_filled', (f.gap_filled ?? []).map((v) => v > 0)],
    ['underdetermined', (f.underdetermined ?? []).map((v) => v > 0)],
    ['reinitialised', (f.reinitialised ?? []).map((v) => v > 0)],
    ['poor', (f.poor ?? []).map((v) => v > 0)],
    ['failed', (f.failed ?? []).map((v) => v > 0)],
  ];
  const bands = kinds.map(([kind, mask]) => ({ kind, intervals: intervals(mask, t), frames: mask.filter(Boolean).length }));
  const key = el('div', { class: 'bands-key' }, 'Shaded:');
  for (const b of bands) {
    key.append(el('span', { class: 'swatch', style: `background:${BAND_STYLES[b.kind].color}` }), `${BAND_STYLES[b.kind].label} (${b.frames} frames)`);
  }
  sec.append(key);
  const grid = el('div', { class: 'plot-grid cols-1' });
  sec.append(grid);
  const add = (title, series, axes, counts = false) =>
    plots.add({ container: grid, section: 'diagnostics', title, series, axes, bands, height: 150, counts });

  const it = [{ label: 'iterations', values: f.iterations, color: PALETTE[0] }];
  if (f.downweighted) it.push({ label: 'down-weighted sensors', values: f.downweighted, color: PALETTE[3], scale: 'y2' });
  add('Solver iterations', it, { y: 'iterations', y2: f.downweighted ? 'sensors' : undefined }, true);

  const res = [];
  if (f.residual_rms_mm) res.push({ label: 'residual RMS mm', values: f.residual_rms_mm, color: PALETTE[0] });
  if (f.max_position_error_mm) res.push({ label: 'max position error mm', values: f.max_position_error_mm, color: PALETTE[1] });
  if (f.max_joint_gap_mm && f.max_joint_gap_mm.some((v) => v > 0)) res.push({ label: 'max joint gap mm', values: f.max_joint_gap_mm, color: PALETTE[2] });
  if (data.model.sensors.some((s) => s.position) && res.length) add('Position residuals', res, { y: 'mm' });
  if (data.model.sensors.some((s) => s.orientation) && f.max_orientation_error_deg) {
    add('Orientation residual', [{ label: 'max orientation error deg', values: f.max_orientation_error_deg, color: PALETTE[4] }], { y: 'deg' });
  }
  if (f.solve_us) {
    const cost = f.cost ? [{ label: 'cost', values: f.cost, color: PALETTE[5], scale: 'y2' }] : [];
    add('Solve time and cost', [{ label: 'solve time µs', values: f.solve_us, color: PALETTE[6] }, ...cost], { y: 'µs', y2: cost.length ? 'cost' : undefined });
  }
  add('Missing sensors', [{ label: 'sensors without a sample', values: f.missing_sensors, color: PALETTE[7] }], { y: 'sensors' }, true);
}

function makePlayer(data, timeline) {
  const nf = data.time_s.length;
  const t = data.time_s;
  const button = el('button', { type: 'button', id: 'play', title: 'play / pause (space)' }, '\u25B6 play');
  const slider = el('input', { type: 'range', id: 'time-slider', min: '0', max: String(nf - 1), step: '1', value: '0', 'aria-label': 'frame' });
  const speed = el('select', { id: 'speed', title: 'playback speed' });
  for (const s of [0.25, 0.5, 1, 2]) speed.append(new Option(`${s}×`, String(s), s === 1, s === 1));
  const timeLabel = el('span', { class: 'time' });
  const flags = el('span', { class: 'flags' });
  const bar = el('div', { class: 'player' }, button, slider, timeLabel, speed, flags);

  let playing = false, last = 0, playTime = 0;
  const tick = (now) => {
    if (!playing) return;
    playTime += ((now - last) / 1000) * Number(speed.value);
    last = now;
    if (playTime > t[nf - 1]) playTime = t[0];
    timeline.setTime(playTime);
    requestAnimationFrame(tick);
  };
  const setPlaying = (on) => {
    playing = on && nf > 1;
    button.textContent = playing ? '\u275A\u275A pause' : '\u25B6 play';
    if (playing) {
      playTime = timeline.frame === nf - 1 ? t[0] : t[timeline.frame];
      last = performance.now();
      requestAnimationFrame(tick);
    }
  };
  button.addEventListener('click', () => setPlaying(!playing));
  slider.addEventListener('input', () => {
    timeline.setFrame(Number(slider.value));
    if (playing) playTime = t[timeline.frame];
  });
  document.addEventListener('keydown', (e) => {
    const tag = e.target.tagName;
    if (tag === 'INPUT' || tag === 'SELECT' || tag === 'BUTTON' || tag === 'TEXTAREA') return;
    if (e.key === ' ') {
      e.preventDefault();
      setPlaying(!playing);
    } else if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
      timeline.setFrame(timeline.frame + (e.key === 'ArrowRight' ? 1 : -1));
    }
  });

  const f = data.frames;
  const term = f.termination;
  const update = (i) => {
    slider.value = String(i);
    timeLabel.textContent = `t = ${t[i].toFixed(3)} s · frame ${i + 1} / ${nf}`;
    const notes = [];
    const missing = data.sensor_errors
      .filter((e) => (e.position_mm ?? e.orientation_deg)[i] === null && (e.orientation_deg ?? e.position_mm)[i] === null)
      .map((e) => e.name);
    if (missing.length) notes.push(`no sample: ${missing.join(', ')}`);
    for (const k of ['failed', 'poor', 'reinitialised', 'underdetermined', 'gap_filled']) if (f[k] && f[k][i] > 0) notes.push(k.replace('_', ' '));
    if (term && term.names[term.codes[i]] !== 'converged') notes.push(term.names[term.codes[i]]);
    flags.textContent = notes.join(' · ');
  };
  timeline.onChange(update);
  return { el: bar, update };
}

guarded(main)();

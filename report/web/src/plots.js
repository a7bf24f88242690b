// Time-series plots (uPlot): every plot shares the time axis, a hover cursor synced
// across plots, shaded intervals (dropouts, flagged frames) and a playhead that follows
// the report's current frame; clicking a plot moves the current frame there. Dragging
// zooms every plot to the dragged time span, a double click shows the whole trial again;
// each plot exports its shown curves as CSV and its picture as PNG. A long trial is drawn
// from an overview (each series' minimum and maximum per pixel column); zoomed in far
// enough, a plot draws every sample of its span.
import uPlot from 'uplot';

// Colours of the shaded intervals, by kind (the key in the diagnostics section uses them).
export const BAND_STYLES = {
  dropout: { color: 'rgba(110, 110, 120, 0.18)', label: 'sensor dropout' },
  gap_filled: { color: 'rgba(40, 120, 230, 0.16)', label: 'gap filled' },
  underdetermined: { color: 'rgba(140, 70, 200, 0.20)', label: 'under-determined' },
  reinitialised: { color: 'rgba(240, 150, 0, 0.35)', label: 're-initialised' },
  poor: { color: 'rgba(200, 60, 160, 0.30)', label: 'poor fit' },
  failed: { color: 'rgba(220, 30, 30, 0.35)', label: 'failed' },
};

export const PALETTE = ['#1f6feb', '#d6336c', '#2f9e44', '#f08c00', '#7048e8', '#0c8599', '#e8590c', '#5c940d', '#a61e4d', '#364fc7'];

// Intervals [t0, t1] where mask[i] is true; each frame covers half a step either side.
export function intervals(mask, time) {
  const out = [];
  const n = time.length;
  const half = n > 1 ? (time[n - 1] - time[0]) / (n - 1) / 2 : 0.5;
  let start = -1;
  for (let i = 0; i <= n; i++) {
    const on = i < n && mask[i];
    if (on && start < 0) start = i;
    if (!on && start >= 0) {
      out.push([time[start] - half, time[i - 1] + half]);
      start = -1;
    }
  }
  return out;
}

function bandsPlugin(bands) {
  return {
    hooks: {
      // Drawn under the grid and the series.
      drawClear: [
        (u) => {
          const { ctx } = u;
          const { left, top, width, height } = u.bbox;
          ctx.save();
          for (const band of bands) {
            ctx.fillStyle = BAND_STYLES[band.kind].color;
            for (const [t0, t1] of band.intervals) {
              const x0 = Math.max(left, u.valToPos(t0, 'x', true));
              const x1 = Math.min(left + width, u.valToPos(t1, 'x', true));
              if (x1 > x0) ctx.fillRect(x0, top, Math.max(1, x1 - x0), height);
            }
          }
          ctx.restore();
        },
      ],
    },
  };
}

export class PlotSet {
  constructor(timeline) {
    this.timeline = timeline;
    this.plots = [];
    this.widths = new Map();
    this.span = null;  // the zoomed time span of every plot; null: the whole trial
    this.sync = uPlot.sync('kinefit');
    this.zooming = false;
    timeline.onChange(() => {
      this.updatePlayheads();
      this.updateLegends();
    });
    let pending = 0;
    window.addEventListener('resize', () => {
      cancelAnimationFrame(pending);
      pending = requestAnimationFrame(() => this.resize());
    });
  }

  // spec: {container, title, section, series: [{label, values, color, dash, scale, width}],
  //        axes: {y: label, y2: label}, bands: [{kind, intervals}], height}
  // The plot's box is placed now, in page order; uPlot draws it in build(), a few plots
  // per task, so the page shows its summary first and stays responsive while it fills.
  add(spec) {
    const el = document.createElement('div');
    el.className = 'plot';
    el.style.minHeight = `${(spec.height ?? 170) + 60}px`;
    el.dataset.section = spec.section;
    el.dataset.series = String(spec.series.length);
    (spec.parent ?? spec.container).appendChild(el);
    const dropouts = (spec.bands ?? []).filter((b) => b.kind === 'dropout').reduce((n, b) => n + b.intervals.length, 0);
    const plot = {
      u: null, el, playhead: null, title: spec.title, section: spec.section, seriesCount: spec.series.length, dropouts,
      labels: spec.series.map((x) => x.label), colors: spec.series.map((x) => x.color), dashed: spec.series.map((x) => !!x.dash),
    };
    el.append(exportTools(plot, () => this.csvOf(plot), () => pngOf(plot)));
    this.plots.push(plot);
    plot.pending = () => this.draw(plot, spec);
    return plot;
  }

  // Draws the plots on or near the screen first, in slices of about `sliceMs`, then calls
  // ready(); the others follow in the background (sooner when scrolled to), then
  // allDrawn(). A long trial's 40 plots take seconds to draw; the ones in view, a fraction.
  build(ready, allDrawn = () => {}, sliceMs = 40) {
    const queue = [];
    let readyCalled = false, running = false, seen = false;
    const drawOne = (plot) => {
      if (!plot.pending) return;
      const fn = plot.pending;
      plot.pending = null;
      observer.unobserve(plot.el);
      // One broken plot must not keep the others from being drawn.
      try {
        fn();
      } catch (err) {
        console.error(err);
      }
    };
    const step = () => {
      running = true;
      const until = performance.now() + sliceMs;
      while (queue.length && performance.now() < until) drawOne(queue.shift());
      if (queue.length) return void setTimeout(step, 0);
      if (!readyCalled && seen) {
        readyCalled = true;
        ready();
      }
      const rest = this.plots.filter((p) => p.pending);
      if (readyCalled && rest.length) {
        // The background: the next plots in page order, one slice per task.
        queue.push(...rest.slice(0, 4));
        return void setTimeout(step, 0);
      }
      running = false;
      if (readyCalled && !rest.length) allDrawn();
    };
    const observer = new IntersectionObserver((entries) => {
      seen = true;
      for (const e of entries) {
        const plot = this.plots.find((p) => p.el === e.target);
        if (e.isIntersecting && plot && plot.pending) queue.unshift(plot);
      }
      if (!running) step();
    }, { rootMargin: '400px 0px' });
    for (const p of this.plots) observer.observe(p.el);
    if (!this.plots.length) {
      ready();
      allDrawn();
    }
  }

  draw(plot, spec) {
    const time = this.timeline.time;
    const { el } = plot;
    const usesY2 = spec.series.some((s) => s.scale === 'y2');
    const series = [{ label: 't (s)', value: (u, v) => (v == null ? '-' : v.toFixed(2)) }];
    for (const s of spec.series) {
      series.push({
        label: s.label,
        stroke: s.color,
        width: s.width ?? 1.4,
        dash: s.dash,
        scale: s.scale ?? 'y',
        spanGaps: false,
        points: { show: false },
        value: (u, v) => (v == null ? '-' : formatValue(v)),
      });
    }
    const axes = [
      { size: 30, values: (u, ticks) => ticks.map((t) => `${+t.toFixed(2)}`) },
      { scale: 'y', label: spec.axes?.y, labelSize: 18, size: 48 },
    ];
    if (usesY2) axes.push({ scale: 'y2', side: 1, label: spec.axes?.y2, labelSize: 18, size: 48, grid: { show: false } });
    const opts = {
      title: spec.title,
      width: this.widthOf(spec.container),
      height: spec.height ?? 170,
      series,
      axes,
      scales: {
        // Auto: the data's span, so a drag can zoom and a double click goes back to it.
        x: { time: false },
        // Counts start at 0 and a flat zero line stays near the bottom, not mid-plot.
        ...(spec.counts ? { y: { range: countRange } } : {}),
        ...(spec.counts && usesY2 ? { y2: { range: countRange } } : {}),
      },
      cursor: { sync: { key: this.sync.key }, drag: { x: true, y: false, setScale: true }, points: { size: 5 } },
      legend: { show: true, live: true },
      plugins: [bandsPlugin(spec.bands ?? [])],
      // The playhead is placed once uPlot knows its scales (after each draw and resize).
      hooks: {
        draw: [() => this.placePlayhead(plot)],
        setScale: [(u, key) => {
          if (key !== 'x') return;
          this.showSpan(plot);
          this.zoomAll(u);
        }],
      },
    };
    plot.full = [time, ...spec.series.map((s) => s.values)];
    plot.buckets = opts.width;
    const u = new uPlot(opts, overview(plot.full, 0, time.length - 1, plot.buckets), el);
    el.style.minHeight = '';
    const playhead = document.createElement('div');
    playhead.className = 'playhead';
    u.over.appendChild(playhead);
    // A click moves the current frame; the end of a drag (a zoom) does not.
    let down = null;
    u.over.addEventListener('mousedown', (e) => (down = [e.clientX, e.clientY]));
    u.over.addEventListener('click', (e) => {
      if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 3) return;
      this.timeline.setTime(u.posToVal(e.offsetX, 'x'));
    });
    // A double click shows the whole trial (uPlot's own would fit the zoomed data).
    u.over.addEventListener('dblclick', () => u.setScale('x', { min: time[0], max: time[time.length - 1] }));
    u.over.addEventListener('mouseenter', () => (plot.hovered = true));
    u.over.addEventListener('mouseleave', () => {
      plot.hovered = false;
      // uPlot blanks the legend as the mouse leaves; show the current frame again after it.
      setTimeout(() => !plot.hovered && this.legendAtFrame(plot), 0);
    });
    plot.u = u;
    plot.playhead = playhead;
    if (this.span) {
      // Drawn after a zoom: the same span as the others.
      this.zooming = true;
      u.setScale('x', this.span);
      this.zooming = false;
      this.showSpan(plot);
    }
    this.placePlayhead(plot);
    this.legendAtFrame(plot);
  }

  // The legend at the current frame: its index in the data the plot holds now.
  legendAtFrame(plot) {
    const t = this.timeline.time[this.timeline.frame];
    plot.u.setLegend({ idx: plot.u.data[0].length === plot.full[0].length ? this.timeline.frame : plot.u.valToIdx(t) });
  }

  // After a zoom: the span's samples, all of them when they are few enough, else its overview.
  showSpan(plot) {
    const u = plot.u;
    if (!u || plot.swapping) return;
    const time = plot.full[0];
    const { min, max } = u.scales.x;
    const i0 = Math.max(0, lowerBound(time, min) - 1), i1 = Math.min(time.length - 1, lowerBound(time, max));
    const data = overview(plot.full, i0, i1, plot.buckets);
    if (data === u.data || (data[0].length === u.data[0].length && data[0][0] === u.data[0][0])) return;
    plot.swapping = true;
    u.setData(data, false);
    plot.swapping = false;
  }

  // Every drawn plot shows the time span that one was zoomed (or reset) to.
  zoomAll(from) {
    if (this.zooming) return;
    this.zooming = true;
    const { min, max } = from.scales.x;
    const time = this.timeline.time;
    this.span = min <= time[0] && max >= time[time.length - 1] ? null : { min, max };
    for (const p of this.plots) {
      if (p.u && p.u !== from && (p.u.scales.x.min !== min || p.u.scales.x.max !== max)) p.u.setScale('x', { min, max });
    }
    this.zooming = false;
  }

  // The shown span of every curve of the plot, one row per frame.
  csvOf(plot) {
    const time = this.timeline.time;
    const { min, max } = plot.u ? plot.u.scales.x : { min: time[0], max: time[time.length - 1] };
    const cols = plot.full ? plot.full.slice(1) : [];
    const rows = [['time_s', ...plot.labels].map(csvCell).join(',')];
    for (let i = 0; i < time.length; i++) {
      if (time[i] < min || time[i] > max) continue;
      rows.push([time[i], ...cols.map((c) => c[i])].map((v) => (v === null || v === undefined ? '' : String(v))).join(','));
    }
    return rows.join('\n') + '\n';
  }

  // A plot's width: its grid's column width, measured once per grid (measuring every
  // new plot would force a layout of the growing page each time).
  widthOf(grid) {
    let w = this.widths.get(grid);
    if (w === undefined) {
      const style = getComputedStyle(grid);
      const cols = style.gridTemplateColumns.split(' ').filter(Boolean).length || 1;
      const gap = parseFloat(style.columnGap) || 0;
      w = Math.max(240, Math.floor((grid.clientWidth - gap * (cols - 1)) / cols));
      this.widths.set(grid, w);
    }
    return w;
  }

  placePlayhead(plot) {
    if (!plot.u || !plot.playhead) return;
    const x = plot.u.valToPos(this.timeline.time[this.timeline.frame], 'x');
    if (Number.isFinite(x)) plot.playhead.style.left = `${x}px`;
  }

  // Away from the mouse, the legends show the values at the current frame.
  updateLegends() {
    for (const p of this.plots) if (p.u && !p.hovered) this.legendAtFrame(p);
  }

  updatePlayheads() {
    for (const p of this.plots) this.placePlayhead(p);
  }

  resize() {
    this.widths.clear();
    for (const p of this.plots) {
      if (!p.u) continue;
      const w = this.widthOf(p.el.parentElement);
      if (Math.abs(w - p.u.width) > 1) p.u.setSize({ width: w, height: p.u.height });
    }
    this.updatePlayheads();
  }
}

// The first index with time[i] >= t.
function lowerBound(time, t) {
  let lo = 0, hi = time.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (time[mid] < t) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// full = [time, ...series] over frames i0..i1: itself (or its slice) when it has at most
// 4 samples per bucket, else per bucket two points carrying each series' minimum and
// maximum in the order they occur (nulls only where a whole bucket has none).
export function overview(full, i0, i1, buckets) {
  const n = i1 - i0 + 1;
  if (n <= 4 * buckets) return i0 === 0 && i1 === full[0].length - 1 ? full : full.map((a) => a.slice(i0, i1 + 1));
  const per = n / buckets;
  const out = full.map(() => new Array(2 * buckets));
  const time = full[0];
  for (let b = 0; b < buckets; b++) {
    const a = i0 + Math.floor(b * per), z = Math.min(i1, i0 + Math.floor((b + 1) * per) - 1);
    out[0][2 * b] = time[a];
    out[0][2 * b + 1] = time[z];
    for (let k = 1; k < full.length; k++) {
      const v = full[k];
      let lo = null, hi = null, loAt = 0, hiAt = 0;
      for (let i = a; i <= z; i++) {
        const x = v[i];
        if (x === null || x === undefined) continue;
        if (lo === null || x < lo) { lo = x; loAt = i; }
        if (hi === null || x > hi) { hi = x; hiAt = i; }
      }
      out[k][2 * b] = loAt <= hiAt ? lo : hi;
      out[k][2 * b + 1] = loAt <= hiAt ? hi : lo;
    }
  }
  return out;
}

const csvCell = (s) => (/[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s);
const fileName = (title, ext) => `${title.replace(/[^A-Za-z0-9._-]+/g, '_').replace(/^_+|_+$/g, '') || 'plot'}.${ext}`;

// Lets the browser save `blob` as `name` (no request leaves the page).
export function download(blob, name) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

// The plot's picture on white with its title, as drawn now (zoom included).
export function pngOf(plot) {
  const src = plot.u.ctx.canvas;
  const titleH = 24 * (src.width / plot.u.width);
  const c = document.createElement('canvas');
  c.width = src.width;
  c.height = src.height + titleH;
  const ctx = c.getContext('2d');
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, c.width, c.height);
  ctx.fillStyle = '#1d2330';
  ctx.font = `600 ${Math.round(titleH * 0.6)}px system-ui, sans-serif`;
  ctx.fillText(plot.title, 8, titleH * 0.75);
  ctx.drawImage(src, 0, titleH);
  return new Promise((resolve) => c.toBlob(resolve, 'image/png'));
}

// The CSV and PNG buttons above a plot.
export function exportTools(plot, csv, png) {
  const bar = document.createElement('div');
  bar.className = 'plot-tools';
  const button = (text, title, fn) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = text;
    b.title = title;
    b.className = `export-${text.toLowerCase()}`;
    b.addEventListener('click', fn);
    bar.append(b);
  };
  button('CSV', 'the shown curves as CSV', () => download(new Blob([csv()], { type: 'text/csv' }), fileName(plot.title, 'csv')));
  button('PNG', 'this plot as a PNG picture', async () => plot.u && download(await png(), fileName(plot.title, 'png')));
  return bar;
}

function countRange(u, lo, hi) {
  return [0, Math.max(1, Math.ceil((hi ?? 1) * 1.1))];
}

export function formatValue(v) {
  if (Number.isInteger(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(2);
  if (a >= 100) return v.toFixed(1);
  if (a >= 1) return v.toFixed(3);
  return v.toFixed(4);
}

// The gait-cycle section (docs/report.md, "gait"): per side the strides found from the
// recording's events or detected from the feet, a table of them, and each joint angle
// time-normalised over the cycle (0-100 %) as mean +- SD, left and right overlaid, with
// the mean foot off marked. Its x axis is the cycle, not the trial's time: these plots
// stand apart from the timeline's PlotSet.
import uPlot from 'uplot';
import { angleQuantities } from './angles.js';
import { exportTools, pngOf } from './plots.js';
import { el } from './tables.js';

const NORMAL_STYLE = { line: 'rgba(120, 120, 130, 0.6)', band: 'rgba(120, 120, 130, 0.22)' };
const SIDE_STYLE = {
  left: { color: '#d6336c', band: 'rgba(214, 51, 108, 0.15)' },
  right: { color: '#2f9e44', band: 'rgba(47, 158, 68, 0.15)' },
};

// The cycle plot's curves, one row per percent.
function cycleCsv(plot, percent) {
  const rows = [['percent', ...plot.labels].join(',')];
  const cols = plot.u ? plot.u.data.slice(1) : [];
  percent.forEach((p, i) => rows.push([p, ...cols.map((c) => (c[i] === null ? '' : c[i]))].join(',')));
  return rows.join('\n') + '\n';
}

const fmt = (v, digits) => (v === null || v === undefined ? '-' : v.toFixed(digits));
const meanSd = (m, digits, scale = 1) =>
  m.mean === null ? '-' : `${(m.mean * scale).toFixed(digits)}${m.sd === null ? '' : ` \u00B1 ${(m.sd * scale).toFixed(digits)}`}`;

// The first `shown` cycles of each side; a long walk's thousands of rows (whose layout
// alone takes seconds) come with a button.
const SHOWN_CYCLES = 50;
function cycleTable(gait, shown = SHOWN_CYCLES) {
  const head = ['side', 'cycle', 'start s', 'foot off s', 'end s', 'stride s', 'stance %', 'step length mm'];
  const table = el('table', { class: 'gait-cycles' }, el('tr', {}, ...head.map((h) => el('th', {}, h))));
  for (const side of gait.sides) {
    side.cycles.slice(0, shown).forEach((c, k) => {
      const cells = [side.side, String(k + 1), fmt(c.start_s, 3), fmt(c.foot_off_s, 3), fmt(c.end_s, 3), fmt(c.stride_s, 3), fmt(c.stance_pct, 1),
        c.step_length_m === null ? '-' : (c.step_length_m * 1000).toFixed(0)];
      table.append(el('tr', {}, ...cells.map((v) => el('td', {}, v))));
    });
  }
  const box = el('div', { class: 'table-scroll' }, table);
  const hidden = gait.sides.reduce((n, side) => n + Math.max(0, side.cycles.length - shown), 0);
  if (!hidden) return box;
  const more = el('button', { type: 'button', class: 'more-cycles' }, `show all cycles (${hidden} more)`);
  more.addEventListener('click', () => box.replaceWith(cycleTable(gait, Infinity)));
  box.append(more);
  return box;
}

function summaryTable(gait) {
  const head = ['side', 'cycles', 'stride s', 'stance %', 'step length mm'];
  const table = el('table', { class: 'gait-summary' }, el('tr', {}, ...head.map((h) => el('th', {}, h))));
  for (const side of gait.sides) {
    const cells = [side.side, String(side.cycles.length), meanSd(side.stride_s, 3), meanSd(side.stance_pct, 1), meanSd(side.step_length_m, 0, 1000)];
    table.append(el('tr', {}, ...cells.map((v) => el('td', {}, v))));
  }
  return table;
}

// Vertical dashed lines at each side's mean foot off.
function footOffPlugin(gait) {
  return {
    hooks: {
      draw: [
        (u) => {
          const { ctx } = u;
          const { top, height } = u.bbox;
          ctx.save();
          ctx.setLineDash([4, 4]);
          for (const side of gait.sides) {
            if (side.stance_pct.mean === null) continue;
            const x = u.valToPos(side.stance_pct.mean, 'x', true);
            ctx.strokeStyle = SIDE_STYLE[side.side].color;
            ctx.beginPath();
            ctx.moveTo(x, top);
            ctx.lineTo(x, top + height);
            ctx.stroke();
          }
          ctx.restore();
        },
      ],
    },
  };
}

export function gaitSection(parent, data) {
  const gait = data.gait;
  const sec = el('section', { id: 'gait' }, el('h2', {}, 'Gait cycles'));
  parent.append(sec);
  const total = gait.sides.reduce((n, s) => n + s.cycles.length, 0);
  sec.append(
    el('p', { class: 'note' }, `${total} cycles (foot strike to foot strike of the same foot) from ${gait.method}. Cadence ${fmt(gait.cadence_steps_per_min, 1)} steps/min. Plots: each angle over its side\u2019s cycles (the pelvis over both), mean \u00B1 SD (left red, right green)${data.normal ? `; grey: the normative band (${data.normal.path})` : ""}; dashed: mean foot off (stance | swing).`),
  );
  sec.append(summaryTable(gait), cycleTable(gait));
  const grid = el('div', { class: 'plot-grid' });
  sec.append(grid);
  const percent = Array.from({ length: gait.percent_points }, (_, k) => (100 * k) / (gait.percent_points - 1));
  // One plot per quantity: each side's angle over that side's cycles; an angle of no side
  // (the pelvis) over both sides' cycles.
  const boxes = [];
  for (const q of angleQuantities(data.angles)) {
    if (q.unit !== 'deg') continue;
    const box = el('div', { class: 'cycle-plot' });
    box.dataset.quantity = q.quantity;
    grid.append(box);
    const entry = { box, q, label: q.title, plot: { u: null, title: `${q.title} over the gait cycle`, labels: [] } };
    box.append(exportTools(entry.plot, () => cycleCsv(entry.plot, percent), () => pngOf(entry.plot)));
    boxes.push(entry);
  }
  let plots = [];
  // Drawn on request (after the time plots): the section's text is on the page at once.
  const draw = () => {
    const width = Math.max(240, Math.floor(grid.clientWidth / 3) - 14);
    plots = boxes.map(({ box, q, label, plot }) => {
      const series = [{ label: '%', value: (u, v) => (v == null ? '-' : `${v.toFixed(0)} %`) }];
      const values = [percent];
      const bands = [];
      const normal = data.normal && data.normal.curves[q.quantity];
      if (normal) {
        const at = (sign) => Array.from(normal.mean, (m, p) => (m === null || normal.sd[p] === null ? null : m + sign * normal.sd[p]));
        series.push({ label: 'normal +SD', stroke: NORMAL_STYLE.line, width: 0.5, points: { show: false }, value: () => '' });
        series.push({ label: 'normal -SD', stroke: NORMAL_STYLE.line, width: 0.5, points: { show: false }, value: () => '' });
        values.push(at(1), at(-1));
        bands.push({ series: [1, 2], fill: NORMAL_STYLE.band });
      }
      for (const side of gait.sides) {
        const k = q.sides[side.side] ?? q.sides.none;
        if (!side.cycles.length || k === undefined) continue;
        const style = SIDE_STYLE[side.side];
        const mean = side.mean[k], sd = side.sd[k];
        const at = (sign) => Array.from(mean, (m, p) => (m === null || sd[p] === null ? null : m + sign * sd[p]));
        const first = series.length;
        series.push({ label: `${side.side} mean`, stroke: style.color, width: 1.6, points: { show: false } });
        series.push({ label: `${side.side} +SD`, stroke: style.band, width: 0.5, points: { show: false }, value: () => '' });
        series.push({ label: `${side.side} -SD`, stroke: style.band, width: 0.5, points: { show: false }, value: () => '' });
        values.push(mean, at(1), at(-1));
        bands.push({ series: [first + 1, first + 2], fill: style.band });
      }
      const opts = {
        title: label,
        width,
        height: 150,
        series,
        bands,
        scales: { x: { time: false, range: [0, 100] } },
        axes: [{ size: 30, values: (u, ticks) => ticks.map((t) => `${t}%`) }, { label: 'deg', labelSize: 18, size: 48 }],
        legend: { show: true, live: true },
        cursor: { drag: { x: false, y: false } },
        plugins: [footOffPlugin(gait)],
      };
      plot.u = new uPlot(opts, values, box);
      plot.labels = series.slice(1).map((x) => x.label);
      return plot;
    });
  };
  return {
    draw,
    probe: () => ({
      cycles: Object.fromEntries(gait.sides.map((s) => [s.side, s.cycles.length])),
      plots: plots.length,
      boxes: boxes.length,
      titles: plots.map((p) => p.title),
      series: plots.map((p) => p.labels),
      normal: !!data.normal,
    }),
  };
}

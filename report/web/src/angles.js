// The joint-angle section: one plot per quantity under its clinical name, left (red) and
// right (green) overlaid, the reference dashed in the same colour, and the difference
// kinefit − reference in a small plot below; a table of range of motion per angle and
// side, with the RMS and largest differences from the reference.
import { el, table } from './tables.js';

export const SIDE_COLORS = { left: '#d6336c', right: '#2f9e44', none: '#1f6feb' };
const REF_COLORS = { left: '#8f1d45', right: '#1b5e2a', none: '#0b3d91' };

// Clinical names of the quantities (kinefit's clinical columns and OpenSim's coordinates);
// others are their label with spaces.
const CLINICAL_TITLES = {
  pelvis_tilt: 'Pelvic tilt (anterior +)',
  pelvis_obliquity: 'Pelvic obliquity (right side up +)',
  pelvis_list: 'Pelvic list',
  pelvis_rotation: 'Pelvic rotation (right side forward +)',
  hip_flexion: 'Hip flexion (+) / extension',
  hip_adduction: 'Hip adduction (+) / abduction',
  hip_rotation: 'Hip internal (+) / external rotation',
  knee_angle: 'Knee flexion (+) / extension',
  knee_adduction: 'Knee varus (+) / valgus',
  knee_rotation: 'Knee internal (+) / external rotation',
  ankle_angle: 'Ankle dorsiflexion (+) / plantarflexion',
  ankle_inversion: 'Ankle inversion (+) / eversion',
  ankle_rotation: 'Ankle internal (+) / external rotation',
  subtalar_angle: 'Subtalar angle',
  mtp_angle: 'MTP angle',
  lumbar_extension: 'Lumbar extension',
  lumbar_bending: 'Lumbar bending',
  lumbar_rotation: 'Lumbar rotation',
};

// The side and the quantity of a label: hip_flexion_l -> (left, hip_flexion), RKnee_1 ->
// (right, Knee_1), pelvis_tilt -> (none, pelvis_tilt).
export function splitSide(label) {
  let m = label.match(/^(.+)_(l|r)$/);
  if (m) return { side: m[2] === 'l' ? 'left' : 'right', quantity: m[1] };
  m = label.match(/^(L|R)([A-Z].*)$/);
  if (m) return { side: m[1] === 'L' ? 'left' : 'right', quantity: m[2] };
  m = label.match(/^(left|right)_(.+)$/i);
  if (m) return { side: m[1].toLowerCase(), quantity: m[2] };
  return { side: 'none', quantity: label };
}

export function clinicalTitle(quantity, unit) {
  const t = CLINICAL_TITLES[quantity] ?? quantity.replace(/_/g, ' ').replace(/^./, (c) => c.toUpperCase());
  return unit === 'm' ? `${t} (position)` : t;
}

// The plotted quantities in file order: {quantity, title, unit, sides: {left: k, right: k} or {none: k}}.
export function angleQuantities(angles) {
  const out = [];
  const byKey = new Map();
  angles.labels.forEach((label, k) => {
    const { side, quantity } = splitSide(label);
    const unit = angles.units[k];
    const key = `${quantity}|${unit}`;
    let q = byKey.get(key);
    if (!q || q.sides[side] !== undefined) {
      q = { quantity, unit, title: clinicalTitle(quantity, unit), sides: {} };
      byKey.set(key, q);
      out.push(q);
    }
    q.sides[side] = k;
  });
  return out;
}

const sideName = (side) => (side === 'none' ? '' : side);

export function angleSection(parent, data, plots, bands) {
  const a = data.angles;
  const sec = el('section', { id: 'angles' }, el('h2', {}, 'Joint angles'));
  parent.append(sec);
  const quantities = angleQuantities(a);
  const refNote = a.reference
    ? ` Dashed: reference (${data.reference_path}); the small plot below each: kinefit − reference.`
    : ' No reference motion: pass one with kinefit report --reference FILE.mot (truth.mot beside the measurements is used when there is one).';
  sec.append(
    el('p', { class: 'note' }, `Left red, right green, one plot per quantity.${refNote} Shaded: sensor dropouts, re-initialised, poorly fitting and failed frames. Drag across a plot to zoom all of them, double-click to see the whole trial.`),
  );
  const grid = el('div', { class: 'plot-grid' });
  sec.append(grid);
  for (const q of quantities) {
    const cell = el('div', { class: 'angle-cell' });
    grid.append(cell);
    const series = [], diffs = [];
    for (const [side, k] of Object.entries(q.sides)) {
      const name = sideName(side);
      series.push({ label: name || 'kinefit', values: a.values[k], color: SIDE_COLORS[side], width: 1.6 });
      const ref = a.reference && a.reference[k];
      if (!ref) continue;
      series.push({ label: `${name ? `${name} ` : ''}reference`, values: ref, color: REF_COLORS[side], dash: [5, 4], width: 1.2 });
      diffs.push({
        label: `${name ? `${name} ` : ''}difference`,
        values: difference(a.values[k], ref),
        color: SIDE_COLORS[side],
        width: 1.0,
      });
    }
    const labels = Object.values(q.sides).map((k) => a.labels[k]);
    plots.add({ container: grid, parent: cell, section: 'angles', title: q.title, labels, series, axes: { y: q.unit }, bands, height: 150 });
    if (diffs.length) {
      plots.add({ container: grid, parent: cell, section: 'angle-differences', title: `${q.title}: kinefit − reference`, series: diffs, axes: { y: q.unit }, bands, height: 80 });
    }
  }
  sec.append(el('h3', {}, 'Range of motion per angle and side' + (a.reference ? ', and the differences from the reference' : '')), romTable(data, quantities));
}

// v − ref per frame; null where the reference has none.
function difference(v, ref) {
  if (ref instanceof Float64Array) return v.map((x, f) => x - ref[f]);
  return Array.from(v, (x, f) => (ref[f] === null ? null : x - ref[f]));
}

// Range of motion per angle and side, and the differences from the reference.
function romTable(data, quantities) {
  const a = data.angles;
  const rows = [];
  const digits = (unit) => (unit === 'm' ? 4 : 1);
  for (const q of quantities) {
    for (const [side, k] of Object.entries(q.sides)) {
      let lo = Infinity, hi = -Infinity, sq = 0, max = 0, n = 0;
      const v = a.values[k], ref = a.reference && a.reference[k];
      for (let f = 0; f < v.length; f++) {
        lo = Math.min(lo, v[f]);
        hi = Math.max(hi, v[f]);
        if (!ref || ref[f] === null) continue;
        const d = Math.abs(v[f] - ref[f]);
        sq += d * d;
        max = Math.max(max, d);
        n++;
      }
      const dd = digits(q.unit);
      rows.push([q.title, sideName(side) || '-', q.unit, lo.toFixed(dd), hi.toFixed(dd), (hi - lo).toFixed(dd),
        n ? Math.sqrt(sq / n).toFixed(dd + 1) : '-', n ? max.toFixed(dd + 1) : '-']);
    }
  }
  return table(['quantity', 'side', 'unit', 'min', 'max', 'range of motion', 'rms diff', 'max diff'], rows, 'rom');
}

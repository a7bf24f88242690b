// The report's tables: the run summary, per-sensor errors (as the thesis's table 9-1),
// the largest marker errors by marker and by time, and calibration.json rendered generically
// (its fields may change; whatever per-joint fields it has become columns).

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return e;
}

function fixed(v, digits) {
  return v === null || v === undefined || Number.isNaN(v) ? '-' : Number(v).toFixed(digits);
}

export function table(head, rows, cls = '') {
  const t = el('table', cls ? { class: cls } : {});
  if (head) t.append(el('thead', {}, el('tr', {}, ...head.map((h) => el('th', {}, h)))));
  const body = el('tbody');
  for (const r of rows) {
    const tr = el('tr', r.cls ? { class: r.cls } : {});
    for (const c of r.cells ?? r) tr.append(c instanceof Node && c.tagName === 'TD' ? c : el('td', {}, c));
    body.append(tr);
  }
  t.append(body);
  return el('div', { class: 'table-scroll' }, t);
}

export function summaryTable(data) {
  const s = data.summary;
  const m = data.model;
  const kinds = {};
  for (const x of m.sensors) kinds[x.kind] = (kinds[x.kind] ?? 0) + 1;
  const nf = data.time_s.length;
  const rows = [
    ['model', `${m.name}: ${m.segments.length} segments, ${m.joints.length} joints`],
    ['sensors', `${m.sensors.length} (${Object.entries(kinds).map(([k, n]) => `${n} ${k}`).join(', ')})`],
    ['frames', `${nf}, ${fixed(s.duration_s, 2)} s at ${fixed(s.rate_hz, 4).replace(/\.?0+$/, '')} Hz`],
    ['solver', s.solver ?? '-'],
    ['computed in', `${fixed(s.compute_s, 4)} s: time factor ${s.time_factor !== undefined ? Number(s.time_factor).toExponential(2) : '-'}`],
    ['iterations per frame', `mean ${fixed(s.iterations_mean, 2)}, max ${s.iterations_max ?? '-'}`],
    ['solve time per frame', `median ${fixed(s.solve_us_median, 1)} µs, mean ${fixed(s.solve_us_mean, 1)} µs`],
    ['failed frames', s.failed_frames ?? '-'],
    ['poorly fitting frames', s.poor_frames ?? '-'],
    ['re-initialised frames', s.reinitialised_frames ?? '-'],
    ['under-determined frames', s.underdetermined_frames ?? '-'],
  ];
  if (s.budget_missed_frames) rows.push(['frames over the time budget', s.budget_missed_frames]);
  const paths = new Set(['measurements', 'reference motion']);
  rows.push(['measurements', data.data_path ?? '-']);
  rows.push(['reference motion', data.reference_path ?? 'none']);
  const out = el('div');
  out.append(
    table(
      null,
      rows.map(([k, v]) => ({
        cls: (k === 'failed frames' || k === 'poorly fitting frames') && v > 0 ? 'bad' : '',
        cells: [k, paths.has(k) ? el('td', { class: 'path' }, String(v)) : String(v)],
      })),
      'kv',
    ),
  );
  const warnings = [...(s.warnings ?? []).map((w) => `warning: ${w}`), ...(data.notes ?? []).map((n) => `report: ${n}`)];
  if (warnings.length) out.append(el('ul', { class: 'warnings' }, ...warnings.map((w) => el('li', {}, w))));
  else out.append(el('p', { class: 'note' }, 'No warnings.'));
  return out;
}

export function sensorTable(data) {
  const rows = data.sensor_errors.map((e) => ({
    cls: e.missing_frames === data.time_s.length ? 'bad' : '',
    cells: [
      e.name,
      el('td', { class: 'text' }, e.kind),
      el('td', { class: 'text' }, e.segment),
      e.samples,
      e.missing_frames > 0 ? el('td', { class: 'warn' }, e.missing_frames) : '0',
      fixed(e.mean_mm, 3),
      fixed(e.max_mm, 3),
      fixed(e.mean_deg, 3),
      fixed(e.max_deg, 3),
      e.downweighted_frames ?? '-',
    ],
  }));
  return table(
    ['sensor', 'type', 'segment', 'samples', 'missing', 'mean error mm', 'max error mm', 'mean error deg', 'max error deg', 'down-weighted'],
    rows,
  );
}

// The largest position errors: the markers with the largest maximum, and the frames with
// the largest error of any marker (and which marker it was).
export function largestErrorTables(data, count = 10) {
  const withPos = data.sensor_errors.filter((e) => e.position_mm);
  if (!withPos.length) return null;
  const byMarker = [...withPos].sort((x, y) => (y.max_mm ?? -1) - (x.max_mm ?? -1)).slice(0, count);
  const t = data.time_s;
  const worst = [];
  for (let f = 0; f < t.length; f++) {
    let best = -1, who = null;
    for (const e of withPos) {
      const v = e.position_mm[f];
      if (v !== null && v > best) {
        best = v;
        who = e.name;
      }
    }
    if (who) worst.push({ f, mm: best, who });
  }
  worst.sort((x, y) => y.mm - x.mm);
  const byTime = worst.slice(0, count);
  const a = table(['marker', 'max error mm', 'mean error mm', 'missing frames'],
    byMarker.map((e) => [e.name, fixed(e.max_mm, 2), fixed(e.mean_mm, 2), e.missing_frames]), 'worst-markers');
  const b = table(['time s', 'frame', 'max error mm', 'marker'], byTime.map((w) => [t[w.f].toFixed(3), w.f + 1, w.mm.toFixed(2), w.who]), 'worst-frames');
  return el('div', { class: 'worst' }, el('div', {}, el('h3', {}, 'Largest errors by marker'), a), el('div', {}, el('h3', {}, 'Largest errors by time'), b));
}

// calibration.json: top-level scalars as a key-value table, arrays of objects (joints,
// segments, sensors, ...) as tables whose columns are the union of their fields, objects
// as key-value tables. Field names ending in _m are shown in mm, _deg in degrees.
export function calibrationSection(cal) {
  const out = el('div');
  const scalars = [];
  const order = Object.keys(cal).sort((x, y) => (x === 'joints' ? -1 : y === 'joints' ? 1 : 0));
  for (const key of order) {
    const v = cal[key];
    if (Array.isArray(v) && v.length && v.every((x) => x && typeof x === 'object' && !Array.isArray(x))) {
      out.append(el('h3', {}, `${title(key)} (${v.length})`));
      const cols = columnOrder(v);
      const numeric = cols.map((k) => v.every((row) => row[k] === null || row[k] === undefined || typeof row[k] === 'number'));
      const t = table(
        cols.map(heading),
        v.map((row) => cols.map((k) => cell(k, row[k]))),
        'calibration',
      );
      t.querySelectorAll('th').forEach((th, i) => !numeric[i] && th.classList.add('text'));
      out.append(t);
    } else if (v && typeof v === 'object' && !Array.isArray(v)) {
      out.append(el('h3', {}, title(key)));
      out.append(table(null, Object.entries(v).map(([k, x]) => [heading(k), formatField(k, x)]), 'kv'));
    } else if (Array.isArray(v) && v.length && v.every((x) => typeof x === 'string')) {
      out.append(el('h3', {}, title(key)));
      out.append(el('ul', { class: key === 'warnings' ? 'warnings' : '' }, ...v.map((x) => el('li', {}, x))));
    } else {
      scalars.push([heading(key), formatField(key, v)]);
    }
  }
  if (scalars.length) out.prepend(table(null, scalars, 'kv'));
  return out;
}

// JSON objects arrive with their keys sorted; put what identifies a row first and long
// free-text or nested fields last.
const FIRST = ['name', 'parent', 'child', 'segment', 'verdict'];
const LAST = ['message', 'note', 'axis'];
function columnOrder(rows) {
  const cols = [];
  for (const row of rows) for (const k of Object.keys(row)) if (!cols.includes(k)) cols.push(k);
  const rank = (k) => {
    if (FIRST.includes(k)) return FIRST.indexOf(k) - FIRST.length;
    if (LAST.includes(k)) return 1000 + LAST.indexOf(k);
    return rows.some((r) => r[k] && typeof r[k] === 'object' && !Array.isArray(r[k])) ? 999 : 0;
  };
  return cols.map((k, i) => [rank(k), i, k]).sort((a, b) => a[0] - b[0] || a[1] - b[1]).map((x) => x[2]);
}

function title(key) {
  const t = key.replace(/_/g, ' ');
  return t.charAt(0).toUpperCase() + t.slice(1);
}

function heading(key) {
  if (key.endsWith('_m')) return `${key.slice(0, -2).replace(/_/g, ' ')} (mm)`;
  if (key.endsWith('_deg')) return `${key.slice(0, -4).replace(/_/g, ' ')} (deg)`;
  return key.replace(/_/g, ' ');
}

function cell(key, v) {
  const text = formatField(key, v);
  const td = el('td', { class: typeof v === 'number' ? '' : 'text' }, text);
  if (key === 'verdict' && v !== 'ok') td.className = 'text warn';
  return td;
}

function formatField(key, v) {
  const scale = key.endsWith('_m') ? 1000 : 1;
  return formatAny(v, scale);
}

function formatAny(v, scale) {
  if (v === null || v === undefined) return '-';
  if (typeof v === 'number') return formatNumber(v * scale);
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v === 'string') return v === '' ? '-' : v;
  if (Array.isArray(v)) return v.length ? `(${v.map((x) => formatAny(x, scale)).join(', ')})` : '-';
  return Object.entries(v)
    .map(([k, x]) => `${heading(k)}: ${formatField(k, x)}`)
    .join('; ');
}

function formatNumber(x) {
  if (Number.isInteger(x)) return String(x);
  const a = Math.abs(x);
  if (a !== 0 && (a < 1e-3 || a >= 1e6)) return x.toExponential(3);
  return String(Number(x.toPrecision(4)));
}

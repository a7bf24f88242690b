// Unpacks the report's numeric arrays (docs/report.md, "The embedded data"): the C++ side
// (report_html.cc, PackReportData) replaced each long array by {"$packed": [first, count,
// stride, exponent, order]} into one gzip-compressed, base85-coded stream of uint32 byte planes. Browsers and
// node both decompress with DecompressionStream; the browser test imports this module too.
const POW10 = [1, 10, 100, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];

// Base 85 as report_html.cc writes it: 5 characters per 4 bytes, big-endian.
const DIGIT = (() => {
  const value = new Int16Array(128).fill(-1);
  let k = 0;
  for (let c = 0x21; k < 85; c++) if (c !== 0x22 && c !== 0x5c && c !== 0x3c) value[c] = k++;
  return value;
})();

function fromBase85(text, bytes) {
  const out = new Uint8Array(Math.ceil(text.length / 5) * 4);
  for (let i = 0, o = 0; i < text.length; i += 5, o += 4) {
    let v = 0;
    for (let k = 0; k < 5; k++) v = v * 85 + DIGIT[text.charCodeAt(i + k)];
    out[o] = v >>> 24;
    out[o + 1] = (v >>> 16) & 255;
    out[o + 2] = (v >>> 8) & 255;
    out[o + 3] = v & 255;
  }
  return out.subarray(0, bytes);
}

async function gunzip(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

// [first, count, stride, exponent, order]: see report_html.cc. An array without nulls
// stays a Float64Array (millions of values: making plain arrays of them would take
// seconds); one with nulls becomes a plain array with nulls where they were.
function decodeArray([first, count, stride, exponent, order], planes, n) {
  const values = new Float64Array(count);
  const scale = POW10[exponent];
  let at = first, nulls = false;
  for (let c = 0; c < stride; c++) {
    let prev = 0, delta = 0;
    for (let i = c; i < count; i += stride, at++) {
      // The code: its four bytes from the four planes.
      const u = (planes[at] | (planes[n + at] << 8) | (planes[2 * n + at] << 16) | (planes[3 * n + at] << 24)) >>> 0;
      if (u === 0) {
        values[i] = NaN;
        nulls = true;
        continue;
      }
      const z = u - 1;
      const d = z & 1 ? -(z + 1) / 2 : z / 2;
      delta = order === 2 ? delta + d : d;
      prev += delta;
      values[i] = prev / scale;
    }
  }
  if (!nulls) return values;
  const out = [];
  for (let i = 0; i < count; i++) out.push(Number.isNaN(values[i]) ? null : values[i]);
  return out;
}

function replacePacked(node, planes, n) {
  if (node === null || typeof node !== 'object') return node;
  if (!Array.isArray(node) && node.$packed) return decodeArray(node.$packed, planes, n);
  if (!Array.isArray(node) && node.$rows) {
    // Columns back into rows (objects).
    const columns = replacePacked(node.$rows, planes, n);
    const keys = Object.keys(columns);
    return Array.from(columns[keys[0]], (_, i) => Object.fromEntries(keys.map((k) => [k, columns[k][i]])));
  }
  for (const key of Object.keys(node)) node[key] = replacePacked(node[key], planes, n);
  return node;
}

// The report's data as BuildReportData made it: every packed array back as numbers and
// nulls (a Float64Array when it has no null).
export async function unpackReportData(data) {
  const stream = data.$packed_stream;
  if (!stream) return data;
  delete data.$packed_stream;
  const planes = await gunzip(fromBase85(stream.gzip_base85, stream.gzip_bytes));
  const n = stream.values;
  if (planes.length !== 4 * n) throw new Error(`the packed data hold ${planes.length} bytes, expected ${4 * n}`);
  return replacePacked(data, planes, n);
}

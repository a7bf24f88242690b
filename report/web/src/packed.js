// Unpacks the report's numeric arrays (docs/report.md, "The embedded data"): the C++ side
// (report_html.cc, PackReportData) replaced each long array by {"$packed": [first, count,
// stride, exponent]} into one gzip-compressed stream of uint32 byte planes. Browsers and
// node both decompress with DecompressionStream; the browser test imports this module too.
const POW10 = [1, 10, 100, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];

async function gunzip(base64) {
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

// [first, count, stride, exponent, order]: see report_html.cc. An array without nulls
// stays a Float64Array (millions of values: making plain arrays of them would take
// seconds); one with nulls becomes a plain array with nulls where they were.
function decodeArray([first, count, stride, exponent, order], codes) {
  const values = new Float64Array(count);
  const scale = POW10[exponent];
  let at = first;
  for (let c = 0; c < stride; c++) {
    let prev = 0, delta = 0;
    for (let i = c; i < count; i += stride) {
      const u = codes[at++];
      if (u === 0) {
        values[i] = NaN;
        continue;
      }
      const z = u - 1;
      const d = z & 1 ? -(z + 1) / 2 : z / 2;
      delta = order === 2 ? delta + d : d;
      prev += delta;
      values[i] = prev / scale;
    }
  }
  if (!values.some(Number.isNaN)) return values;
  const out = [];
  for (let i = 0; i < count; i++) out.push(Number.isNaN(values[i]) ? null : values[i]);
  return out;
}

function replacePacked(node, codes) {
  if (node === null || typeof node !== 'object') return node;
  if (!Array.isArray(node) && node.$packed) return decodeArray(node.$packed, codes);
  for (const key of Object.keys(node)) node[key] = replacePacked(node[key], codes);
  return node;
}

// The report's data as BuildReportData made it: every packed array back as numbers and
// nulls (a Float64Array when it has no null).
export async function unpackReportData(data) {
  const stream = data.$packed_stream;
  if (!stream) return data;
  delete data.$packed_stream;
  const planes = await gunzip(stream.gzip_base64);
  const n = stream.values;
  if (planes.length !== 4 * n) throw new Error(`the packed data hold ${planes.length} bytes, expected ${4 * n}`);
  const codes = new Uint32Array(n);
  for (let i = 0; i < n; i++) codes[i] = (planes[i] | (planes[n + i] << 8) | (planes[2 * n + i] << 16) | (planes[3 * n + i] << 24)) >>> 0;
  return replacePacked(data, codes);
}

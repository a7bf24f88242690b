// Builds the report template: bundles src/main.js (uPlot, three.js and the report's own
// code) with esbuild and inlines the script and the styles into src/template.html, so the
// result is one self-contained HTML file. The C++ build embeds it (src/kinefit/report/).
//
// Usage: node build.mjs --out FILE [--modules DIR]
//   --modules: the node_modules to take packages from (default: ./node_modules); the
//              CMake build installs them into its own build directory with `npm ci`.
import { createRequire } from 'node:module';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const arg = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : fallback;
};
const out = arg('--out');
const modules = resolve(arg('--modules', join(here, 'node_modules')));
if (!out) {
  console.error('usage: node build.mjs --out FILE [--modules DIR]');
  process.exit(2);
}
const fail = (msg) => {
  console.error(`build.mjs: ${msg}`);
  process.exit(1);
};

const require = createRequire(join(modules, 'noop.js'));
const esbuild = require('esbuild');

const result = await esbuild.build({
  entryPoints: [join(here, 'src', 'main.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['es2020', 'chrome100', 'firefox100', 'safari15'],
  charset: 'ascii', // non-ASCII becomes escapes: the C++ embedding handles plain bytes only
  legalComments: 'eof', // the MIT notices of three.js and uPlot stay in the bundle
  nodePaths: [modules],
  outdir: 'bundle',
  write: false,
  logLevel: 'warning',
});
const text = (ext) => {
  const f = result.outputFiles.find((o) => o.path.endsWith(ext));
  if (!f) fail(`esbuild wrote no ${ext} file`);
  return f.text;
};
const js = text('.js');
const css = text('.css');

// Inside <script>, "</script" would end the element and "<!--" changes how the rest
// is parsed; inside <style>, "</style" would end it. None may appear.
if (/<\/script/i.test(js) || js.includes('<!--')) fail('the bundle contains "</script" or "<!--"; it cannot be inlined');
if (/<\/style/i.test(css)) fail('the styles contain "</style"');

const template = readFileSync(join(here, 'src', 'template.html'), 'utf8');
// split/join, not String.replace: the bundle is full of "$&"-like sequences.
const fill = (html, marker, content) => {
  const parts = html.split(marker);
  if (parts.length !== 2) fail(`template.html must contain ${marker} exactly once`);
  return parts[0] + content + parts[1];
};
let html = fill(template, '<!--KINEFIT_STYLE-->', `<style>\n${css}</style>`);
html = fill(html, '<!--KINEFIT_SCRIPT-->', `<script>\n${js}</script>`);

if (html.split('@@KINEFIT_REPORT_DATA@@').length !== 2) fail('the data placeholder must appear exactly once');
// The page must never fetch: no external src/href attributes in the template.
if (/\s(src|href)\s*=\s*["']?(https?:)?\/\//i.test(template)) fail('template.html refers to an external resource');
if (/[^\x00-\x7f]/.test(html)) fail('the template is not plain ASCII');

mkdirSync(dirname(resolve(out)), { recursive: true });
writeFileSync(out, html);
console.log(`build.mjs: wrote ${out} (${(html.length / 1024).toFixed(0)} KiB: script ${(js.length / 1024).toFixed(0)} KiB, styles ${(css.length / 1024).toFixed(1)} KiB)`);

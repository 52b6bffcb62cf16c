// Bundles the page into static files: OUT/index.html and OUT/assets/NAME-HASH.{js,css}
// (content-hashed, so that the server may let browsers keep them for good).
//   node build.mjs [OUT]      (default: dist)
// Runs the esbuild of node_modules (installed by `npm ci`); nothing is fetched.
import { build } from 'esbuild';
import { createHash } from 'node:crypto';
import { mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { basename, dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = resolve(process.argv[2] || join(here, 'dist'));
rmSync(join(out, 'assets'), { recursive: true, force: true });
mkdirSync(join(out, 'assets'), { recursive: true });

const result = await build({
  entryPoints: { app: join(here, 'src', 'main.js') },
  bundle: true,
  format: 'esm',
  target: ['es2020'],
  minify: true,
  sourcemap: false,
  legalComments: 'eof',
  splitting: true,  // the player (and three.js) is a chunk of its own, loaded by its page
  entryNames: '[name]-[hash]',
  chunkNames: '[name]-[hash]',
  outdir: join(out, 'assets'),
  metafile: true,
  logLevel: 'warning',
});

const outputs = Object.keys(result.metafile.outputs).map((p) => basename(p));
const js = outputs.find((f) => f.startsWith('app-') && f.endsWith('.js'));
const css = outputs.find((f) => f.endsWith('.css'));
if (!js || !css) throw new Error(`esbuild wrote ${outputs.join(', ')}: expected app-*.js and a .css`);
// The chunks the entry imports, preloaded with it rather than found once it has run.
const entryOutput = Object.entries(result.metafile.outputs).find(([p]) => basename(p) === js)[1];
const preloads = entryOutput.imports.filter((i) => i.kind === 'import-statement')
  .map((i) => `<link rel="modulepreload" href="/ui/assets/${basename(i.path)}">`).join('\n');
// The icon too, so that the browser does not ask for /favicon.ico.
const icon = readFileSync(join(here, 'src', 'favicon.svg'));
const iconName = `favicon-${createHash('sha256').update(icon).digest('hex').slice(0, 8).toUpperCase()}.svg`;
writeFileSync(join(out, 'assets', iconName), icon);
const html = readFileSync(join(here, 'src', 'index.html'), 'utf8')
  .replace('@JS@', js).replace('@CSS@', css).replace('@ICON@', iconName).replace('@PRELOADS@', preloads);
writeFileSync(join(out, 'index.html'), html);
console.log(`web: ${out}: index.html, ${outputs.map((f) => `assets/${f}`).join(', ')}, assets/${iconName}`);

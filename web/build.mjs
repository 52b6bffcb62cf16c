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
// The chunks a module imports (statically), preloaded with the page rather than found once it
// has run.
const outputOf = (name) => Object.entries(result.metafile.outputs).find(([p]) => basename(p) === name)[1];
const staticImports = (name) => outputOf(name).imports.filter((i) => i.kind === 'import-statement')
  .map((i) => basename(i.path));
const preloadLinks = (names) => [...new Set(names)]
  .map((name) => `<link rel="modulepreload" href="/ui/assets/${name}">`).join('\n');
const player = outputs.find((f) => f.startsWith('player-') && f.endsWith('.js'));
if (!player) throw new Error(`esbuild wrote ${outputs.join(', ')}: expected a player-*.js chunk`);
// The icon too, so that the browser does not ask for /favicon.ico.
const icon = readFileSync(join(here, 'src', 'favicon.svg'));
const iconName = `favicon-${createHash('sha256').update(icon).digest('hex').slice(0, 8).toUpperCase()}.svg`;
writeFileSync(join(out, 'assets', iconName), icon);
const shell = (preloads) => readFileSync(join(here, 'src', 'index.html'), 'utf8')
  .replace('@JS@', js).replace('@CSS@', css).replace('@ICON@', iconName).replace('@PRELOADS@', preloads);
writeFileSync(join(out, 'index.html'), shell(preloadLinks(staticImports(js))));
// The shell of the player's pages (/ui/clips/...): the player and three.js load beside the entry
// instead of after it (docs/web.md, "Startup").
writeFileSync(join(out, 'player.html'),
  shell(preloadLinks([...staticImports(js), player, ...staticImports(player)])));
console.log(`web: ${out}: index.html, player.html, ${outputs.map((f) => `assets/${f}`).join(', ')}, assets/${iconName}`);

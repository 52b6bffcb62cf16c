// The storage report (/ui/report): the figures of /report (what `mocarc report --json`
// prints) as charts and tables, and the distributions over every clip that /clips lists.
import { getJson } from './api.js';
import { barChart, histogram } from './charts.js';
import { el, integer, bytes, ratio, fixed, seconds, clipHref } from './format.js';

// Every clip, a page at a time.
async function allClips() {
  const out = [];
  for (let offset = 0; ; offset += 1000) {
    const page = await getJson(`/clips?limit=1000&offset=${offset}`);
    out.push(...page.clips);
    if (out.length >= page.total || page.clips.length === 0) return out;
  }
}

// A figure shown with its exact value (data-value) beside its readable form.
function figure(key, label, value, text) {
  return el('div', { class: 'figure', dataset: { key, value: String(value) } },
    el('div', { class: 'figure-value' }, text), el('div', { class: 'figure-label' }, label));
}

// Bins of width 1 over log2(ratio): 1:1-2, 1:2-4 ...
function ratioBins(clips) {
  const ratios = clips.filter((c) => c.stored_bytes > 0).map((c) => c.raw_f32_bytes / c.stored_bytes);
  if (ratios.length === 0) return [];
  const lo = Math.max(0, Math.floor(Math.log2(Math.min(...ratios))));
  const hi = Math.floor(Math.log2(Math.max(...ratios)));
  const bins = [];
  for (let e = lo; e <= hi; ++e) bins.push({ label: `${2 ** e}–${2 ** (e + 1)}`, count: 0 });
  for (const r of ratios) bins[Math.min(bins.length - 1, Math.max(0, Math.floor(Math.log2(r)) - lo))].count += 1;
  return bins;
}

// max_err / tolerance in tenths, and past the target.
function useBins(clips) {
  const bins = [];
  for (let i = 0; i < 10; ++i) bins.push({ label: `${(i / 10).toFixed(1)}`, count: 0 });
  bins.push({ label: '>1', count: 0, className: 'over' });
  for (const c of clips) {
    if (!String(c.error_target_kind).startsWith('tol') || !(c.error_target > 0)) continue;
    const use = c.max_err / c.error_target;
    if (!Number.isFinite(use)) continue;
    bins[use > 1 ? 10 : Math.min(9, Math.floor(use * 10))].count += 1;
  }
  return bins;
}

function distribution(name, d) {
  return el('tr', { dataset: { key: name } }, el('th', {}, name), ...['count', 'min', 'median', 'p90', 'max'].map((k) =>
    el('td', { class: 'n', dataset: { key: k, value: String(d[k]) } },
      k === 'count' ? integer(d[k]) : Math.abs(d[k]) >= 1e6 ? Number(d[k]).toExponential(3) : fixed(d[k], 4))));
}

function clipTable(id, clips, extra) {
  return el('table', { class: 'clips', id }, el('thead', {}, el('tr', {},
    ['#', 'clip', 'frames', 'stored', 'ratio', 'max_err', 'target use'].map((h, i) => el('th', { class: i > 1 ? 'n' : '' }, h)))),
  el('tbody', {}, clips.map((c, i) => el('tr', { dataset: { id: c.id } },
    el('td', {}, i + 1), el('td', {}, el('a', { href: clipHref(c) }, `${c.collection}/${c.name}`)),
    el('td', { class: 'n' }, integer(c.frames)), el('td', { class: 'n', dataset: { key: 'stored_bytes' } }, integer(c.stored_bytes)),
    el('td', { class: 'n' }, ratio(c.ratio)), el('td', { class: 'n' }, fixed(c.max_err, 4)),
    el('td', { class: 'n' }, fixed(c.target_use, 3))))), extra);
}

export async function showReport(root) {
  document.title = 'Storage report · mocarc';
  root.replaceChildren(el('p', { class: 'loading' }, 'Reading the report…'));
  const [report, clips] = await Promise.all([getJson('/report?top=10'), allClips()]);
  const fileRatio = report.db_file_bytes > 0 ? report.raw_f32_bytes / report.db_file_bytes : 0;
  const totals = el('div', { class: 'figures', id: 'totals' },
    figure('file_ratio', 'ratio of the whole file', fileRatio, ratio(fileRatio)),
    figure('ratio', 'ratio (stored bytes)', report.ratio, ratio(report.ratio)),
    figure('clips', 'clips', report.clips, integer(report.clips)),
    figure('frames', 'frames', report.frames, integer(report.frames)),
    figure('duration_s', 'of motion', report.duration_s, seconds(report.duration_s)),
    figure('raw_f32_bytes', 'raw f32 bytes', report.raw_f32_bytes, bytes(report.raw_f32_bytes)),
    figure('stored_bytes', 'stored bytes', report.stored_bytes, bytes(report.stored_bytes)),
    figure('db_file_bytes', 'file bytes', report.db_file_bytes, bytes(report.db_file_bytes)),
    figure('bytes_per_second', 'stored bytes per second', report.bytes_per_second, `${integer(Math.round(report.bytes_per_second))} B/s`));
  const streams = Object.entries(report.by_stream).sort((a, b) => b[1].bytes - a[1].bytes);
  const streamTotal = streams.reduce((a, [, s]) => a + s.bytes, 0);
  const pct = (v, t) => (t > 0 ? `${((100 * v) / t).toFixed(1)}%` : '');
  const streamRows = streams.map(([k, s]) => ({ label: k, value: s.bytes, text: `${integer(s.bytes)} B · ${pct(s.bytes, streamTotal)}` }));
  const streamTable = el('table', { class: 'exact', id: 'by-stream' }, el('tbody', {}, streams.map(([k, s]) =>
    el('tr', { dataset: { key: k } }, el('th', {}, k), el('td', { class: 'n', dataset: { key: 'bytes', value: s.bytes } }, integer(s.bytes)),
      el('td', { class: 'n muted' }, s.blocks !== undefined ? `${integer(s.blocks)} blocks` : s.count !== undefined ? `${integer(s.count)}` : '')))));
  const collections = report.by_collection.map((c) => ({
    label: c.collection, value: c.stored_bytes, text: `${integer(c.stored_bytes)} B · ${ratio(c.ratio)} · ${c.clips} clips`,
    href: `/ui/?q=${encodeURIComponent(`collection:${c.collection}`)}`,
  }));
  const collectionTable = el('table', { class: 'exact', id: 'by-collection' }, el('thead', {}, el('tr', {},
    ['collection', 'clips', 'frames', 'raw f32', 'stored', 'ratio'].map((h, i) => el('th', { class: i ? 'n' : '' }, h)))),
  el('tbody', {}, report.by_collection.map((c) => el('tr', { dataset: { key: c.collection } }, el('th', {}, c.collection),
    ...['clips', 'frames', 'raw_f32_bytes', 'stored_bytes'].map((k) => el('td', { class: 'n', dataset: { key: k, value: c[k] } }, integer(c[k]))),
    el('td', { class: 'n', dataset: { key: 'ratio', value: c.ratio } }, ratio(c.ratio))))));
  const e = report.errors;
  const section = (title, ...children) => el('section', { class: 'card' }, el('h2', {}, title), ...children);
  root.replaceChildren(el('div', { class: 'report-page' },
    el('header', { class: 'page-head' }, el('nav', { class: 'crumbs' }, el('a', { href: '/ui/' }, 'Catalogue'), ' / '), el('h1', {}, 'Storage report')),
    totals,
    el('div', { class: 'cards' },
      section('Bytes by stream kind', barChart(streamRows, { labelWidth: 110, valueWidth: 170 }), streamTable,
        el('p', { class: 'muted' }, `These add up to the file's ${integer(report.db_file_bytes)} bytes.`)),
      section('Bytes by collection', barChart(collections, { valueWidth: 240 }), collectionTable),
      section('Ratio over clips', histogram(ratioBins(clips), { xLabel: 'ratio 1:N (raw f32 / stored bytes)' }),
        el('p', { class: 'muted' }, `${integer(clips.length)} clips; archive ratio ${ratio(report.ratio)}.`)),
      section('Error target use (max_err / tolerance)', histogram(useBins(clips), { xLabel: 'share of its tolerance a clip uses' }),
        el('table', { class: 'exact', id: 'errors' }, el('thead', {}, el('tr', {}, ['', 'clips', 'min', 'median', 'p90', 'max'].map((h) => el('th', { class: 'n' }, h)))),
          el('tbody', {}, distribution('tolerance_use', e.tolerance_use), distribution('distortion_use', e.distortion_use),
            distribution('max_err', e.max_err), distribution('d', e.d)))),
      section('Largest clips', clipTable('top-clips', report.top_clips)),
      section('Worst clips (highest share of their target)', clipTable('worst-clips', report.worst_clips)))));
}

// The catalogue (/ui/): the archive's clips a page at a time from the server, a filter box
// with `ls`'s filters that updates as you type, columns that sort (on the server), a pose strip
// per clip, and the keyboard: arrows move, Enter opens, `/` focuses the filter. The URL holds
// the filter, the sort and the page, so that a link shows the same list.
import { getJson } from './api.js';
import { mark } from './marks.js';
import { el, integer, ratio, fixed, seconds, target, clipHref } from './format.js';
import * as strips from './pose_strip.js';

const PAGE = 50;

const COLUMNS = [
  { key: 'collection', label: 'collection', cell: (c) => c.collection },
  { key: 'name', label: 'name', cell: (c) => el('a', { href: clipHref(c), class: 'clip-link' }, c.name) },
  { key: 'preview', label: 'preview', sortable: false, cell: (c) => {
    const canvas = el('canvas', { class: 'strip', width: 128, height: 32, 'aria-hidden': 'true' });
    strips.attach(canvas, c);
    return canvas;
  } },
  { key: 'frames', label: 'frames', numeric: true, cell: (c) => integer(c.frames) },
  { key: 'duration_s', label: 'duration', numeric: true, cell: (c) => seconds(c.frames * c.frame_time_s) },
  { key: 'fps', label: 'fps', numeric: true, cell: (c) => fixed(c.fps, 0) },
  { key: 'joints', label: 'joints', numeric: true, cell: (c) => c.joints },
  { key: 'stored_bytes', label: 'stored', numeric: true, cell: (c) => integer(c.stored_bytes) },
  { key: 'ratio', label: 'ratio', numeric: true, cell: (c) => ratio(c.stored_bytes > 0 ? c.raw_f32_bytes / c.stored_bytes : 0) },
  { key: 'error_target', label: 'target', numeric: true, cell: (c) => target(c) },
  { key: 'max_err', label: 'max_err', numeric: true, cell: (c) => fixed(c.max_err, 4) },
];

// The filter box's text as /clips parameters: `collection:NAME`, `skeleton:ID`,
// `frames:A..B`, `frames>=N`, `frames<=N` (also `min:N`, `max:N`); every other word is part of
// the name glob, and a word without glob characters matches anywhere in the name.
export function parseFilter(text) {
  const params = {};
  const words = [];
  for (const word of text.trim().split(/\s+/).filter(Boolean)) {
    let m;
    if ((m = /^(?:collection|c):(.+)$/.exec(word))) params.collection = m[1];
    else if ((m = /^skeleton:(.+)$/.exec(word))) params.skeleton = m[1];
    else if ((m = /^frames:(\d*)\.\.(\d*)$/.exec(word))) {
      if (m[1]) params.min_frames = m[1];
      if (m[2]) params.max_frames = m[2];
    } else if ((m = /^(?:frames>=|min:|min_frames:)(.*)$/.exec(word))) params.min_frames = m[1];
    else if ((m = /^(?:frames<=|max:|max_frames:)(.*)$/.exec(word))) params.max_frames = m[1];
    else words.push(word);
  }
  if (words.length > 0) {
    const glob = words.join('*');
    params.name = /[*?[]/.test(glob) ? glob : `*${glob}*`;
  }
  return params;
}

export function showCatalogue(root) {
  const url = new URL(window.location.href);
  const state = {
    q: url.searchParams.get('q') || '',
    sort: url.searchParams.get('sort') || '',
    page: Math.max(1, Number(url.searchParams.get('page')) || 1),
    selected: 0,
  };
  document.title = 'Catalogue · mocarc';
  const filter = el('input', {
    id: 'filter', type: 'search', value: state.q, autocomplete: 'off', spellcheck: 'false',
    placeholder: 'filter: name glob, collection:NAME, frames:100..500   (press / to focus)',
    'aria-label': 'filter clips',
  });
  const message = el('div', { class: 'message', id: 'filter-message', 'aria-live': 'polite' });
  const summary = el('span', { class: 'summary', id: 'summary' });
  const prev = el('button', { id: 'prev-page', onclick: () => go(state.page - 1) }, '‹ previous');
  const next = el('button', { id: 'next-page', onclick: () => go(state.page + 1) }, 'next ›');
  const head = el('tr', {}, COLUMNS.map((col) => {
    const th = el('th', { class: col.numeric ? 'n' : '', dataset: { key: col.key } }, col.label);
    if (col.sortable !== false) {
      th.classList.add('sortable');
      th.tabIndex = 0;
      const toggle = () => {
        const current = state.sort.replace(/^-/, '');
        state.sort = current === col.key ? (state.sort.startsWith('-') ? col.key : `-${col.key}`)
          : (col.numeric ? `-${col.key}` : col.key);
        state.page = 1;
        load();
      };
      th.addEventListener('click', toggle);
      th.addEventListener('keydown', (e) => { if (e.key === 'Enter') toggle(); });
    }
    return th;
  }));
  const body = el('tbody', { id: 'clip-rows' });
  const table = el('table', { class: 'catalogue', id: 'catalogue' }, el('thead', {}, head), body);
  root.replaceChildren(el('div', { class: 'catalogue-page' },
    el('header', { class: 'page-head' }, el('h1', {}, 'Catalogue'),
      el('nav', { class: 'crumbs' }, el('a', { href: '/ui/report' }, 'Storage report'))),
    el('div', { class: 'filter-bar' }, filter, summary, prev, next),
    message, table,
    el('p', { class: 'hint' }, '↑ ↓ move · Enter opens · / filters · ← → pages · click a column to sort')));

  let clips = [];
  let generation = 0;
  let controller = null;

  function writeUrl() {
    const u = new URL(window.location.href);
    for (const [k, v] of Object.entries({ q: state.q, sort: state.sort, page: state.page > 1 ? state.page : '' })) {
      if (v) u.searchParams.set(k, v);
      else u.searchParams.delete(k);
    }
    history.replaceState(null, '', u);
  }

  function go(page) {
    state.page = page;
    load();
  }

  function select(i) {
    const rows = body.rows;
    if (rows.length === 0) return;
    state.selected = Math.max(0, Math.min(rows.length - 1, i));
    for (const r of rows) r.classList.remove('selected');
    rows[state.selected].classList.add('selected');
    rows[state.selected].scrollIntoView({ block: 'nearest' });
  }

  async function load() {
    const mine = ++generation;
    if (controller) controller.abort();
    controller = new AbortController();
    writeUrl();
    const params = new URLSearchParams({ ...parseFilter(state.q), limit: PAGE, offset: (state.page - 1) * PAGE });
    if (state.sort) params.set('sort', state.sort);
    let page;
    try {
      page = await getJson(`/clips?${params}`, { signal: controller.signal });
    } catch (e) {
      if (e.name === 'AbortError' || mine !== generation) return;
      message.textContent = e.message;
      message.classList.add('error');
      return;
    }
    if (mine !== generation) return;
    message.textContent = '';
    message.classList.remove('error');
    clips = page.clips;
    const pages = Math.max(1, Math.ceil(page.total / PAGE));
    if (state.page > pages && page.total > 0) {
      go(pages);
      return;
    }
    strips.cancelPending();
    body.replaceChildren(...clips.map((c, i) => el('tr', {
      dataset: { id: c.id, name: c.name },
      onclick: (e) => { if (!(e.target instanceof HTMLAnchorElement)) select(i); },
      ondblclick: () => { window.location.href = clipHref(c); },
    }, COLUMNS.map((col) => el('td', { class: col.numeric ? 'n' : col.key }, col.cell(c))))));
    if (clips.length === 0) {
      body.append(el('tr', { class: 'empty' }, el('td', { colspan: COLUMNS.length }, 'No clip matches this filter.')));
    }
    const first = page.total === 0 ? 0 : page.offset + 1;
    summary.textContent = `${integer(first)}–${integer(page.offset + clips.length)} of ${integer(page.total)} clips`;
    summary.dataset.total = page.total;
    prev.disabled = state.page <= 1;
    next.disabled = state.page >= pages;
    for (const th of head.children) {
      const key = th.dataset.key;
      th.classList.toggle('sorted', state.sort.replace(/^-/, '') === key);
      th.classList.toggle('descending', state.sort === `-${key}`);
    }
    if (clips.length > 0) select(Math.min(state.selected, clips.length - 1));
    // For the benchmark: the first page is listed and answers keys (docs/web.md).
    mark('mocarc:catalogue-ready');
  }

  let typing = null;
  filter.addEventListener('input', () => {
    clearTimeout(typing);
    typing = setTimeout(() => {
      state.q = filter.value;
      state.page = 1;
      state.selected = 0;
      load();
    }, 120);
  });
  document.addEventListener('keydown', (e) => {
    if (e.target === filter) {
      if (e.key === 'Escape' || e.key === 'ArrowDown' || e.key === 'Enter') {
        e.preventDefault();
        filter.blur();
        select(state.selected);
      }
      return;
    }
    if (e.target instanceof HTMLInputElement) return;
    const actions = {
      '/': () => filter.focus(),
      ArrowDown: () => select(state.selected + 1),
      ArrowUp: () => select(state.selected - 1),
      ArrowRight: () => { if (!next.disabled) go(state.page + 1); },
      ArrowLeft: () => { if (!prev.disabled) go(state.page - 1); },
      Enter: () => { if (clips[state.selected]) window.location.href = clipHref(clips[state.selected]); },
    };
    if (actions[e.key] && !(e.target instanceof HTMLTableCellElement && e.key === 'Enter')) {
      e.preventDefault();
      actions[e.key]();
    }
  });
  return load();
}

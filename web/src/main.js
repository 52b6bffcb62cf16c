// The page's entry: one shell (index.html) for every /ui/ path, routed here by the path.
import './style.css';
import { onTokenNeeded, ApiError, getJson, clipSegment } from './api.js';
import { serverHasNpy } from './frame_source.js';
import { showCatalogue } from './catalogue.js';
import { showReport } from './report.js';
import { el } from './format.js';
import { mark } from './marks.js';

mark('mocarc:app');
const root = document.getElementById('app');

// Asks for an access token in a dialog; resolves with it, or null when cancelled.
function askForToken(reason) {
  return new Promise((resolve) => {
    const input = el('input', { type: 'password', id: 'token-input', autocomplete: 'off', 'aria-label': 'access token' });
    const dialog = el('dialog', { class: 'token-dialog', id: 'token-dialog' },
      el('form', { method: 'dialog' },
        el('h2', {}, 'Access token'),
        el('p', {}, reason, ' It is kept for this tab only (sessionStorage) and sent as a Bearer header.'),
        input,
        el('div', { class: 'buttons' }, el('button', { value: 'cancel' }, 'Cancel'), el('button', { value: 'ok', class: 'primary' }, 'Use token'))));
    dialog.addEventListener('close', () => {
      const value = dialog.returnValue === 'ok' ? input.value.trim() : '';
      dialog.remove();
      resolve(value || null);
    });
    document.body.append(dialog);
    dialog.showModal();
    input.focus();
  });
}

function showError(error, what) {
  const notFound = error instanceof ApiError && error.status === 404;
  document.title = notFound ? 'Not found · mocarc' : 'Error · mocarc';
  root.replaceChildren(el('div', { class: 'error-page', id: 'error', role: 'alert' },
    el('h1', {}, notFound ? `${what} was not found` : `${what} could not be shown`),
    el('p', { class: 'reason' }, error.message),
    el('p', {}, el('a', { href: '/ui/' }, 'Back to the catalogue'))));
}

async function route() {
  onTokenNeeded(askForToken);
  const path = window.location.pathname;
  const params = new URLSearchParams(window.location.search);
  let what = 'This page';
  try {
    if (path === '/ui/' || path === '/ui' || path === '/ui/index.html') {
      what = 'The catalogue';
      await showCatalogue(root);
    } else if (path === '/ui/report') {
      what = 'The report';
      await showReport(root);
    } else if (path.startsWith('/ui/clips/') && path.length > '/ui/clips/'.length) {
      const name = path.slice('/ui/clips/'.length).split('/').map(decodeURIComponent).join('/');
      what = `The clip '${name}'`;
      // three.js comes with the player only, so that the catalogue and the report load less.
      // The clip's record is asked for while that chunk loads (docs/web.md, "Startup").
      const detail = getJson(`/clips/${clipSegment(name)}`);
      detail.catch(() => {});  // awaited (and its error shown) by showPlayer
      serverHasNpy();
      const { showPlayer } = await import('./player.js');
      mark('mocarc:player-module');
      await showPlayer(root, detail, params);
    } else {
      throw new ApiError(404, `no page at ${path} (the pages are /ui/, /ui/clips/{clip} and /ui/report)`, path);
    }
  } catch (error) {
    showError(error, what);
  }
}

route();

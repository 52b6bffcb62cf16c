// Every request the page makes goes through here, so that a token, when the server asks for
// one, is sent with each of them (links and <img> cannot carry an Authorization header).
//
// The token lives in sessionStorage: it is gone when the tab closes, it is never sent by the
// browser on its own (a cookie would be, on every request, which invites cross-site request
// forgery), and it is not shared with other tabs or kept on disk past the session.

const TOKEN_KEY = 'mocarc.token';

export class ApiError extends Error {
  constructor(status, message, url) {
    super(message);
    this.status = status;
    this.url = url;
  }
}

let askToken = null;  // set by the page: () => Promise<string|null>

export function onTokenNeeded(ask) {
  askToken = ask;
}

export function token() {
  return sessionStorage.getItem(TOKEN_KEY);
}

export function forgetToken() {
  sessionStorage.removeItem(TOKEN_KEY);
}

async function send(url, options = {}) {
  for (let attempt = 0; ; ++attempt) {
    const headers = new Headers(options.headers || {});
    const t = token();
    if (t) headers.set('Authorization', `Bearer ${t}`);
    const response = await fetch(url, { ...options, headers });
    if ((response.status === 401 || response.status === 403) && askToken && attempt < 3) {
      const reason = response.status === 401 ? 'This server needs an access token.'
                                             : 'This token may not read the archive.';
      const entered = await askToken(reason);
      if (entered) {
        sessionStorage.setItem(TOKEN_KEY, entered);
        continue;
      }
    }
    if (!response.ok) {
      let message = `${response.status} ${response.statusText}`;
      try {
        const body = await response.json();
        if (body && body.error) message = body.error;
      } catch (_) { /* not JSON */ }
      throw new ApiError(response.status, message, url);
    }
    return response;
  }
}

export async function getJson(url, options) {
  const response = await send(url, options);
  return response.json();
}

export async function getResponse(url, options) {
  return send(url, options);
}

// Downloads go through fetch (so that the token is sent) into a Blob the browser saves.
export async function download(url, filename) {
  const response = await send(url);
  const blob = await response.blob();
  const href = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = href;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(href), 10000);
}

// A clip (id or name) as one path segment: its '/' are sent as %2F, which the API reads as part
// of the name, so that a name ending in /frames is still a clip.
export function clipSegment(idOrName) {
  return encodeURIComponent(String(idOrName));
}

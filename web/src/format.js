// Number formatting shared by the pages. Exact figures (bytes, counts) keep every digit, with
// thin separators, so that what the page shows is what the API answered.

export function integer(n) {
  return Number(n).toLocaleString('en-US');
}

export function bytes(n) {
  const v = Number(n);
  if (v < 1024) return `${v} B`;
  const units = ['KiB', 'MiB', 'GiB', 'TiB'];
  let x = v / 1024;
  let u = 0;
  while (x >= 1024 && u < units.length - 1) {
    x /= 1024;
    u += 1;
  }
  return `${x.toFixed(x < 10 ? 2 : x < 100 ? 1 : 0)} ${units[u]}`;
}

export function ratio(r) {
  const v = Number(r);
  if (!Number.isFinite(v) || v <= 0) return '–';
  return `1:${v >= 100 ? v.toFixed(0) : v.toFixed(1)}`;
}

export function fixed(v, digits = 3) {
  const x = Number(v);
  return Number.isFinite(x) ? x.toFixed(digits) : '–';
}

export function seconds(s) {
  const v = Number(s);
  if (!Number.isFinite(v)) return '–';
  if (v < 60) return `${v.toFixed(v < 10 ? 2 : 1)} s`;
  const m = Math.floor(v / 60);
  return `${m}:${(v - 60 * m).toFixed(1).padStart(4, '0')}`;
}

export function target(clip) {
  const kind = clip.error_target_kind || '';
  const value = Number(clip.error_target);
  if (kind.startsWith('tol')) return `≤ ${fixed(value, 4)} ${clip.units || 'units'}`;
  if (kind.startsWith('dist')) return `d ≤ ${fixed(value, 2)}`;
  return kind ? `${kind} ${value}` : '–';
}

// An element with children: el('td', { class: 'n' }, 'text', child).
export function el(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key === 'dataset') Object.assign(node.dataset, value);
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? '' : value);
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

export function clipHref(clip) {
  return `/ui/clips/${encodeURIComponent(String(clip.id))}`;
}

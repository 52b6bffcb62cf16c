// Small SVG charts of our own: horizontal bars with labels and exact values, and histograms.
const SVG = 'http://www.w3.org/2000/svg';

function svg(tag, attributes = {}, ...children) {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attributes)) node.setAttribute(k, String(v));
  for (const c of children) node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return node;
}

// rows: [{ label, value, text, href }]; bars scale to the largest value.
export function barChart(rows, { width = 560, rowHeight = 22, labelWidth = 130, valueWidth = 150 } = {}) {
  const height = rows.length * rowHeight + 4;
  const max = Math.max(1e-12, ...rows.map((r) => r.value));
  const barSpace = width - labelWidth - valueWidth - 8;
  const root = svg('svg', { class: 'chart bar-chart', viewBox: `0 0 ${width} ${height}`, width, height, role: 'img' });
  rows.forEach((r, i) => {
    const y = i * rowHeight + 2;
    const w = Math.max(r.value > 0 ? 1 : 0, (barSpace * r.value) / max);
    const label = svg('text', { x: labelWidth - 6, y: y + rowHeight * 0.68, 'text-anchor': 'end', class: 'label' }, r.label);
    root.append(svg('g', { class: 'bar-row' },
      svg('title', {}, `${r.label}: ${r.text}`),
      r.href ? svg('a', { href: r.href }, label) : label,
      svg('rect', { x: labelWidth, y: y + 3, width: w, height: rowHeight - 7, rx: 2, class: `bar bar-${i % 6}` }),
      svg('text', { x: labelWidth + w + 6, y: y + rowHeight * 0.68, class: 'value' }, r.text)));
  });
  return root;
}

// bins: [{ label, count }]; vertical bars with the count over each.
export function histogram(bins, { width = 560, height = 180, xLabel = '' } = {}) {
  const pad = { left: 34, right: 8, top: 16, bottom: 34 };
  const max = Math.max(1, ...bins.map((b) => b.count));
  const bw = (width - pad.left - pad.right) / Math.max(1, bins.length);
  const ih = height - pad.top - pad.bottom;
  const root = svg('svg', { class: 'chart histogram', viewBox: `0 0 ${width} ${height}`, width, height, role: 'img' });
  root.append(svg('line', { x1: pad.left, x2: width - pad.right, y1: pad.top + ih, y2: pad.top + ih, class: 'axis' }));
  bins.forEach((b, i) => {
    const h = (ih * b.count) / max;
    const x = pad.left + i * bw;
    root.append(svg('g', { class: 'bin' },
      svg('title', {}, `${b.label}: ${b.count} clips`),
      svg('rect', { x: x + 1, y: pad.top + ih - h, width: Math.max(1, bw - 2), height: h, class: `bar ${b.className || ''}` }),
      b.count > 0 ? svg('text', { x: x + bw / 2, y: pad.top + ih - h - 3, 'text-anchor': 'middle', class: 'count' }, b.count) : '',
      svg('text', { x: x + bw / 2, y: pad.top + ih + 13, 'text-anchor': 'middle', class: 'tick' }, b.label)));
  });
  root.append(svg('text', { x: pad.left + (width - pad.left - pad.right) / 2, y: height - 3, 'text-anchor': 'middle', class: 'axis-label' }, xLabel));
  root.append(svg('text', { x: 4, y: pad.top - 4, class: 'axis-label' }, 'clips'));
  return root;
}

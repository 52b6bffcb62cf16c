// Where the player's frames come from: the only module that knows the API's range formats.
// A source answers ranges of global positions (joints, then End Sites, x y z each, in source
// units) as one Float32Array per range. It asks for binary positions
// (`format=npy&values=positions`) where /health lists `npy` among its frame formats, else the
// JSON ranges (which carry the positions of every frame beside its channels). Asking /health
// first, rather than trying npy and falling back on a 400, keeps the console free of errors.
import { getJson, getResponse, clipSegment } from './api.js';

let npyAnswered = null;  // null: not asked yet; then whether this server answers npy positions
let asking = null;

export async function serverHasNpy() {
  if (!asking) {
    asking = getJson('/health')
      .then((health) => Array.isArray(health.frame_formats) && health.frame_formats.includes('npy'))
      .catch(() => false)
      .then((answer) => {
        npyAnswered = answer;
        return answer;
      });
  }
  return asking;
}

// Parses a NumPy .npy (format 1.0 or 2.0) float32 array; returns { shape, data }.
export function parseNpy(buffer) {
  const bytes = new Uint8Array(buffer);
  const magic = [0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59];
  if (bytes.length < 10 || magic.some((b, i) => bytes[i] !== b)) throw new Error('not an .npy file');
  const major = bytes[6];
  const view = new DataView(buffer);
  const headerLength = major >= 2 ? view.getUint32(8, true) : view.getUint16(8, true);
  const headerStart = major >= 2 ? 12 : 10;
  const header = new TextDecoder('latin1').decode(bytes.subarray(headerStart, headerStart + headerLength));
  if (!/'descr':\s*'<f4'/.test(header)) throw new Error(`.npy dtype is not little-endian float32: ${header}`);
  if (/'fortran_order':\s*True/.test(header)) throw new Error('.npy in Fortran order');
  const shapeText = /'shape':\s*\(([^)]*)\)/.exec(header);
  if (!shapeText) throw new Error('.npy header has no shape');
  const shape = shapeText[1].split(',').map((s) => s.trim()).filter(Boolean).map(Number);
  const offset = headerStart + headerLength;
  const count = shape.reduce((a, b) => a * b, 1);
  // Copied so that the array is aligned whatever the header's length.
  const data = new Float32Array(buffer.slice(offset, offset + 4 * count));
  return { shape, data };
}

// The bones to draw: for each point (joints, then End Sites in joint order) its parent point
// (-1 for a root), from the skeleton a JSON range carries.
export function skeletonPoints(skeleton) {
  const joints = skeleton.joints;
  const parents = joints.map((j) => j.parent);
  const names = joints.map((j) => j.name);
  joints.forEach((j, i) => {
    if (j.end_site) {
      parents.push(i);
      names.push(`${j.name} end`);
    }
  });
  return { parents, names };
}

// The positions of a JSON range's frames, flat.
function positionsOf(doc, points) {
  const out = new Float32Array(doc.frames.length * points * 3);
  let k = 0;
  for (const frame of doc.frames) {
    for (const p of frame.positions) {
      out[k++] = p[0];
      out[k++] = p[1];
      out[k++] = p[2];
    }
  }
  return out;
}

export class FrameSource {
  // clip: the record of /clips/{clip} (id, frames, frame_time_s ...).
  constructor(clip) {
    this.clip = clip;
    this.base = `/clips/${clipSegment(clip.id)}/frames`;
    this.points = 0;
    this.parents = [];
    this.names = [];
    this.bytesFetched = 0;
    this.framesFetched = 0;
  }

  // Reads the skeleton from the JSON range of the first `frames` frames, once; keeps their
  // positions as `firstRange` ({ from, to, data }), so that playing starts without another
  // request.
  async open(frames = 1) {
    const to = Math.min(Math.max(1, frames), this.clip.frames);
    const response = await getResponse(`${this.base}?from=0&to=${to}&format=json`);
    const text = await response.text();
    const doc = JSON.parse(text);
    const { parents, names } = skeletonPoints(doc.skeleton);
    this.parents = parents;
    this.names = names;
    this.points = parents.length;
    this.bytesFetched += text.length;
    this.framesFetched += to;
    this.firstRange = { from: 0, to, data: positionsOf(doc, this.points) };
    return this;
  }

  // Positions of frames [from, to): a Float32Array of (to - from) x points x 3. `signal` aborts.
  async range(from, to, signal) {
    if (await serverHasNpy()) {
      const response = await getResponse(`${this.base}?from=${from}&to=${to}&format=npy&values=positions`, { signal });
      const buffer = await response.arrayBuffer();
      const { shape, data } = parseNpy(buffer);
      if (data.length !== (to - from) * this.points * 3) {
        throw new Error(`an npy range of shape (${shape}) for ${to - from} frames of ${this.points} points`);
      }
      this.bytesFetched += buffer.byteLength;
      this.framesFetched += to - from;
      return data;
    }
    const response = await getResponse(`${this.base}?from=${from}&to=${to}&format=json`, { signal });
    const text = await response.text();
    this.bytesFetched += text.length;
    this.framesFetched += to - from;
    return positionsOf(JSON.parse(text), this.points);
  }

  // The URL of the current range in an export format, for downloads.
  exportUrl(from, to, format) {
    return `${this.base}?from=${from}&to=${to}&format=${format}`;
  }
}

// Which transport the last ranges came in: "npy", "json" or "" before the first.
export function transport() {
  return npyAnswered === null ? '' : npyAnswered ? 'npy' : 'json';
}

// A few poses of a clip for a preview: { parents, poses: [Float32Array points x 3] }, one
// single-frame range each (the JSON range carries the skeleton with it).
export async function posesAt(clip, frames, signal) {
  let parents = null;
  const poses = [];
  for (const f of frames) {
    const doc = await getJson(`/clips/${clipSegment(clip.id)}/frames?from=${f}&to=${f + 1}&format=json`, { signal });
    if (!parents) parents = skeletonPoints(doc.skeleton).parents;
    const flat = new Float32Array(doc.frames[0].positions.length * 3);
    doc.frames[0].positions.forEach((p, i) => flat.set(p, 3 * i));
    poses.push(flat);
  }
  return { parents, poses };
}

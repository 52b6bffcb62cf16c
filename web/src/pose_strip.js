// A clip's preview in the catalogue: a few poses spread over the clip, drawn side by side as
// stick figures, on a small canvas. Previews load only for rows on screen,
// a few at a time, so that a page of the catalogue is usable before they arrive.
import { posesAt } from './frame_source.js';

const POSES = 4;
const queue = [];
let running = 0;
const CONCURRENCY = 2;

function pump() {
  while (running < CONCURRENCY && queue.length > 0) {
    const job = queue.shift();
    if (job.cancelled) continue;
    running += 1;
    job.run().finally(() => {
      running -= 1;
      pump();
    });
  }
}

export function cancelPending() {
  for (const job of queue) job.cancelled = true;
  queue.length = 0;
}

export function draw(canvas, parents, poses) {
  const ctx = canvas.getContext('2d');
  const w = canvas.width;
  const h = canvas.height;
  ctx.clearRect(0, 0, w, h);
  // Seen along z: x across, y up, each pose centred on its root, all at one height scale.
  let lo = Infinity;
  let hi = -Infinity;
  for (const pose of poses) {
    for (let i = 1; i < pose.length; i += 3) {
      lo = Math.min(lo, pose[i]);
      hi = Math.max(hi, pose[i]);
    }
  }
  const height = Math.max(1e-6, hi - lo);
  const cell = w / poses.length;
  const k = (h - 6) / height;
  ctx.lineWidth = 1.4;
  ctx.lineCap = 'round';
  ctx.strokeStyle = getComputedStyle(canvas).color || '#345';
  poses.forEach((pose, n) => {
    const cx = cell * (n + 0.5);
    const rootX = pose[0];
    ctx.beginPath();
    for (let i = 0; i < parents.length; ++i) {
      const p = parents[i];
      if (p < 0) continue;
      ctx.moveTo(cx + (pose[3 * p] - rootX) * k, h - 3 - (pose[3 * p + 1] - lo) * k);
      ctx.lineTo(cx + (pose[3 * i] - rootX) * k, h - 3 - (pose[3 * i + 1] - lo) * k);
    }
    ctx.stroke();
  });
}

const cache = new Map();  // clip id -> { parents, poses }

// Draws the clip's strip into the canvas when the canvas comes on screen.
export function attach(canvas, clip) {
  const frames = [];
  for (let i = 0; i < POSES; ++i) frames.push(Math.floor(((i + 0.5) * clip.frames) / POSES));
  const job = {
    cancelled: false,
    run: async () => {
      try {
        let strip = cache.get(clip.id);
        if (!strip) {
          strip = await posesAt(clip, frames);
          cache.set(clip.id, strip);
        }
        if (!job.cancelled) draw(canvas, strip.parents, strip.poses);
      } catch (_) {
        canvas.title = 'no preview';
      }
    },
  };
  if (cache.has(clip.id)) {
    job.run();
    return;
  }
  const observer = new IntersectionObserver((entries) => {
    if (entries.some((e) => e.isIntersecting)) {
      observer.disconnect();
      queue.push(job);
      pump();
    }
  });
  observer.observe(canvas);
}

// The player's timeline: the clip's segments as bands, the frames held in the cache, the loop
// range, and the playhead. Dragging scrubs; shift-dragging selects the loop range.
import { el } from './format.js';

export class Timeline {
  constructor({ frames, onScrub, onLoopRange }) {
    this.frames = Math.max(1, frames);
    this.onScrub = onScrub;
    this.onLoopRange = onLoopRange;
    this.segmentsLayer = el('div', { class: 'tl-segments' });
    this.heldLayer = el('div', { class: 'tl-held' });
    this.loopBand = el('div', { class: 'tl-loop' });
    this.head = el('div', { class: 'tl-head' });
    this.track = el('div', { class: 'tl-track', role: 'slider', 'aria-label': 'timeline', tabindex: '-1' },
      this.segmentsLayer, this.heldLayer, this.loopBand, this.head);
    this.element = el('div', { class: 'timeline' }, this.track);
    this.track.addEventListener('pointerdown', (e) => this.pointerDown(e));
  }

  frameAt(clientX) {
    const box = this.track.getBoundingClientRect();
    const x = Math.min(1, Math.max(0, (clientX - box.left) / Math.max(1, box.width)));
    return Math.min(this.frames - 1, Math.floor(x * this.frames));
  }

  pointerDown(e) {
    e.preventDefault();
    this.track.setPointerCapture(e.pointerId);
    const start = this.frameAt(e.clientX);
    const selecting = e.shiftKey;
    const move = (ev) => {
      const f = this.frameAt(ev.clientX);
      if (selecting) this.onLoopRange(Math.min(start, f), Math.max(start, f) + 1);
      else this.onScrub(f);
    };
    const up = () => {
      this.track.removeEventListener('pointermove', move);
      this.track.removeEventListener('pointerup', up);
    };
    this.track.addEventListener('pointermove', move);
    this.track.addEventListener('pointerup', up);
    move(e);
  }

  left(frame) {
    return `${(100 * frame) / this.frames}%`;
  }

  setSegments(segments) {
    this.segmentsLayer.replaceChildren(...segments.map((s, i) => {
      const band = el('div', {
        class: `tl-segment tl-segment-${i % 2}`,
        title: `segment ${i + 1}: frames ${s.first_frame}–${s.first_frame + s.frame_count - 1}` +
          (s.model ? `, model ${s.model.id} (${s.model.components} geodesics, ${s.model.clips} clips)` : '') +
          (s.variant ? `, ${s.variant}` : ''),
      });
      band.style.left = this.left(s.first_frame);
      band.style.width = this.left(s.frame_count);
      return band;
    }));
  }

  setHeld(ranges) {
    this.heldLayer.replaceChildren(...ranges.map(([a, b]) => {
      const band = el('div', { class: 'tl-held-range' });
      band.style.left = this.left(a);
      band.style.width = this.left(b - a);
      return band;
    }));
  }

  setLoop(from, to, on) {
    this.loopBand.hidden = !on;
    this.loopBand.style.left = this.left(from);
    this.loopBand.style.width = this.left(to - from);
  }

  setHead(frame) {
    this.head.style.left = this.left(frame + 0.5);
  }
}

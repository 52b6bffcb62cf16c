// A bounded cache of a clip's positions in chunks of frames, filled ahead of the playhead.
// The player asks for the chunk it shows and the next ~1 s; chunks far from the playhead are
// evicted, so that however long the clip, at most `maxChunks` chunks are held or fetched.

export class FrameStream {
  constructor(source, { chunkFrames, aheadFrames, maxChunks = 12, concurrency = 2 } = {}) {
    const fps = source.clip.frame_time_s > 0 ? 1 / source.clip.frame_time_s : 30;
    this.source = source;
    this.frames = source.clip.frames;
    this.chunkFrames = chunkFrames || FrameStream.chunkFramesFor(source.clip);
    this.aheadFrames = aheadFrames || Math.round(fps * 1.0);
    this.maxChunks = Math.max(4, maxChunks);
    this.concurrency = concurrency;
    this.chunks = new Map();  // chunk index -> { data, promise, controller, used }
    this.inFlight = 0;
    this.wanted = [];
    this.listeners = new Set();
    this.stride = source.points * 3;
    this.peakChunks = 0;
    this.failedAt = new Map();  // chunk index -> when its last request failed
    this.lastError = null;
    // The range the source read when it opened, when it is a whole first chunk.
    const first = source.firstRange;
    if (first && first.from === 0 && first.to === Math.min(this.frames, this.chunkFrames)) {
      this.chunks.set(0, { data: first.data, promise: null, controller: null, used: performance.now() });
    }
  }

  // The frames per chunk this stream would choose for a clip (for FrameSource.open).
  static chunkFramesFor(clip) {
    const fps = clip.frame_time_s > 0 ? 1 / clip.frame_time_s : 30;
    return Math.max(8, Math.round(fps / 2));
  }

  onChunk(listener) {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  chunkOf(frame) {
    return Math.floor(frame / this.chunkFrames);
  }

  // Frame `frame`'s positions (a view into its chunk), or null while it is not here.
  frame(frame) {
    const entry = this.chunks.get(this.chunkOf(frame));
    if (!entry || !entry.data) return null;
    entry.used = performance.now();
    const offset = (frame - this.chunkOf(frame) * this.chunkFrames) * this.stride;
    return entry.data.subarray(offset, offset + this.stride);
  }

  has(frame) {
    const entry = this.chunks.get(this.chunkOf(frame));
    return !!(entry && entry.data);
  }

  // Which chunks are held, as [first, end) frame ranges (for the timeline).
  heldRanges() {
    const out = [];
    for (const [index, entry] of this.chunks) {
      if (!entry.data) continue;
      const first = index * this.chunkFrames;
      out.push([first, Math.min(this.frames, first + this.chunkFrames)]);
    }
    return out;
  }

  // Wants the chunk of `frame` and those covering the next aheadFrames (wrapping inside
  // [loopFrom, loopTo) when looping), nearest first; drops what is neither wanted nor near.
  want(frame, { loopFrom = 0, loopTo = this.frames, loop = false, ahead = this.aheadFrames } = {}) {
    const order = [];
    const seen = new Set();
    const add = (f) => {
      const c = this.chunkOf(f);
      if (!seen.has(c)) {
        seen.add(c);
        order.push(c);
      }
    };
    for (let f = frame; f <= frame + ahead; f += this.chunkFrames) {
      let g = f;
      if (loop && g >= loopTo) g = loopFrom + ((g - loopFrom) % Math.max(1, loopTo - loopFrom));
      if (g >= 0 && g < this.frames) add(g);
    }
    add(Math.min(this.frames - 1, frame + ahead));
    this.wanted = order;
    this.evict(frame, seen);
    this.pump();
  }

  // Resolves with the positions of `frame` once its chunk is here.
  async get(frame) {
    const c = this.chunkOf(frame);
    if (!this.chunks.has(c)) {
      this.wanted = [c, ...this.wanted.filter((w) => w !== c)];
      this.pump();
    }
    const entry = this.chunks.get(c);
    if (entry && entry.promise) await entry.promise;
    const data = this.frame(frame);
    if (!data) throw new Error(`frame ${frame} could not be loaded`);
    return data;
  }

  evict(frame, keep) {
    if (this.chunks.size < this.maxChunks) return;
    const here = this.chunkOf(frame);
    const candidates = [...this.chunks.keys()].filter((c) => !keep.has(c));
    candidates.sort((a, b) => Math.abs(b - here) - Math.abs(a - here));
    for (const c of candidates) {
      if (this.chunks.size < this.maxChunks) break;
      const entry = this.chunks.get(c);
      if (entry.controller && !entry.data) entry.controller.abort();
      this.chunks.delete(c);
    }
  }

  pump() {
    while (this.inFlight < this.concurrency && this.wanted.length > 0) {
      const c = this.wanted.shift();
      if (this.chunks.has(c)) continue;
      // A chunk whose request failed is asked for again a second later, not on every frame.
      if (performance.now() - (this.failedAt.get(c) ?? -Infinity) < 1000) continue;
      if (this.chunks.size >= this.maxChunks) this.evict(c * this.chunkFrames, new Set([c, ...this.wanted]));
      if (this.chunks.size >= this.maxChunks) break;
      this.fetchChunk(c);
    }
  }

  fetchChunk(c) {
    const from = c * this.chunkFrames;
    const to = Math.min(this.frames, from + this.chunkFrames);
    const controller = new AbortController();
    const entry = { data: null, promise: null, controller, used: performance.now() };
    this.inFlight += 1;
    entry.promise = this.source
      .range(from, to, controller.signal)
      .then((data) => {
        entry.data = data;
        entry.controller = null;
        this.failedAt.delete(c);
        for (const listener of this.listeners) listener(c);
      })
      .catch((error) => {
        if (this.chunks.get(c) === entry) this.chunks.delete(c);
        if (error.name === 'AbortError') return;
        this.failedAt.set(c, performance.now());
        this.lastError = error;
        throw error;
      })
      .finally(() => {
        this.inFlight -= 1;
        this.pump();
      });
    entry.promise.catch(() => {});  // a failed chunk is reported by get() or retried by want()
    this.chunks.set(c, entry);
    this.peakChunks = Math.max(this.peakChunks, this.chunks.size);
  }
}

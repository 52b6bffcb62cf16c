// The player page (/ui/clips/{clip}): the clip in 3D, its transport and timeline, the panel of
// its record, segments, models and bytes, downloads of the current range, clips whose motion is
// like the current range (GET /search), and a second clip beside it or over it as a ghost on
// the same timeline.
import { getJson, download, clipSegment } from './api.js';
import { FrameSource, serverHasNpy, transport } from './frame_source.js';
import { FrameStream } from './frame_stream.js';
import { SkeletonView, metresPerUnit } from './skeleton_view.js';
import { Timeline } from './timeline.js';
import { mark } from './marks.js';
import { el, integer, bytes, ratio, fixed, seconds, target, clipHref } from './format.js';

const SPEEDS = [0.25, 0.5, 1, 1.5, 2, 4];

// One clip on the shared timeline: its record, frames and figure.
class Track {
  constructor(detail) {
    this.detail = detail;
    this.frames = detail.frames;
    this.frameTime = detail.frame_time_s > 0 ? detail.frame_time_s : 1 / 30;
    this.source = new FrameSource(detail);
    this.stream = null;
    this.figure = -1;
    this.drawnFrame = -1;
    this.drawnPositions = null;
    this.offset = 0;  // where its frame 0 is on the shared timeline, in seconds
  }

  async open() {
    await this.source.open(FrameStream.chunkFramesFor(this.detail));
    this.stream = new FrameStream(this.source);
  }

  frameAtTime(t) {
    return Math.max(0, Math.min(this.frames - 1, Math.floor((t - this.offset) / this.frameTime + 1e-6)));
  }
}

// `align=A:B` of the URL: the main clip's frame A plays with the second clip's frame B.
function parseAlign(text) {
  const parts = String(text || '').split(':').map(Number);
  if (parts.length !== 2 || !parts.every((n) => Number.isInteger(n) && n >= 0)) return null;
  return { at: parts[0], from: parts[1] };
}

// detail: a promise of the clip's record (/clips/{clip}), asked for by the caller while this
// module loaded. The first frames are asked for while the page and its 3D view are built,
// rather than after (docs/web.md, "Startup").
export async function showPlayer(root, detail, params) {
  const formats = serverHasNpy();  // asked beside the clip's record, not after it
  const record = await detail;
  mark('mocarc:record');
  document.title = `${record.name} · mocarc`;
  const main = new Track(record);
  const opening = main.open();
  opening.catch(() => {});  // awaited below, after the view is ready
  const page = new PlayerPage(root, main, params);
  mark('mocarc:view-ready');
  await opening;
  mark('mocarc:first-frames');
  await formats;
  await page.start();
  return page;
}

class PlayerPage {
  constructor(root, main, params) {
    this.root = root;
    this.main = main;
    this.params = params;
    this.tracks = [main];
    this.time = 0;  // seconds on the shared timeline (the main clip's)
    this.playing = false;
    this.speed = 1;
    this.loop = false;
    this.loopFrom = 0;
    this.loopTo = main.frames;
    this.compareMode = params.get('mode') === 'side' ? 'side' : 'ghost';
    this.stats = { painted: 0, jsMs: 0, jsMaxMs: 0, samples: [] };
    this.lastTick = 0;
    this.buffering = false;
    this.build();
  }

  build() {
    const d = this.main.detail;
    this.viewport = el('div', { class: 'viewport', id: 'viewport' });
    this.status = el('div', { class: 'viewport-status', 'aria-live': 'polite' });
    this.viewport.append(this.status);
    this.playButton = el('button', { class: 'play', id: 'play', title: 'play / pause (space)', onclick: () => this.toggle() }, 'Play');
    const step = (n) => () => { this.pause(); this.seekFrame(this.currentFrame() + n); };
    this.counter = el('span', { class: 'counter', id: 'frame-counter' });
    this.timeText = el('span', { class: 'time', id: 'time' });
    this.speedSelect = el('select', { id: 'speed', title: 'speed', onchange: () => { this.speed = Number(this.speedSelect.value); } },
      SPEEDS.map((s) => el('option', { value: s, selected: s === 1 }, `${s}×`)));
    this.loopBox = el('input', { type: 'checkbox', id: 'loop', onchange: () => this.setLoop(this.loopFrom, this.loopTo, this.loopBox.checked) });
    this.loopText = el('span', { class: 'loop-range', id: 'loop-range' });
    this.timeline = new Timeline({
      frames: this.main.frames,
      onScrub: (f) => this.seekFrame(f),
      onLoopRange: (a, b) => this.setLoop(a, b, true),
    });
    this.timeline.setSegments(d.segments || []);
    const transportBar = el('div', { class: 'transport' },
      el('button', { title: 'first frame (Home)', onclick: () => { this.pause(); this.seekFrame(this.loop ? this.loopFrom : 0); } }, '|◀'),
      el('button', { id: 'step-back', title: 'previous frame (←)', onclick: step(-1) }, '◀'),
      this.playButton,
      el('button', { id: 'step-forward', title: 'next frame (→)', onclick: step(1) }, '▶'),
      this.counter, this.timeText,
      el('label', { class: 'speed' }, 'speed ', this.speedSelect),
      el('label', { class: 'loop', title: 'loop over the selected range (shift-drag on the timeline, or [ and ])' }, this.loopBox, ' loop '),
      el('button', { title: 'loop from here ([)', onclick: () => this.setLoop(this.currentFrame(), Math.max(this.currentFrame() + 1, this.loopTo), true) }, '['),
      el('button', { title: 'loop up to here (])', onclick: () => this.setLoop(Math.min(this.loopFrom, this.currentFrame()), this.currentFrame() + 1, true) }, ']'),
      this.loopText);
    this.downloads = el('div', { class: 'downloads' }, el('span', { class: 'label' }, 'Download the range '),
      ...['bvh', 'csv', 'json', 'npy'].map((f) => el('button', { class: `dl dl-${f}`, dataset: { format: f }, onclick: () => this.download(f) }, f.toUpperCase())));
    this.compareInput = el('input', { id: 'compare-clip', list: 'compare-names', placeholder: 'another clip', value: this.params.get('with') || '' });
    this.compareList = el('datalist', { id: 'compare-names' });
    this.compareSelect = el('select', { id: 'compare-mode', onchange: () => this.setCompareMode(this.compareSelect.value) },
      el('option', { value: 'ghost', selected: this.compareMode === 'ghost' }, 'as a ghost'),
      el('option', { value: 'side', selected: this.compareMode === 'side' }, 'side by side'));
    this.compareButton = el('button', { id: 'compare-go', onclick: () => this.compareWith(this.compareInput.value.trim()) }, 'Compare');
    this.compareMessage = el('span', { class: 'message', id: 'compare-message' });
    const compare = el('div', { class: 'compare' }, el('span', { class: 'label' }, 'Compare with '),
      this.compareInput, this.compareList, this.compareSelect, this.compareButton, this.compareMessage);
    this.similarButton = el('button', { id: 'find-similar', title: 'clips whose motion is like the range (the loop range when looping, else the whole clip)', onclick: () => this.findSimilar() }, 'Find similar');
    this.similarStatus = el('span', { class: 'message', id: 'similar-status', 'aria-live': 'polite' });
    this.similarList = el('ol', { class: 'similar-results', id: 'similar-results', hidden: true });
    const similar = el('div', { class: 'similar' }, el('div', { class: 'similar-bar' }, this.similarButton, this.similarStatus), this.similarList);
    this.panel = el('aside', { class: 'side-panel', id: 'side-panel' });
    const stage = el('section', { class: 'stage' }, this.viewport, this.timeline.element, transportBar,
      el('div', { class: 'tools' }, this.downloads, compare), similar);
    this.root.replaceChildren(el('div', { class: 'player' },
      el('header', { class: 'page-head' },
        el('nav', { class: 'crumbs' }, el('a', { href: '/ui/' }, 'Catalogue'), ' / ', el('span', {}, d.collection), ' / '),
        el('h1', { id: 'clip-title' }, d.name)),
      el('div', { class: 'player-body' }, stage, this.panel)));
    this.renderPanel();
    this.view = new SkeletonView(this.viewport);
  }

  async start() {
    const first = await this.main.stream.get(0);
    this.scale = metresPerUnit(first, this.main.source.points);
    this.main.figure = this.view.addFigure(this.main.source.parents, { color: 0x2f6fb0, scale: this.scale });
    this.view.setOrigin(this.main.figure, first);
    const from = Number(this.params.get('from'));
    const to = Number(this.params.get('to'));
    if (Number.isInteger(from) && Number.isInteger(to) && this.params.has('from') && to > from) {
      this.setLoop(Math.max(0, from), Math.min(this.main.frames, to), this.params.get('loop') === '1');
    }
    this.setLoop(this.loopFrom, this.loopTo, this.loop);
    const startFrame = Number(this.params.get('frame')) || 0;
    this.time = Math.min(this.main.frames - 1, Math.max(0, startFrame)) * this.main.frameTime;
    this.main.stream.onChunk(() => this.timeline.setHeld(this.main.stream.heldRanges()));
    this.installKeys();
    this.installDebugHook();
    if (this.params.get('with')) this.compareWith(this.params.get('with'), parseAlign(this.params.get('align')));
    this.updateNpyButton();
    this.frameLoop = this.frameLoop.bind(this);
    requestAnimationFrame(this.frameLoop);
    if (this.params.get('autoplay') !== '0') this.play();
    setTimeout(() => this.loadPanel(), 100);
  }

  currentFrame() {
    return this.main.frameAtTime(this.time);
  }

  // The frame loop: advance the clock (unless a frame is not here yet), draw what changed.
  frameLoop(now) {
    const start = performance.now();
    const dt = this.lastTick ? Math.min(0.25, (now - this.lastTick) / 1000) : 0;
    this.lastTick = now;
    if (this.playing) {
      const next = this.time + dt * this.speed;
      const nextFrame = this.main.frameAtTime(next);
      if (!this.main.stream.has(nextFrame)) {
        this.setBuffering(true);
      } else {
        this.setBuffering(false);
        this.time = next;
        const end = (this.loop ? this.loopTo : this.main.frames) * this.main.frameTime;
        const begin = (this.loop ? this.loopFrom : 0) * this.main.frameTime;
        if (this.time >= end - 1e-9) {
          if (this.loop) this.time = begin + ((this.time - begin) % Math.max(1e-9, end - begin));
          else {
            this.time = (this.main.frames - 1) * this.main.frameTime;
            this.pause();
          }
        }
      }
    }
    this.posedWhilePlaying = false;
    this.draw();
    const painted = this.view.render();
    // For the benchmark: the first pose drawn while playing, once the GPU has drawn it.
    if (painted && this.posedWhilePlaying && !this.playingMarked) {
      this.playingMarked = true;
      this.view.whenDrawn().then(() => mark('mocarc:playing'));
    }
    const jsMs = performance.now() - start;
    if (painted && this.playing) {
      this.stats.painted += 1;
      this.stats.jsMs += jsMs;
      this.stats.jsMaxMs = Math.max(this.stats.jsMaxMs, jsMs);
    }
    requestAnimationFrame(this.frameLoop);
  }

  // Draws each track's frame at the current time where it is held, and asks for what is ahead.
  draw() {
    for (const track of this.tracks) {
      if (!track.stream || track.figure < 0) continue;
      const frame = track.frameAtTime(this.time);
      const loop = track === this.main && this.loop;
      track.stream.want(frame, { loop, loopFrom: this.loopFrom, loopTo: this.loopTo, ahead: Math.round(Math.max(1, this.speed) / track.frameTime) });
      if (frame === track.drawnFrame) continue;
      const positions = track.stream.frame(frame);
      if (!positions) continue;
      this.view.setPose(track.figure, positions);
      track.drawnFrame = frame;
      track.drawnPositions = positions;
      this.posedWhilePlaying = this.playing;
    }
    const f = this.currentFrame();
    if (f !== this.shownFrame) {
      this.shownFrame = f;
      this.counter.textContent = `frame ${f} / ${this.main.frames}`;
      this.timeText.textContent = `${(f * this.main.frameTime).toFixed(3)} s / ${(this.main.frames * this.main.frameTime).toFixed(2)} s`;
      this.timeline.setHead(f);
    }
  }

  setBuffering(on) {
    const error = this.main.stream.lastError;
    const text = on ? (error ? `cannot load frames: ${error.message}` : 'loading frames…') : '';
    if (on === this.buffering && this.status.textContent === text) return;
    this.buffering = on;
    this.status.textContent = text;
  }

  play() {
    if (this.currentFrame() >= this.main.frames - 1 && !this.loop) this.time = 0;
    this.playing = true;
    this.playButton.textContent = 'Pause';
    this.playButton.classList.add('playing');
  }

  pause() {
    this.playing = false;
    this.playButton.textContent = 'Play';
    this.playButton.classList.remove('playing');
  }

  toggle() {
    if (this.playing) this.pause();
    else this.play();
  }

  seekFrame(frame) {
    const f = Math.max(0, Math.min(this.main.frames - 1, Math.round(frame)));
    this.time = f * this.main.frameTime;
    this.draw();
  }

  setLoop(from, to, on) {
    this.loopFrom = Math.max(0, Math.min(from, this.main.frames - 1));
    this.loopTo = Math.max(this.loopFrom + 1, Math.min(to, this.main.frames));
    this.loop = on;
    this.loopBox.checked = on;
    this.timeline.setLoop(this.loopFrom, this.loopTo, on);
    this.loopText.textContent = on ? `${this.loopFrom}–${this.loopTo - 1}` : '';
    const range = this.range();
    this.downloads.querySelector('.label').textContent = `Download frames ${range[0]}–${range[1] - 1} as `;
  }

  // The current range: the loop's when looping, else the whole clip.
  range() {
    return this.loop ? [this.loopFrom, this.loopTo] : [0, this.main.frames];
  }

  async download(format) {
    const [from, to] = this.range();
    const name = `${this.main.detail.name.replace(/[^A-Za-z0-9._-]+/g, '_')}_${from}-${to}.${format}`;
    try {
      await download(this.main.source.exportUrl(from, to, format), name);
    } catch (e) {
      this.status.textContent = `download failed: ${e.message}`;
    }
  }

  // Asks /search for clips like the current range (the whole clip when not looping: then
  // without from and to, so that whole clips are matched) and lists the answers.
  async findSimilar() {
    const [from, to] = this.range();
    const query = new URLSearchParams({ like: String(this.main.detail.id), top: '10' });
    if (this.loop) {
      query.set('from', from);
      query.set('to', to);
    }
    this.similarButton.disabled = true;
    this.similarStatus.classList.remove('error');
    this.similarStatus.textContent = 'searching…';
    try {
      this.showSimilar(await getJson(`/search?${query}`));
    } catch (e) {
      this.similarList.hidden = true;
      this.similarList.replaceChildren();
      this.similarStatus.classList.add('error');
      this.similarStatus.textContent = `cannot search: ${e.message}`;
    } finally {
      this.similarButton.disabled = false;
    }
  }

  showSimilar(answer) {
    const q = answer.query;
    const what = q.whole_clip ? 'the whole clip' : `frames ${q.from}–${q.to - 1}`;
    const leftOut = answer.left_out || [];
    this.similarStatus.replaceChildren(
      `${answer.matches.length === 0 ? 'no match' : answer.matches.length === 1 ? '1 match' : `${answer.matches.length} matches`}`,
      ` for ${what} among ${integer(answer.searched.clips)} clips (${fixed(answer.seconds * 1000, 1)} ms)`,
      leftOut.length === 0 ? '' : el('span', { class: 'left-out', title: leftOut.map((c) => `${c.collection}/${c.name}: ${c.reason}`).join('\n') },
        `; ${leftOut.length} left out`));
    // By id, not by name: a name may be in several collections.
    this.similarList.replaceChildren(...answer.matches.map((m) => {
      const href = `/ui/clips/${m.id}?from=${m.from}&to=${m.to}&loop=1&frame=${m.from}`;
      return el('li', { dataset: { id: m.id, from: m.from, to: m.to } },
        el('span', { class: 'rank' }, `${m.rank}.`),
        el('a', { href, class: 'similar-clip', title: `open ${m.collection}/${m.name} looping over frames ${m.from}–${m.to - 1}` }, `${m.collection}/${m.name}`),
        el('span', { class: 'frames' }, `frames ${m.from}–${m.to - 1}`),
        el('span', { class: 'distance', title: 'DTW distance of the search features (0: the same motion)' }, `distance ${fixed(m.distance, 3)}`),
        el('button', {
          class: 'similar-compare',
          title: `play it on this clip's timeline, its frame ${m.from} with frame ${q.from}`,
          onclick: () => {
            this.compareInput.value = m.name;
            this.compareWith(String(m.id), { at: q.from, from: m.from });
          },
        }, 'compare'));
    }));
    this.similarList.hidden = answer.matches.length === 0;
  }

  async updateNpyButton() {
    const button = this.downloads.querySelector('.dl-npy');
    button.disabled = !(await serverHasNpy());
    if (button.disabled) button.title = 'this server does not answer npy ranges';
  }

  setCompareMode(mode) {
    this.compareMode = mode;
    const other = this.tracks[1];
    if (!other) return;
    this.placeFigures();
  }

  placeFigures() {
    const other = this.tracks[1];
    if (!other) return;
    this.view.setOffset(this.main.figure, this.compareMode === 'side' ? -0.6 : 0);
    this.view.setOffset(other.figure, this.compareMode === 'side' ? 0.6 : 0);
    const ghost = this.compareMode === 'ghost';
    const figure = this.view.figures[other.figure];
    for (const mesh of [figure.boneMesh, figure.jointMesh]) {
      mesh.material.opacity = ghost ? 0.35 : 1;
      mesh.material.transparent = ghost;
      mesh.material.depthWrite = !ghost;
      mesh.material.needsUpdate = true;
    }
    for (const t of this.tracks) t.drawnFrame = -1;
    this.view.requestRender();
  }

  // The second clip; with `align`, its frame align.from plays with the main clip's align.at
  // (a match of /search beside the range it matched), else frame 0 with frame 0.
  async compareWith(name, align = null) {
    this.compareMessage.textContent = '';
    if (this.tracks[1]) {
      this.view.figures[this.tracks[1].figure].setVisible(false);
      this.tracks.splice(1, 1);
      this.view.setOffset(this.main.figure, 0);
      this.main.drawnFrame = -1;
    }
    if (!name) return;
    try {
      const detail = await getJson(`/clips/${clipSegment(name)}`);
      const track = new Track(detail);
      track.offset = align ? align.at * this.main.frameTime - align.from * track.frameTime : 0;
      track.align = align;
      track.ref = name;  // as the URL gives it again
      await track.open();
      // Each figure at its own scale: a clip in other units still stands as tall.
      const first = await track.stream.get(0);
      const scale = metresPerUnit(first, track.source.points);
      track.figure = this.view.addFigure(track.source.parents, { color: 0xc0603a, scale });
      this.view.setOrigin(track.figure, first);
      this.tracks[1] = track;
      this.placeFigures();
      this.compareMessage.textContent = `${detail.collection}/${detail.name}: ${integer(detail.frames)} frames at ${fixed(detail.fps, 0)} fps`;
      this.updateUrl();
    } catch (e) {
      this.compareMessage.textContent = `cannot compare: ${e.message}`;
    }
  }

  async fillCompareList() {
    try {
      const page = await getJson('/clips?limit=1000');
      this.compareList.replaceChildren(...page.clips.filter((c) => c.id !== this.main.detail.id).map((c) => el('option', { value: c.name })));
    } catch (_) { /* the box still takes a typed name */ }
  }

  updateUrl() {
    const url = new URL(window.location.href);
    const other = this.tracks[1];
    if (other) {
      url.searchParams.set('with', other.ref);
      url.searchParams.set('mode', this.compareMode);
      if (other.align) url.searchParams.set('align', `${other.align.at}:${other.align.from}`);
      else url.searchParams.delete('align');
    }
    history.replaceState(null, '', url);
  }

  installKeys() {
    document.addEventListener('keydown', (e) => {
      if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
      const fps = Math.round(1 / this.main.frameTime);
      const f = this.currentFrame();
      const keys = {
        ' ': () => this.toggle(),
        ArrowLeft: () => { this.pause(); this.seekFrame(f - (e.shiftKey ? fps : 1)); },
        ArrowRight: () => { this.pause(); this.seekFrame(f + (e.shiftKey ? fps : 1)); },
        Home: () => this.seekFrame(0),
        End: () => this.seekFrame(this.main.frames - 1),
        '[': () => this.setLoop(f, Math.max(f + 1, this.loopTo), true),
        ']': () => this.setLoop(Math.min(this.loopFrom, f), f + 1, true),
        l: () => this.setLoop(this.loopFrom, this.loopTo, !this.loop),
      };
      const action = keys[e.key];
      if (action) {
        e.preventDefault();
        action();
      }
    });
  }

  // For tests and benchmarks: what was drawn, and the playback figures.
  installDebugHook() {
    const page = this;
    window.__mocarc = {
      get frame() { return page.currentFrame(); },
      get drawnFrame() { return page.main.drawnFrame; },
      get drawnPositions() { return page.main.drawnPositions ? Array.from(page.main.drawnPositions) : null; },
      get withDrawnFrame() { return page.tracks[1] ? page.tracks[1].drawnFrame : -1; },
      get playing() { return page.playing; },
      get points() { return page.main.source.points; },
      get stats() { return { ...page.stats }; },
      get stream() {
        const s = page.main.stream;
        return { chunkFrames: s.chunkFrames, maxChunks: s.maxChunks, peakChunks: s.peakChunks, framesFetched: page.main.source.framesFetched, bytesFetched: page.main.source.bytesFetched, transport: transport() };
      },
      play: () => page.play(),
      pause: () => page.pause(),
      resetStats: () => { page.stats = { painted: 0, jsMs: 0, jsMaxMs: 0, samples: [] }; },
    };
  }

  renderPanel() {
    const d = this.main.detail;
    const row = (k, v, id) => el('tr', {}, el('th', {}, k), el('td', id ? { id } : {}, v));
    const record = el('table', { class: 'record' },
      row('collection', d.collection), row('name', d.name), row('id', d.id),
      row('frames', integer(d.frames)), row('fps', fixed(d.fps, 2)), row('duration', seconds(d.duration_s)),
      row('joints', d.joints), row('channels', d.channels), row('units', d.units || '–'),
      row('codec', `${d.codec}${d.codec_variant ? ` (${d.codec_variant})` : ''}`),
      row('error target', target(d)), row('max_err', fixed(d.max_err, 5)), row('mean_err', fixed(d.mean_err, 5)),
      row('d', fixed(d.d, 3)), row('raw (f32)', bytes(d.raw_f32_bytes)), row('stored', `${integer(d.stored_bytes)} B`, 'stored-bytes'),
      row('ratio', ratio(d.ratio)), row('bytes/s', integer(Math.round(d.bytes_per_second))),
      row('source', `${d.source_format || ''} ${bytes(d.source_bytes || 0)}`), row('ingested', d.ingested_at || '–'));
    const segments = el('ol', { class: 'segments' }, (d.segments || []).map((s, i) => el('li', {},
      el('button', { class: 'link', onclick: () => { this.pause(); this.seekFrame(s.first_frame); } },
        `${s.first_frame}–${s.first_frame + s.frame_count - 1}`),
      ` ${s.variant || ''}`, s.model ? ` · model ${s.model.id}` : ' · no model', ` (segment ${i + 1})`)));
    this.modelsBox = el('div', { class: 'models', id: 'models' }, 'loading…');
    this.streamsBox = el('div', { class: 'streams', id: 'streams' }, 'loading…');
    this.panel.replaceChildren(
      el('h2', {}, 'Record'), record,
      el('h2', {}, `Segments (${(d.segments || []).length})`), segments,
      el('h2', {}, 'Models'), this.modelsBox,
      el('h2', {}, 'Bytes by stream'), this.streamsBox);
  }

  // The panel's models and bytes, asked for once the clip plays, so that they do not hold up
  // its first frames.
  loadPanel() {
    this.fillCompareList();
    this.loadModels();
    this.loadStreams();
  }

  async loadModels() {
    const d = this.main.detail;
    const ids = [...new Set((d.segments || []).filter((s) => s.model).map((s) => s.model.id))];
    if (ids.length === 0) {
      this.modelsBox.replaceChildren('This clip names no pose model.');
      return;
    }
    const boxes = await Promise.all(ids.map(async (id) => {
      try {
        const m = await getJson(`/models/${id}`);
        const others = m.clips.filter((c) => c.id !== d.id);
        return el('div', { class: 'model' },
          el('div', {}, el('strong', {}, `model ${m.id}`), ` · ${m.components} geodesics · ${bytes(m.bytes)} · ${m.segments} segments in ${m.clips.length} clips`),
          others.length === 0 ? el('div', { class: 'muted' }, 'used by this clip only')
            : el('div', {}, 'shared with ', ...others.slice(0, 30).flatMap((c, i) => [i ? ', ' : '', el('a', { href: clipHref(c) }, c.name)]),
              others.length > 30 ? ` and ${others.length - 30} more` : ''));
      } catch (e) {
        return el('div', { class: 'model' }, `model ${id}: ${e.message}`);
      }
    }));
    this.modelsBox.replaceChildren(...boxes);
  }

  async loadStreams() {
    try {
      const report = await getJson(`/report?top=0&clip=${clipSegment(this.main.detail.id)}`);
      const c = report.clip;
      const parts = [...c.streams.map((s) => [s.stream, s.bytes, `${s.blocks} blocks`]),
        ['header', c.header_bytes, ''], ['metadata', c.metadata_bytes, 'rows'], ['shared', c.shared_bytes, 'skeleton, models']];
      const total = parts.reduce((a, p) => a + p[1], 0);
      this.streamsBox.replaceChildren(el('table', { class: 'bars' }, parts.map(([name, b, note]) => {
        const bar = el('div', { class: 'bar' });
        bar.style.width = `${total > 0 ? (100 * b) / total : 0}%`;
        return el('tr', { title: note }, el('th', {}, name), el('td', { class: 'bar-cell' }, bar), el('td', { class: 'n' }, integer(b)));
      }), el('tr', { class: 'total' }, el('th', {}, 'total'), el('td', {}), el('td', { class: 'n' }, integer(total)))));
    } catch (e) {
      this.streamsBox.replaceChildren(`not available: ${e.message}`);
    }
  }
}

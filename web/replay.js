// Replay of a finished run from the frames it stored (GET /api/runs/{id}/frames: an index of
// up to 128 self-contained key frames, each fetched on demand from .../frames/{k} and kept):
// a time slider, play/pause and a speed. 1x plays one R/c of simulated time per second.

const $ = (id) => document.getElementById(id);

export class Replay {
  /** `show(buffer, index, entry)` draws one frame message. */
  constructor(show) {
    this.show = show;
    this.slider = $('replay-slider');
    this.playButton = $('replay-play');
    this.speedSelect = $('replay-speed');
    this.clear();
    this.slider.addEventListener('input', () => { this.pause(); this.seek(Number(this.slider.value)); });
    this.playButton.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    this.tick = this.tick.bind(this);
  }

  clear() {
    this.runId = null;
    this.frames = [];
    this.cache = new Map();
    this.pending = new Map();
    this.index = -1;      // the frame on screen (-1: the stream's final frame)
    this.wanted = -1;
    this.playing = false;
    this.shown = 0;       // frames drawn from the replay
    $('replay').hidden = true;
    this.playButton.textContent = '▶';
  }

  /** Loads the index of run `id`'s frames (`url`: its `links.frames`); hides the bar if none. */
  async load(id, url) {
    this.clear();
    this.runId = id;
    try {
      const r = await fetch(url);
      if (!r.ok || this.runId !== id) return false;
      const j = await r.json();
      if (this.runId !== id || !Array.isArray(j.frames) || j.frames.length < 2) return false;
      this.frames = j.frames;
      this.url = url;
    } catch (e) {
      return false;
    }
    const last = this.frames.length - 1;
    this.slider.max = String(last);
    this.slider.value = String(last);
    this.setLabel(last);
    $('replay').hidden = false;
    return true;
  }

  setLabel(k) {
    const f = this.frames[k];
    $('replay-time').textContent = f ? `t ${f.t.toFixed(2)} R/c · ${k + 1}/${this.frames.length}` : '–';
  }

  /** The message of frame `k`, fetched once. */
  fetchFrame(k) {
    if (this.cache.has(k)) return Promise.resolve(this.cache.get(k));
    if (this.pending.has(k)) return this.pending.get(k);
    const id = this.runId;
    const p = fetch(`${this.url}/${k}`).then(async (r) => {
      if (!r.ok) throw new Error(`frame ${k}: HTTP ${r.status}`);
      const buf = await r.arrayBuffer();
      if (this.runId === id) this.cache.set(k, buf);
      return buf;
    }).finally(() => this.pending.delete(k));
    this.pending.set(k, p);
    return p;
  }

  /** Shows frame `k` (the newest request wins when fetches overlap). */
  async seek(k) {
    if (!(k >= 0 && k < this.frames.length)) return;
    this.wanted = k;
    this.slider.value = String(k);
    this.setLabel(k);
    const id = this.runId;
    const buf = await this.fetchFrame(k);
    if (this.runId !== id || this.wanted !== k) return;
    this.index = k;
    this.shown++;
    this.show(buf, k, this.frames[k]);
  }

  get speed() {
    return Number(this.speedSelect.value) || 1;
  }

  play() {
    if (this.frames.length < 2) return;
    if (this.index < 0 || this.index >= this.frames.length - 1) this.seek(0);
    this.playing = true;
    this.playButton.textContent = '❚❚';
    this.simT = this.frames[Math.max(0, this.wanted)].t;
    this.lastWall = performance.now();
    requestAnimationFrame(this.tick);
  }

  pause() {
    this.playing = false;
    this.playButton.textContent = '▶';
  }

  tick(now) {
    if (!this.playing) return;
    this.simT += ((now - this.lastWall) / 1000) * this.speed;
    this.lastWall = now;
    const f = this.frames;
    let k = Math.max(0, this.wanted);
    while (k + 1 < f.length && f[k + 1].t <= this.simT) k++;
    // One fetch at a time: the clock waits for a frame that is late.
    if (k !== this.wanted && !this.pending.size) {
      this.seek(k);
      this.fetchFrame(Math.min(k + 1, f.length - 1)).catch(() => {});
    }
    if (k >= f.length - 1 && this.index === f.length - 1) { this.pause(); return; }
    requestAnimationFrame(this.tick);
  }
}

/** Labels of the download links by the tail of their path (JSON answers without one). */
function linkLabel(href) {
  const tail = href.split('/').pop();
  return tail.includes('.') ? tail : `${tail} (JSON)`;
}

/**
 * Download links of a finished run: every entry of its `links` object but the API's own
 * (self, stream, frames), so links the server adds appear without a change here; the
 * recording only if the run has one.
 */
export function showDownloads(run) {
  const box = $('download-links');
  box.textContent = '';
  const links = run?.links || {};
  const finished = ['completed', 'failed', 'cancelled'].includes(run?.state);
  const shown = [];
  for (const [key, href] of Object.entries(links)) {
    if (['self', 'stream', 'frames'].includes(key) || typeof href !== 'string') continue;
    if (key === 'recording' && !run.has_recording) continue;
    const a = document.createElement('a');
    a.href = href;
    a.textContent = linkLabel(href);
    a.dataset.key = key;
    a.download = `shellfrag-${run.id}-${href.split('/').pop()}`;
    box.append(a);
    shown.push(key);
  }
  $('downloads').hidden = !finished || shown.length === 0;
  return finished ? shown : [];
}

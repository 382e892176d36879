// The video dialog of a finished run's replay: format, size, frame rate, speed (R/c per second
// of video) and an optional caption; Make draws every frame of the replay at a fixed size and
// encodes it (video_export.js), then offers the file.

import { MAX_FRAMES, VIDEO_FORMATS, encodableFormats, encodeVideo, videoTimes } from './video_export.js';

const $ = (id) => document.getElementById(id);

/** The index of the last stored frame at or before time `t` (R/c) in `frames` (sorted by t). */
export function frameAt(frames, t) {
  let k = 0;
  while (k + 1 < frames.length && frames[k + 1].t <= t + 1e-9) k++;
  return k;
}

/** Draws `text` on a light box in the bottom left corner of a `width` x `height` canvas. */
function drawCaption(ctx, text, width, height) {
  const size = Math.max(12, Math.round(height / 30));
  ctx.font = `${size}px system-ui, sans-serif`;
  const pad = Math.round(size / 2);
  const w = ctx.measureText(text).width + 2 * pad;
  const h = size + 2 * pad;
  ctx.fillStyle = 'rgba(255, 255, 255, 0.8)';
  ctx.fillRect(pad, height - h - pad, w, h);
  ctx.fillStyle = '#111827';
  ctx.textBaseline = 'middle';
  ctx.fillText(text, 2 * pad, height - pad - h / 2);
}

export class VideoDialog {
  /**
   * `replay`: the page's Replay (its frames and seek); `view`: the ShellView;
   * `describeRun()`: the caption's run part (load, N) or '' ; `runId()`: the run on screen.
   */
  constructor({ replay, view, describeRun, runId }) {
    this.replay = replay;
    this.view = view;
    this.describeRun = describeRun;
    this.runId = runId;
    this.dialog = $('video-dialog');
    this.busy = false;
    this.cancelled = false;
    this.last = null; // the last video made: { bytes, frames, width, height, fps, ms, key }
    $('replay-video').addEventListener('click', () => this.open());
    for (const id of ['video-size', 'video-fps', 'video-speed']) $(id).addEventListener('input', () => this.update());
    $('video-form').addEventListener('submit', (e) => { e.preventDefault(); this.make(); });
    $('video-close').addEventListener('click', () => {
      if (this.busy) this.cancelled = true;
      else this.dialog.close();
    });
    // Escape while a video is being made cancels it; the dialog closes once it has stopped.
    this.dialog.addEventListener('cancel', (e) => {
      if (!this.busy) return;
      e.preventDefault();
      this.cancelled = true;
      this.closeWhenDone = true;
    });
  }

  /**
   * The settings as entered and the times of the video's frames; `error` names the field that
   * is out of range.
   */
  settings() {
    const [width, height] = $('video-size').value.split('x').map(Number);
    const fps = Number($('video-fps').value);
    const speed = Number($('video-speed').value);
    const s = { key: $('video-format').value, width, height, fps, speed, caption: $('video-caption').checked };
    const frames = this.replay.frames;
    if (!(speed >= 0.01 && speed <= 1000)) {
      s.error = 'R/c per second: from 0.01 to 1000';
    } else if (frames.length < 2) {
      s.error = 'no stored frames';
    } else {
      Object.assign(s, videoTimes(frames[0].t, frames[frames.length - 1].t, speed, fps));
      if (s.times.length > MAX_FRAMES) s.error = `R/c per second: ${s.times.length} frames, at most ${MAX_FRAMES}; a higher speed makes fewer`;
    }
    return s;
  }

  async open() {
    this.replay.pause();
    $('video-link').hidden = true;
    $('video-status').textContent = '';
    this.dialog.showModal();
    await this.update();
  }

  /** The length of the video asked for, and the formats this browser encodes at that size. */
  async update() {
    const s = this.settings();
    const frames = this.replay.frames;
    if (s.error) {
      $('video-info').textContent = s.error;
      $('video-make').disabled = true;
      return;
    }
    const { times, duration } = s;
    $('video-info').textContent = `${duration.toFixed(1)} s of video, ${times.length} frames, ` +
      `t ${frames[0].t.toFixed(2)}–${frames[frames.length - 1].t.toFixed(2)} R/c`;
    const ok = await encodableFormats(s.width, s.height, s.fps);
    const select = $('video-format');
    for (const option of select.options) {
      option.disabled = !ok.includes(option.value);
      option.textContent = VIDEO_FORMATS[option.value].label + (option.disabled ? ' (not encodable here)' : '');
    }
    if (!ok.includes(select.value) && ok.length) select.value = ok[0];
    $('video-make').disabled = this.busy || ok.length === 0;
    if (!ok.length) $('video-info').textContent += ' — this browser cannot encode video (WebCodecs)';
  }

  async make() {
    const s = this.settings();
    if (s.error || this.busy) return;
    const frames = this.replay.frames;
    const { times } = s;
    const canvas = document.createElement('canvas');
    canvas.width = s.width;
    canvas.height = s.height;
    const ctx = canvas.getContext('2d');
    const run = this.describeRun();
    const back = this.replay.index;
    this.busy = true;
    this.cancelled = false;
    this.closeWhenDone = false;
    $('video-make').disabled = true;
    $('video-close').textContent = 'Cancel';
    $('video-link').hidden = true;
    const progress = $('video-progress');
    progress.max = times.length;
    progress.value = 0;
    const t0 = performance.now();
    // Fixed size, one pixel per pixel: the dynamic resolution does not apply while it is set.
    this.view.setFixedSize({ width: s.width, height: s.height });
    let shown = -1;
    const draw = async (k) => {
      const j = frameAt(frames, times[k]);
      if (j !== shown) { await this.replay.seek(j); shown = j; }
      this.view.render(true);
      ctx.drawImage(this.view.renderer.domElement, 0, 0, s.width, s.height);
      if (s.caption) drawCaption(ctx, [run, `t = ${times[k].toFixed(2)} R/c`].filter(Boolean).join(' · '), s.width, s.height);
      return canvas;
    };
    try {
      const blob = await encodeVideo({
        key: s.key, width: s.width, height: s.height, fps: s.fps, frames: times.length, draw,
        onProgress: (k, n) => { progress.value = k; $('video-status').textContent = `frame ${k} / ${n}`; },
        isCancelled: () => this.cancelled,
      });
      const ms = performance.now() - t0;
      this.offer(blob, s);
      this.last = { bytes: blob.size, frames: times.length, width: s.width, height: s.height, fps: s.fps, speed: s.speed, key: s.key, ms };
      $('video-status').textContent = `${(blob.size / 1e6).toFixed(1)} MB, ${times.length} frames, made in ${(ms / 1000).toFixed(1)} s`;
    } catch (e) {
      $('video-status').textContent = String(e.message || e) === 'cancelled' ? 'cancelled' : `the video failed: ${e.message || e}`;
    } finally {
      this.view.setFixedSize(null);
      this.busy = false;
      $('video-close').textContent = 'Close';
      $('video-make').disabled = false;
      if (back >= 0) this.replay.seek(back);
      if (this.closeWhenDone) this.dialog.close();
    }
  }

  /** Shows the download link of `blob` and starts the download. */
  offer(blob, s) {
    const a = $('video-link');
    if (a.href) URL.revokeObjectURL(a.href);
    a.href = URL.createObjectURL(blob);
    a.download = `shellfrag-${this.runId()}-${s.width}x${s.height}-${s.fps}fps.${VIDEO_FORMATS[s.key].ext}`;
    a.textContent = a.download;
    a.hidden = false;
    a.click();
  }
}

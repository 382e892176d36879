// The page's frame rates, counted per second: animation frames, renders, stream frames; and
// the dynamic resolution they drive. While the scene is redrawn in (nearly) every animation
// frame and that rate falls under 24/s, the canvas resolution is lowered step by step (down to
// 50 %); it comes back when there is headroom, when rendering is idle, and at once when the run
// ends (`view.setResolutionScale(1)`). `?fullres` turns this off.

export class FrameRate {
  constructor(view, adaptive) {
    this.view = view;
    this.adaptive = adaptive;
    /** Read by the browser tests and tests/browser/fps.mjs (window.__stats). */
    this.stats = { rafCount: 0, renders: 0, fps: 0, renderFps: 0, framesPerSec: 0, renderMs: 0, frameParseMs: 0 };
    this.since = performance.now();
    this.raf = 0;
    this.renders = 0;
    this.frames = 0;
  }

  /** A stream frame was decoded in `ms`. */
  countFrame(ms) {
    this.stats.frameParseMs = ms;
    this.frames++;
  }

  /** One animation frame at `now`, `rendered` if the view drew; true once a second. */
  tick(now, rendered) {
    const s = this.stats;
    s.rafCount++;
    this.raf++;
    if (rendered) { s.renders++; this.renders++; s.renderMs = this.view.lastRenderMs; }
    if (now - this.since < 1000) return false;
    const dt = (now - this.since) / 1000;
    s.fps = this.raf / dt;
    s.renderFps = this.renders / dt;
    s.framesPerSec = this.frames / dt;
    this.raf = this.renders = this.frames = 0;
    this.since = now;
    this.adaptResolution();
    const view = this.view;
    s.resolutionScale = view.resolutionScale;
    s.lod = view.lod ? { coarse: view.lodLevel > 0, level: view.lodLevel, coarseTriangles: view.nCoarse, drawn: view.nWhole,
      split: view.nSplit, coarseNodes: view.lod.levels.map((l) => l.nodes), buildMs: Math.round(view.lod.buildMs), fineEdgePx: view.fineEdgePx } : null;
    return true;
  }

  adaptResolution() {
    if (!this.adaptive) return;
    const s = this.stats;
    const busy = s.renderFps >= 0.8 * s.fps && s.renderFps > 0;
    let scale = this.view.resolutionScale;
    if (busy && s.fps < 24) scale = Math.max(0.5, scale * 0.8);
    else if (!busy || s.fps > 45) scale = Math.min(1, scale / 0.8);
    this.view.setResolutionScale(scale);
  }

  /** The status line's text. */
  text() {
    const s = this.stats;
    const scale = this.view.resolutionScale;
    const res = scale < 1 ? ` · ${Math.round(100 * scale)} % res` : '';
    return `${s.renderFps.toFixed(0)} fps · ${s.framesPerSec.toFixed(0)} frames/s · ${s.renderMs.toFixed(1)} ms${res}`;
  }
}

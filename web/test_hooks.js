// The page's test hooks, for the browser tests (tests/browser/) and for debugging: read-only
// views of what the page shows, and a few actions. window.__shellfrag: the run on screen;
// window.__stats: the frame rates; window.__shellfragBuildConfig: the config the form gives.
// Nothing of the page reads them.

import { buildConfig } from './form.js';
import { measureFrameCost } from './frame_cost.js';
import { pageErrors } from './page_errors.js';

/** `page`: the page's parts (app.js); `showReplayFrame` draws a frame message as the replay does. */
export function installTestHooks(page) {
  const { study, compare, run, counters, view, plate, series, massPlot, replay, markers, strip, frameRate, form, showReplayFrame, video } = page;
  window.__shellfrag = {
    get state() { return run.state; },
    get runId() { return run.id; },
    get counters() { return counters.values; },
    get shown() { return counters.shown; }, // the counters' text as displayed
    get frames() { return run.frames; },
    get keyFrames() { return run.keyFrames; },
    get q16ChangeFrames() { return run.q16ChangeFrames; },
    get brokenReceived() { return run.brokenCount; },
    get topology() {
      const t = run.topo;
      return t && {
        n: t.n, b: t.b, t: t.t, radius: t.radius, timeLimit: t.timeLimit, transitTime: t.transitTime,
        compact: t.compact, bondsListed: t.bonds.length / 2, plate: t.plate,
      };
    },
    get lastSummary() { return run.summary; },
    get endMessage() { return run.endMessage; },
    // The New run form has been built from GET /api/schema.
    get formBuilt() { return form.built; },
    // The run whose config the form was filled with (?run=ID, a click in the list).
    get formFilledFrom() { return form.filledFrom; },
    // The F(m) plot of the summary's fragment masses.
    get fm() { return run.summary ? { points: massPlot.points, x: massPlot.data?.x, y: massPlot.data?.y } : { points: 0 }; },
    get errors() { return pageErrors(); },
    // The time plots: where their data came from and how many points the energy plot draws.
    get series() { return { source: series.source, points: series.points, firstKinetic: series.cols.kinetic?.[0] ?? null }; },
    // The unit of the energy plot: E* for a dimensionless run, else J.
    get energyUnit() { return series.energyUnit; },
    // Whether the shell's back faces are culled (a closed surface) or drawn (insides of fragments).
    get backFacesCulled() { return view.backFacesCulled; },
    // The plate of a plate throw as drawn (plate.js): shown, corners in the nodes' coordinates.
    get plate() { return plate.describe(); },
    get downloads() { return run.downloads; },
    // The replay of a finished run: stored frames, the one on screen, a sample of its positions.
    get replay() {
      return { frames: replay.frames.length, index: replay.index, shown: replay.shown, playing: replay.playing,
        t: replay.frames[replay.index]?.t ?? null, positionsSample: run.positionsSample };
    },
    // The crack events: received, marked on the view, shown at the time on screen, ticks.
    get events() {
      return { received: run.events?.length ?? null, marked: markers.events.length, shown: markers.shown,
        ticks: strip.events.length };
    },
    // The study view of a sweep (study.js): what it draws, and where a point of its M_max plot is.
    get study() { return study.describe(); },
    // Two runs compared (compare.js): their ids, the lines drawn, the configs' differences.
    get compare() { return compare.describe(); },
    studyPointPosition: (value, seed) => study.mMax.clientPosition(value, seed),
    setMarkersHidden: (on) => markers.setHidden(on),
    // The last video made from the replay: bytes, frames, size, fps, speed, format, ms taken.
    get video() { return video.last; },
    // The view drawn now (RGBA rows, bottom row first).
    drawnPixels: () => view.pixels(),
    get resolutionScale() { return view.resolutionScale; },
    // The dynamic-resolution step the frame loop takes under load.
    setResolutionScale: (s) => view.setResolutionScale(s),
    setPlateHidden: (on) => plate.setHidden(on),
    // For tests/browser/frame_cost.mjs: decode and upload cost of a frame message of this run.
    measureFrameCost: (buf, reps) => measureFrameCost(view, buf, run.topo?.scalarNames || [], reps),
    // Draws a frame message as the replay does; returns the pixels drawn.
    drawFrame: (buf) => { showReplayFrame(buf); return view.pixels(); },
  };
  window.__stats = frameRate.stats;
  window.__shellfragBuildConfig = buildConfig;
}

// The page's cost per frame in headless Chromium (SwiftShader WebGL2), on demand
// (`tests/browser/run.sh perf`, or against a running server):
//
//   node tests/browser/frame_cost.mjs http://127.0.0.1:3000 [nodes=100000] [seconds=10]
//
// Starts the page's default scene (the paper's impact config near its critical point) at
// `nodes` nodes through the form, with ?bench (every animation frame renders), waits for the
// break-up (1 % of the bonds broken, or FRAME_COST_WAIT_S seconds, default 900, whichever comes
// first; the output says how many bonds had broken) and samples the frame rate of the default
// level of detail once per second. Then cancels the run and, on one of the frames it stored (a key frame from
// the middle of the run), measures the main-thread time to decode it and to upload it
// (window.__shellfrag.measureFrameCost: medians of 30 rounds) apart from the rasterisation.
// Prints one JSON line. FRAME_COST_RUN=ID skips the live part and measures the cost on a
// frame of that finished run.

import { launch } from './lib.mjs';

const [base0 = 'http://127.0.0.1:3000', nodes = '100000', seconds = '10'] = process.argv.slice(2);
const base = base0.replace(/\/$/, '');
const { context, close } = await launch({ width: 1400, height: 860 });
const med = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
let id = null;
try {
  const page = context.pages()[0] || (await context.newPage());
  page.on('pageerror', (e) => console.error('pageerror:', e.message));
  let live = null, bonds = null;
  if (process.env.FRAME_COST_RUN) {
    await page.goto(`${base}/?run=${process.env.FRAME_COST_RUN}`);
  } else {
    ({ live, bonds } = await measureLive(page));
  }
  await page.waitForFunction(() => window.__shellfrag.replay.frames > 1, null, { timeout: 120_000 });
  const runId = await page.evaluate(() => window.__shellfrag.runId);
  const cost = await page.evaluate(async (runId) => {
    const index = await (await fetch(`/api/runs/${runId}/frames`)).json();
    const k = Math.floor(index.frames.length / 2);
    const buf = await (await fetch(`/api/runs/${runId}/frames/${k}`)).arrayBuffer();
    return { frame: k, t: index.frames[k].t, ...window.__shellfrag.measureFrameCost(buf, 30) };
  }, runId);
  for (const k of Object.keys(cost)) if (typeof cost[k] === 'number' && !Number.isInteger(cost[k])) cost[k] = +cost[k].toFixed(2);
  console.log(JSON.stringify({ nodes: cost.nodes, bonds, live, cost }));
} finally {
  if (id) await fetch(`${base}/api/runs/${id}`, { method: 'DELETE' }).catch(() => {});
  await close();
}

/** The live part: the default scene at `nodes` through the form, fps during the break-up. */
async function measureLive(page) {
  await page.goto(`${base}/?bench`);
  await page.waitForFunction(() => window.__stats && window.__stats.rafCount > 2 && window.__shellfrag.formBuilt);
  await page.fill('#f-nodes', nodes);
  await page.click('#start');
  await page.waitForFunction(() => window.__shellfrag.topology && window.__shellfrag.frames > 0, null, { timeout: 300_000 });
  id = await page.evaluate(() => window.__shellfrag.runId);
  const bonds = await page.evaluate(() => window.__shellfrag.topology.b);
  const waitS = Number(process.env.FRAME_COST_WAIT_S || 900);
  await page.waitForFunction((k) => window.__shellfrag.counters.brokenBonds > k || window.__shellfrag.state !== 'running',
    0.01 * bonds, { timeout: 1000 * waitS, polling: 500 }).catch(() => console.error(`not broken up after ${waitS} s`));
  const samples = [];
  for (let i = 0; i < Number(seconds); i++) {
    await page.waitForTimeout(1000);
    const s = await page.evaluate(() => ({ ...window.__stats, state: window.__shellfrag.state, broken: window.__shellfrag.counters.brokenBonds }));
    console.error(`t=${i + 1}s renders/s=${s.renderFps.toFixed(1)} frames/s=${s.framesPerSec.toFixed(1)} render=${s.renderMs.toFixed(1)}ms frame=${s.frameParseMs.toFixed(2)}ms broken=${s.broken} level=${s.lod?.level} res=${s.resolutionScale} ${s.state}`);
    if (s.state === 'running') samples.push(s);
  }
  const live = samples.length ? {
    samples: samples.length,
    median_fps: +med(samples.map((s) => s.renderFps)).toFixed(1),
    min_fps: +Math.min(...samples.map((s) => s.renderFps)).toFixed(1),
    median_stream_frames_per_s: +med(samples.map((s) => s.framesPerSec)).toFixed(1),
    // Main-thread time of the last stream frame (decode, cracks, ids) at each sample.
    median_stream_frame_ms: +med(samples.map((s) => s.frameParseMs)).toFixed(2),
    lod_level: samples[samples.length - 1].lod?.level,
    resolution: samples[samples.length - 1].resolutionScale,
    broken_bonds: samples[samples.length - 1].broken,
  } : { samples: 0, note: 'the run ended before the samples' };
  await fetch(`${base}/api/runs/${id}`, { method: 'DELETE' }).catch(() => {});
  return { live, bonds };
}

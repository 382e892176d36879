// Frame rate of the viewer in headless Chromium (SwiftShader WebGL2) during a live run.
//
//   node tests/browser/fps.mjs http://127.0.0.1:3000 [nodes=100000] [seconds=10] [energy_ratio=1.2]
//
// Opens the page with ?bench (every requestAnimationFrame renders the scene, so the figure is
// the rendering throughput, not the rate frames arrive at), starts a run through the form and
// samples window.__stats once per second while the run streams.

import { launch, strengthInput } from './lib.mjs';

const [base = 'http://127.0.0.1:3000', nodes = '100000', seconds = '10', energy = '1.2'] = process.argv.slice(2);
const { context, close } = await launch({ width: 1400, height: 860 });
try {
  const page = context.pages()[0] || (await context.newPage());
  page.on('pageerror', (e) => console.error('pageerror:', e.message));
  await page.goto(`${base.replace(/\/$/, '')}/?${process.env.FPS_NOBENCH ? '' : 'bench'}${process.env.FPS_QUERY || ''}`);
  await page.waitForFunction(() => window.__stats && window.__stats.rafCount > 2 && window.__shellfrag.formBuilt);
  await page.fill('#f-nodes', nodes);
  await page.fill(strengthInput('impact'), energy);
  await page.click('#start');
  await page.waitForFunction(() => window.__shellfrag.frames > 0, null, { timeout: 300_000 });
  // Optionally wait for the break-up (FPS_WAIT_BROKEN broken bonds) before measuring.
  const waitBroken = Number(process.env.FPS_WAIT_BROKEN || 0);
  if (waitBroken) {
    await page.waitForFunction((k) => window.__shellfrag.counters.brokenBonds > k || window.__shellfrag.state !== 'running',
      waitBroken, { timeout: 600_000, polling: 1000 });
  }
  const samples = [];
  for (let i = 0; i < Number(seconds); i++) {
    await page.waitForTimeout(1000);
    const s = await page.evaluate(() => ({ ...window.__stats, state: window.__shellfrag.state, frames: window.__shellfrag.frames }));
    samples.push(s);
    if (i === 0) console.log('lod', JSON.stringify(s.lod), 'resolution', s.resolutionScale);
    console.log(`t=${i + 1}s fps=${s.fps.toFixed(1)} renders/s=${s.renderFps.toFixed(1)} frames/s=${s.framesPerSec.toFixed(1)} render=${s.renderMs.toFixed(1)}ms parse=${s.frameParseMs.toFixed(1)}ms state=${s.state}`);
  }
  const lastSample = samples[samples.length - 1];
  console.log('lod at the end', JSON.stringify(lastSample.lod), 'resolution', lastSample.resolutionScale);
  const live = samples.filter((s) => s.state === 'running');
  const use = live.length ? live : samples;
  const med = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
  const n = await page.evaluate(() => window.__shellfrag.topology);
  console.log(JSON.stringify({
    nodes: n.n, triangles: n.t, bonds: n.b, samples: use.length,
    median_fps: +med(use.map((s) => s.renderFps)).toFixed(1),
    min_fps: +Math.min(...use.map((s) => s.renderFps)).toFixed(1),
    median_frames_per_s: +med(use.map((s) => s.framesPerSec)).toFixed(1),
  }));
  await page.screenshot({ path: process.env.FPS_SHOT || '/tmp/shellfrag-fps.png' });
  // Stop the run so that it does not hold a simulation slot of the server.
  const id = await page.evaluate(() => window.__shellfrag.runId);
  await fetch(`${base.replace(/\/$/, '')}/api/runs/${id}`, { method: 'DELETE' }).catch(() => {});
} finally {
  await close();
}

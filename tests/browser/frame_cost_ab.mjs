// The page's cost per frame for two builds of the page, alternately on the same stored frame:
// the ratio of two builds measured on a machine whose speed swings (on demand, not in CI).
//
//   node tests/browser/frame_cost_ab.mjs RUN_ID ROUNDS URL_A URL_B [URL_C ...]
//
// Each URL is a `shellfrag serve` with its own `--web-dir` (one build of the page each) and a
// copy of one data directory holding the finished run RUN_ID. Per round and URL: a fresh tab
// opens ?run=RUN_ID and measures the middle one of the run's stored frames with
// window.__shellfrag.measureFrameCost (medians of 30, web/frame_cost.js), as
// tests/browser/frame_cost.mjs does. Prints one line per round and URL, then per URL the
// medians over the rounds and their ratio to the first URL's.

import { launch } from './lib.mjs';

const [runId, rounds = '3', ...bases] = process.argv.slice(2);
if (!runId || bases.length < 2) {
  console.error('usage: frame_cost_ab.mjs RUN_ID ROUNDS URL_A URL_B [URL_C ...]');
  process.exit(2);
}
const KEYS = ['decodeMs', 'uploadMs', 'decodeUploadMs', 'rasterMs'];
const med = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
const { context, close } = await launch({ width: 1400, height: 860 });
const costs = new Map(bases.map((b) => [b, []]));
try {
  for (let r = 0; r < Number(rounds); r++) {
    for (const base of bases) {
      const page = await context.newPage();
      page.on('pageerror', (e) => console.error('pageerror:', e.message));
      await page.goto(`${base.replace(/\/$/, '')}/?run=${runId}`);
      await page.waitForFunction(() => window.__shellfrag.replay.frames > 1, null, { timeout: 120_000 });
      const cost = await page.evaluate(async (id) => {
        const index = await (await fetch(`/api/runs/${id}/frames`)).json();
        const k = Math.floor(index.frames.length / 2);
        const buf = await (await fetch(`/api/runs/${id}/frames/${k}`)).arrayBuffer();
        return { frame: k, ...window.__shellfrag.measureFrameCost(buf, 30) };
      }, runId);
      await page.close();
      costs.get(base).push(cost);
      console.log(`round ${r} ${base}: ${KEYS.map((k) => `${k} ${cost[k].toFixed(2)}`).join(' ')} (frame ${cost.frame}, ${cost.nodes} nodes)`);
    }
  }
  const first = Object.fromEntries(KEYS.map((k) => [k, med(costs.get(bases[0]).map((c) => c[k]))]));
  for (const [base, cs] of costs) {
    const m = Object.fromEntries(KEYS.map((k) => [k, med(cs.map((c) => c[k]))]));
    console.log(`median ${base}: ${KEYS.map((k) => `${k} ${m[k].toFixed(2)} (${(m[k] / first[k]).toFixed(2)}x)`).join(' ')}`);
  }
} finally {
  await close();
}

// The docs' picture of the study view: posts a sweep to a running server, waits until its runs
// have finished, opens `?sweep=ID` and saves the page as a PNG.
//
//   node tests/browser/study_screenshot.mjs http://127.0.0.1:3000 docs/img/study.png [nodes] [values] [seeds]
//
// The base is the server's default (the crack-forming model of configs/paper-impact.json) on
// `nodes` nodes for 25 R/c, swept over E0/E* = `values` (comma separated) with `seeds`.
// docs/img/study.png is `... 4000 0.05,0.1,0.15,0.2,0.25,0.3,0.45,0.6 1,2,3`, reduced to 256 colours
// with `pngquant --quality 70-95 --speed 1`.

import { launch, api } from './lib.mjs';

const [base = 'http://127.0.0.1:3000', out = 'study.png', nodes = '2000', values = '0.05,0.1,0.15,0.2,0.3,0.45,0.6', seeds = '1,2,3'] =
  process.argv.slice(2);
const url = base.replace(/\/$/, '');
const body = {
  base: { nodes: Number(nodes), max_time: 25 },
  field: 'loading.energy_ratio',
  values: values.split(',').map(Number),
  seeds: seeds.split(',').map(Number),
};
const post = { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) };
const { status, body: sweep } = await api(url, '/api/sweeps', post);
if (status !== 201) throw new Error(`POST /api/sweeps: HTTP ${status} ${JSON.stringify(sweep)}`);
for (;;) {
  const s = (await api(url, `/api/sweeps/${sweep.id}`)).body;
  if (s.state !== 'queued' && s.state !== 'running') break;
  await new Promise((r) => setTimeout(r, 1000));
}
const browser = await launch({ width: 1400, height: 860 });
try {
  const page = browser.context.pages()[0] || (await browser.context.newPage());
  await page.goto(`${url}/?sweep=${sweep.id}`);
  await page.waitForFunction(() => window.__shellfrag?.study?.state === 'completed');
  await page.waitForTimeout(1500);
  await page.screenshot({ path: out });
  console.log(JSON.stringify(await page.evaluate(() => window.__shellfrag.study)));
} finally {
  await browser.close();
}

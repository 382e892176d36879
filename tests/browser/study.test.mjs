// Studies in the page: `?run=ID` fills the form with that run's config and "Run again" starts
// from it; a sweep started from the page opens the study view, whose curve gains points as the
// runs finish, and a click on a point opens its run. Real headless Chromium against the real
// server (SHELLFRAG_URL, started by run.sh).
//
//   SHELLFRAG_URL=http://127.0.0.1:3000 node --test tests/browser/study.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, api as request, finishedRun, openViewer } from './lib.mjs';

const BASE = (process.env.SHELLFRAG_URL || 'http://127.0.0.1:3000').replace(/\/$/, '');
const here = path.dirname(fileURLToPath(import.meta.url));
const ARTIFACTS = process.env.SHELLFRAG_ARTIFACTS || path.resolve(here, '../artifacts');
const springs = JSON.parse(fs.readFileSync(path.resolve(here, '../../configs/springs.json'), 'utf8'));
// The paper's springs on 1000 nodes for 400 R/c (about 1.6 s a run with the kernel of
// 2026-12: long enough that a sweep of ten is seen filling in at the page's 0.7 s polls),
// with advanced fields changed too: the form must carry all of it.
const RUN = {
  ...springs, nodes: 1000, seed: 5, max_time: 400, quiet_time: 400, damping: 0.01, dt_fraction: 0.09,
  loading: { kind: 'impact', energy_ratio: 1.1 },
};
const VALUES = [0.6, 0.9, 1.2, 1.5, 2.0];

let browser;
let page;
let runId;
const pageErrors = [];
const api = (p, init) => request(BASE, p, init);

/** A config with its nulls left out (an empty input is the server's default, null). */
function withoutNulls(v) {
  if (Array.isArray(v)) return v.map(withoutNulls);
  if (v && typeof v === 'object') {
    return Object.fromEntries(Object.entries(v).filter(([, x]) => x !== null).map(([k, x]) => [k, withoutNulls(x)]));
  }
  return v;
}

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  runId = await finishedRun(BASE, RUN);
  browser = await launch({ width: 1500, height: 900 });
  page = await openViewer(browser, `${BASE}/?run=${runId}`, pageErrors);
});

after(async () => {
  if (browser) await browser.close();
});

test('the form of ?run=ID is that run\'s config, and Run again starts from it', { timeout: 60_000 }, async () => {
  await page.waitForFunction((id) => window.__shellfrag.formFilledFrom === id, runId, { timeout: 20_000 });
  const config = (await api(`/api/runs/${runId}`)).body.config;
  const form = await page.evaluate(() => window.__shellfragBuildConfig());
  assert.deepEqual(withoutNulls(form), withoutNulls(config));
  assert.equal(await page.textContent('#start'), 'Run again');
  const diff = await page.textContent('#form-diff');
  for (const part of ['nodes = 1000 (10000)', 'seed = 5 (1)', 'damping = 0.01', 'dt_fraction = 0.09', 'bond_model = spring']) {
    assert.ok(diff.includes(part), `${part} in "${diff}"`);
  }
  assert.ok(await page.$eval('.field[data-field="damping"]', (el) => el.classList.contains('changed')));
  await page.click('#start');
  await page.waitForFunction((id) => window.__shellfrag.runId !== id, runId, { timeout: 20_000 });
  const again = await page.evaluate(() => window.__shellfrag.runId);
  assert.deepEqual((await api(`/api/runs/${again}`)).body.config, config);
  // The run again is open: back to the first run for the next test.
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction((id) => window.__shellfrag.formFilledFrom === id, runId, { timeout: 20_000 });
});

test('a sweep\'s curve gains points as its runs finish, and a click on one opens its run', { timeout: 120_000 }, async () => {
  await page.click('#sweep-details summary');
  await page.fill('#sweep-field', 'loading.energy_ratio');
  await page.fill('#sweep-values', VALUES.join(', '));
  await page.fill('#sweep-seeds', '1, 2');
  await page.click('#sweep-start');
  await page.waitForFunction(() => window.__shellfrag.study.id, null, { timeout: 20_000 });
  const id = await page.evaluate(() => window.__shellfrag.study.id);
  assert.equal(new URL(page.url()).searchParams.get('sweep'), id);
  const drawn = [];
  for (let k = 0; k < 1000; k++) {
    const s = await page.evaluate(() => window.__shellfrag.study);
    if (drawn[drawn.length - 1] !== s.drawn) drawn.push(s.drawn);
    if (s.state === 'completed' && s.drawn === 10 && s.analysis) break;
    await page.waitForTimeout(100);
  }
  assert.equal(drawn[drawn.length - 1], 10, `points drawn over time: ${drawn}`);
  assert.ok(drawn.some((n) => n > 0 && n < 10), `the curve filled in run by run: ${drawn}`);
  for (let k = 1; k < drawn.length; k++) assert.ok(drawn[k] > drawn[k - 1], `never fewer points: ${drawn}`);
  const study = await page.evaluate(() => window.__shellfrag.study);
  assert.deepEqual(study.values, VALUES);
  assert.equal(study.fmShown.length, 3, 'F(m) of three values overlaid');
  assert.match(await page.textContent('#study-analysis'), /x_c = /);
  assert.equal(await page.$$eval('#study-points tr', (rows) => rows.length), 10);
  await page.waitForTimeout(500);
  await page.screenshot({ path: path.join(ARTIFACTS, 'study.png') });

  // A click on a point of the M_max plot opens that point's run (of the seeds' points side by
  // side at a value, the one farthest from the other's).
  const sweep = (await api(`/api/sweeps/${id}`)).body;
  const other = (p) => sweep.points.find((q) => q.value === p.value && q.seed !== p.seed);
  const point = sweep.points.reduce((a, b) => (Math.abs(b.m_max - other(b).m_max) > Math.abs(a.m_max - other(a).m_max) ? b : a));
  const at = await page.evaluate(([v, s]) => window.__shellfrag.studyPointPosition(v, s), [point.value, point.seed]);
  const near = await page.evaluate(([v, s]) => window.__shellfrag.studyPointPosition(v, s), [point.value, other(point).seed]);
  assert.ok(at && near, 'the points are drawn');
  assert.ok(Math.hypot(at.x - near.x, at.y - near.y) > 5, `two seeds' points apart: ${JSON.stringify([at, near])}`);
  await page.mouse.click(at.x, at.y);
  await page.waitForFunction((run) => window.__shellfrag.runId === run && window.__shellfrag.state === 'completed',
    point.run, { timeout: 20_000 });
  assert.equal(await page.evaluate(() => window.__shellfrag.study.id), null, 'the study view closed');
  assert.equal(new URL(page.url()).searchParams.get('run'), point.run);
  assert.deepEqual(pageErrors, []);
});

test('two runs compared: their curves on shared axes, F(m) overlaid, Figure 3 side by side', { timeout: 60_000 }, async () => {
  const other = await finishedRun(BASE, { ...RUN, seed: 6, loading: { kind: 'impact', energy_ratio: 1.6 } });
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction((id) => window.__shellfrag.runId === id && window.__shellfrag.state === 'completed', runId, { timeout: 20_000 });
  await page.click('#refresh-runs');
  await page.click(`#runs li[data-id="${other}"] .compare`);
  await page.waitForFunction(() => window.__shellfrag.compare.energyLines, null, { timeout: 20_000 });
  const c = await page.evaluate(() => window.__shellfrag.compare);
  assert.deepEqual(c.ids, [runId, other]);
  assert.equal(new URL(page.url()).searchParams.get('compare'), `${runId},${other}`);
  assert.equal(c.energyLines, 6, 'three energies of each run');
  assert.equal(c.fragLines, 4, 'fragments and M_max/M_tot of each run');
  assert.deepEqual(c.fm, ['A', 'B']);
  assert.deepEqual(c.diffs.sort(), ['loading.energy_ratio', 'seed']);
  // Both pictures loaded, side by side.
  await page.waitForFunction(() => ['compare-fig-a', 'compare-fig-b'].every((id) => document.getElementById(id).naturalWidth > 0), null, { timeout: 20_000 });
  const boxes = await page.$$eval('.compare-figures img', (imgs) => imgs.map((i) => i.getBoundingClientRect().toJSON()));
  assert.ok(boxes[0].right <= boxes[1].left && Math.abs(boxes[0].top - boxes[1].top) < 1, JSON.stringify(boxes));
  await page.screenshot({ path: path.join(ARTIFACTS, 'compare.png') });
  // The address opens the comparison again.
  await page.goto(`${BASE}/?compare=${runId},${other}`);
  await page.waitForFunction(() => window.__shellfrag.compare.energyLines === 6, null, { timeout: 20_000 });
  assert.deepEqual(pageErrors, []);
});

test('an imported CLI sweep file shows its points, and a click shows a point\'s row', { timeout: 60_000 }, async (t) => {
  const imported = await api('/api/sweeps/import-cli');
  if (imported.status === 404) {
    t.skip('the server was started without --import (run.sh imports a CLI sweep file)');
    return;
  }
  await page.goto(`${BASE}/?sweep=import-cli`);
  await page.waitForFunction(() => window.__shellfrag.study.state === 'imported' && window.__shellfrag.study.drawn === 4, null, { timeout: 20_000 });
  const at = await page.evaluate(() => window.__shellfrag.studyPointPosition(1.5, 2));
  await page.mouse.click(at.x, at.y);
  await page.waitForFunction(() => window.__shellfrag.study.row !== '', null, { timeout: 5_000 });
  const row = await page.evaluate(() => window.__shellfrag.study.row);
  assert.match(row, /kind = impact/);
  assert.match(row, /load = 1\.5 /);
  assert.match(row, /seed = 2 /);
  assert.equal(await page.evaluate(() => window.__shellfrag.study.id), 'import-cli', 'no run to open: the view stays');
  assert.deepEqual(pageErrors, []);
});

// The viewer in a real browser: headless Chromium (Debian package) through playwright-core,
// against a running server (SHELLFRAG_URL, started by run.sh).
//
//   SHELLFRAG_URL=http://127.0.0.1:3000 node --test tests/browser/viewer.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, countNonBackground, countHoles, api as request, finishedRun as finishedRunAt, openViewer, strengthInput } from './lib.mjs';

const BASE = (process.env.SHELLFRAG_URL || 'http://127.0.0.1:3000').replace(/\/$/, '');
const here = path.dirname(fileURLToPath(import.meta.url));
const ARTIFACTS = process.env.SHELLFRAG_ARTIFACTS || path.resolve(here, '../artifacts');
const BACKGROUND = [0xf3, 0xf4, 0xf6]; // web/view3d.js BACKGROUND
const RUN = { nodes: 3000, kind: 'impact', strength: '1.2' };

let browser;
let page;
const pageErrors = [];

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  browser = await launch({ width: 1400, height: 860 });
  page = await openViewer(browser, `${BASE}/`, pageErrors);
});

after(async () => {
  if (browser) await browser.close();
});

const api = (p, init) => request(BASE, p, init);

async function canvasPixels(name, on = page) {
  const png = await on.locator('#viewport canvas').screenshot({ path: path.join(ARTIFACTS, name) });
  return { ...countNonBackground(png, BACKGROUND), png };
}

/** A finished run's id (posted through the API, no page involved). */
const finishedRun = (config) => finishedRunAt(BASE, config);

test('a larger run is shown live and Cancel stops it', { timeout: 120_000 }, async () => {
  await page.selectOption('#f-kind', 'impact');
  await page.fill(strengthInput('impact'), '0.9');
  await page.fill('#f-nodes', '20000');
  // No quiet stop: the run goes on to its time limit (30 R/c), so that Cancel reaches it while it
  // runs (it relaxed after 16 s, before the click, once the kernel got faster).
  await page.click('#advanced summary');
  await page.fill('#f-quiet-time', '30');
  await page.click('#advanced summary');
  const before = await page.evaluate(() => window.__shellfrag.runId);
  await page.click('#start');
  await page.waitForFunction((prev) => window.__shellfrag.runId !== prev && window.__shellfrag.topology && window.__shellfrag.frames >= 2,
    before, { timeout: 90_000 });
  // Wait for the first cracks (or the end of the run) so the live screenshot shows them.
  await page.waitForFunction(() => window.__shellfrag.counters.brokenBonds > 300 || window.__shellfrag.state !== 'running',
    null, { timeout: 90_000 }).catch(() => {});
  await page.waitForTimeout(300);
  const live = await page.evaluate(() => ({ state: window.__shellfrag.state, id: window.__shellfrag.runId,
    errors: window.__shellfrag.errors, frames: window.__shellfrag.frames, changes: window.__shellfrag.q16ChangeFrames }));
  // The page asks for q16 changes: while the shell is barely moving most frames come as
  // changes against the frame before, and they decode (a wrong base throws into `errors`).
  assert.deepEqual(live.errors, [], 'no decoding errors');
  assert.ok(live.changes > 0, `q16 change frames: ${live.changes} of ${live.frames}`);
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-live.png') });
  const px = await canvasPixels('viewer-live-canvas.png');
  assert.ok(px.differing > 0.05 * px.total, `live canvas not blank: ${px.differing} of ${px.total}`);
  if (live.state !== 'running') return; // finished before we could cancel it (a very fast machine)
  await page.click('#cancel');
  await page.waitForFunction(() => ['cancelled', 'completed'].includes(window.__shellfrag.state), null, { timeout: 60_000 });
  const run = await api(`/api/runs/${live.id}`);
  assert.equal(run.body.state, await page.evaluate(() => window.__shellfrag.state));
  if (run.body.state === 'cancelled') assert.match(await page.textContent('#progress-text'), /cancelled/);
});

test('a run started through the form streams, finishes and shows the REST summary', { timeout: 150_000 }, async () => {
  await page.selectOption('#f-kind', RUN.kind);
  await page.fill(strengthInput(RUN.kind), RUN.strength);
  await page.fill('#f-nodes', String(RUN.nodes));
  await page.fill('#f-seed', '1');
  await page.fill('#f-breaking-strain', '0.02');
  await page.fill('#f-damping', '0');
  const before = await page.evaluate(() => window.__shellfrag.runId);
  await page.click('#start');

  // Live: the topology and at least one frame of the new run arrived and the shell is drawn.
  await page.waitForFunction((prev) => window.__shellfrag.runId !== prev && window.__shellfrag.topology && window.__shellfrag.frames > 0,
    before, { timeout: 60_000 });
  const runId = await page.evaluate(() => window.__shellfrag.runId);
  assert.ok(runId, 'the page knows the run id');
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-small-live.png') });
  const topo = await page.evaluate(() => window.__shellfrag.topology);
  assert.equal(topo.n, RUN.nodes);
  // The page asks for the compact topology and derives every bond (and its crack segment).
  assert.equal(topo.compact, true);
  assert.equal(topo.bondsListed, topo.b);

  // Final: the summary arrived.
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.lastSummary, null, { timeout: 120_000 });
  await page.waitForTimeout(400); // a few frames for the last render and the plots
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-final.png') });

  const px = await canvasPixels('viewer-final-canvas.png');
  assert.ok(px.differing > 0.02 * px.total, `canvas not blank: ${px.differing} of ${px.total} pixels differ from the background`);
  // The broken shell shows the insides of its fragments.
  assert.equal(await page.evaluate(() => window.__shellfrag.backFacesCulled), false, 'back faces drawn once the shell is broken');

  // A change of the dynamic resolution (what the frame loop does under load) resizes the canvas,
  // which clears it: the shell must be drawn again in the same task, or the page shows a blank
  // frame. Read back synchronously (the drawing buffer before compositing) to see what is shown.
  for (const scale of [0.8, 0.64, 1]) {
    const shown = await page.evaluate((target) => {
      // A change it really is (the frame loop may have set this scale already): only a resize
      // clears the canvas, and without one the buffer read back after compositing is blank.
      const cur = window.__shellfrag.resolutionScale;
      const sc = Math.abs(cur - target) < 1e-3 ? 0.9 * target : target;
      window.__shellfrag.setResolutionScale(sc);
      const gl = document.querySelector('#viewport canvas');
      const c = document.createElement('canvas');
      c.width = gl.width; c.height = gl.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(gl, 0, 0);
      const d = ctx.getImageData(0, 0, c.width, c.height).data;
      let drawn = 0;
      for (let k = 3; k < d.length; k += 4) if (d[k] > 0) drawn++;
      return { drawn, total: c.width * c.height };
    }, scale);
    assert.ok(shown.drawn > 0.5 * shown.total, `canvas cleared and not redrawn after a change of resolution to ${scale}: ${shown.drawn} of ${shown.total} pixels drawn`);
  }

  // The counters shown equal the REST summary of the same run.
  const run = await api(`/api/runs/${runId}`);
  assert.equal(run.status, 200);
  assert.equal(run.body.state, 'completed');
  const s = run.body.summary;
  assert.ok(s, 'GET /api/runs/{id} has a summary');
  const shown = {
    broken: (await page.textContent('#c-broken')).trim(),
    fragments: (await page.textContent('#c-fragments')).trim(),
    ratio: (await page.textContent('#c-ratio')).trim(),
    boundary: (await page.textContent('#c-boundary')).trim(),
    clusters: (await page.textContent('#c-clusters')).trim(),
  };
  assert.equal(shown.broken, String(s.broken_bonds), 'broken bonds');
  assert.equal(shown.fragments, String(s.n_fragments), 'fragments');
  assert.equal(shown.ratio, s.m_max_over_m_tot.toFixed(4), 'M_max/M_tot');
  assert.equal(shown.boundary, s.cracks.boundary_fraction.toFixed(2), 'boundary fraction');
  assert.equal(shown.clusters, String(s.cracks.clusters), 'crack clusters');
  assert.match(await page.textContent('#progress-text'), new RegExp(String(s.stop_reason).replace(/_/g, ' ')));

  // What the stream delivered reconstructs the final state.
  const frags = await api(`/api/runs/${runId}/fragments`);
  assert.equal(frags.status, 200);
  const hook = await page.evaluate(() => ({ broken: window.__shellfrag.brokenReceived, fm: window.__shellfrag.fm }));
  assert.equal(hook.broken, frags.body.broken_bonds.length, 'broken bonds received over the stream');

  // F(m) has data, from the summary's fragment masses.
  assert.ok(hook.fm.points > 0, 'F(m) plot has points');
  const total = hook.fm.x.length;
  assert.equal(total, hook.fm.points);
  assert.ok(hook.fm.y.every((y) => y > 0 && Number.isFinite(y)), 'F(m) values are positive');

  // The projected view (the paper's Figure 3) draws too.
  await page.check('#project');
  await page.waitForTimeout(300);
  const pj = await canvasPixels('viewer-projected-canvas.png');
  assert.ok(pj.differing > 0.05 * pj.total, `projected view not blank: ${pj.differing} of ${pj.total}`);
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-projected.png') });
  assert.equal(await page.evaluate(() => window.__shellfrag.backFacesCulled), true, 'back faces culled on the sphere');
  await page.uncheck('#project');

  // The run is in the list of runs, with its loading and node count from the list's `config`.
  await page.click('#refresh-runs');
  await page.waitForSelector(`#runs li[data-id="${runId}"]`);
  const desc = (await page.textContent(`#runs li[data-id="${runId}"] .rdesc`)).trim();
  assert.match(desc, new RegExp(`^${RUN.kind} E0/E\\* ${RUN.strength} · ${RUN.nodes} nodes`), `runs list: ${desc}`);

  // It opens again (replay of the final state), and the time plots are drawn in full from
  // GET /api/runs/{id}/series although the stream replays a single frame.
  await page.click(`#runs li[data-id="${runId}"]`);
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.lastSummary, null, { timeout: 30_000 });
  assert.equal((await page.textContent('#c-broken')).trim(), String(s.broken_bonds), 'replayed broken bonds');
  assert.equal(await page.evaluate(() => window.__shellfrag.keyFrames), 1, 'a finished run replays as one key frame');
  await page.waitForFunction(() => window.__shellfrag.series.source === 'api', null, { timeout: 10_000 });
  const plotted = await page.evaluate(() => window.__shellfrag.series);
  const rest = await api(`/api/runs/${runId}/series`);
  assert.equal(rest.status, 200);
  assert.ok(plotted.points > 10, `the reopened run's energy plot has ${plotted.points} points`);
  assert.equal(plotted.points, rest.body.rows.length, 'one point per row of the series');
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-reopened.png') });
  assert.deepEqual(pageErrors, [], 'no uncaught errors on the page');
});

test('each coarse level of detail draws the whole shell, with fewer triangles', { timeout: 150_000 }, async () => {
  // An intact 20 000-node shell (the run stops before it breaks), seen from the same distances
  // with the level of detail and without it (?nolod): zoomed out until the page switches to
  // level 1 and then to level 2, each must cover the same pixels (no holes, nothing missing).
  const id = await finishedRun({ nodes: 20000, seed: 1, max_time: 0.2, loading: { kind: 'impact', energy_ratio: 0.9 } });
  const open = async (query) => {
    const p = await browser.context.newPage();
    await p.goto(`${BASE}/?fullres&run=${id}${query}`);
    await p.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.frames > 0, null, { timeout: 30_000 });
    const box = await p.locator('#viewport canvas').boundingBox();
    await p.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    return p;
  };
  const lodPage = await open('');
  const finePage = await open('&nolod');
  const zoomOut = async (p) => { await p.mouse.wheel(0, 300); await p.waitForTimeout(100); };
  const lodStats = () => lodPage.evaluate(() => ({ ...window.__stats.lod, t: window.__shellfrag.topology.t, culled: window.__shellfrag.backFacesCulled }));
  try {
    await lodPage.waitForFunction(() => window.__stats.lod, null, { timeout: 10_000 });
    assert.equal((await lodStats()).level, 0, 'fine triangles at the default view of 20 000 nodes');
    let drawnBefore = Infinity;
    for (const level of [1, 2]) {
      for (let steps = 0; (await lodStats()).level < level; steps++) {
        assert.ok(steps < 12, `level ${level} after zooming out`);
        await zoomOut(lodPage);
        await zoomOut(finePage);
        await lodPage.waitForTimeout(1100); // window.__stats refreshes once per second
      }
      const lod = await lodStats();
      assert.equal(lod.level, level, `zoomed out by one step at a time: level ${level}, not ${lod.level}`);
      assert.ok(lod.drawn < Math.min(lod.t / 3, drawnBefore), `level ${level} draws ${lod.drawn} of ${lod.t} triangles`);
      drawnBefore = lod.drawn;
      assert.ok(lod.culled, 'back faces culled while the shell is one piece');
      await lodPage.waitForTimeout(300);
      const coarse = await canvasPixels(`viewer-lod-${level}.png`, lodPage);
      const fine = await canvasPixels(`viewer-lod-${level}-fine.png`, finePage);
      assert.ok(fine.differing > 0.02 * fine.total, `shell drawn: ${fine.differing} of ${fine.total}`);
      assert.ok(Math.abs(coarse.differing - fine.differing) < 0.005 * fine.differing,
        `level ${level} and the fine triangles cover the same pixels: ${coarse.differing} against ${fine.differing}`);
      const holes = countHoles(coarse.png, fine.png, BACKGROUND);
      assert.equal(holes, 0, `${holes} background pixels inside the shell at level ${level}`);
    }
  } finally {
    await lodPage.close();
    await finePage.close();
  }
});

for (const [label, fill, field, kind] of [
  ['breaking strain -1', ['#f-breaking-strain', '-1'], 'breaking_strain', 'impact'],
  ['nodes 1', ['#f-nodes', '1'], 'nodes', 'impact'],
  ['pressure ratio -1', [strengthInput('pressure'), '-1'], 'loading.pressure_ratio', 'pressure'],
]) {
  test(`invalid input (${label}) shows the server's error next to the field`, { timeout: 30_000 }, async () => {
    await page.selectOption('#f-kind', kind);
    await page.fill('#f-nodes', '3000');
    await page.fill('#f-breaking-strain', '0.02');
    await page.fill(strengthInput(kind), '1.2');
    await page.fill(fill[0], fill[1]);
    // What the server says about this config, asked directly.
    const cfg = await page.evaluate(() => window.__shellfragBuildConfig());
    const direct = await api('/api/runs', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(cfg) });
    assert.ok(direct.status === 400 || direct.status === 422, `HTTP ${direct.status}`);
    assert.equal(direct.body.field, field);
    await page.click('#start');
    const err = page.locator(`.field[data-field~="${field}"] .field-error`);
    await err.waitFor({ state: 'visible', timeout: 10_000 });
    assert.equal((await err.textContent()).trim(), direct.body.error);
    await page.screenshot({ path: path.join(ARTIFACTS, `viewer-error-${field}.png`) });
    await page.fill(fill[0], { nodes: '3000', breaking_strain: '0.02' }[field] || '1.2');
    await page.selectOption('#f-kind', 'impact');
  });
}

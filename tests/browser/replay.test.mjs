// A finished run on the page: download links, the replay of its stored frames, ?run=ID, the
// advanced fields' disclosure and the units. Real headless Chromium against the real server
// (SHELLFRAG_URL, started by run.sh).
//
//   SHELLFRAG_URL=http://127.0.0.1:3000 node --test tests/browser/replay.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, api as request, finishedRun as finishedRunAt, strengthInput } from './lib.mjs';

const BASE = (process.env.SHELLFRAG_URL || 'http://127.0.0.1:3000').replace(/\/$/, '');
const here = path.dirname(fileURLToPath(import.meta.url));
const ARTIFACTS = process.env.SHELLFRAG_ARTIFACTS || path.resolve(here, '../artifacts');
// The paper's impact config, small and above its critical point so that it breaks quickly.
const BROKEN_RUN = {
  nodes: 2000, seed: 3, bond_model: 'beam', cross_section: 'triangles', thickness: 0.02, damping: 0.1,
  rotational_damping: 0.3, max_time: 12, quiet_time: 3, record: true, loading: { kind: 'impact', energy_ratio: 0.6 },
};

let browser;
let page;
let runId;
const pageErrors = [];

const api = (p, init) => request(BASE, p, init);

/** A finished run's id (posted through the API, no page involved). */
const finishedRun = (config) => finishedRunAt(BASE, config);

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  runId = await finishedRun(BROKEN_RUN);
  browser = await launch({ width: 1400, height: 860 });
  page = browser.context.pages()[0] || (await browser.context.newPage());
  page.on('pageerror', (e) => pageErrors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') console.log(`[page] ${m.text()}`); });
});

after(async () => {
  if (browser) await browser.close();
});

test('?run=ID opens that finished run, and opening a run puts its id in the address', { timeout: 60_000 }, async () => {
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.lastSummary, null, { timeout: 30_000 });
  assert.equal(await page.evaluate(() => window.__shellfrag.runId), runId);
  assert.equal(new URL(page.url()).searchParams.get('run'), runId);
  // Another run opened from the list takes the address over.
  const other = await finishedRun({ nodes: 500, max_time: 0.5, loading: { kind: 'impact', energy_ratio: 0.5 } });
  await page.click('#refresh-runs');
  await page.click(`#runs li[data-id="${other}"]`);
  await page.waitForFunction((id) => window.__shellfrag.runId === id && window.__shellfrag.state === 'completed', other, { timeout: 30_000 });
  assert.equal(new URL(page.url()).searchParams.get('run'), other);
});

test('a finished run shows its download links, each fetchable', { timeout: 60_000 }, async () => {
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.downloads.length > 0, null, { timeout: 30_000 });
  const run = await api(`/api/runs/${runId}`);
  assert.ok(run.body.has_recording, 'the run was recorded');
  const links = await page.$$eval('#download-links a', (as) => as.map((a) => ({ key: a.dataset.key, href: a.getAttribute('href'), text: a.textContent })));
  const keys = links.map((l) => l.key);
  // Every link of the run's `links` but the API's own is offered.
  const expected = Object.keys(run.body.links).filter((k) => !['self', 'stream', 'frames'].includes(k));
  assert.deepEqual(keys.sort(), expected.sort());
  for (const want of ['recording', 'summary', 'figure3', 'fragments', 'series']) assert.ok(keys.includes(want), `${want} in ${keys}`);
  assert.ok(await page.isVisible('#downloads'));
  for (const l of links) {
    const r = await fetch(`${BASE}${l.href}`);
    assert.equal(r.status, 200, `${l.key} ${l.href}`);
    const body = Buffer.from(await r.arrayBuffer());
    assert.ok(body.length > 0, `${l.key}: empty`);
    if (l.key === 'summary') assert.equal(JSON.parse(body.toString()).n_nodes, BROKEN_RUN.nodes);
    if (l.key === 'figure3') assert.match(body.toString(), /<svg/);
  }
  assert.ok(links.find((l) => l.key === 'recording').text.endsWith('.rrd'));
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-downloads.png') });
});

/** Moves the replay slider to frame `k` as a user would (an input event) and waits for it. */
async function slideTo(k) {
  await page.evaluate((v) => {
    const s = document.getElementById('replay-slider');
    s.value = String(v);
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, k);
  await page.waitForFunction((v) => window.__shellfrag.replay.index === v, k, { timeout: 15_000 });
  return page.evaluate(() => ({ ...window.__shellfrag.replay, counters: window.__shellfrag.counters }));
}

test('the replay slider shows the stored frames, play advances them', { timeout: 90_000 }, async () => {
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.replay.frames > 1, null, { timeout: 30_000 });
  assert.ok(await page.isVisible('#replay-slider'));
  const index = await api(`/api/runs/${runId}/frames`);
  assert.equal(index.status, 200);
  const n = index.body.frames.length;
  assert.equal(await page.evaluate(() => window.__shellfrag.replay.frames), n);
  assert.ok(n >= 32 && n <= 128, `${n} stored frames`);
  // Bad indices are named, with the range.
  const word = await api(`/api/runs/${runId}/frames/abc`);
  assert.deepEqual([word.status, word.body.field], [400, 'index']);
  const far = await api(`/api/runs/${runId}/frames/${n}`);
  assert.deepEqual([far.status, far.body.field], [404, 'index']);
  assert.match(far.body.error, new RegExp(`0 \\.\\.= ${n - 1}`));
  const first = await slideTo(0);
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-replay-first.png') });
  const late = await slideTo(n - 1);
  const mid = await slideTo(Math.floor(n / 2));
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-replay-middle.png') });
  assert.equal(first.t, index.body.frames[0].t);
  assert.equal(mid.t, index.body.frames[Math.floor(n / 2)].t);
  // The positions differ between frames (the shell expands), and the cracks with them.
  assert.notDeepEqual(first.positionsSample, mid.positionsSample, 'frame 0 and the middle frame show other positions');
  const r = (p) => Math.hypot(p[0], p[1], p[2]);
  assert.ok(Math.abs(r(mid.positionsSample) - r(first.positionsSample)) > 1e-3, 'the node moved');
  assert.equal(first.counters.brokenBonds, 0, 'nothing broken at t = 0');
  assert.ok(late.counters.brokenBonds > 0, 'broken at the end');
  // Back to the first frame: the cracks drawn later are gone again.
  const again = await slideTo(0);
  assert.equal(again.counters.brokenBonds, 0);
  // Play runs the clock forward.
  await page.selectOption('#replay-speed', '4');
  await page.click('#replay-play');
  await page.waitForFunction(() => window.__shellfrag.replay.index > 2, null, { timeout: 30_000 });
  await page.click('#replay-play');
  assert.equal(await page.evaluate(() => window.__shellfrag.replay.playing), false, 'paused');
  assert.deepEqual(await page.evaluate(() => window.__shellfrag.errors), []);
  assert.deepEqual(pageErrors, []);
});

test('the page measures its own decode and upload cost of a frame', { timeout: 60_000 }, async () => {
  // The quick version of frame_cost.mjs: that it works, not how fast.
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.replay.frames > 1, null, { timeout: 30_000 });
  const cost = await page.evaluate(async (id) => {
    const buf = await (await fetch(`/api/runs/${id}/frames/1`)).arrayBuffer();
    return window.__shellfrag.measureFrameCost(buf, 5);
  }, runId);
  assert.equal(cost.nodes, BROKEN_RUN.nodes);
  for (const k of ['decodeMs', 'uploadMs', 'rasterMs', 'renderMainThreadMs']) assert.ok(Number.isFinite(cost[k]) && cost[k] >= 0, `${k}: ${cost[k]}`);
});

test('each frame drawn shows its positions and fragment colours, as a fresh page does', { timeout: 90_000 }, async () => {
  // Mock frames made from the run's last stored frame (a key frame: q16 positions, every
  // fragment id): one with every fragment id + 1 (the same fragments in other colours, the
  // largest still grey), one with every node its own fragment (every triangle becomes corner
  // tiles), one moved by R/4 along x. Drawn one after another on one page: the colours change
  // where they must, the moved frame looks as on a fresh page and the last frame again as it did
  // at first. A stale upload of the positions or the colours shows as pixels that differ.
  const open = async () => {
    const p = await browser.context.newPage();
    p.on('pageerror', (e) => pageErrors.push(e.message));
    await p.goto(`${BASE}/?fullres&run=${runId}`);
    await p.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.replay.frames > 1, null, { timeout: 30_000 });
    await p.uncheck('#follow'); // the camera stays where the run left it
    await p.evaluate(async () => {
      const { framePositionsOffset } = await import('/protocol.js');
      const { frames } = window.__shellfrag.replay;
      const last = await (await fetch(`/api/runs/${window.__shellfrag.runId}/frames/${frames - 1}`)).arrayBuffer();
      const dv = new DataView(last);
      const n = dv.getUint32(4, true), nf = dv.getUint32(28, true);
      if (nf !== n || (dv.getUint16(2, true) & 48) !== 16) throw new Error('the last stored frame is not a q16 key frame');
      const withIds = (f) => {
        const copy = last.slice(0);
        new Uint32Array(copy, copy.byteLength - 4 * n, n).forEach((id, i, ids) => { ids[i] = f(id, i); });
        return copy;
      };
      const relabelled = withIds((id) => id + 1), ownFragments = withIds((_, i) => i);
      const moved = last.slice(0);
      new Float32Array(moved, framePositionsOffset(moved), 1)[0] += 0.25 * window.__shellfrag.topology.radius;
      const snaps = {};
      const background = (d, k) => Math.abs(d[k] - 0xf3) + Math.abs(d[k + 1] - 0xf4) + Math.abs(d[k + 2] - 0xf6) <= 12;
      window.__snap = (name, buf) => {
        const img = window.__shellfrag.drawFrame({ last, relabelled, ownFragments, moved }[buf]);
        snaps[name] = img;
        let drawn = 0, sx = 0, sy = 0;
        for (let k = 0, q = 0; k < img.data.length; k += 4, q++) {
          if (background(img.data, k)) continue;
          drawn++; sx += q % img.width; sy += Math.floor(q / img.width);
        }
        return { drawn, total: img.width * img.height, cx: sx / drawn, cy: sy / drawn };
      };
      // Pixels of `a` and `b` whose colour differs; of those drawn in both, how many and how
      // many differ; of those drawn in colour (not the largest fragment's grey) in `a`, the same.
      window.__diff = (a, b) => {
        const x = snaps[a].data, y = snaps[b].data;
        let differ = 0, both = 0, recoloured = 0, coloured = 0, colourChanged = 0;
        for (let k = 0; k < x.length; k += 4) {
          const d = x[k] !== y[k] || x[k + 1] !== y[k + 1] || x[k + 2] !== y[k + 2];
          if (d) differ++;
          if (background(x, k) || background(y, k)) continue;
          both++;
          if (d) recoloured++;
          if (Math.max(x[k], x[k + 1], x[k + 2]) - Math.min(x[k], x[k + 1], x[k + 2]) > 30) { coloured++; if (d) colourChanged++; }
        }
        return { differ, both, recoloured, coloured, colourChanged };
      };
      // One byte per pixel (a digest of its colour), base64: small enough to compare pages.
      window.__snapDigest = (name) => {
        const d = snaps[name].data, out = new Uint8Array(d.length / 4);
        for (let k = 0, q = 0; k < d.length; k += 4, q++) out[q] = (d[k] * 31 + d[k + 1] * 7 + d[k + 2]) & 255;
        let s = '';
        for (let q = 0; q < out.length; q += 8192) s += String.fromCharCode(...out.subarray(q, q + 8192));
        return btoa(s);
      };
    });
    return p;
  };
  const p1 = await open();
  const p2 = await open();
  try {
    const snap = (p, name, buf) => p.evaluate(([a, b]) => window.__snap(a, b), [name, buf]);
    const diff = (p, a, b) => p.evaluate(([x, y]) => window.__diff(x, y), [a, b]);
    const first = await snap(p1, 'first', 'last');
    assert.ok(first.drawn > 0.05 * first.total, `shell drawn: ${first.drawn} of ${first.total} pixels`);
    // Other ids for the same fragments: every coloured pixel changes colour (the whole
    // triangles' colours and the corner tiles').
    await snap(p1, 'relabelled', 'relabelled');
    const relabel = await diff(p1, 'first', 'relabelled');
    assert.ok(relabel.coloured > 0.01 * first.drawn, `fragments drawn in colour: ${relabel.coloured} pixels`);
    assert.ok(relabel.colourChanged > 0.8 * relabel.coloured, `recoloured: ${relabel.colourChanged} of ${relabel.coloured} coloured pixels`);
    // Every node its own fragment: the same surface, in other colours.
    const own = await snap(p1, 'own', 'ownFragments');
    assert.ok(Math.abs(own.drawn - first.drawn) < 0.1 * first.drawn, `about the same pixels covered: ${own.drawn} against ${first.drawn}`);
    const recolour = await diff(p1, 'first', 'own');
    assert.ok(recolour.recoloured > 0.5 * recolour.both, `recoloured: ${recolour.recoloured} of ${recolour.both} pixels`);
    // Moved by R/4: the picture moves (the camera stays).
    const moved = await snap(p1, 'moved', 'moved');
    const shift = Math.hypot(moved.cx - first.cx, moved.cy - first.cy);
    assert.ok(shift > 0.02 * Math.sqrt(first.total), `the shell moved on screen: ${shift.toFixed(1)} pixels`);
    // As a fresh page draws the same frame, pixel for pixel (nothing left from the frames before).
    await snap(p2, 'moved', 'moved');
    const [a, b] = (await Promise.all([p1, p2].map((p) => p.evaluate(() => window.__snapDigest('moved'))))).map((s) => Buffer.from(s, 'base64'));
    assert.equal(a.length, b.length);
    let differ = 0;
    for (let q = 0; q < a.length; q++) if (a[q] !== b[q]) differ++;
    assert.ok(differ <= 0.001 * first.total, `the moved frame after the others against a fresh page: ${differ} pixels differ`);
    // And the last frame again as at first.
    await snap(p1, 'again', 'last');
    const back = await diff(p1, 'first', 'again');
    assert.ok(back.differ <= 0.001 * first.total, `the last frame again: ${back.differ} pixels differ from the first time`);
    assert.deepEqual(pageErrors, []);
  } finally {
    await p1.close();
    await p2.close();
  }
});

test('the advanced fields sit behind a closed disclosure and reach the config', { timeout: 30_000 }, async () => {
  await page.goto(`${BASE}/`);
  await page.waitForFunction(() => window.__shellfrag && window.__stats.rafCount > 2 && window.__shellfrag.formBuilt);
  const advanced = ['#f-max-time', '#f-quiet-time', '#f-thickness', '#f-rotational-damping', '#f-fragment-damping', '#f-fragment-damping-start', '#f-dt-fraction', '#f-relax-fraction', '#f-bond-model', '#f-cross-section', '#f-integrator', '#f-placement', '#f-poisson-ratio', '#f-weibull-shape', '#f-radius'];
  assert.equal(await page.evaluate(() => document.getElementById('advanced').open), false, 'closed by default');
  for (const sel of advanced) {
    assert.ok(await page.evaluate((s) => !!document.querySelector(`details#advanced ${s}`), sel), `${sel} inside the disclosure`);
    assert.equal(await page.isVisible(sel), false, `${sel} hidden while closed`);
  }
  // The default scene: the paper's impact config near its critical point.
  const paper = JSON.parse(fs.readFileSync(path.resolve(here, '../../configs/paper-impact.json'), 'utf8'));
  const cfg = await page.evaluate(() => window.__shellfragBuildConfig());
  for (const k of ['bond_model', 'cross_section', 'thickness', 'damping', 'rotational_damping', 'fragment_damping', 'fragment_damping_start', 'dt_fraction', 'relax_fraction', 'max_time', 'quiet_time', 'breaking_strain']) {
    assert.equal(cfg[k], paper[k], k);
  }
  assert.deepEqual(cfg.loading, paper.loading);
  await page.click('#advanced summary');
  for (const sel of advanced) assert.ok(await page.isVisible(sel), `${sel} shown when open`);
  await page.fill('#f-max-time', '7');
  await page.selectOption('#f-integrator', 'gear');
  // Gear cannot take the fragment damping: the server says so at that field.
  await page.click('#start');
  await page.waitForFunction(() => document.querySelector('[data-field="fragment_damping"] .field-error').textContent.includes('velocity_verlet'), null, { timeout: 10_000 });
  await page.fill('#f-fragment-damping', '0');
  await page.selectOption('#f-bond-model', 'spring');
  await page.selectOption('#f-kind', 'pressure');
  await page.fill(strengthInput('pressure'), '0.5');
  await page.check('#f-pressure-vent');
  await page.fill('#f-pressure-leak-speed', '2000');
  // Out of range: the server names the field, and the form shows it there.
  await page.click('#start');
  await page.waitForFunction(() => document.querySelector('[data-field="loading.leak_speed"] .field-error').textContent.includes('1000'), null, { timeout: 10_000 });
  await page.fill('#f-pressure-leak-speed', '0.5');
  const changed = await page.evaluate(() => window.__shellfragBuildConfig());
  assert.equal(changed.max_time, 7);
  assert.equal(changed.integrator, 'gear');
  assert.equal(changed.bond_model, 'spring');
  assert.equal(changed.loading.vent, true);
  assert.equal(changed.loading.leak_speed, 0.5);
  // The server takes it (the form's config is valid as sent).
  const posted = await api('/api/runs', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify({ ...changed, nodes: 200, max_time: 0.1 }) });
  assert.equal(posted.status, 201, JSON.stringify(posted.body));
  await page.screenshot({ path: path.join(ARTIFACTS, 'viewer-advanced.png') });
  await page.selectOption('#f-kind', 'impact');
  await page.reload();
});

test('energies in E* for a dimensionless run, in J for one in SI units', { timeout: 60_000 }, async () => {
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.series.source === 'api', null, { timeout: 30_000 });
  assert.equal(await page.evaluate(() => window.__shellfrag.energyUnit), 'E*');
  const title = await page.textContent('#plot-energy .u-title');
  assert.match(title, /\(E\*\)/);
  assert.doesNotMatch(title, /\(J\)/);
  // The kinetic energy at t = 0 is the energy put in: E0/E* in these units.
  const k0 = await page.evaluate(() => window.__shellfrag.series.firstKinetic);
  assert.ok(Math.abs(k0 - BROKEN_RUN.loading.energy_ratio) < 0.02 * BROKEN_RUN.loading.energy_ratio, `kinetic at t=0: ${k0} E*`);
  const si = await finishedRun({ nodes: 300, radius: 0.05, young: 7e10, density: 2500, thickness: 0.001, max_time: 0.5, loading: { kind: 'impact', energy_ratio: 0.5 } });
  await page.goto(`${BASE}/?run=${si}`);
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.series.source === 'api', null, { timeout: 30_000 });
  assert.equal(await page.evaluate(() => window.__shellfrag.energyUnit), 'J');
  assert.match(await page.textContent('#plot-energy .u-title'), /\(J\)/);
});

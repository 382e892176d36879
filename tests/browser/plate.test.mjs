// The plate loading on the page: the form submits a plate throw, the page draws the plate (its
// square at the height the stream's topology gives, which is checked against the shell's own
// initial positions) under the shell, an impact run shows none, and bad plate inputs show the
// server's message at their field. Real headless Chromium against the real server
// (SHELLFRAG_URL, started by run.sh).
//
//   SHELLFRAG_URL=http://127.0.0.1:3000 node --test tests/browser/plate.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, countNonBackground, api as request, finishedRun, openViewer, strengthInput } from './lib.mjs';

const BASE = (process.env.SHELLFRAG_URL || 'http://127.0.0.1:3000').replace(/\/$/, '');
const here = path.dirname(fileURLToPath(import.meta.url));
const ARTIFACTS = process.env.SHELLFRAG_ARTIFACTS || path.resolve(here, '../artifacts');
const BACKGROUND = [0xf3, 0xf4, 0xf6]; // web/view3d.js BACKGROUND
const GAP = 0.05;

let browser;
let page;
let plateRun;
const pageErrors = [];

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  browser = await launch({ width: 1280, height: 760 });
  page = await openViewer(browser, `${BASE}/?fullres`, pageErrors);
});

after(async () => {
  if (browser) await browser.close();
});

const api = (p, init) => request(BASE, p, init);

async function canvasPixels(name) {
  await page.waitForTimeout(300); // a render after the change
  const png = await page.locator('#viewport canvas').screenshot({ path: path.join(ARTIFACTS, name) });
  return countNonBackground(png, BACKGROUND).differing;
}

/** The lowest z of the run's initial positions and R, from a topology of its own stream. */
async function lowestNode(id) {
  return page.evaluate(async (runId) => {
    const { parseTopology, messageType, MSG_TOPOLOGY } = await import('/protocol.js');
    const ws = new WebSocket(`ws://${location.host}/api/runs/${runId}/stream?fps=1`);
    ws.binaryType = 'arraybuffer';
    const topo = await new Promise((resolve, reject) => {
      ws.onmessage = (ev) => { if (typeof ev.data !== 'string' && messageType(ev.data) === MSG_TOPOLOGY) resolve(parseTopology(ev.data)); };
      ws.onclose = () => reject(new Error('closed before the topology'));
    });
    ws.onclose = null;
    ws.close();
    let z = Infinity;
    for (let i = 2; i < topo.positions.length; i += 3) z = Math.min(z, topo.positions[i]);
    return { z, radius: topo.radius };
  }, id);
}

test('the form submits a plate throw and the page draws the plate under the shell, at its height', { timeout: 180_000 }, async () => {
  await page.selectOption('#f-kind', 'plate');
  assert.equal(await page.isVisible('#loading-plate'), true, 'the plate fields show for the plate loading');
  assert.equal(await page.isVisible('#loading-impact'), false, 'the other kinds\' fields do not');
  await page.fill(strengthInput('plate'), '0.3');
  await page.fill('#f-nodes', '2000');
  await page.fill('#f-plate-gap', String(GAP));
  await page.fill('#f-plate-contact-stiffness', '2');
  await page.fill('#f-plate-friction', '0.2');
  await page.evaluate(() => { document.getElementById('advanced').open = true; });
  await page.fill('#f-max-time', '6');
  const want = { kind: 'plate', energy_ratio: 0.3, gap: GAP, contact_stiffness: 2, friction: 0.2 };
  assert.deepEqual(await page.evaluate(() => window.__shellfragBuildConfig().loading), want);
  const before = await page.evaluate(() => window.__shellfrag.runId);
  await page.click('#start');
  await page.waitForFunction((prev) => window.__shellfrag.runId !== prev && window.__shellfrag.topology && window.__shellfrag.frames > 0,
    before, { timeout: 90_000 });
  plateRun = await page.evaluate(() => window.__shellfrag.runId);
  // The server ran what the form sent.
  const run = await api(`/api/runs/${plateRun}`);
  assert.equal(run.status, 200);
  for (const [k, v] of Object.entries(want)) assert.equal(run.body.config.loading[k], v, `loading.${k}`);

  // The plate drawn: a square 2 R to either side, in the plane GAP R below the lowest node.
  const { z, radius } = await lowestNode(plateRun);
  const zp = z - GAP * radius;
  const drawn = await page.evaluate(() => window.__shellfrag.plate);
  assert.equal(drawn.shown, true, 'the plate is drawn');
  assert.equal(drawn.corners.length, 4);
  for (const [x, y, cz] of drawn.corners) {
    assert.ok(Math.abs(cz - zp) < 1e-5 * radius, `corner at z = ${cz}, the plate at ${zp}`);
    assert.ok(Math.abs(Math.abs(x) - 2 * radius) < 1e-9 && Math.abs(Math.abs(y) - 2 * radius) < 1e-9, `corner (${x}, ${y})`);
  }
  // Under the shell on screen (its normal up), and it covers pixels of its own.
  assert.ok(drawn.centreScreenY > drawn.shellScreenY + 20, `plate centre at y = ${drawn.centreScreenY} px, shell centre at ${drawn.shellScreenY} px`);
  const withPlate = await canvasPixels('plate-shown.png');
  await page.evaluate(() => window.__shellfrag.setPlateHidden(true));
  const without = await canvasPixels('plate-hidden.png');
  await page.evaluate(() => window.__shellfrag.setPlateHidden(false));
  const total = await page.evaluate(() => { const c = document.querySelector('#viewport canvas'); return c.width * c.height; });
  assert.ok(withPlate - without > 0.03 * total, `the plate covers ${withPlate - without} of ${total} pixels`);

  // Not in the projected view (the nodes on the initial sphere), back after it.
  await page.check('#project');
  assert.equal((await page.evaluate(() => window.__shellfrag.plate)).shown, false, 'no plate in the projected view');
  await page.uncheck('#project');
  assert.equal((await page.evaluate(() => window.__shellfrag.plate)).shown, true);

  await page.waitForFunction(() => window.__shellfrag.state === 'completed', null, { timeout: 150_000 });
  await page.waitForTimeout(500);
  await page.screenshot({ path: path.join(ARTIFACTS, 'plate-final.png') });
  assert.equal((await page.evaluate(() => window.__shellfrag.plate)).shown, true, 'the plate stays at the end');
  assert.deepEqual(await page.evaluate(() => window.__shellfrag.errors), []);
});

test('an impact run opened after the plate throw shows no plate', { timeout: 120_000 }, async () => {
  const impact = await finishedRun(BASE, { nodes: 1500, seed: 1, max_time: 1, loading: { kind: 'impact', energy_ratio: 0.5 } });
  await page.click('#refresh-runs');
  await page.click(`#runs li[data-id="${impact}"]`);
  await page.waitForFunction((id) => window.__shellfrag.runId === id && window.__shellfrag.state === 'completed' && window.__shellfrag.frames > 0,
    impact, { timeout: 30_000 });
  assert.equal(await page.evaluate(() => window.__shellfrag.topology.plate), null, 'the topology has no plate');
  assert.deepEqual(await page.evaluate(() => window.__shellfrag.plate), { shown: false, corners: [] });
  await page.screenshot({ path: path.join(ARTIFACTS, 'plate-none.png') });
  // And the plate throw, opened again from the list, has its plate again.
  await page.click(`#runs li[data-id="${plateRun}"]`);
  await page.waitForFunction((id) => window.__shellfrag.runId === id && window.__shellfrag.state === 'completed' && window.__shellfrag.frames > 0,
    plateRun, { timeout: 30_000 });
  assert.equal((await page.evaluate(() => window.__shellfrag.plate)).shown, true, 'the reopened plate throw shows its plate');
});

for (const [label, fill, field] of [
  ['gap -1', ['#f-plate-gap', '-1'], 'loading.gap'],
  ['contact stiffness 0', ['#f-plate-contact-stiffness', '0'], 'loading.contact_stiffness'],
  ['friction 2', ['#f-plate-friction', '2'], 'loading.friction'],
  ['speed -1', ['#f-plate-velocity', '-1'], 'loading.velocity'],
]) {
  test(`invalid plate input (${label}) shows the server's error next to the field`, { timeout: 30_000 }, async () => {
    await page.selectOption('#f-kind', 'plate');
    await page.fill(strengthInput('plate'), '0.3');
    await page.fill('#f-nodes', '2000');
    await page.fill(fill[0], fill[1]);
    const cfg = await page.evaluate(() => window.__shellfragBuildConfig());
    const direct = await api('/api/runs', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(cfg) });
    assert.ok(direct.status === 400 || direct.status === 422, `HTTP ${direct.status}`);
    assert.equal(direct.body.field, field);
    assert.match(direct.body.error, /must be in [[(]/, 'the message gives the allowed range');
    await page.click('#start');
    const err = page.locator(`#loading-plate .field[data-field~="${field}"] .field-error`);
    await err.waitFor({ state: 'visible', timeout: 10_000 });
    assert.equal((await err.textContent()).trim(), direct.body.error);
    await page.screenshot({ path: path.join(ARTIFACTS, `plate-error-${field}.png`) });
    await page.fill(fill[0], { 'loading.gap': String(GAP), 'loading.contact_stiffness': '1', 'loading.friction': '0' }[field] || '');
  });
}

test('no uncaught errors on the page', () => {
  assert.deepEqual(pageErrors, []);
});

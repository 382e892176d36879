// A finished run's crack events on the page: markers on the 3D and the projected view (drawn
// once the time on screen has reached them), a strip of ticks under the replay slider, and a
// click on a tick showing the first stored frame at or after its event. Real headless
// Chromium against the real server (SHELLFRAG_URL, started by run.sh).
//
//   SHELLFRAG_URL=http://127.0.0.1:3000 node --test tests/browser/events.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, api as request, finishedRun } from './lib.mjs';

const BASE = (process.env.SHELLFRAG_URL || 'http://127.0.0.1:3000').replace(/\/$/, '');
const here = path.dirname(fileURLToPath(import.meta.url));
const ARTIFACTS = process.env.SHELLFRAG_ARTIFACTS || path.resolve(here, '../artifacts');
// The paper's impact config, small and above its critical point so that it breaks quickly.
const BROKEN_RUN = {
  nodes: 2000, seed: 3, bond_model: 'beam', cross_section: 'triangles', thickness: 0.02, damping: 0.1,
  rotational_damping: 0.3, max_time: 12, quiet_time: 3, loading: { kind: 'impact', energy_ratio: 0.6 },
};
const MARKED = ['nucleation', 'merger', 'separation'];

let browser;
let page;
let runId;
let file;
const pageErrors = [];

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  runId = await finishedRun(BASE, BROKEN_RUN);
  file = (await request(BASE, `/api/runs/${runId}/events.json`)).body;
  browser = await launch({ width: 1400, height: 860 });
  page = browser.context.pages()[0] || (await browser.context.newPage());
  page.on('pageerror', (e) => pageErrors.push(e.message));
  await page.goto(`${BASE}/?fullres&run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.events.ticks > 0, null, { timeout: 30_000 });
});

after(async () => {
  if (browser) await browser.close();
});

/**
 * The view drawn with its markers and without: how many pixels differ, and how many of those
 * have a marker's colour or its black rim in the drawing with markers.
 */
const markerPixels = () => page.evaluate((colours) => {
  const h = window.__shellfrag;
  h.setMarkersHidden(false);
  const on = h.drawnPixels().data;
  h.setMarkersHidden(true);
  const off = h.drawnPixels().data;
  h.setMarkersHidden(false);
  let differ = 0, marker = 0;
  for (let k = 0; k < on.length; k += 4) {
    if (on[k] === off[k] && on[k + 1] === off[k + 1] && on[k + 2] === off[k + 2]) continue;
    differ++;
    if ([...colours, [0, 0, 0]].some((c) => Math.abs(on[k] - c[0]) + Math.abs(on[k + 1] - c[1]) + Math.abs(on[k + 2] - c[2]) < 24)) marker++;
  }
  return { differ, marker };
}, [[0xf5, 0x9e, 0x0b], [0xc0, 0x26, 0xd3], [0x05, 0x96, 0x69]]);

test('the stream brings the events, one tick and one marker per nucleation, merger and separation', { timeout: 60_000 }, async () => {
  const marked = file.events.filter((e) => MARKED.includes(e.kind));
  assert.ok(file.counts.nucleations > 0 && file.counts.separations > 0, JSON.stringify(file.counts));
  const got = await page.evaluate(() => window.__shellfrag.events);
  assert.equal(got.received, file.events.length);
  assert.equal(got.marked, marked.length);
  assert.equal(got.ticks, marked.length);
  // At the end of the run every marker is shown.
  assert.equal(got.shown, marked.length);
  const kinds = await page.$$eval('#event-ticks .event-tick', (ts) => ts.map((t) => t.dataset.kind));
  assert.deepEqual(kinds, marked.map((e) => e.kind));
  assert.ok(await page.isVisible('#event-strip'));
});

test('markers are drawn on the 3D and the projected view', { timeout: 60_000 }, async () => {
  for (const projected of [false, true]) {
    await page.setChecked('#project', projected);
    const { differ, marker } = await markerPixels();
    const view = projected ? 'projected' : '3D';
    assert.ok(differ > 100, `${view} view: ${differ} pixels differ with the markers`);
    assert.ok(marker > 0.9 * differ, `${view} view: ${marker} of ${differ} in a marker's colours`);
    await page.screenshot({ path: path.join(ARTIFACTS, projected ? 'viewer-events-projected.png' : 'viewer-events.png') });
  }
  await page.setChecked('#project', false);
});

test('clicking a tick shows the first stored frame at or after its event, with the markers up to then', { timeout: 60_000 }, async () => {
  const frames = (await request(BASE, `/api/runs/${runId}/frames`)).body.frames;
  const marked = file.events.filter((e) => MARKED.includes(e.kind));
  const tr = file.transit_time;
  // A merger if there is one, else the last nucleation: an event in the middle of the story.
  const k = Math.max(marked.findIndex((e) => e.kind === 'merger'), 0) || marked.length - 1;
  const e = marked[k];
  const want = frames.findIndex((f) => f.t >= e.time / tr - 1e-9);
  assert.ok(want > 0, `event at ${e.time / tr} R/c, frames ${frames[0].t} .. ${frames[frames.length - 1].t}`);
  // Ticks of events close in time overlap: the click goes to this one's element.
  await page.locator('#event-ticks .event-tick').nth(k).dispatchEvent('click');
  await page.waitForFunction((w) => window.__shellfrag.replay.index === w, want, { timeout: 15_000 });
  const got = await page.evaluate(() => window.__shellfrag.events);
  const upTo = marked.filter((m) => m.time <= frames[want].t * tr * (1 + 1e-12)).length;
  assert.equal(got.shown, upTo);
  assert.ok(got.shown > k && got.shown < marked.length, `${got.shown} of ${marked.length} shown`);
  // Back to t = 0: no marker.
  await page.evaluate(() => {
    const s = document.getElementById('replay-slider');
    s.value = '0';
    s.dispatchEvent(new Event('input', { bubbles: true }));
  });
  await page.waitForFunction(() => window.__shellfrag.replay.index === 0, null, { timeout: 15_000 });
  assert.equal((await page.evaluate(() => window.__shellfrag.events)).shown, marked.filter((m) => m.time <= frames[0].t * tr).length);
  assert.deepEqual(await page.evaluate(() => window.__shellfrag.errors), []);
  assert.deepEqual(pageErrors, []);
});

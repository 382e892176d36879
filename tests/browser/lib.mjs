// Shared helpers of the browser test and the frame-rate measurement: start the Debian Chromium
// headless through playwright-core, count non-background pixels of a PNG, find holes.

import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

export const CHROMIUM_ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--disable-quic',
  '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync',
];

/** A persistent context in a fresh, temporary profile directory; close() removes it. */
export async function launch({ width = 1400, height = 860 } = {}) {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'shellfrag-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: { width, height },
  });
  const close = async () => {
    await context.close().catch(() => {});
    fs.rmSync(profile, { recursive: true, force: true });
  };
  return { context, close };
}

/** Per pixel of a PNG: 1 where its colour differs from `bg` ([r, g, b]) by more than `tol`. */
function drawnMask(pngBuffer, bg, tol) {
  const png = PNG.sync.read(pngBuffer);
  const d = png.data;
  const mask = new Uint8Array(png.width * png.height);
  for (let p = 0, i = 0; p < mask.length; p++, i += 4) {
    mask[p] = Math.abs(d[i] - bg[0]) > tol || Math.abs(d[i + 1] - bg[1]) > tol || Math.abs(d[i + 2] - bg[2]) > tol ? 1 : 0;
  }
  return { mask, width: png.width, height: png.height };
}

/** Number of pixels of a PNG whose colour differs from `bg` ([r, g, b]) by more than `tol`. */
export function countNonBackground(pngBuffer, bg, tol = 12) {
  const { mask } = drawnMask(pngBuffer, bg, tol);
  let n = 0;
  for (let p = 0; p < mask.length; p++) n += mask[p];
  return { differing: n, total: mask.length };
}

/**
 * Holes: pixels showing the background in `pngBuffer` that lie inside what `referencePng` (same
 * size) draws, at least `margin` pixels away from any background pixel of the reference (so a
 * silhouette a pixel off does not count).
 */
export function countHoles(pngBuffer, referencePng, bg, margin = 4, tol = 12) {
  const a = drawnMask(pngBuffer, bg, tol), ref = drawnMask(referencePng, bg, tol);
  const { width: w, height: h } = ref;
  let holes = 0;
  for (let y = margin; y < h - margin; y++) {
    for (let x = margin; x < w - margin; x++) {
      if (a.mask[y * w + x] || !ref.mask[y * w + x]) continue;
      let inside = true;
      for (let dy = -margin; inside && dy <= margin; dy++) {
        for (let dx = -margin; dx <= margin; dx++) if (!ref.mask[(y + dy) * w + x + dx]) { inside = false; break; }
      }
      if (inside) holes++;
    }
  }
  return holes;
}

/** A JSON request to the server at `base`: its status and parsed body. */
export async function api(base, p, init) {
  const r = await fetch(`${base}${p}`, init);
  return { status: r.status, body: await r.json() };
}

/** Posts `config` to the server at `base` and waits until the run has finished; its id. */
export async function finishedRun(base, config) {
  const post = { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(config) };
  const { status, body } = await api(base, '/api/runs', post);
  if (status !== 201) throw new Error(`POST /api/runs: HTTP ${status} ${JSON.stringify(body)}`);
  for (let k = 0; k < 900; k++) {
    const run = await api(base, `/api/runs/${body.id}`);
    if (run.body.state === 'completed') return body.id;
    if (!['queued', 'running'].includes(run.body.state)) throw new Error(`run ${body.id}: ${run.body.state} ${run.body.error}`);
    await new Promise((r) => setTimeout(r, 200));
  }
  throw new Error(`run ${body.id} did not finish`);
}

/** Opens `url` in the browser's first page, collecting uncaught errors into `pageErrors`, and
 *  waits until the page's frame loop runs. */
export async function openViewer(browser, url, pageErrors) {
  const page = browser.context.pages()[0] || (await browser.context.newPage());
  page.on('pageerror', (e) => pageErrors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') console.log(`[page] ${m.text()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.__shellfrag && window.__stats && window.__stats.rafCount > 2 && window.__shellfrag.formBuilt);
  return page;
}

/** The form's input of a loading kind's strength in natural units (E0/E* or P0/P*). */
export const strengthInput = (kind) => (kind === 'pressure' ? '#f-pressure-pressure-ratio' : `#f-${kind}-energy-ratio`);

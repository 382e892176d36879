// Shared helpers of the browser test and the frame-rate measurement: start the Debian Chromium
// headless through playwright-core, count non-background pixels of a PNG.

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

/** Number of pixels of a PNG whose colour differs from `bg` ([r, g, b]) by more than `tol`. */
export function countNonBackground(pngBuffer, bg, tol = 12) {
  const png = PNG.sync.read(pngBuffer);
  let n = 0;
  const d = png.data;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - bg[0]) > tol || Math.abs(d[i + 1] - bg[1]) > tol || Math.abs(d[i + 2] - bg[2]) > tol) n++;
  }
  return { differing: n, total: png.width * png.height };
}

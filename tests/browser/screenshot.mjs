// The README's picture of the page: starts a run from the form of a running server, waits until
// the shell has broken up and the run has finished, and saves the page as a PNG.
//
//   node tests/browser/screenshot.mjs http://127.0.0.1:3000 docs/img/viewer.png [nodes] [E0/E*] [loading]
//
// The form's other fields keep their defaults (the paper's impact config); `loading` is the
// form's Loading (impact, default, or plate). docs/img/viewer.png is `... 10000 0.2`,
// docs/img/plate_page.png `... 2000 2 plate`, each reduced to 256 colours with
// `pngquant --quality 70-95 --speed 1` (Debian package pngquant).

import { launch, strengthInput } from './lib.mjs';

const [base = 'http://127.0.0.1:3000', out = 'viewer.png', nodes = '20000', strength = '1.2', kind = 'impact'] =
  process.argv.slice(2);

const browser = await launch({ width: 1280, height: 760 });
try {
  const page = browser.context.pages()[0] || (await browser.context.newPage());
  await page.goto(`${base.replace(/\/$/, '')}/`);
  await page.waitForFunction(() => window.__shellfrag && window.__stats && window.__stats.rafCount > 2 && window.__shellfrag.formBuilt);
  await page.selectOption('#f-kind', kind);
  await page.fill(strengthInput(kind), strength);
  await page.fill('#f-nodes', nodes);
  const before = await page.evaluate(() => window.__shellfrag.runId);
  await page.click('#start');
  await page.waitForFunction((prev) => window.__shellfrag.runId !== prev && window.__shellfrag.topology,
    before, { timeout: 120_000 });
  await page.waitForFunction(() => window.__shellfrag.state === 'completed', null, { timeout: 600_000 });
  // Let the last frame, the F(m) plot and the counters settle.
  await page.waitForTimeout(1500);
  await page.screenshot({ path: out });
  const state = await page.evaluate(() => ({ counters: window.__shellfrag.counters, errors: window.__shellfrag.errors }));
  console.log(JSON.stringify(state));
} finally {
  await browser.close();
}

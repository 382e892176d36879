// The page on a server started with --token: it asks for the token once (again after a wrong
// one), trades it for the server's HttpOnly, SameSite cookie, and then its API requests, the
// stream's WebSocket and the download links work; a reload does not ask again. Real headless
// Chromium against the real server (SHELLFRAG_TOKEN_URL and SHELLFRAG_TOKEN, from run.sh).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launch } from './lib.mjs';

const BASE = (process.env.SHELLFRAG_TOKEN_URL || 'http://127.0.0.1:3001').replace(/\/$/, '');
const TOKEN = process.env.SHELLFRAG_TOKEN_VALUE || '';
const RUN = { nodes: 500, seed: 2, max_time: 1, record: true, loading: { kind: 'impact', energy_ratio: 0.5 } };

let browser;
let page;
const pageErrors = [];

/** A finished run posted with the bearer header (no page involved); its id. */
async function finishedRun() {
  const auth = { authorization: `Bearer ${TOKEN}` };
  const r = await fetch(`${BASE}/api/runs`, { method: 'POST', headers: { ...auth, 'content-type': 'application/json' }, body: JSON.stringify(RUN) });
  assert.equal(r.status, 201, await r.clone().text());
  const { id } = await r.json();
  for (let k = 0; k < 300; k++) {
    const s = await (await fetch(`${BASE}/api/runs/${id}`, { headers: auth })).json();
    if (s.state === 'completed') return id;
    assert.ok(['queued', 'running'].includes(s.state), JSON.stringify(s));
    await new Promise((res) => setTimeout(res, 200));
  }
  throw new Error(`run ${id} did not finish`);
}

before(async () => {
  assert.ok(TOKEN.length >= 16, 'SHELLFRAG_TOKEN_VALUE must hold the server\'s token');
  browser = await launch({ width: 1200, height: 800 });
  page = browser.context.pages()[0] || (await browser.context.newPage());
  page.on('pageerror', (e) => pageErrors.push(e.message));
});

after(async () => {
  if (browser) await browser.close();
});

test('the page asks for the token, refuses a wrong one, and works with the right one', { timeout: 90_000 }, async () => {
  const id = await finishedRun();
  await page.goto(`${BASE}/?run=${id}`);
  await page.waitForSelector('#token-dialog[open]', { timeout: 15_000 });
  assert.equal(await page.evaluate(() => window.__shellfrag.formBuilt), false, 'the form waits for access');

  await page.fill('#token-input', `${TOKEN}x`);
  await page.click('#token-submit');
  await page.waitForFunction(() => document.querySelector('#token-dialog[open]') && document.getElementById('token-error').textContent === 'wrong token', null, { timeout: 15_000 });

  await page.fill('#token-input', TOKEN);
  await page.click('#token-submit');
  await page.waitForFunction(() => window.__shellfrag.formBuilt, null, { timeout: 15_000 });
  assert.equal(await page.isVisible('#token-dialog'), false);
  // The run opened from ?run=ID came through the stream's WebSocket, which has no header.
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.lastSummary, null, { timeout: 30_000 });
  assert.match(await page.textContent('#server-status'), /^server v/);

  // The token went into an HttpOnly, SameSite cookie for /api: no script of the page can read it.
  const cookies = await browser.context.cookies(`${BASE}/api/health`);
  const c = cookies.find((x) => x.name === 'shellfrag_token');
  assert.ok(c, JSON.stringify(cookies));
  assert.equal(c.httpOnly, true);
  assert.equal(c.sameSite, 'Strict');
  assert.equal(c.path, '/api');
  assert.equal(await page.evaluate(() => document.cookie.includes('shellfrag_token')), false);

  // A download link works as it is (the browser sends the cookie with it).
  const href = await page.getAttribute('#download-links a[data-key="recording"]', 'href');
  assert.ok(href, 'a recording link');
  const status = await page.evaluate(async (u) => (await fetch(u)).status, href);
  assert.equal(status, 200);

  // Asked once: a reload goes straight to the page.
  await page.reload();
  await page.waitForFunction(() => window.__shellfrag && window.__shellfrag.formBuilt, null, { timeout: 15_000 });
  assert.equal(await page.isVisible('#token-dialog'), false);
  assert.deepEqual(pageErrors, []);
});

// A finished run's replay as a video file: the page's video dialog encodes it with WebCodecs
// and mediabunny in real headless Chromium; ffprobe and ffmpeg (Debian's) read the file back:
// codec, size, frame count and duration as asked, the first frame shows the shell, the last one
// differs from it. WebM (VP9) always; MP4 (H.264) where this Chromium encodes it.
//
//   SHELLFRAG_URL=http://127.0.0.1:3000 node --test tests/browser/video.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launch, finishedRun } from './lib.mjs';
import { makeVideo, probe, frameRgb, meanDifference, drawnShare } from './video_lib.mjs';

const BASE = (process.env.SHELLFRAG_URL || 'http://127.0.0.1:3000').replace(/\/$/, '');
const here = path.dirname(fileURLToPath(import.meta.url));
const ARTIFACTS = process.env.SHELLFRAG_ARTIFACTS || path.resolve(here, '../artifacts');
// The page's background (view3d.js BACKGROUND, 0xf3f4f6).
const BACKGROUND = [0xf3, 0xf4, 0xf6];
// The paper's beams, small and well above their critical point: broken within a few R/c.
const RUN = {
  nodes: 2000, seed: 3, bond_model: 'beam', cross_section: 'triangles', thickness: 0.02, damping: 0.1,
  rotational_damping: 0.3, max_time: 6, quiet_time: 3, loading: { kind: 'impact', energy_ratio: 0.6 },
};

let browser;
let page;
let runId;
let dir;
const pageErrors = [];

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'shellfrag-video-'));
  runId = await finishedRun(BASE, RUN);
  browser = await launch({ width: 1400, height: 860 });
  page = browser.context.pages()[0] || (await browser.context.newPage());
  page.on('pageerror', (e) => pageErrors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') console.log(`[page] ${m.text()}`); });
  await page.goto(`${BASE}/?run=${runId}`);
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.replay.frames > 1, null, { timeout: 60_000 });
});

after(async () => {
  if (browser) await browser.close();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

/** The frames the page must encode: the replay's span at `speed` R/c per second and `fps`. */
async function expectedFrames(speed, fps) {
  const r = await fetch(`${BASE}/api/runs/${runId}/frames`).then((x) => x.json());
  const span = r.frames[r.frames.length - 1].t - r.frames[0].t;
  return { span, frames: Math.ceil((span * fps) / speed - 1e-9) + 1 };
}

/** Checks a made video against what was asked, and its first and last frames. */
function checkVideo(file, { codec, width, height, fps, frames }) {
  const p = probe(file);
  console.log(`${path.basename(file)}: ${JSON.stringify(p)}, ${fs.statSync(file).size} bytes`);
  assert.equal(p.codec, codec);
  assert.equal(p.width, width);
  assert.equal(p.height, height);
  assert.equal(p.frames, frames, 'frames decoded');
  assert.ok(Math.abs(p.duration - frames / fps) <= 1.01 / fps, `duration ${p.duration} s, asked ${frames / fps} s`);
  const first = frameRgb(file, 0);
  const last = frameRgb(file, frames - 1);
  assert.equal(first.length, width * height * 3);
  const shell = drawnShare(first, BACKGROUND);
  assert.ok(shell > 0.02, `the first frame shows the shell (${(100 * shell).toFixed(1)} % of its pixels drawn)`);
  const diff = meanDifference(first, last);
  assert.ok(diff > 1, `the last frame differs from the first (mean difference ${diff.toFixed(2)} per byte)`);
}

test('the replay as a WebM (VP9) video: size, frame count and duration as asked', { timeout: 300_000 }, async () => {
  const fps = 24;
  const speed = 4;
  const { span, frames } = await expectedFrames(speed, fps);
  assert.ok(span > 3, `the replay spans ${span} R/c`);
  const shot = path.join(ARTIFACTS, 'viewer-video-dialog.png');
  const { file, last } = await makeVideo(page, dir, { format: 'webm', size: '640x360', fps, speed, screenshot: shot });
  assert.ok(file, 'WebM (VP9) is encodable in Chromium');
  assert.match(path.basename(file), /\.webm$/);
  assert.equal(last.frames, frames);
  checkVideo(file, { codec: 'vp9', width: 640, height: 360, fps, frames });
  // The view is back at its own size once the video is made.
  const px = await page.evaluate(() => window.__shellfrag.drawnPixels());
  assert.notEqual(`${px.width}x${px.height}`, '640x360');
  assert.deepEqual(pageErrors, []);
});

test('the replay as an MP4 (H.264) video where Chromium encodes H.264', { timeout: 300_000 }, async () => {
  const fps = 25;
  const speed = 6;
  const { frames } = await expectedFrames(speed, fps);
  const { file, last } = await makeVideo(page, dir, { format: 'mp4', size: '854x480', fps, speed, caption: false });
  if (!file) {
    console.log('this Chromium cannot encode H.264 at 854x480: the MP4 option is disabled, as it should be');
    const disabled = await page.$eval('#video-format option[value="mp4"]', (o) => o.disabled);
    assert.ok(disabled);
    return;
  }
  assert.equal(last.frames, frames);
  checkVideo(file, { codec: 'h264', width: 854, height: 480, fps, frames });
  assert.deepEqual(pageErrors, []);
});

test('a speed out of range or too many frames is refused at the field; a video is drawn at its size; Cancel stops it', { timeout: 120_000 }, async () => {
  await page.click('#replay-video');
  await page.waitForSelector('#video-dialog[open]');
  await page.selectOption('#video-fps', '60');
  for (const [speed, want] of [['0', /R\/c per second: from 0.01 to 1000/], ['0.01', /R\/c per second: \d+ frames, at most 36000/]]) {
    await page.fill('#video-speed', speed);
    await page.waitForFunction((re) => new RegExp(re).test(document.getElementById('video-info').textContent), want.source);
    assert.ok(await page.$eval('#video-make', (b) => b.disabled), `Make is disabled at speed ${speed}`);
  }
  // A long video (6 R/c at 0.1 R/c per second, 60 fps: about 3600 frames), cancelled early.
  await page.fill('#video-speed', '0.1');
  await page.selectOption('#video-size', '640x360');
  await page.waitForFunction(() => !document.getElementById('video-make').disabled);
  const before = await page.evaluate(() => window.__shellfrag.video);
  await page.click('#video-make');
  await page.waitForFunction(() => document.getElementById('video-progress').value >= 5);
  // The dynamic resolution is off meanwhile: the view draws the video's size, one pixel per pixel.
  const during = await page.evaluate(() => {
    window.__shellfrag.setResolutionScale(0.5);
    const px = window.__shellfrag.drawnPixels();
    return { scale: window.__shellfrag.resolutionScale, size: `${px.width}x${px.height}` };
  });
  assert.deepEqual(during, { scale: 1, size: '640x360' });
  await page.click('#video-close');
  await page.waitForFunction(() => document.getElementById('video-status').textContent === 'cancelled', null, { timeout: 30_000 });
  assert.deepEqual(await page.evaluate(() => window.__shellfrag.video), before, 'no video recorded');
  const px = await page.evaluate(() => window.__shellfrag.drawnPixels());
  assert.notEqual(`${px.width}x${px.height}`, '640x360', 'the view is back at its own size');
  await page.click('#video-close');
  assert.equal(await page.$('#video-dialog[open]'), null);
  assert.deepEqual(pageErrors, []);
});

// Times the video of the README's run: the page's default form (the server's defaults,
// configs/paper-impact.json) on `nodes` nodes (default 10^4) to its stop (about 23 R/c), made
// by the page at 1280x720, 30 fps, 1 R/c per second of video, as WebM (VP9) and MP4 (H.264).
// Prints the time each took and what ffprobe reads back. On demand, not in CI:
//
//   tests/browser/run.sh video [nodes]     (or: node video_time.mjs URL [nodes])

import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { launch, finishedRun } from './lib.mjs';
import { makeVideo, probe } from './video_lib.mjs';

const BASE = (process.argv[2] || 'http://127.0.0.1:3000').replace(/\/$/, '');
const NODES = Number(process.argv[3] || 10000);

const t0 = Date.now();
const id = await finishedRun(BASE, { nodes: NODES });
const run = await fetch(`${BASE}/api/runs/${id}`).then((r) => r.json());
console.log(`run ${id}: ${NODES} nodes, stopped at ${run.summary?.sim_time_natural?.toFixed(2)} R/c (${run.summary?.stop_reason}), ${((Date.now() - t0) / 1000).toFixed(1)} s`);
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'shellfrag-video-time-'));
const browser = await launch({ width: 1400, height: 860 });
try {
  const page = browser.context.pages()[0] || (await browser.context.newPage());
  page.on('pageerror', (e) => console.log(`[page error] ${e.message}`));
  await page.goto(`${BASE}/?run=${id}`);
  await page.waitForFunction(() => window.__shellfrag.state === 'completed' && window.__shellfrag.replay.frames > 1, null, { timeout: 120_000 });
  for (const format of ['webm', 'mp4']) {
    const { file, last } = await makeVideo(page, dir, { format, size: '1280x720', fps: 30, speed: 1 });
    if (!file) { console.log(`${format}: not encodable in this browser`); continue; }
    const p = probe(file);
    console.log(`${format}: made in ${(last.ms / 1000).toFixed(1)} s: ${last.frames} frames, ${(last.bytes / 1e6).toFixed(1)} MB; ffprobe: ${p.codec} ${p.width}x${p.height}, ${p.frames} frames, ${p.duration.toFixed(2)} s`);
  }
} finally {
  await browser.close();
  fs.rmSync(dir, { recursive: true, force: true });
}

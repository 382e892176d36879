// Making a video of a finished run's replay through the page's video dialog, and reading a
// video file back with ffprobe / ffmpeg (Debian's ffmpeg): shared by video.test.mjs and the
// timing of the README run's video (video_time.mjs).

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';

/**
 * On `page` (a finished run open, its replay loaded): opens the video dialog, sets `format`
 * ('webm' | 'mp4'), `size` ('1280x720'), `fps`, `speed` (R/c per second) and `caption`, makes
 * the video and saves the download to `dir`. Returns { file, last } (`last`: the page's
 * record of the video, with `ms` the time taken).
 */
export async function makeVideo(page, dir, { format, size, fps, speed, caption = true, screenshot = null }) {
  await page.click('#replay-video');
  await page.waitForSelector('#video-dialog[open]');
  await page.selectOption('#video-size', size);
  await page.selectOption('#video-fps', String(fps));
  await page.fill('#video-speed', String(speed));
  await page.setChecked('#video-caption', caption);
  await page.waitForFunction((f) => !document.querySelector(`#video-format option[value="${f}"]`).disabled
    || document.getElementById('video-info').textContent.includes('frames'), format);
  const encodable = await page.$eval(`#video-format option[value="${format}"]`, (o) => !o.disabled);
  if (!encodable) {
    await page.click('#video-close');
    return { file: null, last: null };
  }
  await page.selectOption('#video-format', format);
  if (screenshot) await page.screenshot({ path: screenshot });
  const before = await page.evaluate(() => window.__shellfrag.video);
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 600_000 }),
    page.click('#video-make'),
  ]);
  const file = path.join(dir, download.suggestedFilename());
  await download.saveAs(file);
  await page.waitForFunction((b) => window.__shellfrag.video && window.__shellfrag.video !== b, before);
  const last = await page.evaluate(() => window.__shellfrag.video);
  await page.click('#video-close');
  return { file, last };
}

/** ffprobe's view of the first video stream: codec, width, height, frames (decoded), duration (s). */
export function probe(file) {
  const out = execFileSync('ffprobe', [
    '-v', 'error', '-select_streams', 'v:0', '-count_frames',
    '-show_entries', 'stream=codec_name,width,height,nb_read_frames:format=duration', '-of', 'json', file,
  ]).toString();
  const j = JSON.parse(out);
  const s = j.streams[0];
  return { codec: s.codec_name, width: s.width, height: s.height, frames: Number(s.nb_read_frames), duration: Number(j.format.duration) };
}

/** Frame `n` of `file` as RGB bytes (width x height x 3). */
export function frameRgb(file, n) {
  return execFileSync('ffmpeg', [
    '-v', 'error', '-i', file, '-vf', `select=eq(n\\,${n})`, '-frames:v', '1', '-f', 'rawvideo', '-pix_fmt', 'rgb24', '-',
  ], { maxBuffer: 64 << 20 });
}

/** Mean absolute difference per byte of two equal-sized frames. */
export function meanDifference(a, b) {
  if (a.length !== b.length || a.length === 0) throw new Error(`frames of ${a.length} and ${b.length} bytes`);
  let sum = 0;
  for (let i = 0; i < a.length; i++) sum += Math.abs(a[i] - b[i]);
  return sum / a.length;
}

/** Share of the pixels of an RGB frame whose colour differs from `bg` ([r, g, b]) by more than `tol`. */
export function drawnShare(rgb, bg, tol = 16) {
  let drawn = 0;
  for (let i = 0; i < rgb.length; i += 3) {
    if (Math.abs(rgb[i] - bg[0]) > tol || Math.abs(rgb[i + 1] - bg[1]) > tol || Math.abs(rgb[i + 2] - bg[2]) > tol) drawn++;
  }
  return drawn / (rgb.length / 3);
}

export function fileBytes(file) {
  return fs.statSync(file).size;
}

// A video file from a sequence of drawn frames: each frame is encoded with WebCodecs'
// VideoEncoder at an explicit timestamp (k / fps), and mediabunny muxes the packets into WebM
// (VP9) or MP4 (H.264). Not MediaRecorder: it records in real time, drops frames when drawing
// is slow, and writes WebM without a duration; here a slow frame only makes the export slower.
// mediabunny is imported when a video is made, so the page works without it.

/** The containers and codecs offered, by key. `codec` is WebCodecs' codec string. */
export const VIDEO_FORMATS = {
  webm: { label: 'WebM (VP9)', muxCodec: 'vp9', codec: 'vp09.00.40.08', mime: 'video/webm', ext: 'webm' },
  // Constrained baseline, level 4.2 (up to 1920x1080 at 60 fps): what OpenH264 encodes.
  mp4: { label: 'MP4 (H.264)', muxCodec: 'avc', codec: 'avc1.42E02A', mime: 'video/mp4', ext: 'mp4' },
};

/** The largest frame offered: 1920 x 1080. */
export const MAX_WIDTH = 1920;
export const MAX_HEIGHT = 1080;

/** The most frames a video may have: 10 minutes at 60 fps. */
export const MAX_FRAMES = 36000;

/** Bits per second for `width` x `height` at `fps`: about 0.15 bit per pixel and frame. */
export function bitrateFor(width, height, fps) {
  return Math.round(0.15 * width * height * fps);
}

function encoderConfig(key, width, height, fps) {
  const f = VIDEO_FORMATS[key];
  const config = { codec: f.codec, width, height, framerate: fps, bitrate: bitrateFor(width, height, fps), latencyMode: 'quality' };
  if (f.muxCodec === 'avc') config.avc = { format: 'avc' };
  return config;
}

/** The keys of VIDEO_FORMATS this browser can encode at `width` x `height` and `fps`. */
export async function encodableFormats(width, height, fps) {
  if (typeof VideoEncoder === 'undefined') return [];
  const keys = [];
  for (const key of Object.keys(VIDEO_FORMATS)) {
    try {
      const r = await VideoEncoder.isConfigSupported(encoderConfig(key, width, height, fps));
      if (r.supported) keys.push(key);
    } catch (e) {
      // An unknown codec string throws in some browsers: not encodable.
    }
  }
  return keys;
}

/**
 * The frames of a video of simulated times `tStart`..`tEnd` (R/c) at `speed` R/c per second of
 * video and `fps`: frame k shows `tStart + k * speed / fps`, and one last frame shows `tEnd`.
 * Returns { times, duration } (duration in seconds: frames / fps).
 */
export function videoTimes(tStart, tEnd, speed, fps) {
  const span = Math.max(0, tEnd - tStart);
  const n = Math.ceil((span * fps) / speed - 1e-9) + 1;
  const times = Array.from({ length: n }, (_, k) => Math.min(tEnd, tStart + (k * speed) / fps));
  return { times, duration: n / fps };
}

/**
 * Encodes `frames` frames of `width` x `height` at `fps` into format `key` and returns a Blob.
 * `draw(k)` draws frame k and resolves to a CanvasImageSource of that size; `onProgress(k, n)`
 * is told after each frame; `isCancelled()` stops the export (it then rejects with
 * 'cancelled').
 */
export async function encodeVideo({ key, width, height, fps, frames, draw, onProgress = () => {}, isCancelled = () => false }) {
  const f = VIDEO_FORMATS[key];
  if (!f) throw new Error(`format: ${key} is not one of ${Object.keys(VIDEO_FORMATS).join(', ')}`);
  if (!(width >= 16 && width <= MAX_WIDTH && height >= 16 && height <= MAX_HEIGHT)) {
    throw new Error(`size: ${width}x${height} is outside 16x16..${MAX_WIDTH}x${MAX_HEIGHT}`);
  }
  const mb = await import('mediabunny');
  const output = new mb.Output({
    format: f.muxCodec === 'avc' ? new mb.Mp4OutputFormat({ fastStart: 'in-memory' }) : new mb.WebMOutputFormat(),
    target: new mb.BufferTarget(),
  });
  const source = new mb.EncodedVideoPacketSource(f.muxCodec);
  output.addVideoTrack(source, { frameRate: fps });
  await output.start();

  // Packets go to the muxer in the order the encoder gives them; `muxing` chains the adds.
  let muxing = Promise.resolve();
  let failure = null;
  const encoder = new VideoEncoder({
    output: (chunk, meta) => {
      const packet = mb.EncodedPacket.fromEncodedChunk(chunk);
      muxing = muxing.then(() => source.add(packet, meta)).catch((e) => { failure = failure || e; });
    },
    error: (e) => { failure = failure || e; },
  });
  encoder.configure(encoderConfig(key, width, height, fps));
  const frameUs = 1e6 / fps;
  // A key frame every two seconds, so a slide can start the video anywhere.
  const keyEvery = Math.max(1, Math.round(2 * fps));
  try {
    for (let k = 0; k < frames; k++) {
      if (isCancelled()) throw new Error('cancelled');
      if (failure) throw failure;
      const image = await draw(k);
      const frame = new VideoFrame(image, { timestamp: Math.round(k * frameUs), duration: Math.round(frameUs) });
      encoder.encode(frame, { keyFrame: k % keyEvery === 0 });
      frame.close();
      // Keep a few frames in flight at most: memory stays bounded at 1080p.
      while (encoder.encodeQueueSize > 4) await new Promise((r) => setTimeout(r, 2));
      onProgress(k + 1, frames);
    }
    await encoder.flush();
    await muxing;
    if (failure) throw failure;
    source.close();
    await output.finalize();
  } catch (e) {
    if (encoder.state !== 'closed') encoder.close();
    await output.cancel().catch(() => {});
    throw e;
  }
  if (encoder.state !== 'closed') encoder.close();
  return new Blob([output.target.buffer], { type: f.mime });
}

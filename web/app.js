// The shellfrag viewer: form -> POST /api/runs, the live stream -> 3D view, counters, plots.

import { parseTopology, parseFrame, applyFragmentIds, messageType, MSG_TOPOLOGY, MSG_FRAME, COMPACT_QUERY, FLAG_Q16_CHANGES, FLAG_Q16_RESIDUALS } from './protocol.js';
import { ShellView } from './view3d.js';
import { PlateView } from './plate.js';
import { SeriesPlots, MassPlot } from './plots.js';
import { buildConfig, clearErrors, showError, updateStrengthLabel } from './form.js';
import { Replay, showDownloads } from './replay.js';
import { energyUnit } from './units.js';
import { measureFrameCost } from './frame_cost.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const STREAM_FPS = Math.min(120, Math.max(1, Number(params.get('fps')) || 30));

// Test hook: what the page shows, for the browser test and for debugging.
const hook = {
  state: 'idle',          // idle | connecting | queued | running | completed | failed | cancelled
  runId: null,
  counters: { brokenBonds: null, nFragments: null, mMaxOverMTot: null, boundaryFraction: null, crackClusters: null, time: null },
  shown: {},              // the counters' text as displayed
  frames: 0,
  keyFrames: 0,
  q16ChangeFrames: 0,
  brokenReceived: 0,
  topology: null,
  lastSummary: null,
  fm: { points: 0 },
  errors: [],
  endMessage: null,
  forceRender: params.has('bench'),
  // The time plots: where their data came from and how many points the energy plot draws.
  get series() { return { source: series.source, points: series.points, firstKinetic: series.cols.kinetic?.[0] ?? null }; },
  // Whether the shell's back faces are culled (a closed surface) or drawn (insides of fragments).
  get backFacesCulled() { return view.backFacesCulled; },
  // The plate of a plate throw as drawn (plate.js): shown, corners in the nodes' coordinates.
  get plate() { return plate.describe(); },
  energyUnit: 'J',        // the unit of the energy plot: E* for a dimensionless run, else J
  downloads: [],          // the keys of the run's `links` shown as download links
  // The replay of a finished run: stored frames, the one on screen, a sample of its positions.
  get replay() {
    return { frames: replay.frames.length, index: replay.index, shown: replay.shown, playing: replay.playing,
      t: replay.frames[replay.index]?.t ?? null, positionsSample };
  },
};
window.__shellfrag = hook;
// For the browser test: the dynamic-resolution step the frame loop takes under load.
hook.setResolutionScale = (s) => view.setResolutionScale(s);
hook.setPlateHidden = (on) => plate.setHidden(on);
// For tests/browser/frame_cost.mjs: decode and upload cost of a frame message of this run.
hook.measureFrameCost = (buf, reps) => measureFrameCost(view, buf, topo?.scalarNames || [], reps);
// For the browser test: draws a frame message as the replay does; returns the pixels drawn.
hook.drawFrame = (buf) => { showReplayFrame(buf); return view.pixels(); };
Object.defineProperty(hook, 'resolutionScale', { get: () => view.resolutionScale });
const stats = { rafCount: 0, renders: 0, fps: 0, renderFps: 0, framesPerSec: 0, renderMs: 0, frameParseMs: 0 };
window.__stats = stats;

const view = new ShellView($('viewport'));
const plate = new PlateView(view);
const series = new SeriesPlots($('plot-energy'), $('plot-frags'));
const massPlot = new MassPlot($('plot-fm'));
const replay = new Replay(showReplayFrame);
let positionsSample = null; // the first nodes' coordinates of the frame shown last (test hook)

// ---------------------------------------------------------------- run state
let ws = null;
let topo = null;
let runId = null;
let brokenSet = null;     // Uint8Array per bond
let brokenCount = 0;
let fragIds = null;       // last fragment ids received (copy)
let fragMass = null;      // Float64Array scratch: mass per fragment id
let largestId = 0;

function resetRun() {
  if (ws) { ws.onclose = null; ws.onmessage = null; ws.close(); ws = null; }
  topo = null; brokenSet = null; brokenCount = 0; fragIds = null; fragMass = null; largestId = 0;
  fragPending = false;
  replay.clear();
  showDownloads(null);
  hook.downloads = [];
  view.clear();
  plate.clear();
  series.reset(); series.flush();
  massPlot.clear();
  Object.assign(hook, {
    frames: 0, keyFrames: 0, q16ChangeFrames: 0, brokenReceived: 0, topology: null, lastSummary: null, endMessage: null,
    counters: { brokenBonds: null, nFragments: null, mMaxOverMTot: null, boundaryFraction: null, crackClusters: null, time: null },
    fm: { points: 0 },
  });
  showCounters(null);
  $('summary-line').textContent = '';
  setProgress(0, 'connecting…', '');
}

function setState(s) {
  hook.state = s;
  $('cancel').disabled = !(s === 'queued' || s === 'running' || s === 'connecting');
  document.body.dataset.state = s;
}

function setProgress(frac, text, cls) {
  $('progress-fill').style.width = `${Math.max(0, Math.min(1, frac)) * 100}%`;
  $('progress-text').textContent = text;
  $('progress').className = cls || '';
}

const fmtRatio = (x) => (x == null || !isFinite(x) ? '–' : x.toFixed(4));
const fmtInt = (x) => (x == null || !isFinite(x) ? '–' : String(Math.round(x)));
const fmtTime = (x) => (x == null || !isFinite(x) ? '–' : x.toFixed(2));

function showCounters(c) {
  const shown = {
    brokenBonds: fmtInt(c?.brokenBonds),
    nFragments: fmtInt(c?.nFragments),
    mMaxOverMTot: fmtRatio(c?.mMaxOverMTot),
    boundaryFraction: fmtTime(c?.boundaryFraction),
    crackClusters: fmtInt(c?.crackClusters),
    time: fmtTime(c?.time),
  };
  $('c-broken').textContent = shown.brokenBonds;
  $('c-fragments').textContent = shown.nFragments;
  $('c-ratio').textContent = shown.mMaxOverMTot;
  $('c-boundary').textContent = shown.boundaryFraction;
  $('c-clusters').textContent = shown.crackClusters;
  $('c-time').textContent = shown.time;
  hook.shown = shown;
}

// ---------------------------------------------------------------- stream
/** Keeps `?run=ID` in the address (other parameters stay), so the address opens this run. */
function keepRunInUrl(id) {
  const u = new URL(location.href);
  u.searchParams.set('run', id);
  history.replaceState(null, '', u);
}

/**
 * The run's status object (GET /api/runs/{id}): its config sets the energy unit, and once it
 * has finished its `links` give the download links and its frames the replay.
 */
async function fetchRun(id) {
  try {
    const r = await fetch(`/api/runs/${encodeURIComponent(id)}`);
    return r.ok ? await r.json() : null;
  } catch (e) {
    return null;
  }
}

async function openRun(id) {
  resetRun();
  runId = id;
  hook.runId = id;
  keepRunInUrl(id);
  setState('connecting');
  highlightRun();
  $('view-hint').textContent = 'waiting for the mesh…';
  $('view-hint').style.display = '';
  const run = await fetchRun(id);
  if (runId !== id) return;
  const unit = energyUnit(run?.config);
  series.setEnergyUnit(unit.scale, unit.unit);
  hook.energyUnit = unit.unit;
  const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
  const sock = new WebSocket(`${proto}//${location.host}/api/runs/${encodeURIComponent(id)}/stream?fps=${STREAM_FPS}&${COMPACT_QUERY}`);
  sock.binaryType = 'arraybuffer';
  ws = sock;
  sock.onmessage = (ev) => {
    if (sock !== ws) return;
    try {
      if (typeof ev.data === 'string') onText(JSON.parse(ev.data));
      else onBinary(ev.data);
    } catch (e) {
      console.error(e);
      hook.errors.push(String(e));
    }
  };
  sock.onclose = (ev) => {
    if (sock !== ws) return;
    ws = null;
    if (hook.state === 'connecting' || hook.state === 'running' || hook.state === 'queued') {
      // Closed without a summary or end message: ask the API what happened.
      refreshRunState(id, `stream closed (${ev.code})`);
    }
    loadRuns();
  };
}

async function refreshRunState(id, why) {
  try {
    const r = await fetch(`/api/runs/${encodeURIComponent(id)}`);
    const j = await r.json();
    if (j.summary) onSummary(j.summary);
    else {
      setState(j.state || 'failed');
      setProgress(1, `${j.state || 'closed'}${j.error ? ': ' + j.error : ''} — ${why}`, 'failed');
    }
  } catch (e) {
    setState('failed');
    setProgress(1, why, 'failed');
  }
}

function onText(msg) {
  switch (msg.type) {
    case 'hello':
      setState(msg.state === 'queued' ? 'queued' : msg.state === 'running' ? 'running' : hook.state);
      if (msg.state === 'queued') setProgress(0, 'queued…', '');
      break;
    case 'summary':
      onSummary(msg.summary);
      break;
    case 'end':
      hook.endMessage = msg;
      if (msg.summary) loadSeries(runId, msg.summary);
      loadFinished(runId);
      view.setResolutionScale(1);
      setState(msg.state || 'failed');
      setProgress(1, `${msg.state}${msg.error ? ': ' + msg.error : ''}`, 'failed');
      loadRuns();
      break;
    case 'error':
      hook.errors.push(msg.error);
      break;
    default:
      break;
  }
}

function onBinary(buf) {
  const type = messageType(buf);
  if (type === MSG_TOPOLOGY) onTopology(parseTopology(buf));
  else if (type === MSG_FRAME) onFrame(buf);
}

function onTopology(t) {
  topo = t;
  series.setScalarFields(t.scalarFields);
  hook.topology = {
    n: t.n, b: t.b, t: t.t, radius: t.radius, timeLimit: t.timeLimit, transitTime: t.transitTime,
    compact: t.compact, bondsListed: t.bonds.length / 2, plate: t.plate,
  };
  brokenSet = new Uint8Array(t.b);
  brokenCount = 0;
  fragIds = new Uint32Array(t.n);
  fragMass = new Float64Array(t.n);
  view.setTopology(t);
  plate.set(t.plate);
  $('view-hint').style.display = 'none';
  if (hook.state === 'connecting' || hook.state === 'queued') setState('running');
  setProgress(0, `0 / ${(t.timeLimit / t.transitTime).toFixed(1)} R/c`, '');
}

/** Largest fragment by mass from the current ids. */
function findLargest() {
  const n = topo.n;
  for (let i = 0; i < n; i++) fragMass[fragIds[i]] = 0;
  let best = 0, bestM = -1;
  for (let i = 0; i < n; i++) {
    const id = fragIds[i];
    const m = (fragMass[id] += topo.masses[i]);
    if (m > bestM || (m === bestM && id < best)) { bestM = m; best = id; }
  }
  return best;
}

const FRAG_APPLY_MS = 150;
let fragPending = false;
let fragAppliedAt = -Infinity;
function applyFragments() {
  if (!fragPending || !topo) return;
  fragPending = false;
  fragAppliedAt = performance.now();
  largestId = findLargest();
  view.setFragments(fragIds, largestId);
}

function onFrame(buf) {
  if (!topo) return;
  const t0 = performance.now();
  const f = parseFrame(buf, topo.scalarNames);
  hook.frames++;
  if (f.flags & (FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS)) hook.q16ChangeFrames++;
  if (f.key) {
    hook.keyFrames++;
    // A key frame lists every broken bond: add the ones not yet drawn.
  }
  const fresh = [];
  for (let q = 0; q < f.broken.length; q++) {
    const b = f.broken[q];
    if (b < topo.b && !brokenSet[b]) { brokenSet[b] = 1; brokenCount++; fresh.push(b); }
  }
  hook.brokenReceived = brokenCount;
  if (fresh.length) view.addBroken(fresh);
  if (applyFragmentIds(f, fragIds)) {
    // Applied to the view at most every FRAG_APPLY_MS (re-sorting 10^5 triangles per frame
    // would cost more than the frame), and at once for the final frame.
    fragPending = true;
    if (f.final || f.key) applyFragments();
  }
  if (f.positions) view.setPositions(f.positions);
  const tNat = f.t / topo.transitTime;
  series.push(tNat, f.scalars);
  const s = f.scalars;
  const c = {
    brokenBonds: s.broken_bonds, nFragments: s.n_fragments, mMaxOverMTot: s.m_max_over_m_tot,
    boundaryFraction: s.boundary_fraction, crackClusters: s.crack_clusters, time: tNat,
  };
  hook.counters = c;
  showCounters(c);
  const limit = topo.timeLimit / topo.transitTime;
  if (!hook.lastSummary) setProgress(f.t / topo.timeLimit, `${tNat.toFixed(2)} / ${limit.toFixed(1)} R/c`, '');
  stats.frameParseMs = performance.now() - t0;
  framesThisSecond++;
}

function onSummary(s) {
  hook.lastSummary = s;
  view.setResolutionScale(1);
  setState('completed');
  const c = {
    brokenBonds: s.broken_bonds,
    nFragments: s.n_fragments,
    mMaxOverMTot: s.m_max_over_m_tot,
    boundaryFraction: s.cracks?.boundary_fraction,
    crackClusters: s.cracks?.clusters,
    time: s.sim_time_natural ?? (topo ? s.sim_time / topo.transitTime : null),
  };
  hook.counters = c;
  showCounters(c);
  const limit = s.config?.max_time;
  const frac = limit ? Math.min(1, c.time / limit) : 1;
  setProgress(frac, `${fmtTime(c.time)}${limit ? ' / ' + limit.toFixed(1) : ''} R/c — stopped: ${String(s.stop_reason).replace(/_/g, ' ')}`, 'done');
  const bits = [];
  if (s.n_nodes) bits.push(`${s.n_nodes} nodes, ${s.n_bonds} bonds`);
  if (s.mbar != null) bits.push(`M̄/M = ${(s.mbar / (s.natural_units?.total_mass || 1)).toExponential(3)}`);
  if (s.load) bits.push(s.config?.loading?.kind === 'pressure' ? `P0/P* = ${(+s.load.pressure_ratio).toPrecision(4)}` : `E0/E* = ${(+s.load.energy_ratio).toPrecision(4)}`);
  if (s.wall_s != null) bits.push(`wall ${s.wall_s.toFixed(2)} s`);
  if (s.energy?.relative_residual != null) bits.push(`energy residual ${(100 * s.energy.relative_residual).toPrecision(2)} %`);
  $('summary-line').textContent = bits.join(' · ');
  massPlot.set(s.fragment_masses || []);
  hook.fm = { points: massPlot.points, x: massPlot.data?.x, y: massPlot.data?.y };
  series.flush();
  loadSeries(runId, s);
  loadFinished(runId);
  loadRuns();
}

/** A finished run's download links (from its `links`) and the index of its replay frames. */
async function loadFinished(id) {
  const run = await fetchRun(id);
  if (!run || id !== runId) return;
  hook.downloads = showDownloads(run);
  if (run.links?.frames) await replay.load(id, run.links.frames);
}

/**
 * One stored frame of the replay (a key frame: every bond broken by then, all fragment ids):
 * stepping back in time forgets the cracks and draws the earlier ones again.
 */
function showReplayFrame(buf) {
  if (!topo) return;
  const f = parseFrame(buf, topo.scalarNames);
  if (f.broken.length < brokenCount) {
    brokenSet.fill(0);
    brokenCount = 0;
    view.resetBroken();
  }
  const fresh = [];
  for (let q = 0; q < f.broken.length; q++) {
    const b = f.broken[q];
    if (b < topo.b && !brokenSet[b]) { brokenSet[b] = 1; brokenCount++; fresh.push(b); }
  }
  if (fresh.length) view.addBroken(fresh);
  if (applyFragmentIds(f, fragIds) || fresh.length) { fragPending = true; applyFragments(); }
  if (f.positions) {
    view.setPositions(f.positions);
    positionsSample = Array.from(f.positions.subarray(0, 6));
  }
  const s = f.scalars;
  const c = {
    brokenBonds: s.broken_bonds, nFragments: s.n_fragments, mMaxOverMTot: s.m_max_over_m_tot,
    boundaryFraction: s.boundary_fraction, crackClusters: s.crack_clusters, time: f.t / topo.transitTime,
  };
  hook.counters = c;
  showCounters(c);
}

/**
 * The whole time series of a finished run (GET /api/runs/{id}/series) replaces what the stream
 * delivered (a replayed run sends a single frame, a live one a frame every 1/fps s). If the
 * server has none (404, 409, an older server), the plots keep the stream's points.
 */
async function loadSeries(id, summary) {
  if (!id) return;
  try {
    const r = await fetch(`/api/runs/${encodeURIComponent(id)}/series`);
    if (!r.ok) return;
    const j = await r.json();
    if (id !== runId || !Array.isArray(j.columns) || !Array.isArray(j.rows)) return;
    const transit = summary?.natural_units?.transit_time || topo?.transitTime;
    if (series.setSeries(j.columns, j.rows, transit)) series.flush();
  } catch (e) {
    hook.errors.push(`series: ${e}`);
  }
}

// ---------------------------------------------------------------- form
window.__shellfragBuildConfig = buildConfig;

$('f-kind').addEventListener('change', updateStrengthLabel);
$('f-strength-as').addEventListener('change', updateStrengthLabel);

$('run-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  clearErrors();
  const cfg = buildConfig();
  $('start').disabled = true;
  try {
    const r = await fetch('/api/runs', {
      method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(cfg),
    });
    let j = null;
    try { j = await r.json(); } catch { j = null; }
    if (!r.ok) {
      showError(j?.field, j?.error || `HTTP ${r.status}`);
      hook.errors.push(j?.error || `HTTP ${r.status}`);
      return;
    }
    openRun(j.id);
    loadRuns();
  } catch (e) {
    showError(null, `request failed: ${e}`);
  } finally {
    $('start').disabled = false;
  }
});

$('cancel').addEventListener('click', async () => {
  if (!runId) return;
  try {
    const r = await fetch(`/api/runs/${encodeURIComponent(runId)}`, { method: 'DELETE' });
    if (!r.ok) {
      const j = await r.json().catch(() => null);
      showError(null, j?.error || `cancel: HTTP ${r.status}`);
    }
  } catch (e) {
    showError(null, `cancel failed: ${e}`);
  }
});

// ---------------------------------------------------------------- runs list
function describe(run) {
  const bits = [];
  const c = run.config || run.summary?.config;
  if (c) {
    const l = c.loading || {};
    const load = l.kind === 'pressure'
      ? (l.pressure_ratio != null ? `P0/P* ${l.pressure_ratio}` : `P0 ${l.pressure} Pa`)
      : (l.energy_ratio != null ? `E0/E* ${l.energy_ratio}` : `v0 ${l.velocity} m/s`);
    bits.push(`${l.kind || ''} ${load}`, `${c.nodes} nodes`, `seed ${c.seed}`);
  } else if (run.nodes != null) {
    bits.push(`${run.nodes} nodes`);
  }
  const r = run.result;
  if (r) bits.push(`${r.n_fragments} fragments`, `Mmax/M ${Number(r.m_max_over_m_tot).toFixed(3)}`);
  else if (run.state === 'running' && run.progress != null) bits.push(`${Math.round(100 * run.progress)} %`);
  return bits.join(' · ');
}

function highlightRun() {
  for (const li of document.querySelectorAll('#runs li')) li.classList.toggle('current', li.dataset.id === runId);
}

async function loadRuns() {
  try {
    const r = await fetch('/api/runs');
    if (!r.ok) return;
    const j = await r.json();
    const runs = Array.isArray(j) ? j : j.runs || [];
    const ul = $('runs');
    ul.textContent = '';
    const key = (r) => (typeof r.created_at === 'number' ? r.created_at : Date.parse(r.created_at || '') || 0);
    const sorted = runs.slice().sort((a, b) => key(b) - key(a)).slice(0, 100);
    for (const run of sorted) {
      const li = document.createElement('li');
      li.dataset.id = run.id;
      const id = document.createElement('span'); id.className = 'rid'; id.textContent = String(run.id).slice(0, 12);
      const st = document.createElement('span'); st.className = `rstate state-${run.state}`; st.textContent = run.state;
      const d = document.createElement('span'); d.className = 'rdesc'; d.textContent = describe(run);
      li.append(id, st, d);
      li.title = `open run ${run.id}`;
      li.addEventListener('click', () => openRun(run.id));
      ul.append(li);
    }
    if (!runs.length) {
      const li = document.createElement('li'); li.className = 'empty'; li.textContent = 'no runs yet'; ul.append(li);
    }
    highlightRun();
  } catch (e) { /* server away: the status line says so */ }
}
$('refresh-runs').addEventListener('click', loadRuns);

async function checkHealth() {
  const el = $('server-status');
  try {
    const r = await fetch('/api/health');
    const j = await r.json().catch(() => ({}));
    el.textContent = r.ok ? `server ${j.version ? 'v' + j.version : 'ok'}` : `server: HTTP ${r.status}`;
    el.className = r.ok ? 'status ok' : 'status bad';
  } catch (e) {
    el.textContent = 'server unreachable';
    el.className = 'status bad';
  }
}

// ---------------------------------------------------------------- view controls
$('project').addEventListener('change', (e) => { view.setProject(e.target.checked); plate.setProjected(e.target.checked); });
$('follow').addEventListener('change', (e) => { view.follow = e.target.checked; view.dirty = true; });
$('reset-camera').addEventListener('click', () => {
  view.userMoved = false;
  view.camera.position.set(1.4, 1.1, 3.3);
  view.controls.target.set(0, 0, 0);
  view.frameCamera(topo ? Math.max(topo.radius, view.project ? 0 : view.meanRadius || 0) : 1);
});

// ---------------------------------------------------------------- render loop
// Dynamic resolution: while the scene is redrawn in (nearly) every animation frame and that
// rate falls under 24/s, the canvas resolution is lowered step by step (down to 50 %); it comes
// back when there is headroom, when rendering is idle, and at once when the run ends.
// `?fullres` turns this off.
const ADAPTIVE = !params.has('fullres');
function adaptResolution() {
  if (!ADAPTIVE) return;
  const busy = stats.renderFps >= 0.8 * stats.fps && stats.renderFps > 0;
  let s = view.resolutionScale;
  if (busy && stats.fps < 24) s = Math.max(0.5, s * 0.8);
  else if (!busy || stats.fps > 45) s = Math.min(1, s / 0.8);
  view.setResolutionScale(s);
}

let framesThisSecond = 0;
let lastStatT = performance.now();
let rafThisSecond = 0, rendersThisSecond = 0, lastPlotT = 0;
function loop(now) {
  stats.rafCount++;
  rafThisSecond++;
  if (fragPending && now - fragAppliedAt >= FRAG_APPLY_MS) applyFragments();
  if (view.render(hook.forceRender)) { stats.renders++; rendersThisSecond++; stats.renderMs = view.lastRenderMs; }
  if (now - lastPlotT > 250) { series.flush(); lastPlotT = now; }
  if (now - lastStatT >= 1000) {
    const dt = (now - lastStatT) / 1000;
    stats.fps = rafThisSecond / dt;
    stats.renderFps = rendersThisSecond / dt;
    stats.framesPerSec = framesThisSecond / dt;
    rafThisSecond = rendersThisSecond = framesThisSecond = 0;
    lastStatT = now;
    adaptResolution();
    stats.resolutionScale = view.resolutionScale;
    stats.lod = view.lod ? { coarse: view.lodLevel > 0, level: view.lodLevel, coarseTriangles: view.nCoarse, drawn: view.nWhole,
      split: view.nSplit, coarseNodes: view.lod.levels.map((l) => l.nodes), buildMs: Math.round(view.lod.buildMs), fineEdgePx: view.fineEdgePx } : null;
    const res = view.resolutionScale < 1 ? ` · ${Math.round(100 * view.resolutionScale)} % res` : '';
    $('fps').textContent = `${stats.renderFps.toFixed(0)} fps · ${stats.framesPerSec.toFixed(0)} frames/s · ${stats.renderMs.toFixed(1)} ms${res}`;
  }
  requestAnimationFrame(loop);
}
requestAnimationFrame(loop);

updateStrengthLabel();
showCounters(null);
checkHealth();
loadRuns();
setInterval(checkHealth, 15000);
// While a run is on screen and not finished, keep the list's states fresh.
setInterval(() => { if (['connecting', 'queued', 'running'].includes(hook.state)) loadRuns(); }, 3000);
if (params.get('run')) openRun(params.get('run'));

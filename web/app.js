// The shellfrag viewer: form -> POST /api/runs, the live stream -> 3D view, counters, plots.
// The run on screen is a RunState (run_state.js); the test hooks are in test_hooks.js.

import { parseTopology, parseFrame, applyFragmentIds, messageType, MSG_TOPOLOGY, MSG_FRAME, FLAG_Q16_CHANGES, FLAG_Q16_RESIDUALS } from './protocol.js';
import { ShellView } from './view3d.js';
import { PlateView } from './plate.js';
import { SeriesPlots, MassPlot } from './plots.js';
import { buildConfig, clearErrors, fillForm, initForm, showDifferences, showError } from './form.js';
import { Replay, showDownloads } from './replay.js';
import { EventMarkers } from './event_markers.js';
import { EventStrip } from './event_strip.js';
import { VideoDialog } from './video_dialog.js';
import { energyUnit } from './units.js';
import { RunState } from './run_state.js';
import { RunStream } from './run_stream.js';
import { FragmentUpdates } from './fragment_updates.js';
import { Counters, frameCounters, fmtTime } from './counters.js';
import { FrameRate } from './frame_rate.js';
import { reportError } from './page_errors.js';
import { installTestHooks } from './test_hooks.js';
import { ensureAccess } from './access.js';
import { StudyView } from './study.js';
import { CompareView } from './compare.js';
import { Sweeps } from './sweeps.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const STREAM_FPS = Math.min(120, Math.max(1, Number(params.get('fps')) || 30));
// `?bench`: render every animation frame, changed or not.
const FORCE_RENDER = params.has('bench');

const view = new ShellView($('viewport'));
const plate = new PlateView(view);
const series = new SeriesPlots($('plot-energy'), $('plot-frags'));
const massPlot = new MassPlot($('plot-fm'));
const replay = new Replay(showReplayFrame);
const markers = new EventMarkers(view);
const strip = new EventStrip((k) => { replay.pause(); replay.seek(k); });
const video = new VideoDialog({ replay, view, describeRun: () => captionOfRun(), runId: () => run.id });
const run = new RunState();
const stream = new RunStream();
const fragments = new FragmentUpdates(view, run);
const counters = new Counters();
const frameRate = new FrameRate(view, !params.has('fullres'));
const study = new StudyView((id) => openRun(id));
const sweeps = new Sweeps((id) => openSweep(id));
const compare = new CompareView();
// Whether the New run form has been built from GET /api/schema.
const form = { built: false, filledFrom: null };
installTestHooks({ study, compare, run, counters, view, plate, series, massPlot, replay, markers, strip, frameRate, form, showReplayFrame, video });

// ---------------------------------------------------------------- run state
function resetRun(id) {
  stream.close();
  run.reset(id);
  fragments.clear();
  replay.clear();
  markers.clear();
  strip.clear();
  showDownloads(null);
  view.clear();
  plate.clear();
  series.reset(); series.flush();
  massPlot.clear();
  counters.show(null);
  $('summary-line').textContent = '';
  setProgress(0, 'connecting…', '');
}

function setState(s) {
  run.state = s;
  $('cancel').disabled = !(s === 'queued' || s === 'running' || s === 'connecting');
  document.body.dataset.state = s;
}

function setProgress(frac, text, cls) {
  $('progress-fill').style.width = `${Math.max(0, Math.min(1, frac)) * 100}%`;
  $('progress-text').textContent = text;
  $('progress').className = cls || '';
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

/** Opens a sweep in the study view, with `?sweep=ID` in the address. */
function openSweep(id) {
  if (compare.open) compare.close();
  const u = new URL(location.href);
  u.searchParams.set('sweep', id);
  history.replaceState(null, '', u);
  study.show(id);
}

/** Two runs side by side, with `?compare=A,B` in the address. */
function openCompare(a, b) {
  if (study.open) study.close();
  compare.show(a, b);
}

async function openRun(id) {
  if (study.open) study.close();
  if (compare.open) compare.close();
  resetRun(id);
  keepRunInUrl(id);
  setState('connecting');
  highlightRun();
  $('view-hint').textContent = 'waiting for the mesh…';
  $('view-hint').style.display = '';
  const status = await fetchRun(id);
  if (run.id !== id) return;
  showRunConfig(id, status?.config);
  const unit = energyUnit(status?.config);
  series.setEnergyUnit(unit.scale, unit.unit);
  stream.open(id, STREAM_FPS, {
    onText,
    onBinary,
    onError: reportError,
    onClose: (code) => {
      // Closed without a summary or end message: ask the API what happened.
      if (run.active) refreshRunState(id, `stream closed (${code})`);
      loadRuns();
    },
  });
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
      setState(msg.state === 'queued' ? 'queued' : msg.state === 'running' ? 'running' : run.state);
      if (msg.state === 'queued') setProgress(0, 'queued…', '');
      break;
    case 'summary':
      showEvents(msg.events);
      onSummary(msg.summary);
      break;
    case 'end':
      run.endMessage = msg;
      showEvents(msg.events);
      if (msg.summary) loadSeries(run.id, msg.summary);
      loadFinished(run.id);
      view.setResolutionScale(1);
      setState(msg.state || 'failed');
      setProgress(1, `${msg.state}${msg.error ? ': ' + msg.error : ''}`, 'failed');
      loadRuns();
      break;
    case 'error':
      reportError(msg.error);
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
  run.setTopology(t);
  series.setScalarFields(t.scalarFields);
  view.setTopology(t);
  plate.set(t.plate);
  $('view-hint').style.display = 'none';
  if (run.state === 'connecting' || run.state === 'queued') setState('running');
  setProgress(0, `0 / ${(t.timeLimit / t.transitTime).toFixed(1)} R/c`, '');
}

function onFrame(buf) {
  const topo = run.topo;
  if (!topo) return;
  const t0 = performance.now();
  const f = parseFrame(buf, topo.scalarNames);
  run.frames++;
  if (f.flags & (FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS)) run.q16ChangeFrames++;
  // A key frame lists every broken bond: the ones not yet drawn are added.
  if (f.key) run.keyFrames++;
  const fresh = run.markBroken(f.broken);
  if (fresh.length) view.addBroken(fresh);
  if (applyFragmentIds(f, run.fragIds)) {
    fragments.request();
    if (f.final || f.key) fragments.apply();
  }
  if (f.positions) view.setPositions(f.positions);
  const tNat = f.t / topo.transitTime;
  series.push(tNat, f.scalars);
  counters.show(frameCounters(f.scalars, tNat));
  const limit = topo.timeLimit / topo.transitTime;
  if (!run.summary) setProgress(f.t / topo.timeLimit, `${tNat.toFixed(2)} / ${limit.toFixed(1)} R/c`, '');
  frameRate.countFrame(performance.now() - t0);
}

function onSummary(s) {
  run.summary = s;
  view.setResolutionScale(1);
  setState('completed');
  const c = {
    brokenBonds: s.broken_bonds,
    nFragments: s.n_fragments,
    mMaxOverMTot: s.m_max_over_m_tot,
    boundaryFraction: s.cracks?.boundary_fraction,
    crackClusters: s.cracks?.clusters,
    time: s.sim_time_natural ?? (run.topo ? s.sim_time / run.topo.transitTime : null),
  };
  counters.show(c);
  const limit = s.config?.max_time;
  const frac = limit ? Math.min(1, c.time / limit) : 1;
  setProgress(frac, `${fmtTime(c.time)}${limit ? ' / ' + limit.toFixed(1) : ''} R/c — stopped: ${String(s.stop_reason).replace(/_/g, ' ')}`, 'done');
  const bits = [];
  if (s.n_nodes) bits.push(`${s.n_nodes} nodes, ${s.n_bonds} bonds`);
  if (s.mbar != null) bits.push(`M̄/M = ${(s.mbar / (s.natural_units?.total_mass || 1)).toExponential(3)}`);
  if (s.load) bits.push(loadText(s));
  if (s.wall_s != null) bits.push(`wall ${s.wall_s.toFixed(2)} s`);
  if (s.energy?.relative_residual != null) bits.push(`energy residual ${(100 * s.energy.relative_residual).toPrecision(2)} %`);
  $('summary-line').textContent = bits.join(' · ');
  massPlot.set(s.fragment_masses || []);
  series.flush();
  loadSeries(run.id, s);
  loadFinished(run.id);
  loadRuns();
}

/** The load of a finished run from its summary: P0/P* for pressure, else E0/E*. */
function loadText(s) {
  return s.config?.loading?.kind === 'pressure' ? `P0/P* = ${(+s.load.pressure_ratio).toPrecision(4)}` : `E0/E* = ${(+s.load.energy_ratio).toPrecision(4)}`;
}

/** The run part of a video's caption: the loading, its strength and N. */
function captionOfRun() {
  const s = run.summary;
  if (!s) return '';
  return [s.config?.loading?.kind, s.load && loadText(s), s.n_nodes && `N = ${s.n_nodes}`].filter(Boolean).join(' · ');
}

/** The crack events of the summary or end message (events.json) as markers on the view. */
function showEvents(file) {
  run.events = Array.isArray(file?.events) ? file.events : null;
  markers.set(run.events);
  markers.setTime(Infinity);
}

/**
 * A finished run's download links (from its `links`), the index of its replay frames and the
 * strip of its events on their time axis.
 */
async function loadFinished(id) {
  const status = await fetchRun(id);
  if (!status || id !== run.id) return;
  run.downloads = showDownloads(status);
  if (status.links?.frames && (await replay.load(id, status.links.frames)) && run.id === id) {
    strip.set(run.events, replay.frames, run.topo?.transitTime);
  }
}

/**
 * One stored frame of the replay (a key frame: every bond broken by then, all fragment ids):
 * stepping back in time forgets the cracks and draws the earlier ones again.
 */
function showReplayFrame(buf) {
  const topo = run.topo;
  if (!topo) return;
  const f = parseFrame(buf, topo.scalarNames);
  if (f.broken.length < run.brokenCount) {
    run.forgetBroken();
    view.resetBroken();
  }
  const fresh = run.markBroken(f.broken);
  if (fresh.length) view.addBroken(fresh);
  if (applyFragmentIds(f, run.fragIds) || fresh.length) { fragments.request(); fragments.apply(); }
  if (f.positions) {
    view.setPositions(f.positions);
    run.positionsSample = Array.from(f.positions.subarray(0, 6));
  }
  counters.show(frameCounters(f.scalars, f.t / topo.transitTime));
  markers.setTime(f.t);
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
    if (id !== run.id || !Array.isArray(j.columns) || !Array.isArray(j.rows)) return;
    const transit = summary?.natural_units?.transit_time || run.topo?.transitTime;
    if (series.setSeries(j.columns, j.rows, transit)) series.flush();
  } catch (e) {
    reportError(`series: ${e}`);
  }
}

// ---------------------------------------------------------------- form
/** Fills the form with the open run's config once the form is built: Start becomes "Run again". */
async function showRunConfig(id, config) {
  if (!config) return;
  await formReady;
  if (run.id !== id) return;
  fillForm(config);
  form.filledFrom = id;
  $('start').textContent = 'Run again';
}

// An edit makes it a new run: the list of differences follows the form.
$('run-form').addEventListener('input', () => { showDifferences(); $('start').textContent = 'Start'; });
$('run-form').addEventListener('change', () => { showDifferences(); $('start').textContent = 'Start'; });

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
      reportError(j?.error || `HTTP ${r.status}`);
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
  if (!run.id) return;
  try {
    const r = await fetch(`/api/runs/${encodeURIComponent(run.id)}`, { method: 'DELETE' });
    if (!r.ok) {
      const j = await r.json().catch(() => null);
      showError(null, j?.error || `cancel: HTTP ${r.status}`);
    }
  } catch (e) {
    showError(null, `cancel failed: ${e}`);
  }
});

// ---------------------------------------------------------------- runs list
function describe(status) {
  const bits = [];
  const c = status.config || status.summary?.config;
  if (c) {
    const l = c.loading || {};
    const load = l.kind === 'pressure'
      ? (l.pressure_ratio != null ? `P0/P* ${l.pressure_ratio}` : `P0 ${l.pressure} Pa`)
      : (l.energy_ratio != null ? `E0/E* ${l.energy_ratio}` : `v0 ${l.velocity} m/s`);
    bits.push(`${l.kind || ''} ${load}`, `${c.nodes} nodes`, `seed ${c.seed}`);
  } else if (status.nodes != null) {
    bits.push(`${status.nodes} nodes`);
  }
  const r = status.result;
  if (r) bits.push(`${r.n_fragments} fragments`, `Mmax/M ${Number(r.m_max_over_m_tot).toFixed(3)}`);
  else if (status.state === 'running' && status.progress != null) bits.push(`${Math.round(100 * status.progress)} %`);
  return bits.join(' · ');
}

function highlightRun() {
  for (const li of document.querySelectorAll('#runs li')) {
    li.classList.toggle('current', li.dataset.id === run.id);
    const cmp = li.querySelector('.compare');
    if (cmp) cmp.disabled = !run.id || li.dataset.id === run.id;
  }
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
    for (const status of sorted) {
      const li = document.createElement('li');
      li.dataset.id = status.id;
      const id = document.createElement('span'); id.className = 'rid'; id.textContent = String(status.id).slice(0, 12);
      const st = document.createElement('span'); st.className = `rstate state-${status.state}`; st.textContent = status.state;
      const d = document.createElement('span'); d.className = 'rdesc'; d.textContent = describe(status);
      const cmp = document.createElement('button');
      cmp.type = 'button'; cmp.className = 'small compare'; cmp.textContent = 'compare';
      cmp.title = 'compare the run on screen with this one';
      cmp.addEventListener('click', (ev) => { ev.stopPropagation(); openCompare(run.id, status.id); });
      li.append(id, st, d, cmp);
      li.title = `open run ${status.id}`;
      li.addEventListener('click', () => openRun(status.id));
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
  view.frameCamera(run.topo ? Math.max(run.topo.radius, view.project ? 0 : view.meanRadius || 0) : 1);
});

// ---------------------------------------------------------------- render loop
function startRenderLoop() {
  let lastPlotT = 0;
  const loop = (now) => {
    fragments.applyIfDue(now);
    const rendered = view.render(FORCE_RENDER);
    if (now - lastPlotT > 250) { series.flush(); lastPlotT = now; }
    if (frameRate.tick(now, rendered)) $('fps').textContent = frameRate.text();
    requestAnimationFrame(loop);
  };
  requestAnimationFrame(loop);
}
startRenderLoop();

// The form is built from the server's schema; Start waits for it, and everything that asks the
// API waits for access (a server with --token asks for it first).
$('start').disabled = true;
await ensureAccess();
const formReady = initForm()
  .then(() => { $('start').disabled = false; form.built = true; showDifferences(); })
  .catch((e) => { showError(null, `the form could not be built: ${e}`); reportError(`form: ${e}`); });
checkHealth();
loadRuns();
setInterval(checkHealth, 15000);
// While a run is on screen and not finished, keep the list's states fresh.
setInterval(() => { if (run.active) loadRuns(); }, 3000);
sweeps.load();
setInterval(() => { if (study.open) sweeps.load(); }, 5000);
if (params.get('run')) openRun(params.get('run'));
if (params.get('sweep')) openSweep(params.get('sweep'));
if (params.get('compare')) openCompare(...params.get('compare').split(',', 2));

// A stand-in for `shellfrag serve` for developing the page: serves web/ statically and replays a
// synthetic break-up over the documented stream protocol (docs/protocol.md). The mesh is real
// (from `shellfrag mesh`); the dynamics are made up (radial expansion, cracks along the borders
// of random regions). Not used by the test, which runs the real server.
//
//   node tests/browser/mock-server.mjs [--port 8123] [--bin path/to/shellfrag]

import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import crypto from 'node:crypto';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const webRoot = path.resolve(here, '../../web');
const args = process.argv.slice(2);
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const port = Number(opt('--port', 8123));
const bin = opt('--bin', path.join(process.env.CARGO_TARGET_DIR || '/root/.cache/shellfrag-target', 'release/shellfrag'));

const MIME = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.css': 'text/css', '.json': 'application/json', '.png': 'image/png' };

const meshes = new Map();
function mesh(nodes, seed) {
  const key = `${nodes}-${seed}`;
  if (!meshes.has(key)) {
    const out = path.join('/tmp', `shellfrag-mock-mesh-${key}.json`);
    if (!fs.existsSync(out)) execFileSync(bin, ['mesh', '--nodes', String(nodes), '--seed', String(seed), '--out', out]);
    meshes.set(key, JSON.parse(fs.readFileSync(out, 'utf8')));
  }
  return meshes.get(key);
}

const runs = new Map();
let nextId = 1;

const PROTOCOL_VERSION = 3;
// The plate's drawn half-width in units of R (sim_core::PLATE_DRAWN_HALF_WIDTH).
const PLATE_HALF_WIDTH = 2;
// The scalars of the mock's frames, listed in its topology as the server lists its table (the
// values are made up; the page reads them by name).
const MOCK_SCALARS = [
  ...['kinetic', 'elastic', 'work', 'dissipated', 'released'].map((name) => ({ name, label: name, group: 'energy', integer: false })),
  { name: 'broken_bonds', label: 'broken bonds', group: 'fragments', integer: true },
  { name: 'n_fragments', label: 'fragments', group: 'fragments', integer: true },
  { name: 'm_max_over_m_tot', label: 'M_max / M_tot', group: 'fragments', integer: false },
  { name: 'mean_radius', label: 'mean radius', group: 'shape', integer: false },
];

function validate(c) {
  const bad = (field, error) => ({ field, error });
  if (!Number.isInteger(c.nodes) || c.nodes < 4 || c.nodes > 4000000) return bad('nodes', `must be in [4, 4000000], got ${c.nodes}`);
  if (!(c.breaking_strain > 0 && c.breaking_strain <= 1)) return bad('breaking_strain', `must be in (0, 1], got ${c.breaking_strain}`);
  if (!(c.damping >= 0 && c.damping <= 1)) return bad('damping', `must be in [0, 1], got ${c.damping}`);
  const l = c.loading;
  if (l.kind === 'impact' && !(l.energy_ratio >= 0)) return bad('loading.energy_ratio', `must be in [0, 100000000], got ${l.energy_ratio}`);
  if (l.kind === 'pressure' && !(l.pressure_ratio >= 0)) return bad('loading.pressure_ratio', `must be in [0, 100000], got ${l.pressure_ratio}`);
  if (l.kind === 'plate') {
    if ((l.velocity == null) === (l.energy_ratio == null)) return bad('loading', 'plate needs exactly one of `velocity` (speed toward the plate, m/s, 0 ..= 1e12) or `energy_ratio` (E0/E*, 0 ..= 1e8)');
    if (l.velocity != null && !(l.velocity >= 0 && l.velocity <= 1e12)) return bad('loading.velocity', `must be in [0, 1000000000000], got ${l.velocity}`);
    if (l.energy_ratio != null && !(l.energy_ratio >= 0 && l.energy_ratio <= 1e8)) return bad('loading.energy_ratio', `must be in [0, 100000000], got ${l.energy_ratio}`);
    if (l.gap != null && !(l.gap >= 0 && l.gap <= 10)) return bad('loading.gap', `must be in [0, 10], got ${l.gap}`);
    if (l.contact_stiffness != null && !(l.contact_stiffness > 0 && l.contact_stiffness <= 100)) return bad('loading.contact_stiffness', `must be in (0, 100], got ${l.contact_stiffness}`);
    if (l.friction != null && !(l.friction >= 0 && l.friction <= 1)) return bad('loading.friction', `must be in [0, 1], got ${l.friction}`);
  }
  return null;
}

// ------------------------------------------------------------------ synthetic run
function makeRun(cfg) {
  const m = mesh(cfg.nodes, cfg.seed);
  const n = m.positions.length, b = m.bonds.length, t = m.triangles.length;
  const strength = cfg.loading.energy_ratio ?? cfg.loading.pressure_ratio ?? 1;
  // Regions around random seeds; bonds between regions break, cracks grow from one nucleus.
  let s = cfg.seed * 2654435761 % 4294967296 || 1;
  const rnd = () => ((s = (s * 1664525 + 1013904223) % 4294967296) / 4294967296);
  const k = Math.max(2, Math.round(6 + 30 * Math.max(0, strength - 0.5)));
  const seeds = [];
  for (let i = 0; i < k; i++) seeds.push(m.positions[Math.floor(rnd() * n)]);
  const region = new Uint32Array(n);
  for (let i = 0; i < n; i++) {
    const p = m.positions[i];
    let best = 0, bd = -2;
    for (let q = 0; q < k; q++) { const d = p[0] * seeds[q][0] + p[1] * seeds[q][1] + p[2] * seeds[q][2]; if (d > bd) { bd = d; best = q; } }
    region[i] = best;
  }
  const nucleus = m.positions[Math.floor(rnd() * n)];
  const breakT = new Float64Array(b).fill(Infinity);
  for (let q = 0; q < b; q++) {
    const [i, j] = m.bonds[q];
    if (region[i] !== region[j]) {
      const p = m.positions[i];
      const ang = Math.acos(Math.max(-1, Math.min(1, p[0] * nucleus[0] + p[1] * nucleus[1] + p[2] * nucleus[2])));
      breakT[q] = 1.0 + ang * 1.6 + 0.3 * rnd();
    }
  }
  const order = Array.from({ length: b }, (_, q) => q).filter((q) => isFinite(breakT[q])).sort((x, y) => breakT[x] - breakT[y]);
  const circ = m.circumcentres;
  const table = Buffer.from(JSON.stringify(MOCK_SCALARS));
  const tableEnd = 112 + Math.ceil(table.length / 4) * 4;
  const topo = Buffer.alloc(tableEnd + 12 * n + 4 * n + 8 * b + 12 * t + 24 * b);
  topo.writeUInt8(1, 0); topo.writeUInt8(PROTOCOL_VERSION, 1);
  topo.writeUInt32LE(n, 4); topo.writeUInt32LE(b, 8); topo.writeUInt32LE(t, 12);
  const radius = m.radius, transit = 1.0, timeLimit = 40.0;
  topo.writeDoubleLE(radius, 16); topo.writeDoubleLE(0.01, 24); topo.writeDoubleLE(timeLimit, 32); topo.writeDoubleLE(transit, 40);
  if (cfg.loading.kind === 'plate') {
    // The plate block (flag bit 1): the plane z = z_p, gap R below the lowest node, normal +z.
    const zp = Math.min(...m.positions.map((p) => p[2])) - (cfg.loading.gap ?? 0.01) * radius;
    topo.writeUInt16LE(2, 2);
    [0, 0, zp, 0, 0, 1, PLATE_HALF_WIDTH * radius].forEach((x, k) => topo.writeDoubleLE(x, 48 + 8 * k));
  }
  topo.writeUInt32LE(MOCK_SCALARS.length, 104); topo.writeUInt32LE(table.length, 108);
  table.copy(topo, 112);
  let o = tableEnd;
  for (const p of m.positions) { for (const x of p) { topo.writeFloatLE(x, o); o += 4; } }
  for (const x of m.masses) { topo.writeFloatLE(x, o); o += 4; }
  for (const [i, j] of m.bonds) { topo.writeUInt32LE(i, o); topo.writeUInt32LE(j, o + 4); o += 8; }
  for (const tri of m.triangles) { for (const x of tri) { topo.writeUInt32LE(x, o); o += 4; } }
  for (const [ta, tb] of m.bond_triangles) {
    for (const x of circ[ta]) { topo.writeFloatLE(x, o); o += 4; }
    for (const x of circ[tb]) { topo.writeFloatLE(x, o); o += 4; }
  }
  const run = {
    id: `mock${nextId++}`, cfg, created: Date.now() / 1000, state: 'running', m, n, b, region, order, breakT, topo, radius, transit, timeLimit,
    t: 0, nBroken: 0, fragIds: new Uint32Array(n), fragVersion: 0, clients: new Set(), summary: null,
    pos: new Float32Array(3 * n), strength, stats: { nFragments: 1, ratio: 1 },
  };
  computePositions(run);
  run.timer = setInterval(() => step(run), 20);
  runs.set(run.id, run);
  return run;
}

function relabel(run) {
  const { n, m } = run;
  const parent = new Int32Array(n).map((_, i) => i);
  const find = (x) => { while (parent[x] !== x) { parent[x] = parent[parent[x]]; x = parent[x]; } return x; };
  const broken = new Uint8Array(run.b);
  for (let q = 0; q < run.nBroken; q++) broken[run.order[q]] = 1;
  for (let q = 0; q < run.b; q++) {
    if (broken[q]) continue;
    const a = find(m.bonds[q][0]), c = find(m.bonds[q][1]);
    if (a !== c) { if (a < c) parent[c] = a; else parent[a] = c; }
  }
  const mass = new Map();
  for (let i = 0; i < n; i++) { const r = find(i); run.fragIds[i] = r; mass.set(r, (mass.get(r) || 0) + m.masses[i]); }
  const tot = m.masses.reduce((x, y) => x + y, 0);
  const ms = [...mass.values()].sort((x, y) => y - x);
  run.stats = { nFragments: mass.size, ratio: ms[0] / tot, masses: ms, tot };
  run.fragVersion++;
}

function computePositions(run) {
  const { n, m, pos, t } = run;
  const grow = 1 + 0.012 * Math.sin(t * 2.2) * Math.exp(-t / 8) + 0.02 * run.strength * Math.max(0, t - 2);
  for (let i = 0; i < n; i++) {
    const p = m.positions[i];
    const sep = run.stats.nFragments > 1 && run.fragIds[i] !== 0 ? 0.03 * Math.max(0, t - 4) : 0;
    for (let d = 0; d < 3; d++) pos[3 * i + d] = p[d] * (grow + sep);
  }
}

function step(run) {
  if (run.state !== 'running') return;
  run.t += 0.06;
  let changed = false;
  while (run.nBroken < run.order.length && run.breakT[run.order[run.nBroken]] <= run.t) { run.nBroken++; changed = true; }
  if (changed) run.needRelabel = true;
  const now = Date.now();
  if (run.needRelabel && (!run.lastRelabel || now - run.lastRelabel > 400 || run.nBroken === run.order.length)) {
    relabel(run); run.needRelabel = false; run.lastRelabel = now;
  }
  computePositions(run);
  const lastBreak = run.order.length ? run.breakT[run.order[run.order.length - 1]] : 0;
  if (run.t > lastBreak + 6 || run.t >= run.timeLimit) finish(run, run.t >= run.timeLimit ? 'time_limit' : 'relaxed');
}

function summaryOf(run, reason) {
  const st = run.stats;
  const masses = st.masses || [run.m.masses.reduce((x, y) => x + y, 0)];
  const tot = masses.reduce((x, y) => x + y, 0);
  const rest = masses.slice(1);
  const mbar = rest.length ? rest.reduce((a, x) => a + x * x, 0) / rest.reduce((a, x) => a + x, 0) : 0;
  return {
    config: run.cfg, n_nodes: run.n, n_bonds: run.b, n_triangles: run.m.triangles.length, steps: Math.round(run.t / 0.01),
    sim_time: run.t, sim_time_natural: run.t, wall_s: 0, stop_reason: reason, failure: null,
    broken_bonds: run.nBroken, n_fragments: masses.length, m_max_over_m_tot: masses[0] / tot, mbar,
    fragment_masses: masses, energy: energy(run), natural_units: { total_mass: tot, transit_time: 1 },
    load: { energy_ratio: run.strength, pressure_ratio: run.strength },
  };
}

function energy(run) {
  const t = run.t;
  const e0 = 0.01 * run.strength;
  const released = e0 * 0.3 * (run.nBroken / Math.max(1, run.b));
  const kin = e0 * (0.5 + 0.5 * Math.cos(2.2 * t) * Math.exp(-t / 5));
  return { kinetic: kin, elastic: e0 - kin - released, work: 0, dissipated: 0, released };
}

function finish(run, reason) {
  clearInterval(run.timer);
  run.state = reason === 'cancelled' ? 'cancelled' : 'completed';
  if (reason !== 'cancelled') run.summary = summaryOf(run, reason);
  for (const c of run.clients) { sendFrame(run, c, true); closeClient(run, c); }
}

function closeClient(run, c) {
  if (run.summary) wsSend(c.sock, 1, Buffer.from(JSON.stringify({ type: 'summary', summary: run.summary })));
  else wsSend(c.sock, 1, Buffer.from(JSON.stringify({ type: 'end', state: run.state, error: 'cancelled by the user' })));
  const code = Buffer.alloc(2); code.writeUInt16BE(1000);
  wsSend(c.sock, 8, code);
  clearInterval(c.timer);
  run.clients.delete(c);
  setTimeout(() => c.sock.end(), 100);
}

function sendFrame(run, c, final) {
  const key = !c.sentKey;
  const from = key ? 0 : c.brokenSent;
  const nb = run.nBroken - from;
  const withIds = key || final || c.fragVersion !== run.fragVersion;
  const n = run.n;
  const header = 40 + 8 * MOCK_SCALARS.length;
  const buf = Buffer.alloc(header + 12 * n + 4 * nb + (withIds ? 4 * n : 0));
  buf.writeUInt8(2, 0); buf.writeUInt8(PROTOCOL_VERSION, 1);
  buf.writeUInt16LE(1 | (withIds ? 2 : 0) | (key ? 4 : 0) | (final ? 8 : 0), 2);
  buf.writeUInt32LE(n, 4);
  buf.writeBigUInt64LE(BigInt(Math.round(run.t / 0.01)), 8);
  buf.writeDoubleLE(run.t, 16);
  buf.writeUInt32LE(nb, 24); buf.writeUInt32LE(withIds ? n : 0, 28); buf.writeUInt32LE(MOCK_SCALARS.length, 32);
  const values = {
    ...energy(run), broken_bonds: run.nBroken, n_fragments: run.stats.nFragments, m_max_over_m_tot: run.stats.ratio, mean_radius: run.radius,
  };
  MOCK_SCALARS.forEach((f, i) => buf.writeDoubleLE(values[f.name], 40 + 8 * i));
  Buffer.from(run.pos.buffer, run.pos.byteOffset, run.pos.byteLength).copy(buf, header);
  let o = header + 12 * n;
  for (let q = from; q < run.nBroken; q++) { buf.writeUInt32LE(run.order[q], o); o += 4; }
  if (withIds) Buffer.from(run.fragIds.buffer).copy(buf, o);
  c.sentKey = true; c.brokenSent = run.nBroken; c.fragVersion = run.fragVersion;
  wsSend(c.sock, 2, buf);
}

// ------------------------------------------------------------------ minimal WebSocket server side
function wsSend(sock, opcode, payload) {
  const len = payload.length;
  let head;
  if (len < 126) { head = Buffer.alloc(2); head[1] = len; }
  else if (len < 65536) { head = Buffer.alloc(4); head[1] = 126; head.writeUInt16BE(len, 2); }
  else { head = Buffer.alloc(10); head[1] = 127; head.writeBigUInt64BE(BigInt(len), 2); }
  head[0] = 0x80 | opcode;
  if (!sock.destroyed) { sock.write(head); sock.write(payload); }
}

function onUpgrade(req, sock) {
  const u = new URL(req.url, 'http://x');
  const mm = u.pathname.match(/^\/api\/runs\/([^/]+)\/stream$/);
  const run = mm && runs.get(mm[1]);
  if (!run) { sock.end('HTTP/1.1 404 Not Found\r\n\r\n'); return; }
  const fps = Number(u.searchParams.get('fps') || 30);
  const accept = crypto.createHash('sha1').update(req.headers['sec-websocket-key'] + '258EAFA5-E914-47DA-95CA-C5AB0DC85B11').digest('base64');
  sock.write(`HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: ${accept}\r\n\r\n`);
  sock.on('error', () => {});
  sock.on('data', () => {});
  const c = { sock, sentKey: false, brokenSent: 0, fragVersion: -1 };
  wsSend(sock, 1, Buffer.from(JSON.stringify({ type: 'hello', protocol: PROTOCOL_VERSION, run_id: run.id, state: run.state })));
  wsSend(sock, 2, run.topo);
  if (run.state !== 'running') { sendFrame(run, c, true); closeClient(run, c); return; }
  run.clients.add(c);
  c.timer = setInterval(() => { if (run.state === 'running') sendFrame(run, c, false); }, 1000 / fps);
  sock.on('close', () => { clearInterval(c.timer); run.clients.delete(c); });
}

// ------------------------------------------------------------------ HTTP
function json(res, status, body) {
  res.writeHead(status, { 'content-type': 'application/json' });
  res.end(JSON.stringify(body));
}

const server = http.createServer((req, res) => {
  const u = new URL(req.url, 'http://x');
  const p = u.pathname;
  if (p === '/api/health') return json(res, 200, { status: 'ok', version: 'mock' });
  if (p === '/api/runs' && req.method === 'POST') {
    let body = '';
    req.on('data', (d) => { body += d; });
    req.on('end', () => {
      let c;
      try { c = JSON.parse(body); } catch (e) { return json(res, 400, { error: String(e), field: 'config' }); }
      const cfg = { nodes: 10000, seed: 1, breaking_strain: 0.02, damping: 0, record: false, max_time: 40, loading: { kind: 'impact', energy_ratio: 4 }, ...c };
      const err = validate(cfg);
      if (err) return json(res, 422, err);
      const run = makeRun(cfg);
      return json(res, 201, { id: run.id, state: run.state });
    });
    return;
  }
  if (p === '/api/runs') {
    return json(res, 200, { runs: [...runs.values()].map((r) => ({
      id: r.id, state: r.state, nodes: r.n, created_at: r.created, progress: r.t / r.timeLimit, config: r.cfg,
      result: r.summary && { n_fragments: r.summary.n_fragments, m_max_over_m_tot: r.summary.m_max_over_m_tot, broken_bonds: r.summary.broken_bonds },
    })) });
  }
  const mm = p.match(/^\/api\/runs\/([^/]+)(\/fragments)?$/);
  if (mm) {
    const run = runs.get(mm[1]);
    if (!run) return json(res, 404, { error: 'no such run' });
    if (req.method === 'DELETE') { if (run.state === 'running') finish(run, 'cancelled'); return json(res, 200, { id: run.id, state: run.state }); }
    if (mm[2]) {
      const broken = run.order.slice(0, run.nBroken);
      return json(res, 200, { broken_bonds: broken, fragment_ids: [...run.fragIds] });
    }
    return json(res, 200, { id: run.id, state: run.state, progress: run.t / run.timeLimit, config: run.cfg, summary: run.summary });
  }
  let file = path.join(webRoot, decodeURIComponent(p === '/' ? '/index.html' : p));
  if (!file.startsWith(webRoot) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) { res.writeHead(404); return res.end('not found'); }
  res.writeHead(200, { 'content-type': MIME[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
server.on('upgrade', onUpgrade);
server.listen(port, '127.0.0.1', () => console.log(`mock shellfrag on http://127.0.0.1:${port}/`));

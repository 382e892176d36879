// The page's sweeps: the "Sweep this config" form (POST /api/sweeps with the New run form's
// config as the base, the server's errors shown with the field they name) and the list of
// sweeps (GET /api/sweeps), each opening the study view.

import { buildConfig } from './form.js';

const $ = (id) => document.getElementById(id);

/** `a:b:n` (n values from a to b) or a list `a, b, c`. */
export function parseList(text) {
  const s = text.trim();
  const range = s.match(/^([^:]+):([^:]+):(\d+)$/);
  if (range) {
    const [a, b, n] = [Number(range[1]), Number(range[2]), Number(range[3])];
    if (n === 1) return [a];
    return Array.from({ length: n }, (_, k) => +(a + ((b - a) * k) / (n - 1)).toPrecision(12));
  }
  return s === '' ? [] : s.split(/[\s,]+/).filter(Boolean).map(Number);
}

export class Sweeps {
  /** `openSweep(id)`: what a click in the list and a created sweep do. */
  constructor(openSweep) {
    this.openSweep = openSweep;
    $('sweep-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.start(); });
    $('refresh-sweeps').addEventListener('click', () => this.load());
  }

  async start() {
    const error = $('sweep-error');
    error.textContent = '';
    const body = {
      base: buildConfig(),
      field: $('sweep-field').value.trim(),
      values: parseList($('sweep-values').value),
      seeds: parseList($('sweep-seeds').value),
      replay_frames: $('sweep-replay').checked,
    };
    // The swept field and the seeds are the sweep's, not the base's.
    delete body.base.seed;
    $('sweep-start').disabled = true;
    try {
      const r = await fetch('/api/sweeps', { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
      const j = await r.json().catch(() => null);
      if (!r.ok) {
        error.textContent = `${j?.field ? j.field + ': ' : ''}${j?.error || 'HTTP ' + r.status}`;
        return;
      }
      await this.load();
      this.openSweep(j.id);
    } catch (e) {
      error.textContent = `request failed: ${e}`;
    } finally {
      $('sweep-start').disabled = false;
    }
  }

  async load() {
    try {
      const r = await fetch('/api/sweeps');
      if (!r.ok) return;
      const { sweeps } = await r.json();
      const ul = $('sweeps');
      ul.replaceChildren();
      for (const s of sweeps) {
        const li = document.createElement('li');
        li.dataset.id = s.id;
        const id = document.createElement('span'); id.className = 'rid'; id.textContent = String(s.id).slice(0, 14);
        const st = document.createElement('span'); st.className = `rstate state-${s.state}`; st.textContent = s.state;
        const d = document.createElement('span'); d.className = 'rdesc';
        d.textContent = `${s.field} × ${s.values.length} · ${s.seeds.length} seeds · ${Math.round(100 * s.progress)} %`;
        li.append(id, st, d);
        li.title = `open sweep ${s.id}`;
        li.addEventListener('click', () => this.openSweep(s.id));
        ul.append(li);
      }
      if (!sweeps.length) {
        const li = document.createElement('li'); li.className = 'empty'; li.textContent = 'no sweeps yet'; ul.append(li);
      }
    } catch (e) { /* server away: the status line says so */ }
  }
}

// The run on screen: what its stream and the API delivered so far (its topology, the bonds
// broken, the fragment ids and the largest fragment, its summary or end message) and where it
// is in its life cycle. One instance, reset when another run is opened.

/** The life cycle states a run goes through on the page. */
export const ACTIVE_STATES = ['connecting', 'queued', 'running'];

export class RunState {
  constructor() {
    this.state = 'idle'; // idle | connecting | queued | running | completed | failed | cancelled
    this.reset(null);
  }

  /** Forgets the run shown so far; `id` is the run to show next. */
  reset(id) {
    this.id = id;
    this.topo = null;
    this.brokenSet = null; // Uint8Array per bond
    this.brokenCount = 0;
    this.fragIds = null; // the fragment ids received last
    this.fragMass = null; // Float64Array scratch: mass per fragment id
    this.largestId = 0;
    this.frames = 0;
    this.keyFrames = 0;
    this.q16ChangeFrames = 0;
    this.summary = null;
    this.endMessage = null;
    this.events = null; // the crack events of the summary or end message (events.json's)
    this.downloads = []; // the keys of the run's `links` shown as download links
    this.positionsSample = null; // the first nodes' coordinates of the replay frame shown last
  }

  get active() { return ACTIVE_STATES.includes(this.state); }

  setTopology(t) {
    this.topo = t;
    this.brokenSet = new Uint8Array(t.b);
    this.brokenCount = 0;
    this.fragIds = new Uint32Array(t.n);
    this.fragMass = new Float64Array(t.n);
  }

  /** Marks the bonds in `broken` broken; returns the ones that were not yet. */
  markBroken(broken) {
    const fresh = [];
    for (let q = 0; q < broken.length; q++) {
      const b = broken[q];
      if (b < this.topo.b && !this.brokenSet[b]) { this.brokenSet[b] = 1; this.brokenCount++; fresh.push(b); }
    }
    return fresh;
  }

  /** Forgets every broken bond (a replay stepping back in time). */
  forgetBroken() {
    this.brokenSet.fill(0);
    this.brokenCount = 0;
  }

  /** The largest fragment by mass from the current ids (the smallest id among equals). */
  findLargest() {
    const { n, masses } = this.topo;
    const ids = this.fragIds, mass = this.fragMass;
    for (let i = 0; i < n; i++) mass[ids[i]] = 0;
    let best = 0, bestM = -1;
    for (let i = 0; i < n; i++) {
      const id = ids[i];
      const m = (mass[id] += masses[i]);
      if (m > bestM || (m === bestM && id < best)) { bestM = m; best = id; }
    }
    this.largestId = best;
    return best;
  }
}

// The counters under the 3D view: broken bonds, fragments, M_max/M_tot, the share of broken
// bonds on fragment boundaries, crack clusters and the time (R/c).

const $ = (id) => document.getElementById(id);
const fmtRatio = (x) => (x == null || !isFinite(x) ? '–' : x.toFixed(4));
const fmtInt = (x) => (x == null || !isFinite(x) ? '–' : String(Math.round(x)));
export const fmtTime = (x) => (x == null || !isFinite(x) ? '–' : x.toFixed(2));

const NONE = { brokenBonds: null, nFragments: null, mMaxOverMTot: null, boundaryFraction: null, crackClusters: null, time: null };

/** The counters of a frame's scalars at time `time` (R/c). */
export function frameCounters(s, time) {
  return {
    brokenBonds: s.broken_bonds, nFragments: s.n_fragments, mMaxOverMTot: s.m_max_over_m_tot,
    boundaryFraction: s.boundary_fraction, crackClusters: s.crack_clusters, time,
  };
}

export class Counters {
  constructor() { this.show(null); }

  /** Shows `c` (null: none yet); `values` and `shown` keep the numbers and their text. */
  show(c) {
    this.values = c ?? { ...NONE };
    const v = this.values;
    this.shown = {
      brokenBonds: fmtInt(v.brokenBonds),
      nFragments: fmtInt(v.nFragments),
      mMaxOverMTot: fmtRatio(v.mMaxOverMTot),
      boundaryFraction: fmtTime(v.boundaryFraction),
      crackClusters: fmtInt(v.crackClusters),
      time: fmtTime(v.time),
    };
    $('c-broken').textContent = this.shown.brokenBonds;
    $('c-fragments').textContent = this.shown.nFragments;
    $('c-ratio').textContent = this.shown.mMaxOverMTot;
    $('c-boundary').textContent = this.shown.boundaryFraction;
    $('c-clusters').textContent = this.shown.crackClusters;
    $('c-time').textContent = this.shown.time;
  }
}

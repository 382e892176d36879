// Level of detail for large shells: two coarse triangulations whose vertices are subsets of the
// nodes (about one in ten and one in twenty), so they deform and fly with the same position
// buffer. The coarser one is drawn where its triangles are small enough on screen.
//
// A triangle of a level is drawn instead of the triangles of the next finer level under it when
// all the fine triangles under those lie in one fragment. Every triangle is listed under each
// triangle of the next coarser level that contains its centroid or one of its corners, so a
// region drawn finer is covered without holes, and the triangles that straddle the edge between
// a coarse and a finer region are drawn by the finer one.

import { ConvexHull } from 'three/addons/math/ConvexHull.js';
import { Vector3 } from 'three';

export const LOD_MIN_NODES = 20000;

/** Node adjacency (CSR) from the bond list. */
function adjacency(n, bonds) {
  const deg = new Uint32Array(n + 1);
  for (let k = 0; k < bonds.length; k++) deg[bonds[k] + 1]++;
  for (let i = 0; i < n; i++) deg[i + 1] += deg[i];
  const off = deg.slice();
  const nbr = new Uint32Array(bonds.length);
  const fill = off.slice();
  for (let k = 0; k < bonds.length; k += 2) {
    const i = bonds[k], j = bonds[k + 1];
    nbr[fill[i]++] = j;
    nbr[fill[j]++] = i;
  }
  return { off, nbr };
}

/** Greedy subsample: a node is taken unless one within `hops` bonds was taken already. */
function subsample(n, adj, hops) {
  const blocked = new Uint8Array(n);
  const picked = [];
  let frontier = [], next = [];
  const seen = new Int32Array(n).fill(-1);
  for (let i = 0; i < n; i++) {
    if (blocked[i]) continue;
    picked.push(i);
    blocked[i] = 1;
    seen[i] = i;
    frontier = [i];
    for (let h = 0; h < hops; h++) {
      next = [];
      for (const u of frontier) {
        for (let e = adj.off[u]; e < adj.off[u + 1]; e++) {
          const v = adj.nbr[e];
          if (seen[v] !== i) { seen[v] = i; blocked[v] = 1; next.push(v); }
        }
      }
      frontier = next;
    }
  }
  return picked;
}

/**
 * One level: the convex hull of a subsample (no two nodes within `hops` bonds), oriented like the
 * fine triangles, with the triangles `finer` (node triples) listed under each of its triangles.
 */
function buildLevel(n, P, adj, hops, finer) {
  const picked = subsample(n, adj, hops);
  const pts = picked.map((i) => {
    const v = new Vector3(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
    v.node = i;
    return v;
  });
  const hull = new ConvexHull().setFromPoints(pts);
  const tris = [];
  for (const face of hull.faces) {
    const ring = [];
    let e = face.edge;
    do { ring.push(e.head().point.node); e = e.next; } while (e !== face.edge);
    for (let k = 1; k + 1 < ring.length; k++) tris.push(ring[0], ring[k], ring[k + 1]);
  }
  const tc = tris.length / 3;
  const ctri = new Uint32Array(tris);
  // Orientation: counter-clockwise seen from outside, like the fine triangles.
  const det = (a, b, x, y, z) => {
    const ax = P[3 * a], ay = P[3 * a + 1], az = P[3 * a + 2];
    const bx = P[3 * b], by = P[3 * b + 1], bz = P[3 * b + 2];
    return (ay * bz - az * by) * x + (az * bx - ax * bz) * y + (ax * by - ay * bx) * z;
  };
  for (let c = 0; c < tc; c++) {
    const a = ctri[3 * c], b = ctri[3 * c + 1], d = ctri[3 * c + 2];
    if (det(a, b, P[3 * d], P[3 * d + 1], P[3 * d + 2]) < 0) { ctri[3 * c + 1] = d; ctri[3 * c + 2] = b; }
  }
  // Neighbour across each edge (edge k goes from corner k to corner k+1).
  const edgeOwner = new Map();
  const nb = new Int32Array(3 * tc).fill(-1);
  for (let c = 0; c < tc; c++) {
    for (let k = 0; k < 3; k++) {
      const a = ctri[3 * c + k], b = ctri[3 * c + ((k + 1) % 3)];
      const key = a < b ? a * n + b : b * n + a;
      const other = edgeOwner.get(key);
      if (other === undefined) edgeOwner.set(key, 3 * c + k);
      else { nb[3 * c + k] = Math.floor(other / 3); nb[other] = c; }
    }
  }
  // Visibility walk on the coarse triangulation to the triangle whose cone holds (x, y, z).
  let last = 0;
  const locate = (x, y, z) => {
    let c = last;
    for (let steps = 0; steps < 4 * tc; steps++) {
      let moved = false;
      for (let k = 0; k < 3; k++) {
        const a = ctri[3 * c + k], b = ctri[3 * c + ((k + 1) % 3)];
        if (det(a, b, x, y, z) < 0 && nb[3 * c + k] >= 0) { c = nb[3 * c + k]; moved = true; break; }
      }
      if (!moved) break;
    }
    last = c;
    return c;
  };
  const nodeOwner = new Int32Array(n);
  for (let i = 0; i < n; i++) nodeOwner[i] = locate(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
  // Lists of finer triangles per triangle of this level (centroid owner and corner owners, distinct).
  const t = finer.length / 3;
  const owners = new Int32Array(4 * t);
  const count = new Uint32Array(tc + 1);
  for (let k = 0; k < t; k++) {
    const a = finer[3 * k], b = finer[3 * k + 1], d = finer[3 * k + 2];
    const cx = P[3 * a] + P[3 * b] + P[3 * d], cy = P[3 * a + 1] + P[3 * b + 1] + P[3 * d + 1], cz = P[3 * a + 2] + P[3 * b + 2] + P[3 * d + 2];
    const o = [locate(cx, cy, cz), nodeOwner[a], nodeOwner[b], nodeOwner[d]];
    for (let q = 0; q < 4; q++) {
      let dup = false;
      for (let r = 0; r < q; r++) if (o[r] === o[q]) dup = true;
      owners[4 * k + q] = dup ? -1 : o[q];
      if (!dup) count[o[q] + 1]++;
    }
  }
  for (let c = 0; c < tc; c++) count[c + 1] += count[c];
  const listOff = count.slice();
  const fill = count.slice(0, tc);
  const list = new Uint32Array(listOff[tc]);
  for (let k = 0; k < t; k++) {
    for (let q = 0; q < 4; q++) {
      const c = owners[4 * k + q];
      if (c >= 0) list[fill[c]++] = k;
    }
  }
  return { tc, tri: ctri, listOff, list, nodes: picked.length, clean: new Uint8Array(tc), stamp: new Uint32Array(t) };
}

/**
 * The two coarse levels of a topology (null under LOD_MIN_NODES nodes): `levels[0]` over the fine
 * triangles, `levels[1]` over those of `levels[0]`.
 */
export function buildCoarse(topo) {
  const { n, positions: P, triangles: T, bonds } = topo;
  if (n < LOD_MIN_NODES) return null;
  const t0 = performance.now();
  const adj = adjacency(n, bonds);
  const hops = Number(new URLSearchParams(location.search).get('lodhops')) || 2;
  const mid = buildLevel(n, P, adj, hops, T);
  const top = buildLevel(n, P, adj, hops + 1, mid.tri);
  // Mean bond length (for the on-screen size test).
  let sum = 0;
  const nbSample = Math.min(bonds.length / 2, 5000);
  for (let k = 0; k < nbSample; k++) {
    const i = bonds[2 * k], j = bonds[2 * k + 1];
    sum += Math.hypot(P[3 * i] - P[3 * j], P[3 * i + 1] - P[3 * j + 1], P[3 * i + 2] - P[3 * j + 2]);
  }
  return {
    levels: [mid, top],
    bondLength: sum / Math.max(1, nbSample),
    buildMs: performance.now() - t0,
    epoch: 0,
  };
}

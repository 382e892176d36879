// Geometry of the shell the 3D view needs besides the positions themselves.

/** Circumcentre of every triangle (initial positions), pushed out onto the sphere. */
export function circumcentres(topo) {
  const { t, triangles: tri, positions: P, radius } = topo;
  const out = new Float32Array(3 * t);
  for (let k = 0; k < t; k++) {
    const a = 3 * tri[3 * k], b = 3 * tri[3 * k + 1], c = 3 * tri[3 * k + 2];
    const ux = P[b] - P[a], uy = P[b + 1] - P[a + 1], uz = P[b + 2] - P[a + 2];
    const vx = P[c] - P[a], vy = P[c + 1] - P[a + 1], vz = P[c + 2] - P[a + 2];
    // n = u x v; centre = a + ((|u|^2 v - |v|^2 u) x n) / (2 |n|^2)
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    const uu = ux * ux + uy * uy + uz * uz, vv = vx * vx + vy * vy + vz * vz;
    const wx = uu * vx - vv * ux, wy = uu * vy - vv * uy, wz = uu * vz - vv * uz;
    const nn = 2 * (nx * nx + ny * ny + nz * nz) || 1;
    let x = P[a] + (wy * nz - wz * ny) / nn;
    let y = P[a + 1] + (wz * nx - wx * nz) / nn;
    let z = P[a + 2] + (wx * ny - wy * nx) / nn;
    const r = Math.hypot(x, y, z) || 1;
    out[3 * k] = x * radius / r; out[3 * k + 1] = y * radius / r; out[3 * k + 2] = z * radius / r;
  }
  return out;
}

/**
 * Mean distance of the nodes from the centre, from at most about 4096 of them (it only sets how
 * far the camera backs off as the fragments fly apart).
 */
export function meanDistance(p) {
  const n = p.length / 3;
  const stride = Math.max(1, Math.floor(n / 4096));
  let sum = 0, m = 0;
  for (let j = 0; j < p.length; j += 3 * stride, m++) sum += Math.hypot(p[j], p[j + 1], p[j + 2]);
  return sum / Math.max(1, m);
}

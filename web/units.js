// Natural units of a run (docs/model.md, "Units"): a run is dimensionless when its config has
// R = E = rho = 1 (sim-core's defaults), and then its energies are shown in units of
// E* = M v*^2 / 2 rather than as "J"; times are always shown in R/c.

/** Whether a config (with defaults filled in, as GET /api/runs/{id} gives it) is dimensionless. */
export function isDimensionless(cfg) {
  return !!cfg && cfg.radius === 1 && cfg.young === 1 && cfg.density === 1;
}

/** E* = M v*^2 / 2 with M = rho h 4 pi R^2 and v* = eps_c sqrt(2 E / rho) (sim-core/src/config/units.rs). */
export function eStar(cfg) {
  const m = cfg.density * cfg.thickness * 4 * Math.PI * cfg.radius * cfg.radius;
  const v = cfg.breaking_strain * Math.sqrt(2 * cfg.young / cfg.density);
  return 0.5 * m * v * v;
}

/** How energies are shown for a config: divide by `scale`, label with `unit`. */
export function energyUnit(cfg) {
  if (isDimensionless(cfg)) {
    const e = eStar(cfg);
    if (e > 0 && Number.isFinite(e)) return { scale: e, unit: 'E*' };
  }
  return { scale: 1, unit: 'J' };
}

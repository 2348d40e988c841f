// Units shown in the page. The wire is SI with radians (docs/api.md); the page shows angles and
// angular rates in degrees. Angular accelerations (U2..U4, rotational disturbances, ESO z3) stay
// in rad/s^2: the paper specifies its disturbances as unit steps in rad/s^2.

export const RAD2DEG = 180 / Math.PI;
export const DEG2RAD = Math.PI / 180;

/** Display unit and scale for a wire unit: `{unit, scale}` with display = wire * scale. */
export function displayUnit(wireUnit) {
  switch (wireUnit) {
    case 'rad': return { unit: '°', scale: RAD2DEG };
    case 'rad/s': return { unit: '°/s', scale: RAD2DEG };
    default: return { unit: prettyUnit(wireUnit || ''), scale: 1 };
  }
}

export const ANGLE_AXES = new Set(['roll', 'pitch', 'yaw']);

/** Compact number for tables and readouts; `null`/undefined prints as an en dash. */
export function fmt(v, digits = 3) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '–';
  const a = Math.abs(v);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(2);
  return Number(v.toPrecision(digits)).toString();
}

/** Rounds a value onto a slider's step grid (avoids 0.30000000000000004 on the wire). */
export function roundToStep(v, step) {
  if (!(step > 0)) return v;
  const decimals = Math.max(0, Math.min(12, Math.ceil(-Math.log10(step)) + 1));
  return Number(v.toFixed(decimals));
}

/** `m/s^2` → `m/s²`, `kg m^2` → `kg·m²` (display only). */
export function prettyUnit(u) {
  return u.replace(/\^-1\b/g, '⁻¹').replace(/\^2/g, '²').replace(/\^3/g, '³').replace(/ (?=[a-zA-Z])/g, '·');
}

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

/**
 * Compact number for tables and readouts: `digits` significant digits, trailing zeros dropped;
 * `null`/undefined (anything not a finite number) prints as an en dash. Below 1e-3 and from 1e5
 * on it is an exponent (2.50e+5), unless `exponent: false` (the analysis panel's and the
 * workbench's figures).
 */
export function fmt(v, digits = 3, { exponent = true } = {}) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '–';
  const a = Math.abs(v);
  if (exponent && a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(2);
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

/**
 * Reads a number typed by a person: surrounding blanks are ignored and a decimal comma is read
 * as a decimal point ("7,5" is 7.5). Returns `{value}` or `{error: 'not a number'}`; an empty
 * box is not a number either (it must never become 0).
 */
export function parseNumber(text) {
  const s = String(text ?? '').trim().replace(/^\+/, '');
  const t = /^-?\d*,\d+$|^-?\d+,$/.test(s) ? s.replace(',', '.') : s;
  if (!/^-?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i.test(t)) return { error: 'not a number' };
  const v = Number(t);
  return Number.isFinite(v) ? { value: v } : { error: 'not a number' };
}

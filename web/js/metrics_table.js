// Live metrics table (computed by the core, DESIGN.md §5): one block per vehicle, one row per
// metric, one column per axis. Angle axes are shown in degrees where the metric is linear in
// the angle.
import { RAD2DEG, ANGLE_AXES } from './units.js';
import { vehicleColor } from './colors.js';

const AXES = ['x', 'y', 'z', 'roll', 'pitch', 'yaw'];
const SYM = { x: 'x', y: 'y', z: 'z', roll: 'φ', pitch: 'θ', yaw: 'ψ' };
// [key, row label, title, scales with the angle]
export const ROWS = [
  ['rise_time', 'rise s', 'rise time 10–90 % (s)', false],
  ['settling_time', 'settle s', 'settling time, 2 % band (s)', false],
  ['overshoot', 'OS %', 'overshoot (%)', false],
  ['steady_state_error', 'e∞', 'steady-state error (m, or ° for angles)', true],
  ['iae', 'IAE', 'integral of |e| (m·s, or °·s for angles)', true],
  ['tv', 'TV', 'total variation Σ|Δu| of the axis input (shows chattering)', false],
  ['peak_deviation', 'peak', 'peak deviation after a disturbance (m, or °)', true],
  ['recovery_time', 'recov s', 'recovery time after a disturbance (s)', false],
];

/** At most six characters: enough digits to compare, never an exponent. */
export function cell(v) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '–';
  const a = Math.abs(v);
  if (a >= 1e5) return v.toExponential(0);
  if (a >= 100) return v.toFixed(0);
  if (a >= 10) return v.toFixed(1);
  if (a >= 1) return v.toFixed(2);
  const s = v.toFixed(3);
  return s === '-0.000' ? '0.000' : s;
}

export class MetricsTable {
  constructor(table) {
    this.table = table;
    const tr = document.createElement('tr');
    for (const h of ['metric', ...AXES.map((a) => SYM[a])]) {
      const th = document.createElement('th');
      th.textContent = h;
      th.scope = 'col';
      tr.append(th);
    }
    table.tHead.replaceChildren(tr);
    this.sig = '';
    this.cells = [];
  }

  update(frame) {
    const vehicles = frame.vehicles || [];
    const sig = vehicles.map((v) => v.controller).join(',');
    if (sig !== this.sig) this.rebuild(vehicles, sig);
    vehicles.forEach((v, i) => {
      ROWS.forEach(([key, , , ang], r) => {
        AXES.forEach((a, c) => {
          let val = v.metrics?.[a]?.[key];
          if (ang && ANGLE_AXES.has(a) && Number.isFinite(val)) val *= RAD2DEG;
          const td = this.cells[i][r][c];
          const txt = cell(val);
          if (td.textContent !== txt) {
            td.textContent = txt;
            td.classList.toggle('na', txt === '–');
          }
        });
      });
    });
  }

  rebuild(vehicles, sig) {
    this.sig = sig;
    const body = this.table.tBodies[0];
    body.replaceChildren();
    this.cells = vehicles.map((v, i) => {
      const head = document.createElement('tr');
      head.className = 'veh';
      const td = document.createElement('td');
      td.colSpan = AXES.length + 1;
      const sw = document.createElement('span');
      sw.className = 'swatch';
      sw.style.background = vehicleColor(v.controller, i);
      td.append(sw, document.createTextNode(` ${v.controller}`));
      head.append(td);
      body.append(head);
      return ROWS.map(([, label, title]) => {
        const tr = document.createElement('tr');
        const th = document.createElement('th');
        th.scope = 'row';
        th.textContent = label;
        th.title = title;
        tr.append(th);
        const cells = AXES.map(() => {
          const c = document.createElement('td');
          c.textContent = '–';
          c.className = 'na';
          tr.append(c);
          return c;
        });
        body.append(tr);
        return cells;
      });
    });
  }
}

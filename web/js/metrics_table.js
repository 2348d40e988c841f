// Live metrics table per vehicle and axis (metrics computed by the core, DESIGN.md §5).
// Angle axes are shown in degrees where the metric is linear in the angle.
import { fmt, RAD2DEG, ANGLE_AXES } from './units.js';
import { vehicleColor } from './colors.js';

const AXES = ['x', 'y', 'z', 'roll', 'pitch', 'yaw'];
const SYM = { x: 'x', y: 'y', z: 'z', roll: 'φ', pitch: 'θ', yaw: 'ψ' };
// [key, header, title, scales with angle]
const COLS = [
  ['rise_time', 'rise', 'rise time 10–90 % (s)', false],
  ['settling_time', 'settle', 'settling time, 2 % band (s)', false],
  ['overshoot', 'OS %', 'overshoot (%)', false],
  ['steady_state_error', 'e∞', 'steady-state error (m or °)', true],
  ['iae', 'IAE', 'integral of |e| (m·s or °·s)', true],
  ['tv', 'TV', 'total variation Σ|Δu| of the axis input (chattering)', false],
  ['peak_deviation', 'peak', 'peak deviation after a disturbance (m or °)', true],
  ['recovery_time', 'rec', 'recovery time after a disturbance (s)', false],
];

export class MetricsTable {
  constructor(table) {
    this.table = table;
    const tr = document.createElement('tr');
    for (const [, head, title] of [[null, 'axis', 'axis'], ...COLS]) {
      const th = document.createElement('th');
      th.textContent = head;
      th.title = title;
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
      for (const a of AXES) {
        const m = v.metrics?.[a] || {};
        COLS.forEach(([key, , , ang], c) => {
          let val = m[key];
          if (ang && ANGLE_AXES.has(a) && Number.isFinite(val)) val *= RAD2DEG;
          const td = this.cells[i][a][c];
          const txt = fmt(val);
          if (td.textContent !== txt) {
            td.textContent = txt;
            td.classList.toggle('na', txt === '–');
          }
        });
      }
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
      td.colSpan = COLS.length + 1;
      const sw = document.createElement('span');
      sw.className = 'swatch';
      sw.style.background = vehicleColor(v.controller, i);
      td.append(sw, document.createTextNode(` ${v.controller}`));
      head.append(td);
      body.append(head);
      const rows = {};
      for (const a of AXES) {
        const tr = document.createElement('tr');
        const th = document.createElement('td');
        th.textContent = SYM[a];
        tr.append(th);
        rows[a] = COLS.map(() => {
          const c = document.createElement('td');
          c.textContent = '–';
          c.className = 'na';
          tr.append(c);
          return c;
        });
        body.append(tr);
      }
      return rows;
    });
  }
}

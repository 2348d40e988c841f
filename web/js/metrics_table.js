// Live metrics table (computed by the core, DESIGN.md §5): one block per vehicle, one row per
// metric, one column per axis. Angle axes are shown in degrees where the metric is linear in
// the angle.
import { RAD2DEG, ANGLE_AXES } from './units.js';
import { vehicleColor } from './colors.js';
import { AXES, SYM } from './labels.js';

// [key, row label, title, scales with the angle]
export const ROWS = [
  ['rise_time', 'rise s', 'rise time 10–90 % (s)', false],
  ['settling_time', 'settle s', 'settling time, 2 % band (s): from the set-point step, or, marked ↯, from the last disturbance onset when the axis left the band after it', false],
  ['overshoot', 'OS %', 'overshoot (%)', false],
  ['steady_state_error', 'e∞', 'steady-state error (m, or ° for angles)', true],
  ['iae', 'IAE', 'integral of |e| (m·s, or °·s for angles)', true],
  ['tv', 'TV', 'total variation Σ|Δu| of the axis input (shows chattering)', false],
  ['onset_peak_deviation', 'peak', 'peak deviation after the last disturbance onset, relative to the error at the onset: max |e − e(onset)| (m, or °). Live sessions have no undisturbed run to compare with.', true],
  ['onset_recovery_time', 'recov s', 'time from the onset until |e − e(onset)| is back within metrics.recovery_tol (s)', false],
];

// Batch runs (the Paper view): the disturbance's own effect, measured against the same run
// without that disturbance, and the raw figure beside it.
export const DISTURBANCE_ROWS = [
  ['peak_deviation', 'peak dev', 'the disturbance\'s own effect: max |y − y of the same run without it| after its onset (m, or °)', true],
  ['recovery_time', 'recov s', 'from the onset until |y − y without the disturbance| is back within metrics.recovery_tol (s)', false],
  ['peak_error', 'peak |e|', 'raw: max |ref − y| after the onset, the settling error that was already there included (m, or °)', true],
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
          const m = v.metrics?.[a];
          let val = m?.[key];
          if (ang && ANGLE_AXES.has(a) && Number.isFinite(val)) val *= RAD2DEG;
          // A settling that ended after a disturbance is counted from its onset, not from the
          // step (else a hover disturbed at 240 s reads "settle 243 s").
          let rel = false;
          if (key === 'settling_time' && Number.isFinite(val) && Number.isFinite(m?.disturbance_onset)
              && Number.isFinite(m?.segment_start) && m.segment_start + val > m.disturbance_onset) {
            val = m.segment_start + val - m.disturbance_onset;
            rel = true;
          }
          const td = this.cells[i][r][c];
          const txt = (rel ? '↯' : '') + cell(val);
          if (td.textContent !== txt) {
            td.title = rel ? `${cell(val)} s after the disturbance at t = ${cell(m.disturbance_onset)} s` : '';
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

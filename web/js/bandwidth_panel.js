// "Tune by bandwidth" mode of the Gains panel (issue 16 §4): for ADRC (pid-adrc) and LADRC, two
// sliders per attitude axis, the observer bandwidth ωo and the controller bandwidth ωc; b0 stays
// as it is. A slider move is ONE request, POST .../params/bandwidth, which the server turns into
// the underlying gains with src/tuning.* (the one implementation: β = (3ωo, 3ωo², ωo³),
// kp = ωc², kd = 2ωc, and the fal linear-zone equivalent for pid-adrc) and applies as one change:
// one Undo in the Tune tab reverts it (a drag merges into one change, as any slider's).
import { fmt } from './units.js';
import { el } from './dom.js';
import { axisName } from './labels.js';

const AXES = ['roll', 'pitch', 'yaw'].map((a) => [a, axisName(a)]);
const FIELDS = [['wo', 'ωo', 'observer bandwidth'], ['wc', 'ωc', 'controller bandwidth']];
const TUNABLE = ['pid-adrc', 'ladrc'];
const LABEL = { 'pid-adrc': 'ADRC (pid-adrc, fal linear-zone equivalent)', ladrc: 'LADRC' };
const THROTTLE_MS = 120;
const LOG_STEPS = 1000;
// Slider travel when the parameter table has no ladrc.<axis>.wo/wc row (it always has one).
const FALLBACK = { wo: { min: 1, max: 500 }, wc: { min: 0.1, max: 100 } };


export class BandwidthPanel {
  constructor(root, api, toast) {
    this.root = root;
    this.api = api;
    this.toast = toast;
    this.controller = 'pid-adrc';
    this.bw = null;        // {"pid-adrc": {roll: {wo, wc, b0}}, ladrc: {...}} from the server
    this.ranges = { ...FALLBACK };
    this.cells = new Map();  // `${axis}.${field}` -> {range, box, field, axis}
    this.pending = {};     // axis -> {field: value} not sent yet
    this.timer = null;
    this.lastSend = 0;
    this.sending = null;
    this.build();
  }

  build() {
    this.sel = el('select', { id: 'bw-controller', 'aria-label': 'Controller tuned by bandwidth' },
      ...TUNABLE.map((c) => el('option', { value: c }, LABEL[c])));
    this.sel.addEventListener('change', () => { this.controller = this.sel.value; this.userPicked = true; this.show(); });
    this.note = el('p', { class: 'hint bw-note' },
      'Each slider sets the gains of its axis in one change (Undo in the Tune tab reverts it): ' +
      'ESO β = (3ωo, 3ωo², ωo³), kp = ωc², kd = 2ωc; for ADRC the fal linear-zone equivalent. b0 stays as it is.');
    this.grid = el('div', { class: 'bw-grid', id: 'bw-grid' });
    this.root.append(el('label', { class: 'bw-ctl' }, 'Controller ', this.sel), this.note, this.grid);
    for (const [axis, title] of AXES) {
      const b0 = el('span', { class: 'bw-b0', 'data-axis': axis }, 'b0 –');
      const box = el('div', { class: 'bw-axis', 'data-axis': axis }, el('div', { class: 'bw-head' }, el('b', {}, title), b0));
      for (const [field, sym, what] of FIELDS) {
        const id = `bw-${axis}-${field}`;
        const range = el('input', { type: 'range', id, min: '0', max: String(LOG_STEPS), step: '1',
          'data-axis': axis, 'data-field': field, 'aria-label': `${title} ${what} ${sym} (rad/s)` });
        const text = el('input', { type: 'text', class: 'val', inputmode: 'decimal', autocomplete: 'off',
          'data-axis': axis, 'data-field': field, 'aria-label': `${title} ${sym} value in rad/s` });
        const cell = { range, text, field, axis, busy: false };
        this.cells.set(`${axis}.${field}`, cell);
        range.addEventListener('pointerdown', () => { cell.busy = true; });
        range.addEventListener('input', () => this.set(cell, this.fromPos(field, Number(range.value)), range));
        range.addEventListener('change', () => { cell.busy = false; this.flush(); });
        text.addEventListener('change', () => {
          const v = Number(String(text.value).trim().replace(',', '.'));
          const { min, max } = this.ranges[field];
          if (!Number.isFinite(v) || v < min || v > max) {
            this.toast(`${sym} must be a number in [${min}, ${max}] rad/s`);
            this.show();
            return;
          }
          this.set(cell, v, text);
          this.flush();
        });
        box.append(el('label', { for: id, class: 'bw-lbl' }, `${sym} `, el('span', { class: 'unit' }, 'rad/s')), range, text);
      }
      this.grid.append(box);
    }
  }

  /** The parameter table (slider travel from the ladrc.<axis>.wo / .wc rows). */
  setTable(table) {
    for (const [field] of FIELDS) {
      const row = table.find((p) => p.key === `ladrc.roll.${field}`);
      if (row && row.min > 0 && row.max > row.min) this.ranges[field] = { min: row.min, max: row.max };
    }
  }

  /** The session's controllers: pre-select the first tunable one flown. */
  setVehicles(vehicles) {
    const flown = TUNABLE.find((c) => vehicles.some((v) => v.controller === c));
    if (flown && !this.userPicked) { this.controller = flown; this.sel.value = flown; this.show(); }
  }

  fromPos(field, pos) {
    const { min, max } = this.ranges[field];
    return Number((min * (max / min) ** (Math.max(0, Math.min(LOG_STEPS, pos)) / LOG_STEPS)).toPrecision(3));
  }

  toPos(field, v) {
    const { min, max } = this.ranges[field];
    if (!(v > min)) return 0;
    return Math.min(LOG_STEPS, Math.round((Math.log(v / min) / Math.log(max / min)) * LOG_STEPS));
  }

  /** A new value from the user: shown at once, sent throttled (one request per send). */
  set(cell, v, src) {
    if (src !== cell.range) cell.range.value = String(this.toPos(cell.field, v));
    if (src !== cell.text) cell.text.value = fmt(v, 3);
    (this.pending[cell.axis] ||= {})[cell.field] = v;
    const wait = THROTTLE_MS - (performance.now() - this.lastSend);
    if (wait <= 0) this.flush();
    else if (!this.timer) this.timer = setTimeout(() => this.flush(), wait);
  }

  async flush() {
    clearTimeout(this.timer);
    this.timer = null;
    if (this.sending) { await this.sending; }  // in order: one request at a time
    const axes = this.pending;
    this.pending = {};
    if (!Object.keys(axes).length) return;
    this.lastSend = performance.now();
    const controller = this.controller;
    this.sending = (async () => {
      try {
        const r = await this.api.setBandwidths(controller, axes);
        if (r?.bandwidths) { this.bw = r.bandwidths; this.show(); }
      } catch (e) {
        const errs = e.errors?.length ? e.errors.map((x) => x.message).join('; ') : e.message;
        this.toast(`Tune by bandwidth rejected: ${errs}`);
        await this.refresh();
      } finally {
        this.sending = null;
      }
    })();
    await this.sending;
  }

  /** Re-reads the bandwidths (on connect, on a params event, when the mode is shown). */
  async refresh() {
    try {
      this.bw = (await this.api.bandwidths()).bandwidths;
      this.show();
    } catch (e) {
      if (e.status !== 404) this.toast(`Could not read the bandwidths: ${e.message}`);
    }
  }

  onParams() {
    clearTimeout(this.refreshTimer);
    this.refreshTimer = setTimeout(() => this.refresh(), 150);
  }

  /** Shows the current bandwidths (skipping a slider being dragged and values not sent). */
  show() {
    const per = this.bw?.[this.controller];
    if (!per) return;
    for (const [axis] of AXES) {
      const a = per[axis];
      if (!a) continue;
      this.root.querySelector(`.bw-b0[data-axis="${axis}"]`).textContent = `b0 ${fmt(a.b0, 3)}`;
      for (const [field] of FIELDS) {
        const cell = this.cells.get(`${axis}.${field}`);
        if (cell.busy || this.pending[axis]?.[field] !== undefined) continue;
        cell.range.value = String(this.toPos(field, a[field]));
        if (document.activeElement !== cell.text) cell.text.value = fmt(a[field], 3);
        cell.range.setAttribute('aria-valuetext', `${fmt(a[field], 3)} rad/s`);
      }
    }
  }
}

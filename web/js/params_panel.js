// Gain controls, built entirely from the server's parameter table (GET .../params): grouped
// sliders with numeric entry and units. No ranges live in this file. Changes are sent while
// the user drags, throttled; changes made elsewhere arrive through `event: params`.
import { displayUnit, roundToStep, fmt, parseNumber } from './units.js';

const THROTTLE_MS = 120;
const LOG_STEPS = 1000;  // positions of a logarithmic slider

/** Slider position of a wire value on a log slider (values below its left end sit there). */
function logPos({ lo, hi }, v) {
  if (!(v > lo)) return 0;
  return Math.min(LOG_STEPS, Math.round((Math.log(v / lo) / Math.log(hi / lo)) * LOG_STEPS));
}

export class ParamsPanel {
  /** `api`: Api; `toast(msg, kind)`: user feedback. */
  constructor(container, api, toast) {
    this.el = container;
    this.api = api;
    this.toast = toast;
    this.rows = new Map();   // key -> {info, range, number, wrap, disp}
    this.pending = {};       // key -> wire value not yet sent
    this.timer = null;
    this.lastSend = 0;
    this.table = [];
  }

  /** (Re)builds the panel from a fresh parameter table; keeps open groups and the filter. */
  load(table) {
    this.table = table;
    const open = new Set([...this.el.querySelectorAll('details[open]')].map((d) => d.dataset.group));
    const filter = this.el.querySelector('input[type="search"]')?.value || '';
    this.rows.clear();
    this.el.replaceChildren();

    const tools = document.createElement('div');
    tools.className = 'param-tools';
    const search = document.createElement('input');
    search.type = 'search';
    search.placeholder = 'filter parameters…';
    search.setAttribute('aria-label', 'Filter parameters');
    search.value = filter;
    search.addEventListener('input', () => this.applyFilter(search.value));
    // Reset all touches every parameter: it asks first (inline, so it works with the keyboard).
    const confirmBox = document.createElement('div');
    confirmBox.className = 'confirm';
    confirmBox.setAttribute('role', 'alertdialog');
    confirmBox.setAttribute('aria-label', 'Confirm reset of all parameters');
    confirmBox.hidden = true;
    const changed = () => this.table.filter((p) => { const r = this.rows.get(p.key); return r && Math.abs(r.value - p.default) > 1e-12 * Math.max(1, Math.abs(p.default)); }).length;
    const ask = document.createElement('span');
    const yes = button('Reset all', 'Yes: reset every parameter to its default', () => { confirmBox.hidden = true; this.resetKeys(table.map((p) => p.key)); });
    yes.className = 'danger';
    yes.dataset.confirm = 'yes';
    const no = button('Cancel', 'Keep the parameters as they are', () => { confirmBox.hidden = true; resetAll.focus(); });
    no.dataset.confirm = 'no';
    confirmBox.append(ask, yes, no);
    const resetAll = button('Reset all', 'Reset every parameter to its default (asks first)', () => {
      ask.textContent = `Reset all ${table.length} parameters to their defaults (${changed()} changed)?`;
      confirmBox.hidden = false;
      no.focus();
    });
    resetAll.dataset.action = 'reset-all';
    tools.append(search, resetAll);
    this.el.append(tools, confirmBox);

    const groups = new Map();
    for (const p of table) {
      const g = p.group || p.key.split('.').slice(0, -1).join('.') || 'other';
      if (!groups.has(g)) groups.set(g, []);
      groups.get(g).push(p);
    }
    // Open by default: the first ADRC group (retuning the ESO is the page's first use), else the first.
    const firstOpen = [...groups.keys()].find((g) => /^ADRC roll/i.test(g)) || [...groups.keys()].find((g) => /adrc/i.test(g)) || [...groups.keys()][0];
    for (const [g, params] of groups) {
      const det = document.createElement('details');
      det.className = 'pgroup';
      det.dataset.group = g;
      det.open = open.size ? open.has(g) : g === firstOpen;
      const sum = document.createElement('summary');
      const name = document.createElement('span');
      name.className = 'grp';
      name.textContent = g;
      const count = document.createElement('span');
      count.className = 'hint';
      count.textContent = String(params.length);
      const reset = button('reset', `Reset group ${g} to defaults`, (ev) => {
        ev.preventDefault();
        this.resetKeys(params.map((p) => p.key));
      });
      sum.append(name, count, reset);
      det.append(sum);
      for (const p of params) det.append(this.row(p));
      this.el.append(det);
    }
    this.applyFilter(filter);
  }

  row(p) {
    // The table's rad/s rows are bandwidths (ladrc.<axis>.wo, .wc): frequencies, shown in rad/s
    // as the Tune-by-bandwidth sliders show them, not converted like an angular rate to °/s.
    const disp = p.unit === 'rad/s' ? { unit: 'rad/s', scale: 1 } : displayUnit(p.unit);
    const id = `param-${p.key.replace(/[^a-zA-Z0-9_-]/g, '_')}`;
    const wrap = document.createElement('div');
    wrap.className = 'param';
    wrap.dataset.key = p.key;
    wrap.title = p.doc ? `${p.key}: ${p.doc}` : p.key;
    const label = document.createElement('label');
    label.htmlFor = id;
    const lbl = document.createElement('span');
    lbl.className = 'lbl';
    lbl.textContent = p.label || p.key;
    const unit = document.createElement('span');
    unit.className = 'unit';
    unit.textContent = disp.unit;
    label.append(lbl, unit);
    wrap.append(label);

    const kind = p.kind || 'real';
    const step = kind === 'integer' ? Math.max(1, p.step || 1) : (p.step > 0 ? p.step : (p.max - p.min) / 1000);
    const range = document.createElement('input');
    range.type = kind === 'bool' ? 'checkbox' : 'range';
    range.id = id;
    range.dataset.key = p.key;
    // A text box, not type=number: a number box never tells the page what was typed (Chromium
    // reports "" for letters and "75" for "7,5"), so letters would be read as 0.
    const number = document.createElement('input');
    number.type = 'text';
    number.className = 'val';
    number.inputMode = 'decimal';
    number.autocomplete = 'off';
    number.spellcheck = false;
    number.setAttribute('aria-label', `${p.label || p.key} value${disp.unit ? ` in ${disp.unit}` : ''}`);
    const msg = document.createElement('div');
    msg.className = 'perr';
    msg.id = `${id}-err`;
    msg.setAttribute('role', 'alert');
    msg.hidden = true;
    number.setAttribute('aria-describedby', msg.id);
    if (kind === 'bool') {
      number.hidden = true;
    } else {
      if (p.slider === 'log' && p.slider_min > 0 && p.max > p.slider_min) {
        // The table's slider column: log travel from slider_min to max (positions 0..LOG_STEPS).
        range.min = '0';
        range.max = String(LOG_STEPS);
        range.step = '1';
      } else {
        range.min = String(roundToStep(p.min * disp.scale, step * disp.scale / 100));
        range.max = String(roundToStep(p.max * disp.scale, step * disp.scale / 100));
        range.step = String(step * disp.scale);
      }
      range.setAttribute('aria-valuetext', '');
    }
    const log = p.slider === 'log' && p.slider_min > 0 && p.max > p.slider_min ? { lo: p.slider_min, hi: p.max } : null;
    const r = { info: p, range, number, wrap, disp, step, kind, msg, log };
    this.rows.set(p.key, r);
    r.server = p.value ?? p.default;  // the value last confirmed by the server
    this.show(r, r.server);

    const onInput = (src) => {
      const wire = this.toWire(r, src);
      if (wire === null) return;
      this.setError(r, '');
      this.show(r, wire, src);
      this.queue(p.key, wire);
    };
    // While the user drags a slider or types in a box, updates from the server skip that element.
    range.addEventListener('pointerdown', () => { r.busy = range; });
    range.addEventListener('input', () => onInput(range));
    range.addEventListener('change', () => { r.busy = null; onInput(range); this.flush(); });
    number.addEventListener('input', () => { r.busy = number; });
    number.addEventListener('change', () => {
      r.busy = null;
      onInput(number);
      this.show(r, r.value);  // "7,5" reads back as 7.5
      this.flush();
    });
    number.addEventListener('keydown', (ev) => {
      if (ev.key === 'Escape') { r.busy = null; this.show(r, r.value); this.setError(r, ''); }
    });
    number.addEventListener('blur', () => { r.busy = null; });
    wrap.append(range, number, msg);
    return wrap;
  }

  /**
   * The wire value of what a slider or box holds, or null (with the row's message set and the
   * old value shown again) when it is not a number or is out of the table's range.
   */
  toWire(r, src) {
    if (r.kind === 'bool') return src.checked ? 1 : 0;
    let v;
    if (src === r.number) {
      const got = parseNumber(src.value);
      if (got.error) return this.reject(r, `${src.value.trim() ? `“${src.value.trim().slice(0, 24)}” is` : 'an empty box is'} ${got.error}`);
      v = got.value;
    } else if (r.log) {
      const pos = Number(src.value);
      if (pos <= 0) return r.log.lo;
      const w = r.log.lo * (r.log.hi / r.log.lo) ** (pos / LOG_STEPS);
      return roundToStep(Number(w.toPrecision(3)), r.step);  // 3 significant digits on the grid
    } else {
      v = Number(src.value);
    }
    if (!Number.isFinite(v)) return null;
    let w = v / r.disp.scale;
    if (r.kind === 'integer') {
      if (Math.abs(w - Math.round(w)) > 1e-9) return this.reject(r, `${labelOf(r)} must be a whole number`);
      w = Math.round(w);
    }
    const { min, max } = r.info;
    const tol = 1e-9 * Math.max(1, Math.abs(max - min));
    if (w < min - tol || w > max + tol) {
      const d = (x) => fmt(roundToStep(x * r.disp.scale, (r.step * r.disp.scale) / 1000), 6);
      return this.reject(r, `${labelOf(r)} must be in [${d(min)}, ${d(max)}]${r.disp.unit ? ` ${r.disp.unit}` : ''}`);
    }
    return roundToStep(Math.min(max, Math.max(min, w)), r.step / 1000);
  }

  /** Bad input: say why in the row, show the value in force again, send nothing. */
  reject(r, why) {
    this.setError(r, `${why}; kept ${fmt(roundToStep(r.value * r.disp.scale, (r.step * r.disp.scale) / 1000), 6)}`);
    this.show(r, r.value);
    return null;
  }

  setError(r, text) {
    r.msg.textContent = text;
    r.msg.hidden = !text;
    r.wrap.classList.toggle('err', !!text);
    clearTimeout(r.msgTimer);
    if (text) r.msgTimer = setTimeout(() => this.setError(r, ''), 8000);
  }

  /** Shows a wire value in a row (skipping the element the user is editing). */
  show(r, wire, except) {
    r.value = wire;
    if (r.kind === 'bool') {
      if (except !== r.range) r.range.checked = wire !== 0;
    } else {
      const d = roundToStep(wire * r.disp.scale, (r.step * r.disp.scale) / 1000);
      if (except !== r.range && r.busy !== r.range) r.range.value = String(r.log ? logPos(r.log, wire) : d);
      if (except !== r.number && r.busy !== r.number) r.number.value = String(d);
      r.range.setAttribute('aria-valuetext', `${fmt(d, 4)} ${r.disp.unit}`.trim());
    }
    const def = r.info.default;
    r.wrap.classList.toggle('changed', def !== undefined && Math.abs(wire - def) > 1e-12 * Math.max(1, Math.abs(def)));
  }

  queue(key, wire) {
    this.pending[key] = wire;
    const wait = THROTTLE_MS - (performance.now() - this.lastSend);
    if (wait <= 0) this.flush();
    else if (!this.timer) this.timer = setTimeout(() => this.flush(), wait);
  }

  async flush() {
    clearTimeout(this.timer);
    this.timer = null;
    const patch = this.pending;
    this.pending = {};
    if (!Object.keys(patch).length) return;
    this.lastSend = performance.now();
    try {
      await this.api.patchParams(patch);
      for (const [k, v] of Object.entries(patch)) {
        const r = this.rows.get(k);
        if (r) { r.server = v; r.wrap.classList.remove('err'); }
      }
    } catch (e) {
      if (!e.status) {  // no answer at all: the server is unreachable, the change was not made
        this.toast(`Could not change ${Object.keys(patch).map((k) => labelOf(this.rows.get(k)) || k).join(', ')}: the server is unreachable (${e.message})`);
        for (const k of Object.keys(patch)) { const r = this.rows.get(k); if (r) this.show(r, r.server); }
        return;
      }
      const errs = e.errors?.length ? e.errors : [{ field: e.field, message: e.message }];
      const words = errs.map((x) => {
        const r = this.rows.get(x.field);
        const m = r && x.field ? String(x.message).split(x.field).join(labelOf(r)) : x.message;
        if (r) this.setError(r, m);
        return m;
      });
      this.toast(`Parameter rejected: ${words.join('; ')}`);
      this.refresh();
    }
  }

  async resetKeys(keys) {
    const patch = {};
    for (const k of keys) {
      const r = this.rows.get(k);
      if (r && r.info.default !== undefined) patch[k] = r.info.default;
    }
    try {
      await this.api.patchParams(patch);
      for (const [k, v] of Object.entries(patch)) { const r = this.rows.get(k); r.server = v; this.show(r, v); }
    } catch (e) {
      this.toast(`Reset failed: ${e.message}`);
    }
  }

  /** Re-reads the table from the server (on connect and after an error). */
  async refresh() {
    try {
      const table = await this.api.params();
      if (!table.length) return;
      const sameKeys = table.length === this.rows.size && table.every((p) => this.rows.has(p.key));
      if (sameKeys) {
        for (const p of table) {
          const r = this.rows.get(p.key);
          r.server = p.value ?? p.default;
          this.show(r, r.server);
        }
      }
      else this.load(table);
    } catch (e) {
      this.toast(`Could not read parameters: ${e.message}`);
    }
  }

  /**
   * `event: params` from the server. Accepts a full table (array of rows or {params: [...]}),
   * a {key: value} map, or {changed: {...}} / {values: {...}}.
   */
  onEvent(data) {
    let entries = [];
    if (Array.isArray(data)) entries = data.map((p) => [p.key, p.value]);
    else if (data && Array.isArray(data.params)) entries = data.params.map((p) => [p.key, p.value]);
    else if (data && typeof data === 'object') {
      const map = data.changed || data.values || data.params || data;
      entries = Object.entries(map).filter(([, v]) => typeof v === 'number' || typeof v === 'boolean');
    }
    for (const [k, v] of entries) {
      const r = this.rows.get(k);
      if (r) r.server = Number(v);
      if (r && !(k in this.pending)) this.show(r, Number(v));
    }
  }

  applyFilter(text) {
    const q = text.trim().toLowerCase();
    for (const det of this.el.querySelectorAll('details.pgroup')) {
      let any = false;
      for (const row of det.querySelectorAll('.param')) {
        const r = this.rows.get(row.dataset.key);
        const hay = `${r.info.key} ${r.info.label} ${r.info.group} ${r.info.doc || ''}`.toLowerCase();
        const hit = !q || hay.includes(q);
        row.hidden = !hit;
        any ||= hit;
      }
      det.hidden = !any;
      if (q && any) det.open = true;
    }
  }
}

function labelOf(r) {
  return r ? r.info.label || r.info.key : '';
}

function button(text, title, onClick) {
  const b = document.createElement('button');
  b.type = 'button';
  b.textContent = text;
  b.title = title;
  b.setAttribute('aria-label', title);
  b.addEventListener('click', onClick);
  return b;
}
export { button };

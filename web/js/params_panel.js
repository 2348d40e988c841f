// Gain controls, built entirely from the server's parameter table (GET .../params): grouped
// sliders with numeric entry and units. No ranges live in this file. Changes are sent while
// the user drags, throttled; changes made elsewhere arrive through `event: params`.
import { displayUnit, roundToStep, fmt } from './units.js';

const THROTTLE_MS = 120;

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
    const resetAll = button('Reset all', 'Reset every parameter to its default', () => this.resetKeys(table.map((p) => p.key)));
    tools.append(search, resetAll);
    this.el.append(tools);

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
    const disp = displayUnit(p.unit);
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
    const number = document.createElement('input');
    number.type = 'number';
    number.setAttribute('aria-label', `${p.label || p.key} value${disp.unit ? ` in ${disp.unit}` : ''}`);
    if (kind === 'bool') {
      number.hidden = true;
    } else {
      for (const el of [range, number]) {
        el.min = String(roundToStep(p.min * disp.scale, step * disp.scale / 100));
        el.max = String(roundToStep(p.max * disp.scale, step * disp.scale / 100));
        el.step = String(step * disp.scale);
      }
      range.setAttribute('aria-valuetext', '');
    }
    const r = { info: p, range, number, wrap, disp, step, kind };
    this.rows.set(p.key, r);
    this.show(r, p.value ?? p.default);

    const onInput = (src) => {
      const wire = this.toWire(r, src);
      if (wire === null) return;
      this.show(r, wire, src);
      this.queue(p.key, wire);
    };
    // While the user drags a slider or types in a box, updates from the server skip that element.
    range.addEventListener('pointerdown', () => { r.busy = range; });
    range.addEventListener('input', () => onInput(range));
    range.addEventListener('change', () => { r.busy = null; onInput(range); this.flush(); });
    number.addEventListener('input', () => { r.busy = number; });
    number.addEventListener('change', () => { r.busy = null; onInput(number); this.flush(); });
    number.addEventListener('blur', () => { r.busy = null; });
    wrap.append(range, number);
    return wrap;
  }

  toWire(r, src) {
    if (r.kind === 'bool') return src.checked ? 1 : 0;
    const v = Number(src.value);
    if (!Number.isFinite(v)) return null;
    let w = v / r.disp.scale;
    if (r.kind === 'integer') w = Math.round(w);
    return roundToStep(w, r.step / 1000);
  }

  /** Shows a wire value in a row (skipping the element the user is editing). */
  show(r, wire, except) {
    r.value = wire;
    if (r.kind === 'bool') {
      if (except !== r.range) r.range.checked = wire !== 0;
    } else {
      const d = roundToStep(wire * r.disp.scale, (r.step * r.disp.scale) / 1000);
      if (except !== r.range && r.busy !== r.range) r.range.value = String(d);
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
      for (const k of Object.keys(patch)) this.rows.get(k)?.wrap.classList.remove('err');
    } catch (e) {
      const errs = e.errors?.length ? e.errors : [{ field: e.field, message: e.message }];
      for (const er of errs) this.rows.get(er.field)?.wrap.classList.add('err');
      this.toast(`Parameter rejected: ${errs.map((x) => x.message).join('; ')}`);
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
      for (const [k, v] of Object.entries(patch)) this.show(this.rows.get(k), v);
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
      if (sameKeys) for (const p of table) this.show(this.rows.get(p.key), p.value ?? p.default);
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

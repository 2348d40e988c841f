// Tuning workbench (issue 15): Undo / Redo (Ctrl+Z, Ctrl+Shift+Z) over the server's change
// history, the change log (a click returns the gains to that point, itself one change), saved
// gain sets (save, apply, delete), "Restore the gains from before the restart", and the A/B
// Compare panel (POST /api/compare: A dashed, B solid; a delta table coloured better/worse).
// Everything goes through the REST API (docs/api.md); other pages see each change through the
// `params` event, as with any change.
import uPlot from 'uplot';
import { el } from './dom.js';
import { fmt } from './units.js';


const num = (v) => fmt(v, 4, { exponent: false });
const NAME_RE = /^[A-Za-z0-9 _.-]{1,64}$/;
// Lower is better for every metric the server reports (errors, times, overshoot, effort).
const COMPARE_METRICS = ['rise_time', 'settling_time', 'overshoot', 'steady_state_error', 'iae', 'tv', 'effort',
  'peak_deviation', 'recovery_time'];
const COMPARE_PLOTS = [
  { title: 'Position (m)', cols: ['x', 'y', 'z'] },
  { title: 'Attitude (rad)', cols: ['roll', 'pitch', 'yaw'] },
  { title: 'Inputs', cols: ['u1', 'u2', 'u3', 'u4'] },
];
const LINE_COLORS = ['#e6194b', '#3cb44b', '#4363d8', '#f58231'];

export class Workbench {
  constructor(root, api, toast) {
    this.root = root;
    this.api = api;
    this.toast = toast;
    this.history = null;
    this.sets = [];
    this.current = {};  // key -> value of the session now
    this.plots = [];
    this.build();
    document.addEventListener('keydown', (ev) => {
      if (!(ev.ctrlKey || ev.metaKey) || ev.key.toLowerCase() !== 'z') return;
      const t = ev.target;
      if (t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.isContentEditable)) return;  // their own undo
      ev.preventDefault();
      if (ev.shiftKey) this.redo(); else this.undo();
    });
  }

  build() {
    const r = this.root;
    r.classList.add('workbench');
    this.restoreBar = el('div', { class: 'wb-restore', id: 'wb-restore', hidden: '' });
    this.undoBtn = el('button', { type: 'button', id: 'wb-undo', title: 'Undo (Ctrl+Z)', onclick: () => this.undo() }, 'Undo');
    this.redoBtn = el('button', { type: 'button', id: 'wb-redo', title: 'Redo (Ctrl+Shift+Z)', onclick: () => this.redo() }, 'Redo');
    this.log = el('ol', { class: 'wb-log', id: 'wb-log', 'aria-label': 'Change log' });
    this.nameIn = el('input', { id: 'wb-name', type: 'text', maxlength: '64', placeholder: 'name', 'aria-label': 'Set name' });
    this.noteIn = el('input', { id: 'wb-note', type: 'text', maxlength: '200', placeholder: 'note', 'aria-label': 'Note' });
    this.setList = el('ul', { class: 'wb-sets', id: 'wb-sets', 'aria-label': 'Saved gain sets' });
    this.aSel = el('select', { id: 'wb-a', 'aria-label': 'A' });
    this.durIn = el('input', { id: 'wb-duration', type: 'number', min: '1', max: '120', step: '1', value: '15', 'aria-label': 'Duration (s)' });
    this.runBtn = el('button', { type: 'button', id: 'wb-run', onclick: () => this.compare() }, 'Run');
    this.keepBtn = el('button', { type: 'button', id: 'wb-keep', disabled: '', onclick: () => this.keepB() }, 'Keep B');
    this.revertBtn = el('button', { type: 'button', id: 'wb-revert-a', disabled: '', onclick: () => this.revertA() }, 'Revert to A');
    this.delta = el('table', { class: 'wb-delta', id: 'wb-delta' });
    this.plotBox = el('div', { class: 'wb-plots', id: 'wb-plots' });
    r.append(
      this.restoreBar,
      el('h3', {}, 'History'),
      el('div', { class: 'wb-row' }, this.undoBtn, this.redoBtn),
      this.log,
      el('h3', {}, 'Saved gain sets'),
      el('div', { class: 'wb-row' }, this.nameIn, this.noteIn,
        el('button', { type: 'button', id: 'wb-save', onclick: () => this.save() }, 'Save current')),
      this.setList,
      el('h3', {}, 'Compare'),
      el('div', { class: 'wb-row' }, el('label', {}, 'A ', this.aSel), el('span', {}, 'B = current values')),
      el('div', { class: 'wb-row' }, el('label', {}, 'Duration ', this.durIn), this.runBtn, this.keepBtn, this.revertBtn),
      this.delta, this.plotBox);
  }

  /** On connect and after every params event (debounced): history, sets, restore offer. */
  async refresh() {
    try {
      const [h, sets, params] = await Promise.all([this.api.paramHistory(), this.api.gainsets(), this.api.params()]);
      this.history = h;
      this.sets = sets;
      this.current = Object.fromEntries(params.map((p) => [p.key, p.value]));
      this.renderHistory();
      this.renderSets();
      await this.renderRestore();
    } catch (e) {
      this.toast(`Could not read the tuning history: ${e.message}`);
    }
  }

  onParams() {
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.refresh(), 150);
  }

  renderHistory() {
    const h = this.history;
    this.undoBtn.disabled = !h.can_undo;
    this.redoBtn.disabled = !h.can_redo;
    this.log.replaceChildren();
    const items = [...h.changes].reverse().slice(0, 200);  // newest first
    for (const c of items) {
      const keys = Object.entries(c.changes);
      const what = keys.slice(0, 3).map(([k, v]) => `${k} ${num(v.old)}→${num(v.new)}`).join(', ') +
        (keys.length > 3 ? ` +${keys.length - 3}` : '');
      const li = el('li', { class: c.undone ? 'undone' : '', 'data-id': String(c.id) },
        el('button', {
          type: 'button', title: c.undone ? 'undone (Redo re-applies it)' : 'Return the gains to right after this change',
          onclick: () => { if (!c.undone) this.revertTo(c.id); },
        }, `#${c.id} t=${num(c.t)} s ${c.source}${c.note ? ` (${c.note})` : ''}: ${what}`));
      this.log.append(li);
    }
    if (!items.length) this.log.append(el('li', { class: 'empty' }, 'No changes yet'));
  }

  renderSets() {
    this.setList.replaceChildren();
    const user = this.sets.filter((s) => !s.reserved);
    for (const s of user) {
      this.setList.append(el('li', { 'data-name': s.name },
        el('span', { class: 'wb-set-name' }, s.name),
        el('span', { class: 'wb-set-meta' }, ` ${s.non_default} changed · ${s.updated.slice(0, 16).replace('T', ' ')}${s.note ? ` · ${s.note}` : ''} `),
        el('button', { type: 'button', class: 'wb-apply', onclick: () => this.apply(s.name) }, 'Apply'),
        el('button', { type: 'button', class: 'wb-delete', onclick: () => this.remove(s.name) }, 'Delete')));
    }
    if (!user.length) this.setList.append(el('li', { class: 'empty' }, 'No saved sets'));
    // A: the values before the last edits (from the history), or any saved set.
    const keep = this.aSel.value;
    this.aSel.replaceChildren(el('option', { value: '' }, 'before my last edits'),
      ...user.map((s) => el('option', { value: s.name }, s.name)));
    if ([...this.aSel.options].some((o) => o.value === keep)) this.aSel.value = keep;
  }

  async renderRestore() {
    const name = `restart:${this.api.session}`;
    const point = this.sets.find((s) => s.name === name);
    this.restoreBar.hidden = true;
    if (!point) return;
    const full = await this.api.gainset(name);
    const differs = Object.entries(full.params).some(([k, v]) => this.current[k] !== undefined && this.current[k] !== v);
    if (!differs) return;
    this.restoreBar.replaceChildren(
      el('button', { type: 'button', id: 'wb-restore-btn', onclick: () => this.apply(name, 'Restored the gains from before the restart') },
        'Restore the gains from before the restart'),
      el('button', { type: 'button', class: 'wb-dismiss', title: 'Forget them', onclick: async () => {
        try { await this.api.deleteGainSet(name); } catch { /* gone */ }
        this.restoreBar.hidden = true;
      } }, '×'));
    this.restoreBar.hidden = false;
  }

  async undo() { await this.act({ action: 'undo' }, 'Undo'); }
  async redo() { await this.act({ action: 'redo' }, 'Redo'); }
  async revertTo(id) { await this.act({ action: 'revert', to: id }, 'Revert'); }
  async act(body, what) {
    try { await this.api.control(body); } catch (e) { if (e.status !== 409) this.toast(`${what} failed: ${e.message}`); }
    this.onParams();
  }

  async save(name = this.nameIn.value.trim(), note = this.noteIn.value) {
    if (!NAME_RE.test(name)) { this.toast('A set name has 1-64 letters, digits, spaces, _ . -'); return false; }
    try {
      await this.api.putGainSet(name, { note, from_session: this.api.session });
      this.toast(`Saved '${name}'`, 'info');
      this.nameIn.value = '';
      await this.refresh();
      return true;
    } catch (e) { this.toast(`Save failed: ${e.message}`); return false; }
  }

  async apply(name, done = `Applied '${name}'`) {
    try {
      const r = await this.api.applyGainSet(name);
      this.toast(r.warnings && r.warnings.length ? `${done}; ${r.warnings.join('; ')}` : done, 'info');
    } catch (e) { this.toast(`Apply failed: ${e.message}`); }
    this.onParams();
  }

  async remove(name) {
    try { await this.api.deleteGainSet(name); } catch (e) { this.toast(`Delete failed: ${e.message}`); }
    await this.refresh();
  }

  /** A's values: a saved set, or the current values with the newest applied change undone. */
  sideA() {
    if (this.aSel.value) return { gainset: this.aSel.value };
    const vals = { ...this.current };
    const last = this.history && [...this.history.changes].reverse().find((c) => !c.undone);
    if (last) for (const [k, v] of Object.entries(last.changes)) vals[k] = v.old;
    const gains = Object.fromEntries(Object.entries(vals).filter(([k]) => /^(pid|adrc|smc|ladrc|att_pid)\./.test(k)));
    return { params: gains };
  }

  async compare() {
    this.runBtn.disabled = true;
    try {
      const snap = await this.api.snapshot();
      const ctl = snap.vehicles && snap.vehicles[0] ? snap.vehicles[0].controller : 'pid-adrc';
      await this.refresh();
      this.lastA = this.sideA();
      const spec = { scenario: snap.scenario, controller: ctl, seed: 1, duration: Number(this.durIn.value) || 15,
        a: this.lastA, b: { session: this.api.session } };
      this.result = await this.api.compare(spec);
      this.renderDelta(this.result.delta);
      this.renderPlots(this.result);
      this.keepBtn.disabled = false;
      this.revertBtn.disabled = false;
    } catch (e) {
      this.toast(`Compare failed: ${e.message}`);
    } finally {
      this.runBtn.disabled = false;
    }
  }

  renderDelta(delta) {
    const head = el('tr', {}, el('th', {}, 'axis'), el('th', {}, 'metric'), el('th', {}, 'A'), el('th', {}, 'B'), el('th', {}, 'B−A'), el('th', {}, '%'));
    const rows = [head];
    for (const [axis, metrics] of Object.entries(delta)) {
      for (const m of COMPARE_METRICS) {
        const c = metrics[m];
        if (!c || (c.a === null && c.b === null)) continue;
        const cls = c.diff === null || c.diff === 0 ? 'same' : (c.diff < 0 ? 'better' : 'worse');
        rows.push(el('tr', { class: cls, 'data-axis': axis, 'data-metric': m },
          el('td', {}, axis), el('td', {}, m), el('td', {}, num(c.a)), el('td', {}, num(c.b)),
          el('td', {}, num(c.diff)), el('td', {}, c.percent === null ? '–' : `${num(c.percent)}`)));
      }
    }
    this.delta.replaceChildren(...rows);
  }

  renderPlots(res) {
    for (const p of this.plots) p.destroy();
    this.plots = [];
    this.plotBox.replaceChildren();
    const width = Math.max(260, this.plotBox.clientWidth || this.root.clientWidth || 320);
    for (const def of COMPARE_PLOTS) {
      const sa = res.a.series, sb = res.b.series;
      const cols = def.cols.filter((c) => sa[c] && sb[c]);
      const series = [{}];
      const data = [sa.t];
      cols.forEach((c, i) => {
        series.push({ label: `${c} A`, stroke: LINE_COLORS[i], dash: [6, 4], width: 1.2 });
        data.push(sa[c]);
        series.push({ label: `${c} B`, stroke: LINE_COLORS[i], width: 1.5 });
        data.push(sb[c].length === sa.t.length ? sb[c] : sb[c].slice(0, sa.t.length));
      });
      const holder = el('div', { class: 'wb-plot' });
      this.plotBox.append(holder);
      this.plots.push(new uPlot({ title: def.title, width, height: 160, series, scales: { x: { time: false } },
        legend: { show: true } }, data, holder));
    }
  }

  async keepB() {
    const name = (window.prompt('Save B (the current values) as', '') || '').trim();
    if (name) await this.save(name, 'kept from Compare');
  }

  async revertA() {
    const a = this.lastA;
    if (!a) return;
    try {
      if (a.gainset) await this.api.applyGainSet(a.gainset);
      else await this.api.patchParams(a.params);
      this.toast('Reverted to A', 'info');
    } catch (e) { this.toast(`Revert failed: ${e.message}`); }
    this.onParams();
  }
}

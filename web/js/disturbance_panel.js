// Disturbance palette: steps, gusts, impulses, white noise and Dryden turbulence, sent as
// disturbance specs (docs/api.md) to POST .../disturbances; the active list comes from frames.
import { fmt } from './units.js';

const SYM = { x: 'x', y: 'y', z: 'z', roll: 'φ', pitch: 'θ', yaw: 'ψ' };
const UNIT = { x: 'm/s²', y: 'm/s²', z: 'm/s²', roll: 'rad/s²', pitch: 'rad/s²', yaw: 'rad/s²' };
const ATT = ['roll', 'pitch', 'yaw'];
const POS = ['x', 'y', 'z'];

function el(tag, props = {}, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k in e) e[k] = v;
    else e.setAttribute(k, v);
  }
  e.append(...kids);
  return e;
}
function num(id, label, value, step, unit, extra = {}) {
  const input = el('input', { type: 'number', id, value: String(value), step: String(step), ...extra });
  return { input, label: el('label', { htmlFor: id }, `${label}`, unit ? el('span', { className: 'hint' }, ` ${unit}`) : '') };
}
function readNum(input, fallback = null) {
  if (input.value.trim() === '') return fallback;
  const v = Number(input.value);
  return Number.isFinite(v) ? v : fallback;
}

export class DisturbancePanel {
  constructor(container, api, toast) {
    this.el = container;
    this.api = api;
    this.toast = toast;
    this.list = [];
    this.build();
  }

  build() {
    // Step on an attitude channel (the paper's 4.2 is a unit step on all three at t = 10 s).
    const stepMag = num('dist-step-mag', 'magnitude', 1, 0.1, 'rad/s²');
    const stepDur = num('dist-step-dur', 'duration', '', 0.5, 's', { placeholder: 'hold', min: '0' });
    const stepBtns = ATT.map((c) => el('button', {
      type: 'button', textContent: `Step ${SYM[c]}`, dataset: { dist: `step-${c}` },
      title: `Step disturbance on ${c}`, onclick: () => this.add({
        kind: 'step', channel: c, magnitude: readNum(stepMag.input, 1), duration: readNum(stepDur.input) }),
    }));
    const stepAll = el('button', { type: 'button', textContent: 'Step φθψ', dataset: { dist: 'step-att' },
      title: 'Step on roll, pitch and yaw at once (paper 4.2)',
      onclick: () => this.addMany(ATT.map((c) => ({ kind: 'step', channel: c, magnitude: readNum(stepMag.input, 1), duration: readNum(stepDur.input) }))) });

    const gustMag = num('dist-gust-mag', 'peak', 2, 0.5, 'm/s²');
    const gustDur = num('dist-gust-dur', 'length', 2, 0.5, 's', { min: '0.05' });
    const gustBtns = POS.map((c) => el('button', {
      type: 'button', textContent: `Gust ${c}`, dataset: { dist: `gust-${c}` }, title: `1 − cos wind gust on ${c}`,
      onclick: () => this.add({ kind: 'gust', channel: c, magnitude: readNum(gustMag.input, 2), duration: readNum(gustDur.input, 2) }),
    }));

    const impCh = el('select', { id: 'dist-imp-ch' }, ...[...ATT, ...POS].map((c) => el('option', { value: c, textContent: `${SYM[c]} (${c})` })));
    const impMag = num('dist-imp-mag', 'Δv', 0.5, 0.1, 'm/s | rad/s');
    const impBtn = el('button', { type: 'button', textContent: 'Kick', dataset: { dist: 'impulse' }, title: 'Impulse: a velocity change in one step',
      onclick: () => this.add({ kind: 'impulse', channel: impCh.value, magnitude: readNum(impMag.input, 0.5) }) });

    const noiseMag = num('dist-noise-mag', 'σ', 0.2, 0.05, 'rad/s²', { min: '0' });
    this.noiseBtn = el('button', { type: 'button', textContent: 'White noise', dataset: { dist: 'noise' },
      title: 'White Gaussian noise on roll, pitch and yaw', 'aria-pressed': 'false',
      onclick: () => this.toggle('noise', ATT, () => ({ magnitude: readNum(noiseMag.input, 0.2), sample_time: 0.01 })) });

    const drMag = num('dist-dryden-mag', 'rms', 0.5, 0.1, 'm/s²', { min: '0' });
    const drTau = num('dist-dryden-tau', 'τ', 1, 0.1, 's', { min: '0.01' });
    this.drydenBtn = el('button', { type: 'button', textContent: 'Dryden turbulence', dataset: { dist: 'dryden' },
      title: 'Dryden turbulence on x, y and z', 'aria-pressed': 'false',
      onclick: () => this.toggle('dryden', POS, () => ({ magnitude: readNum(drMag.input, 0.5), tau: readNum(drTau.input, 1) })) });

    const clear = el('button', { type: 'button', className: 'danger', textContent: 'Clear all', dataset: { dist: 'clear' },
      title: 'Remove every disturbance', onclick: () => this.clearAll() });

    this.listEl = el('ul', { className: 'dist-list', 'aria-label': 'Active disturbances' });
    this.el.append(
      el('fieldset', {}, el('legend', { textContent: 'Step on attitude' }),
        el('div', { className: 'row' }, stepMag.label, stepMag.input, stepDur.label, stepDur.input),
        el('div', { className: 'row' }, ...stepBtns, stepAll)),
      el('fieldset', {}, el('legend', { textContent: 'Wind gust (1 − cos)' }),
        el('div', { className: 'row' }, gustMag.label, gustMag.input, gustDur.label, gustDur.input),
        el('div', { className: 'row' }, ...gustBtns)),
      el('fieldset', {}, el('legend', { textContent: 'Impulse' }),
        el('div', { className: 'row' }, el('label', { htmlFor: 'dist-imp-ch', textContent: 'channel' }), impCh, impMag.label, impMag.input, impBtn)),
      el('fieldset', {}, el('legend', { textContent: 'Random' }),
        el('div', { className: 'row' }, noiseMag.label, noiseMag.input, this.noiseBtn),
        el('div', { className: 'row' }, drMag.label, drMag.input, drTau.label, drTau.input),
        el('div', { className: 'row' }, this.drydenBtn)),
      el('div', { className: 'row' }, el('h3', { textContent: 'Active', style: 'margin-right:auto' }), clear),
      this.listEl,
    );
    this.render();
  }

  async add(spec) {
    const body = Object.fromEntries(Object.entries(spec).filter(([, v]) => v !== undefined));
    try {
      return await this.api.addDisturbance(body);
    } catch (e) {
      this.toast(`Disturbance rejected: ${e.message}`);
      return null;
    }
  }

  async addMany(specs) {
    for (const s of specs) await this.add(s);
  }

  /** On/off for random disturbances: on adds one per channel, off removes every one of `kind`. */
  async toggle(kind, channels, extra) {
    const active = this.list.filter((d) => d.kind === kind);
    if (active.length) {
      for (const d of active) {
        try { await this.api.removeDisturbance(d.id); } catch (e) { this.toast(`Could not remove: ${e.message}`); }
      }
      this.list = this.list.filter((d) => d.kind !== kind);
    } else {
      for (const c of channels) {
        const r = await this.add({ kind, channel: c, ...extra() });
        if (r) this.list.push({ id: r.id, kind, channel: c, active: true, ...extra() });
      }
    }
    this.render();
  }

  async clearAll() {
    try {
      await this.api.clearDisturbances();
      this.list = [];
      this.render();
    } catch (e) {
      this.toast(`Clear failed: ${e.message}`);
    }
  }

  /** Active disturbances from a frame (or GET .../disturbances). */
  update(list) {
    const next = Array.isArray(list) ? list : [];
    const key = (l) => l.map((d) => `${d.id}:${d.active}:${d.remaining === null || d.remaining === undefined ? '' : d.remaining.toFixed(1)}`).join('|');
    if (key(next) === key(this.list) && this.listEl.childElementCount) return;
    this.list = next;
    this.render();
  }

  render() {
    this.noiseBtn.setAttribute('aria-pressed', String(this.list.some((d) => d.kind === 'noise')));
    this.drydenBtn.setAttribute('aria-pressed', String(this.list.some((d) => d.kind === 'dryden')));
    if (!this.list.length) {
      this.listEl.replaceChildren(el('li', { className: 'empty', textContent: 'none' }));
      return;
    }
    this.listEl.replaceChildren(...this.list.map((d) => {
      const when = d.active === false && d.start !== undefined ? `from ${fmt(d.start)} s`
        : d.remaining === null || d.remaining === undefined ? 'until cleared' : `${d.remaining.toFixed(1)} s left`;
      const text = `#${d.id} ${d.kind} ${SYM[d.channel] || d.channel} ${fmt(d.magnitude)} ${UNIT[d.channel] || ''} · ${when}`;
      const rm = el('button', { type: 'button', textContent: '×', title: `Remove disturbance ${d.id}`, 'aria-label': `Remove disturbance ${d.id}`,
        onclick: async () => {
          try { await this.api.removeDisturbance(d.id); } catch (e) { this.toast(`Could not remove: ${e.message}`); }
        } });
      return el('li', { className: d.active === false ? 'inactive' : '' }, el('span', { textContent: text }), rm);
    }));
  }
}

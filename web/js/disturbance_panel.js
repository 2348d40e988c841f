// Disturbance palette: steps, gusts, impulses, white noise and Dryden turbulence, sent as
// disturbance specs (docs/api.md) to POST .../disturbances; the active list comes from frames.
import { fmt, parseNumber } from './units.js';
import { elProps as el } from './dom.js';
import { SYM } from './labels.js';

const UNIT = { x: 'm/s²', y: 'm/s²', z: 'm/s²', roll: 'rad/s²', pitch: 'rad/s²', yaw: 'rad/s²' };
// An impulse is a velocity change, not an acceleration.
const DV_UNIT = { x: 'm/s', y: 'm/s', z: 'm/s', roll: 'rad/s', pitch: 'rad/s', yaw: 'rad/s' };
const PAST_MAX = 5;
const ATT = ['roll', 'pitch', 'yaw'];
const POS = ['x', 'y', 'z'];

function num(id, label, value, step, unit, extra = {}) {
  const input = el('input', { type: 'text', id, value: String(value), inputMode: 'decimal', autocomplete: 'off', className: 'num', ...extra });
  input.dataset.label = label;
  return { input, label: el('label', { htmlFor: id }, `${label}`, unit ? el('span', { className: 'hint' }, ` ${unit}`) : '') };
}
/** A typed value of a field: blank gives `fallback`; anything that is not a number throws. */
class BadInput extends Error {}
function readNum(input, fallback = null) {
  if (input.value.trim() === '') return fallback;
  const got = parseNumber(input.value);
  input.classList.toggle('bad', !!got.error);
  if (got.error) throw new BadInput(`${input.dataset.label}: “${input.value.trim().slice(0, 24)}” is ${got.error}`);
  return got.value;
}

/**
 * A server error in the page's words: the wire field name becomes the field's label ("length",
 * not "duration"), and an open upper bound ("[0, 1e+09]") reads as "≥ 0".
 */
function inPageWords(e, names) {
  const errs = e.errors?.length ? e.errors : [{ field: e.field, message: e.message }];
  return errs.map(({ field, message }) => {
    let m = String(message || e.message);
    const f = String(field || '').split('.').pop();
    if (f && names[f]) m = m.replace(new RegExp(`(^|[^\\w.])(?:[\\w\\[\\]]+\\.)*${f}\\b`, 'g'), `$1${names[f]}`);
    m = m.replace(/ \(or null for until cleared\)/, '');
    m = m.replace(/must be in \[([^,\]]+), 1e\+?(9|10|12|30|300)\]/g, 'must be ≥ $1').replace(/must be in \[-1e\+?\d+, ([^\]]+)\]/g, 'must be ≤ $1');
    return m;
  }).join('; ');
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
    // Each button reads its fields when pressed; a field that is not a number stops it with a
    // message (nothing is sent), and the server's errors are reported with these field names.
    const STEP = { magnitude: 'magnitude', duration: 'duration' };
    const stepSpec = (c) => ({ kind: 'step', channel: c, magnitude: readNum(stepMag.input, 1), duration: readNum(stepDur.input) });
    const stepBtns = ATT.map((c) => el('button', {
      type: 'button', textContent: `Step ${SYM[c]}`, dataset: { dist: `step-${c}` },
      title: `Step disturbance on ${c}`, onclick: this.safe(() => this.add(stepSpec(c), STEP)),
    }));
    const stepAll = el('button', { type: 'button', textContent: 'Step φθψ', dataset: { dist: 'step-att' },
      title: 'Step on roll, pitch and yaw at once (paper 4.2)',
      onclick: this.safe(() => this.addMany(ATT.map(stepSpec), STEP)) });

    const gustMag = num('dist-gust-mag', 'peak', 2, 0.5, 'm/s²');
    const gustDur = num('dist-gust-dur', 'length', 2, 0.5, 's', { min: '0.05' });
    const GUST = { magnitude: 'peak', duration: 'length' };
    const gustBtns = POS.map((c) => el('button', {
      type: 'button', textContent: `Gust ${c}`, dataset: { dist: `gust-${c}` }, title: `1 − cos wind gust on ${c}`,
      onclick: this.safe(() => this.add({ kind: 'gust', channel: c, magnitude: readNum(gustMag.input, 2), duration: readNum(gustDur.input, 2) }, GUST)),
    }));

    const impCh = el('select', { id: 'dist-imp-ch' }, ...[...ATT, ...POS].map((c) => el('option', { value: c, textContent: `${SYM[c]} (${c})` })));
    const impMag = num('dist-imp-mag', 'Δv', 0.5, 0.1, 'm/s | rad/s');
    const impBtn = el('button', { type: 'button', textContent: 'Kick', dataset: { dist: 'impulse' }, title: 'Impulse: a velocity change in one step',
      onclick: this.safe(() => this.add({ kind: 'impulse', channel: impCh.value, magnitude: readNum(impMag.input, 0.5) }, { magnitude: 'Δv' })) });

    const noiseMag = num('dist-noise-mag', 'σ', 0.2, 0.05, 'rad/s²', { min: '0' });
    this.noiseBtn = el('button', { type: 'button', textContent: 'White noise', dataset: { dist: 'noise' },
      title: 'White Gaussian noise on roll, pitch and yaw', 'aria-pressed': 'false',
      onclick: this.safe(() => this.toggle('noise', ATT, { magnitude: readNum(noiseMag.input, 0.2), sample_time: 0.01 }, { magnitude: 'σ' })) });

    const drMag = num('dist-dryden-mag', 'rms', 0.5, 0.1, 'm/s²', { min: '0' });
    const drTau = num('dist-dryden-tau', 'τ', 1, 0.1, 's', { min: '0.01' });
    this.drydenBtn = el('button', { type: 'button', textContent: 'Dryden turbulence', dataset: { dist: 'dryden' },
      title: 'Dryden turbulence on x, y and z', 'aria-pressed': 'false',
      onclick: this.safe(() => this.toggle('dryden', POS, { magnitude: readNum(drMag.input, 0.5), tau: readNum(drTau.input, 1) }, { magnitude: 'rms', tau: 'τ' })) });

    const clear = el('button', { type: 'button', className: 'danger', textContent: 'Clear all', dataset: { dist: 'clear' },
      title: 'Remove every disturbance', onclick: () => this.clearAll() });

    this.listEl = el('ul', { className: 'dist-list', 'aria-label': 'Active disturbances' });
    this.pastHead = el('h3', { textContent: 'Past', className: 'past-head' });
    this.pastEl = el('ul', { className: 'dist-list past', 'aria-label': 'Finished disturbances' });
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
      this.pastHead,
      this.pastEl,
    );
    this.render();
  }

  /** Wraps a button's action: a field that is not a number is reported, nothing is sent. */
  safe(fn) {
    return () => {
      try {
        return fn();
      } catch (e) {
        if (!(e instanceof BadInput)) throw e;
        this.toast(`Disturbance not sent: ${e.message}`);
        return null;
      }
    };
  }

  /** `names`: wire field → the page's label for it, for the server's error messages. */
  async add(spec, names = {}) {
    const body = Object.fromEntries(Object.entries(spec).filter(([, v]) => v !== undefined && v !== null));
    try {
      return await this.api.addDisturbance(body);
    } catch (e) {
      this.toast(`Disturbance rejected: ${inPageWords(e, names)}`);
      return null;
    }
  }

  async addMany(specs, names) {
    for (const s of specs) if (!(await this.add(s, names))) return;
  }

  /** On/off for random disturbances: on adds one per channel, off removes every one of `kind`. */
  async toggle(kind, channels, extra, names) {
    const active = this.list.filter((d) => d.kind === kind);
    if (active.length) {
      for (const d of active) {
        try { await this.api.removeDisturbance(d.id); } catch (e) { this.toast(`Could not remove: ${e.message}`); }
      }
      this.list = this.list.filter((d) => d.kind !== kind);
    } else {
      for (const c of channels) {
        const r = await this.add({ kind, channel: c, ...extra }, names);
        if (!r) break;
        this.list.push({ id: r.id, kind, channel: c, active: true, ...extra });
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

  /** The session's disturbances, from a frame (or GET .../disturbances). */
  update(list, t) {
    const next = Array.isArray(list) ? list : [];
    this.t = t;
    const key = (l) => l.map((d) => `${d.id}:${stateOf(d)}:${d.remaining === null || d.remaining === undefined ? '' : d.remaining.toFixed(1)}:${stateOf(d) === 'scheduled' ? Math.ceil(d.start - t) : ''}`).join('|');
    if (key(next) === key(this.list) && this.listEl.childElementCount) return;
    this.list = next;
    this.render();
  }

  render() {
    this.noiseBtn.setAttribute('aria-pressed', String(this.list.some((d) => d.kind === 'noise' && stateOf(d) !== 'finished')));
    this.drydenBtn.setAttribute('aria-pressed', String(this.list.some((d) => d.kind === 'dryden' && stateOf(d) !== 'finished')));
    const now = this.list.filter((d) => stateOf(d) !== 'finished');
    const past = this.list.filter((d) => stateOf(d) === 'finished').sort((a, b) => (b.end ?? b.start) - (a.end ?? a.start)).slice(0, PAST_MAX);
    const item = (d) => {
      const st = stateOf(d);
      const mag = d.kind === 'impulse' ? `Δv ${fmt(d.magnitude)} ${DV_UNIT[d.channel] || ''}` : `${fmt(d.magnitude)} ${UNIT[d.channel] || ''}`;
      let when;
      if (st === 'scheduled') when = `at ${fmt(d.start)} s${Number.isFinite(this.t) ? ` (in ${Math.max(0, d.start - this.t).toFixed(0)} s)` : ''}`;
      else if (st === 'finished') when = d.kind === 'impulse' ? `fired at ${fmt(d.start, 4)} s` : `ended at ${fmt(d.end ?? d.start, 4)} s`;
      else if (d.kind === 'impulse') when = 'firing';
      else when = d.remaining === null || d.remaining === undefined ? 'until cleared' : `${d.remaining.toFixed(1)} s left`;
      const text = `#${d.id} ${d.kind} ${SYM[d.channel] || d.channel} ${mag} · ${when}`;
      const rm = el('button', { type: 'button', textContent: '×', title: `Remove disturbance ${d.id}`, 'aria-label': `Remove disturbance ${d.id}`,
        onclick: async () => {
          try { await this.api.removeDisturbance(d.id); } catch (e) { this.toast(`Could not remove: ${e.message}`); }
        } });
      return el('li', { className: st === 'active' ? '' : st, dataset: { id: String(d.id), state: st } }, el('span', { textContent: text }), rm);
    };
    this.listEl.replaceChildren(...(now.length ? now.map(item) : [el('li', { className: 'empty', textContent: 'none' })]));
    this.pastEl.replaceChildren(...past.map(item));
    this.pastHead.hidden = !past.length;
  }
}

/** scheduled | active | finished (servers before `state` existed: from `active` and times). */
function stateOf(d) {
  return d.state || (d.active === false ? 'finished' : 'active');
}

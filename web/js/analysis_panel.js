// Analysis panel (issue 16 §6): the live session's linear analysis (POST /api/analyze,
// docs/analysis.md) redrawn on every parameter change. Per loop a Bode plot (magnitude and
// phase against log ω) with the gain and phase margins marked, an s-plane pole map (stable
// half shaded, hover for details), and a table of margins per axis; one colour per vehicle, as
// in the live plots.
//
// Recomputation: `invalidate()` (a params event, a slider, a scenario load) is debounced; each
// run has a sequence number and aborts the one before it (AbortController), and an answer is
// drawn only if its number is still the newest, so a slow old answer never covers a newer one.
import uPlot from 'uplot';
import { vehicleColor } from './colors.js';
import { el } from './dom.js';
import { fmt } from './units.js';
import { AXIS_STROKE, TICK_STROKE } from './plots.js';
import { axisName } from './labels.js';

const DEBOUNCE_MS = 200;
const LOOPS = ['roll', 'pitch', 'yaw', 'x', 'y', 'z'].map((a) => [a, axisName(a)]);
const COLS = [
  ['gain_margin_db', 'GM dB', 'gain margin: how far the loop gain may rise (null: no phase crossover below 0 dB)'],
  ['gain_margin_low_db', 'GM↓ dB', 'gain-reduction margin of a conditionally stable loop: how far the gain may fall'],
  ['phase_margin_deg', 'PM °', 'phase margin at the gain crossover'],
  ['crossover', 'ωc rad/s', 'gain crossover frequency |L| = 1'],
  ['ms', 'Ms', 'sensitivity peak max |1/(1+L)|'],
];

const num = (v, p = 3) => fmt(v, p, { exponent: false });
/** Signed log scale of the pole map: 0 stays 0, decades are equally spaced. */
const slog = (v) => Math.sign(v) * Math.log10(1 + Math.abs(v));

export class AnalysisPanel {
  /** `root`: the panel's element; `api`: Api; `toast(msg, kind)`. */
  constructor(root, api, toast) {
    this.root = root;
    this.api = api;
    this.toast = toast;
    this.vehicles = [];      // [{controller}] as the stream reports them
    this.visible = false;
    this.dirty = true;
    this.seq = 0;            // number of the newest run started
    this.drawnSeq = 0;       // number of the run whose answer is on screen
    this.stale = 0;          // answers dropped because a newer run had started
    this.inflight = false;
    this.again = false;
    this.abort = null;
    this.timer = null;
    this.result = null;      // {seq, vehicles: [{index, controller, color, data}], errors: [...]}
    this.loop = 'roll';
    this.kind = 'loop';      // 'loop' (L, margins) or 'dist' (disturbance → output)
    this.bode = [];
    this.build();
  }

  build() {
    const r = this.root;
    this.loopSel = el('select', { id: 'an-loop', 'aria-label': 'Loop of the Bode plot' },
      ...LOOPS.map(([v, t]) => el('option', { value: v }, t)));
    this.loopSel.addEventListener('change', () => { this.loop = this.loopSel.value; this.drawBode(); });
    this.kindSel = el('select', { id: 'an-kind', 'aria-label': 'Response of the Bode plot' },
      el('option', { value: 'loop' }, 'loop L (broken at the plant input)'),
      el('option', { value: 'dist' }, 'disturbance → output'));
    this.kindSel.addEventListener('change', () => { this.kind = this.kindSel.value; this.drawBode(); });
    this.status = el('span', { class: 'an-status hint', id: 'an-status', role: 'status', 'aria-live': 'polite' }, '');
    this.magBox = el('div', { class: 'an-plot', id: 'an-mag' });
    this.phaseBox = el('div', { class: 'an-plot', id: 'an-phase' });
    this.canvas = el('canvas', { id: 'an-poles', class: 'an-poles', 'aria-label': 'Closed-loop poles in the s-plane' });
    this.tip = el('div', { class: 'an-tip', id: 'an-tip', role: 'tooltip', hidden: '' });
    this.poleNote = el('div', { class: 'hint an-pnote', id: 'an-pnote' });
    this.table = el('table', { class: 'an-table', id: 'an-margins' });
    this.errors = el('ul', { class: 'an-errors', id: 'an-errors' });
    r.append(
      el('div', { class: 'an-tools' },
        el('label', { class: 'inline' }, 'Bode ', this.loopSel), this.kindSel, this.status),
      this.errors,
      el('div', { class: 'an-grid' },
        el('div', { class: 'an-bode' }, this.magBox, this.phaseBox),
        el('div', { class: 'an-pole-wrap' }, el('div', { class: 'an-cap' }, 's-plane poles (signed log scale; shaded: stable, Re s < 0)'),
          el('div', { class: 'an-pole-box' }, this.canvas, this.tip), this.poleNote),
        el('div', { class: 'an-table-wrap' }, this.table)));
    this.canvas.addEventListener('mousemove', (ev) => this.hover(ev));
    this.canvas.addEventListener('mouseleave', () => { this.tip.hidden = true; });
    this.resizeObs = new ResizeObserver(() => { if (this.visible) { this.drawBode(); this.drawPoles(); } });
    this.resizeObs.observe(r);
  }

  /** The session's vehicles changed (scenario load, controllers): the answer in flight is for
   *  the old ones, so it is aborted and its number retired; recompute. */
  setVehicles(vehicles) {
    this.vehicles = vehicles.map((v) => ({ controller: v.controller }));
    this.abort?.abort();
    this.seq++;
    this.invalidate(0);
  }

  setVisible(on) {
    this.visible = on;
    if (on && this.dirty) this.invalidate(0);
    else if (on) { this.drawBode(); this.drawPoles(); }
  }

  /**
   * Something the analysis depends on changed. Debounced: one run `ms` after the first change
   * of a burst, so a drag redraws about every 200 ms instead of after it ends; a change while a
   * run is in flight asks for one more run when it returns (never two at once on the server).
   */
  invalidate(ms = DEBOUNCE_MS) {
    this.dirty = true;
    if (!this.visible) return;  // hidden: computed when shown
    const due = performance.now() + ms;
    if (this.timer && this.due <= due) return;  // already due as soon
    clearTimeout(this.timer);
    this.due = due;
    this.timer = setTimeout(() => { this.timer = null; this.run(); }, ms);
  }

  /** One run: an analysis request per controller (one failing, e.g. SMC without a boundary
   *  layer, does not hide the others), all of them under one sequence number. An answer is
   *  drawn only if no newer run was started or the vehicles changed meanwhile. */
  async run() {
    if (this.inflight) { this.again = true; return; }
    this.dirty = false;
    this.again = false;
    const seq = ++this.seq;
    const ctl = new AbortController();
    this.abort = ctl;
    const kinds = [...new Set(this.vehicles.map((v) => v.controller))];
    if (!kinds.length) return;
    this.root.dataset.state = 'computing';
    this.status.textContent = 'computing…';
    const t0 = performance.now();
    this.inflight = true;
    let answers;
    try {
      answers = await Promise.allSettled(kinds.map((c) =>
        this.api.analyze({ session: this.api.session, controller: c }, ctl.signal)));
    } finally {
      this.inflight = false;
      if (this.abort === ctl) this.abort = null;
    }
    if (seq === this.seq) this.draw(seq, kinds, answers, performance.now() - t0);
    else this.stale++;  // retired (the vehicles changed): never drawn
    if (this.again || this.dirty) { clearTimeout(this.timer); this.timer = null; this.run(); }
  }

  draw(seq, kinds, answers, ms) {
    const byKind = new Map();
    const errors = [];
    answers.forEach((a, i) => {
      if (a.status === 'fulfilled') byKind.set(kinds[i], [...(a.value?.vehicles || [])]);
      else if (a.reason?.name !== 'AbortError') errors.push(`${kinds[i]}: ${a.reason?.message || a.reason}`);
    });
    // Back to the session's vehicle order: the k-th vehicle flying c gets c's k-th answer.
    const vehicles = [];
    this.vehicles.forEach((v, index) => {
      const d = byKind.get(v.controller)?.shift();
      if (d) vehicles.push({ index, controller: v.controller, color: vehicleColor(v.controller, index), data: d });
    });
    this.result = { seq, vehicles, errors, ms };
    this.drawnSeq = seq;
    this.root.dataset.state = errors.length && !vehicles.length ? 'error' : 'ready';
    this.root.dataset.seq = String(seq);
    this.status.textContent = `${vehicles.length} vehicle${vehicles.length === 1 ? '' : 's'} · ${Math.round(this.result.ms)} ms`;
    this.errors.replaceChildren(...errors.map((e) => el('li', {}, e)));
    this.drawBode();
    this.drawPoles();
    this.drawTable();
  }

  // --- Bode ----------------------------------------------------------------------------------
  drawBode() {
    for (const p of this.bode) p.destroy();
    this.bode = [];
    this.magBox.replaceChildren();
    this.phaseBox.replaceChildren();
    const res = this.result;
    if (!res || !this.visible) return;
    const curves = res.vehicles.map((v) => {
      const src = this.kind === 'loop' ? v.data.loops?.[this.loop] : v.data.disturbance_response?.[this.loop];
      return src ? { v, src } : null;
    }).filter(Boolean);
    if (!curves.length) {
      this.magBox.append(el('div', { class: 'hint an-empty' },
        this.kind === 'loop' ? `no ${this.loop} loop (SMC has no x, y break point)` : `no disturbance response for ${this.loop}`));
      return;
    }
    const w = curves[0].src.w;
    const same = curves.every((c) => c.src.w.length === w.length);
    if (!same) return;
    const width = Math.max(240, this.magBox.clientWidth || 360);
    const height = Math.max(110, Math.min(190, ((this.root.clientHeight || 500) - 120) / 3));
    const series = [{}, ...curves.map(({ v }) => ({ label: `${v.controller}#${v.index}`, stroke: v.color, width: 1.5 }))];
    const xs = { x: { time: false, distr: 3, log: 10 } };
    const axes = (yl) => [
      // The live plots' colours; the grid here is drawn in their tick colour.
      { label: 'ω (rad/s)', stroke: AXIS_STROKE, grid: { stroke: TICK_STROKE }, ticks: { stroke: TICK_STROKE }, size: 34 },
      { label: yl, stroke: AXIS_STROKE, grid: { stroke: TICK_STROKE }, ticks: { stroke: TICK_STROKE }, size: 48 },
    ];
    const loop = this.kind === 'loop';
    const title = loop ? `L(jω) ${this.loop}` : `disturbance → ${this.loop}`;
    const markers = (which) => (u) => this.drawMarkers(u, curves, which);
    const mag = new uPlot({ title: `${title}: magnitude`, width, height, series, scales: xs, axes: axes('dB'),
      legend: { show: false }, cursor: { sync: { key: 'an-bode' } }, hooks: loop ? { draw: [markers('mag')] } : {} },
    [w, ...curves.map((c) => c.src.mag_db)], this.magBox);
    const phase = new uPlot({ title: `${title}: phase`, width, height, series, scales: xs, axes: axes('°'),
      legend: { show: false }, cursor: { sync: { key: 'an-bode' } }, hooks: loop ? { draw: [markers('phase')] } : {} },
    [w, ...curves.map((c) => c.src.phase_deg)], this.phaseBox);
    this.bode = [mag, phase];
  }

  /** Margins on the Bode plot: the 0 dB / −180° lines, a dashed line at each crossover and a
   *  bar for each margin (GM on the magnitude at the phase crossover, PM on the phase at the
   *  gain crossover), in the vehicle's colour, labelled. */
  drawMarkers(u, curves, which) {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    const px = (x) => u.valToPos(x, 'x', true);
    const py = (y) => u.valToPos(y, 'y', true);
    const dpr = devicePixelRatio || 1;
    ctx.save();
    ctx.beginPath();
    ctx.rect(left, top, width, height);
    ctx.clip();
    ctx.font = `${10 * dpr}px system-ui, sans-serif`;
    ctx.lineWidth = dpr;
    const [ymin, ymax] = [u.scales.y.min, u.scales.y.max];
    const hline = (y) => { ctx.strokeStyle = '#8a95a3'; ctx.setLineDash([2 * dpr, 3 * dpr]); ctx.beginPath(); ctx.moveTo(left, py(y)); ctx.lineTo(left + width, py(y)); ctx.stroke(); };
    if (which === 'mag' && ymin < 0 && ymax > 0) hline(0);
    curves.forEach(({ v, src }, k) => {
      ctx.strokeStyle = v.color;
      ctx.fillStyle = v.color;
      const at = (xw, arr) => interpLog(src.w, arr, xw);
      const bar = (x, y0, y1, text) => {
        if (!(x > 0) || !Number.isFinite(y0) || !Number.isFinite(y1)) return;
        const X = px(x);
        ctx.setLineDash([4 * dpr, 3 * dpr]);
        ctx.beginPath(); ctx.moveTo(X, top); ctx.lineTo(X, top + height); ctx.stroke();
        ctx.setLineDash([]);
        ctx.lineWidth = 3 * dpr;
        ctx.beginPath(); ctx.moveTo(X, py(y0)); ctx.lineTo(X, py(y1)); ctx.stroke();
        ctx.lineWidth = dpr;
        ctx.fillText(text, X + 4 * dpr, top + (12 + 12 * k) * dpr);
      };
      if (which === 'mag') {
        if (src.phase_crossover > 0 && src.gain_margin_db !== null) bar(src.phase_crossover, 0, -src.gain_margin_db, `GM ${num(src.gain_margin_db)} dB`);
        if (src.crossover > 0) { ctx.setLineDash([4 * dpr, 3 * dpr]); const X = px(src.crossover); ctx.beginPath(); ctx.moveTo(X, top); ctx.lineTo(X, top + height); ctx.stroke(); ctx.setLineDash([]); }
      } else if (src.crossover > 0 && src.phase_margin_deg !== null) {
        const ph = at(src.crossover, src.phase_deg);
        const ref = ph - src.phase_margin_deg;  // −180° on the phase's branch
        if (ref > ymin && ref < ymax) hline(ref);
        ctx.strokeStyle = v.color;
        bar(src.crossover, ref, ph, `PM ${num(src.phase_margin_deg)}°`);
      }
    });
    ctx.restore();
  }

  // --- pole map ------------------------------------------------------------------------------
  /** Poles drawn, with their canvas positions (for hover and tests). */
  poles() {
    const out = [];
    for (const v of this.result?.vehicles || []) {
      for (const p of v.data.poles || []) if (p.re !== null && p.im !== null) out.push({ v, p });
    }
    return out;
  }

  drawPoles() {
    const cv = this.canvas;
    const box = cv.parentElement;
    const dpr = devicePixelRatio || 1;
    const W = Math.max(200, box.clientWidth || 300);
    const H = Math.max(180, Math.min(W, 320));
    cv.style.width = `${W}px`;
    cv.style.height = `${H}px`;
    cv.width = Math.round(W * dpr);
    cv.height = Math.round(H * dpr);
    const ctx = cv.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    const all = this.poles();
    let lim = 1.2;  // signed-log half-range shown on each side (1.2: |s| up to about 15)
    for (const { p } of all) lim = Math.max(lim, 1.08 * slog(Math.abs(p.re)), 1.08 * slog(Math.abs(p.im)));
    const pad = 28;
    const sx = (W - 2 * pad) / (2 * lim), sy = (H - 2 * pad) / (2 * lim);
    const X = (re) => W / 2 + slog(re) * sx;
    const Y = (im) => H / 2 - slog(im) * sy;
    this.map = { X, Y };
    // Stable region: the left half-plane (|z| < 1 ⇔ Re s < 0 for s = ln z / h).
    ctx.fillStyle = 'rgba(62, 207, 142, 0.10)';
    ctx.fillRect(pad, pad, W / 2 - pad, H - 2 * pad);
    ctx.fillStyle = 'rgba(255, 93, 93, 0.06)';
    ctx.fillRect(W / 2, pad, W / 2 - pad, H - 2 * pad);
    ctx.strokeStyle = '#2a313b';
    ctx.fillStyle = '#8a95a3';
    ctx.font = '10px system-ui, sans-serif';
    ctx.lineWidth = 1;
    for (let k = 0; slog(10 ** k) <= lim; k++) {  // grid at ±1, ±10, ±100 ... rad/s
      for (const sgn of [-1, 1]) {
        const at = sgn * 10 ** k;
        ctx.beginPath(); ctx.moveTo(X(at), pad); ctx.lineTo(X(at), H - pad); ctx.stroke();
        ctx.beginPath(); ctx.moveTo(pad, Y(at)); ctx.lineTo(W - pad, Y(at)); ctx.stroke();
        const label = `${sgn < 0 ? '−' : ''}${10 ** k}`;
        ctx.fillText(label, X(at) - 8, H - pad + 12);
        ctx.fillText(label, 2, Y(at) + 3);
      }
    }
    ctx.strokeStyle = '#8a95a3';
    ctx.beginPath(); ctx.moveTo(W / 2, pad); ctx.lineTo(W / 2, H - pad); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(pad, H / 2); ctx.lineTo(W - pad, H / 2); ctx.stroke();
    ctx.fillText('Re s (rad/s)', W - pad - 60, H / 2 - 4);
    ctx.fillText('Im s', W / 2 + 4, pad - 4);
    for (const { v, p } of all) {
      const x = X(p.re), y = Y(p.im);
      const unstable = p.z_abs >= 1;
      ctx.strokeStyle = v.color;
      ctx.lineWidth = unstable ? 2.5 : 1.5;
      const r = unstable ? 5 : 3.5;
      ctx.beginPath(); ctx.moveTo(x - r, y - r); ctx.lineTo(x + r, y + r); ctx.moveTo(x - r, y + r); ctx.lineTo(x + r, y - r); ctx.stroke();
      if (unstable) { ctx.strokeStyle = '#ff5d5d'; ctx.beginPath(); ctx.arc(x, y, r + 3, 0, 2 * Math.PI); ctx.stroke(); }
    }
    const delays = (this.result?.vehicles || []).reduce((n, v) => n + (v.data.poles || []).filter((p) => p.re === null).length, 0);
    const unstable = all.filter(({ p }) => p.z_abs >= 1).length;
    this.poleNote.textContent = `${all.length} poles` + (delays ? `; ${delays} pure one-step delays (z = 0) not shown` : '') +
      (unstable ? `; ${unstable} UNSTABLE (circled)` : '') + '; hover a pole for details';
    this.poleNote.classList.toggle('bad', unstable > 0);
  }

  hover(ev) {
    if (!this.map) return;
    const rect = this.canvas.getBoundingClientRect();
    const mx = ev.clientX - rect.left, my = ev.clientY - rect.top;
    let best = null, bd = 10 * 10;
    for (const q of this.poles()) {
      const dx = this.map.X(q.p.re) - mx, dy = this.map.Y(q.p.im) - my;
      const d = dx * dx + dy * dy;
      if (d < bd) { bd = d; best = q; }
    }
    if (!best) { this.tip.hidden = true; return; }
    const { v, p } = best;
    const im = Math.abs(p.im) > 1e-9 ? ` ${p.im < 0 ? '−' : '+'} ${num(Math.abs(p.im), 4)}j` : '';
    this.tip.replaceChildren(
      el('b', { style: `color:${v.color}` }, `${v.controller} (vehicle ${v.index})`),
      el('div', {}, `s = ${num(p.re, 4)}${im} rad/s`),
      el('div', {}, `ωn = ${num(p.wn, 4)} rad/s, ζ = ${num(p.zeta, 3)}`),
      el('div', {}, `z = ${num(p.z_re, 6)}${p.z_im ? ` ${p.z_im < 0 ? '−' : '+'} ${num(Math.abs(p.z_im), 4)}j` : ''}, |z| = ${num(p.z_abs, 6)}`),
      el('div', {}, `dominant: ${(p.dominant_states || []).join(', ') || '–'}`));
    this.tip.hidden = false;
    this.tip.style.left = `${Math.min(mx + 12, rect.width - 200)}px`;
    this.tip.style.top = `${my + 12}px`;
  }

  // --- margins table -------------------------------------------------------------------------
  drawTable() {
    const head = el('tr', {}, el('th', {}, 'vehicle'), el('th', {}, 'loop'),
      ...COLS.map(([, t, title]) => el('th', { title }, t)));
    const rows = [head];
    for (const v of this.result?.vehicles || []) {
      const d = v.data;
      const sw = el('span', { class: 'swatch', style: `background:${v.color}` });
      const flags = [d.stable ? '' : 'UNSTABLE', d.linear_zone?.local_approximation ? 'local approximation' : ''].filter(Boolean).join(', ');
      rows.push(el('tr', { class: `an-veh${d.stable ? '' : ' bad'}` }, el('td', { colspan: String(2 + COLS.length) }, sw,
        ` ${v.controller} (vehicle ${v.index}): spectral radius ${num(d.spectral_radius, 6)}${flags ? ` — ${flags}` : ''}`)));
      for (const [axis, label] of LOOPS) {
        const L = d.loops?.[axis];
        if (!L) continue;
        rows.push(el('tr', { 'data-controller': v.controller, 'data-vehicle': String(v.index), 'data-axis': axis },
          el('td', {}, sw.cloneNode()), el('td', {}, label),
          ...COLS.map(([k]) => el('td', { 'data-k': k }, num(L[k])))));
      }
    }
    this.table.replaceChildren(...rows);
  }
}

/** Linear interpolation of `ys` at `x` against log10 of `xs` (ascending). */
function interpLog(xs, ys, x) {
  const lx = Math.log10(x);
  for (let i = 1; i < xs.length; i++) {
    if (xs[i] >= x) {
      const a = Math.log10(xs[i - 1]), b = Math.log10(xs[i]);
      const t = b > a ? (lx - a) / (b - a) : 0;
      return ys[i - 1] + t * (ys[i] - ys[i - 1]);
    }
  }
  return ys[ys.length - 1];
}

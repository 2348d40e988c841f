// Monte Carlo panel of the Paper view: N seeds of one scenario with uniform uncertainty (mass,
// inertia, drag, disturbance magnitudes) through POST /api/simulate with a "sweep" member (run
// on all the server's cores), drawn as percentile envelopes — the p5–p95 band and the median —
// of x, y, z, roll, pitch, yaw, beside the summary table (p5 / p50 / p95 of the main metrics).
import uPlot from 'uplot';
import { axisOpts, timeAxisOpts, padRange, MIN_SPAN } from './plots.js';
import { vehicleColor } from './colors.js';
import { RAD2DEG, ANGLE_AXES } from './units.js';
import { elProps as el } from './dom.js';
import { AXES, axisName } from './labels.js';

const LABEL = { x: 'x m', y: 'y m', z: 'z m', roll: 'φ °', pitch: 'θ °', yaw: 'ψ °' };
// The server summarises the counterfactual peak_deviation / recovery_time when the sweep asked
// for them, else the onset-relative figures: show whichever came.
const SUMMARY = ['settling_time', 'overshoot', 'iae', 'peak_deviation', 'recovery_time',
  'onset_peak_deviation', 'onset_recovery_time'];
// The summary's metric names as a person reads them (the wire names are in each row's title).
const METRIC_NAME = {
  settling_time: 'settling time s', overshoot: 'overshoot %', iae: 'IAE', peak_deviation: 'peak deviation',
  recovery_time: 'recovery time s', onset_peak_deviation: 'peak deviation (from onset)',
  onset_recovery_time: 'recovery time s (from onset)',
};
const PANEL_H = 140;

function num(id, value, min, max, step, title) {
  return el('input', { type: 'number', id, value: String(value), min: String(min), max: String(max), step: String(step), title });
}

// The summary table's figures; not units.fmt: trailing zeros kept (1.50), whole numbers from 100 on.
const summaryFmt = (v) => (v === null || v === undefined || !Number.isFinite(v) ? '–' : Math.abs(v) >= 100 ? v.toFixed(0) : v.toPrecision(3));

export class SweepPanel {
  constructor(api) {
    this.api = api;
    this.busy = false;
    this.runs = 0;
    this.result = null;
    this.error = '';
    this.plots = [];
    this.section = this.build();
    this.resizeObs = new ResizeObserver(() => this.fit());
  }

  build() {
    this.scenarioIn = el('select', { id: 'sweep-scenario', title: 'Scenario' },
      ...['paper-4.2', 'paper-4.1', 'gusty-hover'].map((s) => el('option', { value: s, textContent: s })));
    this.ctrlIn = el('select', { id: 'sweep-controller', title: 'Controller' },
      ...['pid-adrc', 'smc', 'pid', 'ladrc'].map((s) => el('option', { value: s, textContent: s })));
    this.seedsIn = num('sweep-seeds', 100, 1, 2000, 1, 'Monte Carlo members (seeds seed, seed+1, …)');
    this.durIn = num('sweep-duration', 20, 0.1, 600, 0.1, 'Simulated seconds per member');
    this.w = {
      mass: num('sweep-mass', 0.1, 0, 0.5, 0.01, 'true mass = nominal × (1 + U(−w, w))'),
      inertia: num('sweep-inertia', 0.2, 0, 0.5, 0.01, 'true inertia = nominal × (1 + U(−w, w))'),
      drag: num('sweep-drag', 0.5, 0, 0.5, 0.01, 'true drag = nominal × (1 + U(−w, w))'),
      disturbance: num('sweep-disturbance', 0.2, 0, 0.5, 0.01, 'every disturbance magnitude × (1 + U(−w, w))'),
    };
    this.runBtn = el('button', { type: 'button', class: 'primary', id: 'sweep-run', textContent: 'Run Monte Carlo' });
    this.runBtn.addEventListener('click', () => this.run());
    this.statusEl = el('span', { id: 'sweep-status', class: 'paper-status', role: 'status', 'aria-live': 'polite' });
    this.errorEl = el('div', { id: 'sweep-error', class: 'paper-error', role: 'alert' });
    this.errorEl.hidden = true;
    const lab = (text, input) => el('label', { class: 'inline' }, `${text} `, input);
    const bar = el('div', { class: 'sweep-bar' },
      lab('scenario', this.scenarioIn), lab('controller', this.ctrlIn), lab('N', this.seedsIn), lab('duration s', this.durIn),
      el('span', { class: 'hint', textContent: 'uncertainty ±' }),
      lab('mass', this.w.mass), lab('inertia', this.w.inertia), lab('drag', this.w.drag), lab('disturbance', this.w.disturbance),
      this.runBtn, this.statusEl);
    this.plotsEl = el('div', { class: 'paper-figs', id: 'sweep-plots' });
    this.table = el('table', { class: 'paper-metrics', id: 'sweep-summary', 'aria-label': 'Monte Carlo summary' });
    const aside = el('aside', { class: 'paper-aside' }, el('h3', { textContent: 'Summary over the members' }),
      el('div', { class: 'hint', textContent: 'p5 / p50 / p95; angles in °, times in s' }), this.table);
    return el('section', { class: 'paper-exp panel', id: 'sweep-panel', 'aria-label': 'Monte Carlo' },
      el('div', { class: 'paper-exp-head' }, el('h2', { textContent: 'Monte Carlo — percentile envelopes' }),
        el('span', { class: 'hint', textContent: ' N seeds with randomised mass, inertia, drag and disturbance magnitudes, run on the server\'s cores (POST /api/simulate with "sweep"); band p5–p95, line: median' })),
      bar, this.errorEl, el('div', { class: 'paper-exp-body' }, this.plotsEl, aside));
  }

  buildPlots() {
    if (this.plots.length) return;
    const color = vehicleColor('pid-adrc', 0);
    for (const a of AXES) {
      const holder = el('div', { class: 'paper-panel plot' });
      holder.dataset.axis = a;
      this.plotsEl.append(holder);
      const scale = ANGLE_AXES.has(a) ? 'deg' : 'm';
      const opts = {
        width: 400, height: PANEL_H, pxAlign: false,
        cursor: { sync: { key: 'sweep' }, drag: { x: false, y: false }, points: { show: false } },
        legend: { show: false },
        scales: { x: { time: false }, [scale]: { auto: true, range: (u, min, max) => padRange(min, max, MIN_SPAN[scale] || 0.1) } },
        // Small panels: y ticks every ~18 px, so an attitude panel gets more than one or two.
        axes: [timeAxisOpts('t s', 30), { ...axisOpts(scale, LABEL[a], 3), space: 18 }],
        // The band is drawn opaque enough, and its edges as lines, to be seen even when the
        // members hardly differ (N = 8); the median is drawn on top in a contrasting white.
        series: [{},
          { label: 'p95', stroke: color, width: 1.25, scale, points: { show: false } },
          { label: 'p5', stroke: color, width: 1.25, scale, points: { show: false } },
          { label: 'median', stroke: '#f2f5f8', width: 1.2, scale, points: { show: false } }],
        bands: [{ series: [1, 2], fill: `${color}73` }],
      };
      this.plots.push({ axis: a, u: new uPlot(opts, [[], [], [], []], holder), holder, points: 0 });
      this.resizeObs.observe(holder);
    }
    this.fit();
  }

  fit() {
    for (const p of this.plots) {
      const w = p.holder.clientWidth;
      if (w > 0 && p.u.width !== w) p.u.setSize({ width: w, height: PANEL_H });
    }
  }

  spec() {
    const seeds = Number(this.seedsIn.value), duration = Number(this.durIn.value);
    if (!Number.isInteger(seeds) || seeds < 1 || seeds > 2000) throw new Error('N must be a whole number in 1…2000');
    if (!(duration > 0 && duration <= 600)) throw new Error('the duration must be in (0, 600] s');
    const uncertainty = {};
    for (const [k, input] of Object.entries(this.w)) {
      const v = Number(input.value);
      if (!(v >= 0 && v <= 0.5)) throw new Error(`the ${k} uncertainty must be in [0, 0.5]`);
      uncertainty[k] = v;
    }
    return {
      scenario: this.scenarioIn.value, controllers: [this.ctrlIn.value], duration,
      sweep: { seeds, uncertainty, envelope_period: duration > 60 ? 0.5 : 0.1, envelope_columns: AXES },
    };
  }

  async run() {
    if (this.busy) return;
    let spec;
    try { spec = this.spec(); } catch (e) { this.showError(e.message); this.statusEl.textContent = ''; return; }
    this.buildPlots();
    this.busy = true;
    this.runBtn.disabled = true;
    this.showError('');
    const t0 = performance.now();
    this.statusEl.textContent = `running ${spec.sweep.seeds} × ${spec.duration} s…`;
    this.table.replaceChildren();  // the last result's numbers must not stand for this run
    try {
      const res = await this.api.simulate(spec);
      if (!res?.envelope?.vehicles?.length) throw new Error('the answer has no envelope');
      this.result = res;
      this.draw();
      const diverged = res.members.filter((m) => m.status !== 'ok').length;
      this.statusEl.textContent = `${res.size} runs in ${((performance.now() - t0) / 1000).toFixed(1)} s`
        + (diverged ? `, ${diverged} diverged` : '');
    } catch (e) {
      this.result = null;
      for (const p of this.plots) { p.u.setData([[], [], [], []]); p.points = 0; }
      const msg = e && e.status ? `HTTP ${e.status}${e.code ? ` ${e.code}` : ''}: ${e.message}` : `${e?.message || e}`;
      this.showError(`Monte Carlo failed: ${msg}`);
      this.statusEl.textContent = 'failed';
    } finally {
      this.busy = false;
      this.runBtn.disabled = false;
      this.runs += 1;
    }
  }

  showError(msg) {
    this.error = msg;
    this.errorEl.textContent = msg;
    this.errorEl.hidden = !msg;
  }

  draw() {
    const env = this.result.envelope;
    const cols = env.vehicles[0].columns;
    for (const p of this.plots) {
      const b = cols[p.axis];
      const k = ANGLE_AXES.has(p.axis) ? RAD2DEG : 1;
      const conv = (s) => (s || []).map((x) => (x === null ? null : x * k));
      p.u.setData([env.t, conv(b?.p95), conv(b?.p5), conv(b?.p50)]);
      p.points = (b?.p50 || []).filter((x) => x !== null).length;
    }
    this.fillTable();
  }

  fillTable() {
    const rows = this.result.summary;
    const head = el('tr', {}, el('th', { textContent: 'metric' }), el('th', { textContent: 'axis' }),
      el('th', { textContent: 'p5' }), el('th', { textContent: 'p50' }), el('th', { textContent: 'p95' }));
    const body = el('tbody');
    for (const m of SUMMARY) {
      for (const r of rows.filter((x) => x.metric === m)) {
        const k = ANGLE_AXES.has(r.axis) && m !== 'settling_time' && !m.endsWith('recovery_time') && m !== 'overshoot' ? RAD2DEG : 1;
        body.append(el('tr', { dataset: { metric: m, axis: r.axis } },
          el('th', { scope: 'row', textContent: METRIC_NAME[m] || m.replace(/_/g, ' '), title: m }), el('td', { textContent: axisName(r.axis) }),
          ...['p5', 'p50', 'p95'].map((q) => el('td', { textContent: summaryFmt(r[q] === null ? null : r[q] * k) }))));
      }
    }
    this.table.replaceChildren(el('thead', {}, head), body);
  }

  debug() {
    return {
      runs: this.runs, busy: this.busy, error: this.error, size: this.result?.size ?? 0,
      plots: this.plots.map((p) => ({ axis: p.axis, points: p.points, yTicks: p.u.axes[1]?._splits?.length ?? 0 })),
      summaryRows: this.table.tBodies[0]?.rows.length ?? 0,
    };
  }
}

// Live plots (uPlot). Frames' `samples` go into one SeriesBuffer per vehicle; `render()` is
// called once per animation frame and calls `setData` on each plot only if new samples came.
import uPlot from 'uplot';
import { SeriesBuffer } from './series_buffer.js';
import { INPUT_COLOR, vehicleColor } from './colors.js';
import { RAD2DEG } from './units.js';
import { SYM } from './labels.js';

const AXES3 = ['roll', 'pitch', 'yaw'];
const RATE_OF = { roll: 'p', pitch: 'q', yaw: 'r' };

/** Columns the page keeps (docs/api.md series columns) and their display scale. */
const COLUMNS = [
  'x', 'y', 'z', 'x_ref', 'y_ref', 'z_ref',
  'roll', 'pitch', 'yaw', 'p', 'q', 'r', 'roll_ref', 'pitch_ref', 'yaw_ref',
  'u1', 'u2', 'u3', 'u4',
  'dist_x', 'dist_y', 'dist_z', 'dist_roll', 'dist_pitch', 'dist_yaw',
  ...AXES3.flatMap((a) => ['td_x1', 'td_x2', 'eso_z1', 'eso_z2', 'eso_z3', 'u0', 'f_true'].map((k) => `${a}_${k}`)),
];
const DEG_COLUMNS = [
  'roll', 'pitch', 'yaw', 'p', 'q', 'r', 'roll_ref', 'pitch_ref', 'yaw_ref',
  ...AXES3.flatMap((a) => ['td_x1', 'td_x2', 'eso_z1', 'eso_z2'].map((k) => `${a}_${k}`)),
];
const SCALE = Object.fromEntries(DEG_COLUMNS.map((c) => [c, RAD2DEG]));
const MAX_WINDOW_S = 60;

const DASH_REF = [6, 4];
const DASH_CMP = [2, 3];
/** Line style per axis or signal (colour is per vehicle): solid, dashed, dotted. */
const AXIS_DASH = { x: undefined, y: [7, 4], z: [1.5, 3], roll: undefined, pitch: [7, 4], yaw: [1.5, 3] };
const REF_COLOR = '#8a95a3';

// The uPlot axis style of every plot: label and tick-value colour, grid lines, tick marks.
const AXIS_STROKE = '#8a95a3';
const GRID_STROKE = '#222931';
const TICK_STROKE = '#2a313b';

function axisOpts(scale, label, side = 3) {
  return {
    scale, label, side, size: 46, labelSize: 14, labelFont: '11px system-ui', font: '10px ui-monospace, monospace',
    stroke: AXIS_STROKE, grid: { show: side === 3, stroke: GRID_STROKE, width: 1 }, ticks: { stroke: TICK_STROKE, width: 1 },
  };
}

/** The time axis under a plot (`size` px tall), its vertical grid lines shown. */
function timeAxisOpts(label, size) {
  return { ...axisOpts('x', label, 2), size, grid: { show: true, stroke: GRID_STROKE, width: 1 } };
}

/** Position / attitude of every vehicle: colour per vehicle (the 3D view's), dash per axis. */
function perVehicleAxes(axes, unitScale, refCol = (a) => `${a}_ref`) {
  return ({ vehicles }) => [
    ...axes.map((a) => ({ label: `${SYM[a]} ref`, col: refCol(a), veh: 0, color: REF_COLOR, dash: AXIS_DASH[a], width: 1, scale: unitScale, ref: true, key: a })),
    ...vehicles.flatMap((v, i) => axes.map((a) => ({
      label: `${SYM[a]} ${v.controller}`, col: a, veh: i, color: vehicleColor(v.controller, i), dash: AXIS_DASH[a],
      scale: unitScale, key: a }))),
  ];
}

/**
 * Plot definitions. `series(ctx)` lists `{label, col, veh, color, dash, scale, width}`; `veh`
 * is a vehicle index. `ctx`: {vehicles: [{controller}], axis, adrcVehicle}. `legend`: 'axes'
 * (vehicle chips + a key of the axes' line styles) or 'signals' (the selected vehicle's chip +
 * one entry per signal). `needs`: the columns without which the plot is empty for a vehicle
 * (a controller without TD/ESO), with the note shown instead.
 */
const PLOTS = [
  {
    id: 'position', title: 'Position vs reference', scales: [['m', 'm']], legend: 'axes', axes: ['x', 'y', 'z'],
    series: perVehicleAxes(['x', 'y', 'z'], 'm'),
  },
  {
    id: 'attitude', title: 'Attitude vs reference', scales: [['deg', 'angle °']], legend: 'axes', axes: AXES3,
    series: perVehicleAxes(AXES3, 'deg'),
  },
  {
    id: 'inputs', title: 'Control inputs U1..U4', perVehicle: true, scales: [['acc', 'U1 m/s²'], ['racc', 'U2..4 rad/s²']], legend: 'signals',
    // One vehicle at a time (the selected one): SMC's chattering would hide everything else.
    series: ({ adrcVehicle: i }) => ['u1', 'u2', 'u3', 'u4'].map((u) => ({
      label: u.toUpperCase(), col: u, veh: i, color: INPUT_COLOR[u], scale: u === 'u1' ? 'acc' : 'racc', width: 1.25 })),
  },
  {
    id: 'td', title: 'TD: reference, x1, x2 (Fig. 7–8)', scales: [['deg', 'angle °'], ['degs', 'rate °/s']], adrc: true, legend: 'signals',
    needs: { cols: ['td_x1', 'td_x2'], what: 'TD (tracking differentiator)' },
    series: ({ axis, adrcVehicle: i }) => [
      { label: `${SYM[axis]} ref`, col: `${axis}_ref`, veh: i, color: REF_COLOR, dash: DASH_REF, width: 1, scale: 'deg' },
      { label: 'x1', col: `${axis}_td_x1`, veh: i, color: '#4fb3ff', scale: 'deg' },
      { label: 'x2', col: `${axis}_td_x2`, veh: i, color: '#ff9f43', scale: 'degs' },
    ],
  },
  {
    id: 'eso', title: 'ESO: z1 vs angle, z2 vs rate (Fig. 9)', scales: [['deg', 'angle °'], ['degs', 'rate °/s']], adrc: true, legend: 'signals',
    needs: { cols: ['eso_z1', 'eso_z2'], what: 'ESO (extended state observer)' },
    series: ({ axis, adrcVehicle: i }) => [
      { label: SYM[axis], col: axis, veh: i, color: '#d7dde5', width: 1.25, scale: 'deg' },
      { label: 'z1', col: `${axis}_eso_z1`, veh: i, color: '#4fb3ff', dash: DASH_REF, scale: 'deg' },
      { label: `d${SYM[axis]}/dt`, col: RATE_OF[axis], veh: i, color: '#8a95a3', width: 1.25, scale: 'degs' },
      { label: 'z2', col: `${axis}_eso_z2`, veh: i, color: '#ff9f43', dash: DASH_REF, scale: 'degs' },
    ],
  },
  {
    id: 'z3', title: 'ESO z3 vs total disturbance (Fig. 10)', scales: [['racc', 'rad/s²']], adrc: true, legend: 'signals',
    needs: { cols: ['eso_z3'], what: 'ESO (extended state observer)' },
    series: ({ axis, adrcVehicle: i }) => [
      { label: 'total f', col: `${axis}_f_true`, veh: i, color: '#8a95a3', width: 1.25, scale: 'racc' },
      { label: 'z3', col: `${axis}_eso_z3`, veh: i, color: '#4fb3ff', scale: 'racc' },
      { label: `d ${SYM[axis]}`, col: `dist_${axis}`, veh: i, color: '#ff5d5d', width: 1, scale: 'racc' },
    ],
  },
];

/** A short line sample (SVG) in a colour and dash, for the compact legends. */
function lineKey(color, dash, width = 1.6) {
  const ns = 'http://www.w3.org/2000/svg';
  const svg = document.createElementNS(ns, 'svg');
  svg.setAttribute('width', '18');
  svg.setAttribute('height', '6');
  svg.setAttribute('aria-hidden', 'true');
  const l = document.createElementNS(ns, 'line');
  l.setAttribute('x1', '0'); l.setAttribute('y1', '3'); l.setAttribute('x2', '18'); l.setAttribute('y2', '3');
  l.setAttribute('stroke', color);
  l.setAttribute('stroke-width', String(width));
  if (dash) l.setAttribute('stroke-dasharray', dash.join(' '));
  svg.append(l);
  return svg;
}

function chip(text, color) {
  const c = document.createElement('span');
  c.className = 'vchip';
  c.dataset.vehicle = text;
  const dot = document.createElement('i');
  dot.style.background = color;
  c.append(dot, document.createTextNode(text));
  return c;
}

function keyItem(text, color, dash, width) {
  const k = document.createElement('span');
  k.className = 'lkey';
  k.append(lineKey(color, dash, width), document.createTextNode(text));
  return k;
}

export class Plots {
  constructor(container) {
    this.container = container;
    this.windowS = 10;
    this.axis = 'roll';
    this.adrcVehicle = 0;
    this.vehicles = [];     // [{controller}]
    this.buffers = [];      // SeriesBuffer per vehicle
    this.samplePeriod = 0.01;
    this.dirty = false;
    this.plots = [];        // {def, u, series, el, empty}
    this.signature = '';
    this.received = 0;      // samples appended (tests read this)
    this.resizeObs = new ResizeObserver(() => this.fit());
  }

  /** Called on every frame: (re)builds plots when the vehicle set changes, appends samples. */
  ingest(frame) {
    const vehicles = (frame.vehicles || []).map((v) => ({ controller: v.controller }));
    const sig = vehicles.map((v) => v.controller).join(',');
    if (frame.sample_period > 0 && Math.abs(frame.sample_period - this.samplePeriod) > 1e-12) {
      this.samplePeriod = frame.sample_period;
      this.buffers = [];
    }
    if (sig !== this.signature || this.buffers.length !== vehicles.length) {
      this.vehicles = vehicles;
      this.signature = sig;
      const cap = MAX_WINDOW_S / this.samplePeriod + 64;
      this.buffers = vehicles.map(() => new SeriesBuffer(COLUMNS, cap, SCALE));
      if (this.adrcVehicle >= vehicles.length) this.adrcVehicle = 0;
      this.build();
    }
    const samples = frame.samples || [];
    samples.forEach((s, k) => {
      let i = k;
      if (s.controller !== undefined && vehicles[k]?.controller !== s.controller) {
        i = vehicles.findIndex((v) => v.controller === s.controller);
      }
      if (i < 0 || !this.buffers[i]) return;
      const before = this.buffers[i].length;
      this.buffers[i].append(s);
      this.received += Math.max(0, this.buffers[i].length - before);
      this.dirty = true;
    });
  }

  /**
   * Fills the window with recorded history (after a page load or a reconnect), then replays
   * the live samples that arrived meanwhile (`queued`: their `samples` arrays).
   */
  backfill(histVehicles, queued) {
    if (!this.buffers.length) return;
    this.buffers.forEach((b, i) => {
      const c = this.vehicles[i].controller;
      const h = histVehicles[i]?.controller === c ? histVehicles[i] : histVehicles.find((v) => v.controller === c);
      if (!h || !h.series?.t?.length) return;
      b.clear();
      b.append(h.series);
    });
    for (const samples of queued) {
      samples.forEach((s, k) => { if (this.buffers[k]) this.buffers[k].append(s); });
    }
    this.dirty = true;
  }

  /** Drops all samples (after a reset or scenario load the time base starts again). */
  clear() {
    for (const b of this.buffers) b.clear();
    this.dirty = true;
  }

  setWindow(s) { this.windowS = s; this.dirty = true; }
  setAxis(axis) { this.axis = axis; this.build(); }
  setAdrcVehicle(i) { this.adrcVehicle = i; this.build(); }

  build() {
    for (const p of this.plots) { p.u.destroy(); this.resizeObs.unobserve(p.body); }
    this.container.replaceChildren();
    this.plots = [];
    const ctx = { vehicles: this.vehicles, axis: this.axis, adrcVehicle: this.adrcVehicle };
    for (const def of PLOTS) {
      const el = document.createElement('div');
      el.className = 'plot';
      el.dataset.plot = def.id;
      const title = document.createElement('div');
      title.className = 'plot-title';
      const name = document.createElement('span');
      name.textContent = def.title;
      const png = document.createElement('button');
      png.type = 'button';
      png.textContent = 'PNG';
      png.title = `Save “${def.title}” as PNG`;
      png.setAttribute('aria-label', `Save plot ${def.title} as PNG`);
      png.addEventListener('click', () => this.savePng(def.id));
      title.append(name, png);
      const series = this.vehicles.length ? def.series(ctx) : [];
      const legend = this.legend(def, series);
      const body = document.createElement('div');
      body.className = 'plot-body';
      const empty = document.createElement('div');
      empty.className = 'plot-empty';
      empty.textContent = 'waiting for data…';
      const note = document.createElement('div');
      note.className = 'plot-note';
      note.hidden = true;
      el.append(title, legend, body, empty, note);
      this.container.append(el);

      const p = { def, series, el, body, empty, note, legend, hasData: false, ext: {} };
      const scales = { x: { time: false, range: () => this.xRange() } };
      const axes = [timeAxisOpts(null, 22)];
      def.scales.forEach(([key, label], k) => {
        // The y ranges are computed here from the samples in view (render()), not by uPlot.
        scales[key] = { auto: true, range: () => (p.ext[key] ? [...p.ext[key]] : padRange(null, null, MIN_SPAN[key] || 0.1)) };
        axes.push(axisOpts(key, label, k === 0 ? 3 : 1));
      });
      const opts = {
        width: 300, height: 150, pxAlign: false,
        cursor: { drag: { x: false, y: false }, points: { show: false } },
        legend: { show: false },
        scales, axes,
        series: [{}, ...series.map((s) => ({
          label: s.label, stroke: s.color, width: s.width ?? 1.5, dash: s.dash, scale: s.scale, spanGaps: false,
          points: { show: false },
        }))],
      };
      p.u = new uPlot(opts, [[], ...series.map(() => [])], body);
      this.plots.push(p);
      this.resizeObs.observe(body);
    }
    this.fit();
    this.dirty = true;
  }

  /**
   * The compact legend: for per-axis plots one chip per vehicle (its colour) and a key of the
   * axes' line styles; for single-vehicle plots the vehicle's chip and one entry per signal.
   */
  legend(def, series) {
    const lg = document.createElement('div');
    lg.className = 'plot-legend';
    if (!this.vehicles.length) return lg;
    if (def.legend === 'axes') {
      this.vehicles.forEach((v, i) => lg.append(chip(v.controller, vehicleColor(v.controller, i))));
      const sep = document.createElement('span');
      sep.className = 'lsep';
      lg.append(sep);
      for (const a of def.axes) lg.append(keyItem(SYM[a], '#d7dde5', AXIS_DASH[a]));
      lg.append(keyItem('ref', REF_COLOR, undefined, 1));
    } else {
      const i = this.adrcVehicle;
      const v = this.vehicles[i];
      if (v) lg.append(chip(v.controller, vehicleColor(v.controller, i)));
      for (const s of series) lg.append(keyItem(s.label, s.color, s.dash, s.width ?? 1.5));
    }
    return lg;
  }

  fit() {
    for (const p of this.plots) {
      const w = p.body.clientWidth;
      const h = p.body.clientHeight;
      if (w > 0 && h > 40 && (w !== p.u.width || h !== p.u.height)) p.u.setSize({ width: w, height: h });
    }
  }

  xRange() {
    const b = this.buffers[0];
    const tEnd = b && b.length ? b.lastT() : 0;
    const t1 = Math.max(tEnd, this.windowS);
    return [t1 - this.windowS, t1];
  }

  /** Once per animation frame. */
  render() {
    if (!this.dirty || !this.buffers.length) return;
    this.dirty = false;
    const b0 = this.buffers[0];
    const tEnd = b0.lastT();
    const i0 = b0.firstIndexFrom(Math.max(tEnd, this.windowS) - this.windowS - this.samplePeriod);
    const n = b0.end - i0;
    const t = b0.column('t', i0);
    for (const p of this.plots) {
      const cols = p.series.map((s) => this.alignedColumn(s.veh, s.col, n));
      const any = cols.some((c) => c && hasFinite(c));
      p.empty.hidden = any;
      p.hasData = any && n > 1;
      this.updateNote(p, cols);
      p.ext = yRanges(p.def.scales.map(([k]) => k), p.series, cols);
      p.u.setData([t, ...cols.map((c) => c || new Float64Array(n).fill(NaN))]);
    }
  }

  /** A note in the plot when the selected vehicle has no TD / ESO (smc, pid, ...). */
  updateNote(p, cols) {
    const need = p.def.needs;
    let text = '';
    if (need && p.hasData) {
      const missing = p.series.every((s, k) => !need.cols.some((c) => s.col.endsWith(`_${c}`)) || !(cols[k] && hasFinite(cols[k])));
      const v = this.vehicles[this.adrcVehicle];
      if (missing && v) text = `${v.controller} has no ${need.what}: pick another vehicle above`;
    }
    if (p.note.textContent !== text) p.note.textContent = text;
    p.note.hidden = !text;
  }

  /** The last `n` samples of a vehicle's column, aligned to vehicle 0's time base. */
  alignedColumn(veh, col, n) {
    const b = this.buffers[veh];
    if (!b) return null;
    if (b.length >= n) return b.column(col, b.end - n);
    const out = new Float64Array(n).fill(NaN);
    out.set(b.column(col, b.start), n - b.length);
    return out;
  }

  /** Saves one plot as a PNG (title, curves and a legend on the page's background). */
  savePng(id) {
    const p = this.plots.find((q) => q.def.id === id);
    if (!p) return;
    const src = p.u.ctx.canvas;
    const dpr = src.width / p.u.width || 1;
    const legendH = 18 * dpr;
    const titleH = 22 * dpr;
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height + titleH + legendH;
    const g = c.getContext('2d');
    g.fillStyle = '#12161b';
    g.fillRect(0, 0, c.width, c.height);
    g.fillStyle = '#d7dde5';
    g.font = `${12 * dpr}px system-ui, sans-serif`;
    g.fillText(p.def.title, 8 * dpr, 15 * dpr);
    g.drawImage(src, 0, titleH);
    let x = 8 * dpr;
    g.font = `${10.5 * dpr}px system-ui, sans-serif`;
    // The same compact legend as on the page: vehicles and an axis key, or the signals.
    const entries = p.def.legend === 'axes'
      ? [...this.vehicles.map((v, i) => ({ label: v.controller, color: vehicleColor(v.controller, i) })),
        ...p.def.axes.map((a) => ({ label: SYM[a], color: '#d7dde5', dash: AXIS_DASH[a] })), { label: 'ref', color: REF_COLOR }]
      : p.series.map((s) => ({ label: s.label, color: s.color, dash: s.dash }));
    for (const e of entries) {
      g.strokeStyle = e.color;
      g.lineWidth = 2 * dpr;
      g.setLineDash((e.dash || []).map((d) => d * dpr));
      g.beginPath();
      g.moveTo(x, c.height - 9.5 * dpr);
      g.lineTo(x + 14 * dpr, c.height - 9.5 * dpr);
      g.stroke();
      g.fillStyle = '#d7dde5';
      g.fillText(e.label, x + 17 * dpr, c.height - 6 * dpr);
      x += (22 + g.measureText(e.label).width / dpr) * dpr;
    }
    g.setLineDash([]);
    const a = document.createElement('a');
    a.href = c.toDataURL('image/png');
    a.download = `quadlab-${id}.png`;
    document.body.append(a);
    a.click();
    a.remove();
  }

  /** Summary for tests and the console: samples per plot currently shown. */
  debug() {
    return {
      received: this.received,
      vehicles: this.vehicles.map((v) => v.controller),
      length: this.buffers.map((b) => b.length),
      plots: this.plots.map((p) => ({ id: p.def.id, hasData: p.hasData, points: p.u.data?.[0]?.length || 0 })),
    };
  }

  /** Max |value| of a column over the last `seconds` of vehicle `veh` (tests use it). */
  recentMaxAbs(veh, col, seconds) {
    const b = this.buffers[veh];
    if (!b || !b.length) return NaN;
    const i0 = b.firstIndexFrom(b.lastT() - seconds);
    let m = 0;
    for (const v of b.column(col, i0)) if (Number.isFinite(v)) m = Math.max(m, Math.abs(v));
    return m;
  }
}

function hasFinite(a) {
  for (let i = a.length - 1; i >= 0; i--) if (Number.isFinite(a[i])) return true;
  return false;
}

// Smallest y span per scale, so a settled signal reads as flat instead of magnified noise.
const MIN_SPAN = { m: 0.2, deg: 1, degs: 5, acc: 0.5, racc: 0.2 };

function padRange(min, max, minSpan) {
  if (min === null || max === null || !Number.isFinite(min) || !Number.isFinite(max)) return [-minSpan / 2, minSpan / 2];
  let span = max - min;
  const mid = (max + min) / 2;
  if (span < minSpan) { min = mid - minSpan / 2; max = mid + minSpan / 2; span = minSpan; }
  const d = span * 0.08;
  return [min - d, max + d];
}

/** min / max of the finite values of some columns (null, null when there are none). */
function extent(cols) {
  let lo = Infinity, hi = -Infinity;
  for (const c of cols) {
    if (!c) continue;
    for (let i = 0; i < c.length; i++) {
      const v = c[i];
      if (v < lo) lo = v;  // NaN compares false both ways
      if (v > hi) hi = v;
    }
  }
  return lo <= hi ? [lo, hi] : [null, null];
}

/**
 * The y range of each scale from the samples in view (every finite value, so a start-up
 * transient is never clipped), padded; on twin-axis plots the zeros are lined up when both
 * ranges contain zero.
 */
function yRanges(keys, series, cols) {
  const out = {};
  for (const k of keys) {
    const [lo, hi] = extent(series.map((s, j) => (s.scale === k ? cols[j] : null)));
    out[k] = padRange(lo, hi, MIN_SPAN[k] || 0.1);
  }
  if (keys.length === 2) alignZeros(out[keys[0]], out[keys[1]]);
  return out;
}

/** Widens two ranges that both contain 0 so that 0 sits at the same height on both. */
function alignZeros(a, b) {
  if (!(a[0] <= 0 && a[1] >= 0 && b[0] <= 0 && b[1] >= 0)) return;
  const fa = -a[0] / (a[1] - a[0]), fb = -b[0] / (b[1] - b[0]);  // zero's height from the bottom
  const f = Math.max(fa, fb), g = Math.max(1 - fa, 1 - fb);      // common below / above shares
  for (const r of [a, b]) {
    const s = Math.max(f > 0 ? -r[0] / f : 0, g > 0 ? r[1] / g : 0);
    r[0] = -f * s;
    r[1] = g * s;
  }
}

export { PLOTS, COLUMNS, DEG_COLUMNS, AXIS_STROKE, TICK_STROKE, axisOpts, timeAxisOpts, padRange, yRanges, alignZeros, MIN_SPAN, DASH_REF, DASH_CMP, AXIS_DASH, lineKey };

// Live plots (uPlot). Frames' `samples` go into one SeriesBuffer per vehicle; `render()` is
// called once per animation frame and calls `setData` on each plot only if new samples came.
import uPlot from 'uplot';
import { SeriesBuffer } from './series_buffer.js';
import { AXIS_COLOR, INPUT_COLOR } from './colors.js';
import { RAD2DEG } from './units.js';

const AXES3 = ['roll', 'pitch', 'yaw'];
const RATE_OF = { roll: 'p', pitch: 'q', yaw: 'r' };
const SYM = { roll: 'φ', pitch: 'θ', yaw: 'ψ', x: 'x', y: 'y', z: 'z' };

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

function axisOpts(scale, label, side = 3) {
  return {
    scale, label, side, size: 46, labelSize: 14, labelFont: '11px system-ui', font: '10px ui-monospace, monospace',
    stroke: '#8a95a3', grid: { show: side === 3, stroke: '#222931', width: 1 }, ticks: { stroke: '#2a313b', width: 1 },
  };
}

/**
 * Plot definitions. `series(ctx)` lists `{label, col, veh, color, dash, scale, width}`; `veh`
 * is a vehicle index. `ctx`: {vehicles: [{controller}], axis, adrcVehicle}.
 */
const PLOTS = [
  {
    id: 'position', title: 'Position vs reference', refHint: true, scales: [['m', 'm']],
    series: ({ vehicles }) => [
      ...['x', 'y', 'z'].map((a) => ({ label: `${a} ref`, col: `${a}_ref`, veh: 0, color: AXIS_COLOR[a], dash: DASH_REF, width: 1, scale: 'm', ref: true })),
      ...vehicles.flatMap((v, i) => ['x', 'y', 'z'].map((a) => ({
        label: vehicles.length > 1 ? `${a} ${v.controller}` : a, col: a, veh: i, color: AXIS_COLOR[a],
        dash: i ? DASH_CMP : undefined, scale: 'm' }))),
    ],
  },
  {
    id: 'attitude', title: 'Attitude vs reference', refHint: true, scales: [['deg', 'angle °']],
    series: ({ vehicles }) => [
      ...AXES3.map((a) => ({ label: `${SYM[a]} ref`, col: `${a}_ref`, veh: 0, color: AXIS_COLOR[a], dash: DASH_REF, width: 1, scale: 'deg', ref: true })),
      ...vehicles.flatMap((v, i) => AXES3.map((a) => ({
        label: vehicles.length > 1 ? `${SYM[a]} ${v.controller}` : SYM[a], col: a, veh: i, color: AXIS_COLOR[a],
        dash: i ? DASH_CMP : undefined, scale: 'deg' }))),
    ],
  },
  {
    id: 'inputs', title: 'Control inputs U1..U4', perVehicle: true, scales: [['acc', 'U1 m/s²'], ['racc', 'U2..4 rad/s²']],
    // One vehicle at a time (the selected one): SMC's chattering would hide everything else.
    series: ({ adrcVehicle: i }) => ['u1', 'u2', 'u3', 'u4'].map((u) => ({
      label: u.toUpperCase(), col: u, veh: i, color: INPUT_COLOR[u], scale: u === 'u1' ? 'acc' : 'racc', width: 1.25 })),
  },
  {
    id: 'td', title: 'TD: reference, x1, x2 (Fig. 7–8)', scales: [['deg', 'angle °'], ['degs', 'rate °/s']], adrc: true,
    series: ({ axis, adrcVehicle: i }) => [
      { label: `${SYM[axis]} ref`, col: `${axis}_ref`, veh: i, color: '#8a95a3', dash: DASH_REF, width: 1, scale: 'deg' },
      { label: 'x1', col: `${axis}_td_x1`, veh: i, color: '#4fb3ff', scale: 'deg' },
      { label: 'x2', col: `${axis}_td_x2`, veh: i, color: '#ff9f43', scale: 'degs' },
    ],
  },
  {
    id: 'eso', title: 'ESO: z1 vs angle, z2 vs rate (Fig. 9)', scales: [['deg', 'angle °'], ['degs', 'rate °/s']], adrc: true,
    series: ({ axis, adrcVehicle: i }) => [
      { label: SYM[axis], col: axis, veh: i, color: '#d7dde5', width: 1.25, scale: 'deg' },
      { label: 'z1', col: `${axis}_eso_z1`, veh: i, color: '#4fb3ff', dash: DASH_REF, scale: 'deg' },
      { label: `d${SYM[axis]}/dt`, col: RATE_OF[axis], veh: i, color: '#8a95a3', width: 1.25, scale: 'degs' },
      { label: 'z2', col: `${axis}_eso_z2`, veh: i, color: '#ff9f43', dash: DASH_REF, scale: 'degs' },
    ],
  },
  {
    id: 'z3', title: 'ESO z3 vs total disturbance (Fig. 10)', scales: [['racc', 'rad/s²']], adrc: true,
    series: ({ axis, adrcVehicle: i }) => [
      { label: 'total f', col: `${axis}_f_true`, veh: i, color: '#8a95a3', width: 1.25, scale: 'racc' },
      { label: 'z3', col: `${axis}_eso_z3`, veh: i, color: '#4fb3ff', scale: 'racc' },
      { label: `d ${SYM[axis]}`, col: `dist_${axis}`, veh: i, color: '#ff5d5d', width: 1, scale: 'racc' },
    ],
  },
];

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
    for (const p of this.plots) { p.u.destroy(); this.resizeObs.unobserve(p.el); }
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
      title.append(name);
      if (def.refHint) {
        const hint = document.createElement('span');
        hint.className = 'hint';
        hint.textContent = '- - reference';
        title.append(hint);
      }
      title.append(png);
      const body = document.createElement('div');
      body.className = 'plot-body';
      const empty = document.createElement('div');
      empty.className = 'plot-empty';
      empty.textContent = 'waiting for data…';
      el.append(title, body, empty);
      this.container.append(el);

      const series = this.vehicles.length ? def.series(ctx) : [];
      const scales = { x: { time: false, range: () => this.xRange() } };
      const axes = [{ ...axisOpts('x', null, 2), size: 22, grid: { show: true, stroke: '#222931', width: 1 } }];
      def.scales.forEach(([key, label], k) => {
        scales[key] = { auto: true, range: (u, min, max) => padRange(min, max, MIN_SPAN[key] || 0.1) };
        axes.push(axisOpts(key, label, k === 0 ? 3 : 1));
      });
      const opts = {
        width: 300, height: 150, pxAlign: false,
        cursor: { drag: { x: false, y: false }, points: { show: false } },
        legend: { show: true, live: false },
        scales, axes,
        series: [{}, ...series.map((s) => ({
          label: s.label, stroke: s.color, width: s.width ?? 1.5, dash: s.dash, scale: s.scale, spanGaps: false,
          points: { show: false },
        }))],
      };
      const u = new uPlot(opts, [[], ...series.map(() => [])], body);
      // References are drawn dashed and named in the title; their legend entries would crowd it.
      const rows = u.root.querySelectorAll('.u-legend .u-series');
      const off = rows.length > series.length ? 1 : 0;  // a row for the x series, if uPlot made one
      series.forEach((s, k) => { if (s.ref && rows[k + off]) rows[k + off].style.display = 'none'; });
      this.plots.push({ def, u, series, el, body, empty, hasData: false });
      this.resizeObs.observe(body);
    }
    this.fit();
    this.dirty = true;
  }

  fit() {
    for (const p of this.plots) {
      const w = p.body.clientWidth;
      const legend = p.u.root.querySelector('.u-legend');
      const h = p.body.clientHeight - (legend ? legend.offsetHeight : 0);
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
      if (!any && p.def.adrc) p.empty.textContent = 'no ADRC signals for this vehicle';
      p.hasData = any && n > 1;
      p.u.setData([t, ...cols.map((c) => c || new Float64Array(n).fill(NaN))]);
    }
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
    for (const s of p.series) {
      g.fillStyle = s.color;
      g.fillRect(x, c.height - 11 * dpr, 12 * dpr, 3 * dpr);
      g.fillStyle = '#d7dde5';
      g.fillText(s.label, x + 15 * dpr, c.height - 6 * dpr);
      x += (20 + g.measureText(s.label).width / dpr) * dpr;
    }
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

export { PLOTS, COLUMNS, DEG_COLUMNS, axisOpts, padRange, MIN_SPAN, DASH_REF, DASH_CMP };

// Browser tests of the Analysis panel and "Tune by bandwidth" (issue 16 §4, §6): dragging a gain
// moves the poles and changes the margins table (and what is drawn is the newest answer, never an
// older one), colours follow the vehicles, and a bandwidth slider sets the underlying gains in
// one change that one Undo restores. Each check opens the page on its own session.
//
//   node tests/browser/analysis.mjs --quadlab build/quadlab --web-root web --artifacts build/artifacts [--only REGEX] [--headed]
//
// Prints one line per check and a closing `N passed, M failed`; exits non-zero on failure.
import path from 'node:path';
import { startSuite, api, until, assert, sleep } from './harness.mjs';

const suite = await startSuite({ name: 'browser analysis tests', log: 'browser-analysis-server.log', watchdogS: 420 });
const { ARTIFACTS, check, port, base, browser, finish } = suite;

const paramValue = async (s, key) => (await api(port, 'GET', `/api/sessions/${s}/params`)).find((p) => p.key === key).value;
const history = async (s) => api(port, 'GET', `/api/sessions/${s}/params/history`);

async function session(id, spec = {}) {
  const r = await api(port, 'POST', '/api/sessions', { id, ...spec }, { raw: true });
  assert(r.status === 201 || r.status === 409, `POST /api/sessions ${id} -> ${r.status} ${JSON.stringify(r.data)}`);
  return id;
}

async function openPage(sessionId, { width = 1440, height = 900 } = {}) {
  const context = await browser.newContext({ viewport: { width, height } });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error' && !/Failed to load resource/.test(m.text())) errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  const q = (fn, arg) => page.evaluate(fn, arg);
  await page.goto(`${base}/?session=${sessionId}`, { waitUntil: 'load' });
  await until('the page to go live', () => q(() => window.quadlab?.connection === 'live'), 10000);
  await until('frames', () => q(() => window.quadlab.frames >= 5), 10000);
  return { page, q, errors, close: () => context.close(), shot: (n) => page.screenshot({ path: path.join(ARTIFACTS, n) }) };
}

/** Drags a range input by `frac` of its travel with the mouse (pointer events, as a user does),
 *  in `steps` moves. (A drag of several moves is one change only while its moves come within
 *  the history's 1 s merge window, which a loaded 2-core machine does not promise: the checks
 *  that count changes drag in one move.) */
async function drag(page, selector, frac, steps = 6) {
  const h = await page.locator(selector).boundingBox();
  assert(h, `${selector} is not visible`);
  const dx = frac * (h.width - 16);
  const pos = await page.$eval(selector, (e) => (Number(e.value) - Number(e.min)) / (Number(e.max) - Number(e.min)));
  const x0 = h.x + 8 + pos * (h.width - 16), y = h.y + h.height / 2;
  await page.mouse.move(x0, y);
  await page.mouse.down();
  for (let i = 1; i <= steps; i++) { await page.mouse.move(x0 + (dx * i) / steps, y); await sleep(60); }
  await page.mouse.up();
}

/** What the panel shows: its drawn sequence number, the poles per vehicle, the table's rows. */
const shown = (q) => q(() => {
  const a = window.quadlab.analysis;
  const rows = {};
  for (const tr of document.querySelectorAll('#an-margins tr[data-axis]')) {
    rows[`${tr.dataset.controller}#${tr.dataset.vehicle}.${tr.dataset.axis}`] = [...tr.querySelectorAll('td[data-k]')].map((td) => td.textContent).join(' ');
  }
  return {
    seq: a.drawnSeq,
    state: document.querySelector('#analysis').dataset.state,
    poles: (a.result?.vehicles || []).map((v) => ({ controller: v.controller, color: v.color, s: v.data.poles.filter((p) => p.re !== null).map((p) => [p.re, p.im]) })),
    crossover: Object.fromEntries((a.result?.vehicles || []).map((v) => [v.controller, v.data.loops.roll?.crossover])),
    rows,
    swatches: [...document.querySelectorAll('#an-margins tr.an-veh .swatch')].map((s) => getComputedStyle(s).backgroundColor),
    metricSwatches: [...document.querySelectorAll('#metrics .swatch')].map((s) => getComputedStyle(s).backgroundColor),
    bode: document.querySelectorAll('#an-mag canvas, #an-phase canvas').length,
    poleNote: document.querySelector('#an-pnote').textContent,
  };
});

/**
 * What the Bode plots and the pole map paint (issue 16 §6), read from their canvases:
 *  - per vehicle with a gain margin, its marks on the magnitude plot (at the phase crossover: a
 *    dashed line and a bar from 0 dB down to −GM), and per vehicle with a phase margin, its
 *    marks on the phase plot (at the gain crossover: a dashed line and a bar from −180° to the
 *    phase there), as the rows drawMarkers painted (the plot redrawn without it for comparison),
 *    and the labels drawn ("GM … dB", "PM …°"), caught by redrawing once with fillText observed;
 *  - on the pole map, the fraction of sample points in the left half-plane painted the stable
 *    region's green tint and in the right half the unstable one's red tint.
 * Vehicles whose crossovers lie within 8 px of another's are left out (their marks overlap).
 */
const paintedMarks = (q) => q(async () => {
  const a = window.quadlab.analysis;
  const [mag, phase] = a.bode;
  // The marks are what drawMarkers adds: each plot as drawn, then redrawn without it; a row
  // of the 5 px wide column around X is marked where the two differ.
  const frame = () => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
  const snap = (u) => u.ctx.getImageData(0, 0, u.ctx.canvas.width, u.ctx.canvas.height);
  const drawn = new Map([[mag, snap(mag)], [phase, snap(phase)]]);
  const own = a.drawMarkers;
  a.drawMarkers = () => {};
  mag.redraw(false, false);
  phase.redraw(false, false);
  await frame();
  const bare = new Map([[mag, snap(mag)], [phase, snap(phase)]]);
  a.drawMarkers = own;
  // (rows with at least `cols` differing pixels: the 1 px dashed line differs in one or two
  // columns, the 3 px bar in three or more)
  const rows = (u, X, lo, hi, cols) => {
    const A = drawn.get(u), B = bare.get(u);
    let hit = 0;
    for (let y = lo; y <= hi; y++) {
      let n = 0;
      for (let x = X - 2; x <= X + 2; x++) {
        const k = (y * A.width + x) * 4;
        if (Math.abs(A.data[k] - B.data[k]) + Math.abs(A.data[k + 1] - B.data[k + 1]) + Math.abs(A.data[k + 2] - B.data[k + 2]) + Math.abs(A.data[k + 3] - B.data[k + 3]) > 24) n++;
      }
      if (n >= cols) hit++;
    }
    return hit / (hi - lo + 1);
  };
  // line: the dashed line at the crossover over the plot's height (4 px on, 3 off: 4/7 of the
  // rows); painted: the 3 px bar (all of its rows; null when shorter than 5 px: the magnitude
  // scale spans hundreds of dB, so a 12 dB bar is 3 px tall).
  const bar = (u, x, y0, y1) => {
    const X = Math.round(u.valToPos(x, 'x', true));
    const top = Math.round(u.bbox.top), bottom = Math.round(u.bbox.top + u.bbox.height) - 1;
    const lo = Math.round(Math.min(u.valToPos(y0, 'y', true), u.valToPos(y1, 'y', true))) + 2;
    const hi = Math.round(Math.max(u.valToPos(y0, 'y', true), u.valToPos(y1, 'y', true))) - 2;
    return { line: rows(u, X, top, bottom, 1), painted: hi - lo < 4 ? null : rows(u, X, lo, hi, 3) };
  };
  const bars = [];
  for (const v of a.result.vehicles) {
    const src = v.data.loops[a.loop];
    if (!src) continue;
    const others = a.result.vehicles.filter((w) => w !== v).map((w) => w.data.loops[a.loop]).filter(Boolean);
    const apart = (key) => others.every((o) => !(o[key] > 0) || Math.abs(mag.valToPos(o[key], 'x', true) - mag.valToPos(src[key], 'x', true)) > 8);
    if (src.phase_crossover > 0 && src.gain_margin_db !== null && apart('phase_crossover'))
      bars.push({ v: v.controller, kind: 'GM', margin: src.gain_margin_db, ...bar(mag, src.phase_crossover, 0, -src.gain_margin_db) });
    if (src.crossover > 0 && src.phase_margin_deg !== null && apart('crossover')) {
      // The phase at the crossover, interpolated on log ω as the panel does.
      const i = src.w.findIndex((w) => w >= src.crossover);
      const f = (Math.log(src.crossover) - Math.log(src.w[i - 1])) / (Math.log(src.w[i]) - Math.log(src.w[i - 1]));
      const ph = src.phase_deg[i - 1] + f * (src.phase_deg[i] - src.phase_deg[i - 1]);
      bars.push({ v: v.controller, kind: 'PM', margin: src.phase_margin_deg, ...bar(phase, src.crossover, ph - src.phase_margin_deg, ph) });
    }
  }
  const texts = [];
  for (const u of [mag, phase]) {
    const ctx = u.ctx;
    ctx.fillText = function (t, ...rest) { texts.push(String(t)); return CanvasRenderingContext2D.prototype.fillText.call(this, t, ...rest); };
    u.redraw(false, false);
  }
  await frame();
  for (const u of [mag, phase]) delete u.ctx.fillText;
  // The pole map's half-planes (the canvas is in device pixels; the map in CSS pixels).
  const cv = document.getElementById('an-poles');
  const W = cv.clientWidth, H = cv.clientHeight, k = cv.width / W, pad = 28;
  const img = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
  const px = (x, y) => { const i = (Math.round(y * k) * cv.width + Math.round(x * k)) * 4; return [img[i], img[i + 1], img[i + 2], img[i + 3]]; };
  // Sample points clear of the poles' crosses (7 px): what is left is the tint, or a grid line
  // or tick label on it (a sixth of the points in the two-vehicle check).
  const poles = a.poles().map(({ p }) => [a.map.X(p.re), a.map.Y(p.im)]);
  const clear = (x, y) => poles.every(([X, Y]) => Math.hypot(X - x, Y - y) > 7);
  let green = 0, red = 0, nl = 0, nr = 0;
  for (let iy = 1; iy < 12; iy++) {
    for (let ix = 1; ix < 12; ix++) {
      const y = pad + ((H - 2 * pad) * (iy + 0.37)) / 12.5;
      const xl = pad + ((W / 2 - pad) * (ix + 0.41)) / 12.5, xr = W / 2 + ((W / 2 - pad) * (ix + 0.41)) / 12.5;
      const l = px(xl, y), r = px(xr, y);
      if (clear(xl, y)) { nl++; if (l[3] >= 15 && l[3] <= 40 && l[1] > l[0] + 60 && l[1] > l[2]) green++; }
      if (clear(xr, y)) { nr++; if (r[3] >= 8 && r[3] <= 25 && r[0] > r[1] + 60) red++; }
    }
  }
  return { bars, texts, stable: nl > 40 ? green / nl : null, unstable: nr > 40 ? red / nr : null };
});

/** The marks of `kinds` ('GM', 'PM') drawn for each of `vehicles`, labelled with their values;
 *  both half-planes of the pole map tinted. */
function assertMarks(m, kinds, vehicles) {
  for (const k of kinds) {
    for (const v of vehicles) assert(m.bars.some((b) => b.kind === k && b.v === v), `no ${k} bar measured for ${v}: ${JSON.stringify(m.bars)}`);
  }
  // The dashed line (4 px on, 3 off) paints 4/7 of the rows; the bar all of its own.
  const faint = m.bars.filter((b) => !(b.line >= 0.45 && (b.painted === null || b.painted >= 0.85)));
  assert(faint.length === 0, `margin bars not drawn: ${JSON.stringify(faint)}`);
  for (const b of m.bars) {
    const unit = b.kind === 'GM' ? ' dB' : '°';
    const label = m.texts.find((t) => t.startsWith(`${b.kind} `) && t.endsWith(unit) && Math.abs(Number(t.slice(3, -unit.length)) - b.margin) <= 0.01 * Math.abs(b.margin) + 0.01);
    assert(label, `no "${b.kind} ${b.margin.toFixed(2)}${unit}" label for ${b.v}: ${m.texts.filter((t) => /^(GM|PM) /.test(t)).join(', ')}`);
  }
  // (Grid lines and labels cover some points: 83 % measured with two vehicles; 0 without the tint.)
  assert(m.stable > 0.6, `the stable half of the pole map is not shaded: ${(100 * m.stable).toFixed(0)} % of points`);
  assert(m.unstable > 0.6, `the unstable half is not tinted: ${(100 * m.unstable).toFixed(0)} % of points`);
}

/** Largest relative move of any pole between two pole lists of the same length (sorted by |z|). */
function poleShift(a, b) {
  if (a.length !== b.length) return Infinity;
  let m = 0;
  for (let i = 0; i < a.length; i++) {
    const d = Math.hypot(a[i][0] - b[i][0], a[i][1] - b[i][1]) / Math.max(1e-3, Math.hypot(a[i][0], a[i][1]));
    m = Math.max(m, d);
  }
  return m;
}

// --- 1. the Analysis panel follows a dragged gain ------------------------------------------------
await check('analysis: dragging the LADRC roll wc slider moves the poles and changes the margins table; colours per vehicle; Bode plots with margins', async () => {
  const s = await session('an-drag', { controllers: ['pid-adrc', 'ladrc'] });
  const { page, q, errors, close, shot } = await openPage(s);
  try {
    await page.click('#btn-view-analysis');
    await until('a first analysis', async () => (await shown(q)).state === 'ready', 15000);
    const before = await shown(q);
    assert(before.poles.length === 2 && before.poles.every((v) => v.s.length > 20), `poles: ${JSON.stringify(before.poles.map((v) => v.s.length))}`);
    assert(before.bode === 2, `Bode canvases: ${before.bode}`);
    assert(/hover a pole/.test(before.poleNote), before.poleNote);
    // Colours: the table's vehicle swatches are the metrics table's (the live plots' colours).
    assert(before.swatches.length === 2 && before.swatches.join() === before.metricSwatches.slice(0, 2).join(),
      `swatches ${before.swatches} vs metrics ${before.metricSwatches}`);
    assert(before.poles[0].color !== before.poles[1].color, 'one colour per vehicle');
    // Hover details of a pole.
    const pt = await q(() => { const a = window.quadlab.analysis; const p = a.poles()[5].p; return [a.map.X(p.re), a.map.Y(p.im)]; });
    const cv = await page.locator('#an-poles').boundingBox();
    await page.mouse.move(cv.x + pt[0], cv.y + pt[1]);
    await until('the pole tooltip', () => q(() => !document.querySelector('#an-tip').hidden && /ωn = .* ζ = /.test(document.querySelector('#an-tip').textContent)), 3000);

    await page.click('#tab-gains');
    await q(() => { const e = document.querySelector('#gains-list .param[data-key="ladrc.roll.wc"]'); e.closest('details').open = true; e.scrollIntoView({ block: 'center' }); });
    const wc0 = await paramValue(s, 'ladrc.roll.wc');
    await drag(page, '#gains-list .param[data-key="ladrc.roll.wc"] input[type="range"]', 0.1);
    await until('wc changed on the server', async () => (await paramValue(s, 'ladrc.roll.wc')) > wc0 * 1.1, 5000);
    // The newest answer is drawn: it equals a fresh analysis at the final value.
    const direct = async () => (await api(port, 'POST', '/api/analyze', { session: s, controller: 'ladrc', axes: ['roll'] })).vehicles[0].loops.roll.crossover;
    const after = await until('the panel redrawn at the final gain', async () => {
      const now = await shown(q);
      const want = await direct();
      return now.seq > before.seq && Math.abs(now.crossover.ladrc - want) < 1e-9 * want ? now : null;
    }, 15000);
    const ladrc = (x) => x.poles.find((v) => v.controller === 'ladrc').s;
    const adrc = (x) => x.poles.find((v) => v.controller === 'pid-adrc').s;
    assert(poleShift(ladrc(before), ladrc(after)) > 0.05, `the LADRC poles did not move: ${poleShift(ladrc(before), ladrc(after))}`);
    assert(poleShift(adrc(before), adrc(after)) < 1e-9, 'the pid-adrc poles moved although its gains did not');
    assert(after.rows['ladrc#1.roll'] !== before.rows['ladrc#1.roll'], `LADRC roll row unchanged: ${after.rows['ladrc#1.roll']}`);
    assert(after.rows['pid-adrc#0.roll'] === before.rows['pid-adrc#0.roll'], 'the pid-adrc row changed');
    assert(after.crossover.ladrc > before.crossover.ladrc, `crossover ${before.crossover.ladrc} -> ${after.crossover.ladrc}`);
    // The margins marked on the Bode plots (the two vehicles' roll phase crossovers, 56 and
    // 58 rad/s, share one pixel column: their GM bars are checked in the one-vehicle check below),
    // the stable region shaded on the pole map.
    assertMarks(await paintedMarks(q), ['PM'], ['pid-adrc', 'ladrc']);
    await shot('analysis-drag.png');
    assert(!errors.length, `console errors: ${errors.join(' | ')}`);
  } finally { await close(); }
});

await check('analysis: a slow answer is never drawn over a newer one (a held answer, then a newer gain; a Load while a request is held)', async () => {
  const s = await session('an-stale', { controllers: ['pid-adrc', 'ladrc'] });
  const { page, q, errors, close } = await openPage(s);
  try {
    await page.click('#btn-view-analysis');
    await until('a first analysis', async () => (await shown(q)).state === 'ready', 15000);
    // The next analysis request is held: the server answers, the page sees it 2.5 s later.
    let hold = 0;
    await page.route('**/api/analyze', async (route) => {
      if (hold <= 0) return route.continue();
      hold--;
      const resp = await route.fetch();
      await sleep(2500);
      try { await route.fulfill({ response: resp }); } catch { /* the page aborted it */ }
    });
    const crossover = async () => (await api(port, 'POST', '/api/analyze', { session: s, controller: 'ladrc', axes: ['roll'] })).vehicles[0].loops.roll.crossover;
    hold = 2;  // both requests of the run (one per controller)
    await api(port, 'PATCH', `/api/sessions/${s}/params`, { 'ladrc.roll.wc': 9 });
    await until('a run in flight', () => q(() => window.quadlab.analysis.inflight), 5000);
    const old = await crossover();
    await api(port, 'PATCH', `/api/sessions/${s}/params`, { 'ladrc.roll.wc': 14 });  // newer, answered at once
    const want = await crossover();
    assert(Math.abs(want - old) > 0.05 * old, `wc 9 and 14 give the same crossover ${old}`);
    await until('the newest answer drawn', async () => Math.abs((await shown(q)).crossover.ladrc - want) < 1e-9 * want, 15000);
    await sleep(3500);  // past the held answer
    const late = await shown(q);
    assert(Math.abs(late.crossover.ladrc - want) < 1e-9 * want, `the held answer (crossover ${old}) was drawn over the newer one (${want}): ${late.crossover.ladrc}`);

    // A Load while a request is held: the answer for the replaced vehicles is never drawn.
    hold = 2;
    await api(port, 'PATCH', `/api/sessions/${s}/params`, { 'ladrc.roll.wc': 10 });
    await until('a run in flight', () => q(() => window.quadlab.analysis.inflight), 5000);
    await api(port, 'POST', `/api/sessions/${s}/control`, { action: 'load', controllers: ['pid'] });
    const fin = await until('the panel on the new vehicles', async () => {
      const now = await shown(q);
      return now.poles.length === 1 && now.poles[0].controller === 'pid' ? now : null;
    }, 15000);
    await sleep(3000);  // past the held answer
    const after = await shown(q);
    assert(after.poles.length === 1 && after.poles[0].controller === 'pid', `an old answer was drawn: ${after.poles.map((v) => v.controller)}`);
    assert(after.seq >= fin.seq, `drawn seq went back ${fin.seq} -> ${after.seq}`);
    assert(Object.keys(after.rows).every((k) => k.startsWith('pid#0.')), `rows: ${Object.keys(after.rows)}`);
    assert(!errors.length, `console errors: ${errors.join(' | ')}`);
  } finally { await close(); }
});

// --- 2. Tune by bandwidth -------------------------------------------------------------------------
await check('bandwidth: the ADRC roll ωo slider sets β1..β3 in ONE change (β1 = 3ωo, k1 untouched) and one Undo restores them', async () => {
  const s = await session('bw-undo', { controllers: ['pid-adrc'] });
  const { page, q, errors, close } = await openPage(s);
  try {
    await page.click('#tab-gains');
    await page.click('#btn-gains-bw');
    await until('the bandwidths shown', () => q(() => document.querySelector('#bw-roll-wo + input.val')?.value === '10'), 5000);
    assert(await q(() => document.querySelector('#gains-list').hidden), 'the gain list stays shown in bandwidth mode');
    const keys = ['adrc.roll.beta1', 'adrc.roll.beta2', 'adrc.roll.beta3', 'adrc.roll.k1', 'adrc.roll.k2', 'adrc.roll.b0'];
    const read = async () => Object.fromEntries(await Promise.all(keys.map(async (k) => [k, await paramValue(s, k)])));
    const g0 = await read();
    const n0 = (await history(s)).changes.length;
    await drag(page, '#bw-roll-wo', 0.1, 1);
    await until('beta1 changed on the server', async () => (await paramValue(s, 'adrc.roll.beta1')) !== g0['adrc.roll.beta1'], 5000);
    await sleep(400);
    const g1 = await read();
    const wo = Number(await q(() => document.querySelector('#bw-roll-wo + input.val').value));
    assert(Math.abs(g1['adrc.roll.beta1'] - 3 * wo) < 1e-9 * wo, `beta1 ${g1['adrc.roll.beta1']} for wo ${wo}`);
    for (const k of ['adrc.roll.beta2', 'adrc.roll.beta3']) assert(g1[k] !== g0[k], `${k} unchanged`);
    for (const k of ['adrc.roll.k1', 'adrc.roll.k2', 'adrc.roll.b0']) assert(g1[k] === g0[k], `${k} changed ${g0[k]} -> ${g1[k]}`);
    const h1 = await history(s);
    assert(h1.changes.length === n0 + 1, `${h1.changes.length - n0} changes for one slider move`);
    const rec = h1.changes.at(-1);
    assert(rec.source === 'page' && ['adrc.roll.beta1', 'adrc.roll.beta2', 'adrc.roll.beta3'].every((k) => k in rec.changes),
      `the change: ${JSON.stringify(rec).slice(0, 300)}`);
    // One Undo in the Tune tab restores all three.
    await page.click('#tab-tune');
    await until('Undo enabled', () => q(() => !document.querySelector('#wb-undo').disabled), 5000);
    await page.click('#wb-undo');
    await until('the gains restored', async () => JSON.stringify(await read()) === JSON.stringify(g0), 5000);
    // The sliders follow (the params event).
    await page.click('#tab-gains');
    await until('the ωo box back at 10', () => q(() => document.querySelector('#bw-roll-wo + input.val').value === '10'), 5000);
    // A typed ωc on pitch: k1, k2 in one change, beta untouched.
    const id1 = (await history(s)).changes.at(-1).id;  // (the undone record is dropped by the next change)
    await page.fill('#bw-pitch-wc + input.val', '7');
    await page.press('#bw-pitch-wc + input.val', 'Enter');
    await until('k2 on the server', async () => Math.abs((await paramValue(s, 'adrc.pitch.k2')) - 14 * (await paramValue(s, 'adrc.pitch.delta_c')) ** (1 - (await paramValue(s, 'adrc.pitch.alpha4')))) < 1e-6, 5000);
    const fresh = (await history(s)).changes.filter((c) => c.id > id1);
    assert(fresh.length === 1 && Object.keys(fresh[0].changes).sort().join() === 'adrc.pitch.k1,adrc.pitch.k2',
      `typed wc: ${JSON.stringify(fresh).slice(0, 300)}`);
    // Bad input says so and sends nothing.
    await page.fill('#bw-pitch-wo + input.val', 'abc');
    await page.press('#bw-pitch-wo + input.val', 'Enter');
    await until('the error toast', () => q(() => !document.querySelector('#toast').hidden && /ωo must be a number/.test(document.querySelector('#toast').textContent)), 3000);
    assert((await history(s)).changes.filter((c) => c.id > id1).length === 1, 'a bad ωo was sent');
    assert(!errors.length, `console errors: ${errors.join(' | ')}`);
  } finally { await close(); }
});

await check('bandwidth: LADRC ωc slider sets ladrc.roll.wc in one change; the Analysis panel follows it and a new set point', async () => {
  const s = await session('bw-ladrc', { controllers: ['ladrc'] });
  const { page, q, errors, close, shot } = await openPage(s);
  try {
    await page.click('#btn-view-analysis');
    await until('a first analysis', async () => (await shown(q)).state === 'ready', 15000);
    const before = await shown(q);
    await page.click('#tab-gains');
    await page.click('#btn-gains-bw');
    assert(await q(() => document.querySelector('#bw-controller').value) === 'ladrc', 'LADRC not pre-selected for a LADRC session');
    await until('the bandwidths shown', () => q(() => document.querySelector('#bw-roll-wc + input.val')?.value === '6'), 5000);
    const n0 = (await history(s)).changes.length;
    await drag(page, '#bw-roll-wc', 0.1, 1);
    await until('wc changed', async () => (await paramValue(s, 'ladrc.roll.wc')) > 6.5, 5000);
    await sleep(400);
    const wc = Number(await q(() => document.querySelector('#bw-roll-wc + input.val').value));
    assert((await paramValue(s, 'ladrc.roll.wc')) === wc, 'the slider value is not the gain');
    const hl = await history(s);
    assert(hl.changes.length === n0 + 1, `${hl.changes.length - n0} changes for one slider move: ${JSON.stringify(hl.changes.slice(n0)).slice(0, 600)}`);
    await until('the analysis redrawn', async () => {
      const now = await shown(q);
      return now.seq > before.seq && now.rows['ladrc#0.roll'] !== before.rows['ladrc#0.roll'] && poleShift(now.poles[0].s, before.poles[0].s) > 0.01;
    }, 15000);
    // A new set point is a new operating point: the panel recomputes at it.
    await api(port, 'POST', `/api/sessions/${s}/reference`, { x: 1, yaw: 0.3 });
    await until('the analysis at the new set point', () => q(() => {
      const op = window.quadlab.analysis.result?.vehicles[0]?.data.operating_point.reference;
      return op && Math.abs(op.x - 1) < 1e-9 && Math.abs(op.yaw - 0.3) < 1e-9;
    }), 15000);
    // One vehicle: both margins marked on the roll loop's Bode plots, the stable region shaded.
    assertMarks(await paintedMarks(q), ['GM', 'PM'], ['ladrc']);
    await shot('bandwidth-ladrc.png');
    assert(!errors.length, `console errors: ${errors.join(' | ')}`);
  } finally { await close(); }
});

await finish(0);

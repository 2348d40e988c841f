// Browser tests of what got in a new user's way on the dashboard (issue 14): typed values,
// telling vehicles apart, autoscale, layout, offline/restart, disturbances, sliders, first view,
// the Paper view's Monte Carlo. Each check opens the page on its own session, so they do not
// disturb each other; the checks on the `default` session come last.
//
//   node tests/browser/ux.mjs --quadlab build/quadlab --web-root web --artifacts build/artifacts [--only REGEX] [--headed]
//
// Prints one line per check and a closing `N passed, M failed`; exits non-zero on failure.
import { execFile } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { startSuite, api, until, assert, sleep } from './harness.mjs';

const suite = await startSuite({ name: 'browser ux tests', log: 'browser-ux-server.log', watchdogS: 600 });
const { env, ARTIFACTS, check, port, base, browser, finish } = suite;

const params = async (s) => api(port, 'GET', `/api/sessions/${s}/params`);
const paramValue = async (s, key) => (await params(s)).find((p) => p.key === key).value;

/** A session of its own for a check (created if missing). */
async function session(id, spec = {}) {
  const r = await api(port, 'POST', '/api/sessions', { id, ...spec }, { raw: true });
  assert(r.status === 201 || r.status === 409, `POST /api/sessions ${id} -> ${r.status} ${JSON.stringify(r.data)}`);
  return id;
}

/** A page on `session`, live, with its console errors collected. */
async function openPage(sessionId, { width = 1280, height = 800, live = true } = {}) {
  const context = await browser.newContext({ viewport: { width, height } });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error' && !page.expectNetworkErrors) errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  const q = (fn, arg) => page.evaluate(fn, arg);
  const url = sessionId === 'default' ? `${base}/` : `${base}/?session=${sessionId}`;
  await page.goto(url, { waitUntil: 'load' });
  if (live) {
    await until('the page to go live', () => q(() => window.quadlab?.connection === 'live'), 10000);
    await until('frames', () => q(() => window.quadlab.frames >= 5), 10000);
  }
  return { page, q, errors, close: () => context.close(), shot: (n) => page.screenshot({ path: path.join(ARTIFACTS, n) }) };
}

async function openParam(q, key) {
  await q((k) => {
    const e = document.querySelector(`#pane-gains .param[data-key="${k}"]`);
    e.closest('details').open = true;
    e.scrollIntoView({ block: 'center' });
  }, key);
}

// --- 1. typed values ---------------------------------------------------------------------------
await check('1 typed values: empty or letters say "not a number" and send nothing; "7,5" is 7.5; out of range in the page\'s words', async () => {
  const s = await session('ux-typed');
  const { page, q, errors, close } = await openPage(s);
  try {
    await page.click('#tab-gains');
    const patches = [];
    page.on('request', (r) => { if (r.method() === 'PATCH') patches.push(r.postData()); });
    const key = 'adrc.roll.k1';
    const row = `#pane-gains .param[data-key="${key}"]`;
    const box = `${row} input.val`;
    await openParam(q, key);
    const before = await paramValue(s, key);
    assert(before === 6, `k1 starts at ${before}`);
    const message = () => q((r) => { const m = document.querySelector(`${r} .perr`); return m && !m.hidden ? m.textContent : ''; }, row);
    for (const typed of ['', 'abc', '7.5.1']) {
      await page.fill(box, typed);
      await page.press(box, 'Enter');
      const m = await until(`a message after typing "${typed}"`, message, 3000);
      assert(/not a number/.test(m), `message for "${typed}": ${m}`);
      assert(await page.inputValue(box) === '6', `the box shows "${await page.inputValue(box)}" after "${typed}", not the old value 6`);
    }
    await page.click('#tab-gains');  // blur
    await sleep(400);
    assert(patches.length === 0, `sent ${patches.join(' ')}`);
    assert(await paramValue(s, key) === 6, 'the server value changed');

    await page.fill(box, '7,5');
    await page.press(box, 'Enter');
    await until('k1 = 7.5 on the server', async () => (await paramValue(s, key)) === 7.5, 4000);
    assert(await page.inputValue(box) === '7.5', `box shows ${await page.inputValue(box)}`);
    assert(!(await message()), `a message is still shown: ${await message()}`);

    patches.length = 0;
    await page.fill(box, '5000');
    await page.press(box, 'Enter');
    const m = await until('the out-of-range message', message, 3000);
    assert(/k1 \(NLSEF\) must be in \[0, 200\]/.test(m), `message: ${m}`);
    // An angle, shown in degrees: the range is said in degrees too.
    const dkey = 'adrc.roll.delta';
    await openParam(q, dkey);
    const dbox = `#pane-gains .param[data-key="${dkey}"] input.val`;
    await page.fill(dbox, '90');
    await page.press(dbox, 'Enter');
    const dm = await until('the delta message', () => q((r) => { const e = document.querySelector(`${r} .perr`); return e && !e.hidden ? e.textContent : ''; }, `#pane-gains .param[data-key="${dkey}"]`), 3000);
    const dlabel = (await params(s)).find((p) => p.key === dkey).label;  // the page's own label
    assert(dm.startsWith(`${dlabel} must be in [0, 57.29`) && /\] °/.test(dm), `delta message: ${dm}`);
    await sleep(300);
    assert(patches.length === 0, `out-of-range values were sent: ${patches.join(' ')}`);
    assert(await paramValue(s, key) === 7.5, 'k1 changed on the server');
    assert(errors.length === 0, `console errors: ${errors.join(' | ')}`);
  } finally { await close(); }
});

// --- 2. vehicles in every plot ---------------------------------------------------------------
await check('2 vehicles: a colour per vehicle (the 3D view\'s), dash per axis, a compact legend, a note without TD/ESO', async () => {
  const s = await session('ux-cmp', { controllers: ['pid-adrc', 'smc', 'pid', 'ladrc'] });
  const { page, q, close, shot } = await openPage(s);
  try {
    await until('plots with data', () => q(() => window.quadlab.plots.debug().plots.every((p) => p.hasData)), 8000);
    const info = await q(() => {
      const colours3d = [...document.querySelectorAll('#legend3d li')].map((li) => getComputedStyle(li.querySelector('.sw, .swatch, span')).backgroundColor);
      const toRgb = (c) => { const d = document.createElement('i'); d.style.color = c; document.body.append(d); const v = getComputedStyle(d).color; d.remove(); return v; };
      const out = {};
      for (const id of ['position', 'attitude']) {
        const p = window.quadlab.plots.plots.find((x) => x.def.id === id);
        const lines = p.series.map((s, k) => {
          const us = p.u.series[k + 1];
          const stroke = typeof us.stroke === 'function' ? us.stroke(p.u, k + 1) : us.stroke;
          return { veh: s.veh, ref: !!s.ref, col: s.col, color: toRgb(stroke), dash: JSON.stringify(us.dash || null) };
        });
        const lg = p.el.querySelector('.plot-legend');
        out[id] = {
          lines,
          plotH: p.el.getBoundingClientRect().height,
          legendH: lg ? lg.getBoundingClientRect().height : -1,
          uLegendH: p.el.querySelector('.u-legend')?.getBoundingClientRect().height || 0,
          chips: lg ? [...lg.querySelectorAll('.vchip')].map((c) => c.textContent) : [],
        };
      }
      return { colours3d, out };
    });
    for (const [id, d] of Object.entries(info.out)) {
      const veh = d.lines.filter((l) => !l.ref);
      const byVeh = new Map();
      for (const l of veh) { if (!byVeh.has(l.veh)) byVeh.set(l.veh, []); byVeh.get(l.veh).push(l); }
      assert(byVeh.size === 4, `${id}: ${byVeh.size} vehicles`);
      const colours = [...byVeh.values()].map((ls) => {
        assert(new Set(ls.map((l) => l.color)).size === 1, `${id}: vehicle ${ls[0].veh} has colours ${ls.map((l) => l.color).join(', ')}`);
        assert(new Set(ls.map((l) => l.dash)).size === ls.length, `${id}: vehicle ${ls[0].veh}'s axes share a line style`);
        return ls[0].color;
      });
      assert(new Set(colours).size === 4, `${id}: vehicle colours ${colours.join(', ')}`);
      assert(colours.join() === info.colours3d.join(), `${id}: colours ${colours.join(', ')} are not the 3D view's ${info.colours3d.join(', ')}`);
      assert(d.chips.join() === 'pid-adrc,smc,pid,ladrc', `${id}: legend chips ${d.chips.join(',')}`);
      assert(d.legendH > 0 && d.legendH + d.uLegendH <= 0.2 * d.plotH, `${id}: legend ${d.legendH + d.uLegendH} px of a ${d.plotH} px plot`);
    }
    const note = (id) => q((i) => { const n = document.querySelector(`.plot[data-plot="${i}"] .plot-note`); return n && !n.hidden ? n.textContent : ''; }, id);
    assert(!(await note('td')) && !(await note('eso')), 'a note is shown for pid-adrc');
    await page.selectOption('#sel-vehicle', { label: 'smc' });
    await until('the TD note for smc', async () => /smc has no TD/.test(await note('td')), 3000);
    await until('the ESO note for smc', async () => /smc has no ESO/.test(await note('eso')) && /no ESO/.test(await note('z3')), 3000);
    await shot('ux-vehicles-smc.png');
    await page.selectOption('#sel-vehicle', { label: 'pid-adrc' });
    await until('no note for pid-adrc', async () => !(await note('td')) && !(await note('eso')), 3000);
    await shot('ux-vehicles.png');
  } finally { await close(); }
});

// --- 4. layout -----------------------------------------------------------------------------------
await check('4 layout: no horizontal scroll from 1920 to 800 px, the Flight pane fits its column, readable plots at 1280x720', async () => {
  const s = await session('ux-layout', { controllers: ['pid-adrc', 'smc', 'pid', 'ladrc'] });
  const { page, q, close, shot } = await openPage(s, { width: 1600, height: 1000 });
  try {
    for (const [w, h] of [[1920, 1080], [1600, 1000], [1280, 720], [1024, 768], [800, 900]]) {
      await page.setViewportSize({ width: w, height: h });
      await sleep(350);
      const d = await q(() => {
        const pane = document.getElementById('pane-flight');
        const r = (el) => el.getBoundingClientRect();
        const paneR = r(pane);
        const clipped = [...pane.querySelectorAll('select, p, .chips label, button, input')]
          .filter((el) => el.offsetParent && (r(el).right > paneR.right + 0.5 || r(el).left < paneR.left - 0.5))
          .map((el) => `${el.tagName.toLowerCase()}${el.id ? `#${el.id}` : ''} ${el.textContent.slice(0, 20)} (${Math.round(r(el).right - paneR.right)} px)`);
        const plots = [...document.querySelectorAll('#plot-grid .plot')].map((p) => { const c = p.querySelector('canvas'); return { w: c ? r(c).width : 0, h: c ? r(c).height : 0 }; });
        const box = (sel) => { const b = r(document.querySelector(sel)); return { top: b.top, bottom: b.bottom, left: b.left, right: b.right }; };
        return {
          scrollW: document.documentElement.scrollWidth, innerW: window.innerWidth,
          paneScroll: pane.scrollWidth - pane.clientWidth, clipped, plots,
          view: box('.view3d'), plotsBox: box('.plots'), side: box('.side'),
        };
      });
      assert(d.scrollW <= d.innerW, `${w}x${h}: the page is ${d.scrollW} px wide (horizontal scroll)`);
      assert(d.paneScroll <= 0 && d.clipped.length === 0, `${w}x${h}: the Flight pane overflows by ${d.paneScroll} px: ${d.clipped.join('; ')}`);
      if (w === 1280) {
        const small = d.plots.filter((p) => p.w < 300 || p.h < 150);
        assert(small.length === 0, `1280x720: plots of ${d.plots.map((p) => `${Math.round(p.w)}x${Math.round(p.h)}`).join(', ')} (want >= 300x150)`);
        await shot('ux-layout-1280x720.png');
      }
      if (w === 800) {
        assert(d.plotsBox.top >= d.view.bottom - 1, `800 px: the plots (top ${d.plotsBox.top}) are not below the 3D view (bottom ${d.view.bottom})`);
        assert(d.side.top >= d.plotsBox.bottom - 1, `800 px: the side panel (top ${d.side.top}) is not below the plots (bottom ${d.plotsBox.bottom})`);
        const narrow = d.plots.filter((p) => p.w < 300 || p.h < 150);
        assert(narrow.length === 0, `800 px: plots of ${d.plots.map((p) => `${Math.round(p.w)}x${Math.round(p.h)}`).join(', ')}`);
        await page.setViewportSize({ width: 800, height: 900 });
        await page.screenshot({ path: path.join(ARTIFACTS, 'ux-layout-800.png'), fullPage: true });
      }
    }
  } finally { await close(); }
});

// --- 3. autoscale --------------------------------------------------------------------------------
/** Every plot's y scales cover the finite data in view; twin-axis zeros line up. */
// Measured on what the next animation frame paints: render() first, since the columns are views
// of the series buffers (a back-fill rewrites them at once, the scales follow at the next frame,
// which a loaded machine can delay by more than the 300 ms waited below). uPlot applies the new
// scales in a microtask after setData (its commit()), so the report waits for one before reading.
const scaleReport = (q) => q(async () => {
  window.quadlab.plots.render();
  await new Promise((r) => queueMicrotask(r));
  return window.quadlab.plots.plots.map((p) => {
  const u = p.u;
  const [x0, x1] = [u.scales.x.min, u.scales.x.max];
  const t = u.data[0];
  const out = { id: p.def.id, bad: [], zeros: null };
  const keys = p.def.scales.map(([k]) => k);
  for (const k of keys) {
    let lo = Infinity, hi = -Infinity;
    p.series.forEach((s, j) => {
      if (s.scale !== k) return;
      const col = u.data[j + 1];
      for (let i = 0; i < t.length; i++) if (t[i] >= x0 && t[i] <= x1 && Number.isFinite(col[i])) { lo = Math.min(lo, col[i]); hi = Math.max(hi, col[i]); }
    });
    const sc = u.scales[k];
    const eps = 1e-6 * Math.max(1, Math.abs(hi - lo));
    if (lo <= hi && (sc.min > lo + eps || sc.max < hi - eps)) out.bad.push(`${k}: [${sc.min.toFixed(3)}, ${sc.max.toFixed(3)}] vs data [${lo.toFixed(3)}, ${hi.toFixed(3)}]`);
  }
  if (keys.length === 2) {
    const [a, b] = keys.map((k) => u.scales[k]);
    if (a.min <= 0 && a.max >= 0 && b.min <= 0 && b.max >= 0) out.zeros = Math.abs(u.valToPos(0, keys[0]) - u.valToPos(0, keys[1]));
  }
  return out;
  });
});
function assertScales(rep, when) {
  const bad = rep.filter((r) => r.bad.length).map((r) => `${r.id} ${r.bad.join(', ')}`);
  assert(bad.length === 0, `${when}: clipped: ${bad.join(' | ')}`);
  const off = rep.filter((r) => r.zeros !== null && r.zeros > 1.5).map((r) => `${r.id} ${r.zeros.toFixed(1)} px`);
  assert(off.length === 0, `${when}: twin-axis zeros apart: ${off.join(', ')}`);
}

// (The third case, after a reconnect, is asserted in check 5, which restarts the server.)
await check('3 autoscale: every plot\'s y range holds the start-up transient (page opened early, after a Load); twin-axis zeros line up', async () => {
  const s = await session('ux-scale', { scenario: 'paper-4.1', controllers: ['pid-adrc'] });
  const { page, q, close, shot } = await openPage(s);
  try {
    await until('t >= 3 s', () => q(() => window.quadlab.lastFrame?.t >= 3), 10000);
    await sleep(300);
    const rep = await scaleReport(q);
    await shot('ux-autoscale-early.png');
    assertScales(rep, 'page opened early');
    // A Load that changes the controllers, from the page.
    await page.click('#tab-flight');
    await page.selectOption('#sel-scenario', 'paper-4.1');
    await page.check('#pane-flight input[data-controller="smc"]');
    await page.click('#btn-load');
    await until('two vehicles', () => q(() => window.quadlab.plots.vehicles.length === 2), 5000);
    await until('t >= 3 s after the load', () => q(() => window.quadlab.lastFrame?.t >= 3 && window.quadlab.lastFrame.t < 8), 10000);
    await sleep(300);
    assertScales(await scaleReport(q), 'after a Load');
    await shot('ux-autoscale-load.png');
  } finally { await close(); }
});

// --- 6. disturbance list -----------------------------------------------------------------------
await check('6 disturbances: an impulse is a Δv that fires once and moves to Past; a finished gust too; errors use the page\'s field names', async () => {
  const s = await session('ux-dist');
  const { page, q, close, shot } = await openPage(s);
  try {
    await page.click('#tab-dist');
    const posts = [];
    page.on('request', (r) => { if (r.method() === 'POST' && /disturbances$/.test(r.url())) posts.push(r.postData()); });
    const lists = () => q(() => ({
      now: [...document.querySelectorAll('#pane-dist .dist-list:not(.past) li')].map((li) => li.textContent),
      past: [...document.querySelectorAll('#pane-dist .dist-list.past li')].map((li) => li.textContent),
    }));
    await page.selectOption('#dist-imp-ch', 'roll');
    await page.click('[data-dist="impulse"]');
    const l1 = await until('the impulse in Past', async () => { const l = await lists(); return l.past.some((x) => /impulse/.test(x)) ? l : null; }, 4000);
    const imp = l1.past.find((x) => /impulse/.test(x));
    assert(/Δv 0\.5 rad\/s\b/.test(imp) && !/rad\/s²/.test(imp) && /fired at/.test(imp), `impulse entry: ${imp}`);
    assert(!l1.now.some((x) => /impulse/.test(x)), `the impulse is still listed as active: ${l1.now.join(' | ')}`);
    const apiImp = (await api(port, 'GET', `/api/sessions/${s}/disturbances`)).find((d) => d.kind === 'impulse');
    assert(apiImp.state === 'finished' && apiImp.active === false, `GET disturbances: impulse ${JSON.stringify(apiImp)}`);

    await page.fill('#dist-gust-dur', '0.5');
    await page.click('[data-dist="gust-x"]');
    await until('the gust listed as active', async () => (await lists()).now.some((x) => /gust x/.test(x) && /left/.test(x)), 3000).catch(() => {});
    const l2 = await until('the gust in Past', async () => { const l = await lists(); return l.past.some((x) => /gust x/.test(x)) ? l : null; }, 4000);
    assert(/ended at/.test(l2.past.find((x) => /gust x/.test(x))), `gust entry: ${l2.past.join(' | ')}`);
    assert(!l2.now.some((x) => /gust|impulse/.test(x)), `finished ones in the active list: ${l2.now.join(' | ')}`);
    await shot('ux-disturbances.png');

    const toast = () => q(() => { const e = document.getElementById('toast'); return e.hidden ? '' : e.textContent; });
    await page.fill('#dist-gust-dur', '-1');
    await page.click('[data-dist="gust-x"]');
    const t1 = await until('the error toast', toast, 3000);
    assert(/\blength\b/.test(t1) && !/duration|1e\+?9/.test(t1), `toast: ${t1}`);
    posts.length = 0;
    await page.fill('#dist-gust-mag', 'abc');
    await page.click('[data-dist="gust-x"]');
    const t2 = await until('the not-a-number toast', async () => { const t = await toast(); return /not a number/.test(t) ? t : ''; }, 3000);
    assert(/peak/.test(t2), `toast: ${t2}`);
    await sleep(200);
    assert(posts.length === 0, `sent: ${posts.join(' ')}`);
  } finally { await close(); }
});

// --- 7. sliders over wide ranges ------------------------------------------------------------------
await check('7 sliders: log scale from the table where the range spans decades, values not cut off, Reset all asks first', async () => {
  const s = await session('ux-slider');
  const { page, q, close, shot } = await openPage(s);
  try {
    const table = await params(s);
    const b3 = table.find((p) => p.key === 'adrc.roll.beta3');
    assert(b3.slider === 'log' && b3.slider_min > 0 && b3.slider_min < b3.default, `beta3 slider column: ${b3.slider} from ${b3.slider_min}`);
    assert(table.find((p) => p.key === 'adrc.roll.alpha1').slider === 'linear', 'alpha1 (0.01..1) is not linear');
    await page.click('#tab-gains');
    // Every group open: the default of every log slider sits mid-travel, so it can be tuned both ways.
    await q(() => document.querySelectorAll('#pane-gains details').forEach((d) => { d.open = true; }));
    const pos = await q((keys) => keys.map((k) => { const r = document.querySelector(`#pane-gains input[type="range"][data-key="${k}"]`); return { k, f: (Number(r.value) - Number(r.min)) / (Number(r.max) - Number(r.min)) }; }),
      table.filter((p) => p.slider === 'log').map((p) => p.key));
    const edge = pos.filter((p) => !(p.f >= 0.2 && p.f <= 0.9));
    assert(pos.length >= 10 && edge.length === 0, `log sliders with the default near an end: ${edge.map((p) => `${p.k} at ${(p.f * 100).toFixed(0)} %`).join(', ')} (of ${pos.length})`);
    // One slider step near the default is a fine change (< 2 %).
    const sel = '#pane-gains input[type="range"][data-key="adrc.roll.beta3"]';
    await q((x) => document.querySelector(x).scrollIntoView({ block: 'center' }), sel);
    await page.focus(sel);
    await page.keyboard.press('ArrowRight');
    await page.keyboard.press('Tab');
    const v = await until('beta3 to change', async () => { const x = await paramValue(s, 'adrc.roll.beta3'); return x !== b3.default ? x : null; }, 4000);
    assert(Math.abs(v - b3.default) / b3.default < 0.02, `one step moved beta3 from ${b3.default} to ${v}`);
    // No value box cuts its number off.
    const cut = await q(() => [...document.querySelectorAll('#pane-gains .param input.val')].filter((b) => b.offsetParent && b.scrollWidth > b.clientWidth + 1).map((b) => `${b.closest('.param').dataset.key}=${b.value}`));
    assert(cut.length === 0, `cut off: ${cut.slice(0, 6).join(', ')}`);
    // Reset all asks first.
    await api(port, 'PATCH', `/api/sessions/${s}/params`, { 'adrc.roll.k1': 7 });
    const patches = [];
    page.on('request', (r) => { if (r.method() === 'PATCH') patches.push(r.postData()); });
    await q(() => document.querySelector('#pane-gains').scrollTop = 0);
    await page.click('#pane-gains [data-action="reset-all"]');
    await sleep(400);
    assert(patches.length === 0 && (await paramValue(s, 'adrc.roll.k1')) === 7, 'Reset all reset without asking');
    const ask = await q(() => { const c = document.querySelector('#pane-gains .confirm'); return c && !c.hidden ? c.textContent : ''; });
    assert(/Reset all \d+ parameters/.test(ask), `no confirmation: "${ask}"`);
    await shot('ux-reset-confirm.png');
    await page.click('#pane-gains [data-confirm="no"]');
    await sleep(300);
    assert(patches.length === 0 && (await paramValue(s, 'adrc.roll.k1')) === 7, 'Cancel reset');
    await page.click('#pane-gains [data-action="reset-all"]');
    await page.click('#pane-gains [data-confirm="yes"]');
    await until('k1 back to its default', async () => (await paramValue(s, 'adrc.roll.k1')) === 6, 4000);
  } finally { await close(); }
});

// --- 8. first view (the default session) -----------------------------------------------------------
await check('8 first view: an untouched, unwatched default session restarts at t = 0; one used by a script or another page does not; menus and set point follow the API', async () => {
  const tOf = async () => (await api(port, 'GET', '/api/sessions')).find((x) => x.id === 'default').t;
  // A script watches the session (its own event stream): the page must not reset it, and says
  // what to do instead. (Reads and changes by scripts: tests/server ResetIfUnused...)
  const watch = new AbortController();
  const res = await fetch(`${base}/api/sessions/default/events`, { signal: watch.signal });
  const reader = res.body.getReader();
  (async () => { try { for (;;) { const { done } = await reader.read(); if (done) break; } } catch { /* aborted */ } })();
  await until('the default session past t = 16 s', async () => (await tOf()) > 16, 20000, 250);  // the hint is for a settled session
  const t0 = await tOf();
  const a = await openPage('default');
  try {
    const n = await until('the first-view hint', () => a.q(() => { const e = document.getElementById('notice'); return e && !e.hidden ? e.textContent : ''; }), 8000);
    assert(/press a disturbance/i.test(n) && /Reset/.test(n), `hint: ${n}`);
    assert((await tOf()) >= t0, 'a session a script watches was reset');
  } finally { await a.close(); watch.abort(); }
  await sleep(Number(10500));  // page a's reads no longer count as use (Session::kReadKeepsInUse)
  const t1 = await tOf();
  const w0 = Date.now();
  const b = await openPage('default');
  try {
    // Restarted: sim time went back below t1, and is no more than the wall time since the page
    // opened (time scale 1), however long a loaded machine took to bring the page live.
    await until('the session restarted from t = 0', async () => {
      const t = await tOf();
      return t < t1 && t <= (Date.now() - w0) / 1000 + 1;
    }, 10000);
    const info = (await api(port, 'GET', '/api/sessions')).find((x) => x.id === 'default');
    assert(info.touched === false, `a first-view restart counts as a change: ${JSON.stringify(info)}`);
    // A second page while the first watches: no reset.
    await sleep(1500);
    const t2 = await tOf();
    const c = await openPage('default');
    await sleep(800);
    assert((await tOf()) >= t2, 'a session another page watches was reset');
    await c.close();
    // The time-scale menu offers what the API allows.
    const lim = (await api(port, 'GET', '/api/health')).limits.time_scale;
    const opts = await b.q(() => [...document.querySelectorAll('#sel-timescale option')].map((o) => Number(o.value)));
    assert(opts.includes(lim.max) && opts.includes(lim.min) && Math.max(...opts) === lim.max, `time scales ${opts.join(', ')} for limits [${lim.min}, ${lim.max}]`);
    // The set-point boxes follow a change made elsewhere.
    await api(port, 'POST', '/api/sessions/default/reference', { x: 1.5, yaw: Math.PI / 4 });
    await until('the set-point boxes to follow', async () => (await b.page.inputValue('#sp-x')) === '1.5' && (await b.page.inputValue('#sp-yaw')) === '45', 3000);
    assert((await api(port, 'GET', '/api/sessions')).find((x) => x.id === 'default').touched === true, 'a set point does not mark the session touched');
  } finally { await b.close(); }
});

// --- 9. the Paper view's Monte Carlo ----------------------------------------------------------------
await check('9 Monte Carlo: friendly metric names, a visible N = 8 envelope, enough y ticks, no stale status after a failed run', async () => {
  const s = await session('ux-mc');
  const { page, q, close } = await openPage(s, { width: 1600, height: 1000 });
  try {
    await page.click('#btn-mode-paper');
    await page.fill('#sweep-seeds', '8');
    await page.fill('#sweep-duration', '3');
    await page.click('#sweep-run');
    const d = await until('the sweep', async () => { const x = await q(() => window.quadlab.paper.sweep.debug()); return x.runs >= 1 && !x.busy ? x : null; }, 90000, 250);
    assert(!d.error && d.size === 8, `sweep: ${d.error} size ${d.size}`);
    const names = await q(() => [...document.querySelectorAll('#sweep-summary tbody th')].map((t) => t.textContent));
    const raw = names.filter((n) => /_/.test(n));
    assert(names.length > 5 && raw.length === 0, `metric names: ${[...new Set(names)].join(', ')}`);
    const few = d.plots.filter((p) => p.yTicks < 3);
    assert(few.length === 0, `panels with < 3 y ticks: ${few.map((p) => `${p.axis}: ${p.yTicks}`).join(', ')}`);
    // The band is seen: in every panel, pixels of the band's colour (not only a thin line).
    await page.evaluate(() => document.getElementById('sweep-panel').scrollIntoView());
    await sleep(300);
    const band = await q(() => window.quadlab.paper.sweep.plots.map((p) => {
      const c = p.u.ctx.canvas;
      const img = p.u.ctx.getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < img.length; i += 4) if (img[i + 2] > 120 && img[i + 2] > img[i] + 50) n++;
      return { axis: p.axis, frac: n / (c.width * c.height) };
    }));
    const faint = band.filter((b) => b.frac < 0.004);
    assert(faint.length === 0, `envelope hardly visible: ${band.map((b) => `${b.axis} ${(b.frac * 100).toFixed(2)} %`).join(', ')}`);
    await page.screenshot({ path: path.join(ARTIFACTS, 'ux-sweep-n8.png') });
    // A failed run: the last run's "8 runs in … s" goes.
    await page.fill('#sweep-seeds', '0');
    await page.click('#sweep-run');
    await until('the error', () => q(() => !document.getElementById('sweep-error').hidden), 3000);
    const st = await q(() => document.getElementById('sweep-status').textContent);
    assert(!/runs in/.test(st), `status after a failed run: "${st}"`);
  } finally { await close(); }
});

// --- 10. docs agree with the server ------------------------------------------------------------------
await check('10 docs: the api.md error example is what the server says; gain_sweep.py documents --url and the "–" of attitude axes', async () => {
  const root = path.resolve(env.WEB_ROOT, '..');
  const r = await api(port, 'PATCH', '/api/sessions/ux-typed/params', { 'adrc.roll.beta1': 1e9 }, { raw: true });
  const msg = r.data?.error?.errors?.[0]?.message || r.data?.error?.message;
  assert(r.status === 422 && msg, `PATCH answered ${r.status} ${JSON.stringify(r.data)}`);
  const doc = fs.readFileSync(path.join(root, 'docs', 'api.md'), 'utf8');
  const quoted = [...doc.matchAll(/"message": "(adrc\.roll\.beta1 must be in [^"]*)"/g)].map((m) => m[1]);
  assert(quoted.length && quoted.every((m) => m === msg), `docs/api.md quotes ${JSON.stringify(quoted)}; the server says "${msg}"`);
  const ex = fs.readFileSync(path.join(root, 'examples', 'gain_sweep.py'), 'utf8');
  const docstring = ex.split('"""')[1] || '';
  assert(/--url/.test(docstring), 'gain_sweep.py\'s docstring does not mention --url');
  assert(/roll|attitude/i.test(docstring) && /not applicable|"-"/.test(docstring), 'gain_sweep.py does not explain the "-" of attitude axes');
  // The documented roll sweep prints numbers, not mostly "-".
  const out = await new Promise((resolve, reject) => {
    execFile('python3', [path.join(root, 'examples', 'gain_sweep.py'), '--url', base, '--param', 'adrc.roll.beta1', '--values', '30',
      '--axis', 'roll', '--scenario', 'paper-4.2', '--controllers', 'pid-adrc,smc', '--duration', '12'], { timeout: 60000 },
    (err, stdout, stderr) => (err ? reject(new Error(`gain_sweep.py: ${err.message} ${stderr}`)) : resolve(stdout)));
  });
  const rows = out.split('\n').filter((l) => /^\s+30\s/.test(l));
  assert(rows.length === 2, `rows: ${out}`);
  for (const row of rows) {
    const cells = row.trim().split(/\s+/).slice(2, 8);
    const numbers = cells.filter((c) => /^-?\d/.test(c)).length;
    assert(numbers >= 3, `mostly "-": ${row}`);
  }
});

// --- 5. offline and restart (kills the server: keep it last) --------------------------------------
await check('6b metrics: after a disturbance "settle s" is counted from its onset, marked ↯, not from the step', async () => {
  const s = await session('ux-settle', { scenario: 'setpoint-step', time_scale: 4 });
  const { q, close } = await openPage(s);
  try {
    await until('t > 14 s (settled)', () => q(() => window.quadlab.lastFrame?.t > 14), 20000);
    await api(port, 'POST', `/api/sessions/${s}/disturbances`, { kind: 'gust', channel: 'x', magnitude: 2, duration: 1 });
    // The cell and the metrics of the frame it shows (the table renders at ~7 Hz, so not
    // lastFrame, which can be a newer frame with other metrics): the cell must be the settling
    // time restated from the onset, segment_start + settling_time - disturbance_onset, and marked.
    const read = () => q(() => {
      const f = window.quadlab.shownFrame, m = f?.vehicles?.[0]?.metrics?.x;
      const row = [...document.querySelectorAll('#metrics tbody tr')].find((tr) => tr.querySelector('th')?.textContent === 'settle s');
      return { text: row ? row.cells[1].textContent : '', m, t: f?.t };
    });
    const r = await until('a ↯ x settling time', async () => {
      const v = await read();
      return /^↯\d/.test(v.text) && Number.isFinite(v.m?.disturbance_onset) ? v : null;
    }, 15000).catch(async () => { const v = await read(); throw new Error(`x settle cell reads "${v.text}" at t = ${v.t}, metrics ${JSON.stringify(v.m)}`); });
    const { m } = r;
    const want = m.segment_start + m.settling_time - m.disturbance_onset;
    const shown = Number(r.text.slice(1));
    assert(m.disturbance_onset > m.segment_start + 10, `onset ${m.disturbance_onset} well after the step at ${m.segment_start}`);
    assert(Math.abs(shown - want) <= 0.05 * Math.max(1, want), `shown ${shown} s, want ${want.toFixed(3)} s from the onset`);
    assert(shown < m.settling_time - 10, `shown ${shown} s, not the ${m.settling_time} s from the step`);
  } finally { await close(); }
});

await check('6c metrics: pausing keeps the metrics table (a status event carries no metrics)', async () => {
  const s = await session('ux-pause', { scenario: 'paper-4.1' });
  const { q, close } = await openPage(s);
  try {
    const iaeCell = () => q(() => {
      const row = [...document.querySelectorAll('#metrics tbody tr')].find((tr) => tr.querySelector('th')?.textContent === 'IAE');
      return row ? row.cells[1].textContent : '';
    });
    await until('an IAE value', async () => /\d/.test(await iaeCell()), 10000);
    await api(port, 'POST', `/api/sessions/${s}/control`, { action: 'pause' });
    await until('paused on the page', () => q(() => document.getElementById('ro-status').textContent.startsWith('paused')), 5000);
    await sleep(500);
    const txt = await iaeCell();
    assert(/\d/.test(txt), `IAE cell reads "${txt}" after the pause`);
  } finally { await close(); }
});

await check('5 offline and restart: the header says offline, a gain edit says the write failed, a restart is reported, no back-fill error, plots autoscaled after the reconnect', async () => {
  // The default session with two vehicles, so the restarted server's (one vehicle) differs.
  await api(port, 'POST', '/api/sessions/default/control', { action: 'load', scenario: 'paper-4.1', controllers: ['pid-adrc', 'smc'] });
  const { page, q, errors, close, shot } = await openPage('default');
  const warnings = [];
  page.on('console', (m) => { if (/back-fill failed/.test(m.text())) warnings.push(m.text()); });
  try {
    await page.click('#tab-gains');
    await openParam(q, 'adrc.roll.k1');
    const inst1 = (await api(port, 'GET', '/api/health')).instance;
    assert(typeof inst1 === 'string' && inst1.length >= 8, `GET /api/health has no instance id: ${inst1}`);
    page.expectNetworkErrors = true;
    const killed = suite.server;
    killed.kill('SIGKILL');
    await new Promise((r) => (killed.exitCode !== null || killed.signalCode !== null ? r() : killed.once('exit', r)));
    await until('the header to say offline', () => q(() => document.getElementById('ro-status').textContent === 'offline'
      && /offline/.test(document.getElementById('conn-text').textContent)), 8000);
    await shot('ux-offline.png');
    // A gain edit while offline: a write that failed, not "Could not read parameters".
    const box = '#pane-gains .param[data-key="adrc.roll.k1"] input.val';
    await page.fill(box, '7');
    await page.press(box, 'Enter');
    const t = await until('a toast', () => q(() => { const e = document.getElementById('toast'); return e.hidden ? '' : e.textContent; }), 4000);
    assert(/k1 \(NLSEF\)/.test(t) && /unreachable/.test(t) && !/read param/i.test(t), `toast: ${t}`);
    await until('the box to show the value in force again', async () => (await page.inputValue(box)) === '6', 3000);

    await suite.startServer();
    const inst2 = (await api(port, 'GET', '/api/health')).instance;
    assert(inst2 && inst2 !== inst1, `instance id ${inst1} -> ${inst2}`);
    await until('live again', () => q(() => window.quadlab.connection === 'live'), 15000);
    const n = await until('the restart notice', () => q(() => { const e = document.getElementById('notice'); return e && !e.hidden ? e.textContent : ''; }), 5000);
    assert(/server restarted/i.test(n) && /reset/.test(n), `notice: ${n}`);
    await until('the status readout to come back', () => q(() => document.getElementById('ro-status').textContent !== 'offline'), 3000);
    await until('plots with data', () => q(() => window.quadlab.plots.debug().plots.every((p) => p.hasData)), 8000);
    // Autoscale after a reconnect (item 3): the restarted server's default session began at
    // t = 0, so the back-filled history holds its start-up transient and the t = 0 sample
    // whose TD/ESO values are null; every plot's y range must still hold what it shows.
    await until('t >= 3 s on the restarted server', () => q(() => window.quadlab.lastFrame?.t >= 3), 10000);
    await sleep(300);
    assertScales(await scaleReport(q), 'after a reconnect');
    await sleep(1200);
    page.expectNetworkErrors = false;
    assert(warnings.length === 0, `console: ${warnings.join(' | ')}`);
    assert(errors.length === 0, `console errors: ${errors.join(' | ')}`);
    await shot('ux-restarted.png');
  } finally { page.expectNetworkErrors = false; await close(); }
});

await finish(0);

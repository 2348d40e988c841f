// Browser tests of the QuadLab dashboard: playwright-core drives Debian's chromium headless
// against a real `quadlab serve` started here on a free port.
//
//   node tests/browser/run.mjs --quadlab build/quadlab --web-root web --artifacts build/artifacts
//        [--screenshot docs/screenshot.png] [--paper-screenshot docs/figures/paper-view.png] [--headed]
//
// Prints one line per check and a closing `N passed, M failed`; exits non-zero on failure.
import path from 'node:path';
// Prerequisites, the server (its own --data folder, kept across the restarts of one run: the
// restore offer after a restart is tested; removed at exit), fetch and the check runner: the
// harness that ux.mjs, access.mjs and analysis.mjs use too.
import { startSuite, api, until, assert, sleep } from './harness.mjs';

const SESSION = 'default';
const suite = await startSuite({ name: 'browser tests', log: 'browser-server.log', watchdogS: 280 });
const { args, ARTIFACTS, check, port, base, browser, finish } = suite;
const listOf = (d, k) => (Array.isArray(d) ? d : (d && Array.isArray(d[k]) ? d[k] : []));

const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
const page = await context.newPage();
const consoleErrors = [];
let expectNetworkErrors = false;  // while the server is deliberately down
page.on('console', (m) => {
  if (m.type() !== 'error') return;
  const text = m.text();
  if (expectNetworkErrors && /ERR_CONNECTION_REFUSED|ERR_EMPTY_RESPONSE|ERR_CONNECTION_RESET|Failed to load resource|EventSource/i.test(text)) return;
  consoleErrors.push(text);
});
page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
const shot = (name) => page.screenshot({ path: path.join(ARTIFACTS, name) });
const q = (fn, arg) => page.evaluate(fn, arg);

await check('page loads without console errors and goes live', async () => {
  const resp = await page.goto(`${base}/`, { waitUntil: 'load' });
  assert(resp && resp.ok(), `GET / answered ${resp && resp.status()}`);
  await until('the connection indicator to say live', () => q(() => window.quadlab?.connection === 'live'), 10000);
  await until('20 frames', () => q(() => window.quadlab.frames >= 20), 10000);
  await sleep(1000);
  assert(consoleErrors.length === 0, `console errors: ${consoleErrors.join(' | ')}`);
});

await check('layout fits 1280x800 without scrolling', async () => {
  const { w, h } = await q(() => ({ w: document.documentElement.scrollWidth, h: document.documentElement.scrollHeight }));
  assert(w <= 1280 && h <= 800, `page is ${w}x${h}`);
});

await check('controls are labelled and keyboard reachable', async () => {
  const unlabelled = await q(() => {
    const bad = [];
    for (const el of document.querySelectorAll('button, input, select, a[href]')) {
      if (el.type === 'hidden' || el.hidden) continue;
      const name = el.getAttribute('aria-label') || el.labels?.[0]?.textContent || el.title || el.textContent || el.placeholder;
      if (!name || !name.trim()) bad.push(el.outerHTML.slice(0, 80));
      if (el.tabIndex < 0 && el.getAttribute('role') !== 'tab') bad.push(`not focusable: ${el.outerHTML.slice(0, 80)}`);
    }
    return bad;
  });
  assert(unlabelled.length === 0, `unlabelled: ${unlabelled.slice(0, 5).join(' ; ')}`);
  // Tab from the top reaches the run controls.
  await page.keyboard.press('Tab');
  let reached = false;
  for (let i = 0; i < 12 && !reached; i++) {
    reached = await q(() => document.activeElement?.id === 'btn-pause');
    if (!reached) await page.keyboard.press('Tab');
  }
  assert(reached, 'Tab never reached the Pause button');
  await page.keyboard.press('Escape');
  await q(() => document.activeElement?.blur());
});

await check('3D canvas renders something (pixels are not blank)', async () => {
  const frac = await until('a non-blank 3D canvas', async () => {
    const f = await q(() => window.quadlab.scene.nonBlankFraction());
    return f > 0.02 ? f : 0;
  }, 5000);
  assert(frac > 0.02, `only ${(frac * 100).toFixed(2)} % of pixels differ from the background`);
});

await check('the 3D view marks a landed vehicle (plant.ground = 1, a descent below 0)', async () => {
  // A session of its own, so the default session's later checks are not disturbed.
  const id = 'bt-landing';
  const r = await api(port, 'POST', '/api/sessions', { id, scenario: 'paper-4.1', time_scale: 2, params: { 'plant.ground': 1 } }, { raw: true });
  assert(r.status === 201 || r.status === 409, `POST /api/sessions -> ${r.status} ${JSON.stringify(r.data)}`);
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const p = await ctx.newPage();
  const qq = (fn, arg) => p.evaluate(fn, arg);
  const mark = () => qq(() => {
    const li = document.querySelector('#legend3d li');
    const v = window.quadlab.scene.vehicles[0];
    const f = window.quadlab.lastFrame?.vehicles?.[0];
    // (data-mark is unset until the vehicle is first marked)
    return { mark: li ? li.dataset.mark || '' : null, text: li?.textContent ?? '', ring: v?.shadow.material.color.getHex(),
      landed: f?.landed, z: f?.state?.z };
  });
  try {
    await p.goto(`${base}/?session=${id}`, { waitUntil: 'load' });
    await until('the page to go live', () => qq(() => window.quadlab?.connection === 'live'), 10000);
    // In flight: no mark, the shadow black.
    const flying = await until('the vehicle in the air', async () => { const m = await mark(); return m.z > 1 && m.landed === false ? m : null; }, 15000);
    await sleep(300);
    const air = await mark();
    assert(air.mark === '' && air.text === 'pid-adrc' && air.ring === 0x000000, `in the air (z ${flying.z.toFixed(2)}): ${JSON.stringify(air)}`);
    // A set point below the ground: it descends and lands at z = 0.
    await api(port, 'POST', `/api/sessions/${id}/reference`, { z: -1 });
    const down = await until('the landed mark', async () => { const m = await mark(); return m.landed && m.mark === 'landed' ? m : null; }, 20000);
    assert(/pid-adrc · landed/.test(down.text), `legend: ${down.text}`);
    assert(down.ring === 0xf0b429, `contact ring colour ${down.ring?.toString(16)}`);
    assert(down.z >= 0, `below the ground: z = ${down.z}`);
  } finally {
    await ctx.close();
    await api(port, 'DELETE', `/api/sessions/${id}`, undefined, { raw: true }).catch(() => {});
  }
});

await check('plots receive data from the frames\' samples', async () => {
  const dbg = await until('every plot to have data', async () => {
    const d = await q(() => window.quadlab.plots.debug());
    return d.plots.length >= 6 && d.plots.every((p) => p.hasData && p.points > 50) ? d : null;
  }, 10000);
  const frame = await q(() => window.quadlab.lastFrame);
  assert(frame.samples?.length, 'frames carry no samples');
  assert(dbg.received > 100, `only ${dbg.received} samples received`);
  await shot('dashboard.png');
});

await check('the Paper view runs §4.1 and §4.2 and draws Fig. 3–10 beside the metrics tables', async () => {
  const simulated = [];
  const onResponse = (r) => {
    if (r.request().method() !== 'POST' || new URL(r.url()).pathname !== '/api/simulate') return;
    let body = null;
    try { body = JSON.parse(r.request().postData() || 'null'); } catch { /* reported below */ }
    simulated.push({ status: r.status(), scenario: body?.scenario, controllers: (body?.controllers || []).join(',') });
  };
  page.on('response', onResponse);
  const errorsBefore = consoleErrors.length;
  const live = await api(port, 'GET', `/api/sessions/${SESSION}`);
  try {
    await page.click('#btn-mode-paper');
    assert(await q(() => document.getElementById('live-view').hidden && !document.getElementById('paper-view').hidden),
      'the Paper view did not replace the live view');
    await until('two POST /api/simulate responses', () => (simulated.length >= 2 ? simulated : null), 60000, 100);
    const scen = simulated.map((r) => r.scenario).sort().join(' ');
    assert(scen === 'paper-4.1 paper-4.2', `simulated ${scen}`);
    for (const r of simulated) {
      assert(r.status === 200, `POST /api/simulate (${r.scenario}) answered ${r.status}`);
      assert(r.controllers === 'pid-adrc,smc', `${r.scenario} ran ${r.controllers}`);
    }
    const dbg = await until('the Paper view to finish drawing', async () => {
      const d = await q(() => window.quadlab.paper.debug());
      return d.runs >= 1 && !d.busy ? d : null;
    }, 60000, 200);
    assert(Object.keys(dbg.errors).length === 0, `errors: ${JSON.stringify(dbg.errors)}`);
    assert(await q(() => document.getElementById('paper-error').hidden), 'an error message is shown');
    const figs = dbg.figures.map((f) => f.n).join(',');
    assert(figs === '3,4,5,6,7,8,9,10', `figures ${figs}`);
    const thin = dbg.figures.filter((f) => !(f.points > 100));
    assert(thin.length === 0, `figures with ≤ 100 points: ${thin.map((f) => `Fig. ${f.n}: ${f.points}`).join(', ')}`);
    const captions = await q(() => [...document.querySelectorAll('#paper-view figure[data-fig] figcaption q')].map((e) => e.textContent));
    assert(captions.length === 8 && captions.every((c) => /Fig\. \d+/.test(c)), 'a figure lacks the paper\'s sentence');
    for (const exp of ['4-1', '4-2']) {
      const rows = await q((id) => {
        const t = document.getElementById(`paper-metrics-${id}`);
        return ['pid-adrc', 'smc'].map((c) => {
          const trs = [...t.querySelectorAll(`tbody tr[data-controller="${c}"]`)];
          return { c, rows: trs.length, numbers: trs.flatMap((tr) => [...tr.cells]).filter((td) => /^-?\d/.test(td.textContent)).length };
        });
      }, exp);
      for (const r of rows) assert(r.rows >= 5 && r.numbers > 5, `§${exp} metrics: ${r.c} has ${r.rows} rows, ${r.numbers} numbers`);
    }
    const tilt = await q(() => document.querySelector('#paper-metrics-4-1 tr[data-controller="pid-adrc"][data-metric="max_tilt"]')?.cells.length);
    assert(tilt, 'no max tilt row');
    assert(await q(() => !!document.querySelector('#paper-metrics-4-2 tr[data-metric="recovery_time"]')), '§4.2 has no recovery time row');
    // §4.2's disturbance rows (issue 13): the step's own effect (the run minus the same run
    // without the step: peak_deviation, recovery_time) beside the raw peak |ref − y|. The figures
    // are docs/paper-reproduction.md's (PID/ADRC, seed 1), within the table's display rounding.
    const dist = await q(() => {
      const out = {};
      for (const m of ['peak_deviation', 'recovery_time', 'peak_error']) {
        const tr = document.querySelector(`#paper-metrics-4-2 tr[data-controller="pid-adrc"][data-metric="${m}"]`);
        if (!tr) continue;
        const cells = [...tr.cells].slice(-6).map((td) => td.textContent);  // x y z φ θ ψ
        out[m] = { label: tr.cells[0].textContent, title: tr.cells[0].title, cells, v: cells.map((c) => (c === '–' ? null : Number(c))) };
      }
      return out;
    });
    const near = (v, want, tol) => v !== null && Math.abs(v - want) <= tol;
    const { peak_deviation: pd, recovery_time: rt, peak_error: pe } = dist;
    assert(pd && rt && pe, `§4.2 rows: ${Object.keys(dist).join(', ')}`);
    assert(/own effect/.test(pd.title) && /raw/.test(pe.title), `row titles: ${pd.title} | ${pe.title}`);
    // z: the attitude step moves the altitude by 2.5e-7 m, so its own peak deviation reads 0 while
    // the raw error after it (the climb's residual settling) is 4.5 cm.
    assert(pd.cells[2] === '0.000' && near(pe.v[2], 0.045, 0.001), `z: peak dev ${pd.cells[2]}, peak |e| ${pe.cells[2]}`);
    assert(near(pd.v[0], 0.086, 0.001) && near(pe.v[0], 0.125, 0.001), `x: peak dev ${pd.cells[0]}, peak |e| ${pe.cells[0]}`);
    for (const [k, dev, rec, raw] of [[3, 1.02, 0.42, 1.42], [4, 1.02, 0.42, 1.30], [5, 1.17, 0.58, 1.11]]) {
      assert(near(pd.v[k], dev, 0.01) && near(rt.v[k], rec, 0.01) && near(pe.v[k], raw, 0.01),
        `axis ${k}: peak dev ${pd.cells[k]}° (want ${dev}), recov ${rt.cells[k]} s (want ${rec}), peak |e| ${pe.cells[k]}° (want ${raw})`);
    }
    await sleep(300);
    assert(consoleErrors.length === errorsBefore, `console errors: ${consoleErrors.slice(errorsBefore).join(' | ')}`);
    // The live session went on untouched.
    const now = await api(port, 'GET', `/api/sessions/${SESSION}`);
    assert(now.scenario === live.scenario && now.t > live.t, `live session: ${live.scenario} t=${live.t} -> ${now.scenario} t=${now.t}`);
    await shot('paper-view.png');
    // The whole view at 1280 px wide: a viewport as tall as the view's content.
    const h = await q(() => document.querySelector('.topbar').offsetHeight + document.querySelector('.paper-bar').offsetHeight
      + document.querySelector('.paper-scroll').scrollHeight + 4);
    await page.setViewportSize({ width: 1280, height: Math.min(h, 6000) });
    await sleep(400);
    await shot('paper-view-full.png');
    if (args['paper-screenshot']) await page.screenshot({ path: path.resolve(args['paper-screenshot']) });
    await page.setViewportSize({ width: 1280, height: 800 });
  } finally {
    page.off('response', onResponse);
    await page.click('#btn-mode-live').catch(() => {});
  }
  await until('the live plots to have data again', () => q(() => window.quadlab.plots.debug().plots.every((p) => p.hasData)), 5000);
});

await check('the Monte Carlo panel runs a sweep and draws p5–p95 envelopes and the summary', async () => {
  try {
    await page.click('#btn-mode-paper');
    await page.fill('#sweep-seeds', '8');
    await page.fill('#sweep-duration', '3');
    await page.click('#sweep-run');
    const d = await until('the sweep to be drawn', async () => {
      const x = await q(() => window.quadlab.paper.sweep.debug());
      return x.runs >= 1 && !x.busy ? x : null;
    }, 60000, 200);
    assert(!d.error, `sweep error: ${d.error}`);
    assert(d.size === 8, `sweep size ${d.size}`);
    assert(d.plots.length === 6 && d.plots.every((p) => p.points >= 30), `envelope points: ${JSON.stringify(d.plots)}`);
    assert(d.summaryRows > 5, `summary rows: ${d.summaryRows}`);
    const ordered = await q(() => {
      const env = window.quadlab.paper.sweep.result.envelope.vehicles[0].columns;
      return Object.values(env).every((b) => b.p5.every((v, k) => v === null || (v <= b.p50[k] && b.p50[k] <= b.p95[k])));
    });
    assert(ordered, 'envelope not ordered p5 <= p50 <= p95');
    await page.evaluate(() => document.getElementById('sweep-panel').scrollIntoView());
    await shot('sweep-envelope.png');
  } finally {
    await page.click('#btn-mode-live').catch(() => {});
  }
});

// Pick a slider: an ADRC ESO gain if there is one (the issue's example), else the first one.
let sliderKey = null;
await check('moving a slider changes the server\'s parameter', async () => {
  await page.click('#tab-gains');
  const table = listOf(await api(port, 'GET', `/api/sessions/${SESSION}/params`), 'params');
  assert(table.length > 0, 'GET params returned no parameters');
  // The parameter list (the Tune-by-bandwidth sliders in the same tab are not table rows).
  const keys = await q(() => [...document.querySelectorAll('#gains-list input[type="range"]')].map((e) => e.dataset.key));
  assert(keys.length === table.filter((p) => (p.kind || 'real') !== 'bool').length,
    `${keys.length} sliders for ${table.length} parameters`);
  sliderKey = keys.find((k) => /adrc\.roll\.beta1$/.test(k)) || keys[0];
  const before = table.find((p) => p.key === sliderKey).value;
  const sel = `#pane-gains input[type="range"][data-key="${sliderKey}"]`;
  await q((s) => { const e = document.querySelector(s); e.closest('details').open = true; e.scrollIntoView(); }, sel);
  await page.focus(sel);
  for (let i = 0; i < 8; i++) await page.keyboard.press('ArrowRight');
  await page.keyboard.press('Tab');
  const after = await until(`${sliderKey} to change on the server`, async () => {
    const t = listOf(await api(port, 'GET', `/api/sessions/${SESSION}/params`), 'params');
    const v = t.find((p) => p.key === sliderKey).value;
    return v !== before ? { v } : null;
  }, 5000);
  const shown = await q((k) => Number(document.querySelector(`#pane-gains .param[data-key="${k}"] input.val`).value), sliderKey);
  const info = table.find((p) => p.key === sliderKey);
  const scale = info.unit === 'rad' ? 180 / Math.PI : 1;  // rad/s rows are bandwidths, shown in rad/s
  assert(Math.abs(shown - after.v * scale) <= Math.abs(info.step * scale) + 1e-9,
    `page shows ${shown}, server has ${after.v}`);
});

await check('a change made elsewhere shows up through event: params', async () => {
  assert(sliderKey, 'no slider from the previous check');
  const table = listOf(await api(port, 'GET', `/api/sessions/${SESSION}/params`), 'params');
  const info = table.find((p) => p.key === sliderKey);
  const target = Number((info.default + (info.max - info.default) * 0.25).toFixed(6));
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [sliderKey]: target });
  await until('the page to show the scripted value', async () => {
    const shown = await q((k) => Number(document.querySelector(`#pane-gains .param[data-key="${k}"] input.val`).value), sliderKey);
    return Math.abs(shown - target) <= Math.max(Math.abs(info.step), 1e-9);
  }, 5000);
  // Reset the group from the page: back to the default on the server.
  await q((k) => document.querySelector(`#pane-gains .param[data-key="${k}"]`).closest('details').querySelector('summary button').click(), sliderKey);
  await until('the group reset to reach the server', async () => {
    const t = listOf(await api(port, 'GET', `/api/sessions/${SESSION}/params`), 'params');
    return t.find((p) => p.key === sliderKey).value === info.default;
  }, 5000);
});

await check('a disturbance button creates the disturbance on the server and it shows in the plots', async () => {
  await page.click('#tab-dist');
  await page.fill('#dist-step-mag', '1');
  await page.fill('#dist-step-dur', '');
  await page.click('[data-dist="step-roll"]');
  const d = await until('a step on roll in GET disturbances', async () => {
    const list = listOf(await api(port, 'GET', `/api/sessions/${SESSION}/disturbances`), 'disturbances');
    return list.find((x) => x.kind === 'step' && x.channel === 'roll');
  }, 5000);
  assert(d.magnitude === 1, `magnitude ${d.magnitude}`);
  const veh = await q(() => window.quadlab.plots.adrcVehicle);
  await until('dist_roll in the plot buffer', () => q((v) => window.quadlab.plots.recentMaxAbs(v, 'dist_roll', 1) > 0.5, veh), 5000);
  await until('the disturbance in the active list', () => q(() => /step φ/.test(document.querySelector('#pane-dist .dist-list').textContent)), 3000);
  await sleep(1500);  // let the ESO's z3 rise in the plot for the artefact
  await shot('disturbance.png');
  await page.click('[data-dist="clear"]');
  await until('no disturbances left on the server', async () =>
    listOf(await api(port, 'GET', `/api/sessions/${SESSION}/disturbances`), 'disturbances').length === 0, 5000);
});

// --- tuning workbench (issue 15): web/js/workbench.js ------------------------------------------
const paramValue = async (key) => listOf(await api(port, 'GET', `/api/sessions/${SESSION}/params`), 'params').find((p) => p.key === key).value;
const K1 = 'adrc.roll.k1';

await check('a gain set saved from the page is listed after a reload and applies', async () => {
  await page.click('#tab-tune');
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K1]: 7.7 });
  await page.fill('#wb-name', 'bt set 1');
  await page.fill('#wb-note', 'from the browser test');
  await page.click('#wb-save');
  const saved = await until('the set on the server', async () => {
    try { return await api(port, 'GET', '/api/gainsets/bt%20set%201'); } catch { return null; }
  }, 5000);
  assert(saved.params[K1] === 7.7 && saved.note === 'from the browser test', JSON.stringify(saved).slice(0, 200));
  await page.reload({ waitUntil: 'load' });
  await until('live', () => q(() => window.quadlab?.connection === 'live'), 10000);
  await page.click('#tab-tune');
  await until('the set in the list', () => q(() => !!document.querySelector('#wb-sets li[data-name="bt set 1"]')), 5000);
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K1]: 6.1 });
  await page.click('#wb-sets li[data-name="bt set 1"] .wb-apply');
  await until('the set applied on the server', async () => (await paramValue(K1)) === 7.7, 5000);
});

await check('Undo and Redo (buttons, Ctrl+Z, Ctrl+Shift+Z) walk the change history', async () => {
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K1]: 8.8 });
  await until('the change in the log', () => q(() => /adrc\.roll\.k1 7\.7→8\.8/.test(document.querySelector('#wb-log')?.textContent || '')), 5000);
  await page.click('#wb-undo');
  await until('undo on the server', async () => (await paramValue(K1)) === 7.7, 5000);
  await q(() => document.activeElement?.blur());
  await page.keyboard.press('Control+Shift+Z');
  await until('redo on the server', async () => (await paramValue(K1)) === 8.8, 5000);
  await page.keyboard.press('Control+Z');
  await until('Ctrl+Z undo on the server', async () => (await paramValue(K1)) === 7.7, 5000);
  await until('the undone entry greyed', () => q(() => !!document.querySelector('#wb-log li.undone')), 5000);
  // One click on an entry returns the gains to that point (itself one change).
  const first = await q(() => [...document.querySelectorAll('#wb-log li[data-id]')].filter((li) => !li.classList.contains('undone')).at(-1)?.dataset.id);
  assert(first, 'no entry to click');
  const h0 = (await api(port, 'GET', `/api/sessions/${SESSION}/params/history`)).changes.length;
  await page.click(`#wb-log li[data-id="${first}"] button`);
  await until('a revert record', async () => {
    const h = await api(port, 'GET', `/api/sessions/${SESSION}/params/history`);
    return h.changes.at(-1).source === 'revert' && h.changes.length >= h0;
  }, 5000);
});

await check('the Compare panel runs A against B and colours the delta table', async () => {
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K1]: 12 });
  await page.selectOption('#wb-a', 'bt set 1');
  await page.fill('#wb-duration', '6');
  await page.click('#wb-run');
  await until('the delta table', () => q(() => document.querySelectorAll('#wb-delta tr[data-metric]').length > 20), 20000);
  const d = await q(() => ({
    rows: document.querySelectorAll('#wb-delta tr[data-metric]').length,
    coloured: document.querySelectorAll('#wb-delta tr.better, #wb-delta tr.worse').length,
    plots: document.querySelectorAll('#wb-plots .wb-plot canvas').length,
    roll: document.querySelector('#wb-delta tr[data-axis="roll"][data-metric="iae"]')?.className,
  }));
  assert(d.plots >= 3, `only ${d.plots} compare plots`);
  assert(d.coloured > 0 && (d.roll === 'better' || d.roll === 'worse'), JSON.stringify(d));
  await shot('compare.png');
  await page.click('#wb-revert-a');
  await until('Revert to A applied the set', async () => (await paramValue(K1)) === 7.7, 5000);
});

await check('the Compare panel: A defaults to "before my last edits", A is drawn dashed and B solid, Keep B saves B', async () => {
  // Two edits of different keys (not merged into one record): A is today's values with the
  // newest one undone, B the session as it is.
  const K2 = 'adrc.pitch.k1';
  const k2Before = await paramValue(K2);
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K1]: 6.6 });
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K2]: k2Before + 1.5 });
  await until('the newest change in the log', () => q((k) => (document.querySelector('#wb-log li[data-id]')?.textContent || '').includes(`${k} `), K2), 5000);
  await page.reload({ waitUntil: 'load' });  // a fresh page: its default A, no choice made
  await until('live', () => q(() => window.quadlab?.connection === 'live'), 10000);
  await page.click('#tab-tune');
  await until('the sets listed', () => q(() => !!document.querySelector('#wb-sets li[data-name="bt set 1"]')), 5000);
  const a0 = await q(() => { const o = document.querySelector('#wb-a').selectedOptions[0]; return `${o.value}|${o.textContent}`; });
  assert(a0 === '|before my last edits', `A defaults to ${a0}`);
  const sent = page.waitForRequest((r) => r.method() === 'POST' && new URL(r.url()).pathname === '/api/compare', { timeout: 20000 });
  await page.fill('#wb-duration', '4');
  await page.click('#wb-run');
  const spec = JSON.parse((await sent).postData());
  assert(spec.b?.session === SESSION, `B: ${JSON.stringify(spec.b)}`);
  assert(spec.a?.params && spec.a.params[K2] === k2Before && spec.a.params[K1] === 6.6,
    `A: ${K2} = ${spec.a?.params?.[K2]} (want ${k2Before}), ${K1} = ${spec.a?.params?.[K1]} (want 6.6)`);
  assert(Object.keys(spec.a.params).every((k) => /^(pid|adrc|smc|ladrc|att_pid)\./.test(k)), 'A carries non-gain keys');
  await until('the compare plots', () => q(() => window.quadlab.workbench.plots.length === 3 && !document.querySelector('#wb-keep').disabled), 20000);
  const styles = await q(() => window.quadlab.workbench.plots.map((u) => u.series.slice(1).map((s, i) => ({
    label: s.label, dash: s.dash || null, stroke: typeof s.stroke === 'function' ? s.stroke(u, i + 1) : s.stroke }))));
  for (const plot of styles) {
    assert(plot.length >= 6 && plot.length % 2 === 0, `series: ${JSON.stringify(plot)}`);
    for (let i = 0; i < plot.length; i += 2) {
      const [a, b] = [plot[i], plot[i + 1]];
      assert(/ A$/.test(a.label) && Array.isArray(a.dash) && a.dash.length > 0, `A not dashed: ${JSON.stringify(a)}`);
      assert(/ B$/.test(b.label) && (b.dash === null || b.dash.length === 0), `B not solid: ${JSON.stringify(b)}`);
      assert(a.stroke === b.stroke && a.label.slice(0, -2) === b.label.slice(0, -2), `A and B of one signal differ in colour: ${JSON.stringify([a, b])}`);
    }
  }
  // Keep B: saves the current values under the name asked for.
  page.once('dialog', (d) => d.accept('kept b'));
  await page.click('#wb-keep');
  const kept = await until('the kept set on the server', async () => {
    try { return await api(port, 'GET', '/api/gainsets/kept%20b'); } catch { return null; }
  }, 5000);
  assert(kept.params[K1] === 6.6 && kept.params[K2] === k2Before + 1.5 && kept.note === 'kept from Compare', JSON.stringify(kept).slice(0, 300));
  await until('the kept set listed', () => q(() => !!document.querySelector('#wb-sets li[data-name="kept b"]')), 5000);
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K2]: k2Before });
});

await check('the page reconnects after the server is killed and restarted on the same port', async () => {
  // A non-default value that the restarted server will not have: the page must re-fetch params.
  const table = listOf(await api(port, 'GET', `/api/sessions/${SESSION}/params`), 'params');
  const info = table.find((p) => p.key === sliderKey) || table[0];
  const odd = Number((info.default + (info.max - info.default) * 0.1).toFixed(6));
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [info.key]: odd });
  const shownOdd = () => q((k) => Number(document.querySelector(`#pane-gains .param[data-key="${k}"] input.val`)?.value), info.key);
  await until('the page to show the patched value', async () => Math.abs((await shownOdd()) - odd) <= Math.abs(info.step) + 1e-9, 5000);

  expectNetworkErrors = true;
  const killed = suite.server;
  killed.kill('SIGKILL');
  await new Promise((r) => (killed.exitCode !== null || killed.signalCode !== null ? r() : killed.once('exit', r)));
  await until('the indicator to leave "live"', () => q(() => window.quadlab.connection !== 'live'), 6000);
  await shot('disconnected.png');
  const framesBefore = await q(() => window.quadlab.frames);
  await suite.startServer();
  await until('the indicator to say live again', () => q(() => window.quadlab.connection === 'live'), 15000);
  await until('new frames', () => q((n) => window.quadlab.frames > n + 20, framesBefore), 8000);
  await until('params re-fetched after the reconnect', async () => Math.abs((await shownOdd()) - info.default) <= Math.abs(info.step) + 1e-9, 5000);
  await until('plots to have data again', () => q(() => window.quadlab.plots.debug().plots.every((p) => p.hasData)), 8000);
  expectNetworkErrors = false;
  await sleep(500);
  assert(consoleErrors.length === 0, `console errors: ${consoleErrors.join(' | ')}`);
  await shot('reconnected.png');
});

await check('after a restart the page offers the gains from before it, in one click', async () => {
  await api(port, 'PATCH', `/api/sessions/${SESSION}/params`, { [K1]: 9.3 });
  await until('the autosave', async () => {
    try { return (await api(port, 'GET', '/api/gainsets/autosave:default')).params[K1] === 9.3; } catch { return false; }
  }, 5000);
  expectNetworkErrors = true;
  const killed = suite.server;
  killed.kill('SIGKILL');
  await new Promise((r) => (killed.exitCode !== null || killed.signalCode !== null ? r() : killed.once('exit', r)));
  await suite.startServer();
  await page.reload({ waitUntil: 'load' });
  await until('live', () => q(() => window.quadlab?.connection === 'live'), 15000);
  expectNetworkErrors = false;
  assert((await paramValue(K1)) !== 9.3, 'the restarted server already has the value');
  await page.click('#tab-tune');
  await until('the restore offer', () => q(() => !document.querySelector('#wb-restore')?.hidden), 8000);
  await page.click('#wb-restore-btn');
  await until('the gains restored', async () => (await paramValue(K1)) === 9.3, 5000);
  await until('the offer gone', () => q(() => document.querySelector('#wb-restore')?.hidden), 5000);
});

if (args.screenshot) {
  // The README picture: the paper's 4.2 case (noise, then a unit step on the attitude at 10 s),
  // PID/ADRC against SMC, a few seconds after the step.
  await check('README screenshot (paper-4.2, pid-adrc vs smc)', async () => {
    await api(port, 'POST', `/api/sessions/${SESSION}/control`, { action: 'load', scenario: 'paper-4.2', controllers: ['pid-adrc', 'smc'] });
    await page.reload({ waitUntil: 'load' });
    await until('live', () => q(() => window.quadlab?.connection === 'live'), 30000);
    await page.click('#tab-gains');
    await page.selectOption('#sel-window', '30');
    const at = Number(args['screenshot-at'] || 16);
    await until(`t >= ${at} s`, () => q((t) => window.quadlab.lastFrame?.t >= t, at), (at + 30) * 1000, 200);
    // Paused there, so that the picture shows t = at s however long the back-fill takes on a
    // loaded machine (it once showed t = 61 s).
    await api(port, 'POST', `/api/sessions/${SESSION}/control`, { action: 'pause' });
    await until('the back-fill', () => q(() => {
      const b = window.quadlab.plots.buffers[0];
      return b && b.length > 0 && b.column('t', b.start)[0] < 1;
    }), 40000, 250).catch(() => console.log('screenshot: the back-fill did not reach t < 1 s'));
    await q(() => window.quadlab.plots.render());
    await sleep(500);
    await page.screenshot({ path: path.resolve(args.screenshot) });
    const t = await q(() => window.quadlab.lastFrame?.t);
    console.log(`screenshot at t = ${t?.toFixed(2)} s`);
    await api(port, 'POST', `/api/sessions/${SESSION}/control`, { action: 'resume' });
  });
}

await finish(0);

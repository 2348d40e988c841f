// QuadLab dashboard: wires the API client, the live stream and the panels together.
import { Api, Stream } from './api.js';
import { Scene3D } from './scene3d.js';
import { Plots } from './plots.js';
import { ParamsPanel } from './params_panel.js';
import { DisturbancePanel } from './disturbance_panel.js';
import { FlightPanel } from './flight_panel.js';
import { MetricsTable } from './metrics_table.js';
import { PaperView } from './paper_view.js';
import { Workbench } from './workbench.js';
import { AnalysisPanel } from './analysis_panel.js';
import { BandwidthPanel } from './bandwidth_panel.js';
import { fmt } from './units.js';
import { showTokenPrompt, applyRole } from './access.js';

const $ = (id) => document.getElementById(id);
const session = new URLSearchParams(location.search).get('session') || 'default';
const api = new Api(session);

// --- feedback -------------------------------------------------------------------------------
let toastTimer = null;
function toast(msg, kind = 'error') {
  const t = $('toast');
  t.textContent = msg;
  t.className = `toast ${kind === 'info' ? 'info' : ''}`;
  t.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { t.hidden = true; }, 5000);
}

// --- panels ---------------------------------------------------------------------------------
const scene = new Scene3D($('scene'), $('legend3d'), $('hud3d'));
const plots = new Plots($('plot-grid'));
const params = new ParamsPanel($('gains-list'), api, toast);
const analysis = new AnalysisPanel($('analysis'), api, toast);
const bandwidth = new BandwidthPanel($('bw-panel'), api, toast);
const workbench = new Workbench($('pane-tune'), api, toast);
const disturbances = new DisturbancePanel($('pane-dist'), api, toast);
const flight = new FlightPanel($('pane-flight'), api, toast, () => { plots.clear(); scene.clearTrails(); });
const metrics = new MetricsTable($('metrics'));
const paper = new PaperView($('paper-view'), api);

// Live | Paper: the Paper view runs batch simulations; the live session keeps running meanwhile.
let mode = 'live';
function setMode(m) {
  mode = m;
  $('btn-mode-live').setAttribute('aria-pressed', String(m === 'live'));
  $('btn-mode-paper').setAttribute('aria-pressed', String(m === 'paper'));
  $('live-view').hidden = m !== 'live';
  $('paper-view').hidden = m !== 'paper';
  document.body.dataset.mode = m;
  history.replaceState(null, '', location.pathname + location.search + (m === 'paper' ? '#paper' : ''));
  if (m === 'paper') paper.show();
  else plots.fit();
}
$('btn-mode-live').addEventListener('click', () => setMode('live'));
$('btn-mode-paper').addEventListener('click', () => setMode('paper'));
window.addEventListener('hashchange', () => setMode(location.hash === '#paper' ? 'paper' : 'live'));

// Live plots | Analysis in the plots panel: the Gains panel stays beside either, so the poles
// and margins follow a gain while it is dragged.
let plotView = 'plots';
function setPlotView(v) {
  plotView = v;
  $('btn-view-plots').setAttribute('aria-pressed', String(v === 'plots'));
  $('btn-view-analysis').setAttribute('aria-pressed', String(v === 'analysis'));
  $('plot-grid').hidden = v !== 'plots';
  $('analysis').hidden = v !== 'analysis';
  document.querySelector('.plots .plots-only').hidden = v !== 'plots';
  analysis.setVisible(v === 'analysis');
  if (v === 'plots') plots.fit();
}
$('btn-view-plots').addEventListener('click', () => setPlotView('plots'));
$('btn-view-analysis').addEventListener('click', () => setPlotView('analysis'));

// Gains | Tune by bandwidth in the Gains tab.
function setGainsMode(m) {
  $('btn-gains-direct').setAttribute('aria-pressed', String(m === 'direct'));
  $('btn-gains-bw').setAttribute('aria-pressed', String(m === 'bw'));
  $('gains-list').hidden = m !== 'direct';
  $('bw-panel').hidden = m !== 'bw';
  if (m === 'bw') bandwidth.refresh();
}
$('btn-gains-direct').addEventListener('click', () => setGainsMode('direct'));
$('btn-gains-bw').addEventListener('click', () => setGainsMode('bw'));

// Tabs (WAI-ARIA tabs pattern: arrow keys move between tabs).
const tabs = [...document.querySelectorAll('[role="tab"]')];
function selectTab(tab, focus = false) {
  for (const t of tabs) {
    const on = t === tab;
    t.setAttribute('aria-selected', String(on));
    t.tabIndex = on ? 0 : -1;
    $(t.getAttribute('aria-controls')).hidden = !on;
  }
  if (focus) tab.focus();
}
tabs.forEach((t, i) => {
  t.addEventListener('click', () => selectTab(t));
  t.addEventListener('keydown', (ev) => {
    const d = { ArrowRight: 1, ArrowLeft: -1 }[ev.key];
    if (d) { ev.preventDefault(); selectTab(tabs[(i + d + tabs.length) % tabs.length], true); }
  });
});

// --- run controls ---------------------------------------------------------------------------
let status = 'running';
async function control(body, what) {
  try { return await api.control(body); } catch (e) { toast(`${what} failed: ${e.message}`); return null; }
}
const pauseBtn = $('btn-pause');
pauseBtn.addEventListener('click', () => control({ action: status === 'paused' ? 'resume' : 'pause' }, 'Pause/resume'));
// One step = one recorded sample (sample_period / dt physics steps), so the plots move by one point.
$('btn-step').addEventListener('click', () => {
  const f = lastFrame;
  const steps = f && f.dt > 0 && f.sample_period > 0 ? Math.max(1, Math.round(f.sample_period / f.dt)) : 10;
  control({ action: 'step', steps }, 'Step');
});
$('btn-reset').addEventListener('click', async () => {
  if (await control({ action: 'reset' }, 'Reset')) { plots.clear(); scene.clearTrails(); }
});
$('sel-timescale').addEventListener('change', (ev) => control({ time_scale: Number(ev.target.value) }, 'Time scale'));
$('sel-window').addEventListener('change', (ev) => plots.setWindow(Number(ev.target.value)));
$('sel-axis').addEventListener('change', (ev) => plots.setAxis(ev.target.value));
$('sel-vehicle').addEventListener('change', (ev) => plots.setAdrcVehicle(Number(ev.target.value)));
$('chk-follow').addEventListener('change', (ev) => { scene.follow = ev.target.checked; });
$('chk-trail').addEventListener('change', (ev) => { scene.showTrail = ev.target.checked; });
$('btn-view-reset').addEventListener('click', () => { $('chk-follow').checked = false; scene.follow = false; scene.homeView(); });
$('dl-csv').href = api.historyUrl('csv');
$('dl-json').href = api.historyUrl('json');

document.addEventListener('keydown', (ev) => {
  const t = ev.target;
  if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
  if (mode !== 'live') return;
  if (document.body.dataset.role === 'viewer') return;  // read only (issue 20)  // the shortcuts act on the live session
  if (t instanceof HTMLInputElement || t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement || t instanceof HTMLButtonElement) return;
  if (ev.key === ' ') { ev.preventDefault(); pauseBtn.click(); }
  else if (ev.key === '.') $('btn-step').click();
  else if (ev.key === 'r') $('btn-reset').click();
});

// --- stream ---------------------------------------------------------------------------------
let lastFrame = null;
let shownFrame = null;  // the frame the text readouts and the metrics table show (~7 Hz)
let frames = 0;
let lastUiUpdate = 0;
let vehicleSig = '';
let lastRefSig = '';

function setConn(state, detail) {
  const c = $('conn');
  c.dataset.state = state;
  $('conn-text').textContent = { connecting: 'connecting…', live: 'live', reconnecting: 'reconnecting…', offline: 'offline', locked: 'token needed' }[state]
    + (detail && state !== 'live' ? ` (${detail})` : '');
  // While the server is unreachable the readouts are stale: say so instead of "running".
  const stale = state === 'offline' || state === 'reconnecting';
  document.body.classList.toggle('stale', stale);
  if (stale && lastFrame) {
    const st = $('ro-status');
    st.textContent = state === 'offline' ? 'offline' : 'no data';
    st.dataset.status = 'offline';
  } else if (state === 'live' && lastFrame) {
    updateReadouts(lastFrame);
  }
}

// The server's instance id (GET /api/health): a new one after a reconnect means the server was
// restarted and every session was reset.
let serverInstance = null;
async function checkInstance(again) {
  let h = null;
  try { h = await api.health(); } catch { return; }
  if (h?.limits?.time_scale) setTimeScales(h.limits.time_scale);
  const id = h?.instance;
  if (!id) return;
  if (again && serverInstance && id !== serverInstance) {
    notice('The server restarted: its state was reset (time, parameters, disturbances and sessions other than "default").');
  }
  serverInstance = id;
}

/** The time-scale menu: a 1-2.5-5 ladder inside the API's limits, the limits themselves included. */
function setTimeScales({ min, max }) {
  if (!(min > 0 && max >= min)) return;
  const ladder = [0.1, 0.25, 0.5, 1, 2, 4, 5, 10, 20, 50, 100].filter((v) => v > min && v < max);
  const values = [min, ...ladder, max];
  const sel = $('sel-timescale');
  const cur = Number(sel.value) || 1;
  if (!values.includes(cur) && cur >= min && cur <= max) values.push(cur);
  values.sort((a, b) => a - b);
  sel.replaceChildren(...values.map((v) => new Option(String(v), String(v), false, v === cur)));
}

// First view: a page that opens on the `default` session asks the server to restart it from
// t = 0 if nobody uses it (never changed by a request, no other page's stream, no recent read);
// the server decides, so a session a script or another page uses is never reset. Otherwise,
// on a long-settled session, a one-line hint says what to do.
let firstViewDone = false;
async function firstView() {
  if (firstViewDone || session !== 'default' || document.body.dataset.role === 'viewer') return;
  firstViewDone = true;
  try {
    const st = await api.control({ action: 'reset', if_unused: true });
    if (st?.reset) { plots.clear(); scene.clearTrails(); return; }
    if (st && st.t > 15 && st.status === 'running') {
      notice(`This session has been running for ${Math.round(st.t)} s and has settled: press a disturbance (Disturb tab) or Reset to watch the controllers work.`, 30000);
    }
  } catch { /* an older server without if_unused: nothing to do */ }
}

/** A one-line notice under the header that stays until dismissed (or `ms`). */
let noticeTimer = null;
function notice(text, ms = 20000) {
  const n = $('notice');
  $('notice-text').textContent = text;
  n.hidden = !text;
  clearTimeout(noticeTimer);
  if (text && ms) noticeTimer = setTimeout(() => { n.hidden = true; }, ms);
}
$('notice-close').addEventListener('click', () => notice(''));

// After a (re)connect the plots are back-filled from the recorded history; live samples that
// arrive while it loads are queued and replayed on top.
let backfill = null;  // {queued: [samples...]} while a history request is in flight
let needBackfill = false;

async function runBackfill(t) {
  const mine = { queued: [] };  // a later back-fill replaces `backfill`; this one keeps its own
  backfill = mine;
  try {
    const h = await api.history(t - plots.windowS - 1);  // only what the window shows
    if (backfill === mine) plots.backfill(h?.vehicles || [], mine.queued);
  } catch (e) {
    console.warn('history back-fill failed:', e.message);
  } finally {
    if (backfill === mine) backfill = null;
  }
}

function onFrame(f) {
  if (!f || !Array.isArray(f.vehicles)) return;
  frames++;
  lastFrame = f;
  plots.ingest(f);
  if (backfill && f.samples) backfill.queued.push(f.samples);
  if (needBackfill) { needBackfill = false; runBackfill(f.t); }
  scene.ingest(f);
  const sig = f.vehicles.map((v) => v.controller).join(',');
  if (sig !== vehicleSig) {
    if (vehicleSig) needBackfill = true;  // a scenario load: fetch the new session's start
    vehicleSig = sig;
    const sel = $('sel-vehicle');
    sel.replaceChildren(...f.vehicles.map((v, i) => new Option(v.controller, String(i))));
    const adrc = Math.max(0, f.vehicles.findIndex((v) => v.controller === 'pid-adrc'));
    sel.value = String(adrc);
    plots.setAdrcVehicle(adrc);
    analysis.setVehicles(f.vehicles);
    bandwidth.setVehicles(f.vehicles);
  }
  // The analysis is at hover at the reference: a new set point (or a moving reference) is a new
  // operating point, recomputed at most once a second.
  const r = f.reference;
  const refSig = r ? [r.x, r.y, r.z, r.yaw].map((v) => Number(v).toFixed(3)).join(',') : '';
  if (refSig !== lastRefSig) {
    if (lastRefSig) analysis.invalidate(1000);
    lastRefSig = refSig;
  }
  const now = performance.now();
  if (now - lastUiUpdate > 150) {  // text readouts at ~7 Hz are plenty
    lastUiUpdate = now;
    updateReadouts(f);
  }
}

function updateReadouts(f) {
  if (document.body.classList.contains('stale')) return;
  shownFrame = f;
  $('ro-time').textContent = `${f.t.toFixed(2)} s`;
  $('ro-rtf').textContent = fmt(f.rtf, 3);
  $('ro-scenario').textContent = f.scenario || '–';
  const st = $('ro-status');
  st.textContent = f.status + (f.reason ? `: ${f.reason}` : '');
  st.dataset.status = f.status;
  if (f.status !== status) {
    status = f.status;
    pauseBtn.textContent = status === 'paused' ? 'Resume' : 'Pause';
  }
  pauseBtn.setAttribute('aria-pressed', String(status === 'paused'));
  const ts = $('sel-timescale');
  if (document.activeElement !== ts && f.time_scale && Number(ts.value) !== f.time_scale) {
    if (![...ts.options].some((o) => Number(o.value) === f.time_scale)) ts.add(new Option(String(f.time_scale), String(f.time_scale)));
    ts.value = String(f.time_scale);
  }
  disturbances.update(f.disturbances, f.t);
  metrics.update(f);
  flight.sync(f);
}

async function loadStatic() {
  try {
    const [scen, ctrls] = await Promise.all([api.scenarios(), api.controllers()]);
    flight.setScenarios(scen, lastFrame?.scenario);
    flight.setControllers(ctrls, lastFrame ? lastFrame.vehicles.map((v) => v.controller) : ['pid-adrc']);
  } catch (e) {
    toast(`Could not read scenarios/controllers: ${e.message}`);
  }
}

let paramsLoaded = false;
const stream = new Stream(api.eventsUrl(), {
  onState: setConn,
  onFrame,
  onParams: (d) => { params.onEvent(d); workbench.onParams(); analysis.invalidate(); bandwidth.onParams(); },
  // A status event's vehicles carry controller and failure, not metrics: merged into the last
  // frame's vehicles (a paused session sends no new frame, so replacing them blanked the table).
  onStatus: (d) => {
    if (!d || !d.status || !lastFrame) return;
    const vehicles = (lastFrame.vehicles || []).map((v, i) => ({ ...v, ...(d.vehicles?.[i] || {}) }));
    updateReadouts({ ...lastFrame, ...d, vehicles });
  },
  onError: () => { checkAccess(); },
  onOpen: async (again) => {
    if (!again) await firstView();  // before any read: a read counts as use
    // On every (re)connect re-read what may have changed while we were away.
    if (!paramsLoaded) {
      try {
        const table = await api.params();
        params.load(table);
        bandwidth.setTable(table);
        paramsLoaded = true;
      } catch (e) { toast(`Could not read parameters: ${e.message}`); }
    } else {
      params.refresh();
    }
    loadStatic();
    workbench.refresh();
    analysis.invalidate(0);  // whatever changed while away
    bandwidth.refresh();
    needBackfill = true;
    checkInstance(again);
    if (again) toast('Reconnected to the server', 'info');
  },
});
// Access control (issue 20): who am I? A 401 means a token is needed: ask for it instead of
// trying to connect; a viewer gets the read-only page.
let roleApplied = false;
async function checkAccess() {
  try {
    const who = await api.whoami();
    if (!roleApplied) applyRole(who, notice);
    roleApplied = true;
    return true;
  } catch (e) {
    if (e.status === 401) {
      stream.stop();
      showTokenPrompt(setConn);
      return false;
    }
    return true;  // unreachable or an older server: the stream's retries handle it
  }
}
if (await checkAccess()) stream.start();

// --- animation loop: one setData per plot and one 3D render per frame ------------------------
function tick() {
  if (mode === 'live') {  // hidden otherwise; the plots catch up when the view is shown again
    plots.render();
    scene.render();
  }
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);
if (location.hash === '#paper') setMode('paper');

// Introspection for the browser tests and the console (read-only use).
window.quadlab = {
  api, plots, scene, params, disturbances, stream, paper, workbench, analysis, bandwidth,
  get mode() { return mode; },
  get frames() { return frames; },
  get lastFrame() { return lastFrame; },
  get shownFrame() { return shownFrame; },
  get connection() { return $('conn').dataset.state; },
};

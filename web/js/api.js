// HTTP client of the QuadLab server (docs/api.md): REST calls and the SSE stream.
// Everything the page does goes through here; no other module builds a URL.

/** An error answer of the server: {"error": {"code", "message", "field", "errors"}}. */
export class ApiError extends Error {
  constructor(status, body) {
    const e = (body && body.error) || {};
    super(e.message || `HTTP ${status}`);
    this.status = status;
    this.code = e.code || 'http_error';
    this.field = e.field;
    this.errors = e.errors || [];
  }
}

async function request(method, path, body, signal) {
  // Every change the page makes is recorded as coming from `page` (the change history).
  const init = { method, headers: { 'X-QuadLab-Source': 'page' } };
  if (signal) init.signal = signal;  // an aborted request rejects with an AbortError
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const res = await fetch(path, init);
  const text = await res.text();
  let data = null;
  if (text) {
    try { data = JSON.parse(text); } catch { data = text; }
  }
  if (!res.ok) throw new ApiError(res.status, data);
  return data;
}

/** Unwraps list answers that may come bare (`[...]`) or wrapped (`{"scenarios": [...]}`). */
function listOf(data, key) {
  if (Array.isArray(data)) return data;
  if (data && Array.isArray(data[key])) return data[key];
  if (data && typeof data === 'object') {
    const arr = Object.values(data).find(Array.isArray);
    if (arr) return arr;
  }
  return [];
}

export class Api {
  constructor(session = 'default') {
    this.session = session;
  }
  get base() { return `/api/sessions/${encodeURIComponent(this.session)}`; }

  health() { return request('GET', '/api/health'); }
  /** {role: "operator"|"viewer", token_required, can_write}; 401 when a token is needed. */
  whoami() { return request('GET', '/api/whoami'); }
  async scenarios() { return listOf(await request('GET', '/api/scenarios'), 'scenarios'); }
  async controllers() { return listOf(await request('GET', '/api/controllers'), 'controllers'); }
  snapshot() { return request('GET', this.base); }
  async params() { return listOf(await request('GET', `${this.base}/params`), 'params'); }
  /** `patch`: {key: value} in wire units; all applied or none (422 with `errors`). */
  patchParams(patch) { return request('PATCH', `${this.base}/params`, patch); }
  setReference(ref) { return request('POST', `${this.base}/reference`, ref); }
  async disturbances() { return listOf(await request('GET', `${this.base}/disturbances`), 'disturbances'); }
  addDisturbance(spec) { return request('POST', `${this.base}/disturbances`, spec); }
  clearDisturbances() { return request('DELETE', `${this.base}/disturbances`); }
  removeDisturbance(id) { return request('DELETE', `${this.base}/disturbances/${encodeURIComponent(id)}`); }
  /** {"action": "pause"|"resume"|"reset"|"step"|"load", ...}. */
  control(body) { return request('POST', `${this.base}/control`, body); }
  /** Recorded samples with t > `since` (s), all of them when omitted (the t = 0 sample too):
   *  {vehicles: [{controller, series: {t: [...], ...}}]}. */
  history(since) {
    const q = since === undefined ? '' : `&since=${since}`;
    return request('GET', `${this.base}/history?format=json${q}`);
  }
  historyUrl(format) { return `${this.base}/history?format=${format}`; }
  /** A batch run outside any session: {scenario, controllers, duration, seed, ...} → series + metrics. */
  simulate(spec) { return request('POST', '/api/simulate', spec); }
  eventsUrl() { return `${this.base}/events`; }
  // Tuning workbench (issue 15): gain sets, the change history, A/B comparison.
  paramHistory() { return request('GET', `${this.base}/params/history`); }
  async gainsets() { return listOf(await request('GET', '/api/gainsets'), 'gainsets'); }
  gainset(name) { return request('GET', `/api/gainsets/${encodeURIComponent(name)}`); }
  putGainSet(name, body) { return request('PUT', `/api/gainsets/${encodeURIComponent(name)}`, body); }
  deleteGainSet(name) { return request('DELETE', `/api/gainsets/${encodeURIComponent(name)}`); }
  applyGainSet(name) { return request('POST', `${this.base}/gainset`, { name }); }
  compare(spec) { return request('POST', '/api/compare', spec); }
  // Linear analysis and tuning by bandwidth (issue 16, docs/analysis.md).
  /** `spec`: {session | scenario, controller?, axes?, points?, ...}; `signal`: an AbortSignal. */
  analyze(spec, signal) { return request('POST', '/api/analyze', spec, signal); }
  /** {bandwidths: {"pid-adrc": {roll: {wo, wc, b0}, ...}, ladrc: {...}}} of the current gains. */
  bandwidths() { return request('GET', `${this.base}/params/bandwidth`); }
  /** `axes`: {roll: {wo?, wc?, b0?}, ...}: the gains of `controller` set in ONE change. */
  setBandwidths(controller, axes) { return request('POST', `${this.base}/params/bandwidth`, { controller, axes }); }
}

/**
 * The live stream with automatic reconnect. EventSource retries by itself only while the
 * server answers; a refused connection or a non-stream answer closes it for good, so every
 * error closes the source and a new one is opened after a back-off (0.5 s doubling to 4 s).
 *
 * Callbacks: onFrame(frame), onParams(data), onStatus(data), onState('connecting'|'live'|
 * 'reconnecting'|'offline', detail), onOpen(isReconnect).
 */
export class Stream {
  constructor(url, handlers) {
    this.url = url;
    this.h = handlers;
    this.es = null;
    this.delay = 500;
    this.opened = 0;
    this.timer = null;
    this.lastMessage = 0;
    this.stopped = false;
    this.failures = 0;  // errors since the last successful open
  }

  start() {
    this.stopped = false;
    this.connect();
  }

  stop() {
    this.stopped = true;
    clearTimeout(this.timer);
    if (this.es) this.es.close();
    this.es = null;
  }

  connect() {
    clearTimeout(this.timer);
    // Once a retry has failed the server is unreachable: stay "offline" while retrying.
    if (this.failures >= 2) this.h.onState?.('offline', 'retrying…');
    else this.h.onState?.(this.opened ? 'reconnecting' : 'connecting');
    const es = new EventSource(this.url);
    this.es = es;
    es.onopen = () => {
      this.delay = 500;
      this.failures = 0;
      const again = this.opened > 0;
      this.opened += 1;
      this.h.onState?.('live');
      this.h.onOpen?.(again);
    };
    const parse = (fn) => (ev) => {
      this.lastMessage = performance.now();
      let data;
      try { data = JSON.parse(ev.data); } catch { return; }
      fn?.(data);
    };
    es.addEventListener('frame', parse(this.h.onFrame));
    es.addEventListener('params', parse(this.h.onParams));
    es.addEventListener('status', parse(this.h.onStatus));
    es.onmessage = parse(this.h.onFrame);  // unnamed events: treat as frames
    es.onerror = () => {
      if (this.es !== es) return;
      es.close();
      this.es = null;
      if (this.stopped) return;
      // EventSource hides the status: the page checks whether a token is what is missing
      // (it then stops this stream and asks for one instead of "reconnecting").
      this.h.onError?.();
      this.failures += 1;
      this.h.onState?.(this.failures >= 2 ? 'offline' : 'reconnecting', `retry in ${(this.delay / 1000).toFixed(1)} s`);
      this.timer = setTimeout(() => this.connect(), this.delay);
      this.delay = Math.min(this.delay * 2, 4000);
    };
  }
}

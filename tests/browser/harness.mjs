// Shared pieces of the browser test programs (run, ux, access, analysis .mjs): argument parsing,
// a real `quadlab serve` on a free port, Debian's chromium through playwright-core, a `check()`
// runner that prints one line per check and a closing `N passed, M failed`, and `startSuite()`,
// the start-up they all share.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const HERE = path.dirname(fileURLToPath(import.meta.url));
export const CHROMIUM = '/usr/lib/chromium/chromium';
// Flags measured to work as root on this kind of machine (shared/NOTES-deps.md).
export const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
];

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export function parseArgs(argv) {
  const out = {};
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (!a.startsWith('--')) continue;
    const key = a.slice(2);
    const next = argv[i + 1];
    if (next === undefined || next.startsWith('--')) out[key] = true;
    else { out[key] = next; i++; }
  }
  return out;
}

export function fail(msg) {
  console.error(`browser tests: ${msg}`);
  console.log('0 passed, 1 failed');
  process.exit(1);
}

/** Checks the prerequisites and returns {QUADLAB, WEB_ROOT, ARTIFACTS, chromium, args}. */
export async function setup(argv) {
  const args = parseArgs(argv);
  if (!args.quadlab || !args['web-root']) fail('usage: node <test>.mjs --quadlab <binary> --web-root <dir> [--artifacts <dir>]');
  const QUADLAB = path.resolve(args.quadlab);
  const WEB_ROOT = path.resolve(args['web-root']);
  const ARTIFACTS = path.resolve(args.artifacts || path.join(process.cwd(), 'artifacts'));
  if (!fs.existsSync(QUADLAB)) fail(`quadlab binary not found at ${QUADLAB} (build it first)`);
  if (!fs.existsSync(CHROMIUM)) fail(`chromium not found at ${CHROMIUM}: install Debian's package (apt-get install chromium)`);
  if (!fs.existsSync(path.join(WEB_ROOT, 'index.html'))) fail(`no index.html in --web-root ${WEB_ROOT}`);
  for (const dep of ['three/build/three.module.js', 'uplot/dist/uPlot.esm.js']) {
    if (!fs.existsSync(path.join(WEB_ROOT, 'node_modules', dep))) fail(`${path.join(WEB_ROOT, 'node_modules', dep)} missing: run \`npm ci\` in ${WEB_ROOT}`);
  }
  let chromium;
  try { ({ chromium } = await import('playwright-core')); } catch { fail(`playwright-core is not installed: run \`npm ci\` in ${HERE}`); }
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  return { args, QUADLAB, WEB_ROOT, ARTIFACTS, chromium };
}

export function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.unref();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

/** `quadlab serve` on `port`; resolves once /api/health answers. */
// Its own data folder (gain sets), never the user's ~/.local/share/quadlab; removed at exit.
const DATA_DIR = fs.mkdtempSync(path.join(os.tmpdir(), 'quadlab-ux-data-'));
process.on('exit', () => { try { fs.rmSync(DATA_DIR, { recursive: true, force: true }); } catch { /* gone */ } });

export async function startServer({ QUADLAB, WEB_ROOT }, port, log, extra = []) {
  const data = extra.includes('--data') ? [] : ['--data', DATA_DIR];
  const child = spawn(QUADLAB, ['serve', '--port', String(port), '--web-root', WEB_ROOT, ...data, ...extra], { stdio: ['ignore', 'pipe', 'pipe'] });
  child.stdout.pipe(log, { end: false });
  child.stderr.pipe(log, { end: false });
  let exited = null;
  child.on('exit', (code, sig) => { exited = { code, sig }; });
  const deadline = Date.now() + 20000;
  while (Date.now() < deadline) {
    if (exited) throw new Error(`quadlab serve exited early (${JSON.stringify(exited)}); see ${log.path}`);
    try {
      const r = await fetch(`http://127.0.0.1:${port}/api/health`);
      if (r.ok) return child;
    } catch { /* not up yet */ }
    await sleep(100);
  }
  child.kill('SIGKILL');
  throw new Error(`quadlab serve did not answer /api/health on port ${port} within 20 s`);
}

export async function stopServer(child, signal = 'SIGTERM') {
  if (!child || child.exitCode !== null || child.signalCode !== null) return;
  const done = new Promise((r) => child.once('exit', r));
  child.kill(signal);
  const t = setTimeout(() => child.kill('SIGKILL'), 5000);
  await done;
  clearTimeout(t);
}

/** fetch against the server; throws on a non-2xx answer unless `raw`. */
export async function api(port, method, p, body, { raw = false } = {}) {
  const init = { method, headers: {} };
  if (body !== undefined) { init.headers['Content-Type'] = 'application/json'; init.body = JSON.stringify(body); }
  const r = await fetch(`http://127.0.0.1:${port}${p}`, init);
  const text = await r.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch { data = text; }
  if (raw) return { status: r.status, data };
  if (!r.ok) throw new Error(`${method} ${p} -> ${r.status} ${text.slice(0, 200)}`);
  return data;
}

export async function until(what, fn, timeoutMs = 8000, everyMs = 100) {
  const deadline = Date.now() + timeoutMs;
  let last;
  while (Date.now() < deadline) {
    try { last = await fn(); if (last) return last; } catch (e) { last = e; }
    await sleep(everyMs);
  }
  throw new Error(`timed out after ${timeoutMs / 1000} s waiting for ${what}${last instanceof Error ? ` (${last.message})` : ''}`);
}

export function assert(cond, msg) { if (!cond) throw new Error(msg); }

/** The check runner: `check(name, fn)`, `results`, `summary()`. `only`: a regex on names. */
export function runner(only) {
  const results = [];
  const re = only ? new RegExp(only, 'i') : null;
  async function check(name, fn) {
    if (re && !re.test(name)) return;
    const t0 = Date.now();
    try {
      await fn();
      results.push({ name, ok: true });
      console.log(`PASS ${name} (${((Date.now() - t0) / 1000).toFixed(1)} s)`);
    } catch (e) {
      results.push({ name, ok: false, error: e.message });
      console.log(`FAIL ${name}: ${e.message}`);
    }
  }
  return { check, results };
}

/**
 * The start-up every test program shares: the prerequisites (setup), the check runner (`--only
 * REGEX`), a free port, the server's log in ARTIFACTS/`log`, a watchdog of `watchdogS` seconds,
 * `quadlab serve` (with `serverArgs`) and chromium (shown with `--headed`). `name` is what the
 * watchdog's FAIL line calls the program. Returns the suite:
 *   {env, args, ARTIFACTS, check, results, port, base, browser, server, startServer, finish}
 * `suite.server` is the running server; `suite.startServer()` starts it again on the same port
 * (after a check killed it) and replaces `suite.server`. `finish(code)` closes the browser, stops
 * the server, prints `N passed, M failed` and exits, non-zero on any failure (or when `code` is
 * non-zero and no check failed).
 */
export async function startSuite({ name, log, watchdogS, serverArgs = [] }) {
  const env = await setup(process.argv.slice(2));
  const { args, ARTIFACTS } = env;
  const { check, results } = runner(args.only);
  const port = await freePort();
  const serverLog = fs.createWriteStream(path.join(ARTIFACTS, log));
  const suite = { env, args, ARTIFACTS, check, results, port, base: `http://127.0.0.1:${port}`, browser: null, server: null };

  const watchdog = setTimeout(() => { console.log(`FAIL watchdog: ${name} took over ${watchdogS} s`); finish(1); }, watchdogS * 1000);
  async function finish(code) {
    clearTimeout(watchdog);
    try { await suite.browser?.close(); } catch { /* ignore */ }
    await stopServer(suite.server).catch(() => {});
    const passed = results.filter((r) => r.ok).length;
    const failed = results.length - passed + (code && results.every((r) => r.ok) ? 1 : 0);
    console.log(`${passed} passed, ${failed} failed`);
    process.exit(failed ? 1 : 0);
  }
  suite.finish = finish;
  suite.startServer = async () => { suite.server = await startServer(env, port, serverLog, serverArgs); return suite.server; };

  try {
    await suite.startServer();
  } catch (e) {
    console.log(`FAIL server starts: ${e.message}`);
    results.push({ name: 'server starts', ok: false });
    await finish(1);
  }
  suite.browser = await env.chromium.launch({ executablePath: CHROMIUM, headless: !args.headed, args: CHROMIUM_ARGS });
  return suite;
}

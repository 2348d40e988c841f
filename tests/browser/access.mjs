// Browser tests of access control (issue 20, docs/security.md), on loopback with --token: the
// "token needed" prompt instead of "reconnecting", the link → 303 → HttpOnly cookie flow (the
// address bar loses the token; fetch, downloads and the EventSource then work with the cookie),
// and the viewer's read-only page.
//
//   node tests/browser/access.mjs --quadlab build/quadlab --web-root web --artifacts build/artifacts [--headed]
//
// Prints one line per check and a closing `N passed, M failed`; exits non-zero on failure.
import fs from 'node:fs';
import path from 'node:path';
import { startSuite, until, assert, sleep } from './harness.mjs';

const OP = 'browser-operator-token-0123456789';
const VIEWER = 'browser-viewer-token-0123456789';
const suite = await startSuite({ name: 'browser access tests', log: 'browser-access-server.log', watchdogS: 240, serverArgs: ['--token', OP, '--viewer-token', VIEWER, '--log'] });
const { ARTIFACTS, check, port, base, browser, finish } = suite;

async function newPage() {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  const streams = [];
  page.on('request', (r) => { if (/\/events$/.test(r.url())) streams.push(r.url()); });
  const q = (fn, arg) => page.evaluate(fn, arg);
  return { context, page, q, errors, streams, shot: (n) => page.screenshot({ path: path.join(ARTIFACTS, n) }) };
}

await check('1 no token: the page says "token needed" and offers a field instead of looping on reconnecting', async () => {
  const p = await newPage();
  try {
    await p.page.goto(`${base}/`, { waitUntil: 'load' });
    await until('the prompt', () => p.q(() => !document.getElementById('auth').hidden), 8000);
    await sleep(3000);  // a page that looped would retry its stream in this time
    const st = await p.q(() => ({
      conn: document.getElementById('conn-text').textContent,
      state: window.quadlab?.connection,
      focused: document.activeElement?.id,
      title: document.getElementById('auth-title').textContent,
    }));
    assert(st.conn === 'token needed', `connection text: "${st.conn}"`);
    assert(/token needed/i.test(st.title), `prompt title: ${st.title}`);
    assert(st.focused === 'auth-token', `focus on ${st.focused}`);
    assert(p.streams.length === 0, `${p.streams.length} event-stream requests while locked`);
    await p.shot('access-prompt.png');
    // A wrong token: back on the page, the prompt says it was not accepted.
    await p.page.fill('#auth-token', 'this-is-not-the-token-0123456789');
    await Promise.all([p.page.waitForNavigation({ waitUntil: 'load' }), p.page.click('#auth-submit')]);
    await until('the prompt again', () => p.q(() => !document.getElementById('auth').hidden), 8000);
    const err = await p.q(() => document.getElementById('auth-error').textContent);
    assert(/not accepted/.test(err), `error line: "${err}"`);
    // The operator link pasted whole: the page goes live, its stream works with the cookie.
    await p.page.fill('#auth-token', `${base}/?token=${OP}`);
    await Promise.all([p.page.waitForNavigation({ waitUntil: 'load' }), p.page.click('#auth-submit')]);
    await until('the page to go live', () => p.q(() => window.quadlab?.connection === 'live'), 10000);
    await until('frames over the cookie-authenticated EventSource', () => p.q(() => window.quadlab.frames >= 5), 10000);
    assert(!p.page.url().includes('token'), `address bar: ${p.page.url()}`);
    assert(await p.q(() => document.getElementById('auth').hidden), 'the prompt is still shown');
    assert(p.errors.length === 0, p.errors.join('; '));
  } finally { await p.context.close(); }
});

await check('2 link: /?token= answers 303 to / with an HttpOnly SameSite=Strict cookie named per port; fetch and downloads then work', async () => {
  const p = await newPage();
  try {
    await p.page.goto(`${base}/?token=${OP}&session=default`, { waitUntil: 'load' });
    await until('the page to go live', () => p.q(() => window.quadlab?.connection === 'live'), 10000);
    assert(p.page.url() === `${base}/?session=default`, `address bar: ${p.page.url()}`);
    const cookies = await p.context.cookies();
    const c = cookies.find((x) => x.name === `quadlab-token-${port}`);
    assert(c, `cookies: ${JSON.stringify(cookies.map((x) => x.name))}`);
    assert(c.httpOnly && c.sameSite === 'Strict' && c.path === '/', JSON.stringify(c));
    assert(!(await p.q(() => document.cookie)).includes(OP), 'the token is readable by scripts');
    const r = await p.q(async () => {
      const who = await (await fetch('/api/whoami')).json();
      const csv = await fetch(window.quadlab.api.historyUrl('csv'));
      return { who, csv: csv.status, head: (await csv.text()).slice(0, 20) };
    });
    assert(r.who.role === 'operator' && r.who.token_required === true, JSON.stringify(r.who));
    assert(r.csv === 200 && /^t,/.test(r.head), `download: ${r.csv} ${r.head}`);
  } finally { await p.context.close(); }
});

await check('3 viewer: watches live, the controls that change things are inert and say why; a write answers 403 forbidden_role', async () => {
  const p = await newPage();
  try {
    await p.page.goto(`${base}/?token=${VIEWER}`, { waitUntil: 'load' });
    await until('the page to go live', () => p.q(() => window.quadlab?.connection === 'live'), 10000);
    await until('frames', () => p.q(() => window.quadlab.frames >= 5), 10000);
    const st = await p.q(() => ({
      role: document.body.dataset.role,
      inert: ['pane-flight', 'pane-dist', 'pane-gains', 'pane-tune'].map((id) => document.getElementById(id).inert),
      runInert: document.querySelector('.runctl').inert,
      badge: !document.getElementById('role-badge').hidden,
      notice: document.getElementById('notice-text').textContent,
      paper: document.getElementById('btn-mode-paper').disabled,
    }));
    assert(st.role === 'viewer', `role ${st.role}`);
    assert(st.inert.every(Boolean) && st.runInert, `inert: ${JSON.stringify(st)}`);
    assert(st.badge && st.paper, JSON.stringify(st));
    assert(/operator link/.test(st.notice), `notice: ${st.notice}`);
    await p.shot('access-viewer.png');
    const before = await p.q(() => window.quadlab.lastFrame.status);
    await p.page.keyboard.press(' ');  // the pause shortcut does nothing for a viewer
    await sleep(500);
    assert((await p.q(() => window.quadlab.lastFrame.status)) === before, 'Space paused the session');
    const w = await p.q(async () => {
      const r = await fetch('/api/sessions/default/control', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"action":"pause"}' });
      return { status: r.status, body: await r.json() };
    });
    assert(w.status === 403 && w.body.error.code === 'forbidden_role', JSON.stringify(w));
    assert(p.errors.length === 0, p.errors.join('; '));
  } finally { await p.context.close(); }
});

await check('4 the server log shows neither token', async () => {
  await sleep(300);
  const text = fs.readFileSync(path.join(ARTIFACTS, 'browser-access-server.log'), 'utf8');
  const lines = text.split('\n').filter((l) => /->/.test(l));
  assert(lines.length > 10, `${lines.length} access-log lines`);
  for (const l of lines) assert(!l.includes(OP) && !l.includes(VIEWER), `log line shows a token: ${l}`);
});

await finish(0);

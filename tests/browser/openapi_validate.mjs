// The served OpenAPI document, checked by a real validator (@apidevtools/swagger-parser 12.x,
// which runs on Node 20): it must be a valid OpenAPI 3 document whose every $ref resolves.
// That it lists exactly the routes the server serves is checked in C++ against the route table
// (tests/server/server_test.cpp, OpenApiListsEveryRouteAndParameter).
//
//   node tests/browser/openapi_validate.mjs --quadlab build/quadlab
//
// Prints one PASS/FAIL line per check and a closing `N passed, M failed`; exits non-zero on failure.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';

const arg = (name) => { const i = process.argv.indexOf(`--${name}`); return i > 0 ? process.argv[i + 1] : undefined; };
const QUADLAB = arg('quadlab');
let passed = 0, failed = 0;
const report = (ok, name, why = '') => { ok ? passed++ : failed++; console.log(`${ok ? 'PASS' : 'FAIL'} ${name}${why ? `: ${why}` : ''}`); };
const finish = () => { console.log(`${passed} passed, ${failed} failed`); process.exit(failed ? 1 : 0); };

if (!QUADLAB || !fs.existsSync(QUADLAB)) { report(false, 'usage', 'node openapi_validate.mjs --quadlab <binary>'); finish(); }
let SwaggerParser;
try { ({ default: SwaggerParser } = await import('@apidevtools/swagger-parser')); } catch {
  report(false, 'setup', 'npm ci in tests/browser (@apidevtools/swagger-parser is missing)'); finish();
}

const port = await new Promise((resolve, reject) => {
  const s = net.createServer(); s.on('error', reject);
  s.listen(0, '127.0.0.1', () => { const { port: p } = s.address(); s.close(() => resolve(p)); });
});
const data = fs.mkdtempSync(path.join(os.tmpdir(), 'quadlab-openapi-'));
const child = spawn(QUADLAB, ['serve', '--port', String(port), '--data', data], { stdio: ['ignore', 'ignore', 'inherit'] });
const stop = () => { try { child.kill('SIGTERM'); } catch { /* gone */ } fs.rmSync(data, { recursive: true, force: true }); };
process.on('exit', stop);

let doc = null;
for (const deadline = Date.now() + 20000; Date.now() < deadline && !doc;) {
  try {
    const r = await fetch(`http://127.0.0.1:${port}/api/openapi.json`);
    if (r.ok) doc = await r.json();
  } catch { await new Promise((r) => setTimeout(r, 100)); }
}
report(doc !== null, 'the server answers GET /api/openapi.json');
if (!doc) finish();

try {
  // validate() dereferences, so it gets a copy; the original is kept for the counts below.
  const api = await SwaggerParser.validate(structuredClone(doc));
  report(true, `swagger-parser validates the document (OpenAPI ${api.openapi}, ${Object.keys(api.paths).length} paths)`);
} catch (e) {
  report(false, 'swagger-parser validates the document', e.message.slice(0, 2000));
}
// Every operation has an operationId, unique across the document, and a success response.
const ids = new Map();
for (const [p, ops] of Object.entries(doc.paths || {})) {
  for (const [m, op] of Object.entries(ops)) {
    if (!op.operationId) report(false, `${m.toUpperCase()} ${p} has an operationId`);
    else if (ids.has(op.operationId)) report(false, `operationId ${op.operationId} is unique`, `${ids.get(op.operationId)} and ${m} ${p}`);
    else ids.set(op.operationId, `${m} ${p}`);
    if (!Object.keys(op.responses || {}).some((c) => /^2\d\d$/.test(c))) report(false, `${m.toUpperCase()} ${p} documents a 2xx response`);
  }
}
report(ids.size > 20, `every operation has a unique operationId (${ids.size})`);
finish();

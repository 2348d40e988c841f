// Access control on the page (issue 20, docs/security.md): the "token needed" prompt when the
// server answers 401, and the viewer role (read-only: the controls that change things are
// disabled, and the page says why). The token itself never reaches this script: the server
// keeps it in an HttpOnly cookie set by GET /?token=..., which fetch, downloads and
// EventSource send by themselves.

const $ = (id) => document.getElementById(id);
const TRIED = 'quadlab-token-tried';

/** The token in what the user pasted: a whole link (…/?token=X) or the token alone. */
export function tokenFrom(text) {
  const s = String(text || '').trim();
  if (!s) return '';
  if (s.includes('token=')) {
    try { return new URL(s, location.href).searchParams.get('token') || ''; } catch { /* below */ }
    const m = s.match(/token=([^&#\s]+)/);
    return m ? decodeURIComponent(m[1]) : '';
  }
  return s;
}

/** Shows the prompt (instead of "reconnecting…"); submitting goes through GET /?token=. */
export function showTokenPrompt(setConn) {
  setConn?.('locked');
  const box = $('auth');
  if (!box || !box.hidden) return;
  box.hidden = false;
  const err = $('auth-error');
  // A token tried a moment ago that brought us back here was not accepted.
  err.textContent = sessionStorage.getItem(TRIED) ? 'That token was not accepted by this server.' : '';
  sessionStorage.removeItem(TRIED);
  const input = $('auth-token');
  input.focus();
  $('auth-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const t = tokenFrom(input.value);
    if (!t) { err.textContent = 'Paste the link or the token printed by quadlab serve.'; return; }
    sessionStorage.setItem(TRIED, '1');
    const q = new URLSearchParams(location.search);
    q.delete('token');
    q.set('token', t);
    location.assign(`/?${q.toString()}${location.hash}`);
  });
}

/** A viewer watches and reads: every control that changes something is made inert. */
export function applyRole(who, notice) {
  sessionStorage.removeItem(TRIED);
  const role = who?.role || 'operator';
  document.body.dataset.role = role;
  if (role !== 'viewer') return;
  const why = 'Viewer link: you can watch the session, its plots and metrics, and read the API. '
    + 'Changing gains, disturbances, the flight, sessions and batch runs needs the operator link.';
  for (const id of ['pane-flight', 'pane-dist', 'pane-gains', 'pane-tune']) {
    const pane = $(id);
    if (!pane) continue;
    pane.inert = true;
    pane.title = why;
  }
  const run = document.querySelector('.runctl');
  if (run) { run.inert = true; run.title = why; }
  const paperBtn = $('btn-mode-paper');
  if (paperBtn) { paperBtn.disabled = true; paperBtn.title = 'The Paper view runs batch simulations: operator link only'; }
  const badge = $('role-badge');
  if (badge) { badge.hidden = false; badge.title = why; }
  notice?.(why, 0);
}

// Access to a server started with --token: its API answers 401 until the page shows the token.
// The page asks for it once and trades it (POST /api/session) for the server's HttpOnly,
// SameSite cookie, which the browser then sends with every API request, the stream's
// WebSocket upgrade and the download links; the page never keeps the token itself.

const dialog = () => document.getElementById('token-dialog');

/** Resolves once the API answers without 401, asking for the token as often as it is wrong. */
export async function ensureAccess() {
  let error = '';
  for (;;) {
    const r = await fetch('/api/health').catch(() => null);
    if (!r || r.status !== 401) return;
    const token = await askToken(error);
    const s = await fetch('/api/session', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ token }),
    }).catch(() => null);
    error = s && s.status === 401 ? 'wrong token' : s && s.ok ? '' : `could not sign in (${s ? `HTTP ${s.status}` : 'server unreachable'})`;
  }
}

/** Shows the token prompt (with `error` under it, if any) until a token is entered. */
function askToken(error) {
  const d = dialog();
  const input = d.querySelector('#token-input');
  d.querySelector('#token-error').textContent = error;
  input.value = '';
  return new Promise((resolve) => {
    const submit = (e) => {
      e.preventDefault();
      const token = input.value.trim();
      if (!token) return;
      d.querySelector('form').removeEventListener('submit', submit);
      d.close();
      resolve(token);
    };
    d.querySelector('form').addEventListener('submit', submit);
    d.addEventListener('cancel', (e) => e.preventDefault(), { once: true });
    d.showModal();
    input.focus();
  });
}

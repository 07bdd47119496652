// Client for the `mocapdb serve` JSON API (/work/notes/api.md is the contract). Every call
// returns the parsed JSON or throws an ApiError carrying the server's {"error": ...} message and
// the HTTP status, so the page can show what went wrong without guessing.
//
// A server with --tokens answers 401 without a token: the page asks for one once (main.js) and
// keeps it for the tab in sessionStorage (gone when the tab closes; never in localStorage or a
// cookie), and every request sends it as `Authorization: Bearer`.

const kTokenKey = 'mocapdb.token';

export function token() {
  try {
    return sessionStorage.getItem(kTokenKey) || '';
  } catch {
    return ''; // storage disabled: the user is asked again
  }
}

export function setToken(value) {
  try {
    if (value) sessionStorage.setItem(kTokenKey, value);
    else sessionStorage.removeItem(kTokenKey);
  } catch {
    // storage disabled: the token lives until the page reloads
  }
  memoryToken = value || '';
}

let memoryToken = '';

export class ApiError extends Error {
  constructor(message, status) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
  }
}

async function request(method, path, { json, body, contentType } = {}) {
  const init = { method, headers: {} };
  const bearer = token() || memoryToken;
  if (bearer) init.headers.Authorization = `Bearer ${bearer}`;
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers['Content-Type'] = 'application/json';
  } else if (body !== undefined) {
    init.body = body;
    init.headers['Content-Type'] = contentType || 'application/octet-stream';
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (err) {
    throw new ApiError(`${method} ${path}: server unreachable (${err.message})`, 0);
  }
  const text = await response.text();
  let data = null;
  if (text) {
    try {
      data = JSON.parse(text);
    } catch {
      // A non-JSON body (proxy error page, truncated reply) is reported as such below.
    }
  }
  if (!response.ok) {
    const detail = data && data.error ? data.error : text.slice(0, 200) || response.statusText;
    throw new ApiError(`${method} ${path}: ${response.status} ${detail}`, response.status);
  }
  if (data === null) {
    throw new ApiError(`${method} ${path}: reply is not JSON`, response.status);
  }
  return data;
}

// GET /api/archive: path, motion count, configuration and the distinct values of each label key.
export function getArchive() {
  return request('GET', '/api/archive');
}

// GET /api/motions with an optional SQL filter (same syntax as `mocapdb list --where`).
export function listMotions({ where = '', limit = 0, offset = 0 } = {}) {
  const params = new URLSearchParams();
  if (where) params.set('where', where);
  if (limit > 0) params.set('limit', String(limit));
  if (offset > 0) params.set('offset', String(offset));
  const qs = params.toString();
  return request('GET', '/api/motions' + (qs ? '?' + qs : ''));
}

// Poses for playback of a motion reference: {"id": N} or {"upload": "u1"}.
export function getPoses(ref) {
  if (ref.upload !== undefined) {
    return request('GET', `/api/uploads/${encodeURIComponent(ref.upload)}/poses`);
  }
  return request('GET', `/api/motions/${encodeURIComponent(ref.id)}/poses`);
}

// POST /api/uploads with the raw BVH text; returns {"upload", "name", "frames", "fps", "joints"}.
export function uploadClip(file) {
  const qs = new URLSearchParams({ name: file.name }).toString();
  return request('POST', '/api/uploads?' + qs, { body: file, contentType: 'application/octet-stream' });
}

// POST /api/query: the same JSON as `mocapdb query --json --path`.
export function runQuery(params) {
  return request('POST', '/api/query', { json: params });
}

// POST /api/compare: score, segment, path and the (pooled) local cost / cosine matrix.
export function compare(params) {
  return request('POST', '/api/compare', { json: params });
}

// POST /api/motions/ID/suggested_labels/KEY/accept or .../reject (a --write server): {action,
// key, value, motion} with the motion as it is afterwards.
export function decideSuggestion(id, key, action) {
  return request('POST', `/api/motions/${encodeURIComponent(id)}/suggested_labels/` +
    `${encodeURIComponent(key)}/${action === 'accept' ? 'accept' : 'reject'}`);
}

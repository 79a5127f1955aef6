// Thin client for tagsight's HTTP API v1 (DESIGN section 3). Every failure becomes an ApiError
// whose message is the server's problem+json `detail`, ready to show to the user.

export class ApiError extends Error {
  constructor(status, title, detail) {
    super(detail || title || `request failed with status ${status}`);
    this.status = status;
    this.title = title;
  }
}

// The API token, asked for once and kept for the browser session only (sessionStorage): it is
// gone when the tab closes, and never in a URL except the WebSocket's, which cannot send headers.
const TOKEN_KEY = 'tagsight.token';

export function apiToken() {
  return sessionStorage.getItem(TOKEN_KEY);
}

/** Asks for a token after a 401; false if the user gave none. */
function askForToken(rejected) {
  const question = rejected
    ? 'That token was refused. Paste a tagsight API token (tagsight token create):'
    : 'This tagsight server needs an API token. Paste one (tagsight token create):';
  const answer = window.prompt(question);
  if (!answer || !answer.trim()) return false;
  sessionStorage.setItem(TOKEN_KEY, answer.trim());
  return true;
}

/** Headers every API call sends: the token when there is one. */
export function authHeaders() {
  const token = apiToken();
  return token ? { Authorization: `Bearer ${token}` } : {};
}

/**
 * Calls the API. `json` is sent as a JSON body; `body` with `contentType` is sent as is.
 * Resolves to the decoded JSON answer (or null for an empty answer). A 401 asks for a token
 * and tries once more with it.
 */
export async function request(path, options = {}) {
  try {
    return await send(path, options);
  } catch (error) {
    if (error.status !== 401 || !askForToken(apiToken() !== null)) throw error;
    return send(path, options);
  }
}

async function send(path, { method = 'GET', json, body, contentType, signal } = {}) {
  const headers = { Accept: 'application/json', ...authHeaders() };
  let payload = body;
  if (json !== undefined) {
    headers['Content-Type'] = 'application/json';
    payload = JSON.stringify(json);
  } else if (contentType) {
    headers['Content-Type'] = contentType;
  }
  let response;
  try {
    response = await fetch(path, { method, headers, body: payload, signal });
  } catch (error) {
    if (error.name === 'AbortError') throw error;
    throw new ApiError(0, 'Network error', 'tagsight cannot be reached: check the connection.');
  }
  const text = await response.text();
  let data = null;
  let isJson = !text;
  if (text) {
    try {
      data = JSON.parse(text);
      isJson = true;
    } catch {
      data = null;
    }
  }
  if (response.ok && !isJson) {
    throw new ApiError(response.status, 'Unexpected answer', `${path} did not answer with JSON: is this server too old for this page?`);
  }
  if (!response.ok) {
    const detail = data && (data.detail || data.title);
    throw new ApiError(response.status, data && data.title, detail || `${response.status} ${response.statusText}`);
  }
  return data;
}

const site = (id) => `/api/v1/sites/${encodeURIComponent(id)}`;

export const api = {
  sites: () => request('/api/v1/sites'),
  site: (id) => request(site(id)),
  createSite: (fields) => request('/api/v1/sites', { method: 'POST', json: fields }),
  readers: (id) => request(`${site(id)}/readers`),
  createReader: (id, fields) => request(`${site(id)}/readers`, { method: 'POST', json: fields }),
  deleteReader: (id, readerId) =>
    request(`${site(id)}/readers/${encodeURIComponent(readerId)}`, { method: 'DELETE' }),
  fingerprints: (id, survey) =>
    request(`${site(id)}/fingerprints${survey ? `?survey=${encodeURIComponent(survey)}` : ''}`),
  createFingerprint: (id, fields) => request(`${site(id)}/fingerprints`, { method: 'POST', json: fields }),
  deleteFingerprint: (id, fingerprintId) =>
    request(`${site(id)}/fingerprints/${encodeURIComponent(fingerprintId)}`, { method: 'DELETE' }),
  importFingerprintsCsv: (id, csvText) =>
    request(`${site(id)}/fingerprints/import`, { method: 'POST', body: csvText, contentType: 'text/csv' }),
  evaluation: (id) => request(`${site(id)}/fingerprints/evaluation`),
  tune: (id) => request(`${site(id)}/tune`, { method: 'POST' }),
  startCapture: (id, fields) => request(`${site(id)}/captures`, { method: 'POST', json: fields }),
  capture: (id, captureId) => request(`${site(id)}/captures/${encodeURIComponent(captureId)}`),
  objects: (id) => request(`${site(id)}/objects`),
  cameras: (id) => request(`${site(id)}/cameras`),
  devices: (id) => request(`${site(id)}/devices`),
  /** The site's GeoJSON plan, or null when it has none yet (404). */
  floorplan: async (id) => {
    try {
      return await request(`${site(id)}/floorplan`);
    } catch (error) {
      if (error.status === 404) return null;
      throw error;
    }
  },
  putFloorplan: (id, plan) => request(`${site(id)}/floorplan`, { method: 'PUT', json: plan }),
  /** The camera's newest processed frame, or null before any (404). */
  latestFrame: async (cameraId) => {
    try {
      return await request(`/api/v1/cameras/${encodeURIComponent(cameraId)}/frames/latest`);
    } catch (error) {
      if (error.status === 404) return null;
      throw error;
    }
  },
  /** The frame's image as a blob: an <img src> could not send the token. */
  frameImage: async (cameraId, frameId) => {
    const path = `/api/v1/cameras/${encodeURIComponent(cameraId)}/frames/${encodeURIComponent(frameId)}/rgb`;
    const response = await fetch(path, { headers: authHeaders() });
    if (!response.ok) throw new ApiError(response.status, response.statusText, `no image for frame ${frameId}`);
    return response.blob();
  },
  streamUrl: (id) => {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const token = apiToken();
    const query = token ? `?access_token=${encodeURIComponent(token)}` : '';
    return `${scheme}//${location.host}${site(id)}/stream${query}`;
  },
};

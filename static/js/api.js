// Thin client for tagsight's HTTP API v1 (DESIGN section 3). Every failure becomes an ApiError
// whose message is the server's problem+json `detail`, ready to show to the user.

export class ApiError extends Error {
  constructor(status, title, detail) {
    super(detail || title || `request failed with status ${status}`);
    this.status = status;
    this.title = title;
  }
}

/**
 * Calls the API. `json` is sent as a JSON body; `body` with `contentType` is sent as is.
 * Resolves to the decoded JSON answer (or null for an empty answer).
 */
export async function request(path, { method = 'GET', json, body, contentType, signal } = {}) {
  const headers = { Accept: 'application/json' };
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
  startCapture: (id, fields) => request(`${site(id)}/captures`, { method: 'POST', json: fields }),
  capture: (id, captureId) => request(`${site(id)}/captures/${encodeURIComponent(captureId)}`),
  objects: (id) => request(`${site(id)}/objects`),
  cameras: (id) => request(`${site(id)}/cameras`),
  devices: (id) => request(`${site(id)}/devices`),
  frameImageUrl: (cameraId, frameId) =>
    `/api/v1/cameras/${encodeURIComponent(cameraId)}/frames/${encodeURIComponent(frameId)}/rgb`,
  streamUrl: (id) => {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    return `${scheme}//${location.host}${site(id)}/stream`;
  },
};

// The survey page (GET /survey): choose or create a site, import its floor plan, walk the grid
// of reference points capturing a fingerprint at each, and watch the survey's coverage and
// accuracy grow.

import { api } from './api.js';
import { CaptureController } from './capture.js';
import { FloorPlan, planFeatures } from './floorplan.js';
import { counted, deltaOf, html, metres } from './format.js';
import { siteChooser } from './sites.js';
import { ErrorMap, HeatMap } from './survey-maps.js';
import { SurveyGrid } from './survey-grid.js';

const $ = (id) => document.getElementById(id);
const DEFAULT_CELL_M = 0.4;

const state = {
  site: null,
  readers: [],
  fingerprints: [],
  evaluation: null,
  features: planFeatures(null),
};

const stored = {
  get(key, fallback) {
    try {
      return localStorage.getItem(`tagsight.${key}`) ?? fallback;
    } catch {
      return fallback;
    }
  },
  set(key, value) {
    try {
      localStorage.setItem(`tagsight.${key}`, value);
    } catch {
      // Storage may be refused; the form keeps its value for this visit.
    }
  },
};

const surveyName = () => $('survey-name').value.trim() || 'default';
const cellM = () => {
  const value = $('cell-size').valueAsNumber;
  return Number.isFinite(value) && value > 0 ? value : DEFAULT_CELL_M;
};
const surveyFingerprints = () => state.fingerprints.filter((fp) => (fp.survey ?? 'default') === surveyName());

function numberOrNull(input) {
  return input.value.trim() === '' || !Number.isFinite(input.valueAsNumber) ? null : input.valueAsNumber;
}

function showError(element, error) {
  element.className = 'message error';
  element.textContent = error.message || String(error);
}

function showOk(element, text) {
  element.className = 'message ok';
  element.textContent = text;
}

// --- floor plans -------------------------------------------------------------------------

const surveyPlan = new FloorPlan($('survey-plan'), { label: 'Floor plan with the survey grid', role: 'group' });
const grid = new SurveyGrid(surveyPlan, { onActivate: (point) => capturePoint(point) });
surveyPlan.onDraw(() => surveyPlan.drawFeatures(state.features));
const heatPlan = new FloorPlan($('heat-plan'), { label: 'RSSI heatmap for the chosen reader' });
const heatMap = new HeatMap(heatPlan, $('heat-legend'));
const evalPlan = new FloorPlan($('eval-plan'), { label: 'Leave-one-out error of each fingerprint' });
const errorMap = new ErrorMap(evalPlan, $('eval-legend'));

const capture = new CaptureController(
  {
    panel: $('capture-panel'),
    title: $('capture-title'),
    status: $('capture-status'),
    progress: $('capture-progress'),
    error: $('capture-error'),
    result: $('capture-result'),
    retry: $('capture-retry'),
  },
  {
    onFinished: async (point, status) => {
      grid.setTransient(point, status === 'done' ? null : status);
      if (status === 'done') await loadFingerprints();
      renderGridSummary();
    },
  },
);

function capturePoint(point) {
  $('manual-x').value = point.x;
  $('manual-y').value = point.y;
  if (!state.site) return;
  if (capture.busy) {
    capture.refuse('A capture is still recording: wait for it to finish.');
    return;
  }
  const epc = $('capture-epc').value.trim();
  if (!epc) {
    capture.refuse('Enter the EPC of the survey tag first, then choose the point again.');
    $('capture-epc').focus();
    return;
  }
  const duration = $('capture-duration').valueAsNumber;
  const fields = {
    epc,
    survey: surveyName(),
    duration_ms: Number.isFinite(duration) && duration > 0 ? Math.round(duration) : state.site.window_ms || 1000,
  };
  const z = numberOrNull($('capture-z'));
  if (z !== null) fields.z = z;
  capture.start(state.site.id, point, fields);
}

// --- rendering ---------------------------------------------------------------------------

function renderSiteSummary() {
  const site = state.site;
  if (!site) {
    $('site-summary').textContent = 'No site yet: create one below.';
    return;
  }
  const delta = deltaOf(site).text;
  $('site-summary').textContent =
    `${site.width_m} m × ${site.length_m} m, ${state.readers.length} ${state.readers.length === 1 ? 'reader' : 'readers'}, ` +
    `K ${site.k}, ${site.weighting} weighting, ${site.window_ms} ms window, delta ${delta}.`;
}

function renderFloorplan() {
  const { walls, zones, landmarks } = state.features;
  const parts = [counted(zones.length, 'zone'), counted(landmarks.length, 'landmark'), counted(walls.length, 'wall')];
  $('floorplan-count').textContent = walls.length + zones.length + landmarks.length ? parts.join(', ') : 'none';
  surveyPlan.redraw();
}

function renderReaders() {
  $('reader-count').textContent = String(state.readers.length);
  $('reader-rows').replaceChildren(
    ...(state.readers.length === 0
      ? [html('tr', {}, html('td', { colspan: 5, class: 'empty' }, 'No readers yet: add the antennas below.'))]
      : state.readers.map((reader) =>
          html(
            'tr',
            {},
            html('th', { scope: 'row' }, reader.name),
            html('td', { class: 'num' }, reader.x),
            html('td', { class: 'num' }, reader.y),
            html('td', { class: 'num' }, reader.z),
            html(
              'td',
              {},
              html('button', { type: 'button', class: 'secondary', onclick: () => deleteReader(reader), 'aria-label': `Delete reader ${reader.name}` }, 'Delete'),
            ),
          ),
        )),
  );
  $('manual-rssi').replaceChildren(
    ...state.readers.map((reader) =>
      html(
        'div',
        { class: 'field' },
        html('label', { for: `manual-rssi-${reader.id}` }, reader.name),
        html('input', { id: `manual-rssi-${reader.id}`, type: 'number', inputmode: 'decimal', step: '0.1', min: '-120', max: '0', 'data-reader': reader.name }),
      ),
    ),
  );
  const heatSelect = $('heat-reader');
  const previous = heatSelect.value;
  heatSelect.replaceChildren(...state.readers.map((reader) => html('option', { value: reader.name }, reader.name)));
  heatSelect.disabled = state.readers.length === 0;
  if (state.readers.some((reader) => reader.name === previous)) heatSelect.value = previous;
}

function renderGridSummary() {
  const { done, total, offGrid } = grid.counts();
  const extra = offGrid ? `, and ${offGrid} off the grid` : '';
  $('grid-summary').textContent = `${done} of ${total} points done in survey “${surveyName()}”${extra}.`;
  $('capture-next').disabled = !state.site || grid.nextMissing() === null;
}

function renderSurveyNames() {
  const names = [...new Set(state.fingerprints.map((fp) => fp.survey ?? 'default'))].sort();
  $('survey-names').replaceChildren(...names.map((name) => html('option', { value: name })));
}

function renderFingerprintTable() {
  const fingerprints = surveyFingerprints();
  const names = state.readers.map((reader) => reader.name);
  $('fp-caption').textContent = `${fingerprints.length} ${fingerprints.length === 1 ? 'fingerprint' : 'fingerprints'} in survey “${surveyName()}”, mean RSSI in dBm`;
  $('fp-head').replaceChildren(
    html(
      'tr',
      {},
      html('th', { scope: 'col', class: 'num' }, 'x (m)'),
      html('th', { scope: 'col', class: 'num' }, 'y (m)'),
      html('th', { scope: 'col', class: 'num' }, 'z (m)'),
      names.map((name) => html('th', { scope: 'col', class: 'num' }, name)),
      html('th', { scope: 'col', class: 'num' }, 'Samples'),
      html('th', { scope: 'col' }, html('span', { class: 'visually-hidden' }, 'Actions')),
    ),
  );
  const sorted = [...fingerprints].sort((a, b) => a.y - b.y || a.x - b.x);
  $('fp-rows').replaceChildren(
    ...(sorted.length === 0
      ? [html('tr', {}, html('td', { colspan: names.length + 5, class: 'empty' }, 'None yet.'))]
      : sorted.map((fp) =>
          html(
            'tr',
            { 'data-fingerprint': fp.id },
            html('td', { class: 'num' }, fp.x),
            html('td', { class: 'num' }, fp.y),
            html('td', { class: 'num' }, fp.z ?? 0),
            names.map((name) => {
              const value = fp.rssi ? fp.rssi[name] : null;
              return html('td', { class: 'num' }, Number.isFinite(value) ? value.toFixed(1) : '—');
            }),
            html('td', { class: 'num' }, fp.samples ?? '—'),
            html(
              'td',
              {},
              html('button', { type: 'button', class: 'secondary', onclick: () => deleteFingerprint(fp), 'aria-label': `Delete fingerprint at x ${fp.x}, y ${fp.y}` }, 'Delete'),
            ),
          ),
        )),
  );
}

function renderEvaluation(error) {
  const evaluation = state.evaluation;
  const site = state.site;
  const stats = [];
  if (evaluation) {
    stats.push(['RMSE', metres(evaluation.rmse_m)], ['Mean', metres(evaluation.mean_m)], ['Median', metres(evaluation.p50_m)], ['90th percentile', metres(evaluation.p90_m)], ['Worst', metres(evaluation.max_m)]);
  }
  if (site) stats.push(['Delta (RoS size)', metres(deltaOf(site).metres)]);
  $('eval-stats').replaceChildren(
    ...stats.map(([name, value]) => html('div', {}, html('dt', {}, name), html('dd', { 'data-stat': name }, value))),
  );
  const message = $('eval-message');
  if (error) showError(message, error);
  else if (!evaluation) {
    message.className = 'message';
    message.textContent = 'Needs at least two fingerprints.';
  } else {
    message.className = 'message';
    const unlocated = evaluation.unlocated ? ` ${evaluation.unlocated} could not be located from the others.` : '';
    message.textContent = `${evaluation.points.length} fingerprints evaluated.${unlocated} Delta ${deltaOf(site).text} is the half-width of the region searched in camera frames.`;
  }
  errorMap.update({ evaluation, readers: state.readers });
}

function refreshViews() {
  const fingerprints = surveyFingerprints();
  grid.update({ site: state.site, readers: state.readers, fingerprints, cellM: cellM() });
  heatMap.update({ readers: state.readers, fingerprints, readerName: $('heat-reader').value || null, cellM: cellM() });
  renderGridSummary();
  renderSurveyNames();
  renderFingerprintTable();
}

// --- loading -----------------------------------------------------------------------------

async function loadFingerprints() {
  if (!state.site) return;
  const siteId = state.site.id;
  try {
    state.fingerprints = await api.fingerprints(siteId);
  } catch (error) {
    showError($('fp-message'), error);
    return;
  }
  openAnExistingSurvey();
  refreshViews();
  await loadEvaluation(siteId);
}

/**
 * A survey name remembered from another site, or the default, may hold none of this site's
 * fingerprints while others do: select the survey with the most points, so the grid, the heat
 * map and the table show what exists.
 */
function openAnExistingSurvey() {
  if (state.fingerprints.length === 0 || surveyFingerprints().length > 0) return;
  const counts = new Map();
  for (const fp of state.fingerprints) {
    const name = fp.survey ?? 'default';
    counts.set(name, (counts.get(name) ?? 0) + 1);
  }
  const [largest] = [...counts].sort((a, b) => b[1] - a[1] || a[0].localeCompare(b[0]))[0];
  $('survey-name').value = largest;
  stored.set('survey', largest);
}

async function tuneSite() {
  if (!state.site) return;
  const siteId = state.site.id;
  const button = $('tune-site');
  const message = $('tune-message');
  button.disabled = true;
  message.className = 'message';
  message.textContent = 'Trying every matching setting on the survey…';
  try {
    const report = await api.tune(siteId);
    const { before, after, applied } = report;
    const fill = applied.missing === 'fill' ? `, not heard = ${applied.default_rssi_dbm.toFixed(0)} dBm` : '';
    message.textContent =
      `Mean error ${before.mean_m.toFixed(2)} m → ${after.mean_m.toFixed(2)} m, ` +
      `${after.located} of ${after.total} points located (${report.validation.replace(/_/g, ' ')}, ` +
      `${report.candidates} settings tried). Now: ${applied.method}, k = ${applied.k}, ` +
      `${applied.weighting} weighting, missing readers ${applied.missing}${fill}.`;
    await loadEvaluation(siteId);
  } catch (error) {
    showError(message, error);
  } finally {
    button.disabled = false;
  }
}

async function loadEvaluation(siteId) {
  try {
    const [evaluation, site] = await Promise.all([
      state.fingerprints.length >= 2 ? api.evaluation(siteId) : Promise.resolve(null),
      api.site(siteId),
    ]);
    if (!state.site || state.site.id !== siteId) return;
    state.site = site;
    state.evaluation = evaluation;
    renderSiteSummary();
    renderEvaluation(null);
  } catch (error) {
    state.evaluation = null;
    renderEvaluation(error);
  }
}

async function selectSite(site) {
  state.site = site;
  state.readers = [];
  state.fingerprints = [];
  state.evaluation = null;
  state.features = planFeatures(null);
  $('site-message').textContent = '';
  $('floorplan-message').textContent = '';
  if (!site) {
    renderSiteSummary();
    $('new-site').open = true;
    renderGridSummary();
    return;
  }
  $('cell-size').value = stored.get(`cell.${site.id}`, String(DEFAULT_CELL_M));
  if (!stored.get('duration_ms', null)) $('capture-duration').value = site.window_ms || 1000;
  for (const plan of [surveyPlan, heatPlan, evalPlan]) plan.setSite(site);
  const [readers, floorplan] = await Promise.allSettled([api.readers(site.id), api.floorplan(site.id)]);
  if (!state.site || state.site.id !== site.id) return;
  if (readers.status === 'fulfilled') state.readers = readers.value;
  else showError($('site-message'), readers.reason);
  if (floorplan.status === 'fulfilled') state.features = planFeatures(floorplan.value);
  else showError($('floorplan-message'), floorplan.reason);
  renderFloorplan();
  if (state.readers.length === 0) $('readers-box').open = true;
  renderReaders();
  renderSiteSummary();
  await loadFingerprints();
}

async function deleteReader(reader) {
  try {
    await api.deleteReader(state.site.id, reader.id);
    state.readers = state.readers.filter((candidate) => candidate.id !== reader.id);
    renderReaders();
    renderSiteSummary();
    refreshViews();
  } catch (error) {
    showError($('site-message'), error);
  }
}

async function deleteFingerprint(fp) {
  try {
    await api.deleteFingerprint(state.site.id, fp.id);
    showOk($('fp-message'), `Deleted the fingerprint at x ${fp.x} m, y ${fp.y} m.`);
    await loadFingerprints();
  } catch (error) {
    showError($('fp-message'), error);
  }
}

// --- forms -------------------------------------------------------------------------------

const reloadSites = siteChooser($('site-select'), (site) => selectSite(site));

$('site-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  const form = event.currentTarget;
  const fields = {
    name: $('site-name').value.trim(),
    width_m: $('site-width').valueAsNumber,
    length_m: $('site-length').valueAsNumber,
    weighting: $('site-weighting').value,
    missing: $('site-missing').value,
  };
  for (const [key, input] of [['k', 'site-k'], ['window_ms', 'site-window'], ['default_rssi_dbm', 'site-default-rssi'], ['delta_m', 'site-delta']]) {
    const value = numberOrNull($(input));
    if (value !== null) fields[key] = value;
  }
  try {
    const site = await api.createSite(fields);
    form.reset();
    $('new-site').open = false;
    await reloadSites(site.id);
    showOk($('site-message'), `Created site “${site.name}”. Add its readers next.`);
    $('readers-box').open = true;
    $('reader-name').focus();
  } catch (error) {
    showError($('site-message'), error);
  }
});

$('reader-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  if (!state.site) return;
  const fields = {
    name: $('reader-name').value.trim(),
    x: $('reader-x').valueAsNumber,
    y: $('reader-y').valueAsNumber,
    z: $('reader-z').valueAsNumber,
  };
  try {
    const reader = await api.createReader(state.site.id, fields);
    state.readers = [...state.readers, reader];
    $('reader-name').value = '';
    $('reader-x').value = '';
    $('reader-y').value = '';
    renderReaders();
    renderSiteSummary();
    refreshViews();
    showOk($('site-message'), `Added reader ${reader.name}.`);
    $('reader-name').focus();
  } catch (error) {
    showError($('site-message'), error);
  }
});

$('capture-next').addEventListener('click', () => {
  const point = grid.nextMissing();
  if (point) grid.activate(point);
});

for (const [id, key] of [['capture-epc', 'epc'], ['capture-duration', 'duration_ms'], ['capture-z', 'z']]) {
  const input = $(id);
  const saved = stored.get(key, null);
  if (saved !== null) input.value = saved;
  input.addEventListener('change', () => stored.set(key, input.value));
}
$('tune-site').addEventListener('click', tuneSite);
$('survey-name').value = stored.get('survey', 'default');
$('survey-name').addEventListener('change', () => {
  stored.set('survey', surveyName());
  refreshViews();
});
$('cell-size').addEventListener('change', () => {
  if (state.site) stored.set(`cell.${state.site.id}`, String(cellM()));
  refreshViews();
});
$('heat-reader').addEventListener('change', () => heatMap.update({ readerName: $('heat-reader').value }));

$('manual-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  if (!state.site) return;
  const rssi = {};
  for (const input of $('manual-rssi').querySelectorAll('input')) rssi[input.dataset.reader] = numberOrNull(input);
  const fields = { x: $('manual-x').valueAsNumber, y: $('manual-y').valueAsNumber, survey: surveyName(), rssi };
  const z = numberOrNull($('manual-z'));
  if (z !== null) fields.z = z;
  try {
    const fp = await api.createFingerprint(state.site.id, fields);
    showOk($('manual-message'), `Saved the fingerprint at x ${fp.x} m, y ${fp.y} m.`);
    await loadFingerprints();
  } catch (error) {
    showError($('manual-message'), error);
  }
});

$('import-file').addEventListener('change', async () => {
  const file = $('import-file').files[0];
  if (file) $('import-text').value = await file.text();
});

$('csv-template').addEventListener('click', () => {
  const header = ['x', 'y', 'z', 'survey', ...state.readers.map((reader) => reader.name)];
  const rows = grid.points
    .filter((point) => !point.fingerprint)
    .map((point) => [point.x, point.y, 0, surveyName(), ...state.readers.map(() => '')].join(','));
  $('import-text').value = [header.join(','), ...rows].join('\n') + '\n';
  $('import-text').focus();
});

$('import-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  if (!state.site) return;
  const text = $('import-text').value;
  if (!text.trim()) {
    showError($('import-message'), new Error('Choose a CSV file or paste CSV text first.'));
    return;
  }
  try {
    const answer = await api.importFingerprintsCsv(state.site.id, text);
    showOk($('import-message'), `Imported ${answer.imported} ${answer.imported === 1 ? 'fingerprint' : 'fingerprints'}.`);
    await loadFingerprints();
  } catch (error) {
    showError($('import-message'), error);
  }
});

$('floorplan-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  if (!state.site) return;
  const site = state.site;
  const message = $('floorplan-message');
  const file = $('floorplan-file').files[0];
  if (!file) {
    showError(message, new Error('Choose a GeoJSON file first.'));
    return;
  }
  let plan;
  try {
    plan = JSON.parse(await file.text());
  } catch (error) {
    showError(message, new Error(`${file.name} is not JSON: ${error.message}`));
    return;
  }
  try {
    const stored = await api.putFloorplan(site.id, plan);
    if (!state.site || state.site.id !== site.id) return;
    state.features = planFeatures(stored);
    renderFloorplan();
    showOk(message, `Imported the plan from ${file.name}: ${$('floorplan-count').textContent}.`);
  } catch (error) {
    // The server names what is wrong (a ring not closed, a name used twice, a position off the floor).
    showError(message, new Error(`${file.name} was not imported: ${error.message}`));
  }
});

reloadSites().catch((error) => showError($('site-message'), error));

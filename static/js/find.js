// /find: large buttons, one per object; pressing one asks tagsight where it is from where the
// person is (a landmark chosen as "I am at", or x/y), speaks the answer's phrase and puts it in
// an ARIA live region for screen readers.

import { api, request } from './api.js';
import { planFeatures } from './floorplan.js';

const answer = document.getElementById('answer');
const again = document.getElementById('again');
const list = document.getElementById('objects');
const objectsMessage = document.getElementById('objects-message');
const landmarkSelect = document.getElementById('from-landmark');
const fromX = document.getElementById('from-x');
const fromY = document.getElementById('from-y');
const compassButton = document.getElementById('compass');
const compassState = document.getElementById('compass-state');

/** Landmarks by site id: [{name, x, y}]. */
const landmarks = new Map();
let heading = null;
let lastPhrase = '';

function speak(text) {
  answer.textContent = text;
  lastPhrase = text;
  again.hidden = false;
  if (!('speechSynthesis' in window)) return;
  window.speechSynthesis.cancel();
  const utterance = new SpeechSynthesisUtterance(text);
  utterance.lang = document.documentElement.lang || 'en';
  window.speechSynthesis.speak(utterance);
}

/** Where the person is for an object of `siteId`: the chosen landmark, else x/y, else null. */
function fromWhere(siteId) {
  const chosen = landmarkSelect.value;
  if (chosen) {
    const [site, name] = JSON.parse(chosen);
    const landmark = (landmarks.get(site) || []).find((l) => l.name === name);
    if (landmark && site === siteId) return { x: landmark.x, y: landmark.y };
  }
  if (fromX.value !== '' && fromY.value !== '') return { x: Number(fromX.value), y: Number(fromY.value) };
  return null;
}

async function find(object) {
  answer.textContent = `Looking for ${object.name}…`;
  const params = new URLSearchParams();
  const from = fromWhere(object.site_id);
  if (from) {
    params.set('from_x', String(from.x));
    params.set('from_y', String(from.y));
    if (heading !== null) params.set('heading_deg', String(Math.round(heading)));
  }
  const query = params.toString() ? `?${params}` : '';
  try {
    const location = await request(`/api/v1/objects/${encodeURIComponent(object.id)}/location${query}`);
    speak(location.phrase);
  } catch (error) {
    speak(error.status === 404 ? `${object.name}: not seen yet` : `${object.name}: ${error.message}`);
  }
}

function showObjects(objects) {
  list.replaceChildren();
  for (const object of objects) {
    const item = document.createElement('li');
    const button = document.createElement('button');
    button.type = 'button';
    button.className = 'find-object';
    button.textContent = object.name;
    button.addEventListener('click', () => find(object));
    item.append(button);
    list.append(item);
  }
  objectsMessage.textContent = objects.length ? '' : 'No objects yet: add them on the dashboard.';
}

function showLandmarks(sites) {
  landmarkSelect.replaceChildren(new Option('Somewhere else (use x and y)', ''));
  for (const site of sites) {
    for (const landmark of landmarks.get(site.id) || []) {
      const label = sites.length > 1 ? `${landmark.name} (${site.name})` : landmark.name;
      landmarkSelect.append(new Option(label, JSON.stringify([site.id, landmark.name])));
    }
  }
}

function onOrientation(event) {
  // iOS gives a compass heading; elsewhere an absolute alpha turns the other way.
  const value = typeof event.webkitCompassHeading === 'number'
    ? event.webkitCompassHeading
    : event.absolute && typeof event.alpha === 'number' ? (360 - event.alpha) % 360 : null;
  if (value === null) return;
  if (heading === null) compassState.textContent = 'Using the compass for directions.';
  heading = value;
}

async function useCompass() {
  const Orientation = window.DeviceOrientationEvent;
  if (!Orientation) {
    compassState.textContent = 'This device has no compass.';
    return;
  }
  if (typeof Orientation.requestPermission === 'function') {
    try {
      if ((await Orientation.requestPermission()) !== 'granted') {
        compassState.textContent = 'The compass was not allowed.';
        return;
      }
    } catch {
      compassState.textContent = 'The compass was not allowed.';
      return;
    }
  }
  window.addEventListener('deviceorientationabsolute', onOrientation);
  window.addEventListener('deviceorientation', onOrientation);
  compassState.textContent = 'Waiting for the compass…';
}

async function load() {
  try {
    const [sites, objects] = await Promise.all([request('/api/v1/sites'), request('/api/v1/objects')]);
    await Promise.all(sites.map(async (site) => {
      landmarks.set(site.id, planFeatures(await api.floorplan(site.id)).landmarks);
    }));
    showLandmarks(sites);
    showObjects(objects);
  } catch (error) {
    objectsMessage.textContent = error.message;
  }
}

again.addEventListener('click', () => lastPhrase && speak(lastPhrase));
answer.addEventListener('click', () => lastPhrase && speak(lastPhrase));
compassButton.addEventListener('click', useCompass);
if ('serviceWorker' in navigator) {
  navigator.serviceWorker.register('/sw.js').catch(() => {});
}
load();

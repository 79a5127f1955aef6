// Shared harness for the browser tests: runs a real tagsight binary on a free port with a fresh
// database, drives headless Chromium through playwright-core, and talks to the API directly.
// Nothing is built here: TAGSIGHT_BIN names the binary (default: the debug build).

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const testDir = path.dirname(fileURLToPath(import.meta.url));
export const repoRoot = path.resolve(testDir, '../..');
const binary = process.env.TAGSIGHT_BIN
  ? path.resolve(process.env.TAGSIGHT_BIN)
  : path.resolve(testDir, '../../target/debug/tagsight');
const chromiumPath = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const screenshotDir = process.env.TAGSIGHT_SCREENSHOTS || path.join(repoRoot, 'artifacts', 'screenshots');

const LISTENING = /tagsight listening on (http:\/\/\S+)/;
const START_TIMEOUT_MS = 20_000;
const STOP_TIMEOUT_MS = 5_000;

/**
 * Starts `tagsight serve` on 127.0.0.1 (port 0 unless given) with the database in `dataDir`
 * (a fresh temporary directory unless given; `ownsDataDir` removes it on stop). Resolves once
 * it printed its address.
 */
export async function startServer({ port = 0, dataDir = null, ownsDataDir = dataDir === null } = {}) {
  if (!fs.existsSync(binary)) {
    throw new Error(`tagsight binary not found at ${binary}: build it first (cargo build) or set TAGSIGHT_BIN`);
  }
  const dir = dataDir ?? fs.mkdtempSync(path.join(os.tmpdir(), 'tagsight-browser-'));
  const child = spawn(binary, ['serve', '--bind', `127.0.0.1:${port}`, '--database', path.join(dir, 't.db')], {
    cwd: repoRoot,
    stdio: ['ignore', 'pipe', 'pipe'],
    env: { ...process.env, RUST_LOG: process.env.RUST_LOG || 'warn' },
  });
  let stderr = '';
  child.stderr.on('data', (chunk) => {
    stderr = (stderr + chunk).slice(-20_000);
  });
  const exited = new Promise((resolve) => child.once('exit', (code, signal) => resolve({ code, signal })));
  const url = await new Promise((resolve, reject) => {
    let stdout = '';
    const timer = setTimeout(() => {
      child.kill('SIGKILL');
      reject(new Error(`tagsight did not print its address within ${START_TIMEOUT_MS} ms; stderr:\n${stderr}`));
    }, START_TIMEOUT_MS);
    child.stdout.on('data', (chunk) => {
      stdout += chunk;
      const match = stdout.match(LISTENING);
      if (match) {
        clearTimeout(timer);
        resolve(match[1].replace(/\/$/, ''));
      }
    });
    exited.then(({ code, signal }) => {
      clearTimeout(timer);
      reject(new Error(`tagsight exited (code ${code}, signal ${signal}) before listening; stderr:\n${stderr}`));
    });
  });
  return {
    url,
    port: Number(new URL(url).port),
    dataDir: dir,
    api: apiClient(url),
    stderr: () => stderr,
    /** Stops the server (SIGTERM, then SIGKILL); `keepData` leaves the database for a restart. */
    async stop({ keepData = false } = {}) {
      if (child.exitCode === null && child.signalCode === null) {
        child.kill('SIGTERM');
        const timer = setTimeout(() => child.kill('SIGKILL'), STOP_TIMEOUT_MS);
        await exited;
        clearTimeout(timer);
      }
      if (ownsDataDir && !keepData) fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

/**
 * True when `error` says the server has no such route at all (405 or 404 without problem+json),
 * as opposed to refusing a request on a route it serves.
 */
export const routeNotServed = (error) => (error.status === 404 || error.status === 405) && !error.problem;

/**
 * Whether the server routes GET `urlPath` to the API at all: an API route answers JSON (or
 * problem+json, e.g. 404 for an unknown id); an unrouted path falls through to the pages.
 */
export async function routeServed(baseUrl, urlPath) {
  const response = await fetch(baseUrl + urlPath);
  await response.arrayBuffer();
  return /json/.test(response.headers.get('content-type') || '');
}

/** A JSON client for the API; a non-2xx answer throws with the problem+json detail. */
export function apiClient(baseUrl) {
  const call = async (method, urlPath, body, contentType = 'application/json') => {
    const raw = body === undefined || body instanceof FormData || contentType !== 'application/json';
    const encoded = raw ? body : JSON.stringify(body);
    const response = await fetch(baseUrl + urlPath, {
      method,
      // FormData sets its own multipart type and boundary.
      headers: body === undefined || body instanceof FormData ? {} : { 'Content-Type': contentType },
      body: encoded,
    });
    const text = await response.text();
    const problem = (response.headers.get('content-type') || '').startsWith('application/problem+json');
    let data = null;
    try {
      data = text ? JSON.parse(text) : null;
    } catch {
      data = null;
    }
    if (!response.ok) {
      const error = new Error(`${method} ${urlPath} -> ${response.status}: ${data ? data.detail || data.title : text.slice(0, 200)}`);
      error.status = response.status;
      error.problem = problem;
      throw error;
    }
    return data;
  };
  return {
    get: (urlPath) => call('GET', urlPath),
    post: (urlPath, body, contentType) => call('POST', urlPath, body, contentType),
    put: (urlPath, body) => call('PUT', urlPath, body),
    delete: (urlPath) => call('DELETE', urlPath),
  };
}

/**
 * Launches headless Chromium with a fresh profile. `browser.errors` collects page errors and
 * console errors, so that a test can require a page to run without script errors.
 */
export async function launchBrowser({ viewport = { width: 1280, height: 900 } } = {}) {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'tagsight-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    viewport,
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-background-networking',
      '--disable-quic',
      '--no-first-run',
      '--disable-component-update',
      '--disable-sync',
    ],
  });
  context.setDefaultTimeout(10_000);
  const errors = [];
  const watch = (page) => {
    page.on('pageerror', (error) => errors.push(`page error: ${error.message}`));
    page.on('console', (message) => {
      if (message.type() !== 'error') return;
      const text = message.text();
      // Chromium logs every 4xx answer; the pages show those to the user (a frame without a
      // stored image is a normal 404). Script errors and 5xx answers still count.
      if (/Failed to load resource: the server responded with a status of 4\d\d/.test(text)) return;
      // While the server is away (the reconnection test) the pages keep retrying.
      if (/ERR_CONNECTION_REFUSED|WebSocket connection to .* failed/.test(text)) return;
      errors.push(`console error: ${text} (${message.location().url || ''})`);
    });
  };
  context.on('page', watch);
  const page = context.pages()[0] ?? (await context.newPage());
  watch(page);
  return {
    context,
    page,
    errors,
    async close() {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    },
  };
}

export async function screenshot(page, name) {
  fs.mkdirSync(screenshotDir, { recursive: true });
  const file = path.join(screenshotDir, `${name}.png`);
  await page.screenshot({ path: file, fullPage: true });
  return file;
}

/** Polls `probe` until it returns a truthy value, or fails after `timeoutMs`. */
export async function eventually(probe, { timeoutMs = 10_000, intervalMs = 100, what = 'condition' } = {}) {
  const deadline = Date.now() + timeoutMs;
  let last;
  for (;;) {
    try {
      last = await probe();
      if (last) return last;
    } catch (error) {
      last = error;
    }
    if (Date.now() > deadline) {
      throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}; last: ${last instanceof Error ? last.message : JSON.stringify(last)}`);
    }
    await new Promise((resolve) => setTimeout(resolve, intervalMs));
  }
}

/** The paper's floor (4.8 m x 2.4 m) with three readers, made through the API. */
export async function createLabSite(api, overrides = {}) {
  const site = await api.post('/api/v1/sites', { name: 'Lab', width_m: 4.8, length_m: 2.4, ...overrides });
  const readers = [];
  for (const reader of [
    { name: 'A', x: 0, y: 0, z: 1 },
    { name: 'B', x: 4.8, y: 0, z: 1 },
    { name: 'C', x: 2.4, y: 2.4, z: 1 },
  ]) {
    readers.push(await api.post(`/api/v1/sites/${site.id}/readers`, reader));
  }
  return { site, readers };
}

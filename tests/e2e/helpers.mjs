// Shared pieces of the headless Chromium tests (tests/e2e/*.test.mjs): the server and browser
// set-up, a page that records console errors, waiting for the status line's stage, reading
// the JSON the page exposes for tests, moving the persistence slider, and PNG decoding for
// pixel checks.
import { before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { startServer } from '../../scripts/serve.mjs';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
/** The eigenfield the page opens the bunny with: the field input's value in web/index.html. */
export const DEFAULT_FIELD = Number(/data-testid="field-input" value="(\d+)"/.exec(fs.readFileSync(path.join(repoRoot, 'web/index.html'), 'utf8'))[1]);
const distDir = path.join(repoRoot, 'web/dist');
// The same override as vite.config.js: where the built wasm module is.
const wasmDir = path.resolve(repoRoot, process.env.EIGENQUAD_WASM_DIR ?? 'build/wasm');
const wasmThreadsDir = path.resolve(repoRoot, process.env.EIGENQUAD_WASM_THREADS_DIR ?? 'build/wasm-threads');
export const screenshotDir = path.join(repoRoot, 'test-output/screenshots');
const CHROMIUM = '/usr/bin/chromium';
export const STAGE_TIMEOUT_MS = 60_000;

/** The shared browser and server of a test file: set by useBrowser()'s before hook. */
export const env = { server: null, context: null };

/**
 * Registers before/after hooks that start the static server over web/dist and a headless
 * Chromium (one persistent context per test file). Call once at the top of a test file.
 */
export function useBrowser() {
  let profileDir;
  before(async () => {
    const missing = [
      path.join(wasmDir, 'eigenquad.mjs'),
      path.join(wasmDir, 'eigenquad.wasm'),
      path.join(wasmThreadsDir, 'eigenquad.worker.js'),
      path.join(distDir, 'index.html'),
    ].filter((file) => !fs.existsSync(file));
    assert.deepEqual(missing, [], `missing ${missing.join(', ')}: run \`make web\` first (it builds the wasm module and the web app)`);
    assert.ok(fs.existsSync(CHROMIUM), `${CHROMIUM} not found: apt-get install chromium`);

    fs.mkdirSync(screenshotDir, { recursive: true });
    env.server = await startServer({ root: distDir, port: 0 });
    profileDir = fs.mkdtempSync(path.join(os.tmpdir(), 'eigenquad-e2e-'));
    env.context = await chromium.launchPersistentContext(profileDir, {
      executablePath: CHROMIUM,
      headless: true,
      viewport: { width: 1280, height: 800 },
      args: [
        '--no-sandbox',
        '--disable-gpu',
        '--disable-quic',
        '--no-first-run',
        '--disable-background-networking',
        '--disable-component-update',
        '--disable-sync',
        '--enable-unsafe-swiftshader',
      ],
    });
  });

  after(async () => {
    await env.context?.close();
    await env.server?.close();
    if (profileDir) fs.rmSync(profileDir, { recursive: true, force: true });
  });
}

/**
 * A new page that records console errors and uncaught exceptions (its own and its workers').
 * @param {string} [query]  appended to the address, e.g. '?maxHeapMB=200' (web/src/worker-client.js)
 */
export async function openPage(query = '') {
  const page = await env.context.newPage();
  const problems = [];
  page.on('console', (message) => {
    if (message.type() === 'error') problems.push(`console.error: ${message.text()}`);
  });
  page.on('pageerror', (error) => problems.push(`page error: ${error.message}`));
  page.on('worker', (worker) => {
    worker.on('console', (message) => {
      if (message.type() === 'error') problems.push(`worker console.error: ${message.text()}`);
    });
  });
  await page.goto(env.server.url + query);
  return { page, problems };
}

/** Waits for the status line to reach `stage`; on timeout says where it got stuck. */
export async function waitForStage(page, stage) {
  const status = page.locator(`[data-testid=status][data-stage=${stage}]`);
  try {
    await status.waitFor({ timeout: STAGE_TIMEOUT_MS });
  } catch (error) {
    const now = page.locator('[data-testid=status]');
    throw new Error(
      `status never reached '${stage}': it is '${await now.getAttribute('data-stage')}' saying "${await now.textContent()}"`,
      { cause: error },
    );
  }
  return (await status.textContent()).trim();
}

/** The quad mesh's quality report (the CLI's `remesh --report` keys). */
export async function readReport(page) {
  return JSON.parse(await page.locator('[data-testid=report]').textContent());
}

/**
 * Waits until the page is done and its quad report's `key` is `value`, or, with
 * `value === 'positive'`, above 0 (a request the page made after a control changed); returns the report.
 */
export async function waitForQuadReport(page, key, value) {
  await page.waitForFunction(([k, v]) => {
    const status = document.querySelector('[data-testid=status]');
    const report = document.querySelector('[data-testid=report]').textContent;
    if (status.dataset.stage !== 'done' || report === '') return false;
    const got = JSON.parse(report)[k];
    return v === 'positive' ? got > 0 : got === v;
  }, [key, value], { timeout: STAGE_TIMEOUT_MS });
  return readReport(page);
}

/** The input mesh's report. */
export async function readMeshReport(page) {
  return JSON.parse(await page.locator('[data-testid=mesh-report]').textContent());
}

/** Waits for two frames, so that what was just changed is on screen. */
export async function frames(page) {
  await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
}

/** Asserts a quality report of a good quad mesh of a closed surface of genus `genus`. */
export function checkQuadReport(report, genus, what) {
  for (const key of ['faces', 'pure_quad', 'closed', 'manifold', 'oriented', 'genus', 'irregular_vertices', 'valence2_vertices',
    'angle_mean_deviation_deg', 'scaled_jacobian_min', 'hausdorff', 'rms', 'cells', 'd', 'field', 'relax', 'timings']) {
    assert.ok(key in report, `${what}: the report has ${key}`);
  }
  assert.equal(report.pure_quad, true, `${what}: pure_quad`);
  assert.ok(report.faces > 0, `${what}: faces ${report.faces}`);
  assert.equal(report.closed, true, `${what}: closed`);
  assert.equal(report.manifold, true, `${what}: manifold`);
  assert.equal(report.oriented, true, `${what}: oriented`);
  assert.equal(report.genus, genus, `${what}: genus`);
  for (const key of ['optimize', 'parameterize', 'resample', 'quality']) assert.equal(typeof report.timings[key], 'number', `${what}: timings.${key}`);
}

/** Fraction of the canvas's pixels that differ clearly from its corner (background) pixel. */
export async function coveredFraction(page) {
  const { width, height, channels, pixels } = decodePng(await page.locator('#viewport canvas').screenshot());
  const bg = pixels.subarray(0, 3);
  let covered = 0;
  for (let i = 0; i < width * height; i++) {
    const p = i * channels;
    const d = Math.abs(pixels[p] - bg[0]) + Math.abs(pixels[p + 1] - bg[1]) + Math.abs(pixels[p + 2] - bg[2]);
    if (d > 24) covered++;
  }
  return covered / (width * height);
}

export async function readCounts(page) {
  return JSON.parse(await page.locator('[data-testid=complex-counts]').textContent());
}

/** Moves the persistence slider to `steps` as a person would (an 'input' event), and waits for its level. */
export async function moveSlider(page, steps) {
  await page.locator('[data-testid=persistence-slider]').evaluate((slider, value) => {
    slider.value = String(value);
    slider.dispatchEvent(new Event('input', { bubbles: true }));
  }, steps);
  await page.waitForFunction((want) => {
    const counts = document.querySelector('[data-testid=complex-counts]').textContent;
    const log = document.querySelector('[data-testid=stage-log]').textContent;
    return counts !== '' && JSON.parse(counts).steps === want && log !== '';
  }, steps, { timeout: STAGE_TIMEOUT_MS });
  return { counts: await readCounts(page), log: JSON.parse(await page.locator('[data-testid=stage-log]').textContent()) };
}

/** Number of clearly saturated 30-degree hue bins holding at least 0.2 % of the pixels. */
export function distinctHues({ width, height, channels, pixels }) {
  const bins = new Array(12).fill(0);
  for (let i = 0; i < width * height; i++) {
    const r = pixels[i * channels] / 255;
    const g = pixels[i * channels + 1] / 255;
    const b = pixels[i * channels + 2] / 255;
    const hi = Math.max(r, g, b);
    const lo = Math.min(r, g, b);
    if (hi - lo < 0.25) continue;
    let h;
    if (hi === r) h = ((g - b) / (hi - lo) + 6) % 6;
    else if (hi === g) h = (b - r) / (hi - lo) + 2;
    else h = (r - g) / (hi - lo) + 4;
    bins[Math.floor(h * 2) % 12]++;
  }
  return bins.filter((n) => n > 0.002 * width * height).length;
}

/**
 * Decodes the PNGs Chromium writes: 8-bit RGB or RGBA, not interlaced.
 * @param {Buffer} png @returns {{width: number, height: number, channels: number, pixels: Uint8Array}}
 */
export function decodePng(png) {
  let offset = 8;
  let width = 0;
  let height = 0;
  let channels = 0;
  const data = [];
  while (offset < png.length) {
    const length = png.readUInt32BE(offset);
    const type = png.toString('latin1', offset + 4, offset + 8);
    const body = png.subarray(offset + 8, offset + 8 + length);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      const [depth, colorType, , , interlace] = body.subarray(8, 13);
      assert.ok(depth === 8 && (colorType === 2 || colorType === 6) && interlace === 0, 'an 8-bit RGB(A) PNG');
      channels = colorType === 6 ? 4 : 3;
    } else if (type === 'IDAT') {
      data.push(body);
    }
    offset += 12 + length;
  }
  const raw = zlib.inflateSync(Buffer.concat(data));
  const stride = width * channels;
  const pixels = new Uint8Array(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const out = pixels.subarray(y * stride, (y + 1) * stride);
    const prev = y > 0 ? pixels.subarray((y - 1) * stride, y * stride) : new Uint8Array(stride);
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? out[x - channels] : 0;
      const b = prev[x];
      const c = x >= channels ? prev[x - channels] : 0;
      let predictor = 0;
      if (filter === 1) predictor = a;
      else if (filter === 2) predictor = b;
      else if (filter === 3) predictor = (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a);
        const pb = Math.abs(p - b);
        const pc = Math.abs(p - c);
        predictor = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[x] = (line[x] + predictor) & 0xff;
    }
  }
  return { width, height, channels, pixels };
}

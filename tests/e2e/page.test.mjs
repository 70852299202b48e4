// End-to-end test of the built web app (web/dist) in headless Chromium: the page starts the
// worker, the worker loads the wasm core, the default bunny is read by the core and drawn,
// its Morse-Smale complex and then its quad mesh are made ('done' = the quad mesh is shown,
// data-testid=report = its quality report); a broken file shows the core's error and the
// page keeps working.
//
// Needs build/wasm/eigenquad.{mjs,wasm} (or $EIGENQUAD_WASM_DIR) and web/dist (`make web`), and /usr/bin/chromium.
// Screenshots go to test-output/screenshots/.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import bunny from 'bunny';
import { startServer } from '../../scripts/serve.mjs';
import { torus, toOff } from '../wasm/meshes.mjs';

const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const distDir = path.join(repoRoot, 'web/dist');
// The same override as vite.config.js: where the built wasm module is.
const wasmDir = path.resolve(repoRoot, process.env.EIGENQUAD_WASM_DIR ?? 'build/wasm');
const screenshotDir = path.join(repoRoot, 'test-output/screenshots');
const CHROMIUM = '/usr/bin/chromium';
const STAGE_TIMEOUT_MS = 60_000;

let server;
let context;
let profileDir;

before(async () => {
  const missing = [
    path.join(wasmDir, 'eigenquad.mjs'),
    path.join(wasmDir, 'eigenquad.wasm'),
    path.join(distDir, 'index.html'),
  ].filter((file) => !fs.existsSync(file));
  assert.deepEqual(missing, [], `missing ${missing.join(', ')}: run \`make web\` first (it builds the wasm module and the web app)`);
  assert.ok(fs.existsSync(CHROMIUM), `${CHROMIUM} not found: apt-get install chromium`);

  fs.mkdirSync(screenshotDir, { recursive: true });
  server = await startServer({ root: distDir, port: 0 });
  profileDir = fs.mkdtempSync(path.join(os.tmpdir(), 'eigenquad-e2e-'));
  context = await chromium.launchPersistentContext(profileDir, {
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
  await context?.close();
  await server?.close();
  if (profileDir) fs.rmSync(profileDir, { recursive: true, force: true });
});

/** A new page that records console errors and uncaught exceptions (its own and its workers'). */
async function openPage() {
  const page = await context.newPage();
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
  await page.goto(server.url);
  return { page, problems };
}

/** Waits for the status line to reach `stage`; on timeout says where it got stuck. */
async function waitForStage(page, stage) {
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
async function readReport(page) {
  return JSON.parse(await page.locator('[data-testid=report]').textContent());
}

/** The input mesh's report. */
async function readMeshReport(page) {
  return JSON.parse(await page.locator('[data-testid=mesh-report]').textContent());
}

/** Waits for two frames, so that what was just changed is on screen. */
async function frames(page) {
  await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
}

/** Asserts a quality report of a good quad mesh of a closed surface of genus `genus`. */
function checkQuadReport(report, genus, what) {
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
async function coveredFraction(page) {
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

test('the default bunny is read by the wasm core and drawn', async () => {
  const { page, problems } = await openPage();
  try {
    const text = await waitForStage(page, 'done');
    const report = await readMeshReport(page);

    assert.equal(report.vertices, bunny.positions.length, 'report.vertices');
    assert.equal(report.faces, bunny.cells.length, 'report.faces');
    assert.ok(report.edges > 0, `edges ${report.edges}`);
    assert.ok(report.components >= 1, `components ${report.components}`);
    assert.equal(report.euler_characteristic, report.vertices - report.edges + report.faces, 'chi = V - E + F');
    for (const key of ['genus', 'boundary_loops', 'oriented', 'non_manifold_edges', 'degenerate_faces', 'bbox_diagonal']) {
      assert.ok(key in report, `report has ${key}`);
    }
    assert.ok(report.bbox_diagonal > 0, `bbox_diagonal ${report.bbox_diagonal}`);
    assert.match(text, /bunny\.obj/);

    // The table shows the same numbers, and the mesh really was drawn.
    const table = await page.locator('#report-table').textContent();
    assert.ok(table.includes(report.vertices.toLocaleString('en-US')), `table shows the vertex count: ${table}`);
    // The input mesh itself, in the eigenfield view.
    await page.locator('[data-testid=view-mode]').selectOption('eigenfield');
    await frames(page);
    const triangles = Number(await page.locator('#viewport').getAttribute('data-triangles'));
    assert.ok(triangles >= report.faces, `rendered ${triangles} triangles for ${report.faces} faces`);
    const covered = await coveredFraction(page);
    assert.ok(covered > 0.08 && covered < 0.9, `the mesh covers ${(covered * 100).toFixed(1)} % of the view`);

    await page.screenshot({ path: path.join(screenshotDir, 'default-mesh.png') });
    await page.locator('[data-testid=wireframe-toggle]').check();
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'default-mesh-wireframe.png') });
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('a broken file shows the core\'s error, and the page still loads the next file', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const input = page.locator('[data-testid=mesh-input]');

    // Face 1 refers to vertex 7 in a file with 4 vertices.
    const brokenOff = 'OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 7\n';
    await input.setInputFiles({ name: 'broken.off', mimeType: 'text/plain', buffer: Buffer.from(brokenOff) });
    const message = await waitForStage(page, 'error');
    assert.match(message, /broken\.off/, 'names the file');
    assert.match(message, /\b7\b/, `mentions the bad index: "${message}"`);
    assert.match(message, /vert/i, `mentions vertices: "${message}"`);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-code'), 'indexOutOfRange');
    await page.screenshot({ path: path.join(screenshotDir, 'error-state.png') });

    // A closed tetrahedron, outward-facing.
    const tetraObj = [
      'v 0 0 0', 'v 1 0 0', 'v 0 1 0', 'v 0 0 1',
      'f 1 3 2', 'f 1 2 4', 'f 1 4 3', 'f 2 3 4', '',
    ].join('\n');
    await input.setInputFiles({ name: 'tetra.obj', mimeType: 'text/plain', buffer: Buffer.from(tetraObj) });
    // Too small for eigenfield 12: the plain mesh and its report, a note saying why, and no
    // quad mesh: the pipeline stops with an error status (not 'done', which means quads).
    const why = await waitForStage(page, 'error');
    assert.match(why, /tetra\.obj/);
    assert.match(why, /vertices/);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-code'), 'noComplex');
    const report = await readMeshReport(page);
    assert.equal(report.vertices, 4);
    assert.equal(report.faces, 4);
    assert.equal(report.edges, 6);
    assert.equal(report.euler_characteristic, 2);
    assert.equal(report.genus, 0);
    assert.equal((await page.locator('[data-testid=report]').textContent()).trim(), '', 'no quality report without quads');
    const note = page.locator('[data-testid=complex-note]');
    assert.equal(await note.isVisible(), true, 'a note says why there is no complex');
    assert.match(await note.textContent(), /vertices/);
    await page.screenshot({ path: path.join(screenshotDir, 'after-error-tetra.png') });

    // A torus through the file input: the whole pipeline again, a quad mesh of genus 1.
    await input.setInputFiles({ name: 'torus.off', mimeType: 'text/plain', buffer: Buffer.from(toOff(torus(40, 20))) });
    const text = await waitForStage(page, 'done');
    assert.match(text, /torus\.off/);
    const quality = await readReport(page);
    checkQuadReport(quality, 1, 'torus');
    assert.equal(quality.mesh, 'torus.off');
    assert.equal((await readMeshReport(page)).genus, 1);
    await page.screenshot({ path: path.join(screenshotDir, 'upload-torus-quads.png') });

    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

async function readCounts(page) {
  return JSON.parse(await page.locator('[data-testid=complex-counts]').textContent());
}

/** Moves the persistence slider to `steps` as a person would (an 'input' event), and waits for its level. */
async function moveSlider(page, steps) {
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

test('the bunny\'s Morse-Smale complex is drawn, and the persistence slider only re-levels it', async () => {
  const { page, problems } = await openPage();
  try {
    const text = await waitForStage(page, 'done');
    assert.match(text, /eigenfield 12\b/, `the status names the complex: "${text}"`);
    assert.equal(await page.locator('[data-testid=complex-note]').isHidden(), true, 'no note: the bunny qualifies');

    // The auto level: a sphere's Morse relation.
    const auto = await readCounts(page);
    assert.equal(auto.minima - auto.saddles + auto.maxima, 2, `chi of ${JSON.stringify(auto)}`);
    assert.equal(auto.euler, 2);
    assert.equal(auto.cells, 2 * auto.saddles);
    assert.ok(auto.minima >= 1 && auto.maxima >= 1, `extrema in ${JSON.stringify(auto)}`);
    const eigenvalue = await page.locator('[data-testid=eigenvalue]').textContent();
    assert.match(eigenvalue, /λ\S* = \d/, `the eigenvalue is shown: "${eigenvalue}"`);
    const firstLog = JSON.parse(await page.locator('[data-testid=stage-log]').textContent());
    assert.ok(firstLog.length > 0, 'the complex request left a stage log');

    const slider = page.locator('[data-testid=persistence-slider]');
    const max = Number(await slider.getAttribute('max'));
    assert.ok(max >= 1, `the hierarchy has steps: ${max}`);
    assert.equal(Number(await slider.inputValue()), auto.steps, 'the slider starts at the auto level');
    await page.locator('[data-testid=view-mode]').selectOption('eigenfield');
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'complex.png') });

    const raw = await moveSlider(page, 0);
    await page.screenshot({ path: path.join(screenshotDir, 'complex-level0.png') });
    const top = await moveSlider(page, max);
    for (const [name, c] of [['raw', raw.counts], ['top', top.counts]]) {
      assert.equal(c.minima - c.saddles + c.maxima, 2, `${name}: chi of ${JSON.stringify(c)}`);
      assert.equal(c.cells, 2 * c.saddles, `${name}: cells`);
    }
    assert.ok(raw.counts.saddles >= top.counts.saddles, `saddles: ${raw.counts.saddles} at 0, ${top.counts.saddles} at ${max}`);
    assert.ok(raw.counts.saddles > top.counts.saddles || max === 0, 'the cancellations remove saddles');
    for (const { log } of [raw, top]) {
      assert.ok(log.length > 0, 'a slider move is logged');
      assert.deepEqual([...new Set(log.map((e) => e.stage))], ['level'], `a slider move only re-levels: ${JSON.stringify(log)}`);
    }

    // Another eigenfield: a new complex (an eigensolve), then 'done' again.
    await page.locator('[data-testid=field-input]').evaluate((input) => {
      input.value = '6';
      input.dispatchEvent(new Event('change', { bubbles: true }));
    });
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && /eigenfield 6\b/.test(status.textContent);
    }, null, { timeout: STAGE_TIMEOUT_MS });
    const six = await readCounts(page);
    assert.equal(six.euler, 2, `eigenfield 6: ${JSON.stringify(six)}`);
    assert.match(await page.locator('[data-testid=eigenvalue]').textContent(), /λ₆ = /);
    const sixLog = JSON.parse(await page.locator('[data-testid=stage-log]').textContent());
    assert.ok(sixLog.some((e) => e.stage !== 'level'), `a new field computes more than a level: ${JSON.stringify(sixLog)}`);
    await page.screenshot({ path: path.join(screenshotDir, 'complex-field6.png') });
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'done');
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('the bunny\'s quad mesh: quad wireframe, extraordinary vertices, d slider (only resample), exports, a failing field', async () => {
  const { page, problems } = await openPage();
  try {
    const text = await waitForStage(page, 'done');
    assert.match(text, /quads/, `the status names the quad mesh: "${text}"`);
    const report = await readReport(page);
    checkQuadReport(report, 0, 'bunny');
    assert.equal(report.field, 12);
    assert.equal(report.d, 12);
    assert.equal(report.relax, 10);
    assert.ok(report.faces >= 1500 && report.faces <= 4000, `about 2000 quads: ${report.faces}`);
    console.log(`bunny quad mesh: ${report.faces} quads, ${report.cells} cells; timings (s): ${JSON.stringify(report.timings)}`);

    // What is drawn: the quad view, with one line per quad edge (E = 2F on a closed quad
    // mesh; a triangle wireframe would have 3F) and the irregular vertices as points.
    const viewport = page.locator('#viewport');
    assert.equal(await viewport.getAttribute('data-view'), 'quads');
    assert.equal(Number(await viewport.getAttribute('data-quads')), report.faces);
    assert.equal(Number(await viewport.getAttribute('data-quad-edges')), 2 * report.faces, 'quad edges, not triangle edges');
    assert.equal(Number(await viewport.getAttribute('data-extraordinary')), report.irregular_vertices);
    const covered = await coveredFraction(page);
    assert.ok(covered > 0.08 && covered < 0.9, `the quad mesh covers ${(covered * 100).toFixed(1)} % of the view`);
    await page.screenshot({ path: path.join(screenshotDir, 'quad-mesh.png') });
    await page.locator('#viewport canvas').screenshot({ path: path.join(screenshotDir, 'quad-mesh-view.png') });
    const quads = await page.locator('#viewport canvas').screenshot();

    // The toggle: the eigenfield view and back.
    await page.locator('[data-testid=view-mode]').selectOption('eigenfield');
    await frames(page);
    assert.equal(await viewport.getAttribute('data-view'), 'eigenfield');
    const field = await page.locator('#viewport canvas').screenshot();
    assert.ok(!field.equals(quads), 'the eigenfield view differs from the quad view');
    await page.locator('[data-testid=view-mode]').selectOption('quads');
    await frames(page);

    // The d slider: a new resampling of the same base complex, nothing else recomputed.
    await page.locator('[data-testid=d-slider]').evaluate((slider) => {
      slider.value = '8';
      slider.dispatchEvent(new Event('input', { bubbles: true }));
    });
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      const report = document.querySelector('[data-testid=report]').textContent;
      return status.dataset.stage === 'done' && report !== '' && JSON.parse(report).d === 8;
    }, null, { timeout: STAGE_TIMEOUT_MS });
    const eight = await readReport(page);
    checkQuadReport(eight, 0, 'd = 8');
    assert.equal(eight.cells, report.cells);
    assert.ok(eight.faces < report.faces, `fewer quads at d = 8 (${eight.faces}) than at 12 (${report.faces})`);
    const log = JSON.parse(await page.locator('[data-testid=quad-log]').textContent());
    assert.deepEqual(log.map((e) => e.stage), ['resample'], `a new d only resamples: ${JSON.stringify(log)}`);
    await page.screenshot({ path: path.join(screenshotDir, 'quad-mesh-d8.png') });

    // Exports: quads stay quads.
    const [objDownload] = await Promise.all([page.waitForEvent('download'), page.locator('[data-testid=export-obj]').click()]);
    const obj = fs.readFileSync(await objDownload.path(), 'utf8');
    const faceLines = obj.split('\n').filter((l) => l.startsWith('f '));
    assert.equal(faceLines.length, eight.faces, 'one f line per quad');
    assert.ok(faceLines.every((l) => l.trim().split(/\s+/).length === 5), 'f lines with 4 indices');
    assert.match(objDownload.suggestedFilename(), /\.obj$/);
    const [plyDownload] = await Promise.all([page.waitForEvent('download'), page.locator('[data-testid=export-ply]').click()]);
    const ply = fs.readFileSync(await plyDownload.path(), 'utf8');
    assert.match(ply, new RegExp(`element face ${eight.faces}\\n`));
    assert.ok(ply.trimEnd().split('\n').slice(-eight.faces).every((l) => l.startsWith('4 ')), 'PLY faces with 4 indices');

    // Eigenfield 10 of the bunny cannot be optimized: an error status with the core's
    // message, and the page still works (eigenfield 12 again gives a quad mesh).
    const fieldInput = page.locator('[data-testid=field-input]');
    await fieldInput.evaluate((input) => {
      input.value = '10';
      input.dispatchEvent(new Event('change', { bubbles: true }));
    });
    const failure = await waitForStage(page, 'error');
    assert.match(failure, /cannot be separated/, `the core's sentence: "${failure}"`);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-code'), 'unsupported');
    assert.equal(await page.locator('[data-testid=quad-note]').isVisible(), true);
    assert.equal((await page.locator('[data-testid=report]').textContent()).trim(), '');
    await page.screenshot({ path: path.join(screenshotDir, 'quad-error-field10.png') });
    await fieldInput.evaluate((input) => {
      input.value = '12';
      input.dispatchEvent(new Event('change', { bubbles: true }));
    });
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && /eigenfield 12\b/.test(status.textContent);
    }, null, { timeout: STAGE_TIMEOUT_MS });
    checkQuadReport(await readReport(page), 0, 'field 12 again');
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('colour by cells: the subdivision is drawn with one colour per cell, and follows the slider', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const mode = page.locator('[data-testid=colour-mode]');
    assert.equal(await mode.inputValue(), 'eigenfield', 'eigenfield colours by default');
    await page.locator('[data-testid=view-mode]').selectOption('eigenfield');
    await frames(page);
    const before = await page.locator('#viewport canvas').screenshot();
    await mode.selectOption('cells');
    await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'done');
    const covered = await coveredFraction(page);
    assert.ok(covered > 0.08 && covered < 0.9, `the cells cover ${(covered * 100).toFixed(1)} % of the view`);
    const cells = await page.locator('#viewport canvas').screenshot();
    assert.ok(!before.equals(cells), 'cells mode changes the picture');
    assert.ok(distinctHues(decodePng(cells)) >= 6, 'several cell colours are visible');

    const slider = page.locator('[data-testid=persistence-slider]');
    const max = Number(await slider.getAttribute('max'));
    const { counts } = await moveSlider(page, Math.max(0, Math.floor(max / 2)));
    assert.equal(counts.euler, 2, `chi of ${JSON.stringify(counts)}`);
    await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'done');
    await page.screenshot({ path: path.join(screenshotDir, 'cells.png') });
    const moved = await page.locator('#viewport canvas').screenshot();
    assert.ok(!moved.equals(cells), 'the cells follow the slider');

    // And back: the eigenfield colours again.
    await mode.selectOption('eigenfield');
    await page.evaluate(() => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve))));
    assert.ok(distinctHues(decodePng(await page.locator('#viewport canvas').screenshot())) < distinctHues(decodePng(moved)),
      'fewer hues in eigenfield mode than in cells mode');
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

/** Number of clearly saturated 30-degree hue bins holding at least 0.2 % of the pixels. */
function distinctHues({ width, height, channels, pixels }) {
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
function decodePng(png) {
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

// End-to-end test of the built web app (web/dist) in headless Chromium: the page starts the
// worker, the worker loads the wasm core, the default bunny is read by the core and drawn,
// its Morse-Smale complex and then its quad mesh are made ('done' = the quad mesh is shown,
// data-testid=report = its quality report); a broken file shows the core's error and the
// page keeps working.
//
// Needs build/wasm/eigenquad.{mjs,wasm} (or $EIGENQUAD_WASM_DIR), build/wasm-threads and web/dist
// (`make web`), and /usr/bin/chromium.
// Screenshots go to test-output/screenshots/.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import bunny from 'bunny';
import { torus, icosphere, concatenate, toOff, tube } from '../wasm/meshes.mjs';
import {
  useBrowser, openPage, waitForStage, waitForQuadReport, readReport, readMeshReport, frames, checkQuadReport, coveredFraction,
  readCounts, moveSlider, distinctHues, decodePng, screenshotDir, STAGE_TIMEOUT_MS, env, repoRoot, DEFAULT_FIELD,
} from './helpers.mjs';
import { startServer } from '../../scripts/serve.mjs';

useBrowser();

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

test('the page is cross-origin isolated, so its worker runs the build with threads; ?threads=1 runs the other, to the same quad mesh', async () => {
  const reports = [];
  for (const query of ['', '?threads=1']) {
    const { page, problems } = await openPage(query);
    try {
      await waitForStage(page, 'done');
      // scripts/serve.mjs sends COOP/COEP: shared memory is allowed
      assert.equal(await page.evaluate(() => self.crossOriginIsolated), true, 'crossOriginIsolated');
      const cores = await page.evaluate(() => navigator.hardwareConcurrency);
      const version = await page.locator('#version').textContent();
      const threads = query === '' && cores >= 2 ? 2 : 1;
      assert.match(version, new RegExp(`· ${threads} threads?$`), `${query || 'default'}: ${version} (${cores} cores)`);
      reports.push(await readReport(page));
      assert.deepEqual(problems, [], 'no console errors');
    } finally {
      await page.close();
    }
  }
  const [a, b] = reports;
  for (const key of ['faces', 'genus', 'pure_quad', 'closed', 'irregular_vertices']) assert.equal(a[key], b[key], key);
});

test('where the build with threads cannot start (a broken pthread worker script), the worker falls back to the one without', async () => {
  // A copy of the app whose eigenquad.worker-*.js throws, served like the real one.
  const dist = path.join(repoRoot, 'web/dist');
  const copy = fs.mkdtempSync(path.join(os.tmpdir(), 'eigenquad-dist-'));
  fs.cpSync(dist, copy, { recursive: true });
  const scripts = fs.readdirSync(path.join(copy, 'assets')).filter((f) => /^eigenquad\.worker-.*\.js$/.test(f));
  assert.equal(scripts.length, 1, `the build has one pthread worker script: ${scripts}`);
  fs.writeFileSync(path.join(copy, 'assets', scripts[0]), 'throw new Error("simulated broken pthread worker");\n');
  const server = await startServer({ root: copy, port: 0 });
  const page = await env.context.newPage();
  const warnings = [];
  const errors = [];
  page.on('pageerror', (error) => errors.push(error.message));
  page.on('console', (m) => (m.type() === 'error' ? errors : m.type() === 'warning' ? warnings : []).push(m.text()));
  page.on('worker', (w) => w.on('console', (m) => (m.type() === 'error' ? errors : m.type() === 'warning' ? warnings : []).push(m.text())));
  try {
    await page.goto(server.url);
    await waitForStage(page, 'done');
    assert.match(await page.locator('#version').textContent(), /· 1 thread$/);
    assert.ok(warnings.some((w) => /the build with threads did not load/.test(w)), `the worker says why: ${warnings.join(' | ')}`);
    assert.deepEqual(errors, [], 'no errors: the failure is handled');
    assert.equal(page.workers().filter((w) => /eigenquad\.worker/.test(w.url())).length, 0, 'the broken pool worker was ended');
    assert.equal((await readReport(page)).pure_quad, true);
  } finally {
    await page.close();
    await server.close();
    fs.rmSync(copy, { recursive: true, force: true });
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

    // Two pieces: no single complex, but each component is quadrangulated on its own.
    await input.setInputFiles({ name: 'two-pieces.off', mimeType: 'text/plain', buffer: Buffer.from(toOff(concatenate(torus(40, 20), icosphere(3), 4))) });
    const two = await waitForStage(page, 'done');
    assert.match(two, /2 components/);
    const merged = await readReport(page);
    assert.equal(merged.mesh, 'two-pieces.off');
    assert.equal(merged.pure_quad, true);
    assert.equal(merged.closed, true);
    assert.equal(merged.valid, true);
    assert.equal(merged.genus, 1, 'torus + sphere');
    assert.equal(merged.components.length, 2);
    assert.ok(merged.components.every((c) => c.ok && c.quads > 0), JSON.stringify(merged.components));
    assert.equal(await page.locator('#viewport').getAttribute('data-quads'), String(merged.faces));
    assert.match(await page.locator('[data-testid=complex-note]').textContent(), /each component is quadrangulated on its own/);
    await page.screenshot({ path: path.join(screenshotDir, 'upload-two-components.png') });

    // An open tube: its two holes are capped, the capped surface quadrangulated, the caps cut
    // out again; the quad mesh keeps both boundary loops.
    await input.setInputFiles({ name: 'tube.off', mimeType: 'text/plain', buffer: Buffer.from(toOff(tube(48, 24))) });
    const open = await waitForStage(page, 'done');
    assert.match(open, /2 boundary loops/);
    const tubeQuads = await readReport(page);
    assert.equal(tubeQuads.mesh, 'tube.off');
    assert.equal(tubeQuads.pure_quad, true);
    assert.equal(tubeQuads.valid, true);
    assert.equal(tubeQuads.closed, false);
    assert.equal(tubeQuads.boundary_loops, 2);
    assert.equal(tubeQuads.euler_characteristic, 0);
    assert.equal(await page.locator('#viewport').getAttribute('data-extraordinary'), String(tubeQuads.irregular_vertices),
      'marked vertices = the report\'s irregular ones (boundary valence 3 is regular)');
    assert.match(await page.locator('[data-testid=complex-note]').textContent(), /every boundary loop is kept/);
    await page.screenshot({ path: path.join(screenshotDir, 'upload-open-tube.png') });

    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('the bunny\'s Morse-Smale complex is drawn, and the persistence slider only re-levels it', async () => {
  const { page, problems } = await openPage();
  try {
    const text = await waitForStage(page, 'done');
    assert.match(text, new RegExp(`eigenfield ${DEFAULT_FIELD}\\b`), `the status names the complex: "${text}"`);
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
    // The field is drawn with its isolines (a stripe texture over the scaled field).
    assert.equal(await page.locator('#viewport').getAttribute('data-isolines'), '16');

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
    assert.equal(report.field, DEFAULT_FIELD);
    assert.equal(report.d, 12);
    assert.equal(report.relax, Number(await page.getByTestId('relax-input').inputValue()), 'the quad mesh uses the page\'s relaxation steps');
    assert.equal(report.relax, 35);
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
    const eight = await waitForQuadReport(page, 'd', 8);
    checkQuadReport(eight, 0, 'd = 8');
    assert.equal(eight.cells, report.cells);
    assert.ok(eight.faces < report.faces, `fewer quads at d = 8 (${eight.faces}) than at 12 (${report.faces})`);
    const log = JSON.parse(await page.locator('[data-testid=quad-log]').textContent());
    assert.deepEqual(log.map((e) => e.stage), ['resample'], `a new d only resamples: ${JSON.stringify(log)}`);
    await page.screenshot({ path: path.join(screenshotDir, 'quad-mesh-d8.png') });

    // Snap: the same quads, corners pulled onto the input where the grid cut it; then off again.
    const snapToggle = page.locator('[data-testid=snap-toggle]');
    await snapToggle.check();
    const snapped = await waitForQuadReport(page, 'snap', 'positive');
    checkQuadReport(snapped, 0, 'd = 8, snapped');
    assert.equal(snapped.faces, eight.faces, 'snapping keeps the quads');
    assert.ok(snapped.snapped > 0, `snapped ${snapped.snapped} corners`);
    assert.ok(snapped.input_to_output_max < eight.input_to_output_max,
      `input to output ${snapped.input_to_output_max} < ${eight.input_to_output_max} without snapping`);
    assert.match(await page.locator('#quad-table').textContent(), /Snapped corners/);
    await page.screenshot({ path: path.join(screenshotDir, 'quad-mesh-d8-snapped.png') });
    await snapToggle.uncheck();
    await waitForQuadReport(page, 'snap', 0);

    // Fit: the same quads, vertices moved along their normals so the input comes closer; then off.
    const fitToggle = page.locator('[data-testid=fit-toggle]');
    await fitToggle.check();
    const fitted = await waitForQuadReport(page, 'fit', 'positive');
    checkQuadReport(fitted, 0, 'd = 8, fitted');
    assert.equal(fitted.faces, eight.faces, 'fitting keeps the quads');
    assert.ok(fitted.fitted.rounds >= 1 && fitted.fitted.rounds <= 3, `rounds ${fitted.fitted.rounds}`);
    assert.ok(fitted.input_to_output_max < eight.input_to_output_max,
      `input to output ${fitted.input_to_output_max} < ${eight.input_to_output_max} without fitting`);
    assert.ok(fitted.hausdorff <= eight.hausdorff, `two-sided ${fitted.hausdorff} <= ${eight.hausdorff} without fitting`);
    assert.match(await page.locator('#quad-table').textContent(), /Fitted offsets/);
    await page.screenshot({ path: path.join(screenshotDir, 'quad-mesh-d8-fitted.png') });
    await fitToggle.uncheck();
    await waitForQuadReport(page, 'fit', 0);

    // The side panel holds its controls without scrolling sideways (the quad row once pushed
    // "Remesh this level" past the panel's edge).
    const sideways = await page.locator('.panel').evaluate((el) => el.scrollWidth - el.clientWidth);
    assert.ok(sideways <= 0, `the panel is ${sideways} px wider than it shows`);

    // Square: the page asks for 20 orthogonality iterations; 0 leaves the relaxed quads less square.
    assert.equal(eight.orthogonalize, 20, 'the page default');
    const squareInput = page.locator('[data-testid=square-input]');
    await squareInput.fill('0');
    await squareInput.dispatchEvent('change');
    const unsquared = await waitForQuadReport(page, 'orthogonalize', 0);
    checkQuadReport(unsquared, 0, 'd = 8, no orthogonality steps');
    assert.equal(unsquared.faces, eight.faces);
    assert.equal(unsquared.timings.orthogonalize, undefined, 'no orthogonalize stage');
    assert.ok(unsquared.angle_mean_deviation_deg > eight.angle_mean_deviation_deg,
      `mean |angle - 90| ${unsquared.angle_mean_deviation_deg} without, ${eight.angle_mean_deviation_deg} with them`);
    assert.doesNotMatch(await page.locator('#quad-table').textContent(), /before squaring/, 'no starting figure without the stage');
    await squareInput.fill('20');
    await squareInput.dispatchEvent('change');
    const squared = await waitForQuadReport(page, 'orthogonalize', 20);
    assert.ok(Math.abs(squared.angle_mean_deviation_before_orthogonalize_deg - unsquared.angle_mean_deviation_deg) < 1e-9,
      'the stage started from the mesh shown without it');
    assert.match(await page.locator('#quad-table').textContent(), /\d\.\d° \(\d+\.\d° before squaring\)/);

    // Colour by corner angles: the quad view's own figure is the report's mean |angle - 90|.
    const plainView = await page.locator('#viewport canvas').screenshot();
    await page.locator('[data-testid=colour-mode]').selectOption('angles');
    await frames(page);
    assert.equal(await viewport.getAttribute('data-colour'), 'angles');
    assert.equal(await viewport.getAttribute('data-view'), 'quads');
    assert.equal(await page.locator('[data-testid=angle-legend]').isVisible(), true);
    const drawnDeviation = Number(await viewport.getAttribute('data-angle-deviation'));
    assert.ok(Math.abs(drawnDeviation - squared.angle_mean_deviation_deg) < 1e-9 * squared.angle_mean_deviation_deg + 1e-12,
      `the colours' mean ${drawnDeviation} deg = the report's ${squared.angle_mean_deviation_deg}`);
    const angleView = await page.locator('#viewport canvas').screenshot();
    assert.ok(!angleView.equals(plainView), 'the angle colours differ from the plain quads');
    await page.locator('#viewport canvas').screenshot({ path: path.join(screenshotDir, 'quad-mesh-angles.png') });
    await page.locator('[data-testid=colour-mode]').selectOption('eigenfield');
    await frames(page);
    assert.equal(await page.locator('[data-testid=angle-legend]').isVisible(), false);
    await page.locator('[data-testid=view-mode]').selectOption('quads');
    await frames(page);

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

    // Eigenfield 39 of the bunny cannot be optimized: an error status with the core's
    // message, and the page still works (the default field again gives a quad mesh).
    const fieldInput = page.locator('[data-testid=field-input]');
    await fieldInput.evaluate((input) => {
      input.value = '39';
      input.dispatchEvent(new Event('change', { bubbles: true }));
    });
    const failure = await waitForStage(page, 'error');
    assert.match(failure, /cannot be separated/, `the core's sentence: "${failure}"`);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-code'), 'unsupported');
    assert.equal(await page.locator('[data-testid=quad-note]').isVisible(), true);
    assert.equal((await page.locator('[data-testid=report]').textContent()).trim(), '');
    await page.screenshot({ path: path.join(screenshotDir, 'quad-error-field39.png') });
    await fieldInput.evaluate((input, field) => {
      input.value = String(field);
      input.dispatchEvent(new Event('change', { bubbles: true }));
    }, DEFAULT_FIELD);
    await page.waitForFunction((field) => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && new RegExp(`eigenfield ${field}\\b`).test(status.textContent);
    }, DEFAULT_FIELD, { timeout: STAGE_TIMEOUT_MS });
    checkQuadReport(await readReport(page), 0, `field ${DEFAULT_FIELD} again`);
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

test('the built-in samples: a torus and a genus-2 surface go through every stage to a quad mesh of their genus', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const select = page.locator('[data-testid=sample-select]');
    for (const [name, genus] of [['torus', 1], ['genus2', 2]]) {
      await select.selectOption(name);
      await page.waitForFunction((file) => {
        const status = document.querySelector('[data-testid=status]');
        return ['done', 'error'].includes(status.dataset.stage) && status.textContent.includes(file);
      }, `${name}.off`, { timeout: STAGE_TIMEOUT_MS });
      const text = await waitForStage(page, 'done');
      assert.match(text, new RegExp(`${name}\\.off`));
      assert.equal((await readMeshReport(page)).genus, genus, name);
      checkQuadReport(await readReport(page), genus, name);
      await page.screenshot({ path: path.join(screenshotDir, `sample-${name}.png`) });
    }
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

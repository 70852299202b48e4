// End-to-end tests of the page's teaching and control features in headless Chromium: Cancel
// during a long eigensolve (the worker is terminated, a new one gets the mesh again, the page
// keeps working), the spectrum strip (clicking an eigenvalue picks that field), the
// persistence diagram (linked to the slider both ways, no eigensolve), the stage stepper (an
// explanation per stage), and measurements on a ~50k-vertex mesh (printed as one JSON line and
// written to test-output/e2e-timings.json; reported, never asserted against time targets).
//
// Needs web/dist (`make web`) and /usr/bin/chromium; screenshots go to test-output/screenshots/.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { torus, toOff } from '../wasm/meshes.mjs';
import {
  useBrowser, openPage, waitForStage, readReport, readMeshReport, readCounts, moveSlider, frames,
  screenshotDir, repoRoot, STAGE_TIMEOUT_MS, distinctHues, decodePng, DEFAULT_FIELD,
} from './helpers.mjs';

useBrowser();

/**
 * A torus (R = 1, r = 0.4) on an nu x nv grid with smooth bumps along the normal, so that its
 * eigenvalues are simple and its eigenfields generic; OBJ text. V = nu * nv, genus 1.
 */
function bumpyTorusObj(nu, nv) {
  const R = 1;
  const r = 0.4;
  const lines = [`# bumpy torus ${nu} x ${nv}`];
  for (let i = 0; i < nu; ++i) {
    const u = (2 * Math.PI * i) / nu;
    for (let j = 0; j < nv; ++j) {
      const v = (2 * Math.PI * j) / nv;
      const bump = r * (0.07 * Math.sin(3 * u + 1) * Math.sin(2 * v) + 0.05 * Math.cos(5 * u) * Math.cos(3 * v + 0.5) + 0.03 * Math.sin(7 * u + 2 * v));
      const rr = r + bump;
      const rho = R + rr * Math.cos(v);
      lines.push(`v ${(rho * Math.cos(u)).toFixed(6)} ${(rho * Math.sin(u)).toFixed(6)} ${(rr * Math.sin(v)).toFixed(6)}`);
    }
  }
  const id = (i, j) => ((i + nu) % nu) * nv + ((j + nv) % nv) + 1;
  for (let i = 0; i < nu; ++i) {
    for (let j = 0; j < nv; ++j) {
      lines.push(`f ${id(i, j)} ${id(i + 1, j)} ${id(i + 1, j + 1)}`, `f ${id(i, j)} ${id(i + 1, j + 1)} ${id(i, j + 1)}`);
    }
  }
  lines.push('');
  return lines.join('\n');
}

/**
 * Starts counting requestAnimationFrame callbacks in the page and records every change of the
 * status line's stage with the frame count and time at that moment (window.__probe).
 */
async function installProbe(page) {
  await page.evaluate(() => {
    const probe = { frames: 0, maxGapMs: 0, last: 0, stages: [], changeAt: null };
    const tick = (t) => {
      if (probe.last) probe.maxGapMs = Math.max(probe.maxGapMs, t - probe.last);
      probe.last = t;
      probe.frames += 1;
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
    const status = document.querySelector('[data-testid=status]');
    new MutationObserver(() => {
      const stage = status.dataset.stage;
      const lastStage = probe.stages.at(-1)?.stage;
      if (stage !== lastStage) probe.stages.push({ stage, t: performance.now(), frames: probe.frames });
    }).observe(status, { attributes: true, attributeFilter: ['data-stage'] });
    document.querySelector('[data-testid=mesh-input]').addEventListener('change', () => {
      probe.changeAt = performance.now();
      probe.maxGapMs = 0; // from here on: the page's own gaps (not the test's file injection)
      probe.last = 0;
    }, { capture: true });
    window.__probe = probe;
  });
}

async function readProbe(page) {
  return page.evaluate(() => JSON.parse(JSON.stringify(window.__probe)));
}

/** Sets the eigenfield input as a person would (a 'change' event). */
async function setField(page, field) {
  await page.locator('[data-testid=field-input]').evaluate((input, value) => {
    input.value = String(value);
    input.dispatchEvent(new Event('change', { bubbles: true }));
  }, field);
}

/** Waits until the status has left the running stages for eigenfield `field` (done or error). */
async function waitForFieldSettled(page, field) {
  await page.waitForFunction((want) => {
    const status = document.querySelector('[data-testid=status]');
    const strip = document.querySelector('[data-testid=spectrum-strip]');
    return ['done', 'error'].includes(status.dataset.stage) && strip.dataset.field === String(want);
  }, field, { timeout: STAGE_TIMEOUT_MS });
}

// The timing tests use a smaller window: Chromium here renders WebGL in software (SwiftShader,
// no GPU), where one frame of a 100k-triangle mesh on the 1280 x 800 page's canvas takes about
// 0.75 s of the main thread (measured while orbiting, with the worker idle); at 800 x 600 it
// takes one vsync (17 ms). The timings would otherwise measure the software rasteriser.
const TIMING_VIEWPORT = { width: 800, height: 600 };

test('Cancel stops a long eigensolve, the worker is replaced, and the page keeps working', async () => {
  const { page, problems } = await openPage();
  try {
    await page.setViewportSize(TIMING_VIEWPORT);
    await waitForStage(page, 'done');
    const cancel = page.locator('[data-testid=cancel-button]');
    assert.equal(await cancel.isDisabled(), true, 'Cancel is disabled while nothing runs');
    await installProbe(page);

    // ~200k vertices: a band solve of several seconds in the worker.
    const big = bumpyTorusObj(640, 320);
    const input = page.locator('[data-testid=mesh-input]');
    await input.setInputFiles({ name: 'big-torus.obj', mimeType: 'text/plain', buffer: Buffer.from(big) });
    await waitForStage(page, 'eigenfield');
    assert.equal(await cancel.isEnabled(), true, 'Cancel is enabled while a stage runs');
    assert.equal((await readMeshReport(page)).vertices, 640 * 320, 'the big mesh is loaded and shown');
    // The solve runs in the worker: the page keeps drawing frames meanwhile.
    const before = await readProbe(page);
    await page.waitForTimeout(1000);
    const after = await readProbe(page);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'eigenfield',
      'still solving after a second (else the mesh is too small for this test)');
    const framesDuringSolve = after.frames - before.frames;
    console.log(`requestAnimationFrame callbacks in 1 s of solving: ${framesDuringSolve}, longest gap ${after.maxGapMs.toFixed(0)} ms`);
    assert.ok(framesDuringSolve >= 10, `the page keeps animating during the solve: ${framesDuringSolve} frames in 1 s`);
    await page.screenshot({ path: path.join(screenshotDir, 'cancel-solving.png') });

    await cancel.click();
    const text = await waitForStage(page, 'cancelled');
    assert.match(text, /^Cancelled during eigenfield \(\d+\.\d s\)/, `the status says what was cancelled: "${text}"`);
    assert.match(text, /big-torus\.obj is still loaded/);
    assert.equal(await cancel.isDisabled(), true, 'Cancel is disabled again');
    assert.match(await page.locator('[data-testid=complex-note]').textContent(), /Cancelled during eigenfield/);
    assert.equal(await page.locator('[data-testid=field-input]').isEnabled(), true, 'the field input works again');
    // The new worker got the mesh back (Compute is enabled once it has read it).
    await page.locator('[data-testid=compute-button]:enabled').waitFor({ timeout: STAGE_TIMEOUT_MS });
    await page.screenshot({ path: path.join(screenshotDir, 'cancel-cancelled.png') });

    // Compute on the reloaded mesh starts the solve again in the new worker; cancel it again.
    await page.locator('[data-testid=compute-button]').click();
    await waitForStage(page, 'eigenfield');
    await cancel.click();
    assert.match(await waitForStage(page, 'cancelled'), /^Cancelled during eigenfield/);

    // The quad mesh stage of the 200k-vertex mesh takes seconds too: cancel that. (A 50k mesh's
    // remesh now ends in under a second, sometimes before the click lands.)
    await input.setInputFiles({ name: 'torus-200k.obj', mimeType: 'text/plain', buffer: Buffer.from(big) });
    await waitForStage(page, 'remesh');
    await cancel.click();
    assert.match(await waitForStage(page, 'cancelled'), /^Cancelled during remesh \(\d+\.\d s\): torus-200k\.obj is still loaded/);
    assert.equal((await page.locator('[data-testid=report]').textContent()).trim(), '', 'no quad mesh after a cancelled remesh');
    assert.equal(await page.locator('[data-testid=persistence-slider]').isDisabled(), true, 'no complex in the new worker: the slider is off');

    // Another mesh: the whole pipeline in the new worker.
    await input.setInputFiles({ name: 'torus.off', mimeType: 'text/plain', buffer: Buffer.from(toOff(torus(40, 20))) });
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && /torus\.off/.test(status.textContent);
    }, null, { timeout: STAGE_TIMEOUT_MS });
    assert.equal((await readReport(page)).genus, 1);
    // And another field of it: the new worker holds the mesh's session.
    await setField(page, 6);
    await waitForFieldSettled(page, 6);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'done');
    assert.equal(await cancel.isDisabled(), true);
    await page.screenshot({ path: path.join(screenshotDir, 'cancel-after.png') });
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('an error in the worker is shown in the page, the worker is recreated with the mesh, and Compute works again', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    // The app's worker (wasm/worker.js); the build with threads adds its pthread worker
    // (eigenquad.worker-*.js), a worker of that worker.
    const appWorkers = page.workers().filter((w) => !/eigenquad\.worker/.test(w.url()));
    assert.equal(appWorkers.length, 1, `one worker so far: ${page.workers().map((w) => w.url()).join(', ')}`);
    const first = appWorkers[0];
    // An uncaught exception in the worker: its 'error' event reaches the page.
    await first.evaluate(() => {
      setTimeout(() => {
        throw new Error('simulated worker crash');
      }, 0);
    });
    const message = await waitForStage(page, 'error');
    assert.match(message, /simulated worker crash/, `the page says what happened: "${message}"`);
    assert.match(message, /restarting the worker/);
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-code'), 'workerDied');
    // A new worker gets the bunny again; the pipeline is not re-run by itself.
    await page.waitForFunction(() => /restarted/.test(document.querySelector('[data-testid=complex-note]').textContent), null, { timeout: STAGE_TIMEOUT_MS });
    await page.locator('[data-testid=compute-button]:enabled').waitFor({ timeout: STAGE_TIMEOUT_MS });
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'error', 'the error stays shown until the next run');
    assert.equal(await page.locator('[data-testid=persistence-slider]').isDisabled(), true, 'no complex in the new worker');
    await page.screenshot({ path: path.join(screenshotDir, 'worker-restarted.png') });
    await page.locator('[data-testid=compute-button]').click();
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && /bunny\.obj/.test(status.textContent);
    }, null, { timeout: STAGE_TIMEOUT_MS });
    assert.equal((await readReport(page)).field, DEFAULT_FIELD);
    // The only console errors are the simulated crash's own.
    assert.deepEqual(problems.filter((p) => !/simulated worker crash/.test(p)), [], 'no other console errors');
  } finally {
    await page.close();
  }
});

test('the spectrum strip plots the computed eigenvalues against Weyl\'s law; clicking one picks that field', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const strip = page.locator('[data-testid=spectrum-strip]');
    assert.equal(await strip.getAttribute('data-field'), String(DEFAULT_FIELD));
    const points = await strip.locator('circle[data-index]').evaluateAll((cs) => cs.map((c) => ({
      index: Number(c.dataset.index), value: Number(c.dataset.value), chosen: c.classList.contains('chosen'), pickable: c.classList.contains('pickable'),
    })));
    // A band solve returns the values whose labels its inertia checks prove: from its shift to
    // the last gap checked on the field's side (a few values; the rest of its window is dropped).
    assert.ok(points.length >= 3, `a band of eigenvalues: ${points.length}`);
    assert.equal(Number(await strip.getAttribute('data-count')), points.length);
    const indices = points.map((p) => p.index);
    assert.ok(indices.includes(DEFAULT_FIELD), `the band holds field ${DEFAULT_FIELD}: ${indices}`);
    for (let i = 1; i < points.length; i++) {
      assert.equal(points[i].index, points[i - 1].index + 1, 'consecutive indices');
      assert.ok(points[i].value >= points[i - 1].value, `eigenvalues ascend: ${JSON.stringify(points)}`);
    }
    assert.deepEqual(points.filter((p) => p.chosen).map((p) => p.index), [DEFAULT_FIELD], `field ${DEFAULT_FIELD} is highlighted`);
    assert.equal(await strip.locator('line.weyl').count(), 1, "Weyl's line is drawn");
    // Weyl's law is an estimate: for the bunny the eigenvalues are within a factor 2 of it.
    const area = (await readMeshReport(page)).surface_area;
    const lambda = points.find((p) => p.index === DEFAULT_FIELD).value;
    const weyl = (4 * Math.PI * DEFAULT_FIELD) / area;
    assert.ok(lambda > weyl / 2 && lambda < weyl * 2, `λ${DEFAULT_FIELD} = ${lambda}, Weyl ${weyl}`);
    const caption = await page.locator('[data-testid=spectrum-counts]').textContent();
    const counts = await readCounts(page);
    assert.match(caption, new RegExp(`λ${DEFAULT_FIELD} = `));
    assert.ok(caption.includes(`Level ${counts.steps}: ${counts.minima} min · ${counts.saddles} saddles · ${counts.maxima} max`), `counts next to the strip: "${caption}"`);
    assert.match(caption, new RegExp(`Field ${DEFAULT_FIELD}, raw: \\d+ min · \\d+ saddles · \\d+ max`));
    await strip.screenshot({ path: path.join(screenshotDir, 'spectrum-strip.png') });

    // Click another point: the field input, the complex and the quad mesh follow.
    // (Fields the bunny's complex can be laid out with; 10, 17 and 19 cannot.)
    const target = [14, 18, 15, 20, 13, 6, 8, 9].find((j) => j !== DEFAULT_FIELD && indices.includes(j))
      ?? indices.find((j) => j >= 1 && j !== DEFAULT_FIELD && ![10, 17, 19].includes(j));
    await strip.locator(`circle[data-index="${target}"]`).click();
    await waitForFieldSettled(page, target);
    assert.equal(await page.locator('[data-testid=field-input]').inputValue(), String(target));
    assert.match(await page.locator('[data-testid=eigenvalue]').textContent(), /^λ/);
    const log = JSON.parse(await page.locator('[data-testid=stage-log]').textContent());
    assert.ok(log.some((e) => e.stage === 'complex'), `a new complex was computed: ${JSON.stringify(log)}`);
    assert.equal(await strip.locator('circle.chosen').getAttribute('data-index'), String(target));
    assert.ok(Number(await strip.getAttribute('data-count')) >= points.length, 'the strip keeps what it knew');
    await page.screenshot({ path: path.join(screenshotDir, 'spectrum-picked.png') });
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

/** The marker's x and level, and the diagram's plot box in page pixels. */
async function readMarker(page) {
  return page.locator('[data-testid=persistence-diagram]').evaluate((svg) => {
    const marker = svg.querySelector('[data-testid=persistence-marker]');
    return { steps: Number(svg.dataset.steps), markerSteps: Number(marker.dataset.steps), x: Number(marker.getAttribute('x1')) };
  });
}

test('the persistence diagram shows the cancellations, follows the slider and sets the level without an eigensolve', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const diagram = page.locator('[data-testid=persistence-diagram]');
    const slider = page.locator('[data-testid=persistence-slider]');
    const max = Number(await slider.getAttribute('max'));
    assert.ok(max >= 4, `the bunny's hierarchy has steps: ${max}`);
    assert.equal(Number(await diagram.getAttribute('data-pairs')), max, 'one point per cancellation');
    assert.equal(await diagram.locator('circle.pair').count(), max);
    assert.ok(await diagram.locator('circle.pair.min').count() > 0 && await diagram.locator('circle.pair.max').count() > 0, 'both kinds of pairs');
    const auto = await readCounts(page);
    assert.equal((await readMarker(page)).markerSteps, auto.steps, 'the marker starts at the auto level');
    await diagram.screenshot({ path: path.join(screenshotDir, 'persistence-diagram.png') });

    // Slider -> marker.
    await moveSlider(page, 0);
    const left = await readMarker(page);
    assert.equal(left.markerSteps, 0);
    await moveSlider(page, max);
    const right = await readMarker(page);
    assert.equal(right.markerSteps, max);
    assert.ok(right.x > left.x + 100, `the marker moves across: ${left.x} -> ${right.x}`);
    const mid = Math.floor(max / 2);
    await moveSlider(page, mid);
    const middle = await readMarker(page);
    assert.ok(middle.x > left.x && middle.x < right.x, 'the marker sits in between');

    // Diagram -> slider: a click at a quarter of the plot's width (viewBox units 40..292 of 300).
    const box = await diagram.boundingBox();
    const xAt = (fraction) => box.x + ((40 + fraction * (300 - 40 - 8)) / 300) * box.width;
    const yMid = box.y + box.height / 2;
    const want = Math.round(0.25 * max);
    await page.mouse.click(xAt(0.25), yMid);
    await page.waitForFunction((w) => {
      const counts = document.querySelector('[data-testid=complex-counts]').textContent;
      const log = document.querySelector('[data-testid=stage-log]').textContent;
      return counts !== '' && JSON.parse(counts).steps === w && log !== '';
    }, want, { timeout: STAGE_TIMEOUT_MS });
    assert.equal(Number(await slider.inputValue()), want, 'the click moved the slider');
    assert.equal((await readMarker(page)).markerSteps, want);
    const log = JSON.parse(await page.locator('[data-testid=stage-log]').textContent());
    assert.deepEqual([...new Set(log.map((e) => e.stage))], ['level'], `a diagram click only re-levels: ${JSON.stringify(log)}`);
    const counts = await readCounts(page);
    assert.equal(counts.euler, 2);

    // Drag from a quarter to three quarters.
    const want2 = Math.round(0.75 * max);
    await page.mouse.move(xAt(0.25), yMid);
    await page.mouse.down();
    for (const f of [0.4, 0.55, 0.7, 0.75]) await page.mouse.move(xAt(f), yMid);
    await page.mouse.up();
    await page.waitForFunction((w) => {
      const counts = document.querySelector('[data-testid=complex-counts]').textContent;
      const log = document.querySelector('[data-testid=stage-log]').textContent;
      return counts !== '' && JSON.parse(counts).steps === w && log !== '';
    }, want2, { timeout: STAGE_TIMEOUT_MS });
    assert.equal(Number(await slider.inputValue()), want2, 'the drag moved the slider');
    const dragLog = JSON.parse(await page.locator('[data-testid=stage-log]').textContent());
    assert.deepEqual([...new Set(dragLog.map((e) => e.stage))], ['level'], `a drag only re-levels: ${JSON.stringify(dragLog)}`);
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'persistence-dragged.png') });
    await page.locator('section.complex').screenshot({ path: path.join(screenshotDir, 'complex-panel.png') });
    assert.equal(await page.locator('[data-testid=status]').getAttribute('data-stage'), 'done');
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('multi-saddles: the pillow\'s monkey saddle is split in two saddles drawn with rings, and the counts say so', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const counts = page.locator('[data-testid=complex-counts]');
    const viewport = page.locator('#viewport');
    // The bunny's default field has no multi-saddle: nothing is ringed.
    assert.equal(await counts.getAttribute('data-split-saddles'), '0');
    assert.equal(await viewport.getAttribute('data-split-saddles'), '0');

    await page.locator('[data-testid=sample-select]').selectOption('pillow');
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return ['done', 'error'].includes(status.dataset.stage) && status.textContent.includes('pillow.off');
    }, null, { timeout: STAGE_TIMEOUT_MS });
    assert.equal(await page.locator('[data-testid=field-input]').inputValue(), '14', 'the pillow is shown with its field 14');
    await page.locator('[data-testid=view-mode]').selectOption('eigenfield');
    const shown = async () => ({
      counted: Number(await counts.getAttribute('data-split-saddles')),
      drawn: Number(await viewport.getAttribute('data-split-saddles')),
      ...(await readCounts(page)),
    });
    const auto = await shown();
    assert.ok(auto.counted >= 2, `a monkey saddle splits into at least 2 saddles: ${JSON.stringify(auto)}`);
    assert.equal(auto.drawn, auto.counted, 'one ring per split saddle');
    assert.ok(auto.splitSaddles <= auto.saddles);
    const rows = await page.locator('#complex-table tr').allTextContents();
    assert.ok(rows.some((r) => r.includes('split from multi-saddles') && r.endsWith(String(auto.counted))), `the table counts them: ${rows}`);
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'multi-saddle.png') });

    // Every level: rings drawn = split saddles counted, never more as cancellations go on.
    const max = Number(await page.locator('[data-testid=persistence-slider]').getAttribute('max'));
    let last = Infinity;
    for (let steps = 0; steps <= max; ++steps) {
      await moveSlider(page, steps);
      const now = await shown();
      assert.equal(now.drawn, now.counted, `level ${steps}: rings drawn = split saddles`);
      assert.ok(now.counted <= last, `level ${steps}: cancellations never add split saddles`);
      last = now.counted;
    }
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('progress: a run shows each stage\'s name and time with a bar driven by the worker, and ends complete with the stage times listed', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const panel = page.locator('[data-testid=progress]');
    assert.equal(await panel.getAttribute('data-state'), 'complete', 'the default mesh\'s run ended complete');
    // Record every state, stage and bar value the panel goes through during the next run.
    await page.evaluate(() => {
      const root = document.querySelector('[data-testid=progress]');
      const bar = root.querySelector('[role=progressbar]');
      const label = root.querySelector('.progress-label');
      window.__progress = [];
      new MutationObserver(() => {
        window.__progress.push({ state: root.dataset.state, stage: root.dataset.stage ?? null, value: Number(bar.getAttribute('aria-valuenow')), label: label.textContent });
      }).observe(root, { attributes: true, subtree: true, childList: true, characterData: true });
    });
    await page.locator('[data-testid=sample-select]').selectOption('torus');
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && status.textContent.includes('torus.off');
    }, null, { timeout: STAGE_TIMEOUT_MS });
    const seen = await page.evaluate(() => window.__progress);
    const running = seen.filter((r) => r.state === 'running');
    assert.ok(running.length > 0, 'the panel was running');
    const order = [...new Set(running.map((r) => r.stage))];
    assert.deepEqual(order.filter((x) => ['read', 'eigenbasis', 'complex', 'optimize', 'parameterize', 'resample', 'relax', 'snap', 'orthogonalize', 'diagonals', 'fit', 'quality'].includes(x)), order,
      `known stage names: ${order}`);
    for (const want of ['read', 'eigenbasis', 'complex', 'optimize', 'orthogonalize', 'diagonals', 'quality']) assert.ok(order.includes(want), `stage ${want} was shown: ${order}`);
    assert.ok(order.indexOf('read') < order.indexOf('eigenbasis') && order.indexOf('eigenbasis') < order.indexOf('complex')
      && order.indexOf('complex') < order.indexOf('optimize') && order.indexOf('optimize') < order.indexOf('quality'), `in pipeline order: ${order}`);
    assert.ok(running.some((r) => /Eigenbasis \(band solve\).* s \(run \d+\.\d s\)/.test(r.label)), 'the label names the stage and its time');
    const values = running.map((r) => r.value);
    assert.ok(values.every((v, i) => i === 0 || v >= values[i - 1]), `the bar only moves forward: ${values}`);
    assert.ok(values.at(-1) < 100, 'not full before the end');
    assert.equal(await panel.getAttribute('data-state'), 'complete');
    assert.equal(await panel.locator('[role=progressbar]').getAttribute('aria-valuenow'), '100');
    const times = await page.locator('[data-testid=progress-times] li').evaluateAll((lis) => lis.map((li) => ({
      stage: li.dataset.stage, ms: Number(li.dataset.ms), core: li.dataset.coreS === undefined ? null : Number(li.dataset.coreS), text: li.textContent,
    })));
    assert.deepEqual(times.map((t) => t.stage), order, 'one time per stage of the run');
    for (const t of times) {
      assert.ok(t.ms >= 0 && Number.isFinite(t.ms), `${t.stage}: ${t.ms} ms`);
      assert.match(t.text, /: \d+\.\d\d s/);
      assert.doesNotMatch(t.text, /undefined/, `a name for stage ${t.stage}`);
    }
    const report = await readReport(page);
    const optimize = times.find((t) => t.stage === 'optimize');
    assert.equal(optimize.core, report.timings.optimize, 'the core\'s own time next to the page\'s');
    for (const stage of ['parameterize', 'resample', 'orthogonalize', 'diagonals', 'quality']) {
      assert.equal(times.find((t) => t.stage === stage)?.core, report.timings[stage], `${stage}: the core's time`);
    }
    console.log(`progress times: ${JSON.stringify(times.map((t) => [t.stage, t.ms, t.core]))}`);
    // The quad mesh's stages between its first and last notice: the page's time is the core's (the
    // notices carry the core's seconds, which place each start however the messages arrive), give or
    // take the posting; before, a burst of notices left the later stages at 0.00 s.
    for (const t of times.filter((x) => ['parameterize', 'resample', 'relax', 'orthogonalize'].includes(x.stage) && x.core !== null)) {
      assert.ok(Math.abs(t.ms - 1000 * t.core) <= 5 + 0.25 * 1000 * t.core, `${t.stage}: the page's ${t.ms} ms against the core's ${t.core} s`);
    }
    await page.locator('.progress-details').evaluate((d) => { d.open = true; });
    await page.locator('section.progress').screenshot({ path: path.join(screenshotDir, 'progress.png') });
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('the stage stepper walks from the raw complex to Catmull-Clark, explaining each step', async () => {
  const { page, problems } = await openPage();
  try {
    await waitForStage(page, 'done');
    const stepper = page.locator('[data-testid=stage-stepper]');
    const explanation = page.locator('[data-testid=stage-explanation]');
    const numbers = page.locator('[data-testid=stage-numbers]');
    const viewport = page.locator('#viewport');
    assert.deepEqual(await stepper.locator('button').evaluateAll((bs) => bs.map((b) => b.dataset.step)),
      ['raw', 'simplified', 'merged', 'straightened', 'parameterized', 'quads', 'subdivided'], 'the issue\'s seven stages, in order');
    assert.equal(await stepper.getAttribute('data-step'), 'quads', 'the quad mesh is the step shown at the end of the pipeline');
    const base = await readReport(page);
    const slider = page.locator('[data-testid=persistence-slider]');
    const auto = Number(await slider.inputValue());

    const step = async (id) => {
      await stepper.locator(`button[data-step=${id}]`).click();
      assert.equal(await stepper.locator(`button[data-step=${id}]`).getAttribute('aria-pressed'), 'true');
    };
    /** Waits for the quad report of the step's variant and 'done'. */
    const quadsWith = async (pred) => {
      await page.waitForFunction((src) => {
        const r = document.querySelector('[data-testid=report]').textContent;
        const stage = document.querySelector('[data-testid=status]').dataset.stage;
        // eslint-disable-next-line no-new-func
        return stage === 'done' && r !== '' && new Function('r', `return ${src}`)(JSON.parse(r));
      }, pred, { timeout: STAGE_TIMEOUT_MS });
      return readReport(page);
    };

    await step('raw');
    await page.waitForFunction(() => JSON.parse(document.querySelector('[data-testid=complex-counts]').textContent || '{}').steps === 0);
    assert.match(await explanation.textContent(), /Morse–Smale complex/);
    assert.match(await explanation.textContent(), /level 0/);
    assert.equal(await viewport.getAttribute('data-view'), 'eigenfield');
    const raw = await readCounts(page);
    assert.match(await numbers.textContent(), new RegExp(`${raw.saddles.toLocaleString('en-US')} saddles`));
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'step-1-raw.png') });

    await step('simplified');
    await page.waitForFunction((a) => JSON.parse(document.querySelector('[data-testid=complex-counts]').textContent || '{}').steps === a, auto);
    assert.match(await explanation.textContent(), /persistence/);
    assert.match(await explanation.textContent(), /cells = 2 × saddles/);
    assert.match(await numbers.textContent(), new RegExp(`^Level ${auto} of`));
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'step-2-simplified.png') });

    await step('merged');
    assert.equal(await viewport.getAttribute('data-view'), 'base');
    assert.equal(await viewport.getAttribute('data-base-stage'), 'merged');
    assert.match(await explanation.textContent(), /sliver/);
    const o = base.optimize;
    assert.match(await numbers.textContent(), new RegExp(`^${o.merged_slivers} slivers? merged \\(saddle diagonal < ${base.sliver_ratio} `));
    if (typeof o.smallest_sliver_ratio === 'number') {
      assert.ok((await numbers.textContent()).includes(`ratio ${Number(o.smallest_sliver_ratio.toPrecision(3))}`), 'the thinnest cell\'s ratio');
    }
    // A merged saddle (magenta) and the saddle it absorbed (grey) per merge.
    assert.equal(Number(await viewport.getAttribute('data-base-marks')), 2 * o.merged_slivers);
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'step-3-merged.png') });

    await step('straightened');
    assert.equal(await viewport.getAttribute('data-view'), 'base');
    assert.equal(await viewport.getAttribute('data-base-stage'), 'straightened');
    assert.match(await explanation.textContent(), /shortest path/);
    const len = (x) => String(Number(x.toPrecision(3)));
    assert.ok((await numbers.textContent()).includes(`total arc length ${len(o.arc_length_before)} → ${len(o.arc_length_after)}`),
      `arc lengths before and after: "${await numbers.textContent()}"`);
    assert.ok(o.arc_length_after < o.arc_length_before, 'straightening shortens the arcs');
    assert.match(await numbers.textContent(), new RegExp(`${base.cells} base cells`));
    assert.ok((await numbers.textContent()).includes(`${o.refined_extrema} crowded extrema refined`),
      `the refinement's count is shown: "${await numbers.textContent()}"`);
    assert.equal((await numbers.textContent()).includes(`${o.saddle_order_refusals} would have taken an arc out of its saddle past its neighbour`),
      o.saddle_order_refusals > 0, `the saddle-order refusals (${o.saddle_order_refusals}) are shown when there are any: "${await numbers.textContent()}"`);
    await frames(page);
    const straightShot = await page.locator('#viewport canvas').screenshot();
    await page.screenshot({ path: path.join(screenshotDir, 'step-4-straightened.png') });

    await step('parameterized');
    await page.waitForFunction((cells) => document.querySelector('#viewport').dataset.paramCells === String(cells), base.cells, { timeout: STAGE_TIMEOUT_MS });
    assert.equal(await viewport.getAttribute('data-view'), 'parameterized');
    assert.match(await explanation.textContent(), /unit square/);
    assert.match(await explanation.textContent(), /checkerboard/);
    assert.match(await numbers.textContent(), new RegExp(`^${base.cells} cells, each on the unit square`));
    await frames(page);
    const paramShot = await page.locator('#viewport canvas').screenshot();
    await page.screenshot({ path: path.join(screenshotDir, 'step-5-parameterized.png') });
    // Each cell tinted in its own colour: many more hues than the plain base view.
    const paramHues = distinctHues(decodePng(paramShot));
    assert.ok(paramHues >= 4 && paramHues > distinctHues(decodePng(straightShot)), `checkerboard hues: ${paramHues}`);

    await step('quads');
    assert.equal(await viewport.getAttribute('data-view'), 'quads');
    const quads = await quadsWith('r.relax === 35 && r.subdivide === 0');
    assert.equal(quads.faces, base.faces);
    assert.match(await explanation.textContent(), /relaxation/);
    assert.match(await numbers.textContent(), new RegExp(`${quads.faces.toLocaleString('en-US')} quads`));

    await step('subdivided');
    const cc = await quadsWith('r.subdivide === 1');
    assert.equal(cc.faces, 4 * quads.faces, 'Catmull-Clark: four quads per quad');
    assert.equal(cc.pure_quad, true);
    assert.match(await explanation.textContent(), /Catmull–Clark/);
    assert.equal(Number(await viewport.getAttribute('data-quads')), cc.faces);
    await frames(page);
    await page.screenshot({ path: path.join(screenshotDir, 'step-6-catmull-clark.png') });
    // The variant sticks for the d slider until another step is chosen.
    const log = JSON.parse(await page.locator('[data-testid=quad-log]').textContent());
    assert.ok(!log.some((e) => e.stage === 'eigenbasis' || e.stage === 'complex'), `no solve for a step: ${JSON.stringify(log)}`);
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('measurements on a ~50k-vertex mesh: file to quad mesh, slider moves, frames during the solve (reported)', async () => {
  const { page, problems } = await openPage();
  try {
    await page.setViewportSize(TIMING_VIEWPORT);
    await waitForStage(page, 'done');
    await installProbe(page);
    const loadBefore = os.loadavg();
    const nu = 320;
    const nv = 160;
    const obj = bumpyTorusObj(nu, nv);
    const t0 = Date.now();
    await page.locator('[data-testid=mesh-input]').setInputFiles({ name: 'torus-50k.obj', mimeType: 'text/plain', buffer: Buffer.from(obj) });
    await page.waitForFunction(() => {
      const status = document.querySelector('[data-testid=status]');
      return status.dataset.stage === 'done' && /torus-50k\.obj/.test(status.textContent);
    }, null, { timeout: STAGE_TIMEOUT_MS });
    const status = await page.locator('[data-testid=status]').textContent();
    const wallMs = Date.now() - t0;
    const probe = await readProbe(page);
    const report = await readReport(page);
    const mesh = await readMeshReport(page);
    assert.equal(mesh.vertices, nu * nv);
    assert.equal(report.genus, 1, status);
    const at = (stage) => probe.stages.find((s) => s.stage === stage);
    const doneAt = at('done');
    assert.ok(probe.changeAt !== null && doneAt, `stages: ${JSON.stringify(probe.stages)}`);
    const stageMs = {};
    for (let i = 0; i + 1 < probe.stages.length; i++) stageMs[probe.stages[i].stage] = Math.round(probe.stages[i + 1].t - probe.stages[i].t);
    const solve = at('eigenfield');
    const afterSolve = probe.stages[probe.stages.indexOf(solve) + 1];
    const solveFrames = afterSolve.frames - solve.frames;
    const solveMs = afterSolve.t - solve.t;

    // Slider moves: input event to the counts updated, several times.
    const slider = page.locator('[data-testid=persistence-slider]');
    const max = Number(await slider.getAttribute('max'));
    // The first move also switches the view from the quad mesh to the eigenfield and its complex
    // (its first draw compiles shaders): timed, but reported apart from the others.
    // Then about 20 moves back and forth across the hierarchy.
    const base = [0, max, Math.floor(max / 2), 0, max, Math.floor(max / 4), Math.floor((3 * max) / 4), 1, max - 1, 0, max];
    const targets = [...base, ...base.slice(1).reverse(), 1, 0]
      .filter((s, i, all) => s >= 0 && s <= max && (i === 0 || s !== all[i - 1]));
    // Each move also reports where its time went, from the page's marks of its 'level' request
    // (main.js): input to the request sent, to the reply back in the page, and the worker's own
    // time for it. `drawn`: also wait for the frame showing the level (the second animation frame
    // after the counts: the one that drew it has then been composited).
    const move = (value, drawn = false) => page.evaluate(({ value, drawn }) => new Promise((resolve) => {
      const counts = document.querySelector('[data-testid=complex-counts]');
      const s = document.querySelector('[data-testid=persistence-slider]');
      const start = performance.now();
      const finish = (ms) => {
        const mark = (name) => performance.getEntriesByName(name, 'mark').find((m) => m.startTime >= start && m.detail?.steps === value);
        const sent = mark('eigenquad:level-sent');
        const reply = mark('eigenquad:level-reply');
        resolve({
          ms,
          sentMs: sent ? sent.startTime - start : null,
          replyMs: reply ? reply.startTime - start : null,
          workerMs: reply?.detail?.workerMs ?? null,
          drawnMs: drawn ? performance.now() - start : null,
        });
      };
      const check = () => {
        const text = counts.textContent;
        if (text !== '' && JSON.parse(text).steps === value) {
          observer.disconnect();
          const ms = performance.now() - start;
          if (drawn) requestAnimationFrame(() => requestAnimationFrame(() => finish(ms)));
          else finish(ms);
        }
      };
      const observer = new MutationObserver(check);
      observer.observe(counts, { childList: true, characterData: true, subtree: true });
      s.value = String(value);
      s.dispatchEvent(new Event('input', { bubbles: true }));
      check();
    }), { value, drawn });
    const round = (x) => (x === null ? null : Math.round(x * 10) / 10);
    const moves = [];
    for (const target of targets) moves.push(await move(target));
    const firstMove = moves.shift();
    const sliderMs = moves.map((m) => round(m.ms));
    const firstMoveMs = round(firstMove.ms);
    const sorted = [...sliderMs].sort((a, b) => a - b);
    const stats = (values) => {
      const v = values.filter((x) => x !== null).sort((a, b) => a - b);
      return v.length ? { median: round(v[Math.floor(v.length / 2)]), max: round(v.at(-1)) } : null;
    };
    // A few more moves, each waiting for its frame (apart: the moves above do not wait for it).
    const drawnMoves = [];
    for (const target of [max, 0, Math.floor(max / 2), max, 0]) drawnMoves.push(await move(target, true));
    const timings = {
      mesh: { name: 'bumpy torus', vertices: mesh.vertices, faces: mesh.faces },
      viewport: TIMING_VIEWPORT,
      file_to_done_ms: Math.round(doneAt.t - probe.changeAt),
      file_to_done_wall_ms: wallMs,
      stage_ms: stageMs,
      quad_mesh: { faces: report.faces, cells: report.cells, d: report.d, field: report.field, core_timings_s: report.timings },
      // The core's own seconds summed (read to quality): file_to_done_ms minus this is the page's share.
      core_total_ms: Math.round(1000 * Object.values(report.timings ?? {}).reduce((sum, s) => sum + (typeof s === 'number' ? s : 0), 0)),
      slider: {
        first_move_with_view_switch_ms: firstMoveMs,
        moves: sliderMs.length,
        median_ms: sorted[Math.floor(sorted.length / 2)],
        max_ms: sorted.at(-1),
        all_ms: sliderMs,
        hierarchy_steps: max,
        // Where a move's time goes: input event to its 'level' request sent, to the reply handled
        // in the page (worker time + message passing + waiting for the main thread), and the
        // worker's own time for the request.
        breakdown: {
          sent_ms: stats(moves.map((m) => m.sentMs)),
          reply_ms: stats(moves.map((m) => m.replyMs)),
          worker_ms: stats(moves.map((m) => m.workerMs)),
          first_move: { sent_ms: round(firstMove.sentMs), reply_ms: round(firstMove.replyMs), worker_ms: round(firstMove.workerMs) },
        },
        // Input event to the frame with the new level composited (WebGL in software here).
        drawn: { moves: drawnMoves.length, counts_ms: drawnMoves.map((m) => round(m.ms)), drawn_ms: drawnMoves.map((m) => round(m.drawnMs)) },
      },
      raf_during_eigenfield_stage: { frames: solveFrames, stage_ms: Math.round(solveMs), fps: Math.round((1000 * solveFrames) / Math.max(1, solveMs)) },
      longest_frame_gap_ms_file_to_done: Math.round(probe.maxGapMs),
      targets: { file_to_quads_ms: 5000, slider_ms: 50 },
      // 1, 5 and 15 minute load averages of the machine before and after (2 cores here).
      load_average: { before: loadBefore.map((x) => Math.round(x * 100) / 100), after: os.loadavg().map((x) => Math.round(x * 100) / 100) },
      when: new Date().toISOString(),
    };
    console.log(JSON.stringify(timings));
    fs.mkdirSync(path.join(repoRoot, 'test-output'), { recursive: true });
    fs.writeFileSync(path.join(repoRoot, 'test-output/e2e-timings.json'), `${JSON.stringify(timings, null, 2)}\n`);
    assert.ok(solveFrames > 0, 'frames were drawn during the solve');
    assert.ok(sliderMs.length >= 3, 'several slider moves were timed');
    await page.screenshot({ path: path.join(screenshotDir, 'torus-50k.png') });
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

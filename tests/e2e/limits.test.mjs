// Limits in the browser (issue 7): a mesh whose pipeline would not fit the WebAssembly heap is
// refused as soon as it is read, with a message, and the page keeps the mesh it had; running
// out of memory inside the worker is reported and the worker replaced, and the next file works.
// The page's ?maxHeapMB= cap lets a 60k-vertex torus stand for a mesh too large for 4 GB, and
// ?testHooks=1 exposes the worker's test-only request that really runs its heap out.
import test from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import bunny from 'bunny';
import { torus, toOff } from '../wasm/meshes.mjs';
import { useBrowser, openPage, waitForStage, readReport, readMeshReport, screenshotDir } from './helpers.mjs';

useBrowser();

const status = (page) => page.locator('[data-testid=status]');

test('a mesh over the heap cap is refused with a message; out of memory restarts the worker; the next file works', async () => {
  const { page, problems } = await openPage('?maxHeapMB=200&testHooks=1');
  try {
    await waitForStage(page, 'done');
    const bunnyVertices = (await readMeshReport(page)).vertices;
    assert.equal(bunnyVertices, bunny.positions.length);
    const input = page.locator('[data-testid=mesh-input]');

    // 346 x 173 = 59,858 vertices: about 247 MB by the measured estimate, over the 200 MB cap.
    await input.setInputFiles({ name: 'big-torus.off', mimeType: 'text/plain', buffer: Buffer.from(toOff(torus(346, 173))) });
    const refused = await waitForStage(page, 'error');
    assert.match(refused, /^big-torus\.off: a mesh of 60k vertices needs about 2\d\d MB, more than the 200 MB set as the cap of the WebAssembly heap; use the eigenquad CLI for it/);
    assert.equal(await status(page).getAttribute('data-code'), 'tooLarge');
    // Nothing was computed for it and the bunny is still the page's mesh.
    assert.equal((await readMeshReport(page)).vertices, bunnyVertices);
    assert.equal((await readReport(page)).mesh, 'bunny.obj');
    await page.screenshot({ path: path.join(screenshotDir, 'limits-refused.png') });

    // A real out-of-memory in the worker (TEST HOOK): reported, the worker replaced.
    const code = await page.evaluate(() => globalThis.eigenquadTestHooks.exhaustMemory().then(() => 'resolved', (e) => e.code));
    assert.equal(code, 'outOfMemory');
    const oom = await waitForStage(page, 'error');
    assert.match(oom, /Out of memory while allocating for the out-of-memory test \(the WebAssembly heap had grown to \d\.\d GB of at most 4\.0 GB\); the worker was stopped\. A mesh this large needs the eigenquad CLI\. \(restarting the worker\)/);
    assert.equal(await status(page).getAttribute('data-code'), 'outOfMemory');
    await page.screenshot({ path: path.join(screenshotDir, 'limits-out-of-memory.png') });

    // The new worker takes the next file through the whole pipeline.
    await input.setInputFiles({ name: 'torus.off', mimeType: 'text/plain', buffer: Buffer.from(toOff(torus(40, 20))) });
    const done = await waitForStage(page, 'done');
    assert.match(done, /torus\.off/);
    const quads = await readReport(page);
    assert.equal(quads.mesh, 'torus.off');
    assert.equal(quads.pure_quad, true);
    await page.screenshot({ path: path.join(screenshotDir, 'limits-after-restart.png') });
    assert.deepEqual(problems, [], 'no console errors');
  } finally {
    await page.close();
  }
});

test('without the test flag the worker does not know the out-of-memory request', async () => {
  const { page } = await openPage();
  try {
    assert.equal(await page.evaluate(() => typeof globalThis.eigenquadTestHooks), 'undefined');
  } finally {
    await page.close();
  }
});

// Limits (issue 7): Session.load refuses a mesh too large for the WebAssembly heap (by the
// measured estimate, before any stage runs) or over the readers' vertex cap, keeping the
// previous mesh; a real out-of-memory aborts the module in a way the worker can recognize.
import test from 'node:test';
import assert from 'node:assert/strict';
import { torus, toOff } from './meshes.mjs';
import { loadEigenquad, expectError, withSession as withSessionOf } from './helpers.mjs';
import { isOutOfMemory, EigenquadError } from '../../wasm/eigenquad.js';

const eq = await loadEigenquad();
const withSession = (off, name, fn) => withSessionOf(eq, off, name, fn);
const GB = 2 ** 30, MB = 2 ** 20;

test('the heap estimate: about 3.6 KB per vertex, so some 1.18M vertices fit in the 4 GB heap', () => {
  assert.ok(eq.heapMaxBytes > 4 * GB - MB && eq.heapMaxBytes <= 4 * GB, `${eq.heapMaxBytes}`); // 4 GB less one 64 KB page
  const perVertex = (eq.estimateHeapBytes(600_000) - eq.estimateHeapBytes(100_000)) / 500_000;
  assert.ok(perVertex > 3000 && perVertex < 4000, `${perVertex} bytes per vertex`);
  assert.ok(eq.estimateHeapBytes(1_100_000) < eq.heapMaxBytes);
  assert.ok(eq.estimateHeapBytes(1_250_000) > eq.heapMaxBytes);
  assert.throws(() => eq.estimateHeapBytes(-1), TypeError);
});

test('load refuses a mesh over maxHeapBytes and keeps the previous one', () => {
  const small = torus(40, 20); // 800 vertices
  const big = torus(100, 50); // 5000 vertices: about 32 + 17 MB
  withSession(toOff(small), 'small.off', (session) => {
    const need = eq.estimateHeapBytes(5000);
    expectError(() => session.load(toOff(big), 'big.off', { maxHeapBytes: need - 1 }), 'tooLarge',
      /^a mesh of 5000 vertices needs about 49 MB, more than the 49 MB set as the cap of the WebAssembly heap; use the eigenquad CLI for it$/);
    // The refused mesh did not replace the loaded one: the next solve is of the 800-vertex torus.
    const { field } = (session.eigenbasis({ k: 4 }), session.eigenfield(1));
    assert.equal(field.length, 800);
    // Just enough is enough.
    assert.equal(session.load(toOff(big), 'big.off', { maxHeapBytes: need }).report.vertices, 5000);
  });
});

test('load applies maxVertices to the readers, naming the count and the cap', () => {
  withSession(null, '', (session) => {
    expectError(() => session.load(toOff(torus(40, 20)), 'torus.off', { maxVertices: 100 }), 'tooLarge',
      /line 2: header declares 800 vertices, more than the limit of 100/);
    assert.equal(session.load(toOff(torus(40, 20)), 'torus.off', { maxVertices: 800 }).report.vertices, 800);
  });
});

test('load limits are checked', () => {
  withSession(null, '', (session) => {
    const off = toOff(torus(8, 4));
    expectError(() => session.load(off, 't.off', { maxVerts: 3 }), 'invalidArgument', /unknown load limit 'maxVerts'/);
    expectError(() => session.load(off, 't.off', { maxVertices: 0 }), 'invalidArgument', /maxVertices/);
    expectError(() => session.load(off, 't.off', { maxHeapBytes: -5 }), 'invalidArgument', /maxHeapBytes/);
    assert.throws(() => session.load(off, 't.off', { maxHeapBytes: '1GB' }), TypeError);
    assert.throws(() => session.load(off, 't.off', 7), TypeError);
  });
});

test('by default a mesh too large for the 4 GB heap is refused right after reading', () => {
  const n = 1550, m = 800; // 1.24M vertices: about 4.2 GB
  const bytes = toOff(torus(n, m));
  withSession(null, '', (session) => {
    expectError(() => session.load(bytes, 'huge.off'), 'tooLarge',
      /^a mesh of 1\.2M vertices needs about 4\.2 GB, more than the 4 GB WebAssembly heap; use the eigenquad CLI for it$/);
    assert.deepEqual(session.log(), [], 'nothing was computed');
  });
  // Reading it cost the file and the mesh, far from the 4.2 GB the pipeline would need.
  assert.ok(eq.heapBytes() < 1.5 * GB, `heap ${eq.heapBytes() / MB} MB`);
});

test('isOutOfMemory: the core\'s out-of-memory error and the module\'s OOM abort, nothing else', () => {
  assert.equal(isOutOfMemory(new EigenquadError('tooLarge', 'out of memory while computing the eigenbasis')), true);
  assert.equal(isOutOfMemory(new Error('Aborted(OOM)')), true);
  assert.equal(isOutOfMemory(new Error('Cannot enlarge memory arrays to size 4294967296 bytes')), true);
  assert.equal(isOutOfMemory(new EigenquadError('tooLarge', 'a mesh of 2M vertices needs about 7 GB')), false);
  assert.equal(isOutOfMemory(new EigenquadError('internal', 'out of memory while x')), false);
  assert.equal(isOutOfMemory(new TypeError('x is not a function')), false);
  assert.equal(isOutOfMemory(new Error('Aborted(Assertion failed)')), false);
});

test('a real out-of-memory at the 4 GB heap is the core\'s tooLarge error, and the module lives on', async () => {
  const full = await loadEigenquad(); // its own module: its heap stays at 4 GB
  let thrown;
  try {
    full.exhaustMemoryForTest();
  } catch (error) {
    thrown = error;
  }
  assert.ok(thrown instanceof EigenquadError, `expected EigenquadError, got ${thrown}`);
  assert.equal(thrown.code, 'tooLarge');
  assert.equal(thrown.message, 'out of memory while allocating for the out-of-memory test');
  assert.equal(isOutOfMemory(thrown), true);
  assert.ok(full.heapBytes() > 3.5 * GB, `heap ${full.heapBytes() / MB} MB when it ran out`);
  // The blocks were freed on the way out: the same module still works.
  const session = full.createSession();
  try {
    assert.equal(session.load(toOff(torus(40, 20)), 't.off').report.vertices, 800);
    assert.equal(session.eigenbasis({ k: 4 }).values.length, 4);
  } finally {
    session.delete();
  }
});

// The eigenbasis through a Session of the real WASM build: analytic spectra, eigenfields,
// band mode, the session's cache and stage log, progress and cancellation, every error path.
// Meshes are made here (an icosphere like the core's makeIcosphere, a torus grid), so the
// test depends on nothing but the build.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { EigenquadError } from '../../wasm/eigenquad.js';
import { loadEigenquad, importFactory, isThreadedBuild, encode, wasmDir, expectError, withSession as withSessionOf, stages } from './helpers.mjs';
import { icosphere, torus, concatenate, toOff } from './meshes.mjs';

const eq = await loadEigenquad();
const withSession = (off, name, fn) => withSessionOf(eq, off, name, fn);

// ---- meshes ------------------------------------------------------------------------------


/** Lumped barycentric mass, M_ii = (area of the triangles at i) / 3, as operators.hpp. */
function lumpedMass({ positions, faces }) {
  const m = new Float64Array(positions.length / 3);
  const p = (v, c) => positions[3 * v + c];
  for (let f = 0; f < faces.length; f += 3) {
    const [a, b, c] = [faces[f], faces[f + 1], faces[f + 2]];
    const u = [0, 1, 2].map((k) => p(b, k) - p(a, k));
    const w = [0, 1, 2].map((k) => p(c, k) - p(a, k));
    const area = 0.5 * Math.hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
    for (const v of [a, b, c]) m[v] += area / 3;
  }
  return m;
}

const mDot = (x, y, m) => x.reduce((s, xi, i) => s + xi * y[i] * m[i], 0);

const sphere = icosphere(4); // 2562 vertices: the sparse (shift-invert) path, not the dense one
const sphereOff = toOff(sphere);
const sphereV = sphere.positions.length / 3;
const ring = torus(40, 20); // 800 vertices
const ringOff = toOff(ring);




// ---- spectra -----------------------------------------------------------------------------

test('unit sphere: eigenvalues l(l+1) with multiplicity 2l+1, tiny residuals', () => {
  withSession(sphereOff, 'sphere.off', (s) => {
    const b = s.eigenbasis({ k: 16 });
    assert.equal(b.cached, false);
    assert.equal(b.mode, 'full');
    assert.equal(b.laplacian, 'cotan');
    assert.equal(b.firstIndex, 0);
    assert.equal(b.dense, false);
    assert.ok(b.values instanceof Float64Array && b.residuals instanceof Float64Array);
    assert.equal(b.values.length, 16);
    assert.equal(b.residuals.length, 16);
    assert.ok(Math.abs(b.values[0]) < 1e-8, `lambda_0 = ${b.values[0]}`);
    const expected = (j) => (j === 0 ? 0 : j <= 3 ? 2 : j <= 8 ? 6 : 12);
    for (let j = 1; j < 16; ++j) {
      const rel = Math.abs(b.values[j] - expected(j)) / expected(j);
      assert.ok(rel < 0.02, `lambda_${j} = ${b.values[j]}, expected ~${expected(j)} (${(rel * 100).toFixed(2)} %)`);
    }
    for (let j = 1; j < 16; ++j) assert.ok(b.values[j] >= b.values[j - 1], 'ascending');
    for (const r of b.residuals) assert.ok(r < 1e-8, `residual ${r}`);
    assert.ok(b.maxResidual < 1e-8 && b.maxResidual === Math.max(...b.residuals));
    assert.ok(Math.abs(b.operator.area - 4 * Math.PI) / (4 * Math.PI) < 0.01, `area ${b.operator.area}`);
    assert.equal(b.operator.edges, 3 * sphereV - 6);
    assert.ok(b.factorizations >= 1 && b.operations > 0 && b.ncv > 16 && b.shift < 0);
    for (const key of ['factorization', 'iterations', 'residuals', 'total']) assert.ok(b.timings[key] >= 0, key);
    assert.ok(b.timings.total >= b.timings.factorization + b.timings.iterations);
  });
});

test('eigenfields: #V finite values, M-orthonormal, l = 1 fields are linear in x, y, z', () => {
  withSession(sphereOff, 'sphere.off', (s) => {
    const b = s.eigenbasis({ k: 9 });
    const m = lumpedMass(sphere);
    const fields = [];
    for (let j = 0; j < 9; ++j) {
      const e = s.eigenfield(j);
      assert.equal(e.index, j);
      assert.equal(e.value, b.values[j]);
      assert.ok(e.field instanceof Float64Array);
      assert.equal(e.field.length, sphereV);
      assert.ok(e.field.every(Number.isFinite), `eigenfield ${j} has non-finite values`);
      assert.ok(Math.abs(mDot(e.field, e.field, m) - 1) < 1e-6, `x_${j}^T M x_${j} = ${mDot(e.field, e.field, m)}`);
      fields.push(e.field);
    }
    // Field 0 is the constant 1/sqrt(area); the others are not constant.
    const c = 1 / Math.sqrt(4 * Math.PI);
    assert.ok(fields[0].every((x) => Math.abs(Math.abs(x) - c) < 1e-2 * c), 'eigenfield 0 is constant');
    for (let j = 1; j < 9; ++j) {
      const f = fields[j];
      assert.ok(Math.max(...f) - Math.min(...f) > 0.1, `eigenfield ${j} is not constant`);
    }
    for (let i = 0; i < 9; ++i) for (let j = 0; j < i; ++j) {
      assert.ok(Math.abs(mDot(fields[i], fields[j], m)) < 1e-6, `x_${i}^T M x_${j} = ${mDot(fields[i], fields[j], m)}`);
    }
    // On the sphere, l = 1 eigenfunctions are a x + b y + c z: least squares fit, small residual.
    const P = sphere.positions;
    for (let j = 1; j <= 3; ++j) {
      const f = fields[j];
      const A = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
      const rhs = [0, 0, 0];
      for (let v = 0; v < sphereV; ++v) for (let r = 0; r < 3; ++r) {
        rhs[r] += P[3 * v + r] * f[v];
        for (let q = 0; q < 3; ++q) A[r][q] += P[3 * v + r] * P[3 * v + q];
      }
      const det3 = (M) => M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
        M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
      const d = det3(A);
      const coef = [0, 1, 2].map((col) => det3(A.map((row, r) => row.map((x, q) => (q === col ? rhs[r] : x)))) / d);
      let err = 0, norm = 0;
      for (let v = 0; v < sphereV; ++v) {
        const fit = coef[0] * P[3 * v] + coef[1] * P[3 * v + 1] + coef[2] * P[3 * v + 2];
        err += (f[v] - fit) ** 2;
        norm += f[v] ** 2;
      }
      assert.ok(Math.sqrt(err / norm) < 0.01, `eigenfield ${j} is ${Math.sqrt(err / norm)} away from linear`);
    }
  });
});

test('band mode gives the same eigenvalues as the full solve, labelled with true indices', () => {
  for (const [off, name, j] of [[ringOff, 'torus.off', 20], [sphereOff, 'sphere.off', 10]]) {
    withSession(off, name, (s) => {
      const full = s.eigenbasis({ k: 30 });
      const band = s.eigenbasis({ band: j });
      assert.equal(band.mode, 'band');
      assert.equal(band.cached, false);
      assert.ok(band.firstIndex <= j && j < band.firstIndex + band.values.length, `index ${j} in [${band.firstIndex}, +${band.values.length})`);
      for (let i = 0; i < band.values.length; ++i) {
        const idx = band.firstIndex + i;
        if (idx >= 30) break;
        const rel = Math.abs(band.values[i] - full.values[idx]) / Math.abs(full.values[idx]);
        assert.ok(rel < 1e-8, `${name}: band lambda_${idx} = ${band.values[i]}, full ${full.values[idx]}`);
      }
      for (const r of band.residuals) assert.ok(r < 1e-8, `residual ${r}`);
      const e = s.eigenfield(j);
      assert.equal(e.index, j);
      assert.equal(e.value, band.values[j - band.firstIndex]);
      // Indices outside the band window are not available any more.
      if (band.firstIndex > 0) expectError(() => s.eigenfield(0), 'invalidArgument', /indices \d+\.\.\d+/);
    });
  }
});

test('every Laplacian kind solves; intrinsic equals cotan on a Delaunay mesh', () => {
  withSession(sphereOff, 'sphere.off', (s) => {
    const cot = s.eigenbasis({ k: 9, laplacian: 'cotan' });
    const intr = s.eigenbasis({ k: 9, laplacian: 'intrinsic' });
    assert.equal(intr.laplacian, 'intrinsic');
    assert.equal(intr.operator.negativeWeightsAfter, 0);
    if (intr.operator.flips === 0) {
      for (let j = 1; j < 9; ++j) assert.ok(Math.abs(intr.values[j] - cot.values[j]) < 1e-9 * cot.values[j]);
    }
    for (const laplacian of ['plain', 'graph']) {
      const b = s.eigenbasis({ k: 9, laplacian });
      assert.equal(b.laplacian, laplacian);
      assert.ok(Math.abs(b.values[0]) < 1e-8, `${laplacian}: lambda_0 = ${b.values[0]}`);
      assert.ok(b.values[1] > 1e-6, `${laplacian}: lambda_1 = ${b.values[1]}`);
      assert.ok(b.maxResidual < 1e-8, `${laplacian}: residual ${b.maxResidual}`);
      // M = I: the fields are Euclidean-unit vectors.
      const f = s.eigenfield(4).field;
      assert.ok(Math.abs(f.reduce((a, x) => a + x * x, 0) - 1) < 1e-6);
    }
  });
});

// ---- the session's cache -----------------------------------------------------------------

test('the session recomputes only what a parameter change makes stale', () => {
  withSession(null, '', (s) => {
    s.load(ringOff, 'torus.off');
    assert.deepEqual(stages(s), ['mesh']);
    s.clearLog();
    assert.deepEqual(s.log(), []);

    const a = s.eigenbasis({ k: 10 });
    assert.equal(a.cached, false);
    assert.deepEqual(stages(s), ['operators', 'eigenbasis']);
    for (const e of s.log()) {
      assert.ok(e.seconds >= 0 && typeof e.detail === 'string');
    }
    assert.equal(s.log()[1].detail, 'k = 10');

    const again = s.eigenbasis({ k: 10, laplacian: 'cotan', tolerance: 1e-10 });
    assert.equal(again.cached, true);
    assert.deepEqual(Array.from(again.values), Array.from(a.values));
    assert.deepEqual(again.timings, a.timings, 'the stored result, with the timings of the solve that made it');
    // bandWidth means nothing in full mode: changing it re-solves nothing.
    assert.equal(s.eigenbasis({ k: 10, bandWidth: 5 }).cached, true);
    assert.deepEqual(stages(s), ['operators', 'eigenbasis']);

    const b = s.eigenbasis({ k: 12 }); // a new solve on the same operators
    assert.equal(b.cached, false);
    assert.equal(b.values.length, 12);
    assert.deepEqual(stages(s), ['operators', 'eigenbasis', 'eigenbasis']);
    for (let j = 0; j < 10; ++j) assert.ok(Math.abs(b.values[j] - a.values[j]) <= 1e-9 * Math.max(1, a.values[j]));

    s.eigenbasis({ k: 12, tolerance: 1e-9 }); // tolerance is a solver parameter
    assert.deepEqual(stages(s), ['operators', 'eigenbasis', 'eigenbasis', 'eigenbasis']);

    s.eigenbasis({ k: 12, laplacian: 'graph' }); // new operators and a new solve
    assert.deepEqual(stages(s).slice(4), ['operators', 'eigenbasis']);

    s.clearLog();
    s.load(sphereOff, 'sphere.off'); // a new mesh: everything stale
    expectError(() => s.eigenfield(0), 'invalidArgument', /no eigenbasis/);
    const c = s.eigenbasis({ k: 12, laplacian: 'graph' });
    assert.equal(c.cached, false);
    assert.deepEqual(stages(s), ['mesh', 'operators', 'eigenbasis']);
  });
});

test('a failed load keeps the previous mesh and its results', () => {
  withSession(ringOff, 'torus.off', (s) => {
    const a = s.eigenbasis({ k: 8 });
    expectError(() => s.load(encode('OFF\n4 4 0\n0 0 0\n1 0 0\n'), 'cut.off'), 'truncated');
    const b = s.eigenbasis({ k: 8 });
    assert.equal(b.cached, true);
    assert.deepEqual(Array.from(b.values), Array.from(a.values));
    assert.equal(s.eigenfield(7).field.length, 800);
  });
});

// ---- progress and cancellation -----------------------------------------------------------

test('the progress callback sees the phases, and returning false cancels', () => {
  withSession(sphereOff, 'sphere.off', (s) => {
    const seen = [];
    const b = s.eigenbasis({ k: 20 }, (p) => { seen.push(p); });
    assert.equal(b.cached, false);
    assert.ok(seen.length > 2, `${seen.length} progress calls`);
    assert.equal(seen[0].phase, 'factorization');
    assert.ok(seen.some((p) => p.phase === 'iterations'));
    for (const p of seen) {
      assert.ok(['factorization', 'iterations'].includes(p.phase), p.phase);
      assert.ok(Number.isInteger(p.operations) && p.operations >= 0);
      assert.ok(p.seconds >= 0);
    }
    for (let i = 1; i < seen.length; ++i) assert.ok(seen[i].operations >= seen[i - 1].operations);

    s.clearLog();
    for (const stopAt of [1, 3]) { // in the factorization phase, then inside the Lanczos iteration
      let calls = 0;
      expectError(() => s.eigenbasis({ k: 30 }, () => ++calls < stopAt), 'cancelled');
      assert.equal(calls, stopAt);
    }
    assert.deepEqual(stages(s), [], 'a cancelled solve logs (and caches) nothing');
    // The last good result is still there, and the session still solves.
    assert.equal(s.eigenfield(19).index, 19);
    const c = s.eigenbasis({ k: 30 }, () => true);
    assert.equal(c.cached, false);
    assert.equal(c.values.length, 30);
    assert.ok(c.maxResidual < 1e-8);
    assert.deepEqual(stages(s), ['eigenbasis']);
  });
});

test('an exception in the progress callback cancels the solve and reaches the caller', () => {
  withSession(sphereOff, 'sphere.off', (s) => {
    const boom = new Error('boom');
    assert.throws(() => s.eigenbasis({ k: 20 }, () => { throw boom; }), (e) => e === boom);
    assert.deepEqual(stages(s), ['mesh', 'operators'], 'nothing solved');
    assert.equal(s.eigenbasis({ k: 20 }).values.length, 20);
  });
});

// ---- errors ------------------------------------------------------------------------------

// build/wasm-threads (make test-wasm runs this file on both builds) splits the spectrum in two
// threads, as the native build does; build/wasm always runs one.
const threadedBuild = isThreadedBuild();

test('threads: two split the spectrum where the build has threads, with the same eigenpairs as one', () => {
  const bumpy = torus(48, 24); // bumped, so that few eigenvalues are multiple
  for (let i = 0; i < bumpy.positions.length; i += 3) {
    const [x, y, z] = bumpy.positions.slice(i, i + 3);
    const scale = 1 + 0.05 * Math.sin(3 * x + 1) * Math.cos(2 * y + 0.5) + 0.03 * z;
    for (let c = 0; c < 3; ++c) bumpy.positions[i + c] *= scale;
  }
  withSession(toOff(bumpy), 'bumpy.off', (s) => {
    const one = s.eigenbasis({ k: 30, threads: 1 });
    assert.equal(one.threads, 1);
    const v1 = one.values.slice();
    const fields1 = new Map();
    const mass = lumpedMass(bumpy);
    // isolated eigenvalues (relative gap > 1e-3 on both sides): their fields are unique up to sign
    const isolated = [];
    for (let i = 1; i < 29; ++i) {
      const gap = Math.min(v1[i] - v1[i - 1], v1[i + 1] - v1[i]) / v1[i];
      if (gap > 1e-3) isolated.push(i);
    }
    assert.ok(isolated.length >= 5, `isolated eigenvalues: ${isolated.join()}`);
    for (const i of isolated) fields1.set(i, s.eigenfield(i).field.slice());

    const two = s.eigenbasis({ k: 30, threads: 2 });
    assert.equal(two.cached, false, 'another thread count is another solve');
    assert.equal(two.threads, threadedBuild ? 2 : 1);
    assert.ok(two.maxResidual < 1e-8, `residual ${two.maxResidual}`);
    for (let i = 0; i < 30; ++i) assert.ok(Math.abs(two.values[i] - v1[i]) <= 1e-9 * Math.max(1, v1[i]), `value ${i}: ${two.values[i]} vs ${v1[i]}`);
    for (const i of isolated) {
      const a = fields1.get(i), b = s.eigenfield(i).field;
      assert.ok(Math.abs(Math.abs(mDot(a, b, mass)) - 1) < 1e-8, `field ${i}: |<x1, x2>_M| = ${Math.abs(mDot(a, b, mass))}`);
    }
    // The automatic count is the build's: two on a machine of two cores or more (the glue's
    // core count under node is os.cpus().length).
    assert.equal(s.eigenbasis({ k: 30 }).threads, threadedBuild && os.cpus().length >= 2 ? 2 : 1);
  });
});

test('eigenbasis and eigenfield before anything is loaded', () => {
  withSession(null, '', (s) => {
    expectError(() => s.eigenbasis({ k: 5 }), 'invalidArgument', /no mesh is loaded/);
    expectError(() => s.eigenfield(0), 'invalidArgument', /no eigenbasis/);
    assert.deepEqual(s.log(), []);
  });
});

test('out-of-range and mistyped parameters', () => {
  withSession(ringOff, 'torus.off', (s) => {
    expectError(() => s.eigenbasis({ k: 800 }), 'invalidArgument', /800 vertices/);
    expectError(() => s.eigenbasis({ k: 5000 }), 'invalidArgument', /below the vertex count/);
    expectError(() => s.eigenbasis({ band: 800 }), 'invalidArgument', /does not exist/);
    expectError(() => s.eigenbasis({ k: 0 }), 'invalidArgument', /'k'/);
    expectError(() => s.eigenbasis({ k: -3 }), 'invalidArgument', /'k'/);
    expectError(() => s.eigenbasis({ k: 2.5 }), 'invalidArgument', /integer/);
    expectError(() => s.eigenbasis({ k: 2 ** 40 }), 'invalidArgument', /'k'/);
    expectError(() => s.eigenbasis({ band: -2 }), 'invalidArgument', /'band'/);
    expectError(() => s.eigenbasis({ band: 4, bandWidth: 0 }), 'invalidArgument', /'bandWidth'/);
    expectError(() => s.eigenbasis({ tolerance: 0 }), 'invalidArgument', /tolerance/);
    expectError(() => s.eigenbasis({ tolerance: NaN }), 'invalidArgument', /tolerance/);
    expectError(() => s.eigenbasis({ laplacian: 'fem' }), 'invalidArgument', /unknown Laplacian 'fem'/);
    expectError(() => s.eigenbasis({ kk: 10 }), 'invalidArgument', /unknown eigenbasis parameter 'kk'/);
    expectError(() => s.eigenbasis({ threads: 3 }), 'invalidArgument', /'threads' must be 0 \(automatic\), 1 or 2, got 3/);
    expectError(() => s.eigenbasis({ threads: -1 }), 'invalidArgument', /'threads'/);
    expectError(() => s.eigenbasis({ threads: 1.5 }), 'invalidArgument', /integer/);
    assert.throws(() => s.eigenbasis({ threads: '2' }), TypeError);
    assert.throws(() => s.eigenbasis({ k: '10' }), TypeError);
    assert.throws(() => s.eigenbasis({ k: null }), TypeError);
    assert.throws(() => s.eigenbasis({ laplacian: 3 }), TypeError);
    assert.throws(() => s.eigenbasis({ tolerance: '1e-8' }), TypeError);
    assert.throws(() => s.eigenbasis('k=10'), TypeError);
    assert.throws(() => s.eigenbasis([10]), TypeError);
    assert.throws(() => s.eigenbasis({ k: 5 }, 'not a function'), TypeError);
    assert.throws(() => s.eigenfield('1'), TypeError);
    assert.throws(() => s.load('not bytes', 'a.off'), TypeError);
    assert.throws(() => s.load(ringOff, 7), TypeError);
    // None of these solved anything (the core's range checks come after the operators are
    // built: those are cached, not wasted); defaults (k = 20) work.
    assert.ok(!stages(s).includes('eigenbasis'), stages(s).join());
    assert.equal(s.eigenbasis().values.length, 20);
    assert.equal(s.eigenbasis(undefined).cached, true);
  });
});

test('eigenfield of an index that is not in the current eigenbasis', () => {
  withSession(ringOff, 'torus.off', (s) => {
    s.eigenbasis({ k: 10 });
    expectError(() => s.eigenfield(10), 'invalidArgument', /eigenfield 10 is not in the current eigenbasis, which has indices 0\.\.9/);
    expectError(() => s.eigenfield(1e12), 'invalidArgument', /indices 0\.\.9/);
    expectError(() => s.eigenfield(-1), 'invalidArgument', /index/);
    expectError(() => s.eigenfield(1.5), 'invalidArgument', /integer/);
    assert.equal(s.eigenfield(9).index, 9);
  });
});

test('a mesh with two components is unsupported, naming the components', () => {
  const two = toOff(concatenate(icosphere(3), icosphere(3)));
  withSession(two, 'two.off', (s) => {
    expectError(() => s.eigenbasis({ k: 10 }), 'unsupported', /2 connected components \(vertex counts: 642 642\)/);
    // Small enough for the dense path: still refused.
    s.load(toOff(concatenate(icosphere(1), icosphere(1))), 'small.off');
    expectError(() => s.eigenbasis({ k: 5 }), 'unsupported', /components/);
  });
});

test('a non-manifold mesh is refused by the cotangent Laplacian', () => {
  // Three triangles on one edge (a fin), and a bow-tie vertex.
  const fin = 'OFF\n5 3 0\n0 0 0\n1 0 0\n0.5 1 0\n0.5 -1 0\n0.5 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n';
  withSession(encode(fin), 'fin.off', (s) => {
    expectError(() => s.eigenbasis({ k: 2 }), 'nonManifold');
    expectError(() => s.eigenbasis({ k: 2, laplacian: 'intrinsic' }), 'nonManifold');
  });
});

test('the bindings return error values for anything, without the wrapper', async () => {
  const factory = await importFactory();
  const module = await factory({ wasmBinary: readFileSync(path.join(wasmDir, 'eigenquad.wasm')) });
  const s = new module.Session();
  try {
    assert.equal(s.eigenbasis({ k: 5 }, undefined).code, 'invalidArgument');
    assert.equal(s.load(ringOff, 'torus.off').ok, true);
    const bad = [
      [{ k: '5' }, /'k' must be a number/], [{ k: 1.5 }, /'k' must be an integer/], [{ k: 1e300 }, /'k' must be an integer/],
      [{ k: Infinity }, /integer/], [{ band: NaN }, /integer/], [{ laplacian: 1 }, /'laplacian' must be a string/],
      [{ tolerance: -1 }, /tolerance/], [{ tolerance: 'x' }, /tolerance/], [{ band: -5 }, /'band'/], [5, /must be an object/],
      [[1, 2], /must be an object, got an array/], [{ k: 0 }, /k must be at least 1/],
      [{ threads: 5 }, /'threads' must be 0 \(automatic\), 1 or 2, got 5/], [{ threads: '1' }, /'threads' must be a number/],
    ];
    for (const [params, message] of bad) {
      const r = s.eigenbasis(params, undefined);
      assert.equal(r.ok, false, JSON.stringify(params));
      assert.equal(r.code, 'invalidArgument');
      assert.match(r.message, message);
    }
    assert.match(s.eigenbasis({ k: 5 }, 42).message, /progress callback must be a function/);
    assert.equal(s.eigenbasis(null, null).ok, true);
    for (const j of ['1', 1.5, NaN, -1, 1e20, {}, undefined]) {
      const r = s.eigenfield(j);
      assert.equal(r.ok, false, String(j));
      assert.equal(r.code, 'invalidArgument');
    }
    assert.equal(s.eigenfield(19).field.length, 800);
    assert.ok(Array.isArray(s.log()));
  } finally {
    s.delete();
  }
});

test('a deleted session refuses every call', () => {
  const s = eq.createSession();
  s.load(ringOff, 'torus.off');
  s.delete();
  s.delete(); // twice is harmless
  expectError(() => s.eigenbasis({ k: 5 }), 'invalidArgument', /deleted/);
  expectError(() => s.eigenfield(0), 'invalidArgument', /deleted/);
  expectError(() => s.log(), 'invalidArgument', /deleted/);
  expectError(() => s.load(ringOff, 'torus.off'), 'invalidArgument', /deleted/);
});

test('eigenvalues and eigenfields are copies that survive heap growth', () => {
  withSession(sphereOff, 'sphere.off', (s) => {
    const b = s.eigenbasis({ k: 6 });
    const f = s.eigenfield(5).field;
    const values = Array.from(b.values), field = Array.from(f);
    const other = eq.createSession();
    try {
      other.load(toOff(icosphere(6)), 'big.off'); // ~41k vertices: the heap grows
      other.eigenbasis({ k: 6 });
    } finally {
      other.delete();
    }
    assert.deepEqual(Array.from(b.values), values);
    assert.deepEqual(Array.from(f), field);
    assert.deepEqual(Array.from(s.eigenfield(5).field), field);
  });
});

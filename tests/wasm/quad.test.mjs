// The quad mesh stage through a Session of the real WASM build: Session.quadMesh on generated
// meshes (a torus and an icosphere) and on the bunny: a pure, closed, manifold, oriented quad
// mesh of the input's genus, consistent arrays, the CLI's report keys, the cache (a new d
// re-runs only 'resample'), relax / subdivide, and every error path.
import test from 'node:test';
import assert from 'node:assert/strict';
import bunny from 'bunny';
import { icosphere, torus, toOff, concatenate, tube } from './meshes.mjs';
import { loadEigenquad, encode, expectError, withSession as withSessionOf, stages, sameQuadsUpToRotation } from './helpers.mjs';

const eq = await loadEigenquad();
const withSession = (off, name, fn) => withSessionOf(eq, off, name, fn);

const bunnyObj = encode(
  [...bunny.positions.map((p) => `v ${p.join(' ')}`), ...bunny.cells.map((c) => `f ${c.map((i) => i + 1).join(' ')}`), ''].join('\n'),
);

const meshes = [
  { name: 'torus', off: toOff(torus(40, 20)), file: 'torus.off', genus: 1 },
  { name: 'sphere', off: toOff(icosphere(3)), file: 'sphere.off', genus: 0 },
];

// The keys of `eigenquad remesh --report` (core/cli/main.cpp, runRemesh), plus 'level'.
const REPORT_KEYS = ['faces', 'pure_quad', 'closed', 'manifold', 'oriented', 'genus', 'boundary_loops', 'euler_characteristic',
  'valence_histogram', 'irregular_vertices',
  'valence2_vertices', 'angle_mean_deviation_deg', 'angle_min_deg', 'angle_max_deg', 'scaled_jacobian_min',
  'scaled_jacobian_below_0_3', 'edge_length_variation', 'hausdorff', 'rms', 'input_to_output_max', 'output_to_input_max',
  'mesh', 'field', 'd', 'relax', 'relax_extra', 'orthogonalize', 'angle_mean_deviation_before_orthogonalize_deg', 'snap', 'snapped', 'fit', 'rotated_quads', 'subdivide', 'sliver_ratio',
  'collapsed_doublets', 'cleanup', 'threshold', 'cells', 'critical_points', 'optimize', 'timings'];

/** The complex of eigenfield 12 (band mode, as the web page asks) at its auto level. */
function complexOf(session, field = 12) {
  session.complex({ laplacian: 'cotan', band: field }, field);
  return session.level({ auto: true });
}

/** Structural checks of a quad mesh reply; returns V, E, F counted from the arrays. */
function checkArrays(q, what) {
  const { positions, quads, vertexKind, faceCell, report } = q;
  assert.ok(positions instanceof Float64Array, `${what}: positions`);
  assert.ok(quads instanceof Int32Array, `${what}: quads`);
  assert.ok(vertexKind instanceof Int8Array, `${what}: vertexKind`);
  assert.ok(faceCell instanceof Int32Array, `${what}: faceCell`);
  const V = positions.length / 3;
  const F = quads.length / 4;
  assert.ok(Number.isInteger(V) && Number.isInteger(F), `${what}: array lengths`);
  assert.equal(F, report.faces, `${what}: faces`);
  assert.equal(vertexKind.length, V, `${what}: one kind per vertex`);
  assert.equal(faceCell.length, F, `${what}: one cell per quad`);
  assert.ok(positions.every(Number.isFinite), `${what}: finite positions`);
  const edges = new Set();
  for (let f = 0; f < F; ++f) {
    const corners = new Set();
    for (let k = 0; k < 4; ++k) {
      const a = quads[4 * f + k];
      const b = quads[4 * f + ((k + 1) % 4)];
      assert.ok(a >= 0 && a < V, `${what}: index in range`);
      corners.add(a);
      edges.add(Math.min(a, b) * V + Math.max(a, b));
    }
    assert.equal(corners.size, 4, `${what}: quad ${f} has 4 distinct corners`);
    assert.ok(faceCell[f] >= 0 && faceCell[f] < report.cells, `${what}: faceCell in range`);
  }
  return { V, E: edges.size, F };
}

for (const m of meshes) {
  test(`${m.name}: the quad mesh is pure quad, closed, manifold, oriented, of genus ${m.genus}`, () => {
    withSession(m.off, m.file, (session) => {
      const level = complexOf(session);
      const q = session.quadMesh({ level: level.steps, d: 6, relax: 5 });
      const r = q.report;
      assert.deepEqual(Object.keys(r).filter((k) => k !== 'level').sort(), [...REPORT_KEYS].sort(), 'the CLI report keys');
      assert.equal(r.pure_quad, true);
      assert.equal(r.closed, true);
      assert.equal(r.manifold, true);
      assert.equal(r.oriented, true);
      assert.equal(r.genus, m.genus, 'genus preserved');
      assert.equal(r.d, 6);
      assert.equal(r.relax, 5);
      assert.equal(r.field, 12);
      assert.equal(r.level, level.steps);
      assert.equal(r.mesh, m.file);
      assert.equal(r.cells, 2 * r.critical_points.saddles, 'cells = 2 x saddles');
      assert.ok(r.faces > 0 && r.faces <= r.cells * 36, `faces ${r.faces} for ${r.cells} cells at d = 6`);
      assert.ok(r.hausdorff > 0 && r.hausdorff < 0.2, `hausdorff ${r.hausdorff}`);
      for (const key of ['read', 'mesh', 'operators', 'eigenbasis', 'complex', 'optimize', 'parameterize', 'resample', 'relax', 'quality']) {
        assert.equal(typeof r.timings[key], 'number', `timings.${key}`);
      }
      const { V, E, F } = checkArrays(q, m.name);
      assert.equal(V - E + F, 2 - 2 * m.genus, 'Euler characteristic of the quads');
      assert.equal(E, 2 * F, 'closed quad mesh: every edge has two quads');
      // Vertex kinds: saddles are kept, extrema too except the collapsed doublets.
      const count = (kind) => q.vertexKind.filter((k) => k === kind).length;
      assert.equal(count(2), r.critical_points.saddles, 'saddle vertices');
      assert.equal(count(3) + count(4), r.critical_points.minima + r.critical_points.maxima - r.collapsed_doublets, 'extremum vertices');
      assert.ok(q.vertexKind.every((k) => k >= 0 && k <= 4), 'kinds 0..4 without subdivision');
      // Base complex arcs: 4 per saddle, polylines of at least 2 points.
      assert.equal(q.arcs.kind.length, 4 * r.critical_points.saddles);
      assert.equal(q.arcs.offsets.length, q.arcs.kind.length + 1);
      for (let a = 0; a < q.arcs.kind.length; ++a) assert.ok(q.arcs.offsets[a + 1] - q.arcs.offsets[a] >= 2, `arc ${a}`);
      assert.equal(q.arcs.points.length, 3 * q.arcs.offsets[q.arcs.kind.length]);
    });
  });
}

test('a new d re-runs only resample; the same spec again computes nothing; a new level re-optimizes', () => {
  withSession(meshes[0].off, meshes[0].file, (session) => {
    const level = complexOf(session);
    session.clearLog();
    const a = session.quadMesh({ level: level.steps, d: 4 });
    // The optimizer's work mesh, once for the mesh (every later level and field reuses it).
    assert.deepEqual(stages(session), ['level', 'work mesh', 'optimize', 'parameterize', 'resample']);
    session.clearLog();
    const b = session.quadMesh({ level: level.steps, d: 7 });
    assert.deepEqual(stages(session), ['resample'], 'a new d: only resample');
    assert.ok(b.report.faces > a.report.faces, `more quads at d = 7 (${b.report.faces}) than at 4 (${a.report.faces})`);
    assert.equal(b.report.cells, a.report.cells);
    session.clearLog();
    const c = session.quadMesh({ level: level.steps, d: 7, relax: 3 });
    assert.deepEqual(stages(session), [], 'relax is not a pipeline stage: nothing recomputed');
    assert.ok(sameQuadsUpToRotation(c.quads, b.quads), 'relaxing keeps the connectivity');
    assert.notDeepEqual(c.positions, b.positions, 'relaxing moves vertices');
    assert.ok(c.report.timings.resample > 0, 'the cached stages keep their timings');
    // The auto level is the default.
    session.clearLog();
    const d = session.quadMesh({ d: 7 });
    assert.equal(d.report.level, level.steps);
    assert.deepEqual(stages(session), []);
    if (level.steps > 0) {
      session.clearLog();
      session.quadMesh({ level: 0, d: 7 });
      assert.deepEqual(stages(session), ['level', 'optimize', 'parameterize', 'resample'], 'a new level: the base complex again');
    }
  });
});

test('subdivide: 4^levels quads per quad, kinds and cells carried over', () => {
  withSession(meshes[1].off, meshes[1].file, (session) => {
    const level = complexOf(session);
    const base = session.quadMesh({ level: level.steps, d: 3 });
    const sub = session.quadMesh({ level: level.steps, d: 3, subdivide: 1 });
    assert.equal(sub.report.faces, 4 * base.report.faces);
    assert.equal(sub.report.subdivide, 1);
    assert.equal(sub.report.pure_quad, true);
    assert.equal(sub.report.closed, true);
    assert.equal(sub.report.genus, 0);
    const V = base.positions.length / 3;
    assert.deepEqual(sub.vertexKind.subarray(0, V), base.vertexKind, 'old vertices keep their kind');
    assert.ok(sub.vertexKind.subarray(V).every((k) => k === -1), 'new vertices are kind -1');
    for (let f = 0; f < sub.faceCell.length; ++f) assert.equal(sub.faceCell[f], base.faceCell[f >> 2]);
    assert.equal(typeof sub.report.timings.subdivide, 'number');
    checkArrays(sub, 'subdivided');
  });
});

test('snap: on the bunny, corners pulled onto the tips and rims the quads cut, the same connectivity, closer to the input; never farther on a smooth sphere; a bad tolerance is an error', () => {
  withSession(meshes[1].off, meshes[1].file, (session) => {
    // A smooth convex surface has nothing to snap to (its far points are the chords' middles):
    // whatever the rounds do, the quads come out no farther from it.
    const level = complexOf(session);
    const plain = session.quadMesh({ level: level.steps, d: 3, relax: 10 });
    const snapped = session.quadMesh({ level: level.steps, d: 3, relax: 10, snap: 0.002 });
    assert.ok(snapped.report.input_to_output_max <= plain.report.input_to_output_max,
      `input to output ${snapped.report.input_to_output_max} <= ${plain.report.input_to_output_max}`);
  });
  withSession(bunnyObj, 'bunny.obj', (session) => {
    const level = complexOf(session, 12);
    const plain = session.quadMesh({ level: level.steps, d: 8, relax: 10 });
    const snapped = session.quadMesh({ level: level.steps, d: 8, relax: 10, snap: 0.005 });
    assert.equal(plain.report.snap, 0);
    assert.equal(plain.report.snapped, 0);
    assert.equal(snapped.report.snap, 0.005);
    assert.ok(snapped.report.snapped > 0, `snapped ${snapped.report.snapped} corners`);
    assert.ok(sameQuadsUpToRotation(snapped.quads, plain.quads), 'the same quads');
    assert.ok(snapped.report.input_to_output_max < plain.report.input_to_output_max,
      `input to output ${snapped.report.input_to_output_max} < ${plain.report.input_to_output_max}`);
    assert.equal(snapped.report.pure_quad, true);
    assert.ok(snapped.report.scaled_jacobian_min > 0);
    assert.equal(typeof snapped.report.timings.snap, 'number');
    assert.throws(() => session.quadMesh({ level: level.steps, d: 3, snap: 0.5 }), /snap/);
    assert.throws(() => session.quadMesh({ level: level.steps, d: 3, snap: 'yes' }), /snap/);
  });
});

test('orthogonalize: after the relaxation, corners pulled towards 90 degrees, the same connectivity, snapped corners kept; bad counts are errors', () => {
  withSession(bunnyObj, 'bunny.obj', (session) => {
    const level = complexOf(session, 12);
    const plain = session.quadMesh({ level: level.steps, d: 8, relax: 60 });
    const squared = session.quadMesh({ level: level.steps, d: 8, relax: 60, orthogonalize: 20 });
    assert.equal(plain.report.orthogonalize, 0);
    assert.equal(squared.report.orthogonalize, 20);
    assert.equal(plain.report.timings.orthogonalize, undefined);
    assert.equal(typeof squared.report.timings.orthogonalize, 'number');
    assert.ok(sameQuadsUpToRotation(squared.quads, plain.quads), 'the same quads');
    assert.ok(squared.report.angle_mean_deviation_deg < 0.9 * plain.report.angle_mean_deviation_deg,
      `mean |angle - 90| ${plain.report.angle_mean_deviation_deg} -> ${squared.report.angle_mean_deviation_deg}`);
    assert.equal(plain.report.angle_mean_deviation_before_orthogonalize_deg, null, 'no stage, no starting figure');
    assert.ok(Math.abs(squared.report.angle_mean_deviation_before_orthogonalize_deg - plain.report.angle_mean_deviation_deg) < 1e-9,
      `the stage started from the relaxed mesh's ${plain.report.angle_mean_deviation_deg}: ${squared.report.angle_mean_deviation_before_orthogonalize_deg}`);
    assert.ok(squared.report.scaled_jacobian_min > 0);
    // With snapping first: the snapped corners stay on the input's vertices.
    const snapped = session.quadMesh({ level: level.steps, d: 8, relax: 60, snap: 0.005 });
    const both = session.quadMesh({ level: level.steps, d: 8, relax: 60, snap: 0.005, orthogonalize: 20 });
    assert.ok(snapped.report.snapped > 0);
    let held = 0;
    for (let v = 0; v < snapped.positions.length / 3; ++v) {
      const same = [0, 1, 2].every((a) => snapped.positions[3 * v + a] === both.positions[3 * v + a]);
      held += same;
    }
    assert.ok(held >= snapped.report.snapped, `${held} vertices held, ${snapped.report.snapped} snapped`);
    assert.ok(held < snapped.positions.length / 3, 'the others moved');
    expectError(() => session.quadMesh({ level: level.steps, d: 4, relax: 2, orthogonalize: -1 }), 'invalidArgument', /'orthogonalize'/);
    expectError(() => session.quadMesh({ level: level.steps, d: 4, relax: 2, orthogonalize: 1.5 }), 'invalidArgument', /'orthogonalize'/);
  });
});

// The page's default: the bunny at field 12, d 8, whose grid cuts an ear 13.6 % of the diagonal
// away. Fitting's first round brings that point closer at the cost of 0.5 % more RMS normal
// residual: a trade it keeps (the farthest point is what it is for; a rule that asked for a
// smaller RMS as well undid it, and the page's Fit toggle changed nothing).
test('fit keeps a round that brings the farthest input point closer for a little more RMS', () => {
  withSession(bunnyObj, 'bunny.obj', (session) => {
    const level = complexOf(session, 12);
    const plain = session.quadMesh({ level: level.steps, d: 8, relax: 60 });
    const fitted = session.quadMesh({ level: level.steps, d: 8, relax: 60, fit: 3 });
    const f = fitted.report.fitted;
    assert.ok(f.max_offset > 0, 'vertices moved');
    assert.ok(f.rms_after <= f.rms_before * 1.02, `RMS ${f.rms_before} -> ${f.rms_after}, within the 2 % slack`);
    assert.ok(fitted.report.input_to_output_max < 0.95 * plain.report.input_to_output_max,
      `input to output ${plain.report.input_to_output_max} -> ${fitted.report.input_to_output_max}`);
  });
});

test('fit: vertices moved along their normals, the same connectivity, the input closer; bad rounds are errors', () => {
  withSession(meshes[1].off, meshes[1].file, (session) => {
    const level = complexOf(session);
    const plain = session.quadMesh({ level: level.steps, d: 3, relax: 10 });
    const fitted = session.quadMesh({ level: level.steps, d: 3, relax: 10, fit: 3 });
    assert.equal(plain.report.fit, 0);
    assert.equal(plain.report.fitted, undefined);
    assert.equal(fitted.report.fit, 3);
    assert.ok(fitted.report.fitted.rounds >= 1 && fitted.report.fitted.rounds <= 3, `rounds ${fitted.report.fitted.rounds}`);  // a round that leaves the samples farther ends it
    assert.ok(fitted.report.fitted.rms_after < fitted.report.fitted.rms_before,
      `normal residual ${fitted.report.fitted.rms_before} -> ${fitted.report.fitted.rms_after}`);
    assert.ok(sameQuadsUpToRotation(fitted.quads, plain.quads), 'the same quads');
    assert.ok(fitted.report.input_to_output_max < plain.report.input_to_output_max,
      `input to output ${fitted.report.input_to_output_max} < ${plain.report.input_to_output_max}`);
    assert.ok(fitted.report.hausdorff <= plain.report.hausdorff,
      `two-sided ${fitted.report.hausdorff} <= ${plain.report.hausdorff}: no farther on the other side either`);
    assert.notDeepEqual(fitted.positions, plain.positions, 'vertices moved');
    assert.equal(fitted.report.pure_quad, true);
    assert.ok(fitted.report.scaled_jacobian_min > 0);
    assert.equal(typeof fitted.report.timings.fit, 'number');
    assert.throws(() => session.quadMesh({ level: level.steps, d: 3, fit: 21 }), /fit/);
    assert.throws(() => session.quadMesh({ level: level.steps, d: 3, fit: 1.5 }), /fit/);
    assert.throws(() => session.quadMesh({ level: level.steps, d: 3, fit: 'yes' }), /fit/);
  });
});

test('the bunny: field 12 at d = 12 gives about 2000 quads; field 39 fails in optimize and the session stays usable', () => {
  withSession(bunnyObj, 'bunny.obj', (session) => {
    const level = complexOf(session, 12);
    const q = session.quadMesh({ level: level.steps, d: 12, relax: 10 });
    assert.equal(q.report.pure_quad, true);
    assert.equal(q.report.closed, true);
    assert.equal(q.report.manifold, true);
    assert.equal(q.report.genus, 0);
    assert.ok(q.report.faces >= 1500 && q.report.faces <= 4000, `faces ${q.report.faces}`);
    checkArrays(q, 'bunny');

    // (Field 10 failed here until session 18's separation order; of fields 4..40 only 39 still does.)
    const failing = complexOf(session, 39);
    expectError(() => session.quadMesh({ level: failing.steps, d: 12 }), 'unsupported', /cannot be separated/);
    // The complex is still current: another level or field works.
    const again = complexOf(session, 12);
    assert.equal(session.quadMesh({ level: again.steps, d: 8 }).report.pure_quad, true);
  });
});

test('quadMesh errors: bad d, level, relax, subdivide, keys, and no complex', () => {
  withSession(meshes[1].off, meshes[1].file, (session) => {
    expectError(() => session.quadMesh({ d: 4 }), 'invalidArgument', /call complex\(\) before quadMesh\(\)/);
    const level = complexOf(session);
    const steps = session.complex({ laplacian: 'cotan', band: 12 }, 12).steps;
    expectError(() => session.quadMesh({ level: level.steps }), 'invalidArgument', /'d' is required/);
    expectError(() => session.quadMesh({ d: 0 }), 'invalidArgument', /'d' must be an integer in 1\.\.256, got 0/);
    expectError(() => session.quadMesh({ d: 257 }), 'invalidArgument', /'d'.*257/);
    expectError(() => session.quadMesh({ d: 2.5 }), 'invalidArgument', /'d'.*2\.5/);
    expectError(() => session.quadMesh({ d: NaN }), 'invalidArgument', /'d'/);
    assert.throws(() => session.quadMesh({ d: '4' }), TypeError);
    assert.throws(() => session.quadMesh(null), TypeError);
    assert.throws(() => session.quadMesh([4]), TypeError);
    expectError(() => session.quadMesh({ d: 4, level: -1 }), 'invalidArgument', /'level'/);
    expectError(() => session.quadMesh({ d: 4, level: steps + 1 }), 'invalidArgument', new RegExp(`'level' must be an integer in 0\\.\\.${steps}, got ${steps + 1}`));
    expectError(() => session.quadMesh({ d: 4, relax: -1 }), 'invalidArgument', /'relax'/);
    expectError(() => session.quadMesh({ d: 4, subdivide: 7 }), 'invalidArgument', /'subdivide'.*0\.\.6/);
    expectError(() => session.quadMesh({ d: 4, steps: 1 }), 'invalidArgument', /unknown quad mesh parameter 'steps'/);
    assert.throws(() => session.quadMesh({ d: 4, fixExtraordinary: 'yes' }), TypeError);
    // After the errors the session still works, and fixExtraordinary is accepted.
    assert.equal(session.quadMesh({ d: 4, relax: 2, fixExtraordinary: true }).report.pure_quad, true);
    // A new mesh: the complex is gone.
    session.load(meshes[0].off, meshes[0].file);
    expectError(() => session.quadMesh({ d: 4 }), 'invalidArgument', /call complex\(\) before quadMesh\(\)/);
  });
  const session = eq.createSession();
  session.delete();
  expectError(() => session.quadMesh({ d: 4 }), 'invalidArgument', /deleted/);
});

// Several components: componentsQuadMesh remeshes each one on its own (the core's
// remeshComponents) and merges them; errors name the parameter or the failing component.
test('componentsQuadMesh: two closed pieces give one quad mesh of both, with a report per component', () => {
  withSession(toOff(concatenate(torus(40, 20), icosphere(3), 4)), 'two.off', (session) => {
    expectError(() => session.complex({ laplacian: 'cotan', band: 12 }, 12), 'unsupported', /2 connected components/);
    const r = session.componentsQuadMesh({ targetQuads: 1200, relax: 30 });
    assert.ok(r.positions instanceof Float64Array);
    assert.ok(r.quads instanceof Int32Array);
    assert.equal(r.quads.length, 4 * r.report.faces);
    assert.equal(r.report.pure_quad, true);
    assert.equal(r.report.closed, true);
    assert.equal(r.report.valid, true);
    assert.equal(r.report.genus, 1, 'torus + sphere');
    assert.equal(r.report.relax, 30);
    assert.equal(r.report.components.length, 2);
    for (const c of r.report.components) {
      assert.equal(c.ok, true, c.error);
      assert.ok(c.quads >= 200, `component ${c.index}: ${c.quads} quads`);
    }
    assert.equal(r.report.components[0].quads + r.report.components[1].quads, r.report.faces);
    expectError(() => session.componentsQuadMesh({ targetQuads: 5 }), 'invalidArgument', /100\.\.200000/);
    expectError(() => session.componentsQuadMesh({ d: 4 }), 'invalidArgument', /unknown components quad mesh parameter 'd'/);
    assert.throws(() => session.componentsQuadMesh(null), TypeError);
  });
});

test('load removes repeated faces and says so; the quad report carries it', () => {
  const t = torus(40, 20);
  const faces = [...t.faces, t.faces[5], t.faces[4], t.faces[3], 7, 7, 8];  // face 1 reversed, a face with a repeated vertex
  withSession(null, null, (session) => {
    const loaded = session.load(toOff({ positions: t.positions, faces }), 'repeats.off');
    assert.deepEqual(loaded.cleanup, { duplicate_faces_removed: 1, repeated_vertex_faces_removed: 1, first_removed: [t.faces.length / 3, t.faces.length / 3 + 1] });
    assert.equal(loaded.report.faces, t.faces.length / 3, 'the pipeline sees the torus');
    assert.equal(loaded.report.manifold, true);
    session.complex({ laplacian: 'cotan', band: 12 }, 12);
    session.level({ auto: true });
    const q = session.quadMesh({ d: 4 });
    assert.equal(q.report.cleanup.duplicate_faces_removed, 1);
    assert.equal(q.report.pure_quad, true);
  });
});

test('componentsQuadMesh: an open piece keeps its boundary loops; a non-manifold piece is named', () => {
  withSession(toOff(concatenate(torus(40, 20), tube(32, 16), 4)), 'torus-and-tube.off', (session) => {
    const r = session.componentsQuadMesh({ targetQuads: 1600 });
    assert.equal(r.report.pure_quad, true);
    assert.equal(r.report.valid, true, `min scaled Jacobian ${r.report.scaled_jacobian_min}`);
    assert.equal(r.report.closed, false);
    assert.equal(r.report.boundary_loops, 2, 'the tube\'s two loops');
    assert.equal(r.report.euler_characteristic, 0, 'torus (0) + tube (0)');
    assert.equal(r.report.components[1].boundary_loops, 2);
    assert.ok(r.report.components[1].reopen.ring_quads > 0, JSON.stringify(r.report.components[1]));
    // Every boundary vertex of the output lies on one of the tube's two rims (z = 0 or z = 2, radius 1).
    const n = r.positions.length / 3, uses = new Map();
    for (let f = 0; f < r.quads.length; f += 4) {
      for (let k = 0; k < 4; ++k) {
        const a = r.quads[f + k], b = r.quads[f + ((k + 1) % 4)], key = Math.min(a, b) * n + Math.max(a, b);
        uses.set(key, (uses.get(key) ?? 0) + 1);
      }
    }
    let rimVertices = 0;
    for (const [key, count] of uses) {
      if (count !== 1) continue;
      for (const v of [Math.floor(key / n), key % n]) {
        const [x, y, z] = [r.positions[3 * v] - 4, r.positions[3 * v + 1], r.positions[3 * v + 2]];
        assert.ok(Math.abs(z) < 1e-9 || Math.abs(z - 2) < 1e-9, `boundary vertex ${v} at z = ${z}`);
        assert.ok(Math.abs(Math.hypot(x, y) - 1) < 0.01, `boundary vertex ${v} at radius ${Math.hypot(x, y)}`);
        ++rimVertices;
      }
    }
    assert.ok(rimVertices > 0);
  });
  const bowTie = { positions: [0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0], faces: [0, 1, 2, 0, 3, 4] };
  withSession(toOff(concatenate(torus(40, 20), bowTie, 4)), 'torus-and-bowtie.off', (session) => {
    expectError(() => session.componentsQuadMesh({ targetQuads: 800 }), 'nonManifold', /component 1 of 2 .*not manifold/);
  });
});

// ---- the stages behind the quad mesh (the page's stepper) ---------------------------------

/** Sum of the arcs' 3D polyline lengths, from their points. */
function polylineLengths(arcs) {
  const out = [];
  for (let a = 0; a + 1 < arcs.offsets.length; ++a) {
    let l = 0;
    for (let i = arcs.offsets[a] + 1; i < arcs.offsets[a + 1]; ++i) {
      l += Math.hypot(...[0, 1, 2].map((k) => arcs.points[3 * i + k] - arcs.points[3 * i - 3 + k]));
    }
    out.push(l);
  }
  return out;
}

test('quadMesh stages: the arcs before rerouting and after merging agree with the report\'s optimize statistics', () => {
  let merged = 0;
  for (const m of [...meshes, { name: 'bunny', off: bunnyObj, file: 'bunny.obj', genus: 0 }]) {
    withSession(m.off, m.file, (s) => {
      const level = complexOf(s);
      const q = s.quadMesh({ level: level.steps, d: 4 });
      const { stages: st, report } = q;
      const o = report.optimize;
      const sum = (xs) => xs.reduce((a, b) => a + b, 0);
      for (const [key, arcs] of [['arcs', q.arcs], ['beforeRerouting', st.beforeRerouting], ['afterMerging', st.afterMerging]]) {
        assert.ok(arcs.kind instanceof Int8Array && arcs.offsets instanceof Int32Array && arcs.points instanceof Float32Array && arcs.lengths instanceof Float32Array, `${m.name} ${key}`);
        assert.equal(arcs.offsets.length, arcs.kind.length + 1);
        assert.equal(arcs.points.length, 3 * arcs.offsets.at(-1));
        const measured = polylineLengths(arcs);
        measured.forEach((l, i) => assert.ok(Math.abs(l - arcs.lengths[i]) <= 1e-4 * (1 + l), `${m.name} ${key} arc ${i}: length ${arcs.lengths[i]} vs ${l}`));
      }
      assert.ok(Math.abs(sum(polylineLengths(st.beforeRerouting)) - o.arc_length_before) <= 1e-4 * o.arc_length_before, `${m.name}: length before`);
      assert.ok(Math.abs(sum(polylineLengths(q.arcs)) - o.arc_length_after) <= 1e-4 * o.arc_length_after, `${m.name}: length after`);
      assert.ok(o.arc_length_after <= o.arc_length_before, `${m.name}: straightening shortens`);
      // A merge removes a saddle and two of its arcs; a saddle of valence 6 remains.
      assert.equal(st.mergedAway.length, 3 * o.merged_slivers);
      assert.equal(st.mergedSaddles.length, 3 * o.merged_slivers);
      assert.equal(st.afterMerging.kind.length, q.arcs.kind.length);
      assert.equal(st.beforeRerouting.kind.length, q.arcs.kind.length + 2 * o.merged_slivers);
      merged += o.merged_slivers;
    });
  }
  assert.equal(typeof merged, 'number');
});

test('parameterization: every cell onto the unit square, one-to-one (positive uv areas adding up to 1), cached with the quad mesh', () => {
  for (const m of [...meshes, { name: 'bunny', off: bunnyObj, file: 'bunny.obj', genus: 0 }]) {
    withSession(m.off, m.file, (s) => {
      const level = complexOf(s);
      const q = s.quadMesh({ level: level.steps, d: 4 });
      s.clearLog();
      const p = s.parameterization({ level: level.steps });
      assert.deepEqual(stages(s), [], `${m.name}: after quadMesh of the level nothing is recomputed`);
      assert.equal(p.level, level.steps);
      assert.equal(p.cells, q.report.cells, `${m.name}: one patch per base cell`);
      assert.ok(p.positions instanceof Float32Array && p.uv instanceof Float32Array && p.triangles instanceof Uint32Array);
      assert.ok(p.vertexStart instanceof Int32Array && p.triangleStart instanceof Int32Array);
      assert.equal(p.vertexStart.length, p.cells + 1);
      const V = p.vertexStart.at(-1);
      const T = p.triangleStart.at(-1);
      assert.equal(p.positions.length, 3 * V);
      assert.equal(p.uv.length, 2 * V);
      assert.equal(p.triangles.length, 3 * T);
      assert.ok(p.positions.every(Number.isFinite));
      for (let c = 0; c < p.cells; ++c) {
        const v0 = p.vertexStart[c];
        const v1 = p.vertexStart[c + 1];
        for (let i = 2 * v0; i < 2 * v1; ++i) assert.ok(p.uv[i] >= -1e-6 && p.uv[i] <= 1 + 1e-6, `${m.name} cell ${c}: uv in [0,1]^2`);
        const corners = [[0, 0], [1, 0], [1, 1], [0, 1]].map(([u, v]) => {
          let n = 0;
          for (let i = v0; i < v1; ++i) n += Math.abs(p.uv[2 * i] - u) < 1e-6 && Math.abs(p.uv[2 * i + 1] - v) < 1e-6;
          return n;
        });
        assert.ok(corners.every((n) => n >= 1), `${m.name} cell ${c}: a vertex at each corner of the square ${corners}`);
        let area = 0;
        for (let t = p.triangleStart[c]; t < p.triangleStart[c + 1]; ++t) {
          const [a, b, d] = [0, 1, 2].map((k) => p.triangles[3 * t + k]);
          for (const x of [a, b, d]) assert.ok(x >= v0 && x < v1, `${m.name} cell ${c}: triangle ${t} uses its own cell's vertices`);
          const ab = [p.uv[2 * b] - p.uv[2 * a], p.uv[2 * b + 1] - p.uv[2 * a + 1]];
          const ad = [p.uv[2 * d] - p.uv[2 * a], p.uv[2 * d + 1] - p.uv[2 * a + 1]];
          const signed = (ab[0] * ad[1] - ab[1] * ad[0]) / 2;
          assert.ok(signed > 0, `${m.name} cell ${c}: triangle ${t} keeps its orientation in uv (${signed})`);
          area += signed;
        }
        assert.ok(Math.abs(area - 1) < 1e-4, `${m.name} cell ${c}: the triangles tile the unit square (area ${area})`);
      }
      // The default level is the auto level; errors name the parameter.
      assert.equal(s.parameterization().level, level.steps);
      expectError(() => s.parameterization({ level: 1e6 }), 'invalidArgument', /'level' must be an integer in 0\.\./);
      expectError(() => s.parameterization({ d: 3 }), 'invalidArgument', /unknown parameterization parameter 'd'/);
      assert.throws(() => s.parameterization({ level: 'x' }), TypeError);
    });
  }
  withSession(meshes[0].off, meshes[0].file, (s) => expectError(() => s.parameterization(), 'invalidArgument', /call complex\(\) before parameterization\(\)/));
});

test('quadMesh progress: each stage is announced once, in pipeline order; a bad callback is an error', () => {
  withSession(meshes[0].off, meshes[0].file, (s) => {
    const level = complexOf(s);
    const seen = [];
    const q = s.quadMesh({ level: level.steps, d: 4, relax: 3, snap: 0.01, orthogonalize: 2, fit: 1, subdivide: 1 }, (p) => {
      seen.push(p.phase);
      assert.equal(typeof p.seconds, 'number');
    });
    assert.deepEqual(seen, ['optimize', 'parameterize', 'resample', 'relax', 'snap', 'orthogonalize', 'diagonals', 'fit', 'subdivide', 'quality']);
    assert.equal(q.report.subdivide, 1);
    // Each announced stage has its time in the report.
    for (const stage of ['relax', 'snap', 'orthogonalize', 'diagonals', 'fit', 'subdivide', 'quality'])
      assert.equal(typeof q.report.timings[stage], 'number', `timings.${stage}`);
    const plain = [];
    s.quadMesh({ level: level.steps, d: 5 }, (p) => plain.push(p.phase));
    assert.deepEqual(plain, ['optimize', 'parameterize', 'resample', 'diagonals', 'quality'], 'no relax or subdivide: not announced');
    assert.throws(() => s.quadMesh({ d: 4 }, 7), TypeError);
    const boom = new Error('boom');
    assert.throws(() => s.quadMesh({ level: level.steps, d: 4 }, () => { throw boom; }), (e) => e === boom);
  });
});

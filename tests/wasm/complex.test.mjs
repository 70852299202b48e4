// The Morse-Smale complex and its persistence levels through a Session of the real WASM build:
// the Morse relation, cells = 2 x saddles at every level, arc and label layout, the
// threshold rules, the stage log (a level re-solves nothing), the cache and every error path.
// Meshes are made here (an icosphere and a torus, as core/src/generate.cpp), so the test
// depends on nothing but the build.
import test from 'node:test';
import assert from 'node:assert/strict';
import { EigenquadError } from '../../wasm/eigenquad.js';
import { icosphere, torus, pillow, toOff } from './meshes.mjs';
import { loadEigenquad, encode, expectError, withSession as withSessionOf, stages } from './helpers.mjs';

const eq = await loadEigenquad();
const withSession = (off, name, fn) => withSessionOf(eq, off, name, fn);

// ---- meshes ------------------------------------------------------------------------------

function grid(n) {
  const positions = [];
  for (let i = 0; i <= n; ++i) for (let j = 0; j <= n; ++j) positions.push(i / n, j / n, 0);
  const id = (i, j) => i * (n + 1) + j;
  const faces = [];
  for (let i = 0; i < n; ++i) {
    for (let j = 0; j < n; ++j) faces.push(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1));
  }
  return { positions, faces };
}


const sphere = icosphere(3); // 642 vertices, 1280 faces
const sphereOff = toOff(sphere);
const ring = torus(40, 20); // 800 vertices, 1600 faces
const ringOff = toOff(ring);

// Field 30 of both: a high eigenfield, in a degenerate eigenspace on the torus, so its
// hierarchy holds both noise (persistence ~1e-10, which {auto: true} cancels) and signal.
const meshes = [
  { name: 'torus', off: ringOff, file: 'torus.off', mesh: ring, chi: 0, params: { k: 40 }, field: 30 },
  { name: 'sphere', off: sphereOff, file: 'sphere.off', mesh: sphere, chi: 2, params: { k: 40 }, field: 30 },
];




/** Checks one level against the raw complex `c` and the mesh's face count. */
function checkLevel(c, l, faces, chi, what) {
  assert.equal(l.minima - l.saddles + l.maxima, chi, `${what}: Morse relation`);
  assert.equal(l.cells, 2 * l.saddles, `${what}: cells = 2 x saddles`);
  assert.ok(l.minima >= 1 && l.maxima >= 1, `${what}: a minimum and a maximum survive`);
  // survivors: ascending raw indices, minima then saddles then maxima, counts by type
  assert.ok(l.survivors instanceof Int32Array);
  assert.equal(l.survivors.length, l.minima + l.saddles + l.maxima, `${what}: survivors`);
  const counts = [0, 0, 0];
  for (let i = 0; i < l.survivors.length; ++i) {
    if (i > 0) assert.ok(l.survivors[i] > l.survivors[i - 1], `${what}: survivors ascending`);
    counts[c.criticalPoints.type[l.survivors[i]]] += 1;
  }
  assert.deepEqual(counts, [l.minima, l.saddles, l.maxima], `${what}: survivors by type`);
  const alive = new Set(l.survivors);
  // arcs: 4 per saddle, kinds D D U U, consistent offsets, endpoints at the right nodes
  const { kind, saddle, extremum, offsets, points } = l.arcs;
  assert.ok(kind instanceof Int8Array && offsets instanceof Int32Array && points instanceof Float32Array);
  const arcs = 4 * l.saddles;
  assert.equal(kind.length, arcs, `${what}: 4 arcs per saddle`);
  assert.equal(saddle.length, arcs);
  assert.equal(extremum.length, arcs);
  assert.equal(offsets.length, arcs + 1, `${what}: offsets length`);
  assert.equal(offsets[0], 0);
  assert.equal(points.length, 3 * offsets[arcs], `${what}: points = 3 x last offset`);
  const near = (pts, i, pos, j) => [0, 1, 2].every((k) => Math.abs(pts[3 * i + k] - pos[3 * j + k]) < 1e-5);
  for (let a = 0; a < arcs; ++a) {
    assert.ok(offsets[a + 1] - offsets[a] >= 2, `${what}: arc ${a} has at least 2 nodes`);
    assert.equal(kind[a], a % 4 < 2 ? 0 : 1, `${what}: arc ${a} kind`);
    assert.equal(c.criticalPoints.type[saddle[a]], 1, `${what}: arc ${a} starts at a saddle`);
    assert.equal(c.criticalPoints.type[extremum[a]], kind[a] === 0 ? 0 : 2, `${what}: arc ${a} ends at the right extremum`);
    assert.ok(alive.has(saddle[a]) && alive.has(extremum[a]), `${what}: arc ${a} joins survivors`);
    assert.ok(near(points, offsets[a], c.criticalPoints.positions, saddle[a]), `${what}: arc ${a} starts at its saddle`);
    assert.ok(near(points, offsets[a + 1] - 1, c.criticalPoints.positions, extremum[a]), `${what}: arc ${a} ends at its extremum`);
  }
  // labels: one per sub-triangle, in [0, cells), every cell used; all -1 without saddles
  assert.ok(l.cellOfTriangle instanceof Int32Array);
  assert.equal(l.cellOfTriangle.length, 6 * faces, `${what}: cellOfTriangle length`);
  if (l.saddles === 0) {
    assert.ok(l.cellOfTriangle.every((x) => x === -1), `${what}: no saddle, every label -1`);
  } else {
    const used = new Uint8Array(l.cells);
    for (const x of l.cellOfTriangle) {
      assert.ok(x >= 0 && x < l.cells, `${what}: label ${x} out of [0, ${l.cells})`);
      used[x] = 1;
    }
    assert.ok(used.every((u) => u === 1), `${what}: every cell has sub-triangles`);
  }
  assert.equal(l.cellCorners.length, 4 * l.cells);
}

// ---- the raw complex ----------------------------------------------------------------------

for (const m of meshes) {
  test(`${m.name}: the raw complex, its critical points, pairs and subdivision`, () => {
    withSession(m.off, m.file, (s) => {
      const V = m.mesh.positions.length / 3, F = m.mesh.faces.length / 3;
      const c = s.complex(m.params, m.field);
      assert.equal(c.cached, false);
      assert.equal(c.index, m.field);
      const { minima, saddles, maxima, cells } = c.raw;
      assert.equal(minima - saddles + maxima, m.chi, `Morse relation ${minima} - ${saddles} + ${maxima}`);
      assert.equal(c.eulerCharacteristic, m.chi);
      assert.equal(cells, 2 * saddles);
      assert.ok(saddles > 0, 'a high eigenfield has saddles');

      // the field is the eigenfield
      assert.ok(c.field instanceof Float64Array);
      assert.equal(c.field.length, V);
      assert.deepEqual(c.field, s.eigenfield(m.field).field);
      assert.equal(c.valueMin, Math.min(...c.field));
      assert.equal(c.valueMax, Math.max(...c.field));

      // critical points: minima, then saddles, then maxima; values and vertices agree
      const n = minima + saddles + maxima;
      const cp = c.criticalPoints;
      assert.ok(cp.vertex instanceof Int32Array && cp.type instanceof Int8Array && cp.node instanceof Int32Array && cp.value instanceof Float64Array);
      for (const key of ['vertex', 'type', 'node', 'value']) assert.equal(cp[key].length, n, key);
      assert.ok(c.positions instanceof Float64Array);
      assert.equal(c.positions.length, 3 * n);
      const nodes = c.subdivision.positions.length / 3;
      for (let i = 0; i < n; ++i) {
        const expected = i < minima ? 0 : i < minima + saddles ? 1 : 2;
        assert.equal(cp.type[i], expected, `type of critical point ${i}`);
        assert.ok(cp.vertex[i] >= 0 && cp.vertex[i] < V);
        assert.equal(cp.value[i], c.field[cp.vertex[i]]);
        assert.ok(cp.node[i] >= 0 && cp.node[i] < nodes);
        if (expected === 0) assert.equal(cp.node[i], cp.vertex[i], 'a minimum sits at its vertex');
        for (let k = 0; k < 3; ++k) assert.ok(Math.abs(c.positions[3 * i + k] - c.subdivision.positions[3 * cp.node[i] + k]) < 1e-6);
      }

      // subdivision: V + E + F nodes, 6F sub-triangles, corners in range
      const E = (3 * F) / 2;
      assert.ok(c.subdivision.positions instanceof Float32Array && c.subdivision.triangles instanceof Uint32Array);
      assert.equal(nodes, V + E + F);
      assert.deepEqual([c.subdivision.vertices, c.subdivision.edges, c.subdivision.faces], [V, E, F]);
      assert.equal(c.subdivision.triangles.length, 18 * F);
      assert.ok(c.subdivision.triangles.every((x) => x < nodes));
      for (let i = 0; i < 3 * V; ++i) assert.ok(Math.abs(c.subdivision.positions[i] - m.mesh.positions[i]) < 1e-6);

      // pairs: one per step, saddle with an extremum, persistence in [0, 1], effective = running max
      const p = c.pairs;
      assert.ok(Number.isInteger(c.steps) && c.steps >= 1);
      for (const key of ['saddle', 'extremum', 'survivor', 'type', 'persistence', 'effectivePersistence']) assert.equal(p[key].length, c.steps, key);
      assert.ok(p.saddle instanceof Int32Array && p.extremum instanceof Int32Array && p.persistence instanceof Float64Array && p.effectivePersistence instanceof Float64Array);
      let max = 0;
      for (let i = 0; i < c.steps; ++i) {
        assert.equal(cp.type[p.saddle[i]], 1, `pair ${i}: a saddle`);
        assert.equal(cp.type[p.extremum[i]], p.type[i], `pair ${i}: the extremum's type`);
        assert.ok(p.type[i] === 0 || p.type[i] === 2);
        assert.equal(cp.type[p.survivor[i]], p.type[i], `pair ${i}: survivor of the same type`);
        assert.ok(p.persistence[i] >= 0 && p.persistence[i] <= 1);
        const expected = Math.abs(cp.value[p.saddle[i]] - cp.value[p.extremum[i]]) / (c.valueMax - c.valueMin);
        assert.ok(Math.abs(p.persistence[i] - expected) < 1e-12, `pair ${i}: persistence`);
        max = Math.max(max, p.persistence[i]);
        assert.equal(p.effectivePersistence[i], max, `pair ${i}: effective persistence is the running maximum`);
        if (i > 0) assert.ok(p.effectivePersistence[i] >= p.effectivePersistence[i - 1], 'non-decreasing');
      }
      const last = c.steps;
      const saddlesLeft = saddles - last;
      assert.ok(saddlesLeft >= 0);
      if (m.chi === 0) assert.ok(saddlesLeft >= 2, 'a torus keeps at least two saddles');
    });
  });

  test(`${m.name}: every level from 0 to steps`, () => {
    withSession(m.off, m.file, (s) => {
      const F = m.mesh.faces.length / 3;
      const c = s.complex(m.params, m.field);
      let previous = null;
      for (let k = 0; k <= c.steps; ++k) {
        const l = s.level({ steps: k });
        assert.equal(l.steps, k);
        checkLevel(c, l, F, m.chi, `level ${k}`);
        assert.equal(l.minima + l.saddles + l.maxima, c.raw.minima + c.raw.saddles + c.raw.maxima - 2 * k, `level ${k}: one pair per step`);
        assert.equal(l.threshold, k === 0 ? 0 : c.pairs.effectivePersistence[k - 1]);
        assert.equal(l.smallestRemaining, k < c.steps ? c.pairs.effectivePersistence[k] : 1);
        if (k === 0) {
          assert.deepEqual([l.minima, l.saddles, l.maxima, l.cells], [c.raw.minima, c.raw.saddles, c.raw.maxima, c.raw.cells]);
        } else {
          // the pair cancelled by step k is gone; everything else that survived k - 1 is still there
          const gone = new Set([c.pairs.saddle[k - 1], c.pairs.extremum[k - 1]]);
          const expected = [...previous.survivors].filter((x) => !gone.has(x));
          assert.deepEqual([...l.survivors], expected, `level ${k}: survivors`);
        }
        previous = l;
      }
      if (m.chi === 2 && previous.saddles === 0) assert.equal(previous.cells, 0);
    });
  });

  test(`${m.name}: threshold rules agree with the steps`, () => {
    withSession(m.off, m.file, (s) => {
      const c = s.complex(m.params, m.field);
      const eff = c.pairs.effectivePersistence;
      const F = m.mesh.faces.length / 3;
      for (const x of [0, 1e-9, 1e-4, 1e-3, 0.01, 0.05, 0.1, 0.3, 0.5, 1, ...eff]) {
        const l = s.level({ persistence: x });
        const expected = eff.filter((e) => e <= x).length;
        assert.equal(l.steps, expected, `persistence ${x}`);
        assert.equal(l.threshold, x);
        assert.equal(l.smallestRemaining, expected < c.steps ? eff[expected] : 1);
        checkLevel(c, l, F, m.chi, `persistence ${x}`);
      }
      // {auto: true}: a level of the hierarchy, reproduced by its threshold
      const a = s.level({ auto: true });
      assert.ok(a.steps >= 0 && a.steps <= c.steps);
      checkLevel(c, a, F, m.chi, 'auto');
      if (a.steps > 0) {
        assert.equal(a.threshold, eff[a.steps - 1]);
        assert.equal(s.level({ persistence: a.threshold }).steps, a.steps, 'auto cuts between runs of equal persistence');
        assert.ok(a.smallestRemaining >= a.threshold * 10 || a.smallestRemaining === 1 || a.steps === c.steps);
      } else {
        assert.equal(a.threshold, 0);
      }
      assert.equal(a.smallestRemaining, a.steps < c.steps ? eff[a.steps] : 1);
      // {cells}: the fewest steps leaving at most that many cells
      for (const target of [0, 2, 4, 10, c.raw.cells, c.raw.cells + 5]) {
        const l = s.level({ cells: target });
        checkLevel(c, l, F, m.chi, `cells ${target}`);
        const cellsAt = (k) => 2 * (c.raw.saddles - k);
        if (cellsAt(c.steps) <= target) {
          assert.ok(l.cells <= target, `cells ${target}: got ${l.cells}`);
          assert.ok(l.steps === 0 || cellsAt(l.steps - 1) > target, `cells ${target}: fewest steps`);
        } else {
          assert.equal(l.steps, c.steps, `cells ${target}: every step when even the last level has more`);
        }
      }
    });
  });
}

// ---- stage log and cache ------------------------------------------------------------------

// ---- multi-saddles (paper Sec. 3.1) ---------------------------------------------------------

/**
 * The simple saddles each vertex holds, recomputed here from the mesh and the field alone: a
 * vertex whose link (ordered around it) changes between lower and higher 2m times holds m - 1
 * saddles, with the core's order (value, then vertex index).
 */
function saddlesPerVertex(faces, field) {
  const V = field.length;
  const next = Array.from({ length: V }, () => new Map()); // link edge b -> c of each vertex a
  for (let f = 0; f < faces.length; f += 3) {
    for (let k = 0; k < 3; ++k) next[faces[f + k]].set(faces[f + (k + 1) % 3], faces[f + (k + 2) % 3]);
  }
  const above = (u, v) => field[u] > field[v] || (field[u] === field[v] && u > v);
  const out = new Int32Array(V);
  for (let v = 0; v < V; ++v) {
    const [start] = next[v].keys();
    let changes = 0;
    let u = start;
    do {
      const w = next[v].get(u);
      if (above(u, v) !== above(w, v)) changes += 1;
      u = w;
    } while (u !== start);
    out[v] = Math.max(0, changes / 2 - 1);
  }
  return out;
}

/** Asserts the complex's multiplicities and split counts against saddlesPerVertex. */
function checkMultiplicity(c, faces, what) {
  const expected = saddlesPerVertex(faces, c.field);
  const cp = c.criticalPoints;
  assert.ok(cp.multiplicity instanceof Int8Array, `${what}: multiplicity is an Int8Array`);
  assert.equal(cp.multiplicity.length, cp.type.length);
  const at = new Map();
  for (let i = 0; i < cp.type.length; ++i) {
    if (cp.type[i] !== 1) {
      assert.equal(cp.multiplicity[i], 1, `${what}: extremum ${i} has multiplicity 1`);
      continue;
    }
    at.set(cp.vertex[i], (at.get(cp.vertex[i]) ?? 0) + 1);
    assert.equal(cp.multiplicity[i], expected[cp.vertex[i]], `${what}: saddle ${i} at vertex ${cp.vertex[i]}`);
  }
  let split = 0;
  let multi = 0;
  for (let v = 0; v < expected.length; ++v) {
    assert.equal(at.get(v) ?? 0, expected[v], `${what}: saddles at vertex ${v}`);
    if (expected[v] >= 2) {
      split += expected[v];
      multi += 1;
    }
  }
  assert.equal(c.raw.splitSaddles, split, `${what}: raw.splitSaddles`);
  assert.equal(c.raw.multiSaddles, multi, `${what}: raw.multiSaddles`);
  return split;
}

test('multi-saddles: each saddle\'s multiplicity matches the sign changes in its vertex\'s link; levels count the split ones', () => {
  const p = pillow();
  const sample = eq.sampleMesh('pillow');
  withSession(sample.bytes, sample.name, (s) => {
    const loaded = s.load(sample.bytes, sample.name);
    assert.deepEqual(Array.from(loaded.indices), p.faces, 'the sample is the pillow of meshes.mjs');
    const withSplit = [];
    for (let field = 10; field <= 22; ++field) {
      const c = s.complex({ band: field }, field);
      const split = checkMultiplicity(c, p.faces, `pillow field ${field}`);
      if (split === 0) continue;
      withSplit.push(field);
      // Levels: the surviving split saddles, counted from the survivors; cancelling never adds any.
      const splitOf = (l) => Array.from(l.survivors).filter((r) => c.criticalPoints.multiplicity[r] >= 2).length;
      let last = Infinity;
      for (let steps = 0; steps <= c.steps; ++steps) {
        const l = s.level({ steps });
        assert.equal(l.splitSaddles, splitOf(l), `field ${field} level ${steps}`);
        assert.ok(l.splitSaddles <= last && l.splitSaddles <= l.saddles);
        last = l.splitSaddles;
      }
      assert.equal(s.level({ steps: 0 }).splitSaddles, split, 'level 0 is the raw complex');
    }
    // The mirror-odd eigenfields have a monkey saddle at a pole (6 sign changes: 2 saddles).
    assert.ok(withSplit.length > 0, 'some eigenfield of the pillow has a split multi-saddle');
  });
  // Generic meshes: the same check, which there finds (almost always) none.
  for (const m of meshes) {
    withSession(m.off, m.file, (s) => checkMultiplicity(s.complex(m.params, m.field), m.mesh.faces, m.name));
  }
});

test('level {cellLabels: false}: the same level without the sub-triangle labels; bad options are errors', () => {
  withSession(ringOff, 'torus.off', (s) => {
    const c = s.complex({ k: 40 }, 30);
    for (const steps of [0, c.steps]) {
      const full = s.level({ steps });
      const lean = s.level({ steps }, { cellLabels: false });
      assert.ok(full.cellOfTriangle instanceof Int32Array);
      assert.equal('cellOfTriangle' in lean, false, 'no labels');
      for (const key of ['steps', 'minima', 'saddles', 'maxima', 'cells', 'splitSaddles', 'threshold']) assert.equal(lean[key], full[key], key);
      assert.deepEqual(lean.survivors, full.survivors);
      assert.deepEqual(lean.arcs.points, full.arcs.points);
      assert.deepEqual(lean.cellCorners, full.cellCorners);
      assert.ok(s.level({ steps }, { cellLabels: true }).cellOfTriangle instanceof Int32Array);
    }
    expectError(() => s.level({ steps: 0 }, { labels: false }), 'invalidArgument', /unknown level option 'labels'/);
    assert.throws(() => s.level({ steps: 0 }, { cellLabels: 'no' }), TypeError);
    assert.throws(() => s.level({ steps: 0 }, null), TypeError);
  });
});

test('a level request adds only a level entry; the same complex again is cached', () => {
  withSession(ringOff, 'torus.off', (s) => {
    s.clearLog();
    const c = s.complex({ k: 16 }, 12);
    assert.equal(c.cached, false);
    // The mesh's topology once, for every field.
    assert.deepEqual(stages(s), ['operators', 'eigenbasis', 'topology', 'complex', 'hierarchy']);
    s.clearLog();
    for (const spec of [{ steps: 0 }, { steps: c.steps }, { persistence: 0.01 }, { cells: 4 }, { auto: true }]) {
      s.level(spec);
      assert.deepEqual(stages(s), ['level'], `level(${JSON.stringify(spec)}) computed only a level`);
      s.clearLog();
    }
    const again = s.complex({ k: 16 }, 12);
    assert.equal(again.cached, true);
    assert.deepEqual(stages(s), [], 'a cached complex computes nothing');
    assert.deepEqual(again.pairs.effectivePersistence, c.pairs.effectivePersistence);
    assert.deepEqual(again.criticalPoints.vertex, c.criticalPoints.vertex);
    // another field of the same eigenbasis: extraction only, no solve
    const other = s.complex({ k: 16 }, 9);
    assert.equal(other.cached, false);
    assert.deepEqual(stages(s), ['complex', 'hierarchy'], 'another field: no topology again');
    s.clearLog();
    // the eigenbasis the complex used is the one eigenfield() reads
    assert.deepEqual(s.eigenfield(9).field, other.field);
    assert.deepEqual(stages(s), []);
    // the same eigenbasis params again keep the complex; level() still works
    assert.equal(s.eigenbasis({ k: 16 }).cached, true);
    assert.equal(s.level({ steps: 0 }).saddles, other.raw.saddles);
  });
});

test('the progress callback of complex() sees the solve, and can cancel it', () => {
  const big = toOff(icosphere(4)); // 2562 vertices: the sparse solver, which reports progress
  withSession(big, 'sphere4.off', (s) => {
    const phases = [];
    const c = s.complex({ k: 10 }, 5, (p) => {
      phases.push(p.phase);
    });
    assert.ok(phases.length > 1, 'progress was reported');
    // The solver's phases, then the extraction's notice, once.
    assert.equal(phases.at(-1), 'complex', `phases: ${phases}`);
    assert.ok(phases.slice(0, -1).every((ph) => ph === 'factorization' || ph === 'iterations'), `phases: ${phases}`);
    // The same again (cached): no solver progress, only the notice.
    const again = [];
    assert.equal(s.complex({ k: 10 }, 5, (p) => again.push(p.phase)).cached, true);
    assert.deepEqual(again, ['complex']);
    assert.equal(c.raw.minima - c.raw.saddles + c.raw.maxima, 2);
    expectError(() => s.complex({ k: 12 }, 5, () => false), 'cancelled');
    // the cancelled solve cached nothing and kept the old complex
    assert.equal(s.level({ steps: 0 }).saddles, c.raw.saddles);
    const boom = new Error('boom');
    assert.throws(() => s.complex({ k: 12 }, 5, () => { throw boom; }), (e) => e === boom);
    assert.equal(s.complex({ k: 10 }, 5).cached, true, 'failed solves leave the cached complex');
  });
});

// ---- errors -------------------------------------------------------------------------------

test('error paths: no mesh, no complex, bad field, bad spec, stale complex, open mesh', () => {
  withSession(null, '', (s) => {
    expectError(() => s.complex({ k: 8 }, 1), 'invalidArgument', /no mesh is loaded/);
    expectError(() => s.level({ steps: 0 }), 'invalidArgument', /call complex\(\) before level\(\)/);
  });
  withSession(ringOff, 'torus.off', (s) => {
    expectError(() => s.level({ auto: true }), 'invalidArgument', /call complex\(\) before level\(\)/);
    // field not computed / out of range / not an integer
    expectError(() => s.complex({ k: 8 }, 8), 'invalidArgument', /eigenfield 8 is not among/);
    expectError(() => s.complex({ k: 8 }, 500), 'invalidArgument', /not among/);
    expectError(() => s.complex({ k: 8 }, -1), 'invalidArgument', /integer >= 0/);
    expectError(() => s.complex({ k: 8 }, 1.5), 'invalidArgument', /integer >= 0/);
    assert.throws(() => s.complex({ k: 8 }, '1'), TypeError);
    assert.throws(() => s.complex({ k: 8 }), TypeError);
    assert.throws(() => s.complex({ k: 8 }, 1, 'not a function'), TypeError);
    expectError(() => s.complex({ k: 8, nope: 1 }, 1), 'invalidArgument', /unknown eigenbasis parameter/);
    // field 0 is constant up to rounding: a complex of noise, or an error saying so
    try {
      const z = s.complex({ k: 8 }, 0);
      assert.equal(z.raw.minima - z.raw.saddles + z.raw.maxima, 0);
    } catch (e) {
      assert.ok(e instanceof EigenquadError && e.code === 'invalidArgument' && /constant/.test(e.message), String(e));
    }
    // a failed complex() after a good one leaves level() on the good one
    const c = s.complex({ k: 8 }, 5);
    expectError(() => s.complex({ k: 8 }, 9), 'invalidArgument', /not among/);
    assert.equal(s.level({ steps: 0 }).saddles, c.raw.saddles);
    // bad specs
    assert.throws(() => s.level(), TypeError);
    assert.throws(() => s.level(null), TypeError);
    assert.throws(() => s.level([1]), TypeError);
    assert.throws(() => s.level(3), TypeError);
    assert.throws(() => s.level({ steps: '1' }), TypeError);
    expectError(() => s.level({}), 'invalidArgument', /exactly one/);
    expectError(() => s.level({ steps: 1, cells: 2 }), 'invalidArgument', /exactly one/);
    expectError(() => s.level({ depth: 1 }), 'invalidArgument', /unknown level spec key 'depth'/);
    expectError(() => s.level({ steps: -1 }), 'invalidArgument', /integer/);
    expectError(() => s.level({ steps: 1.5 }), 'invalidArgument', /integer/);
    expectError(() => s.level({ steps: c.steps + 1 }), 'invalidArgument', /cancellations/);
    expectError(() => s.level({ cells: -2 }), 'invalidArgument', /integer/);
    expectError(() => s.level({ persistence: 1.5 }), 'invalidArgument', /\[0, 1\]/);
    expectError(() => s.level({ persistence: -0.1 }), 'invalidArgument', /\[0, 1\]/);
    expectError(() => s.level({ persistence: NaN }), 'invalidArgument', /\[0, 1\]/);
    expectError(() => s.level({ auto: false }), 'invalidArgument', /'auto' must be true/);
    // new eigenbasis params make the complex stale; so does a new mesh
    s.eigenbasis({ k: 10 });
    expectError(() => s.level({ steps: 0 }), 'invalidArgument', /no Morse-Smale complex is current/);
    s.complex({ k: 10 }, 5);
    assert.equal(s.level({ steps: 0 }).cells, c.raw.cells);
    s.load(sphereOff, 'sphere.off');
    expectError(() => s.level({ steps: 0 }), 'invalidArgument', /no Morse-Smale complex is current/);
  });
  // an open mesh: the eigenbasis exists (Neumann), the complex does not
  withSession(toOff(grid(12)), 'grid.off', (s) => {
    assert.equal(s.eigenbasis({ k: 8 }).values.length, 8);
    expectError(() => s.complex({ k: 8 }, 4), 'notClosed', /not closed/);
    expectError(() => s.level({ steps: 0 }), 'invalidArgument', /call complex\(\) before level\(\)/);
  });
  // a deleted session
  const s = eq.createSession();
  s.delete();
  expectError(() => s.complex({}, 1), 'invalidArgument', /deleted/);
  expectError(() => s.level({ steps: 0 }), 'invalidArgument', /deleted/);
});

test('the native bindings check their arguments on their own', async () => {
  // The wrapper validates first; the C++ side must stay safe when called directly.
  const { wasmDir, importFactory } = await import('./helpers.mjs');
  const { readFileSync } = await import('node:fs');
  const path = await import('node:path');
  const factory = await importFactory();
  const module = await factory({ wasmBinary: readFileSync(path.join(wasmDir, 'eigenquad.wasm')) });
  const native = new module.Session();
  try {
    assert.equal(native.level({ steps: 0 }, undefined).code, 'invalidArgument');
    assert.equal(native.load(ringOff, 'torus.off').ok, true);
    assert.equal(native.complex({ k: 8 }, 'x', undefined).code, 'invalidArgument');
    assert.equal(native.complex({ k: 8 }, 2 ** 40, undefined).code, 'invalidArgument');
    assert.equal(native.complex({ k: 8 }, 3, 7).code, 'invalidArgument');
    assert.equal(native.complex({ k: 8 }, 3, undefined).ok, true);
    for (const spec of [undefined, null, 5, [], {}, { steps: 1, auto: true }, { steps: 'a' }, { steps: -1 }, { steps: 0.5 },
      { steps: 1e12 }, { steps: Infinity }, { persistence: 2 }, { persistence: NaN }, { cells: -1 }, { auto: 1 }, { what: 1 }]) {
      const r = native.level(spec, undefined);
      assert.equal(r.ok, false, `spec ${JSON.stringify(spec)}`);
      assert.equal(r.code, 'invalidArgument', `spec ${JSON.stringify(spec)}: ${r.message}`);
    }
    assert.equal(native.level({ cells: 1e12 }, undefined).ok, true);
    assert.equal(native.level({ steps: 0 }, 3).code, 'invalidArgument');
    assert.equal(native.level({ steps: 0 }, { cellLabels: 1 }).code, 'invalidArgument');
  } finally {
    native.delete();
  }
});

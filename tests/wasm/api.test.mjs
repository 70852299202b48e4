// The WASM module's API under node: the real build, every reader, every error path.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { EigenquadError, createEigenquad } from '../../wasm/eigenquad.js';
import { loadEigenquad, encode, dataDir, expectError } from './helpers.mjs';

const eq = await loadEigenquad();

const tetraObj = 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n';
const tetraOff = 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n';

function expectTetra(mesh) {
  assert.equal(mesh.positions.length, 12);
  assert.equal(mesh.indices.length, 12);
  assert.ok(mesh.positions instanceof Float64Array);
  assert.ok(mesh.indices instanceof Uint32Array);
  assert.equal(mesh.report.vertices, 4);
  assert.equal(mesh.report.faces, 4);
  assert.equal(mesh.report.edges, 6);
  assert.equal(mesh.report.euler_characteristic, 2);
  assert.equal(mesh.report.genus, 0);
  assert.equal(mesh.report.closed, true);
  assert.equal(mesh.report.oriented, true);
}


test('version is a string', () => {
  assert.match(eq.version, /^\d+\.\d+\.\d+$/);
});

test('reads OBJ and OFF and reports topology', () => {
  expectTetra(eq.loadMesh(encode(tetraObj), 'tetra.obj'));
  const off = eq.loadMesh(encode(tetraOff), 'tetra.off');
  expectTetra(off);
  assert.equal(off.info.format, 'off');
  assert.deepEqual(Array.from(off.positions.slice(3, 6)), [1, 0, 0]);
});

test('accepts an ArrayBuffer and sniffs the format without an extension', () => {
  const bytes = encode(tetraOff);
  const mesh = eq.loadMesh(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength), 'noext');
  expectTetra(mesh);
  assert.equal(mesh.info.format, 'off');
});

test('reads binary PLY and STL built in the test', () => {
  // Binary little-endian PLY: float coordinates, uchar count, int indices.
  const header = 'ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n' +
    'element face 4\nproperty list uchar int vertex_indices\nend_header\n';
  const pts = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1];
  const faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
  const h = encode(header);
  const buf = new ArrayBuffer(h.length + 4 * 12 + 4 * 13);
  new Uint8Array(buf).set(h);
  const dv = new DataView(buf);
  let o = h.length;
  for (const p of pts) { dv.setFloat32(o, p, true); o += 4; }
  for (const f of faces) { dv.setUint8(o, 3); o += 1; for (const i of f) { dv.setInt32(o, i, true); o += 4; } }
  expectTetra(eq.loadMesh(new Uint8Array(buf), 'tetra.ply'));

  // Binary STL: 4 facets, 12 corners welded into 4 vertices.
  const stl = new ArrayBuffer(84 + 50 * 4);
  const sv = new DataView(stl);
  sv.setUint32(80, 4, true);
  faces.forEach((f, k) => {
    let q = 84 + 50 * k + 12;
    for (const i of f) for (let c = 0; c < 3; ++c) { sv.setFloat32(q, pts[3 * i + c], true); q += 4; }
  });
  const mesh = eq.loadMesh(new Uint8Array(stl), 'tetra.stl');
  expectTetra(mesh);
  assert.equal(mesh.info.vertices_welded, 8);
});

test('the committed torus has genus 1', () => {
  const mesh = eq.loadMesh(readFileSync(path.join(dataDir, 'torus.obj')), 'torus.obj');
  assert.equal(mesh.report.genus, 1);
  assert.equal(mesh.report.faces, 48);
  assert.equal(mesh.info.polygons_triangulated, 24);
});

test('open and non-manifold meshes are reported, not rejected', () => {
  const disk = eq.loadMesh(encode('v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n'), 'tri.obj');
  assert.equal(disk.report.boundary_loops, 1);
  assert.equal(disk.report.closed, false);
  const bowtie = eq.loadMesh(encode('v 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\nf 1 2 3\nf 1 4 5\n'), 'bowtie.obj');
  assert.equal(bowtie.report.non_manifold_vertices, 1);
  assert.equal(bowtie.report.manifold, false);
});

test('every bad-file case is an EigenquadError with a code and a located message', () => {
  expectError(() => eq.loadMesh(new Uint8Array(0), 'empty.off'), 'empty');
  expectError(() => eq.loadMesh(encode('OFF\n3 1 0\n0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n0.0000 1.0000 0.0000\n3 0 1'), 't.off'), 'truncated');
  expectError(() => eq.loadMesh(encode('OFF\n4 4 0\n0 0 0\n1 0 0\n'), 'cut.off'), 'truncated', /line 4/);
  expectError(() => eq.loadMesh(encode('OFF\n400 400 0\n0 0 0\n1 0 0\n'), 'absurd.off'), 'badCount', /400 vertices/);
  expectError(() => eq.loadMesh(encode('OFF\n4 2000000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n'), 'h.off'), 'badCount', /2000000000/);
  expectError(() => eq.loadMesh(encode('v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n'), 'n.obj'), 'nonFiniteCoordinate', /line 3/);
  expectError(() => eq.loadMesh(encode('v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n'), 'i.obj'), 'indexOutOfRange', /line 4/);
  expectError(() => eq.loadMesh(encode('v 0 0 0\nv 1 0 0\nv 0 x 0\nf 1 2 3\n'), 'b.obj'), 'badNumber', /line 3/);
  expectError(() => eq.loadMesh(encode('v 0 0 0\nv 1 0 0\nf 1 2\n'), 'f.obj'), 'badFace', /line 3/);
  expectError(() => eq.loadMesh(encode('PLY garbage'), 'g.ply'), 'badHeader');
  const garbage = new Uint8Array(1000);
  let s = 12345;
  for (let i = 0; i < garbage.length; ++i) { s = (s * 1103515245 + 12345) >>> 0; garbage[i] = s >>> 24; }
  for (const name of ['g.obj', 'g.off', 'g.ply', 'g.stl', 'g.bin']) {
    assert.throws(() => eq.loadMesh(garbage, name), EigenquadError, name);
  }
});

test('the module stays usable after errors', () => {
  for (let i = 0; i < 50; ++i) {
    assert.throws(() => eq.loadMesh(encode('OFF\n1 1 0\n'), 'x.off'), EigenquadError);
  }
  expectTetra(eq.loadMesh(encode(tetraObj), 'tetra.obj'));
});

test('wrapper validates its arguments', async () => {
  assert.throws(() => eq.loadMesh('not bytes', 'a.obj'), TypeError);
  assert.throws(() => eq.loadMesh(encode(tetraObj), 42), TypeError);
  await assert.rejects(createEigenquad(null), TypeError);
});

test('returned arrays are copies that survive heap growth', () => {
  const first = eq.loadMesh(encode(tetraObj), 'tetra.obj');
  // Grow the heap with a large mesh, then check the first result is intact.
  const n = 200;
  let text = '';
  for (let j = 0; j <= n; ++j) for (let i = 0; i <= n; ++i) text += `v ${i} ${j} 0\n`;
  for (let j = 0; j < n; ++j) for (let i = 0; i < n; ++i) {
    const a = j * (n + 1) + i + 1;
    text += `f ${a} ${a + 1} ${a + n + 2}\nf ${a} ${a + n + 2} ${a + n + 1}\n`;
  }
  const big = eq.loadMesh(encode(text), 'grid.obj');
  assert.equal(big.report.faces, 2 * n * n);
  assert.equal(big.report.boundary_loops, 1);
  assert.deepEqual(Array.from(first.positions), [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]);
});

test('sampleMesh: the built-in torus, genus-2 surface and pillow are closed meshes of their genus; unknown names are errors', () => {
  for (const [name, genus] of [['torus', 1], ['genus2', 2], ['pillow', 0]]) {
    const sample = eq.sampleMesh(name);
    assert.equal(sample.name, `${name}.off`);
    assert.ok(sample.bytes instanceof Uint8Array);
    const mesh = eq.loadMesh(sample.bytes, sample.name);
    assert.equal(mesh.report.genus, genus, name);
    assert.equal(mesh.report.closed, true, name);
    assert.equal(mesh.report.components, 1, name);
  }
  expectError(() => eq.sampleMesh('cube'), 'invalidArgument', /unknown sample 'cube' \(known: torus, genus2, pillow\)/);
  assert.throws(() => eq.sampleMesh(3), TypeError);
});

test('a new instance leaves node\'s process-wide error handling alone, and dispose() ends its threads', async () => {
  const events = ['uncaughtException', 'unhandledRejection', 'exit'];
  const before = events.map((e) => process.listenerCount(e));
  const other = await loadEigenquad();
  assert.deepEqual(events.map((e) => process.listenerCount(e)), before, events.join(', '));
  other.dispose();
  other.dispose(); // again: nothing left to end
});

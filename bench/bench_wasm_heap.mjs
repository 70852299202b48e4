// WebAssembly heap the page's pipeline needs, per vertex: the twin of the browser's size check
// (wasm/eigenquad.js, estimateHeapBytes). Each case runs in a fresh module (the wasm heap
// grows but never shrinks, so its size after a stage is the peak up to that stage): a bumpy
// torus of about N vertices read from OFF bytes, then what the page asks for, the complex of
// eigenfield 12 (band solve around it) at the auto level and its quad mesh at d = 12 with 60
// relaxation steps. Prints one JSON line per case; never fails on size.
//   node bench/bench_wasm_heap.mjs [VERTICES...]     (default 50000 200000 500000)
// Needs build/wasm (or $EIGENQUAD_WASM_DIR).
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createEigenquad } from '../wasm/eigenquad.js';
import { toOff } from '../tests/wasm/meshes.mjs';
import { importFactory } from '../tests/wasm/helpers.mjs';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const wasmDir = path.resolve(root, process.env.EIGENQUAD_WASM_DIR ?? 'build/wasm');

/** A torus on an nu x nv grid (nu = 2 nv) with a deterministic bump, so no eigenvalue is repeated. */
function bumpyTorus(vertices) {
  const nv = Math.max(8, Math.round(Math.sqrt(vertices / 2)));
  const nu = 2 * nv;
  const positions = [];
  for (let i = 0; i < nu; ++i) {
    const u = (2 * Math.PI * i) / nu;
    for (let j = 0; j < nv; ++j) {
      const v = (2 * Math.PI * j) / nv;
      const r = 0.4 * (1 + 0.08 * Math.sin(3 * u + 1) * Math.cos(2 * v) + 0.05 * Math.cos(5 * u - 2 * v));
      const rho = 1 + r * Math.cos(v);
      positions.push(rho * Math.cos(u), rho * Math.sin(u), r * Math.sin(v));
    }
  }
  const id = (i, j) => ((i + nu) % nu) * nv + ((j + nv) % nv);
  const faces = [];
  for (let i = 0; i < nu; ++i)
    for (let j = 0; j < nv; ++j) faces.push(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1));
  return { positions, faces };
}

const heap = (eq) => eq.heapBytes();

async function runCase(n) {
  const factory = await importFactory(wasmDir);
  const eq = await createEigenquad(factory, { wasmBinary: readFileSync(path.join(wasmDir, 'eigenquad.wasm')) });
  const bytes = toOff(bumpyTorus(n));
  const out = { file_bytes: bytes.byteLength, heap_start: heap(eq) };
  const session = eq.createSession();
  const t0 = performance.now();
  const mesh = session.load(bytes, 'torus.off');
  out.vertices = mesh.report.vertices;
  out.heap_load = heap(eq);
  const complex = session.complex({ laplacian: 'cotan', band: 12 }, 12);
  out.heap_complex = heap(eq);
  const level = session.level({ auto: true }, { cellLabels: false });
  out.cells = level.cells;
  try {
    const quads = session.quadMesh({ level: level.steps, d: 12, relax: 60 });
    out.quads = quads.report.faces;
  } catch (error) {
    out.quad_error = `${error.code}: ${error.message}`;
  }
  out.heap_quads = heap(eq);
  out.seconds = Number(((performance.now() - t0) / 1000).toFixed(1));
  out.saddles = complex.raw.saddles;
  out.bytes_per_vertex = Math.round(out.heap_quads / out.vertices);
  session.delete();
  return out;
}

if (!existsSync(path.join(wasmDir, 'eigenquad.mjs'))) throw new Error(`${wasmDir}/eigenquad.mjs is missing: run "make wasm" first`);
const sizes = process.argv.slice(2).map(Number).filter((x) => x > 0);
for (const n of sizes.length ? sizes : [50000, 200000, 500000]) console.log(JSON.stringify(await runCase(n)));

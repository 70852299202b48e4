// Eigensolver benchmark of the WebAssembly build under node: the twin of eq_bench_eigs (same
// cases, same JSON keys, one object per line, medians over --runs), so the two can be put side
// by side. Never fails on time.
//   node bench/bench_wasm.mjs [--runs N] [--k 20,60,100] [--band 60] [--laplacian cotan] [--no-warmup] [MESH...]
// Without meshes: icospheres of 10k, 40k and 160k vertices (5, 6, 7 subdivisions, the same
// vertex order as the core's makeIcosphere), made here and read through an OFF file in memory.
// Each run loads the mesh into a fresh pipeline (a Session caches a repeated solve), so every
// run builds the operators (assembly_s, from the session's stage log) and solves from scratch.
// The module is warmed up first: V8 tiers the wasm code up during the first solves, which
// would otherwise be charged to the first case. Needs build/wasm (or $EIGENQUAD_WASM_DIR).
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createEigenquad } from '../wasm/eigenquad.js';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const wasmDir = process.env.EIGENQUAD_WASM_DIR ?? path.join(root, 'build/wasm');

function parseArgs(argv) {
  const o = { runs: 3, ks: [20, 60, 100], bands: [60], laplacian: 'cotan', warmup: true, files: [] };
  const list = (s) => s.split(',').filter((x) => x !== '').map(Number);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--runs' && i + 1 < argv.length) o.runs = Math.max(1, Number.parseInt(argv[++i], 10) || 1);
    else if (a === '--k' && i + 1 < argv.length) o.ks = list(argv[++i]);
    else if (a === '--band' && i + 1 < argv.length) o.bands = list(argv[++i]);
    else if (a === '--laplacian' && i + 1 < argv.length) o.laplacian = argv[++i];
    else if (a === '--no-warmup') o.warmup = false;
    else if (a.startsWith('--')) throw new Error(`unknown option ${a}`);
    else o.files.push(a);
  }
  return o;
}

/** Unit icosphere as OFF bytes: the icosahedron subdivided s times (as core/src/generate.cpp). */
function icosphereOff(s) {
  const t = (1 + Math.sqrt(5)) / 2;
  const base = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
    [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  const pos = [];
  for (const [x, y, z] of base) { const l = Math.hypot(x, y, z); pos.push(x / l, y / l, z / l); }
  let faces = [0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
    3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1];
  for (let k = 0; k < s; ++k) {
    const mids = new Map();
    const mid = (a, b) => {
      const key = a < b ? a * 0x200000 + b : b * 0x200000 + a;
      let v = mids.get(key);
      if (v === undefined) {
        const x = 0.5 * (pos[3 * a] + pos[3 * b]), y = 0.5 * (pos[3 * a + 1] + pos[3 * b + 1]), z = 0.5 * (pos[3 * a + 2] + pos[3 * b + 2]);
        const l = Math.hypot(x, y, z);
        v = pos.length / 3;
        pos.push(x / l, y / l, z / l);
        mids.set(key, v);
      }
      return v;
    };
    const next = [];
    for (let f = 0; f < faces.length; f += 3) {
      const a = faces[f], b = faces[f + 1], c = faces[f + 2];
      const ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.push(a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca);
    }
    faces = next;
  }
  const lines = [`OFF\n${pos.length / 3} ${faces.length / 3} 0`];
  for (let i = 0; i < pos.length; i += 3) lines.push(`${pos[i]} ${pos[i + 1]} ${pos[i + 2]}`);
  for (let f = 0; f < faces.length; f += 3) lines.push(`3 ${faces[f]} ${faces[f + 1]} ${faces[f + 2]}`);
  return new TextEncoder().encode(lines.join('\n') + '\n');
}

function median(v) {
  if (v.length === 0) return 0;
  const s = [...v].sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : 0.5 * (s[m - 1] + s[m]);
}

const fixed = (x, d = 4) => Number(x.toFixed(d));

/** One case: `runs` fresh solves of params on the mesh; prints one JSON line. */
function runCase(eq, name, bytes, fileName, laplacian, mode, kOrBand, runs) {
  const params = mode === 'band' ? { laplacian, band: kOrBand } : { laplacian, k: kOrBand };
  const assembly = [], fact = [], iter = [], total = [];
  let last, vertices = 0;
  for (let r = 0; r < runs; ++r) {
    const session = eq.createSession();
    try {
      vertices = session.load(bytes, fileName).report.vertices;
      session.clearLog();
      last = session.eigenbasis(params);
      assembly.push(session.log().find((e) => e.stage === 'operators')?.seconds ?? 0);
    } catch (error) {
      console.log(JSON.stringify({ input: name, mode, error: error.message, code: error.code }));
      return;
    } finally {
      session.delete();
    }
    fact.push(last.timings.factorization);
    iter.push(last.timings.iterations);
    total.push(last.timings.total);
  }
  console.log(JSON.stringify({
    input: name, vertices, laplacian, mode, [mode === 'band' ? 'band' : 'k']: kOrBand, runs,
    assembly_s: fixed(median(assembly)), factorization_s: fixed(median(fact)), iterations_s: fixed(median(iter)),
    solve_s: fixed(median(total)), total_s: fixed(median(assembly) + median(total)),
    factorizations: last.factorizations, operations: last.operations, ncv: last.ncv,
    max_residual: Number(last.maxResidual.toExponential(2)), first_index: last.firstIndex, count: last.values.length,
    engine: 'wasm',
  }));
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const glue = path.join(wasmDir, 'eigenquad.mjs');
  if (!existsSync(glue)) throw new Error(`${glue} is missing: run "make wasm" first`);
  const { default: factory } = await import(glue);
  const eq = await createEigenquad(factory, { wasmBinary: readFileSync(path.join(wasmDir, 'eigenquad.wasm')) });

  if (o.warmup) {
    // Shift-invert full and band solves on a 2.6k-vertex sphere run every hot loop once.
    const s = eq.createSession();
    s.load(icosphereOff(4), 'warmup.off');
    for (const params of [{ k: 60 }, { band: 60 }, { k: 20, laplacian: o.laplacian }]) s.eigenbasis(params);
    s.delete();
  }

  /** @type {[string, Uint8Array, string][]} */
  const inputs = o.files.length
    ? o.files.map((f) => [path.basename(f).split('.')[0], readFileSync(f), path.basename(f)])
    : [5, 6, 7].map((s) => [`icosphere${s}`, icosphereOff(s), `icosphere${s}.off`]);
  for (const [name, bytes, fileName] of inputs) {
    for (const k of o.ks) runCase(eq, name, bytes, fileName, o.laplacian, 'full', k, o.runs);
    for (const j of o.bands) runCase(eq, name, bytes, fileName, o.laplacian, 'band', j, o.runs);
  }
}

main().catch((error) => {
  console.error(error);
  process.exitCode = 1;
});

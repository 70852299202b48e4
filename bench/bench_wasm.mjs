// Eigensolver benchmark of the WebAssembly build under node: the twin of eq_bench_eigs (same
// cases, same JSON keys, one object per line, medians over --runs), so the two can be put side
// by side. Never fails on time.
//   node bench/bench_wasm.mjs [--runs N] [--k 20,60,100] [--band 60] [--laplacian cotan] [--threads 0|1|2] [--no-warmup] [MESH...]
// Without meshes: icospheres of 10k, 40k and 160k vertices (5, 6, 7 subdivisions, the same
// vertex order as the core's makeIcosphere), made here and read through an OFF file in memory.
// Each run loads the mesh into a fresh pipeline (a Session caches a repeated solve), so every
// run builds the operators (assembly_s, from the session's stage log) and solves from scratch.
// The module is warmed up first: V8 tiers the wasm code up during the first solves, which
// would otherwise be charged to the first case. Needs build/wasm (or $EIGENQUAD_WASM_DIR, e.g.
// build/wasm-threads, the build whose solver runs two threads; JSON keys build, threads).
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createEigenquad } from '../wasm/eigenquad.js';
import { icosphere, toOff } from '../tests/wasm/meshes.mjs';
import { importFactory } from '../tests/wasm/helpers.mjs';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const wasmDir = path.resolve(root, process.env.EIGENQUAD_WASM_DIR ?? 'build/wasm');

function parseArgs(argv) {
  const o = { runs: 3, ks: [20, 60, 100], bands: [60], laplacian: 'cotan', threads: 0, warmup: true, files: [] };
  const list = (s) => s.split(',').filter((x) => x !== '').map(Number);
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--runs' && i + 1 < argv.length) o.runs = Math.max(1, Number.parseInt(argv[++i], 10) || 1);
    else if (a === '--k' && i + 1 < argv.length) o.ks = list(argv[++i]);
    else if (a === '--band' && i + 1 < argv.length) o.bands = list(argv[++i]);
    else if (a === '--laplacian' && i + 1 < argv.length) o.laplacian = argv[++i];
    else if (a === '--threads' && i + 1 < argv.length) o.threads = Number.parseInt(argv[++i], 10);
    else if (a === '--no-warmup') o.warmup = false;
    else if (a.startsWith('--')) throw new Error(`unknown option ${a}`);
    else o.files.push(a);
  }
  return o;
}

/** Unit icosphere as OFF bytes (tests/wasm/meshes.mjs). */
const icosphereOff = (s) => toOff(icosphere(s));

function median(v) {
  if (v.length === 0) return 0;
  const s = [...v].sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : 0.5 * (s[m - 1] + s[m]);
}

const fixed = (x, d = 4) => Number(x.toFixed(d));

/** One case: `runs` fresh solves of params on the mesh; prints one JSON line. */
function runCase(eq, name, bytes, fileName, laplacian, threads, mode, kOrBand, runs) {
  const params = mode === 'band' ? { laplacian, threads, band: kOrBand } : { laplacian, threads, k: kOrBand };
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
    engine: 'wasm', build: path.basename(wasmDir), threads: last.threads,
  }));
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const factory = await importFactory(wasmDir);
  const eq = await createEigenquad(factory, { wasmBinary: readFileSync(path.join(wasmDir, 'eigenquad.wasm')) });

  if (o.warmup) {
    // Shift-invert full and band solves on a 2.6k-vertex sphere run every hot loop once.
    const s = eq.createSession();
    s.load(icosphereOff(4), 'warmup.off');
    for (const params of [{ k: 60 }, { band: 60 }, { k: 20, laplacian: o.laplacian }]) s.eigenbasis({ ...params, threads: o.threads });
    s.delete();
  }

  /** @type {[string, Uint8Array, string][]} */
  const inputs = o.files.length
    ? o.files.map((f) => [path.basename(f).split('.')[0], readFileSync(f), path.basename(f)])
    : [5, 6, 7].map((s) => [`icosphere${s}`, icosphereOff(s), `icosphere${s}.off`]);
  for (const [name, bytes, fileName] of inputs) {
    for (const k of o.ks) runCase(eq, name, bytes, fileName, o.laplacian, o.threads, 'full', k, o.runs);
    for (const j of o.bands) runCase(eq, name, bytes, fileName, o.laplacian, o.threads, 'band', j, o.runs);
  }
}

main().catch((error) => {
  console.error(error);
  process.exitCode = 1;
});

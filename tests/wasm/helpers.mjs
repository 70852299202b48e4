// Loads the real WASM build (build/wasm) under node through the public JS wrapper.
import { readFileSync, existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import assert from 'node:assert/strict';
import { createEigenquad, EigenquadError } from '../../wasm/eigenquad.js';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const wasmDir = path.resolve(root, process.env.EIGENQUAD_WASM_DIR ?? 'build/wasm');
export const dataDir = path.join(root, 'tests/data');

/** Whether the build in `dir` is the one with threads (it has a pthread worker script). */
export const isThreadedBuild = (dir = wasmDir) => existsSync(path.join(path.resolve(dir), 'eigenquad.worker.js'));

/**
 * The module factory of the build in `dir` (build/wasm, or build/wasm-threads, whose pthread
 * glue of Emscripten 3.1.6 reads `__dirname` and `require` even as an ES module: given here).
 */
export async function importFactory(dir = wasmDir) {
  dir = path.resolve(dir);
  const glue = path.join(dir, 'eigenquad.mjs');
  if (!existsSync(glue)) throw new Error(`${glue} is missing: run "make wasm" first`);
  const threaded = isThreadedBuild(dir);
  if (threaded) {
    globalThis.__dirname ??= dir;
    globalThis.require ??= createRequire(glue);
  }
  const factory = (await import(glue)).default;
  if (!threaded) return factory;
  // Its pool of pthread workers (node worker_threads) would keep the process alive after the
  // last test: unref them (a running thread is always joined by the call that started it).
  return async (options) => {
    const module = await factory(options);
    for (const worker of module.PThread.unusedWorkers) worker.unref();
    return module;
  };
}

export async function loadEigenquad(dir = wasmDir) {
  const factory = await importFactory(dir);
  return createEigenquad(factory, { wasmBinary: readFileSync(path.resolve(dir, 'eigenquad.wasm')) });
}

export const encode = (text) => new TextEncoder().encode(text);

/** Asserts that fn throws an EigenquadError with this code (and message fragment). */
export function expectError(fn, code, fragment) {
  assert.throws(fn, (e) => {
    assert.ok(e instanceof EigenquadError, `expected EigenquadError, got ${e}`);
    assert.equal(e.code, code, e.message);
    if (fragment) assert.match(e.message, fragment);
    return true;
  });
}

/** Runs fn on a session of `eq` with `off` loaded (if given), deleted afterwards. */
export function withSession(eq, off, name, fn) {
  const session = eq.createSession();
  try {
    if (off) session.load(off, name);
    return fn(session);
  } finally {
    session.delete();
  }
}

/** The stage names of a session's log. */
export const stages = (session) => session.log().map((e) => e.stage);

/**
 * Whether quad index arrays a and b hold the same quads in the same places, each with the same
 * vertices in the same cyclic order (the diagonal alignment may start a quad at another corner).
 */
export function sameQuadsUpToRotation(a, b) {
  if (a.length !== b.length) return false;
  for (let f = 0; f < a.length; f += 4) {
    let same = false;
    for (let k = 0; k < 4 && !same; ++k)
      same = a[f + k] === b[f] && a[f + (k + 1) % 4] === b[f + 1] && a[f + (k + 2) % 4] === b[f + 2] && a[f + (k + 3) % 4] === b[f + 3];
    if (!same) return false;
  }
  return true;
}

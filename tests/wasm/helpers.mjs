// Loads the real WASM build (build/wasm) under node through the public JS wrapper.
import { readFileSync, existsSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import assert from 'node:assert/strict';
import { createEigenquad, EigenquadError } from '../../wasm/eigenquad.js';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const wasmDir = process.env.EIGENQUAD_WASM_DIR ?? path.join(root, 'build/wasm');
export const dataDir = path.join(root, 'tests/data');

export async function loadEigenquad() {
  const glue = path.join(wasmDir, 'eigenquad.mjs');
  if (!existsSync(glue)) throw new Error(`${glue} is missing: run "make wasm" first`);
  const { default: factory } = await import(glue);
  return createEigenquad(factory, { wasmBinary: readFileSync(path.join(wasmDir, 'eigenquad.wasm')) });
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

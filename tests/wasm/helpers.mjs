// Loads the real WASM build (build/wasm) under node through the public JS wrapper.
import { readFileSync, existsSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import { createEigenquad } from '../../wasm/eigenquad.js';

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

// Vite build of the web app (web/) into web/dist/.
//
// The WebAssembly module is not part of web/: the CMake/Emscripten build writes it to
// build/wasm/ and the app imports it through the alias 'eigenquad-wasm'. Set
// EIGENQUAD_WASM_DIR to point the alias elsewhere (another build folder, or a mock module
// while the real one is being rebuilt). The build with threads (build/wasm-threads, alias
// 'eigenquad-wasm-threads', EIGENQUAD_WASM_THREADS_DIR) must exist too: `make wasm` makes both.
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import path from 'node:path';
import { defineConfig } from 'vite';

const repoRoot = path.dirname(fileURLToPath(import.meta.url));
const wasmDir = path.resolve(repoRoot, process.env.EIGENQUAD_WASM_DIR ?? 'build/wasm');
// The build with threads (preset wasm-threads), loaded instead where the page is
// cross-origin isolated.
const wasmThreadsDir = path.resolve(repoRoot, process.env.EIGENQUAD_WASM_THREADS_DIR ?? 'build/wasm-threads');
// Shared memory (the threads' SharedArrayBuffer) needs a cross-origin-isolated page.
const isolation = { 'Cross-Origin-Opener-Policy': 'same-origin', 'Cross-Origin-Embedder-Policy': 'require-corp' };

// The dev server transforms the JavaScript it serves (it prepends an import of its client):
// the pthread worker script (a classic worker) and the glue it imports must reach the browser
// as they are, like the files the build copies.
function rawThreadedModule() {
  const prefix = `/@fs${wasmThreadsDir}/`;
  return {
    name: 'eigenquad-raw-threaded-module',
    configureServer(server) {
      server.middlewares.use((req, res, next) => {
        // only the runtime's own fetches (no query); '?url' imports of them stay Vite's
        if (!req.url || req.url.includes('?')) return next();
        const url = decodeURIComponent(req.url);
        if (!url.startsWith(prefix) || !/^eigenquad\.(mjs|worker\.js)$/.test(url.slice(prefix.length))) return next();
        fs.readFile(path.join(wasmThreadsDir, url.slice(prefix.length)), (error, data) => {
          if (error) return next();
          res.writeHead(200, { 'Content-Type': 'text/javascript', 'Cache-Control': 'no-cache', ...isolation });
          res.end(data);
        });
      });
    },
  };
}

export default defineConfig({
  plugins: [rawThreadedModule()],
  root: path.join(repoRoot, 'web'),
  // Relative asset URLs, so web/dist works from any path (a static server, a sub-folder).
  base: './',
  resolve: {
    alias: { 'eigenquad-wasm-threads': wasmThreadsDir, 'eigenquad-wasm': wasmDir },
  },
  worker: {
    // wasm/worker.js is a module worker; its chunks must stay ES modules.
    format: 'es',
  },
  build: {
    outDir: path.join(repoRoot, 'web/dist'),
    emptyOutDir: true,
    target: 'es2022',
    // The .wasm must always be a file of its own (fetched and streamed by the worker),
    // never a data: URI, however small a test build makes it; so must the threaded build's
    // glue and pthread worker script (a worker from a data: URI has an opaque origin and
    // could not import the glue).
    assetsInlineLimit: (file) => (/\.(wasm|mjs)$|\.worker\.js$/.test(file) ? false : undefined),
    // three.js alone is about 570 kB minified; warn only beyond that.
    chunkSizeWarningLimit: 800,
  },
  optimizeDeps: {
    // bunny (CommonJS) is imported only dynamically; pre-bundle it up front so the dev
    // server does not discover it late and reload.
    include: ['bunny'],
  },
  server: {
    // The worker (wasm/) and the module (build/wasm/) live outside the Vite root.
    fs: { allow: [repoRoot, wasmDir, wasmThreadsDir] },
    headers: isolation,
  },
  preview: { headers: isolation },
});

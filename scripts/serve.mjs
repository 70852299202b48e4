#!/usr/bin/env node
// A static file server for the built web app (web/dist), on 127.0.0.1 only.
//
//   node scripts/serve.mjs [--port N]      (or PORT=N; default 8377)
//
// Tests import startServer({ root, port: 0 }) to get a free port.
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
export const DEFAULT_ROOT = path.join(repoRoot, 'web/dist');
export const DEFAULT_PORT = 8377;
const HOST = '127.0.0.1';

const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.map': 'application/json; charset=utf-8',
  '.wasm': 'application/wasm',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.jpeg': 'image/jpeg',
  '.gif': 'image/gif',
  '.webp': 'image/webp',
  '.ico': 'image/x-icon',
  '.txt': 'text/plain; charset=utf-8',
  '.woff': 'font/woff',
  '.woff2': 'font/woff2',
  '.obj': 'text/plain; charset=utf-8',
  '.off': 'text/plain; charset=utf-8',
  '.ply': 'application/octet-stream',
  '.stl': 'application/octet-stream',
};

/**
 * Maps a request path to a file under root, or null if it would leave root.
 * @param {string} root  absolute, real path
 * @param {string} urlPath  the request's path, still percent-encoded
 */
function resolveInside(root, urlPath) {
  let decoded;
  try {
    decoded = decodeURIComponent(urlPath);
  } catch {
    return null;
  }
  if (decoded.includes('\0')) return null;
  const file = path.resolve(root, '.' + path.posix.normalize('/' + decoded));
  return file === root || file.startsWith(root + path.sep) ? file : null;
}

function send(res, status, text) {
  res.writeHead(status, { 'Content-Type': 'text/plain; charset=utf-8', 'Content-Length': Buffer.byteLength(text) });
  res.end(text);
}

/** @param {string} root */
function handler(root) {
  return async (req, res) => {
    try {
      if (req.method !== 'GET' && req.method !== 'HEAD') {
        res.setHeader('Allow', 'GET, HEAD');
        send(res, 405, 'Method not allowed\n');
        return;
      }
      const urlPath = new URL(req.url ?? '/', 'http://localhost').pathname;
      let file = resolveInside(root, urlPath);
      if (!file) {
        send(res, 400, 'Bad path\n');
        return;
      }
      let stat = await fs.promises.stat(file).catch(() => null);
      if (stat?.isDirectory()) {
        file = path.join(file, 'index.html');
        stat = await fs.promises.stat(file).catch(() => null);
      }
      if (!stat?.isFile()) {
        send(res, 404, 'Not found\n');
        return;
      }
      // A symbolic link must not lead out of root either.
      const real = await fs.promises.realpath(file);
      if (real !== root && !real.startsWith(root + path.sep)) {
        send(res, 404, 'Not found\n');
        return;
      }
      res.writeHead(200, {
        'Content-Type': MIME[path.extname(file).toLowerCase()] ?? 'application/octet-stream',
        'Content-Length': stat.size,
        'Cache-Control': 'no-cache',
        'X-Content-Type-Options': 'nosniff',
        // Cross-origin isolation: the page may then use shared memory, which the WebAssembly
        // build with threads needs (wasm/worker.js falls back to the one without elsewhere).
        'Cross-Origin-Opener-Policy': 'same-origin',
        'Cross-Origin-Embedder-Policy': 'require-corp',
      });
      if (req.method === 'HEAD') {
        res.end();
        return;
      }
      const stream = fs.createReadStream(real);
      stream.on('error', () => res.destroy());
      stream.pipe(res);
    } catch (error) {
      if (!res.headersSent) send(res, 500, `Internal error: ${error.message}\n`);
      else res.destroy();
    }
  };
}

/**
 * Serves root on 127.0.0.1.
 * @param {{root?: string, port?: number}} [options]  port 0 picks a free port
 * @returns {Promise<{url: string, port: number, close: () => Promise<void>}>}
 * @throws if root/index.html does not exist (the app is not built) or the port is taken
 */
export async function startServer({ root = DEFAULT_ROOT, port = DEFAULT_PORT } = {}) {
  const absRoot = path.resolve(root);
  if (!fs.existsSync(path.join(absRoot, 'index.html'))) {
    throw new Error(`${path.join(absRoot, 'index.html')} does not exist: build the web app first (make web, or npx vite build)`);
  }
  const realRoot = fs.realpathSync(absRoot);
  const server = http.createServer(handler(realRoot));
  // Without this a kept-alive connection (a browser's) holds close() open.
  const sockets = new Set();
  server.on('connection', (socket) => {
    sockets.add(socket);
    socket.on('close', () => sockets.delete(socket));
  });
  await new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(port, HOST, () => {
      server.off('error', reject);
      resolve();
    });
  });
  const actualPort = /** @type {import('node:net').AddressInfo} */ (server.address()).port;
  return {
    url: `http://${HOST}:${actualPort}/`,
    port: actualPort,
    close: () =>
      new Promise((resolve) => {
        for (const socket of sockets) socket.destroy();
        server.close(() => resolve());
      }),
  };
}

function parsePort(argv) {
  const i = argv.indexOf('--port');
  const flag = argv.find((a) => a.startsWith('--port='))?.slice('--port='.length) ?? (i >= 0 ? argv[i + 1] : undefined);
  const text = flag ?? process.env.PORT ?? String(DEFAULT_PORT);
  const port = Number(text);
  if (!Number.isInteger(port) || port < 0 || port > 65535) {
    throw new Error(`invalid port '${text}': give an integer from 0 to 65535`);
  }
  return port;
}

const isMain = process.argv[1] && import.meta.url === pathToFileURL(path.resolve(process.argv[1])).href;
if (isMain) {
  try {
    const { url } = await startServer({ port: parsePort(process.argv.slice(2)) });
    console.log(`Serving at ${url}`);
  } catch (error) {
    console.error(`serve: ${error.message}`);
    process.exit(1);
  }
}

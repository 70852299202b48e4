/**
 * eigenquad worker: runs the WebAssembly core off the main thread (a module worker).
 *
 * The page talks to the core only through these messages. Every request carries an `id`
 * chosen by the page, and the one reply to it carries the same id. Two messages have no id:
 * 'ready' (sent once, when the module is loaded) and 'fatal' (sent instead of 'ready' when
 * the module cannot be loaded; requests then get 'error' replies with code 'wasmUnavailable').
 * Array buffers are transferred, never copied: the sender's copy is detached.
 *
 * @typedef {object} LoadRequest  Read and analyse a mesh file; the format comes from `name`'s extension.
 * @property {number} id
 * @property {'load'} type
 * @property {string} name          file name, e.g. "bunny.obj"
 * @property {ArrayBuffer} bytes    the file's contents (transferred)
 *
 * @typedef {LoadRequest} WorkerRequest
 *
 * @typedef {object} ReadyMessage
 * @property {'ready'} type
 * @property {string} version       the core's version string
 *
 * @typedef {object} FatalMessage
 * @property {'fatal'} type
 * @property {string} message       why the module could not be loaded
 *
 * @typedef {object} MeshReply
 * @property {number} id
 * @property {'mesh'} type
 * @property {Float64Array} positions  #V*3 vertex positions, x y z per vertex (buffer transferred)
 * @property {Uint32Array} indices     #F*3 triangle vertex indices, counter-clockwise (buffer transferred)
 * @property {object} report           the core's mesh report (snake_case keys, see wasm/eigenquad.js)
 * @property {object} info             reader facts: format, polygons_read, polygons_triangulated, vertices_welded
 * @property {number} ms               time spent in the core, milliseconds
 *
 * @typedef {object} ErrorReply
 * @property {number} id
 * @property {'error'} type
 * @property {string} code     the core's error code ("indexOutOfRange", ...) or a worker code:
 *                             "invalidRequest", "unknownRequest", "wasmUnavailable", "internal"
 * @property {string} message  one sentence for a person
 *
 * @typedef {ReadyMessage | FatalMessage | MeshReply | ErrorReply} WorkerMessage
 */
import createModule from 'eigenquad-wasm/eigenquad.mjs';
import wasmUrl from 'eigenquad-wasm/eigenquad.wasm?url';
import { createEigenquad, EigenquadError } from './eigenquad.js';

/** @param {WorkerMessage} message @param {Transferable[]} [transfer] */
function post(message, transfer = []) {
  self.postMessage(message, transfer);
}

function errorMessage(error) {
  if (error instanceof Error) return error.message || error.name;
  return String(error);
}

function instantiate() {
  return createEigenquad(createModule, {
    locateFile: (name) => (name.endsWith('.wasm') ? wasmUrl : name),
  });
}

// The current instance. After an unexpected failure (a wasm trap leaves the instance in an
// unknown state) it is replaced by a fresh one before the next request runs.
let instance = instantiate();

instance.then(
  (eq) => post({ type: 'ready', version: String(eq.version) }),
  (error) => {
    console.error('eigenquad worker: could not load the WebAssembly module', error);
    post({ type: 'fatal', message: `Could not load the WebAssembly module: ${errorMessage(error)}` });
  },
);

/**
 * A typed array that owns its whole buffer, so transferring the buffer moves exactly this
 * data (and never, say, the wasm heap a view might sit on).
 * @template {Float64Array | Uint32Array} T @param {T} array @returns {T}
 */
function ownBuffer(array) {
  const whole = array.byteOffset === 0 && array.byteLength === array.buffer.byteLength;
  return whole && array.buffer instanceof ArrayBuffer ? array : array.slice();
}

/** @param {LoadRequest} request */
async function handleLoad(request) {
  const { id, name, bytes } = request;
  if (typeof name !== 'string' || !(bytes instanceof ArrayBuffer)) {
    post({ id, type: 'error', code: 'invalidRequest', message: "A 'load' request needs a file name and an ArrayBuffer of bytes." });
    return;
  }
  let eq;
  try {
    eq = await instance;
  } catch (error) {
    post({ id, type: 'error', code: 'wasmUnavailable', message: `The WebAssembly module is not available: ${errorMessage(error)}` });
    return;
  }
  const start = performance.now();
  const result = eq.loadMesh(new Uint8Array(bytes), name);
  const ms = performance.now() - start;
  const positions = ownBuffer(result.positions);
  const indices = ownBuffer(result.indices);
  post(
    { id, type: 'mesh', positions, indices, report: result.report, info: result.info, ms },
    [positions.buffer, indices.buffer],
  );
}

/** @param {MessageEvent<WorkerRequest>} event */
async function handleMessage(event) {
  const request = event.data;
  const id = request && typeof request === 'object' ? request.id : undefined;
  try {
    switch (request?.type) {
      case 'load':
        await handleLoad(request);
        break;
      default:
        post({ id, type: 'error', code: 'unknownRequest', message: `The worker does not know the request type '${request?.type}'.` });
    }
  } catch (error) {
    if (error instanceof EigenquadError) {
      post({ id, type: 'error', code: error.code, message: error.message });
      return;
    }
    // Not the core's orderly error: a bug or a trap. Report it, and start a fresh instance.
    console.error('eigenquad worker: unexpected failure', error);
    post({ id, type: 'error', code: 'internal', message: `Internal error in the worker: ${errorMessage(error)}` });
    instance = instantiate();
    instance.catch(() => {}); // the next request reports it
  }
}

self.addEventListener('message', (event) => {
  handleMessage(event).catch((error) => console.error('eigenquad worker: could not reply', error));
});

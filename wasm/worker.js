/**
 * eigenquad worker: runs the WebAssembly core off the main thread (a module worker).
 *
 * The page talks to the core only through these messages. Every request carries an `id`
 * chosen by the page, and the one reply to it carries the same id. Two messages have no id:
 * 'ready' (sent once, when the module is loaded) and 'fatal' (sent instead of 'ready' when
 * the module cannot be loaded; requests then get 'error' replies with code 'wasmUnavailable').
 * Array buffers are transferred, never copied: the sender's copy is detached.
 *
 * Cancelling. Every request runs synchronously in the wasm core, so no message can interrupt
 * it: to cancel, the page terminates this worker (web/src/worker-client.js, cancel()), which
 * rejects its pending requests with code 'cancelled'. It then starts a new worker and sends it
 * a 'load' with the current mesh's bytes again (the page keeps a copy of every file it loads,
 * since 'load' transfers them); the new worker's session holds only that mesh: no eigenbasis,
 * complex or quad mesh, so 'level' and 'quadMesh' answer 'invalidArgument' until a 'complex'
 * request. The page does not re-run the pipeline by itself (that could be the very solve just
 * cancelled): the user presses Compute or picks another eigenfield. A worker that dies (an
 * 'error' event, or 'fatal') is replaced the same way, and the page shows why.
 *
 * @typedef {object} LoadRequest  Read and analyse a mesh file; the format comes from `name`'s extension.
 * @property {number} id
 * @property {'load'} type
 * @property {string} name          file name, e.g. "bunny.obj"
 * @property {ArrayBuffer} bytes    the file's contents (transferred)
 * @property {number} [maxVertices]   refuse a file of more vertices ('tooLarge'; default 50M)
 * @property {number} [maxHeapBytes]  refuse a mesh whose pipeline would need more heap than this
 *   ('tooLarge', before anything is computed; default: the 4 GB the heap can grow to). The
 *   refused mesh does not replace the session's mesh.
 *
 * Out of memory. A request can still run the heap out (the estimate behind maxHeapBytes is
 * measured, not a guarantee): the core's bad_alloc comes back as "out of memory while ..." or,
 * worse, the module aborts ("Aborted(OOM)"). Either way the worker replies 'error' with code
 * 'outOfMemory' and closes itself: the instance then holds a heap grown to 4 GB that it never
 * gives back (or is dead), and only the end of the worker frees it. The page's client (web/src/worker-client.js) treats that reply as
 * the worker's death: it is replaced and gets the shown mesh again, as after a crash.
 *
 * Test hooks (tests/e2e only; never sent by the page): {type: 'enableTestHooks'} (no reply)
 * makes the worker accept {id, type: 'testExhaustMemory'}, which allocates until the heap
 * cannot grow (a real out-of-memory, answered as above). Without it that request is unknown.
 *
 * @typedef {object} EigenbasisRequest  Eigenpairs of the loaded mesh. The worker keeps one session
 *   (see wasm/eigenquad.js): the same params again are answered from it (cached: true), a new k
 *   re-solves without rebuilding the operators. While solving, 'progress' messages with this
 *   request's id come before the reply. The worker is busy until the solve ends: a page that
 *   wants to stop it early terminates the worker (the page's Cancel button does: see
 *   'Cancelling' above).
 * @property {number} id
 * @property {'eigenbasis'} type
 * @property {import('./eigenquad.js').EigenParams} [params]  {laplacian, k, band, bandWidth, tolerance}, all optional
 *
 * @typedef {object} EigenfieldRequest  One eigenfield of the last computed eigenbasis.
 * @property {number} id
 * @property {'eigenfield'} type
 * @property {number} index          spectrum index, within the eigenbasis' firstIndex .. firstIndex + values.length - 1
 *
 * @typedef {object} ComplexRequest  The Morse-Smale complex of eigenfield `field` of the eigenbasis
 *   of `params`, with its whole persistence hierarchy, cached by (params, field). Solves the
 *   eigenbasis first when it is not the session's current one ('progress' messages as for
 *   'eigenbasis'). Needs a closed, oriented, one-component mesh (else 'notClosed', ...).
 * @property {number} id
 * @property {'complex'} type
 * @property {import('./eigenquad.js').EigenParams} [params]  as for 'eigenbasis'
 * @property {number} field          spectrum index of the eigenfield, within the eigenbasis
 *
 * @typedef {object} LevelRequest  One level of the last complex's hierarchy: milliseconds, no
 *   eigensolve and no extraction (the stage log gains exactly one 'level' entry). Before any
 *   'complex' reply, or after a 'load' or an 'eigenbasis' with new params: 'invalidArgument'.
 * @property {number} id
 * @property {'level'} type
 * @property {import('./eigenquad.js').LevelSpec} spec  exactly one of {steps}, {persistence}, {cells}, {auto: true}
 * @property {boolean} [cellLabels]  false: the reply has no cellOfTriangle (2.4 MB at 100k faces; the
 *                                   page asks for it only while it colours by cells)
 *
 * @typedef {object} QuadMeshRequest  The quad mesh of a level of the last complex's hierarchy
 *   (optimize -> parameterize -> resample, cached: the same level with a new d logs only
 *   'resample'; relax, subdivide and the quality report run every time). Before any 'complex'
 *   reply, or after a 'load' or an 'eigenbasis' with new params: 'invalidArgument'. An
 *   optimization that fails on this complex ("cannot be separated", ...) is an 'error' reply
 *   with the core's code; the session and its complex stay usable.
 * @property {number} id
 * @property {'quadMesh'} type
 * @property {import('./eigenquad.js').QuadMeshSpec} spec  {level, d, relax, orthogonalize, subdivide, fixExtraordinary, snap, fit}; d is required
 *
 * @typedef {object} ParameterizationRequest  The unit-square map of each base cell of a level (the
 *   one behind its quad mesh: after a 'quadMesh' of that level nothing is recomputed). Errors as
 *   for 'quadMesh'.
 * @property {number} id
 * @property {'parameterization'} type
 * @property {import('./eigenquad.js').ParameterizationSpec} [spec]  {level}; absent: the auto level
 *
 * Its reply: {id, type: 'parameterization', ...ParameterizationResult (see wasm/eigenquad.js;
 * buffers transferred), ms}.
 *
 * @typedef {object} LogRequest  The session's stage log (what was computed, how long it took).
 * @property {number} id
 * @property {'log'} type
 * @property {boolean} [clear]       empty the log after reading it
 *
 * @typedef {LoadRequest | EigenbasisRequest | EigenfieldRequest | ComplexRequest | LevelRequest | QuadMeshRequest | ParameterizationRequest | LogRequest} WorkerRequest
 *
 * @typedef {object} ReadyMessage
 * @property {'ready'} type
 * @property {string} version       the core's version string
 * @property {1 | 2} threads        the eigensolver's threads: 2 with the build with threads (a
 *                                  cross-origin-isolated page) on a machine of two or more cores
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
 * @typedef {object} ProgressMessage  sent during an eigenbasis, complex or quadMesh request (at most about
 *   every 50 ms, and at each change of phase); not a reply: the request stays pending. Phases: the
 *   eigensolver's "factorization" and "iterations", then the stage starting: "complex" (complex);
 *   "optimize", "parameterize", "resample", "relax", "snap", "orthogonalize", "diagonals", "fit", "subdivide", "quality" (quadMesh)
 * @property {number} id               the request's id
 * @property {'progress'} type
 * @property {string} phase            "factorization" | "iterations"
 * @property {number} operations       triangular solves so far
 * @property {number} seconds          since the solve started
 *
 * @typedef {object} EigenbasisReply  the session's EigenbasisResult (see wasm/eigenquad.js) plus ms
 * @property {number} id
 * @property {'eigenbasis'} type
 * @property {boolean} cached          true if nothing was recomputed
 * @property {'full' | 'band'} mode
 * @property {string} laplacian
 * @property {number} firstIndex       spectrum index of values[0]
 * @property {Float64Array} values     eigenvalues, ascending (buffer transferred)
 * @property {Float64Array} residuals  per pair (buffer transferred)
 * @property {number} maxResidual
 * @property {{factorization: number, iterations: number, residuals: number, total: number}} timings  seconds, of the solve that made the result
 * @property {number} shift
 * @property {number} ncv
 * @property {number} factorizations
 * @property {number} iterations
 * @property {number} operations
 * @property {boolean} dense
 * @property {{area: number, edges: number, negativeWeightsBefore: number, negativeWeightsAfter: number, flips: number}} operator
 * @property {number} ms               time spent in the core for this request, milliseconds
 *
 * @typedef {object} EigenfieldReply
 * @property {number} id
 * @property {'eigenfield'} type
 * @property {number} index            spectrum index
 * @property {number} value            its eigenvalue
 * @property {Float64Array} field      #V values, M-orthonormal (buffer transferred)
 *
 * @typedef {object} ComplexReply  the session's ComplexResult (see wasm/eigenquad.js) plus ms; every
 *   typed array's buffer is transferred. Draw subdivision.triangles once per complex and colour
 *   them by a level's cellOfTriangle.
 * @property {number} id
 * @property {'complex'} type
 * @property {boolean} cached          true if nothing was recomputed
 * @property {number} index            the eigenfield's spectrum index
 * @property {{minima: number, saddles: number, maxima: number, cells: number, splitSaddles: number, multiSaddles: number}} raw
 * @property {number} eulerCharacteristic
 * @property {number} valueMin
 * @property {number} valueMax
 * @property {Float64Array} field      #V values of the eigenfield
 * @property {{vertex: Int32Array, type: Int8Array, node: Int32Array, value: Float64Array, positions: Float64Array, multiplicity: Int8Array}} criticalPoints
 *                                     type 0 min, 1 saddle, 2 max; positions #crit*3; multiplicity >= 2:
 *                                     a piece of a split multi-saddle (see wasm/eigenquad.js)
 * @property {Float64Array} positions  the same array as criticalPoints.positions
 * @property {number} steps            length of the hierarchy: levels are 0..steps
 * @property {{saddle: Int32Array, extremum: Int32Array, survivor: Int32Array, type: Int8Array, persistence: Float64Array, effectivePersistence: Float64Array}} pairs
 *                                     the cancellations in order (raw critical indices); effectivePersistence non-decreasing
 * @property {{positions: Float32Array, triangles: Uint32Array, vertices: number, edges: number, faces: number}} subdivision
 *                                     barycentric subdivision: #nodes*3 positions, 6F*3 sub-triangle corners
 * @property {number} ms
 *
 * @typedef {object} LevelReply  the session's LevelResult (see wasm/eigenquad.js) plus ms; buffers transferred
 * @property {number} id
 * @property {'level'} type
 * @property {number} steps            cancellations applied
 * @property {number} threshold        persistence fraction of the level (0 for no step)
 * @property {number} smallestRemaining  effective persistence of the next step (1 when none)
 * @property {number} minima
 * @property {number} saddles
 * @property {number} maxima
 * @property {number} cells            2 x saddles
 * @property {number} splitSaddles     surviving saddles of multiplicity >= 2
 * @property {Int32Array} survivors    surviving raw critical indices
 * @property {{kind: Int8Array, saddle: Int32Array, extremum: Int32Array, offsets: Int32Array, points: Float32Array}} arcs
 *                                     kind 0 descending, 1 ascending; arc i is points[3*offsets[i] .. 3*offsets[i+1])
 * @property {Int32Array} cellCorners  #cells*4: minimum, maximum, saddle 0, saddle 1
 * @property {Int32Array} [cellOfTriangle]  per sub-triangle (all -1 when there is no saddle); absent for cellLabels: false
 * @property {number} ms
 *
 * @typedef {object} QuadMeshReply  the session's QuadMeshResult (see wasm/eigenquad.js) plus ms; buffers transferred
 * @property {number} id
 * @property {'quadMesh'} type
 * @property {Float64Array} positions  #V*3
 * @property {Int32Array} quads        #F*4 quad corners, counter-clockwise
 * @property {Int8Array} vertexKind    0 interior, 1 arc, 2 saddle, 3 min, 4 max, -1 added by subdivision
 * @property {Int32Array} faceCell     per quad: its base cell
 * @property {object} report           the quality report: the CLI's `remesh --report` keys (faces,
 *                                     pure_quad, closed, manifold, oriented, genus, irregular_vertices,
 *                                     ..., hausdorff, cells, d, field, timings)
 * @property {{kind: Int8Array, offsets: Int32Array, points: Float32Array, lengths: Float32Array}} arcs  the optimized base complex's arcs
 * @property {import('./eigenquad.js').BaseStages} stages  the arcs before rerouting and after sliver merging, the merged saddles
 * @property {number} ms
 *
 * A 'sample' request {id, name: 'torus' | 'genus2' | 'pillow'} is answered by {id, type: 'sample', name
 * (a file name), bytes (ArrayBuffer of OFF text, transferred)}: load it with a 'load' request.
 *
 * @typedef {object} ComponentsQuadMeshRequest  a mesh of several closed components: each remeshed
 *                                     on its own (target search) and merged; no complex is kept
 * @property {number} id
 * @property {'componentsQuadMesh'} type
 * @property {{targetQuads?: number, relax?: number}} [spec]
 *
 * Its reply: {id, type: 'componentsQuadMesh', positions: Float64Array, quads: Int32Array,
 * report (the quality report plus `components`, one entry per component), ms}.
 *
 * @typedef {object} LogReply
 * @property {number} id
 * @property {'log'} type
 * @property {{stage: string, seconds: number, detail: string}[]} entries  oldest first
 *
 * @typedef {object} ErrorReply
 * @property {number} id
 * @property {'error'} type
 * @property {string} code     the core's error code ("indexOutOfRange", ...) or a worker code:
 *                             "invalidRequest", "unknownRequest", "wasmUnavailable", "internal"
 * @property {string} message  one sentence for a person
 *
 * @typedef {ReadyMessage | FatalMessage | MeshReply | ProgressMessage | EigenbasisReply | EigenfieldReply | ComplexReply | LevelReply | QuadMeshReply | LogReply | ErrorReply} WorkerMessage
 */
import createModule from 'eigenquad-wasm/eigenquad.mjs';
import wasmUrl from 'eigenquad-wasm/eigenquad.wasm?url';
// The build with threads (build/wasm-threads), as files of their own: its glue is imported at
// run time, and its pthread worker imports the same glue again by URL.
import threadedGlueUrl from 'eigenquad-wasm-threads/eigenquad.mjs?url';
import threadedWasmUrl from 'eigenquad-wasm-threads/eigenquad.wasm?url';
import threadedWorkerUrl from 'eigenquad-wasm-threads/eigenquad.worker.js?url';
import { createEigenquad, EigenquadError, isOutOfMemory } from './eigenquad.js';

/** @param {WorkerMessage} message @param {Transferable[]} [transfer] */
function post(message, transfer = []) {
  self.postMessage(message, transfer);
}

function errorMessage(error) {
  if (error instanceof Error) return error.message || error.name;
  return String(error);
}

/**
 * The build with threads, where it can run: its shared memory needs a cross-origin-isolated
 * page (scripts/serve.mjs sends the COOP/COEP headers), and the page may ask for one thread
 * (the worker's name ends in ':single-thread', see web/src/main.js).
 */
const wantThreads = self.crossOriginIsolated === true && !self.name.endsWith(':single-thread');

/** How long the build with threads may take to load before the worker gives up on it. */
const THREADED_LOAD_MS = 30_000;

/**
 * The build with threads. Emscripten's module promise resolves once its pool worker has
 * loaded, and never rejects when that worker fails (a missing or broken eigenquad.worker.js,
 * a host that serves it without the isolation headers): an error of the pool worker, an
 * uncaught error while loading, or the time limit rejects here instead, after ending the
 * pool worker.
 */
async function instantiateThreaded() {
  const glue = new URL(threadedGlueUrl, self.location.href).href;
  const { default: factory } = await import(/* @vite-ignore */ glue);
  const files = { '.wasm': threadedWasmUrl, '.worker.js': threadedWorkerUrl };
  /** @type {any} */
  let module;  // the options object, which the glue makes its Module
  /** @type {Worker[]} */
  let poolWorkers = [];
  let fail = (/** @type {unknown} */ _error) => {};
  const failed = new Promise((_, reject) => { fail = reject; });
  const onError = (/** @type {ErrorEvent} */ event) => {
    event.preventDefault?.();
    fail(new Error(`the build with threads failed to load: ${event.message ?? 'its pthread worker reported an error'}`));
  };
  self.addEventListener('error', onError);
  const timer = setTimeout(() => fail(new Error(`the build with threads did not load in ${THREADED_LOAD_MS / 1000} s`)), THREADED_LOAD_MS);
  try {
    const loading = createEigenquad((/** @type {object} */ options) => {
      module = options;
      const promise = factory(options);
      poolWorkers = [...(module.PThread?.unusedWorkers ?? [])];
      for (const worker of poolWorkers) worker.addEventListener('error', onError);
      return promise;
    }, {
      locateFile: (name) => {
        const ext = Object.keys(files).find((e) => name.endsWith(e));
        return ext ? new URL(files[ext], self.location.href).href : name;
      },
      mainScriptUrlOrBlob: glue,
    });
    return await Promise.race([loading, failed]);
  } catch (error) {
    module?.PThread?.terminateAllThreads();
    throw error;
  } finally {
    // Loaded or given up: later errors of the threads are the instance's own (a crash).
    clearTimeout(timer);
    self.removeEventListener('error', onError);
    for (const worker of poolWorkers) worker.removeEventListener('error', onError);
  }
}

/** The module and the worker's one session (the mesh and its stage results live there). */
async function instantiate() {
  let eq;
  let threads = false;
  if (wantThreads) {
    try {
      eq = await instantiateThreaded();
      threads = true;
    } catch (error) {
      // A browser without WebAssembly threads: the build without them still works.
      console.warn('eigenquad worker: the build with threads did not load; using the one without', error);
    }
  }
  eq ??= await createEigenquad(createModule, {
    locateFile: (name) => (name.endsWith('.wasm') ? wasmUrl : name),
  });
  return { eq, threads, session: eq.createSession() };
}

// The current instance. After an unexpected failure (a wasm trap leaves the instance in an
// unknown state) it is replaced by a fresh one before the next request runs; its session
// starts empty, so the page must send 'load' again.
let instance = instantiate();

instance.then(
  ({ eq, threads }) =>
    post({ type: 'ready', version: String(eq.version), threads: threads && navigator.hardwareConcurrency >= 2 ? 2 : 1 }),
  (error) => {
    console.error('eigenquad worker: could not load the WebAssembly module', error);
    post({ type: 'fatal', message: `Could not load the WebAssembly module: ${errorMessage(error)}` });
  },
);

/**
 * A typed array that owns its whole buffer, so transferring the buffer moves exactly this
 * data (and never, say, the wasm heap a view might sit on).
 * @template {ArrayBufferView & {slice(): any}} T @param {T} array @returns {T}
 */
function ownBuffer(array) {
  const whole = array.byteOffset === 0 && array.byteLength === array.buffer.byteLength;
  return whole && array.buffer instanceof ArrayBuffer ? array : array.slice();
}

/**
 * The loaded instance, or undefined after replying 'wasmUnavailable' to request `id`.
 * @param {number} id
 */
async function ready(id) {
  try {
    return await instance;
  } catch (error) {
    post({ id, type: 'error', code: 'wasmUnavailable', message: `The WebAssembly module is not available: ${errorMessage(error)}` });
    return undefined;
  }
}

/** @param {number} id @param {string} message */
function invalidRequest(id, message) {
  post({ id, type: 'error', code: 'invalidRequest', message });
}

/** @param {{id: number, name: string}} request  a built-in sample: 'torus', 'genus2' or 'pillow' */
async function handleSample(request) {
  const { id, name } = request;
  const ctx = await ready(id);
  if (!ctx) return;
  const sample = ctx.eq.sampleMesh(name);
  const bytes = sample.bytes.buffer;
  post({ id, type: 'sample', name: sample.name, bytes }, [bytes]);
}

/** @param {LoadRequest} request */
async function handleLoad(request) {
  const { id, name, bytes } = request;
  if (typeof name !== 'string' || !(bytes instanceof ArrayBuffer)) {
    invalidRequest(id, "A 'load' request needs a file name and an ArrayBuffer of bytes.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  /** @type {import('./eigenquad.js').LoadLimits} */
  const limits = {};
  if (request.maxVertices !== undefined) limits.maxVertices = request.maxVertices;
  if (request.maxHeapBytes !== undefined) limits.maxHeapBytes = request.maxHeapBytes;
  const start = performance.now();
  const result = ctx.session.load(new Uint8Array(bytes), name, limits);
  const ms = performance.now() - start;
  const positions = ownBuffer(result.positions);
  const indices = ownBuffer(result.indices);
  post(
    { id, type: 'mesh', positions, indices, report: result.report, info: result.info, ms },
    [positions.buffer, indices.buffer],
  );
}

// Progress messages are throttled: the core calls back every 8 triangular solves, which on a
// small mesh is far more often than a page can use.
const PROGRESS_INTERVAL_MS = 50;

/**
 * A progress callback posting throttled 'progress' messages for request `id`.
 * @param {number} id
 */
function progressPoster(id) {
  let lastPost = -Infinity;
  let lastPhase = '';
  /** @param {import('./eigenquad.js').SolverProgress} p */
  return (p) => {
    const now = performance.now();
    if (p.phase !== lastPhase || now - lastPost >= PROGRESS_INTERVAL_MS) {
      lastPost = now;
      lastPhase = p.phase;
      post({ id, type: 'progress', phase: p.phase, operations: p.operations, seconds: p.seconds });
    }
    return true;
  };
}

/** @param {EigenbasisRequest} request */
async function handleEigenbasis(request) {
  const { id, params } = request;
  if (params !== undefined && (params === null || typeof params !== 'object')) {
    invalidRequest(id, "An 'eigenbasis' request's params must be an object such as {k: 20}.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  const onProgress = progressPoster(id);
  const start = performance.now();
  const result = ctx.session.eigenbasis(params, onProgress);
  const ms = performance.now() - start;
  const values = ownBuffer(result.values);
  const residuals = ownBuffer(result.residuals);
  post({ ...result, values, residuals, id, type: 'eigenbasis', ms }, [values.buffer, residuals.buffer]);
}

/** @param {EigenfieldRequest} request */
async function handleEigenfield(request) {
  const { id, index } = request;
  if (typeof index !== 'number') {
    invalidRequest(id, "An 'eigenfield' request needs a numeric spectrum index.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  const result = ctx.session.eigenfield(index);
  const field = ownBuffer(result.field);
  post({ id, type: 'eigenfield', index: result.index, value: result.value, field }, [field.buffer]);
}

/**
 * Replaces every typed array in `obj` (one level of nesting into plain objects) by one owning
 * its buffer, and collects the buffers to transfer.
 * @param {Record<string, any>} obj @param {Transferable[]} transfer
 */
function ownAll(obj, transfer) {
  /** @type {Record<string, any>} */
  const out = {};
  for (const [key, value] of Object.entries(obj)) {
    if (ArrayBuffer.isView(value)) {
      const own = ownBuffer(/** @type {any} */ (value));
      if (!transfer.includes(own.buffer)) transfer.push(own.buffer);
      out[key] = own;
    } else if (value && typeof value === 'object' && !Array.isArray(value)) {
      out[key] = ownAll(value, transfer);
    } else {
      out[key] = value;
    }
  }
  return out;
}

/** @param {ComplexRequest} request */
async function handleComplex(request) {
  const { id, params, field } = request;
  if (params !== undefined && (params === null || typeof params !== 'object')) {
    invalidRequest(id, "A 'complex' request's params must be an object such as {k: 20}.");
    return;
  }
  if (typeof field !== 'number') {
    invalidRequest(id, "A 'complex' request needs a numeric eigenfield index 'field'.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  const onProgress = progressPoster(id);
  const start = performance.now();
  const result = ctx.session.complex(params, field, onProgress);
  const ms = performance.now() - start;
  /** @type {Transferable[]} */
  const transfer = [];
  const body = ownAll(result, transfer);
  body.positions = body.criticalPoints.positions; // one array, sent once
  post(/** @type {ComplexReply} */ ({ ...body, id, type: 'complex', ms }), transfer);
}

/** @param {LevelRequest} request */
async function handleLevel(request) {
  const { id, spec } = request;
  if (spec === null || typeof spec !== 'object') {
    invalidRequest(id, "A 'level' request needs a spec such as {steps: 3}, {persistence: 0.01}, {cells: 40} or {auto: true}.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  const start = performance.now();
  const result = ctx.session.level(spec, { cellLabels: request.cellLabels !== false });
  const ms = performance.now() - start;
  /** @type {Transferable[]} */
  const transfer = [];
  const body = ownAll(result, transfer);
  post(/** @type {LevelReply} */ ({ ...body, id, type: 'level', ms }), transfer);
}

/** @param {QuadMeshRequest} request */
async function handleQuadMesh(request) {
  const { id, spec } = request;
  if (spec === null || typeof spec !== 'object') {
    invalidRequest(id, "A 'quadMesh' request needs a spec such as {level: 2, d: 12, relax: 10}.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  const onProgress = progressPoster(id);
  const start = performance.now();
  const result = ctx.session.quadMesh(spec, onProgress);
  const ms = performance.now() - start;
  /** @type {Transferable[]} */
  const transfer = [];
  const { report, ...arrays } = result;
  const body = ownAll(arrays, transfer);
  post(/** @type {QuadMeshReply} */ ({ ...body, report, id, type: 'quadMesh', ms }), transfer);
}

/** @param {ParameterizationRequest} request */
async function handleParameterization(request) {
  const { id, spec } = request;
  if (spec !== undefined && (spec === null || typeof spec !== 'object')) {
    invalidRequest(id, "A 'parameterization' request's spec must be an object such as {level: 2}.");
    return;
  }
  const ctx = await ready(id);
  if (!ctx) return;
  const start = performance.now();
  const result = ctx.session.parameterization(spec ?? {});
  const ms = performance.now() - start;
  /** @type {Transferable[]} */
  const transfer = [];
  const body = ownAll(result, transfer);
  post({ ...body, id, type: 'parameterization', ms }, transfer);
}

/** @param {ComponentsQuadMeshRequest} request */
async function handleComponentsQuadMesh(request) {
  const { id, spec } = request;
  const ctx = await ready(id);
  if (!ctx) return;
  const start = performance.now();
  const result = ctx.session.componentsQuadMesh(spec ?? {});
  const ms = performance.now() - start;
  /** @type {Transferable[]} */
  const transfer = [];
  const { report, ...arrays } = result;
  const body = ownAll(arrays, transfer);
  post({ ...body, report, id, type: 'componentsQuadMesh', ms }, transfer);
}

/** @param {LogRequest} request */
async function handleLog(request) {
  const { id, clear } = request;
  const ctx = await ready(id);
  if (!ctx) return;
  const entries = ctx.session.log();
  if (clear === true) ctx.session.clearLog();
  post({ id, type: 'log', entries });
}

// TEST HOOKS: off unless the page's client sends 'enableTestHooks' (tests/e2e open the page
// with ?testHooks=1; see web/src/worker-client.js).
let testHooks = false;

/** TEST HOOK. @param {{id: number}} request */
async function handleTestExhaustMemory(request) {
  const ctx = await ready(request.id);
  if (!ctx) return;
  ctx.eq.exhaustMemoryForTest(); // aborts the module: handleMessage reports it
}

/** What a request was doing, for the out-of-memory message. */
const ACTIVITY = {
  load: 'reading the mesh',
  eigenbasis: 'computing the eigenbasis',
  eigenfield: 'copying the eigenfield',
  complex: 'computing the Morse–Smale complex',
  level: 'computing a level of the complex',
  quadMesh: 'computing the quad mesh',
  parameterization: 'computing the parameterization',
  componentsQuadMesh: 'quadrangulating the components',
  testExhaustMemory: 'allocating for the out-of-memory test',
};

const gb = (bytes) => `${(bytes / 2 ** 30).toFixed(1)} GB`;

/**
 * The module ran out of heap and aborted: say so, and end this worker (see 'Out of memory').
 * @param {number | undefined} id @param {string} type
 */
async function reportOutOfMemory(id, type) {
  const ctx = await instance.catch(() => undefined);
  const heap = ctx ? ` (the WebAssembly heap had grown to ${gb(ctx.eq.heapBytes())} of at most ${gb(ctx.eq.heapMaxBytes)})` : '';
  post({
    id,
    type: 'error',
    code: 'outOfMemory',
    message: `Out of memory while ${ACTIVITY[type] ?? type}${heap}; the worker was stopped. A mesh this large needs the eigenquad CLI.`,
  });
  self.close();
}

/** @param {MessageEvent<WorkerRequest>} event */
async function handleMessage(event) {
  const request = event.data;
  const id = request && typeof request === 'object' ? request.id : undefined;
  try {
    switch (request?.type) {
      case 'enableTestHooks':
        testHooks = true;
        break;
      case 'testExhaustMemory':
        if (!testHooks) {
          post({ id, type: 'error', code: 'unknownRequest', message: "The worker does not know the request type 'testExhaustMemory'." });
          break;
        }
        await handleTestExhaustMemory(request);
        break;
      case 'load':
        await handleLoad(request);
        break;
      case 'eigenbasis':
        await handleEigenbasis(request);
        break;
      case 'eigenfield':
        await handleEigenfield(request);
        break;
      case 'complex':
        await handleComplex(request);
        break;
      case 'level':
        await handleLevel(request);
        break;
      case 'quadMesh':
        await handleQuadMesh(request);
        break;
      case 'parameterization':
        await handleParameterization(request);
        break;
      case 'sample':
        await handleSample(request);
        break;
      case 'componentsQuadMesh':
        await handleComponentsQuadMesh(request);
        break;
      case 'log':
        await handleLog(request);
        break;
      default:
        post({ id, type: 'error', code: 'unknownRequest', message: `The worker does not know the request type '${request?.type}'.` });
    }
  } catch (error) {
    if (isOutOfMemory(error)) {
      console.warn('eigenquad worker: out of memory', error);
      await reportOutOfMemory(id, request?.type);
      return;
    }
    if (error instanceof EigenquadError) {
      post({ id, type: 'error', code: error.code, message: error.message });
      return;
    }
    if (error instanceof TypeError) {
      // The wrapper's argument checks (a parameter of the wrong type): the instance is fine.
      post({ id, type: 'error', code: 'invalidRequest', message: error.message });
      return;
    }
    // Not the core's orderly error: a bug or a trap. Report it, and start a fresh instance.
    console.error('eigenquad worker: unexpected failure', error);
    post({ id, type: 'error', code: 'internal', message: `Internal error in the worker: ${errorMessage(error)}` });
    const old = instance;
    instance = instantiate();
    instance.catch(() => {}); // the next request reports it
    old.then(({ eq }) => eq.dispose(), () => {}); // its pthread worker holds the old heap
  }
}

self.addEventListener('message', (event) => {
  handleMessage(event).catch((error) => console.error('eigenquad worker: could not reply', error));
});

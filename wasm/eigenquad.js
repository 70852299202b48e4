// @ts-check
/**
 * eigenquad.js: the JavaScript API over the Embind module (build/wasm/eigenquad.mjs).
 *
 * It validates arguments, turns the core's error statuses into EigenquadError (with the
 * core's code and sentence), parses JSON reports and returns plain typed arrays that are
 * copies, safe to keep and to transfer.
 *
 *   import createEigenquadModule from 'eigenquad-wasm/eigenquad.mjs';
 *   const eq = await createEigenquad(createEigenquadModule, { wasmBinary });
 *   const mesh = eq.loadMesh(bytes, 'bunny.obj');            // stateless: read + report
 *
 *   const session = eq.createSession();                     // keeps stage results in the wasm heap
 *   session.load(bytes, 'bunny.obj');
 *   const basis = session.eigenbasis({ k: 60 }, (p) => true); // again with the same params: cached
 *   const { field } = session.eigenfield(12);               // #V values of eigenfield 12
 *   session.delete();                                       // frees the C++ object
 */

/** Error raised for any failure reported by the core. */
export class EigenquadError extends Error {
  /**
   * @param {string} code  lowerCamel error code, e.g. "indexOutOfRange" (see core/include/eigenquad/result.hpp)
   * @param {string} message  the core's sentence: what was wrong and where
   */
  constructor(code, message) {
    super(message);
    this.name = 'EigenquadError';
    /** @type {string} */
    this.code = code;
  }
}

/**
 * @typedef {object} MeshReport  see README "Mesh report" for every key
 * @property {number} vertices
 * @property {number} faces
 * @property {number} edges
 * @property {number} components
 * @property {number} boundary_loops
 * @property {number} euler_characteristic
 * @property {number} genus
 * @property {boolean} closed
 * @property {boolean} manifold
 * @property {boolean} oriented
 * @property {number} non_manifold_edges
 * @property {number} non_manifold_vertices
 * @property {number} degenerate_faces
 * @property {number[]} bbox_min
 * @property {number[]} bbox_max
 */

/**
 * @typedef {object} ReadInfo
 * @property {string} format  "obj" | "off" | "ply" | "stl"
 * @property {number} polygons_read
 * @property {number} polygons_triangulated
 * @property {number} vertices_welded
 */

/**
 * @typedef {object} LoadedMesh
 * @property {Float64Array} positions  #V*3, xyz interleaved
 * @property {Uint32Array} indices     #F*3 triangle corners, counter-clockwise
 * @property {MeshReport} report
 * @property {ReadInfo} info
 */

/**
 * @typedef {'cotan' | 'intrinsic' | 'plain' | 'graph'} LaplacianName
 *   see core/include/eigenquad/operators.hpp: cotangent weights as they are, after intrinsic
 *   Delaunay flips, cotangent with M = I (the paper's form), or the combinatorial graph Laplacian
 */

/**
 * @typedef {object} EigenParams  every key is optional; the defaults are the core's EigenParams
 * @property {LaplacianName} [laplacian]  default 'cotan'
 * @property {number} [k]          full mode: spectrum indices 0..k-1; integer, 1 <= k < #V (default 20)
 * @property {number} [band]       >= 0: band mode, a window of eigenpairs around this index
 *                                 (k is then ignored); -1 or absent: full mode
 * @property {number} [bandWidth]  band mode: eigenpairs per window, integer >= 1 (default 12)
 * @property {number} [tolerance]  Spectra's relative tolerance on Ritz values, in (0, 1) (default 1e-10)
 */

/**
 * @typedef {object} SolverProgress  what the progress callback receives (about every 8 solves)
 * @property {'factorization' | 'iterations'} phase
 * @property {number} operations   triangular solves so far
 * @property {number} seconds      since the solve started
 */

/**
 * @callback ProgressCallback
 * @param {SolverProgress} progress
 * @returns {boolean | void}  false cancels the solve (EigenquadError 'cancelled'); anything else continues
 */

/**
 * @typedef {object} OperatorInfo  facts about the L and M the eigenbasis was computed from
 * @property {number} area                   surface area (sum of M)
 * @property {number} edges                  undirected edges of the (intrinsic) triangulation
 * @property {number} negativeWeightsBefore  negative cotangent weights on the input triangulation
 * @property {number} negativeWeightsAfter   ... on the triangulation L was built from
 * @property {number} flips                  intrinsic edge flips performed
 */

/**
 * @typedef {object} EigenbasisResult
 * @property {boolean} cached        true if the session returned its stored result (nothing was solved)
 * @property {LaplacianName} laplacian
 * @property {'full' | 'band'} mode
 * @property {number} firstIndex     spectrum index of values[0] (0 in full mode)
 * @property {Float64Array} values   eigenvalues, ascending; values[i] has spectrum index firstIndex + i
 * @property {Float64Array} residuals  ||L x - lambda M x|| / (||L||_1 ||x||) per pair
 * @property {number} maxResidual
 * @property {{factorization: number, iterations: number, residuals: number, total: number}} timings  seconds
 * @property {number} shift          the (last) sigma of shift-invert
 * @property {number} ncv            Krylov subspace size (last window)
 * @property {number} factorizations
 * @property {number} iterations     Lanczos restarts
 * @property {number} operations     triangular solves
 * @property {boolean} dense         solved by the dense path (small meshes)
 * @property {OperatorInfo} operator
 */

/**
 * @typedef {object} Eigenfield
 * @property {number} index          spectrum index
 * @property {number} value          its eigenvalue
 * @property {Float64Array} field    #V values, one per vertex, M-orthonormal (x^T M x = 1)
 */

/**
 * @typedef {object} StageLogEntry
 * @property {string} stage    "mesh", "operators", "eigenbasis", ...
 * @property {number} seconds
 * @property {string} detail   the stage's parameters, in words
 */

/**
 * @typedef {object} Session
 * @property {(bytes: Uint8Array | ArrayBuffer, fileName: string) => LoadedMesh} load
 *   reads a mesh file (as loadMesh) and makes it the session's mesh: every stage result
 *   becomes stale. A failed load keeps the previous mesh.
 * @property {(params?: EigenParams, onProgress?: ProgressCallback) => EigenbasisResult} eigenbasis
 *   the eigenbasis of the session's mesh; recomputes only what changed parameters make stale
 * @property {(index: number) => Eigenfield} eigenfield
 *   one eigenfield of the last computed eigenbasis (copied out of the wasm heap)
 * @property {() => StageLogEntry[]} log   every stage computation since the last clearLog()
 * @property {() => void} clearLog
 * @property {() => void} delete   frees the C++ object; the session is unusable afterwards
 */

/**
 * @typedef {object} ModuleOptions
 * @property {Uint8Array | ArrayBuffer} [wasmBinary]  the .wasm bytes (required under node)
 * @property {(path: string, prefix: string) => string} [locateFile]  where the browser fetches the .wasm
 */

const MAX_FILE_BYTES = 2 ** 31 - 1;

/**
 * @param {any} result  what a binding returned: {ok:true, ...} or {ok:false, code, message}
 * @returns {any}
 */
function unwrap(result) {
  if (!result || typeof result !== 'object') throw new EigenquadError('internal', 'the module returned no result');
  if (!result.ok) throw new EigenquadError(String(result.code), String(result.message));
  return result;
}

/** @param {unknown} bytes @param {unknown} fileName @param {string} what @returns {Uint8Array} */
function checkFile(bytes, fileName, what) {
  if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
  if (!(bytes instanceof Uint8Array)) throw new TypeError(`${what}: bytes must be a Uint8Array or ArrayBuffer`);
  if (typeof fileName !== 'string') throw new TypeError(`${what}: fileName must be a string`);
  if (bytes.byteLength > MAX_FILE_BYTES) throw new EigenquadError('tooLarge', `the file has ${bytes.byteLength} bytes; at most ${MAX_FILE_BYTES} can be read`);
  return bytes;
}

/** @param {any} r  a successful load reply @returns {LoadedMesh} */
function loadedMesh(r) {
  /** @type {Int32Array} */
  const idx = r.indices;
  return {
    positions: r.positions,
    indices: new Uint32Array(idx.buffer, idx.byteOffset, idx.length),
    report: JSON.parse(r.report),
    info: r.info,
  };
}

const LAPLACIANS = ['cotan', 'intrinsic', 'plain', 'graph'];
const EIGEN_KEYS = ['laplacian', 'k', 'band', 'bandWidth', 'tolerance'];
const INT32_MAX = 2 ** 31 - 1;

/**
 * @param {unknown} value @param {string} key @param {number} min
 */
function checkInteger(value, key, min) {
  if (typeof value !== 'number') throw new TypeError(`eigenbasis: '${key}' must be a number, got ${typeof value}`);
  if (!Number.isInteger(value)) throw new EigenquadError('invalidArgument', `eigenbasis parameter '${key}' must be an integer, got ${value}`);
  if (value < min || value > INT32_MAX) throw new EigenquadError('invalidArgument', `eigenbasis parameter '${key}' must be in ${min}..${INT32_MAX}, got ${value}`);
}

/**
 * Checks what the page or worker passes; the mesh-dependent ranges (k < #V) are the core's.
 * @param {unknown} params @returns {EigenParams}
 */
function checkEigenParams(params) {
  if (params === undefined || params === null) return {};
  if (typeof params !== 'object' || Array.isArray(params)) throw new TypeError(`eigenbasis: params must be an object, got ${Array.isArray(params) ? 'an array' : typeof params}`);
  const p = /** @type {Record<string, unknown>} */ (params);
  for (const key of Object.keys(p)) {
    if (!EIGEN_KEYS.includes(key)) throw new EigenquadError('invalidArgument', `unknown eigenbasis parameter '${key}' (known: ${EIGEN_KEYS.join(', ')})`);
  }
  /** @type {EigenParams} */
  const out = {};
  if (p.laplacian !== undefined) {
    if (typeof p.laplacian !== 'string') throw new TypeError(`eigenbasis: 'laplacian' must be a string, got ${typeof p.laplacian}`);
    if (!LAPLACIANS.includes(p.laplacian)) throw new EigenquadError('invalidArgument', `unknown Laplacian '${p.laplacian}' (use ${LAPLACIANS.join(', ')})`);
    out.laplacian = /** @type {LaplacianName} */ (p.laplacian);
  }
  if (p.k !== undefined) { checkInteger(p.k, 'k', 1); out.k = /** @type {number} */ (p.k); }
  if (p.band !== undefined) { checkInteger(p.band, 'band', -1); out.band = /** @type {number} */ (p.band); }
  if (p.bandWidth !== undefined) { checkInteger(p.bandWidth, 'bandWidth', 1); out.bandWidth = /** @type {number} */ (p.bandWidth); }
  if (p.tolerance !== undefined) {
    if (typeof p.tolerance !== 'number') throw new TypeError(`eigenbasis: 'tolerance' must be a number, got ${typeof p.tolerance}`);
    if (!(p.tolerance > 0 && p.tolerance < 1)) throw new EigenquadError('invalidArgument', `eigenbasis parameter 'tolerance' must be in (0, 1), got ${p.tolerance}`);
    out.tolerance = p.tolerance;
  }
  return out;
}

/**
 * Wraps a session of the Embind module.
 * @param {any} native  a module.Session
 * @returns {Session}
 */
function wrapSession(native) {
  let alive = true;
  const check = (/** @type {string} */ what) => {
    if (!alive) throw new EigenquadError('invalidArgument', `${what}: the session was deleted`);
  };
  return {
    load(bytes, fileName) {
      check('load');
      const b = checkFile(bytes, fileName, 'load');
      return loadedMesh(unwrap(native.load(b, fileName)));
    },

    eigenbasis(params, onProgress) {
      check('eigenbasis');
      const p = checkEigenParams(params);
      if (onProgress !== undefined && typeof onProgress !== 'function') throw new TypeError('eigenbasis: onProgress must be a function');
      // The callback runs inside the solve: an exception thrown by it must not unwind through
      // the wasm frames. It cancels the solve instead, and is rethrown here.
      /** @type {{error: unknown} | null} */
      let thrown = null;
      const progress = onProgress && ((/** @type {SolverProgress} */ info) => {
        try {
          return onProgress(info) !== false;
        } catch (error) {
          thrown = { error };
          return false;
        }
      });
      const r = native.eigenbasis(p, progress);
      if (thrown) throw /** @type {{error: unknown}} */ (thrown).error;
      unwrap(r);
      delete r.ok;
      return r;
    },

    eigenfield(index) {
      check('eigenfield');
      if (typeof index !== 'number') throw new TypeError(`eigenfield: index must be a number, got ${typeof index}`);
      if (!Number.isInteger(index) || index < 0) throw new EigenquadError('invalidArgument', `eigenfield: index must be an integer >= 0, got ${index}`);
      const r = unwrap(native.eigenfield(index));
      return { index: r.index, value: r.value, field: r.field };
    },

    log() {
      check('log');
      const entries = native.log();
      if (!Array.isArray(entries)) unwrap(entries); // {ok:false, ...}
      return entries;
    },

    clearLog() {
      check('clearLog');
      native.clearLog();
    },

    delete() {
      if (!alive) return;
      alive = false;
      native.delete();
    },
  };
}

/**
 * Instantiates the module and returns the API.
 * @param {(opts: object) => Promise<any>} moduleFactory  default export of eigenquad.mjs
 * @param {ModuleOptions} [options]
 */
export async function createEigenquad(moduleFactory, options = {}) {
  if (typeof moduleFactory !== 'function') throw new TypeError('createEigenquad: moduleFactory must be the default export of eigenquad.mjs');
  /** @type {Record<string, unknown>} */
  const opts = {};
  if (options.wasmBinary) opts.wasmBinary = options.wasmBinary;
  if (options.locateFile) opts.locateFile = options.locateFile;
  const module = await moduleFactory(opts);

  return {
    /** @type {string} */
    version: module.version(),

    /**
     * Reads a mesh file (format from the file name's extension, or sniffed from the content)
     * and reports on it. Throws EigenquadError for bad files.
     * @param {Uint8Array | ArrayBuffer} bytes
     * @param {string} fileName
     * @returns {LoadedMesh}
     */
    loadMesh(bytes, fileName) {
      const b = checkFile(bytes, fileName, 'loadMesh');
      return loadedMesh(unwrap(module.loadMesh(b, fileName)));
    },

    /**
     * A new session: one pipeline whose stage results stay in the wasm heap. Call delete()
     * when done (the C++ object is not garbage collected).
     * @returns {Session}
     */
    createSession() {
      return wrapSession(new module.Session());
    },
  };
}

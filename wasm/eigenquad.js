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
 *   const mesh = eq.loadMesh(bytes, 'bunny.obj');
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
      if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
      if (!(bytes instanceof Uint8Array)) throw new TypeError('loadMesh: bytes must be a Uint8Array or ArrayBuffer');
      if (typeof fileName !== 'string') throw new TypeError('loadMesh: fileName must be a string');
      if (bytes.byteLength > MAX_FILE_BYTES) throw new EigenquadError('tooLarge', `the file has ${bytes.byteLength} bytes; at most ${MAX_FILE_BYTES} can be read`);
      const r = unwrap(module.loadMesh(bytes, fileName));
      /** @type {Int32Array} */
      const idx = r.indices;
      return {
        positions: r.positions,
        indices: new Uint32Array(idx.buffer, idx.byteOffset, idx.length),
        report: JSON.parse(r.report),
        info: r.info,
      };
    },
  };
}

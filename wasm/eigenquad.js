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
 *   const msc = session.complex({ k: 60 }, 12);             // Morse-Smale complex + hierarchy
 *   const lvl = session.level({ auto: true });              // or {steps}, {persistence}, {cells}
 *   const quads = session.quadMesh({ level: lvl.steps, d: 12, relax: 10 }); // a new d: only 'resample'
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
 * @property {number} [bandWidth]  band mode: eigenpairs per window, integer >= 1 (default 8)
 * @property {number} [tolerance]  Spectra's relative tolerance on Ritz values, in (0, 1) (default 1e-10)
 * @property {number} [threads]    solver threads: 0 (default) two where the build has threads
 *                                 (build/wasm-threads) and the machine two cores, else 1; 1; 2
 */

/**
 * @typedef {object} SolverProgress  what the progress callback receives: from the eigensolver
 *   (about every 8 solves: 'factorization', 'iterations'), and once when each later stage starts
 *   (complex(): 'complex'; quadMesh(): 'optimize', 'parameterize', 'resample', 'relax',
 *   'snap' (when asked for), 'diagonals', 'fit' (when asked for), 'subdivide', 'quality';
 *   operations 0 for those)
 * @property {string} phase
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
 * @property {number} threads        solver threads that ran (1 in the build without threads)
 * @property {OperatorInfo} operator
 */

/**
 * @typedef {object} Eigenfield
 * @property {number} index          spectrum index
 * @property {number} value          its eigenvalue
 * @property {Float64Array} field    #V values, one per vertex, M-orthonormal (x^T M x = 1)
 */

/**
 * @typedef {object} CriticalPoints  the raw complex's critical points, index i of every array
 *   being critical point i (minima, then saddles, then maxima)
 * @property {Int32Array} vertex       the mesh vertex whose lower star holds it
 * @property {Int8Array} type          0 minimum, 1 saddle, 2 maximum
 * @property {Int32Array} node         its node in the barycentric subdivision
 * @property {Float64Array} value      field value at `vertex`
 * @property {Float64Array} positions  #crit*3: xyz of `node` (a vertex, edge midpoint or triangle centre)
 * @property {Int8Array} multiplicity  the multi-saddle split (paper Sec. 3.1): a vertex whose link
 *   changes sign 2m times holds m - 1 simple saddles; for each of them this is m - 1 (>= 2: a
 *   piece of a split multi-saddle, e.g. 2 for a monkey saddle), 1 for every other critical point
 */

/**
 * @typedef {object} PersistencePairs  the cancellation sequence, in order (index = step)
 * @property {Int32Array} saddle       raw critical index of the cancelled saddle
 * @property {Int32Array} extremum     raw critical index of the cancelled extremum
 * @property {Int32Array} survivor     raw critical index of the extremum inheriting its arcs
 * @property {Int8Array} type          the extremum's type: 0 minimum, 2 maximum
 * @property {Float64Array} persistence           |f(saddle) - f(extremum)| / (valueMax - valueMin)
 * @property {Float64Array} effectivePersistence  running maximum of persistence: non-decreasing
 */

/**
 * @typedef {object} ComplexResult  see core/include/eigenquad/morse_smale.hpp and simplify.hpp
 * @property {boolean} cached          true if the session returned its stored complex
 * @property {number} index            the eigenfield's spectrum index
 * @property {{minima: number, saddles: number, maxima: number, cells: number, splitSaddles: number, multiSaddles: number}} raw
 *   counts of the raw complex; splitSaddles: saddles of multiplicity >= 2, multiSaddles: the vertices holding them
 * @property {number} eulerCharacteristic  minima - saddles + maxima
 * @property {number} valueMin
 * @property {number} valueMax
 * @property {Float64Array} field      #V values: the eigenfield the complex was extracted from
 * @property {CriticalPoints} criticalPoints
 * @property {Float64Array} positions  = criticalPoints.positions
 * @property {number} steps            length of the persistence hierarchy (the largest level)
 * @property {PersistencePairs} pairs
 * @property {{positions: Float32Array, triangles: Uint32Array, vertices: number, edges: number, faces: number}} subdivision
 *   the barycentric subdivision every level is drawn on: node positions (#nodes*3; nodes are
 *   the mesh vertices, then edge midpoints, then triangle centres) and 6F sub-triangles
 *   (sub-triangle 6f + i lies in mesh face f); level().cellOfTriangle labels them
 */

/**
 * @typedef {{steps: number} | {persistence: number} | {cells: number} | {auto: true}} LevelSpec
 *   exactly one key: the first `steps` cancellations (0 .. ComplexResult.steps); every step of
 *   effective persistence <= a fraction in [0, 1] of the field's range; the fewest steps
 *   leaving at most `cells` cells; or the largest gap in log persistence (simplify.hpp autoSteps)
 */

/**
 * @typedef {object} LevelArcs  4 arcs per surviving saddle (order of survivors): descending 0, 1, ascending 0, 1
 * @property {Int8Array} kind          0 descending (saddle -> minimum), 1 ascending (saddle -> maximum)
 * @property {Int32Array} saddle       raw critical index
 * @property {Int32Array} extremum     raw critical index
 * @property {Int32Array} offsets      #arcs+1: arc i is points[3*offsets[i] .. 3*offsets[i+1])
 * @property {Float32Array} points     xyz of the subdivision nodes along each arc, saddle to extremum
 */

/**
 * @typedef {object} LevelResult
 * @property {number} steps            cancellations applied
 * @property {number} threshold        persistence fraction the level corresponds to (0 when no step is taken)
 * @property {number} smallestRemaining  effective persistence of the next step, or 1 when none remains
 * @property {number} minima
 * @property {number} saddles
 * @property {number} maxima
 * @property {number} cells            2 x saddles
 * @property {number} splitSaddles     surviving saddles that are pieces of a split multi-saddle (multiplicity >= 2)
 * @property {Int32Array} survivors    surviving raw critical indices, ascending
 * @property {LevelArcs} arcs
 * @property {Int32Array} cellCorners  #cells*4: minimum, maximum, saddle 0, saddle 1 (raw critical indices)
 * @property {Int32Array} [cellOfTriangle]  6F: cell of each sub-triangle (all -1 when saddles == 0);
 *   absent when level() was asked {cellLabels: false}
 */

/**
 * @typedef {object} QuadMeshSpec  the quad mesh of one level of the current complex
 * @property {number} [level]      cancellations applied (0 .. ComplexResult.steps); absent: the auto level
 * @property {number} d            grid resolution, d x d quads per base cell; integer in 1..256
 * @property {number} [relax]      tangential relaxation iterations onto the input mesh, 0..100000 (default 0)
 * @property {number} [orthogonalize]  then (after any snapping) iterations that pull quad corners towards 90 degrees,
 *   snapped corners and their quads' other corners held; 0..100000 (default 0; none without relax)
 * @property {number} [subdivide]  Catmull-Clark levels applied after relaxing, 0..6 (default 0)
 * @property {boolean} [fixExtraordinary]  relaxation keeps vertices of valence != 4 in place (default false)
 * @property {number} [snap]       feature snapping after relaxing: input vertices farther than this fraction of the
 *   bounding-box diagonal from the quads pull the nearest corner onto them (core's snapToFeatures), 0..0.1 (default 0: off)
 * @property {number} [fit]        then rounds of least-squares fitting along the vertex normals, so the quads come
 *   closer to the input (core's fitToReference; vertices leave the surface by a fraction of an edge), 0..20 (default 0: off)
 */

/**
 * @typedef {object} QuadReport  the CLI's `remesh --report` keys (core/include/eigenquad/quad_quality.hpp)
 * @property {number} faces
 * @property {boolean} pure_quad
 * @property {boolean} closed
 * @property {boolean} manifold
 * @property {boolean} oriented
 * @property {number} genus
 * @property {Record<string, number>} valence_histogram  valence -> vertices
 * @property {number} irregular_vertices
 * @property {number} valence2_vertices
 * @property {number | null} angle_mean_deviation_deg
 * @property {number | null} angle_min_deg
 * @property {number | null} angle_max_deg
 * @property {number | null} scaled_jacobian_min
 * @property {number | null} scaled_jacobian_below_0_3
 * @property {number} edge_length_variation
 * @property {number | null} hausdorff   fraction of the input's bounding-box diagonal
 * @property {number | null} rms
 * @property {string} mesh               the loaded file's name
 * @property {number} field
 * @property {number} level
 * @property {number} d
 * @property {number} relax
 * @property {number} orthogonalize   orthogonality iterations asked for
 * @property {number | null} angle_mean_deviation_before_orthogonalize_deg  the mean |angle - 90| those iterations started
 *   from (null when they did not run)
 * @property {number} subdivide
 * @property {number} collapsed_doublets
 * @property {number} threshold          persistence fraction of the level
 * @property {number} cells              base complex cells
 * @property {{minima: number, saddles: number, maxima: number}} critical_points  of the base complex
 * @property {Record<string, number>} optimize  the base-complex optimization's statistics
 * @property {Record<string, number>} timings   seconds of each stage behind the result (read, mesh,
 *   operators, eigenbasis, topology, complex, hierarchy, level, work mesh, optimize, parameterize,
 *   resample, relax, snap, orthogonalize, diagonals, fit, subdivide, quality; topology and work
 *   mesh are built once per mesh, at its first complex and first quad mesh, and keep that time)
 */

/**
 * @typedef {object} QuadMeshResult
 * @property {Float64Array} positions  #V*3
 * @property {Int32Array} quads        #F*4 corners, counter-clockwise (the input's orientation)
 * @property {Int8Array} vertexKind    per vertex: 0 interior, 1 arc, 2 saddle, 3 minimum,
 *                                     4 maximum, -1 added by subdivision
 * @property {Int32Array} faceCell     per quad: the base cell it lies in
 * @property {QuadReport} report
 * @property {BaseArcs} arcs  the optimized base complex's arcs
 * @property {BaseStages} stages  the optimizer's intermediate states (core OptimizeSnapshots)
 */

/**
 * @typedef {object} BaseArcs  arcs as polylines over the base complex's nodes
 * @property {Int8Array} kind          0 descending (saddle -> minimum), 1 ascending (saddle -> maximum)
 * @property {Int32Array} offsets      #arcs+1: arc i is points[3*offsets[i] .. 3*offsets[i+1])
 * @property {Float32Array} points     xyz, saddle to extremum
 * @property {Float32Array} lengths    3D length of each arc
 */

/**
 * @typedef {object} BaseStages  what the base complex looked like on the way (optimize.hpp)
 * @property {BaseArcs} beforeRerouting  the level's arcs after the valence cleanup, before any was
 *   moved (merged parts still shared): their lengths add up to report.optimize.arc_length_before
 * @property {BaseArcs} afterMerging     right after sliver merging, before the straightening that
 *   follows a merge (the arcs of the first separation and straightening passes when nothing merged)
 * @property {Float32Array} mergedAway   xyz of each saddle merged into another (one per merged sliver)
 * @property {Float32Array} mergedSaddles  xyz of each saddle of valence 6 (two merged saddles)
 */

/**
 * @typedef {object} ParameterizationSpec
 * @property {number} [level]   cancellations applied (0 .. ComplexResult.steps); absent: the auto level
 */

/**
 * @typedef {object} ParameterizationResult  each base cell mapped onto the unit square
 *   (quadrangulate.hpp): one patch per cell, vertices not shared between patches
 * @property {number} level
 * @property {number} cells
 * @property {Int32Array} vertexStart    #cells+1: cell c's vertices are vertexStart[c] .. vertexStart[c+1]-1
 * @property {Int32Array} triangleStart  #cells+1: cell c's triangles likewise
 * @property {Float32Array} positions    #vertices*3, on the surface
 * @property {Float32Array} uv           #vertices*2 in [0,1]^2: minimum (0,0), saddle A (1,0), maximum (1,1), saddle B (0,1)
 * @property {Uint32Array} triangles     #triangles*3, indices into the vertices, counter-clockwise in uv
 */

/**
 * @typedef {object} StageLogEntry
 * @property {string} stage    "mesh", "operators", "eigenbasis", ...
 * @property {number} seconds
 * @property {string} detail   the stage's parameters, in words
 */

/**
 * @typedef {object} Session
 * @property {(bytes: Uint8Array | ArrayBuffer, fileName: string, limits?: LoadLimits) => LoadedMesh} load
 *   reads a mesh file (as loadMesh) and makes it the session's mesh: every stage result
 *   becomes stale. A failed load keeps the previous mesh. A mesh over the limits (by default:
 *   one whose pipeline would need more than the 4 GB the heap can grow to, see
 *   estimateHeapBytes) is refused with 'tooLarge' before any expensive stage.
 * @property {(params?: EigenParams, onProgress?: ProgressCallback) => EigenbasisResult} eigenbasis
 *   the eigenbasis of the session's mesh; recomputes only what changed parameters make stale
 * @property {(index: number) => Eigenfield} eigenfield
 *   one eigenfield of the last computed eigenbasis (copied out of the wasm heap)
 * @property {(params: EigenParams | undefined, field: number, onProgress?: ProgressCallback) => ComplexResult} complex
 *   the Morse-Smale complex of eigenfield `field` of eigenbasis(params) and its persistence
 *   hierarchy (solving the eigenbasis first if needed); the same arguments again: cached
 * @property {(spec: LevelSpec, options?: {cellLabels?: boolean}) => LevelResult} level
 *   a level of the last complex's hierarchy: no eigensolve, no extraction (the log gains one 'level'
 *   entry); {cellLabels: false} leaves out cellOfTriangle (a slider move that does not colour cells)
 * @property {(spec: QuadMeshSpec, onProgress?: ProgressCallback) => QuadMeshResult} quadMesh
 *   the quad mesh of a level (optimize, parameterize, resample cached; relax, subdivide, quality
 *   every time); onProgress is told when each stage starts
 * @property {(spec?: ParameterizationSpec) => ParameterizationResult} parameterization
 *   the cells' unit-square maps of a level (cached with quadMesh)
 * @property {() => StageLogEntry[]} log   every stage computation since the last clearLog()
 * @property {() => void} clearLog
 * @property {() => void} delete   frees the C++ object; the session is unusable afterwards
 */

/**
 * @typedef {object} ModuleOptions
 * @property {Uint8Array | ArrayBuffer} [wasmBinary]  the .wasm bytes (required under node)
 * @property {(path: string, prefix: string) => string} [locateFile]  where the browser fetches the .wasm
 *   (and, for the build with threads, eigenquad.worker.js)
 * @property {string} [mainScriptUrlOrBlob]  the build with threads: the URL its pthread workers
 *   import the glue (eigenquad.mjs) from, where a bundler renamed it
 */

/**
 * @typedef {object} LoadLimits  caps a Session.load applies after reading, before the mesh replaces the current one
 * @property {number} [maxVertices]   the readers' vertex cap (an integer >= 1; default 50M)
 * @property {number} [maxHeapBytes]  refuse a mesh whose estimated heap need is above this
 *   (default: the heap's maximum, 4 GB; Infinity: never refuse)
 */

const MAX_FILE_BYTES = 2 ** 31 - 1;

/** @param {unknown} limits @returns {LoadLimits} */
function checkLoadLimits(limits) {
  if (limits === undefined || limits === null) return {};
  if (typeof limits !== 'object' || Array.isArray(limits)) throw new TypeError('load: limits must be an object such as {maxHeapBytes: 2 ** 31}');
  /** @type {Record<string, unknown>} */
  const l = /** @type {any} */ (limits);
  /** @type {LoadLimits} */
  const out = {};
  for (const key of Object.keys(l)) {
    const value = l[key];
    if (key !== 'maxVertices' && key !== 'maxHeapBytes') throw new EigenquadError('invalidArgument', `unknown load limit '${key}' (known: maxVertices, maxHeapBytes)`);
    if (value === undefined) continue;
    if (typeof value !== 'number') throw new TypeError(`load: '${key}' must be a number, got ${typeof value}`);
    if (key === 'maxVertices' && !(Number.isInteger(value) && value >= 1 && value <= INT32_MAX))
      throw new EigenquadError('invalidArgument', `load limit 'maxVertices' must be an integer in 1..${INT32_MAX}, got ${value}`);
    if (key === 'maxHeapBytes' && !(value > 0)) throw new EigenquadError('invalidArgument', `load limit 'maxHeapBytes' must be > 0, got ${value}`);
    out[key] = value;
  }
  return out;
}

/**
 * Whether a failure of a call into the module means the wasm heap ran out. The build has wasm
 * exceptions, so an allocation that cannot be met throws std::bad_alloc, which the bindings
 * turn into EigenquadError('tooLarge', "out of memory while ..."): the module lives on, but its
 * heap stays at the size it grew to (it never shrinks). An abort (a RuntimeError
 * "Aborted(OOM)" or "Cannot enlarge memory", e.g. from allocating JS-side in a binding) leaves
 * the module dead. The worker ends itself after either (wasm/worker.js, 'Out of memory').
 * @param {unknown} error
 */
export function isOutOfMemory(error) {
  if (error instanceof EigenquadError) return error.code === 'tooLarge' && /^out of memory/.test(error.message);
  const text = error instanceof Error ? error.message : String(error);
  return /Aborted\(OOM\)|Cannot enlarge memory/.test(text);
}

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
    // Session.load only: what was removed before the pipeline saw the mesh (repeats of a face,
    // faces with a repeated vertex), as the CLI's remesh report's 'cleanup'.
    ...(r.cleanup === undefined ? {} : { cleanup: JSON.parse(r.cleanup) }),
  };
}

const LAPLACIANS = ['cotan', 'intrinsic', 'plain', 'graph'];
const EIGEN_KEYS = ['laplacian', 'k', 'band', 'bandWidth', 'tolerance', 'threads'];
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
  if (p.threads !== undefined) {
    checkInteger(p.threads, 'threads', 0);
    if (/** @type {number} */ (p.threads) > 2) throw new EigenquadError('invalidArgument', `eigenbasis parameter 'threads' must be 0 (automatic), 1 or 2, got ${p.threads}`);
    out.threads = /** @type {number} */ (p.threads);
  }
  return out;
}

const LEVEL_KEYS = ['steps', 'persistence', 'cells', 'auto'];

/**
 * Checks a level spec: exactly one known key with a value of the right type and range
 * (steps <= the hierarchy's length is the core's to check).
 * @param {unknown} spec @returns {LevelSpec}
 */
function checkLevelSpec(spec) {
  if (spec === null || typeof spec !== 'object' || Array.isArray(spec)) {
    throw new TypeError(`level: spec must be an object such as {steps: 3}, got ${spec === null ? 'null' : Array.isArray(spec) ? 'an array' : typeof spec}`);
  }
  const keys = Object.keys(spec);
  if (keys.length !== 1) throw new EigenquadError('invalidArgument', `a level spec has exactly one of the keys ${LEVEL_KEYS.join(', ')}; got ${keys.length} keys`);
  const key = keys[0];
  if (!LEVEL_KEYS.includes(key)) throw new EigenquadError('invalidArgument', `unknown level spec key '${key}' (known: ${LEVEL_KEYS.join(', ')})`);
  const value = /** @type {Record<string, unknown>} */ (spec)[key];
  if (key === 'auto') {
    if (value !== true) throw new EigenquadError('invalidArgument', `level spec 'auto' must be true, got ${String(value)}`);
    return { auto: true };
  }
  if (typeof value !== 'number') throw new TypeError(`level: '${key}' must be a number, got ${typeof value}`);
  if (key === 'persistence') {
    if (!(value >= 0 && value <= 1)) throw new EigenquadError('invalidArgument', `level spec 'persistence' must be a fraction in [0, 1] of the field's range, got ${value}`);
    return { persistence: value };
  }
  if (!Number.isInteger(value) || value < 0 || value > INT32_MAX) throw new EigenquadError('invalidArgument', `level spec '${key}' must be an integer in 0..${INT32_MAX}, got ${value}`);
  return /** @type {LevelSpec} */ ({ [key]: value });
}

const QUAD_KEYS = ['level', 'd', 'relax', 'orthogonalize', 'subdivide', 'fixExtraordinary', 'snap', 'fit'];

/**
 * Checks a components quad mesh spec: {targetQuads?: 100..200000, relax?: 0..1000}.
 * @param {unknown} spec @returns {{targetQuads?: number, relax?: number}}
 */
function checkComponentsSpec(spec) {
  if (spec === null || typeof spec !== 'object' || Array.isArray(spec)) {
    throw new TypeError(`componentsQuadMesh: spec must be an object such as {targetQuads: 4000}, got ${spec === null ? 'null' : Array.isArray(spec) ? 'an array' : typeof spec}`);
  }
  const s = /** @type {Record<string, unknown>} */ (spec);
  /** @type {Record<string, [number, number]>} */
  const ranges = { targetQuads: [100, 200000], relax: [0, 1000] };
  /** @type {Record<string, number>} */
  const out = {};
  for (const key of Object.keys(s)) {
    if (!(key in ranges)) throw new EigenquadError('invalidArgument', `unknown components quad mesh parameter '${key}' (known: targetQuads, relax)`);
    const value = s[key];
    const [min, max] = ranges[key];
    if (typeof value !== 'number') throw new TypeError(`componentsQuadMesh: '${key}' must be a number, got ${typeof value}`);
    if (!Number.isInteger(value) || value < min || value > max) throw new EigenquadError('invalidArgument', `components quad mesh parameter '${key}' must be an integer in ${min}..${max}, got ${value}`);
    out[key] = value;
  }
  return out;
}

/**
 * Checks a quad mesh spec (level <= the hierarchy's length is the core's to check).
 * @param {unknown} spec @returns {QuadMeshSpec}
 */
function checkQuadSpec(spec) {
  if (spec === null || typeof spec !== 'object' || Array.isArray(spec)) {
    throw new TypeError(`quadMesh: spec must be an object such as {d: 12}, got ${spec === null ? 'null' : Array.isArray(spec) ? 'an array' : typeof spec}`);
  }
  const s = /** @type {Record<string, unknown>} */ (spec);
  for (const key of Object.keys(s)) {
    if (!QUAD_KEYS.includes(key)) throw new EigenquadError('invalidArgument', `unknown quad mesh parameter '${key}' (known: ${QUAD_KEYS.join(', ')})`);
  }
  /** @type {Record<string, number>} */
  const ranges = { level: INT32_MAX, d: 256, relax: 100000, orthogonalize: 100000, subdivide: 6, fit: 20 };
  /** @type {Record<string, unknown>} */
  const out = {};
  if (s.d === undefined) throw new EigenquadError('invalidArgument', "quad mesh parameter 'd' is required (an integer in 1..256)");
  for (const [key, max] of Object.entries(ranges)) {
    const value = s[key];
    if (value === undefined) continue;
    const min = key === 'd' ? 1 : 0;
    if (typeof value !== 'number') throw new TypeError(`quadMesh: '${key}' must be a number, got ${typeof value}`);
    if (!Number.isInteger(value) || value < min || value > max) throw new EigenquadError('invalidArgument', `quad mesh parameter '${key}' must be an integer in ${min}..${max}, got ${value}`);
    out[key] = value;
  }
  if (s.fixExtraordinary !== undefined) {
    if (typeof s.fixExtraordinary !== 'boolean') throw new TypeError(`quadMesh: 'fixExtraordinary' must be a boolean, got ${typeof s.fixExtraordinary}`);
    out.fixExtraordinary = s.fixExtraordinary;
  }
  if (s.snap !== undefined) {
    if (typeof s.snap !== 'number') throw new TypeError(`quadMesh: 'snap' must be a number, got ${typeof s.snap}`);
    if (!(s.snap >= 0 && s.snap <= 0.1)) throw new EigenquadError('invalidArgument', `quad mesh parameter 'snap' must be a fraction in 0..0.1 of the bounding-box diagonal, got ${s.snap}`);
    out.snap = s.snap;
  }
  return /** @type {QuadMeshSpec} */ (out);
}

/**
 * Wraps a progress callback so that an exception thrown by it cancels the solve instead of
 * unwinding through the wasm frames; `rethrow()` then throws it.
 * @param {ProgressCallback | undefined} onProgress
 */
function guardProgress(onProgress) {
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
  const rethrow = () => {
    if (thrown) throw /** @type {{error: unknown}} */ (thrown).error;
  };
  return { progress, rethrow };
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
    load(bytes, fileName, limits) {
      check('load');
      const b = checkFile(bytes, fileName, 'load');
      return loadedMesh(unwrap(native.load(b, fileName, checkLoadLimits(limits))));
    },

    eigenbasis(params, onProgress) {
      check('eigenbasis');
      const p = checkEigenParams(params);
      if (onProgress !== undefined && typeof onProgress !== 'function') throw new TypeError('eigenbasis: onProgress must be a function');
      // The callback runs inside the solve: an exception thrown by it must not unwind through
      // the wasm frames. It cancels the solve instead, and is rethrown here.
      const { progress, rethrow } = guardProgress(onProgress);
      const r = native.eigenbasis(p, progress);
      rethrow();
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

    complex(params, field, onProgress) {
      check('complex');
      const p = checkEigenParams(params);
      if (typeof field !== 'number') throw new TypeError(`complex: field must be a number, got ${typeof field}`);
      if (!Number.isInteger(field) || field < 0 || field > INT32_MAX) throw new EigenquadError('invalidArgument', `complex: field must be an integer >= 0, got ${field}`);
      if (onProgress !== undefined && typeof onProgress !== 'function') throw new TypeError('complex: onProgress must be a function');
      const { progress, rethrow } = guardProgress(onProgress);
      const r = native.complex(p, field, progress);
      rethrow();
      unwrap(r);
      delete r.ok;
      return r;
    },

    level(spec, options = {}) {
      check('level');
      const checked = checkLevelSpec(spec);
      if (options === null || typeof options !== 'object' || Array.isArray(options)) throw new TypeError('level: options must be an object such as {cellLabels: false}');
      for (const key of Object.keys(options)) {
        if (key !== 'cellLabels') throw new EigenquadError('invalidArgument', `unknown level option '${key}' (known: cellLabels)`);
      }
      if (options.cellLabels !== undefined && typeof options.cellLabels !== 'boolean') throw new TypeError(`level: 'cellLabels' must be a boolean, got ${typeof options.cellLabels}`);
      const r = unwrap(native.level(checked, { cellLabels: options.cellLabels !== false }));
      delete r.ok;
      return r;
    },

    quadMesh(spec, onProgress) {
      check('quadMesh');
      const checked = checkQuadSpec(spec);
      if (onProgress !== undefined && typeof onProgress !== 'function') throw new TypeError('quadMesh: onProgress must be a function');
      const { progress, rethrow } = guardProgress(onProgress);
      const r = native.quadMesh(checked, progress);
      rethrow();
      unwrap(r);
      delete r.ok;
      r.report = JSON.parse(r.report);
      return r;
    },

    /**
     * The unit-square parameterization of each base cell of a level (the one quadMesh of that
     * level uses; cached with it).
     * @param {ParameterizationSpec} [spec]
     * @returns {ParameterizationResult}
     */
    parameterization(spec = {}) {
      check('parameterization');
      if (spec === null || typeof spec !== 'object' || Array.isArray(spec)) {
        throw new TypeError(`parameterization: spec must be an object such as {level: 2}, got ${spec === null ? 'null' : Array.isArray(spec) ? 'an array' : typeof spec}`);
      }
      const s = /** @type {Record<string, unknown>} */ (spec);
      for (const key of Object.keys(s)) {
        if (key !== 'level') throw new EigenquadError('invalidArgument', `unknown parameterization parameter '${key}' (known: level)`);
      }
      if (s.level !== undefined) {
        if (typeof s.level !== 'number') throw new TypeError(`parameterization: 'level' must be a number, got ${typeof s.level}`);
        if (!Number.isInteger(s.level) || s.level < 0 || s.level > INT32_MAX) throw new EigenquadError('invalidArgument', `parameterization parameter 'level' must be an integer >= 0, got ${s.level}`);
      }
      const r = unwrap(native.parameterization(s.level === undefined ? {} : { level: s.level }));
      delete r.ok;
      return r;
    },

    /**
     * A mesh of several closed components: each remeshed on its own (the target search, the
     * target shared by area) and merged. spec: {targetQuads (100..200000, default 4000),
     * relax (0..1000)}. Returns {positions, quads, report} (report.components lists them).
     */
    componentsQuadMesh(spec = {}) {
      check('componentsQuadMesh');
      const r = unwrap(native.componentsQuadMesh(checkComponentsSpec(spec)));
      delete r.ok;
      r.report = JSON.parse(r.report);
      return r;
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
  if (options.mainScriptUrlOrBlob) opts.mainScriptUrlOrBlob = options.mainScriptUrlOrBlob;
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
     * A built-in sample mesh ('torus', 'genus2' or 'pillow', made by the core's generators and wasm/bindings.cpp) as OFF bytes,
     * to be loaded like a file. Throws EigenquadError for an unknown name.
     * @param {string} name
     * @returns {{name: string, bytes: Uint8Array}}
     */
    sampleMesh(name) {
      if (typeof name !== 'string') throw new TypeError(`sampleMesh: name must be a string, got ${typeof name}`);
      const r = unwrap(module.sampleMesh(name));
      return { name: r.name, bytes: new TextEncoder().encode(r.text) };
    },

    /**
     * A new session: one pipeline whose stage results stay in the wasm heap. Call delete()
     * when done (the C++ object is not garbage collected).
     * @returns {Session}
     */
    createSession() {
      return wrapSession(new module.Session());
    },

    /**
     * Bytes of WebAssembly memory the module holds now. The heap grows on demand (by about
     * 20 % at a time) up to heapMaxBytes and never shrinks, so this is the peak so far. It is
     * read from the memory itself, so it still answers after the module aborted.
     * @returns {number}
     */
    heapBytes() {
      // the memory itself: HEAPU8 can lag behind a growth made by another thread
      return (module.wasmMemory ?? module.HEAPU8).buffer.byteLength;
    },

    /**
     * Ends the build with threads' pthread workers (they hold the shared heap): call it on an
     * instance that is being replaced. Nothing to do for the build without threads.
     */
    dispose() {
      module.PThread?.terminateAllThreads();
    },

    /** The most the heap can grow to (MAXIMUM_MEMORY, 4 GB). @type {number} */
    heapMaxBytes: module.heapMaxBytes(),

    /**
     * The heap the page's pipeline needs for a mesh of this many vertices (measured, an upper
     * bound: wasm/bindings.cpp, bench/bench_wasm_heap.mjs). Session.load compares it with its
     * maxHeapBytes.
     * @param {number} vertices
     * @returns {number}
     */
    estimateHeapBytes(vertices) {
      if (typeof vertices !== 'number' || !(vertices >= 0)) throw new TypeError('estimateHeapBytes: vertices must be a number >= 0');
      return module.estimateHeapBytes(vertices);
    },

    /**
     * TEST HOOK, never used by the page: allocates until the heap cannot grow, as a real
     * out-of-memory does, and throws the EigenquadError every stage throws then
     * ('tooLarge', "out of memory while ..."; isOutOfMemory is true). The heap stays at 4 GB.
     */
    exhaustMemoryForTest() {
      unwrap(module.exhaustMemoryForTest());
    },
  };
}

// The app: wires the worker, the viewer and the panels together.
//
// Every mesh, the built-in bunny included, goes the same way: file bytes -> worker (the
// wasm core reads and analyses them) -> viewer + report panel -> the Morse-Smale complex of
// the chosen eigenfield at its auto level -> the quad mesh of that level (status 'done' once
// it is shown). The page itself never parses mesh files.
//
// Cancel: the wasm core runs synchronously in the worker, so Cancel terminates the worker,
// starts a new one and sends it the current mesh's bytes again (kept here for that; a death
// of the worker does the same). The page then shows the plain mesh: nothing is recomputed
// automatically (that could be the long solve just cancelled); Compute or another eigenfield
// starts the pipeline again.
import './style.css';
import { Viewer } from './viewer.js';
import { ReportPanel } from './report-panel.js';
import { ComplexView } from './complex-view.js';
import { ComplexPanel } from './complex-panel.js';
import { StatusLine } from './status-line.js';
import { QuadView, quadsToObj, quadsToPly } from './quad-view.js';
import { QuadPanel } from './quad-panel.js';
import { WorkerClient } from './worker-client.js';
import { meshToObj } from './mesh-text.js';
import { SpectrumStrip } from './spectrum-strip.js';
import { PersistenceDiagram } from './persistence-diagram.js';
import { StageStepper } from './stage-stepper.js';
import { ParamView, CHECKS } from './param-view.js';
import { ProgressPanel } from './progress-panel.js';
import { FIELD_MIN, FIELD_MAX } from './complex-panel.js';

/** Worker deaths in a row (with no mesh shown in between) after which we stop restarting it. */
const MAX_START_FAILURES = 3;

const $ = (selector) => {
  const element = document.querySelector(selector);
  if (!element) throw new Error(`index.html lacks ${selector}`);
  return element;
};

const ui = {
  viewport: $('#viewport'),
  status: new StatusLine($('[data-testid="status"]'), { onStage: (stage) => onStatusStage(stage) }),
  cancel: /** @type {HTMLButtonElement} */ ($('[data-testid="cancel-button"]')),
  compute: /** @type {HTMLButtonElement} */ ($('[data-testid="compute-button"]')),
  version: $('#version'),
  fileInput: /** @type {HTMLInputElement} */ ($('[data-testid="mesh-input"]')),
  wireframe: /** @type {HTMLInputElement} */ ($('[data-testid="wireframe-toggle"]')),
  colourMode: /** @type {HTMLSelectElement} */ ($('[data-testid="colour-mode"]')),
  angleLegend: $('[data-testid="angle-legend"]'),
  viewMode: /** @type {HTMLSelectElement} */ ($('[data-testid="view-mode"]')),
  report: new ReportPanel({
    title: $('#report-title'),
    table: $('#report-table tbody'),
    json: $('[data-testid="mesh-report"]'),
  }),
};
const viewer = new Viewer(ui.viewport);
const progress = new ProgressPanel({
  root: $('[data-testid="progress"]'),
  label: $('.progress-label'),
  bar: $('.progress-bar'),
  fill: $('.progress-fill'),
  times: $('[data-testid="progress-times"]'),
});

/**
 * The status line's stage changed: Cancel follows it, and so does the progress of the run
 * (reading starts one; done, error and cancelled end it; the worker's progress messages name
 * the stages in between).
 * @param {string} stage
 */
function onStatusStage(stage) {
  updateCancel();
  if (stage === 'reading') progress.stage('read');
  else if (stage === 'eigenfield' && !progress.running) progress.stage('eigenbasis');
  else if (stage === 'remesh' && !progress.running) progress.stage('optimize');
  else if (stage === 'error' || stage === 'cancelled') progress.fail(stage === 'cancelled' ? 'cancelled' : ui.status.element.textContent ?? 'error');
}

/** The core's seconds per progress stage, from a quad report's timings. @param {Record<string, number>} t */
function coreStageSeconds(t = {}) {
  const out = { ...t };
  if (typeof t.complex === 'number') out.complex = t.complex + (t.hierarchy ?? 0) + (t.level ?? 0);
  if (typeof t.eigenbasis === 'number') out.eigenbasis = t.eigenbasis + (t.operators ?? 0);
  return out;
}
const complexView = new ComplexView(viewer);
const complexPanel = new ComplexPanel(
  {
    field: /** @type {HTMLInputElement} */ ($('[data-testid="field-input"]')),
    slider: /** @type {HTMLInputElement} */ ($('[data-testid="persistence-slider"]')),
    sliderValue: $('[data-testid="persistence-value"]'),
    eigenvalue: $('[data-testid="eigenvalue"]'),
    counts: $('[data-testid="complex-counts"]'),
    countsTable: $('#complex-table tbody'),
    note: $('[data-testid="complex-note"]'),
    log: $('[data-testid="stage-log"]'),
  },
  { onField: (field) => recomputeComplex(field), onSteps: (steps) => requestLevel(steps) },
);
const spectrum = new SpectrumStrip(
  /** @type {SVGSVGElement} */ (/** @type {unknown} */ ($('[data-testid="spectrum-strip"]'))),
  $('[data-testid="spectrum-counts"]'),
  { onPick: (field) => pickField(field), minField: FIELD_MIN, maxField: FIELD_MAX },
);
const diagram = new PersistenceDiagram(
  /** @type {SVGSVGElement} */ (/** @type {unknown} */ ($('[data-testid="persistence-diagram"]'))),
  complexPanel.el.slider,
);
const stepper = new StageStepper(
  { root: $('[data-testid="stage-stepper"]'), explanation: $('[data-testid="stage-explanation"]'), numbers: $('[data-testid="stage-numbers"]') },
  { onStep: (id) => showStep(id) },
);
const quadView = new QuadView(viewer);
const paramView = new ParamView(viewer);
const quadPanel = new QuadPanel(
  {
    d: /** @type {HTMLInputElement} */ ($('[data-testid="d-slider"]')),
    dValue: $('[data-testid="d-value"]'),
    relax: /** @type {HTMLInputElement} */ ($('[data-testid="relax-input"]')),
    square: /** @type {HTMLInputElement} */ ($('[data-testid="square-input"]')),
    snap: /** @type {HTMLInputElement} */ ($('[data-testid="snap-toggle"]')),
    fit: /** @type {HTMLInputElement} */ ($('[data-testid="fit-toggle"]')),
    remesh: /** @type {HTMLButtonElement} */ ($('[data-testid="remesh-button"]')),
    exportObj: /** @type {HTMLButtonElement} */ ($('[data-testid="export-obj"]')),
    exportPly: /** @type {HTMLButtonElement} */ ($('[data-testid="export-ply"]')),
    table: $('#quad-table tbody'),
    note: $('[data-testid="quad-note"]'),
    report: $('[data-testid="report"]'),
    log: $('[data-testid="quad-log"]'),
  },
  {
    onD: () => requestQuads({ level: quadLevel }),
    onSnap: () => requestQuads({ level: quadLevel }),
    onFit: () => requestQuads({ level: quadLevel }),
    onRemesh: () => requestQuads({ level: Number(complexPanel.el.slider.value) }),
    onExport: (format) => exportQuads(format),
  },
);

// ---- the worker -------------------------------------------------------------------------

let startFailures = 0;
// The worker uses the build with threads unless ?threads=1 asks for the one without, or a
// worker has died (the next ones take the one-thread build: smaller, and the simpler one).
let singleThread = new URLSearchParams(location.search).get('threads') === '1';
/** The footer: the core's version and the solver threads (of the build, then of the last solve). */
const versionLine = { version: '', threads: 1 };
function showVersion() {
  ui.version.textContent = `core ${versionLine.version} · ${versionLine.threads === 2 ? '2 threads' : '1 thread'}`;
  ui.version.title = versionLine.threads === 2
    ? 'the eigensolver runs two threads (the WebAssembly build with threads: the page is cross-origin isolated)'
    : 'the eigensolver runs one thread (the WebAssembly build without threads, or a solve that does not split)';
}
let hasMesh = false;
/** Increases with every load; a reply for an older load is dropped. */
let loadSeq = 0;
let client = startWorker();

function startWorker() {
  const worker = new WorkerClient(
    () => new Worker(new URL('../../wasm/worker.js', import.meta.url), {
      type: 'module',
      name: singleThread ? 'eigenquad:single-thread' : 'eigenquad',
    }),
    { onDeath: handleWorkerDeath },
  );
  worker.ready.then(({ version, threads }) => {
    // Only a worker that has shown a mesh counts as healthy: one that starts but then
    // dies on the default mesh must not restart forever.
    if (hasMesh) startFailures = 0;
    versionLine.version = version;
    versionLine.threads = threads;
    showVersion();
  }, () => {});
  return worker;
}

/** @param {import('./worker-client.js').WorkerRequestError} error */
function handleWorkerDeath(error) {
  console.warn('eigenquad: the worker stopped:', error.message);
  startFailures += 1;
  singleThread = true;
  updateCancel();
  if (startFailures >= MAX_START_FAILURES) {
    ui.status.error(`${error.message} (gave up after ${MAX_START_FAILURES} attempts; reload the page to try again)`, error.code);
    return;
  }
  ui.status.error(`${error.message} (restarting the worker)`, error.code);
  // A fresh worker; the page keeps working. Before any mesh was shown, start over; after,
  // the new worker gets the shown mesh again (its results died with the old worker) — unless
  // a file was opened meanwhile: that one waits for the new worker (loadFile) and replaces it.
  restarting = new Promise((resolve) => {
    setTimeout(() => {
      client = startWorker();
      restarting = null;
      const waiting = filesWaiting > 0;
      resolve();
      if (waiting) return;
      if (!hasMesh) boot();
      else restoreMesh('The worker stopped and was restarted; the mesh is loaded again.');
    }, 250 * startFailures);
  });
}

/** While a dead worker waits for its replacement: resolves once `client` is the new one. */
let restarting = null;
/** Files opened while the worker was being replaced (they wait for the new one). */
let filesWaiting = 0;

/**
 * Cancel: stops whatever the worker computes by terminating it (the wasm call cannot be
 * interrupted otherwise), starts a new worker and gives it the shown mesh again. Every
 * request in flight rejects with code 'cancelled' and its caller drops out (the sequence
 * numbers below move on). The page shows the plain mesh; Compute starts again.
 */
function cancel() {
  if (!ui.status.running) return;
  const stage = ui.status.stage;
  const seconds = ui.status.seconds;
  loadSeq += 1;
  complexSeq += 1;
  wantedSteps = null;
  wantedQuads = null;
  client.cancel();
  client = startWorker();
  const what = `Cancelled during ${stage} (${seconds.toFixed(1)} s)`;
  ui.status.set('cancelled', current ? `${what}: ${current.name} is still loaded; press Compute or pick an eigenfield to start again.` : `${what}.`);
  if (current) restoreMesh(`${what}. Press Compute (or pick an eigenfield) to start again.`);
  else if (!hasMesh) complexPanel.note(`${what}. Open a mesh file to start.`);
}

/**
 * After a new worker was started: sends it the shown mesh's bytes again (the worker's
 * session starts empty) and puts the page in the matching state, the plain mesh without
 * complex or quads. Nothing is recomputed.
 * @param {string} why  the note shown in the complex panel
 */
function restoreMesh(why) {
  if (!current) return;
  const seq = loadSeq;
  const shown = current;
  complexView.clear();
  complexPanel.reset();
  complexPanel.setBusy(false);
  clearQuads();
  clearComplexExtras();
  complexPanel.note(why);
  quadPanel.note('No quad mesh: the complex has to be computed again.');
  ui.compute.disabled = true; // until the new worker has the mesh
  client.loadMesh(shown.name, shown.bytes.slice(0)).then(
    () => {
      if (seq === loadSeq) ui.compute.disabled = false;
    },
    (error) => {
      if (seq !== loadSeq || error.code === 'cancelled' || client.dead) return;
      ui.status.error(`${shown.name}: could not be loaded again (${error.message})`, error.code);
    },
  );
}

/** Cancel is enabled exactly while the worker computes a stage. */
function updateCancel() {
  if (!ui.cancel) return;
  const running = ui.status.running && !!client && !client.dead;
  ui.cancel.disabled = !running;
  // While a stage runs, the button also shows how long it has been running (a solve's
  // factorization phase sends no progress for seconds on a large mesh).
  if (running && elapsedTimer === null) elapsedTimer = setInterval(showElapsed, 250);
  if (!running && elapsedTimer !== null) {
    clearInterval(elapsedTimer);
    elapsedTimer = null;
  }
  showElapsed();
}

/** @type {ReturnType<typeof setInterval> | null} */
let elapsedTimer = null;

function showElapsed() {
  const running = !ui.cancel.disabled;
  ui.cancel.textContent = running ? `Cancel · ${ui.status.seconds.toFixed(1)} s` : 'Cancel';
}

// ---- loading meshes ---------------------------------------------------------------------

/**
 * Reads a mesh file in the worker and shows it.
 * @param {string} name  file name; its extension selects the format
 * @param {ArrayBuffer} bytes  the file (transferred to the worker)
 */
async function loadFile(name, bytes) {
  const seq = ++loadSeq;
  const kept = bytes.slice(0); // the worker gets `bytes`; a restarted worker gets a copy of this
  ui.status.set('reading', `Reading ${name}…`);
  if (restarting) {
    // The worker just died (say, out of memory): this file goes to its replacement.
    filesWaiting += 1;
    try {
      await restarting;
    } finally {
      filesWaiting -= 1;
    }
    if (seq !== loadSeq) return;
  }
  try {
    const reply = await client.loadMesh(name, bytes);
    if (seq !== loadSeq) return;
    complexSeq += 1; // a complex still on its way belongs to the previous mesh
    complexView.clear();
    complexPanel.reset();
    clearQuads();
    clearComplexExtras();
    spectrum.reset(reply.report.surface_area ?? 0);
    await viewer.showMesh(reply);
    if (seq !== loadSeq) return;
    hasMesh = true;
    ui.report.show(name, reply.report, reply.info, reply.ms);
    const { vertices, faces } = reply.report;
    current = { name, bytes: kept, report: reply.report, summary: `${name}: ${vertices.toLocaleString('en-US')} vertices, ${faces.toLocaleString('en-US')} faces` };
  } catch (error) {
    if (seq !== loadSeq || error.code === 'cancelled') return;
    ui.status.error(`${name}: ${error.message}`, error.code);
    return;
  }
  await showComplex(complexPanel.field);
}

// ---- the Morse-Smale complex of an eigenfield ---------------------------------------------

/** The shown mesh: its name, file bytes (a copy, for a restarted worker), report and status summary. */
let current = null;
/** Increases with every complex asked for; replies for an older one are dropped. */
let complexSeq = 0;

/**
 * Why the mesh has no complex ('' when it may have one).
 * @param {any} report @param {number} field
 */
function whyNoComplex(report, field) {
  const reasons = [];
  if (report.closed !== true) reasons.push(report.boundary_loops > 0 ? `it has ${report.boundary_loops} boundary loop(s)` : 'it is not closed');
  if (report.manifold !== true) reasons.push('it is not manifold');
  if (report.oriented !== true) reasons.push('it is not consistently oriented');
  if (report.components !== 1) reasons.push(`it has ${report.components} components`);
  if (reasons.length > 0) return `No Morse–Smale complex: ${reasons.join(', ')}; it needs a closed, manifold, oriented surface in one piece.`;
  if (field >= report.vertices - 1) return `No Morse–Smale complex: eigenfield ${field} needs more than ${report.vertices} vertices.`;
  return '';
}

/** The quad mesh is on screen: the end of the pipeline. */
function done(extra = '') {
  if (!current) return;
  progress.complete(coreStageSeconds(shownQuads?.report?.timings));
  ui.status.set('done', current.summary + extra);
}

/**
 * The pipeline stopped before a quad mesh: the mesh (and its complex, if any) stays on screen
 * and usable, the status says why.
 * @param {string} message @param {string} code
 */
function stopped(message, code) {
  ui.status.error(current ? `${current.name}: ${message}` : message, code);
}

/**
 * Computes (or fetches from the worker's cache) the complex of eigenfield `field` of the
 * current mesh, its auto level, and shows them; on failure, the plain mesh and a note.
 * @param {number} field
 */
async function showComplex(field) {
  if (!current) return;
  const seq = ++complexSeq;
  complexView.clear();
  complexPanel.reset();
  clearQuads();
  clearComplexExtras();
  ui.compute.disabled = true;
  const reason = whyNoComplex(current.report, field);
  const r = current.report;
  if (reason && (r.components > 1 || r.boundary_loops > 0) && r.manifold === true && r.oriented === true) {
    // Several pieces, or holes: no single complex on the surface as it is, but a quad mesh
    // (each piece on its own; holes capped, the capped surface quadrangulated, the caps cut out).
    const how = [];
    if (r.components > 1) how.push('each component is quadrangulated on its own (eigenfield and d chosen per component)');
    if (r.boundary_loops > 0)
      how.push('each hole is capped, the closed surface quadrangulated and the caps cut out again, so every boundary loop is kept');
    complexPanel.note(`${reason} Instead, ${how.join('; ')}.`);
    await showComponentQuads(seq);
    return;
  }
  if (reason) {
    complexPanel.note(reason);
    quadPanel.note('No quad mesh without a Morse–Smale complex (see above).');
    await refreshLog(seq);
    if (seq === complexSeq) stopped(reason, 'noComplex');
    return;
  }
  complexPanel.setBusy(true);
  spectrum.setBusy(true);
  complexPanel.setLog(null);
  ui.status.set('eigenfield', `Eigenfield ${field}: solving…`);
  /** the quad mesh request, once sent; `live`: this complex's sequence number (a failure after the request was sent drops it) */
  let quads = null;
  let live = seq;
  try {
    // The page's own drawing first (see Viewer.settle), then the solve: frames keep coming
    // while the worker computes.
    await viewer.settle();
    if (seq !== complexSeq) return;
    const params = { laplacian: 'cotan', band: field };
    const complex = await client.request('complex', { params, field }, [], (p) => {
      if (seq !== complexSeq) return;
      if (p.phase === 'complex') {
        progress.stage('complex');
        return;
      }
      progress.stage('eigenbasis', `${p.phase}, ${p.operations} solves`);
      ui.status.set('eigenfield', `Eigenfield ${field}: ${p.phase}, ${p.operations} solves, ${p.seconds.toFixed(1)} s`);
    });
    if (seq !== complexSeq) return;
    ui.status.set('complex', `Eigenfield ${field}: simplifying the complex…`);
    // All at once (the worker answers in order). The same params again for 'eigenbasis': the
    // session's cached eigenbasis (nothing is solved or logged), for the spectrum strip's window
    // of eigenvalues.
    const [level, eigen, basis, log] = await Promise.all([
      client.request('level', { spec: { auto: true }, cellLabels: ui.colourMode.value === 'cells' }),
      client.request('eigenfield', { index: field }),
      client.request('eigenbasis', { params }),
      client.request('log', { clear: true }),
    ]);
    if (seq !== complexSeq) return;
    // The quad mesh request goes first (the worker makes it while the page builds and draws the
    // eigenfield view: ~0.1-0.2 s of the main thread for the complex here, and its first frame,
    // hundreds of milliseconds with WebGL in software); it is shown once that is done.
    currentField = field;
    quadLevel = level.steps;
    quads = requestQuads({ level: quadLevel });
    complexView.showComplex(complex);
    complexView.showLevel(level);
    complexPanel.setComplex(complex, eigen.value);
    complexPanel.setLevel(level);
    complexPanel.setLog(log.entries);
    shownComplex = { raw: complex.raw, steps: complex.steps, autoSteps: level.steps, pairs: complex.pairs };
    shownLevel = level;
    spectrum.addValues(basis.firstIndex, basis.values);
    spectrum.setField(field, { raw: complex.raw, level: countsOf(level) });
    versionLine.threads = basis.threads;  // what the solve ran (1 where it did not split)
    showVersion();
    diagram.setPairs(complex.pairs);
    diagram.setLevel(level.steps);
    stepper.setAvailable({ complex: true, quads: false });
    stepper.select('simplified');
    describeStep();
    quadPanel.setControls(true);
  } catch (error) {
    if (seq !== complexSeq || error.code === 'cancelled') return;
    if (quads) live = ++complexSeq; // the quad mesh on its way belongs to the failed complex: dropped
    complexView.clear();
    complexPanel.reset();
    complexPanel.setBusy(false);
    clearComplexExtras();
    if (client.dead) return; // handleWorkerDeath shows it
    complexPanel.note(`No Morse–Smale complex: ${error.message}`);
    quadPanel.note(`No quad mesh: the Morse–Smale complex failed (${error.message})`);
    await refreshLog(live);
    if (live === complexSeq) stopped(`No Morse–Smale complex: ${error.message}`, error.code);
    return;
  } finally {
    if (live === complexSeq) {
      complexPanel.setBusy(false);
      spectrum.setBusy(false);
      ui.compute.disabled = false;
    }
  }
  await quads;
}

/** The shown complex's counts and hierarchy (null: none), and the shown level. */
let shownComplex = null;
let shownLevel = null;

/** @param {{minima: number, saddles: number, maxima: number, steps: number}} level */
function countsOf({ minima, saddles, maxima, steps }) {
  return { minima, saddles, maxima, steps };
}

/** No complex: the diagram, the stepper and the spectrum highlight go. The strip keeps its values. */
function clearComplexExtras() {
  shownComplex = null;
  shownLevel = null;
  diagram.clear();
  stepper.setAvailable({ complex: false, quads: false });
  stepper.select(null);
  spectrum.setField(-1, null);
  spectrum.setBusy(false);
}

/** A click in the spectrum strip: the same path as typing the number into the eigenfield input. */
function pickField(field) {
  const input = complexPanel.el.field;
  if (input.disabled) return;
  input.value = String(field);
  input.dispatchEvent(new Event('change', { bubbles: true }));
}

// ---- the quad mesh ------------------------------------------------------------------------

/** The eigenfield of the shown complex, and the level the quad mesh is (to be) made of. */
let currentField = 0;
let quadLevel = 0;
/** The shown quad mesh's arrays and report (for the exports), or null. */
let shownQuads = null;

function clearQuads() {
  wantedQuads = null;
  shownQuads = null;
  quadStep = 'quads';
  baseStage = 'straightened';
  paramSeq += 1;
  quadView.clear();
  quadView.clearBase();
  paramView.clear();
  quadPanel.reset();
  for (const key of ['quads', 'quadEdges', 'extraordinary', 'angleDeviation', 'paramCells', 'baseStage', 'baseMarks']) delete ui.viewport.dataset[key];
  applyViewMode();
}

/**
 * Quad mesh, base complex, parameterization or eigenfield view, as the 'Show' select says (the
 * eigenfield until quads exist).
 */
function applyViewMode() {
  const mode = ui.viewMode.value;
  const quads = mode === 'quads' && quadView.shown;
  const base = mode === 'base' && quadView.baseShown;
  const param = mode === 'param' && paramView.shown;
  quadView.setVisible(quads);
  quadView.setBaseVisible(base);
  paramView.setVisible(param);
  complexView.setHidden(quads || base || param);
  viewer.setShown(viewer.wireframe, !quads && !param); // each of these asks for a frame if it changes what is drawn
  ui.viewport.dataset.view = quads ? 'quads' : base ? 'base' : param ? 'parameterized' : 'eigenfield';
}

/**
 * What the quad mesh requests make, as the stepper chose: 'quads' (relaxed, the default) or
 * 'subdivided' (relaxed, one Catmull-Clark step).
 * @type {'quads' | 'subdivided'}
 */
let quadStep = 'quads';

/** @param {number} steps */
function quadSpec(steps) {
  const spec = { level: steps, d: quadPanel.d, relax: quadPanel.relax, orthogonalize: quadPanel.square };
  if (quadPanel.snap > 0) spec.snap = quadPanel.snap;
  if (quadPanel.fit > 0) spec.fit = quadPanel.fit;
  if (quadStep === 'subdivided') spec.subdivide = 1;
  return spec;
}

/**
 * Which state of the base complex the base view shows: 'merged' (the optimizer's arcs right
 * after sliver merging, the merged saddles marked) or 'straightened' (the final arcs over the
 * arcs before rerouting).
 * @type {'merged' | 'straightened'}
 */
let baseStage = 'straightened';
const MERGED_SADDLE_COLOR = 0xff3bd5;
const MERGED_AWAY_COLOR = 0x9aa0a8;

/** Draws the base view of the shown quad mesh reply in the state `baseStage` asks for. */
function drawBase() {
  if (!shownQuads?.arcs) return;
  const { arcs, stages } = shownQuads;
  const six = { points: stages?.mergedSaddles ?? new Float32Array(0), color: MERGED_SADDLE_COLOR };
  if (baseStage === 'merged' && stages) {
    quadView.showBase(stages.afterMerging, { marks: [six, { points: stages.mergedAway, color: MERGED_AWAY_COLOR }] });
  } else {
    quadView.showBase(arcs, { ghost: stages?.beforeRerouting ?? null, marks: [six] });
  }
  ui.viewport.dataset.baseStage = baseStage;
  ui.viewport.dataset.baseMarks = String(quadView.baseStats.marks);
}

/** Increases with every parameterization asked for; older replies are dropped. */
let paramSeq = 0;

/**
 * Shows the checkerboard of the cells' parameterization of the quad mesh's level (asks the
 * worker once per level: the parameterization is cached with the quad mesh, so this only copies
 * it out).
 */
async function showParameterization() {
  if (!shownQuads || shownQuads.report.components) return;
  const level = quadLevel;
  if (paramView.shown && paramView.level === level) {
    applyViewMode();
    return;
  }
  const seq = ++paramSeq;
  const cseq = complexSeq;
  try {
    const reply = await client.request('parameterization', { spec: { level } });
    if (seq !== paramSeq || cseq !== complexSeq) return;
    paramView.show(reply);
    ui.viewport.dataset.paramCells = String(reply.cells);
    applyViewMode();
    describeStep();
  } catch (error) {
    if (seq !== paramSeq || error.code === 'cancelled' || client.dead) return;
    quadPanel.note(`No parameterization of level ${level}: ${error.message}`);
  }
}

/**
 * The stage stepper: shows stage `id`. The complex steps move the persistence slider (raw:
 * level 0; simplified: the level the quad mesh is made of) through its 'input' event, as a
 * person would; the quad steps re-request the quad mesh of that level in the step's variant
 * (cached up to resample: only relax, subdivide and the quality report run again).
 * @param {import('./stage-stepper.js').StepId} id
 */
function showStep(id) {
  if (!shownComplex) return;
  stepper.select(id);
  const slider = complexPanel.el.slider;
  const moveSlider = (steps) => {
    if (slider.disabled || String(steps) === slider.value) return;
    slider.value = String(steps);
    slider.dispatchEvent(new Event('input', { bubbles: true }));
  };
  if (id === 'raw' || id === 'simplified') {
    ui.viewMode.value = 'eigenfield';
    applyViewMode();
    moveSlider(id === 'raw' ? 0 : quadLevel);
  } else if (id === 'merged' || id === 'straightened') {
    baseStage = id;
    drawBase();
    ui.viewMode.value = 'base';
    applyViewMode();
  } else if (id === 'parameterized') {
    ui.viewMode.value = 'param';
    applyViewMode();
    showParameterization();
  } else {
    const variant = /** @type {'quads' | 'subdivided'} */ (id);
    ui.viewMode.value = 'quads';
    if (variant !== quadStep || !shownQuads) {
      quadStep = variant;
      requestQuads({ level: quadLevel });
    }
    applyViewMode();
  }
  describeStep();
}

/** The numbers line under the stepper's explanation, for the chosen step. */
function describeStep() {
  const id = stepper.step;
  const c = shownComplex;
  if (!id || !c) {
    stepper.setNumbers('');
    return;
  }
  const r = shownQuads?.report;
  const level = shownLevel;
  const fmt = (n) => Number(n).toLocaleString('en-US');
  let text = '';
  if (id === 'raw') {
    text = `Eigenfield ${currentField}: ${fmt(c.raw.minima)} minima, ${fmt(c.raw.saddles)} saddles, ${fmt(c.raw.maxima)} maxima, `
      + `${fmt(c.raw.cells)} cells; χ = ${c.raw.minima - c.raw.saddles + c.raw.maxima}; ${fmt(c.steps)} cancellations possible.`;
  } else if (id === 'simplified') {
    text = level
      ? `Level ${level.steps} of ${c.steps} (auto ${c.autoSteps}): ${fmt(level.minima)} minima, ${fmt(level.saddles)} saddles, `
        + `${fmt(level.maxima)} maxima, ${fmt(2 * level.saddles)} cells; threshold ${Number(level.threshold.toPrecision(3))} of the range.`
      : '';
  } else if (!r) {
    text = 'The quad mesh of this level is being made (or failed: see Quad mesh below).';
  } else if (id === 'merged') {
    const o = r.optimize ?? {};
    const cp = r.critical_points ?? {};
    const thinnest = typeof o.smallest_sliver_ratio === 'number' ? Number(o.smallest_sliver_ratio.toPrecision(3)) : '— (no cell with two saddles)';
    text = `${fmt(o.merged_slivers ?? 0)} sliver${o.merged_slivers === 1 ? '' : 's'} merged (saddle diagonal < ${r.sliver_ratio} × extremum diagonal); `
      + `thinnest cell before merging: ratio ${thinnest}; ${fmt(cp.merged_saddles ?? 0)} saddles of valence 6; `
      + `${fmt(o.cleanup_cancellations ?? 0)} extrema cancelled in the cleanup; ${fmt(r.cells)} base cells.`;
  } else if (id === 'straightened') {
    const o = r.optimize ?? {};
    const before = o.arc_length_before ?? 0;
    const after = o.arc_length_after ?? 0;
    const change = before > 0 ? ` (${((100 * (after - before)) / before).toFixed(1)} %)` : '';
    text = `Level ${r.level}: total arc length ${Number(before.toPrecision(3))} → ${Number(after.toPrecision(3))}${change}; `
      + `${fmt(o.moved_arcs ?? 0)} arc moves kept, ${fmt(o.rejected_moves ?? 0)} refused`
      + `${o.saddle_order_refusals ? ` (${fmt(o.saddle_order_refusals)} would have taken an arc out of its saddle past its neighbour)` : ''}, `
      + `${fmt(o.passes ?? 0)} passes, `
      + `${fmt(o.split_edges ?? 0)} edges split to make room, ${fmt(o.refined_extrema ?? 0)} crowded extrema refined`
      + `${o.near_path_moves ? ` (${fmt(o.near_path_moves)} moves found near the arc's old path)` : ''}; ${fmt(r.cells)} base cells.`;
  } else if (id === 'parameterized') {
    text = paramView.shown
      ? `${fmt(paramView.stats.cells)} cells, each on the unit square (${fmt(paramView.stats.triangles)} sub-triangles in all), `
        + `${CHECKS} × ${CHECKS} checks per cell; the quad mesh samples it with d = ${r.d}: ${r.d} × ${r.d} quads per cell.`
      : 'The parameterization is being copied from the worker.';
  } else {
    const dev = typeof r.angle_mean_deviation_deg === 'number' ? `${r.angle_mean_deviation_deg.toFixed(1)}°` : '—';
    text = `${fmt(r.cells)} cells × ${r.d} × ${r.d}${r.subdivide ? ` × 4^${r.subdivide}` : ''} → ${fmt(r.faces)} quads, relax ${r.relax}, square ${r.orthogonalize ?? 0}; `
      + `${fmt(r.irregular_vertices)} irregular vertices, mean |angle − 90°| ${dev}.`;
  }
  stepper.setNumbers(text);
}

// d slider moves and remesh clicks: at most one 'quadMesh' request in flight; the latest wins.
let wantedQuads = null;
let quadsRunning = false;

/**
 * Makes (or re-resamples) the quad mesh of `level` with the panel's d and relax, and shows it.
 * Resolves when no request is left to run.
 * @param {{level: number}} target
 */
async function requestQuads({ level }) {
  if (!current) return;
  wantedQuads = { level };
  if (quadsRunning) return;
  quadsRunning = true;
  try {
    while (wantedQuads !== null) {
      const { level: steps } = wantedQuads;
      wantedQuads = null;
      const seq = complexSeq;
      const spec = quadSpec(steps);
      quadPanel.pending();
      ui.status.set('remesh', `Eigenfield ${currentField}: quad mesh of level ${steps}, d = ${spec.d}${spec.subdivide ? ', Catmull–Clark' : ''}…`);
      let reply;
      let log;
      try {
        // Sent together, answered in order: the second log holds this request's entries only.
        const cleared = client.request('log', { clear: true });
        // p.seconds: the core's time since the request began, which places each stage's start
        // (its notices may arrive together once the worker posts them).
        const sent = performance.now();
        const quads = client.request('quadMesh', { spec }, [], (p) => {
          if (seq === complexSeq) progress.stage(p.phase, '', sent + 1000 * p.seconds);
        });
        const after = client.request('log', { clear: true });
        [, reply, log] = await Promise.all([cleared, quads, after]);
      } catch (error) {
        if (seq !== complexSeq || error.code === 'cancelled') continue; // a new mesh or complex: its own request follows
        if (client.dead) return; // handleWorkerDeath shows it
        if (wantedQuads !== null) continue; // a newer request replaces this one
        shownQuads = null;
        quadView.clear();
        applyViewMode();
        quadPanel.setExports(false);
        quadView.clearBase();
        stepper.setAvailable({ complex: true, quads: false });
        if (stepper.step && !['raw', 'simplified'].includes(stepper.step)) stepper.select('simplified');
        describeStep();
        quadPanel.note(`No quad mesh of level ${steps}: ${error.message}`);
        stopped(`No quad mesh of level ${steps} at d = ${spec.d}: ${error.message}`, error.code);
        continue;
      }
      if (seq !== complexSeq) continue; // a new mesh or complex: its own request follows
      if (wantedQuads !== null) continue; // the user moved on: show only the latest
      quadLevel = steps;
      showQuads(reply);
      // The base complex view is built now only if it is the one shown; else right after the
      // quad mesh is on screen (its arcs take tens of milliseconds).
      const baseNow = ui.viewMode.value === 'base';
      if (baseNow) drawBase();
      else quadView.clearBase();
      if (paramView.level !== steps) {
        paramView.clear();
        delete ui.viewport.dataset.paramCells;
        if (ui.viewMode.value === 'param') showParameterization();
      }
      stepper.setAvailable({ complex: true, quads: true });
      if (ui.viewMode.value === 'quads') stepper.select(quadStep);
      describeStep();
      applyViewMode();
      quadPanel.show(reply.report, log.entries);
      await viewer.present();
      if (!baseNow) {
        setTimeout(() => {
          if (shownQuads !== reply || quadView.baseShown) return; // replaced, or drawn by the stepper meanwhile
          drawBase();
          applyViewMode();
        }, 0);
      }
      if (seq !== complexSeq) continue; // a new mesh or complex: its own request follows
      if (wantedQuads !== null) continue;
      const r = reply.report;
      done(` · eigenfield ${currentField}, ${r.cells} cells, d = ${r.d}: ${r.faces.toLocaleString('en-US')} quads, ${r.irregular_vertices} irregular vertices`);
    }
  } finally {
    quadsRunning = false;
  }
}

/** Puts a quad mesh reply in the quad view, with the viewport's data-* counts of it. @param {any} reply */
function showQuads(reply) {
  shownQuads = reply;
  quadView.show(reply);
  ui.viewport.dataset.quads = String(quadView.stats.quads);
  ui.viewport.dataset.quadEdges = String(quadView.stats.edges);
  ui.viewport.dataset.extraordinary = String(quadView.stats.extraordinary);
  ui.viewport.dataset.angleDeviation = String(quadView.stats.angleDeviation);
}

/**
 * The quad mesh of a mesh of several components or with holes: the worker's componentsQuadMesh
 * (the core's remeshComponents: each component in its own pipeline, with the target search; an
 * open one capped, remeshed closed and reopened).
 * @param {number} seq  the complexSeq this belongs to
 */
async function showComponentQuads(seq) {
  const n = current.report.components, loops = current.report.boundary_loops;
  const what = [n > 1 ? `${n} components` : '', loops > 0 ? `${loops} boundary loop${loops === 1 ? '' : 's'}` : ''].filter(Boolean).join(', ');
  ui.status.set('remesh', n > 1 ? `${current.name}: quadrangulating its ${n} components one by one…` : `${current.name}: capping its ${what}, quadrangulating, reopening…`);
  quadPanel.pending();
  let reply;
  try {
    reply = await client.request('componentsQuadMesh', { spec: { targetQuads: 4000, relax: quadPanel.relax } });
  } catch (error) {
    if (seq !== complexSeq || error.code === 'cancelled' || client.dead) return;
    quadPanel.note(`No quad mesh: ${error.message}`);
    stopped(error.message, error.code);
    return;
  }
  if (seq !== complexSeq) return;
  showQuads(reply);
  ui.viewMode.value = 'quads';
  applyViewMode();
  quadPanel.show(reply.report, []);
  await viewer.present();
  if (seq !== complexSeq) return;
  const q = reply.report;
  done(` · ${what}${n > 1 ? ', each on its own' : ' kept'}: ${q.faces.toLocaleString('en-US')} quads, ${q.boundary_loops} boundary loop${q.boundary_loops === 1 ? '' : 's'}, ${q.irregular_vertices} irregular vertices`);
}

/** Saves the shown quad mesh as OBJ (`f a b c d` lines) or ASCII PLY. @param {'obj' | 'ply'} format */
function exportQuads(format) {
  if (!shownQuads || !current) return;
  const { positions, quads, report } = shownQuads;
  const comment = report.components
    ? `eigenquad quad mesh of ${current.name}: ${report.components.length} component(s), each with its own eigenfield and d, ${report.boundary_loops} boundary loop(s), relax ${report.relax}`
    : `eigenquad quad mesh of ${current.name}: eigenfield ${report.field}, level ${report.level}, d = ${report.d}, relax ${report.relax}, square ${report.orthogonalize ?? 0}`;
  const text = format === 'obj' ? quadsToObj(positions, quads, comment) : quadsToPly(positions, quads, comment);
  const base = current.name.replace(/\.[^.]*$/, '') || 'mesh';
  const link = document.createElement('a');
  link.href = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
  link.download = `${base}-quads.${format}`;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 10_000);
}

/** Puts the worker's stage log (since the last read) in the panel. @param {number} seq */
async function refreshLog(seq) {
  try {
    const log = await client.request('log', { clear: true });
    if (seq === complexSeq) complexPanel.setLog(log.entries);
  } catch {
    // the log is a convenience: without it the panel just shows none
  }
}

/** @param {number} field */
function recomputeComplex(field) {
  showComplex(field).catch((error) => console.warn('eigenquad: the complex failed', error));
}

// Slider moves: at most one 'level' request in flight; the latest wanted level wins.
// The last request's performance marks (for the measurement test): sent, and its reply here
// (detail.workerMs: the worker's time for it).
const LEVEL_SENT = 'eigenquad:level-sent';
const LEVEL_REPLY = 'eigenquad:level-reply';
let wantedSteps = null;
let levelRunning = false;

/** @param {number} steps */
async function requestLevel(steps) {
  wantedSteps = steps;
  complexPanel.setLog(null);
  if (levelRunning) return;
  levelRunning = true;
  // No frame of the old level while the new one is on its way (milliseconds): the next frame
  // draws the new one (see Viewer.hold).
  let shown = () => {};
  viewer.hold(new Promise((resolve) => { shown = resolve; }));
  try {
    while (wantedSteps !== null) {
      const target = wantedSteps;
      wantedSteps = null;
      const seq = complexSeq;
      // The sub-triangle labels only when the cells are coloured (see Session.level). The log
      // request goes with it: the worker answers in order, the log then holds this level's entry.
      performance.clearMarks(LEVEL_SENT);
      performance.clearMarks(LEVEL_REPLY);
      performance.mark(LEVEL_SENT, { detail: { steps: target } });
      const [level, log] = await Promise.all([
        client.request('level', { spec: { steps: target }, cellLabels: ui.colourMode.value === 'cells' }),
        client.request('log', { clear: true }),
      ]);
      performance.mark(LEVEL_REPLY, { detail: { steps: target, workerMs: level.ms } });
      if (seq !== complexSeq) break;
      complexView.showLevel(level);
      if (wantedSteps === null) {
        complexPanel.setLevel(level);
        complexPanel.setLog(log.entries);
        shownLevel = level;
        diagram.setLevel(level.steps);
        spectrum.setLevel(countsOf(level));
        describeStep();
      }
    }
  } catch (error) {
    if (!client.dead && error.code !== 'cancelled') complexPanel.note(`Could not show that level: ${error.message}`);
  } finally {
    levelRunning = false;
    shown();
  }
}

/**
 * The eigenfield a sample is shown with, when not the current one: eigenfield 14 of the pillow
 * is odd under its mirrors, so it has a monkey saddle at a pole (split into two ringed saddles).
 */
const SAMPLE_FIELDS = { pillow: 14 };

/** A built-in sample: the bunny (npm), or a torus / genus-2 surface / pillow made by the core. @param {string} name */
async function loadSample(name) {
  if (name === 'bunny') return loadDefaultMesh();
  if (SAMPLE_FIELDS[name]) complexPanel.el.field.value = String(SAMPLE_FIELDS[name]);
  ui.status.set('reading', `Making the sample ${name}…`);
  try {
    const sample = await client.request('sample', { name });
    await loadFile(sample.name, sample.bytes);
  } catch (error) {
    if (error.code === 'cancelled' || client.dead) return;
    ui.status.error(`Sample ${name}: ${error.message}`, error.code);
  }
}

async function loadDefaultMesh() {
  const { default: bunny } = await import('bunny');
  const text = meshToObj(bunny.positions, bunny.cells, 'Stanford bunny (npm package "bunny")');
  await loadFile('bunny.obj', new TextEncoder().encode(text).buffer);
}

async function boot() {
  ui.status.set('loading-wasm', 'Loading the WebAssembly module…');
  try {
    await client.ready;
  } catch {
    return; // handleWorkerDeath has shown why and decides whether to retry
  }
  await loadDefaultMesh();
}

// ---- user input -------------------------------------------------------------------------

/** @param {File | undefined} file */
async function openFile(file) {
  if (!file) return;
  try {
    await loadFile(file.name, await file.arrayBuffer());
  } catch (error) {
    ui.status.error(`${file.name}: could not read the file (${error.message})`);
  }
}

const sampleSelect = /** @type {HTMLSelectElement} */ ($('[data-testid="sample-select"]'));
sampleSelect.addEventListener('change', () => {
  const name = sampleSelect.value;
  sampleSelect.value = ''; // choosing the same sample again must load it again
  if (name) loadSample(name);
});

ui.fileInput.addEventListener('change', () => {
  const file = ui.fileInput.files?.[0];
  ui.fileInput.value = ''; // choosing the same file again must load it again
  openFile(file);
});

ui.viewport.addEventListener('dragover', (event) => {
  event.preventDefault();
  event.dataTransfer.dropEffect = 'copy';
  ui.viewport.classList.add('dragging');
});
ui.viewport.addEventListener('dragleave', (event) => {
  if (!ui.viewport.contains(/** @type {Node} */ (event.relatedTarget))) ui.viewport.classList.remove('dragging');
});
ui.viewport.addEventListener('drop', (event) => {
  event.preventDefault();
  ui.viewport.classList.remove('dragging');
  openFile(event.dataTransfer.files[0]);
});

ui.wireframe.addEventListener('change', () => {
  viewer.setWireframe(ui.wireframe.checked);
  applyViewMode();
});
viewer.setWireframe(ui.wireframe.checked);
ui.viewMode.addEventListener('change', () => {
  applyViewMode();
  // The stepper follows what is shown.
  if (!shownComplex) return;
  const mode = ui.viewMode.value;
  if (mode === 'param') showParameterization();
  stepper.select(mode === 'quads' ? quadStep : mode === 'base' ? baseStage : mode === 'param' ? 'parameterized'
    : complexPanel.el.slider.value === '0' ? 'raw' : 'simplified');
  describeStep();
});

/**
 * The colour mode on the views: 'eigenfield' or 'cells' colour the complex view's surface,
 * 'angles' the quad mesh (the complex view then shows the field). @returns {boolean} 'angles'
 */
function applyColourMode() {
  const angles = ui.colourMode.value === 'angles';
  complexView.setColourMode(/** @type {any} */ (angles ? 'eigenfield' : ui.colourMode.value));
  quadView.setColourByAngle(angles);
  ui.angleLegend.hidden = !angles;
  ui.viewport.dataset.colour = ui.colourMode.value;
  return angles;
}

ui.colourMode.addEventListener('change', () => {
  if (applyColourMode()) {
    // The colours are the quad mesh's.
    if (shownQuads && ui.viewMode.value !== 'quads') {
      ui.viewMode.value = 'quads';
      applyViewMode();
    }
    return;
  }
  // Slider moves leave the labels out while the field colours the surface: fetch the shown level's.
  if (ui.colourMode.value === 'cells' && shownLevel && !shownLevel.cellOfTriangle) requestLevel(shownLevel.steps);
  showComplexView(); // the colours are the complex view's
});
// Moving the persistence slider shows the complex: that is what it changes. The diagram's
// marker follows at once (the counts follow when the level arrives).
complexPanel.el.slider.addEventListener('input', () => {
  diagram.setLevel(Number(complexPanel.el.slider.value));
  showComplexView();
  if (shownComplex && !['raw', 'simplified'].includes(stepper.step ?? '')) stepper.select('simplified');
});

ui.cancel.addEventListener('click', () => cancel());
ui.compute.addEventListener('click', () => {
  if (current) recomputeComplex(complexPanel.field);
});
updateCancel();

function showComplexView() {
  if (ui.viewMode.value === 'eigenfield') return;
  ui.viewMode.value = 'eigenfield';
  applyViewMode();
}
applyColourMode();

boot().catch((error) => {
  console.error('eigenquad: start-up failed', error);
  ui.status.error(`Start-up failed: ${error.message}`);
});

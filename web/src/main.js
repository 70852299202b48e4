// The app: wires the worker, the viewer and the panels together.
//
// Every mesh, the built-in bunny included, goes the same way: file bytes -> worker (the
// wasm core reads and analyses them) -> viewer + report panel -> the Morse-Smale complex of
// the chosen eigenfield at its auto level -> the quad mesh of that level (status 'done' once
// it is shown). The page itself never parses mesh files.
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

/** Worker deaths in a row (with no mesh shown in between) after which we stop restarting it. */
const MAX_START_FAILURES = 3;

const $ = (selector) => {
  const element = document.querySelector(selector);
  if (!element) throw new Error(`index.html lacks ${selector}`);
  return element;
};

const ui = {
  viewport: $('#viewport'),
  status: new StatusLine($('[data-testid="status"]')),
  version: $('#version'),
  fileInput: /** @type {HTMLInputElement} */ ($('[data-testid="mesh-input"]')),
  wireframe: /** @type {HTMLInputElement} */ ($('[data-testid="wireframe-toggle"]')),
  colourMode: /** @type {HTMLSelectElement} */ ($('[data-testid="colour-mode"]')),
  viewMode: /** @type {HTMLSelectElement} */ ($('[data-testid="view-mode"]')),
  report: new ReportPanel({
    title: $('#report-title'),
    table: $('#report-table tbody'),
    json: $('[data-testid="mesh-report"]'),
  }),
};
const viewer = new Viewer(ui.viewport);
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
const quadView = new QuadView(viewer);
const quadPanel = new QuadPanel(
  {
    d: /** @type {HTMLInputElement} */ ($('[data-testid="d-slider"]')),
    dValue: $('[data-testid="d-value"]'),
    relax: /** @type {HTMLInputElement} */ ($('[data-testid="relax-input"]')),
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
    onRemesh: () => requestQuads({ level: Number(complexPanel.el.slider.value) }),
    onExport: (format) => exportQuads(format),
  },
);

// ---- the worker -------------------------------------------------------------------------

let startFailures = 0;
let hasMesh = false;
/** Increases with every load; a reply for an older load is dropped. */
let loadSeq = 0;
let client = startWorker();

function startWorker() {
  const worker = new WorkerClient(
    () => new Worker(new URL('../../wasm/worker.js', import.meta.url), { type: 'module', name: 'eigenquad' }),
    { onDeath: handleWorkerDeath },
  );
  worker.ready.then(({ version }) => {
    // Only a worker that has shown a mesh counts as healthy: one that starts but then
    // dies on the default mesh must not restart forever.
    if (hasMesh) startFailures = 0;
    ui.version.textContent = `core ${version}`;
  }, () => {});
  return worker;
}

/** @param {import('./worker-client.js').WorkerRequestError} error */
function handleWorkerDeath(error) {
  console.warn('eigenquad: the worker stopped:', error.message);
  startFailures += 1;
  if (startFailures >= MAX_START_FAILURES) {
    ui.status.error(`${error.message} (gave up after ${MAX_START_FAILURES} attempts; reload the page to try again)`, error.code);
    return;
  }
  ui.status.error(`${error.message} (restarting the worker)`, error.code);
  // A fresh worker; the page keeps working. Before any mesh was shown, start over.
  setTimeout(() => {
    client = startWorker();
    if (!hasMesh) boot();
  }, 250 * startFailures);
}

// ---- loading meshes ---------------------------------------------------------------------

/**
 * Reads a mesh file in the worker and shows it.
 * @param {string} name  file name; its extension selects the format
 * @param {ArrayBuffer} bytes  the file (transferred to the worker)
 */
async function loadFile(name, bytes) {
  const seq = ++loadSeq;
  ui.status.set('reading', `Reading ${name}…`);
  try {
    const reply = await client.loadMesh(name, bytes);
    if (seq !== loadSeq) return;
    complexSeq += 1; // a complex still on its way belongs to the previous mesh
    complexView.clear();
    complexPanel.reset();
    clearQuads();
    await viewer.showMesh(reply);
    if (seq !== loadSeq) return;
    hasMesh = true;
    ui.report.show(name, reply.report, reply.info, reply.ms);
    const { vertices, faces } = reply.report;
    current = { name, report: reply.report, summary: `${name}: ${vertices.toLocaleString('en-US')} vertices, ${faces.toLocaleString('en-US')} faces` };
  } catch (error) {
    if (seq !== loadSeq) return;
    ui.status.error(`${name}: ${error.message}`, error.code);
    return;
  }
  await showComplex(complexPanel.field);
}

// ---- the Morse-Smale complex of an eigenfield ---------------------------------------------

/** The shown mesh: its name, report and status summary. */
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
  if (current) ui.status.set('done', current.summary + extra);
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
  const reason = whyNoComplex(current.report, field);
  if (reason) {
    complexPanel.note(reason);
    quadPanel.note('No quad mesh without a Morse–Smale complex (see above).');
    await refreshLog(seq);
    if (seq === complexSeq) stopped(reason, 'noComplex');
    return;
  }
  complexPanel.setBusy(true);
  complexPanel.setLog(null);
  ui.status.set('eigenfield', `Eigenfield ${field}: solving…`);
  try {
    const params = { laplacian: 'cotan', band: field };
    const complex = await client.request('complex', { params, field }, [], (p) => {
      if (seq === complexSeq) ui.status.set('eigenfield', `Eigenfield ${field}: ${p.phase}, ${p.operations} solves, ${p.seconds.toFixed(1)} s`);
    });
    if (seq !== complexSeq) return;
    ui.status.set('complex', `Eigenfield ${field}: simplifying the complex…`);
    const level = await client.request('level', { spec: { auto: true } });
    const eigen = await client.request('eigenfield', { index: field });
    const log = await client.request('log', { clear: true });
    if (seq !== complexSeq) return;
    complexView.showComplex(complex);
    complexView.showLevel(level);
    complexPanel.setComplex(complex, eigen.value);
    complexPanel.setLevel(level);
    complexPanel.setLog(log.entries);
    await viewer.present();
    if (seq !== complexSeq) return;
    currentField = field;
    quadLevel = level.steps;
    quadPanel.setControls(true);
  } catch (error) {
    if (seq !== complexSeq) return;
    complexView.clear();
    complexPanel.reset();
    complexPanel.setBusy(false);
    if (client.dead) return; // handleWorkerDeath shows it
    complexPanel.note(`No Morse–Smale complex: ${error.message}`);
    quadPanel.note(`No quad mesh: the Morse–Smale complex failed (${error.message})`);
    await refreshLog(seq);
    if (seq === complexSeq) stopped(`No Morse–Smale complex: ${error.message}`, error.code);
    return;
  } finally {
    if (seq === complexSeq) complexPanel.setBusy(false);
  }
  await requestQuads({ level: quadLevel });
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
  quadView.clear();
  quadPanel.reset();
  for (const key of ['quads', 'quadEdges', 'extraordinary']) delete ui.viewport.dataset[key];
  applyViewMode();
}

/** Quad mesh or eigenfield view, as the 'Show' select says (the eigenfield until quads exist). */
function applyViewMode() {
  const quads = ui.viewMode.value === 'quads' && quadView.shown;
  quadView.setVisible(quads);
  complexView.setHidden(quads);
  if (viewer.wireframe) viewer.wireframe.visible = !quads;
  ui.viewport.dataset.view = quads ? 'quads' : 'eigenfield';
  viewer.present().catch(() => {}); // draws now (and updates data-triangles)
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
      const spec = { level: steps, d: quadPanel.d, relax: quadPanel.relax };
      quadPanel.pending();
      ui.status.set('remesh', `Eigenfield ${currentField}: quad mesh of level ${steps}, d = ${spec.d}…`);
      let reply;
      let log;
      try {
        await client.request('log', { clear: true }); // the log then holds this request only
        reply = await client.request('quadMesh', { spec });
        log = await client.request('log', { clear: true });
      } catch (error) {
        if (seq !== complexSeq) continue; // a new mesh or complex: its own request follows
        if (client.dead) return; // handleWorkerDeath shows it
        if (wantedQuads !== null) continue; // a newer request replaces this one
        shownQuads = null;
        quadView.clear();
        applyViewMode();
        quadPanel.setExports(false);
        quadPanel.note(`No quad mesh of level ${steps}: ${error.message}`);
        stopped(`No quad mesh of level ${steps} at d = ${spec.d}: ${error.message}`, error.code);
        continue;
      }
      if (seq !== complexSeq) continue; // a new mesh or complex: its own request follows
      if (wantedQuads !== null) continue; // the user moved on: show only the latest
      quadLevel = steps;
      shownQuads = reply;
      quadView.show(reply);
      ui.viewport.dataset.quads = String(quadView.stats.quads);
      ui.viewport.dataset.quadEdges = String(quadView.stats.edges);
      ui.viewport.dataset.extraordinary = String(quadView.stats.extraordinary);
      applyViewMode();
      quadPanel.show(reply.report, log.entries);
      await viewer.present();
      if (seq !== complexSeq) continue; // a new mesh or complex: its own request follows
      if (wantedQuads !== null) continue;
      const r = reply.report;
      done(` · eigenfield ${currentField}, ${r.cells} cells, d = ${r.d}: ${r.faces.toLocaleString('en-US')} quads, ${r.irregular_vertices} irregular vertices`);
    }
  } finally {
    quadsRunning = false;
  }
}

/** Saves the shown quad mesh as OBJ (`f a b c d` lines) or ASCII PLY. @param {'obj' | 'ply'} format */
function exportQuads(format) {
  if (!shownQuads || !current) return;
  const { positions, quads, report } = shownQuads;
  const comment = `eigenquad quad mesh of ${current.name}: eigenfield ${report.field}, level ${report.level}, d = ${report.d}, relax ${report.relax}`;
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
let wantedSteps = null;
let levelRunning = false;

/** @param {number} steps */
async function requestLevel(steps) {
  wantedSteps = steps;
  complexPanel.setLog(null);
  if (levelRunning) return;
  levelRunning = true;
  try {
    while (wantedSteps !== null) {
      const target = wantedSteps;
      wantedSteps = null;
      const seq = complexSeq;
      const level = await client.request('level', { spec: { steps: target } });
      const log = await client.request('log', { clear: true });
      if (seq !== complexSeq) break;
      complexView.showLevel(level);
      if (wantedSteps === null) {
        complexPanel.setLevel(level);
        complexPanel.setLog(log.entries);
      }
    }
  } catch (error) {
    if (!client.dead) complexPanel.note(`Could not show that level: ${error.message}`);
  } finally {
    levelRunning = false;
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
ui.viewMode.addEventListener('change', () => applyViewMode());

ui.colourMode.addEventListener('change', () => {
  complexView.setColourMode(/** @type {any} */ (ui.colourMode.value));
  showComplexView(); // the colours are the complex view's
});
// Moving the persistence slider shows the complex: that is what it changes.
complexPanel.el.slider.addEventListener('input', () => showComplexView());

function showComplexView() {
  if (ui.viewMode.value === 'eigenfield') return;
  ui.viewMode.value = 'eigenfield';
  applyViewMode();
}
complexView.setColourMode(/** @type {any} */ (ui.colourMode.value));

boot().catch((error) => {
  console.error('eigenquad: start-up failed', error);
  ui.status.error(`Start-up failed: ${error.message}`);
});

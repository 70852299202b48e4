// The app: wires the worker, the viewer and the panels together.
//
// Every mesh, the built-in bunny included, goes the same way: file bytes -> worker (the
// wasm core reads and analyses them) -> viewer + report panel. The page itself never
// parses mesh files.
import './style.css';
import { Viewer } from './viewer.js';
import { ReportPanel } from './report-panel.js';
import { ComplexView } from './complex-view.js';
import { ComplexPanel } from './complex-panel.js';
import { StatusLine } from './status-line.js';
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
  report: new ReportPanel({
    title: $('#report-title'),
    table: $('#report-table tbody'),
    json: $('[data-testid="report"]'),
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

/** Ends a complex computation: the mesh (and its complex, if any) is on screen. */
function done(extra = '') {
  if (current) ui.status.set('done', current.summary + extra);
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
  const reason = whyNoComplex(current.report, field);
  if (reason) {
    complexPanel.note(reason);
    await refreshLog(seq);
    if (seq === complexSeq) done();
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
    done(` · Morse–Smale complex of eigenfield ${field}`);
  } catch (error) {
    if (seq !== complexSeq) return;
    complexView.clear();
    complexPanel.reset();
    if (client.dead) return; // handleWorkerDeath shows it
    complexPanel.note(`No Morse–Smale complex: ${error.message}`);
    await refreshLog(seq);
    done();
  } finally {
    if (seq === complexSeq) complexPanel.setBusy(false);
  }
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

ui.wireframe.addEventListener('change', () => viewer.setWireframe(ui.wireframe.checked));
viewer.setWireframe(ui.wireframe.checked);

ui.colourMode.addEventListener('change', () => complexView.setColourMode(/** @type {any} */ (ui.colourMode.value)));
complexView.setColourMode(/** @type {any} */ (ui.colourMode.value));

boot().catch((error) => {
  console.error('eigenquad: start-up failed', error);
  ui.status.error(`Start-up failed: ${error.message}`);
});

// The app: wires the worker, the viewer and the panels together.
//
// Every mesh, the built-in bunny included, goes the same way: file bytes -> worker (the
// wasm core reads and analyses them) -> viewer + report panel. The page itself never
// parses mesh files.
import './style.css';
import { Viewer } from './viewer.js';
import { ReportPanel } from './report-panel.js';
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
  report: new ReportPanel({
    title: $('#report-title'),
    table: $('#report-table tbody'),
    json: $('[data-testid="report"]'),
  }),
};
const viewer = new Viewer(ui.viewport);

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
    await viewer.showMesh(reply);
    if (seq !== loadSeq) return;
    hasMesh = true;
    ui.report.show(name, reply.report, reply.info, reply.ms);
    const { vertices, faces } = reply.report;
    ui.status.set('done', `${name}: ${vertices.toLocaleString('en-US')} vertices, ${faces.toLocaleString('en-US')} faces`);
  } catch (error) {
    if (seq !== loadSeq) return;
    ui.status.error(`${name}: ${error.message}`, error.code);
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

boot().catch((error) => {
  console.error('eigenquad: start-up failed', error);
  ui.status.error(`Start-up failed: ${error.message}`);
});

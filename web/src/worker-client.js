// The page's side of the worker protocol (documented in wasm/worker.js): promise-based
// requests matched to their replies by id.
//
// Cancelling: the wasm calls are synchronous inside the worker, so a running eigensolve (or
// quad mesh) cannot be interrupted by a message. cancel() terminates the worker instead:
// every pending request rejects with code 'cancelled' and this client is finished. The page
// (main.js) then starts a new client and sends the current mesh's bytes to it again.

//
// Out of memory: a request that runs the wasm heap out kills the module; the worker replies
// 'error' with code 'outOfMemory' and closes itself. That reply rejects its request and ends
// this client like a crash (onDeath), so the page replaces the worker and keeps working.
//
// Page settings from the address (?maxHeapMB=1024&testHooks=1):
//   maxHeapMB  every 'load' asks the worker to refuse a mesh whose estimated heap need is above
//              this many MB (default: what the 4 GB heap can hold). For machines with less
//              memory to give a tab, and for the tests, which refuse a small mesh this way.
//   testHooks  TEST HOOK (tests/e2e only): enables the worker's test requests and exposes
//              globalThis.eigenquadTestHooks.exhaustMemory() (runs the heap out for real).

/** The settings above, read from the page's address (none outside a page). */
export function pageSettings(search = globalThis.location?.search ?? '') {
  const params = new URLSearchParams(search);
  const mb = Number(params.get('maxHeapMB'));
  return {
    maxHeapBytes: params.has('maxHeapMB') && mb > 0 ? mb * 2 ** 20 : undefined,
    testHooks: params.get('testHooks') === '1',
  };
}

/** An error reply from the worker, or the worker's death while a request was pending. */
export class WorkerRequestError extends Error {
  /** @param {string} code @param {string} message */
  constructor(code, message) {
    super(message);
    this.name = 'WorkerRequestError';
    this.code = code;
  }
}

export class WorkerClient {
  /**
   * @param {() => Worker} createWorker  makes the worker (kept as a function, so the
   *   `new Worker(new URL(...))` pattern stays where the bundler can see it)
   * @param {{ onDeath?: (error: WorkerRequestError) => void }} [options]
   *   onDeath: the worker crashed or could not load its module; this client is finished
   */
  constructor(createWorker, { onDeath } = {}) {
    this.onDeath = onDeath ?? (() => {});
    this.nextId = 1;
    /** @type {Map<number, {resolve: (reply: any) => void, reject: (error: Error) => void, onProgress?: (message: any) => void}>} */
    this.pending = new Map();
    this.dead = null;

    /** Resolves with {version, threads} when the module is loaded; rejects if it never will be. */
    this.ready = new Promise((resolve, reject) => {
      this.resolveReady = resolve;
      this.rejectReady = reject;
    });
    this.ready.catch(() => {}); // callers that never await it must not see an unhandled rejection

    this.settings = pageSettings();
    this.worker = createWorker();
    this.worker.addEventListener('message', (event) => this.handleMessage(event.data));
    if (this.settings.testHooks) {
      // TEST HOOK: see pageSettings. The newest client is the page's current one.
      this.worker.postMessage({ type: 'enableTestHooks' });
      globalThis.eigenquadTestHooks = { exhaustMemory: () => this.request('testExhaustMemory', {}) };
    }
    this.worker.addEventListener('error', (event) => {
      event.preventDefault();
      const where = event.filename ? ` (${event.filename}:${event.lineno})` : '';
      const message = event.message
        ? `The worker failed: ${event.message}${where}`
        : 'The worker failed to start or crashed (its script or module could not run).';
      this.die(new WorkerRequestError('workerDied', message));
    });
    this.worker.addEventListener('messageerror', () => {
      this.die(new WorkerRequestError('workerDied', 'A message from the worker could not be read.'));
    });
  }

  /**
   * Sends a request and resolves with the reply, or rejects with a WorkerRequestError.
   * `progress` messages for the request go to `onProgress` and do not settle it.
   * @param {string} type @param {object} payload @param {Transferable[]} [transfer]
   * @param {(message: any) => void} [onProgress]
   */
  request(type, payload, transfer = [], onProgress = undefined) {
    if (this.dead) return Promise.reject(this.dead);
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject, onProgress });
      try {
        this.worker.postMessage({ ...payload, id, type }, transfer);
      } catch (error) {
        this.pending.delete(id);
        reject(new WorkerRequestError('invalidRequest', `Could not send the request: ${error.message}`));
      }
    });
  }

  /** Read and analyse a mesh file. `bytes` is transferred (detached here). */
  loadMesh(name, bytes) {
    const limits = this.settings.maxHeapBytes === undefined ? {} : { maxHeapBytes: this.settings.maxHeapBytes };
    return this.request('load', { name, bytes, ...limits }, [bytes]);
  }

  terminate() {
    this.die(new WorkerRequestError('terminated', 'The worker was stopped.'), { notify: false });
  }

  /**
   * Stops whatever the worker is computing by terminating it: pending requests reject with
   * code 'cancelled' (onDeath is not called). The client cannot be used afterwards.
   */
  cancel() {
    this.die(new WorkerRequestError('cancelled', 'Cancelled.'), { notify: false });
  }

  /** @param {import('../../wasm/worker.js').WorkerMessage} message */
  handleMessage(message) {
    if (message.type === 'ready') {
      this.resolveReady({ version: message.version, threads: message.threads });
      return;
    }
    if (message.type === 'fatal') {
      this.die(new WorkerRequestError('wasmUnavailable', message.message));
      return;
    }
    const entry = this.pending.get(message.id);
    if (!entry) {
      console.warn('eigenquad: a worker reply matches no pending request', message);
      return;
    }
    if (message.type === 'progress') {
      entry.onProgress?.(message);
      return;
    }
    this.pending.delete(message.id);
    if (message.type === 'error' && message.code === 'outOfMemory') {
      // The module is dead and the worker closing: this request fails, and so does the client.
      const error = new WorkerRequestError(message.code, message.message);
      entry.reject(error);
      this.die(error);
    } else if (message.type === 'error') entry.reject(new WorkerRequestError(message.code, message.message));
    else entry.resolve(message);
  }

  die(error, { notify = true } = {}) {
    if (this.dead) return;
    this.dead = error;
    this.worker.terminate();
    this.rejectReady(error);
    for (const { reject } of this.pending.values()) reject(error);
    this.pending.clear();
    if (notify) this.onDeath(error);
  }
}

// The page's side of the worker protocol (documented in wasm/worker.js): promise-based
// requests matched to their replies by id.
//
// Cancelling: the wasm calls are synchronous inside the worker, so a running eigensolve (or
// quad mesh) cannot be interrupted by a message. cancel() terminates the worker instead:
// every pending request rejects with code 'cancelled' and this client is finished. The page
// (main.js) then starts a new client and sends the current mesh's bytes to it again.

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

    /** Resolves with {version} when the module is loaded; rejects if it never will be. */
    this.ready = new Promise((resolve, reject) => {
      this.resolveReady = resolve;
      this.rejectReady = reject;
    });
    this.ready.catch(() => {}); // callers that never await it must not see an unhandled rejection

    this.worker = createWorker();
    this.worker.addEventListener('message', (event) => this.handleMessage(event.data));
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
    return this.request('load', { name, bytes }, [bytes]);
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
      this.resolveReady({ version: message.version });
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
    if (message.type === 'error') entry.reject(new WorkerRequestError(message.code, message.message));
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

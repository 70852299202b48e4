// The one line that says what the app is doing. Its data-stage attribute is the machine-
// readable state (tests wait on it): loading-wasm, reading, eigenfield, complex, remesh
// (the quad mesh is being made), done (the quad mesh is ready), cancelled (the user stopped a
// running stage), error.

/** The stages during which the worker is computing (and Cancel can stop it). */
export const RUNNING_STAGES = ['reading', 'eigenfield', 'complex', 'remesh'];

export class StatusLine {
  /**
   * @param {HTMLElement} element
   * @param {{onStage?: (stage: string) => void}} [options]  onStage: called after every change of stage
   */
  constructor(element, { onStage } = {}) {
    this.element = element;
    this.onStage = onStage ?? (() => {});
    /** performance.now() when the current stage began (progress updates within a stage keep it) */
    this.since = performance.now();
  }

  /** @param {'loading-wasm' | 'reading' | 'eigenfield' | 'complex' | 'remesh' | 'done' | 'cancelled'} stage @param {string} text */
  set(stage, text) {
    this.enter(stage);
    delete this.element.dataset.code;
    this.element.textContent = text;
    this.onStage(stage);
  }

  /** @param {string} message  shown as is: one sentence a person can act on @param {string} [code] */
  error(message, code) {
    this.enter('error');
    if (code) this.element.dataset.code = code;
    else delete this.element.dataset.code;
    this.element.textContent = message;
    this.onStage('error');
  }

  /** @param {string} stage */
  enter(stage) {
    if (this.element.dataset.stage !== stage) this.since = performance.now();
    this.element.dataset.stage = stage;
  }

  get stage() {
    return this.element.dataset.stage;
  }

  /** Seconds since the current stage began. */
  get seconds() {
    return (performance.now() - this.since) / 1000;
  }

  /** True while the worker computes something Cancel can stop. */
  get running() {
    return RUNNING_STAGES.includes(this.stage ?? '');
  }
}

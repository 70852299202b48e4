// The one line that says what the app is doing. Its data-stage attribute is the machine-
// readable state (tests wait on it): loading-wasm, reading, eigenfield, complex, remesh
// (the quad mesh is being made), done (the quad mesh is ready), error.

export class StatusLine {
  /** @param {HTMLElement} element */
  constructor(element) {
    this.element = element;
  }

  /** @param {'loading-wasm' | 'reading' | 'eigenfield' | 'complex' | 'remesh' | 'done'} stage @param {string} text */
  set(stage, text) {
    this.element.dataset.stage = stage;
    delete this.element.dataset.code;
    this.element.textContent = text;
  }

  /** @param {string} message  shown as is: one sentence a person can act on @param {string} [code] */
  error(message, code) {
    this.element.dataset.stage = 'error';
    if (code) this.element.dataset.code = code;
    else delete this.element.dataset.code;
    this.element.textContent = message;
  }

  get stage() {
    return this.element.dataset.stage;
  }
}

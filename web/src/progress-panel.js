// The progress of a run (a file, an eigenfield or a quad mesh request, until the quad mesh is
// shown or the run fails): the stage that runs now with its time, a bar over the pipeline's
// stages, and afterwards the time of every stage of the last run.
//
// What moves it: the worker's 'progress' messages (the eigensolver's phases, then one notice as
// each later stage starts: complex, optimize, parameterize, resample, relax, snap, orthogonalize, diagonals,
// fit, subdivide, quality; see wasm/worker.js) and the status line's stages (reading). A stage's time is the
// page's wall clock from its start to the next stage's start (what a person waits); the core's
// own seconds for it (the report's timings, or the load reply) are listed next to it.
//
// data-testid="progress": data-state idle | running | complete | failed, data-stage the stage
// (while running), the bar [role=progressbar] with aria-valuenow 0..100; data-testid=
// "progress-times": one li[data-stage][data-ms] per stage of the last run (data-core-s when the
// core reported its time).

/** The pipeline's stages, in order, with a name for people. */
export const PROGRESS_STAGES = [
  ['read', 'Reading the file'],
  ['eigenbasis', 'Eigenbasis (band solve)'],
  ['complex', 'Morse–Smale complex and hierarchy'],
  ['optimize', 'Base complex (cleanup, straightening, slivers)'],
  ['parameterize', 'Parameterization of the cells'],
  ['resample', 'Resampling d × d per cell'],
  ['relax', 'Relaxation'],
  ['snap', 'Feature snapping'],
  ['orthogonalize', 'Squaring the corners'],
  ['diagonals', 'Diagonal alignment'],
  ['fit', 'Fitting to the input'],
  ['subdivide', 'Catmull–Clark'],
  ['quality', 'Quality report'],
];
const ORDER = PROGRESS_STAGES.map(([id]) => id);
const NAMES = Object.fromEntries(PROGRESS_STAGES);

export class ProgressPanel {
  /** @param {{root: HTMLElement, label: HTMLElement, bar: HTMLElement, fill: HTMLElement, times: HTMLElement}} elements */
  constructor(elements) {
    this.el = elements;
    /** @type {{id: string, start: number, end: number | null}[]} the stages of the current run */
    this.stages = [];
    this.runStart = 0;
    this.detail = '';
    /** @type {ReturnType<typeof setInterval> | null} */
    this.timer = null;
    this.setState('idle');
    this.el.label.textContent = 'No run yet.';
    this.setFraction(0);
  }

  get running() {
    return this.el.root.dataset.state === 'running';
  }

  /** @param {'idle' | 'running' | 'complete' | 'failed'} state */
  setState(state) {
    this.el.root.dataset.state = state;
  }

  /** @param {number} fraction in [0, 1] */
  setFraction(fraction) {
    const percent = Math.round(100 * Math.max(0, Math.min(1, fraction)));
    this.el.fill.style.width = `${percent}%`;
    this.el.bar.setAttribute('aria-valuenow', String(percent));
  }

  /**
   * Stage `id` starts (a new run if none is running): now, or at `at` on the page's clock when the
   * caller knows better — the worker's notices of the quad mesh's stages can arrive together
   * after the call, and the core's own seconds since the request place each start (kept between
   * the previous stage's start and now). The same stage again only updates the detail (e.g.
   * the solver's phase and solve count).
   * @param {string} id  one of PROGRESS_STAGES @param {string} [detail] @param {number} [at]
   */
  stage(id, detail = '', at = undefined) {
    if (!NAMES[id]) return;
    const now = performance.now();
    if (!this.running) {
      this.stages = [];
      this.runStart = now;
      this.setState('running');
      this.timer = setInterval(() => this.showLabel(), 100);
    }
    const last = this.stages.at(-1);
    if (!last || last.id !== id) {
      const start = typeof at === 'number' && Number.isFinite(at) ? Math.min(now, Math.max(at, last ? last.start : this.runStart)) : now;
      if (last) last.end = start;
      this.stages.push({ id, start, end: null });
      this.el.root.dataset.stage = id;
      // The bar: stages done over the stages this kind of run goes through (a run that starts
      // later, e.g. a new d, counts from its first stage).
      const first = ORDER.indexOf(this.stages[0].id);
      const here = ORDER.indexOf(id);
      this.setFraction((here - first) / Math.max(1, ORDER.length - first));
    }
    this.detail = detail;
    this.showLabel();
  }

  showLabel() {
    const last = this.stages.at(-1);
    if (!last || !this.running) return;
    const now = performance.now();
    const detail = this.detail ? ` · ${this.detail}` : '';
    this.el.label.textContent = `${NAMES[last.id]}${detail} · ${((now - last.start) / 1000).toFixed(1)} s (run ${((now - this.runStart) / 1000).toFixed(1)} s)`;
  }

  /**
   * The run ended with the quad mesh shown: the bar is full and the stages' times are listed.
   * @param {Record<string, number>} [coreSeconds]  the core's seconds per stage (the report's timings)
   */
  complete(coreSeconds = {}) {
    if (!this.running) return;
    this.finish('complete');
    this.setFraction(1);
    const total = this.stages.length ? this.stages.at(-1).end - this.runStart : 0;
    this.el.label.textContent = `Done in ${(total / 1000).toFixed(2)} s`;
    this.listTimes(coreSeconds);
  }

  /** The run stopped (an error, or Cancel): the bar stays where it was. @param {string} why */
  fail(why) {
    if (!this.running) return;
    const last = this.stages.at(-1);
    this.finish('failed');
    this.el.label.textContent = `Stopped during ${last ? NAMES[last.id].toLowerCase() : 'the run'}: ${why}`;
    this.listTimes({});
  }

  /** @param {'complete' | 'failed'} state */
  finish(state) {
    const now = performance.now();
    const last = this.stages.at(-1);
    if (last && last.end === null) last.end = now;
    if (this.timer !== null) clearInterval(this.timer);
    this.timer = null;
    this.setState(state);
    delete this.el.root.dataset.stage;
  }

  /** @param {Record<string, number>} coreSeconds */
  listTimes(coreSeconds) {
    this.el.times.replaceChildren(...this.stages.map(({ id, start, end }) => {
      const li = document.createElement('li');
      const ms = (end ?? start) - start;
      li.dataset.stage = id;
      li.dataset.ms = String(Math.round(ms));
      const core = coreSeconds[id === 'eigenbasis' ? 'eigenbasis' : id];
      let text = `${NAMES[id]}: ${(ms / 1000).toFixed(2)} s`;
      if (typeof core === 'number') {
        li.dataset.coreS = String(core);
        text += ` (core ${core.toFixed(2)} s)`;
      }
      li.textContent = text;
      return li;
    }));
  }
}

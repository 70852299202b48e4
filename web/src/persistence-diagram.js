// The persistence diagram of the shown complex: one point per cancellation of the hierarchy
// (x: its step, in the order they are applied; y: its persistence |f(saddle) − f(extremum)| as a
// fraction of the field's range, on a log scale), minima pairs blue, maxima pairs red, and the
// effective persistence (the running maximum the hierarchy uses as threshold) as a step line.
// The marker (a vertical line between the last applied and the first remaining cancellation,
// and a horizontal line at the level's threshold) follows the persistence slider; clicking or
// dragging in the diagram moves the slider (it dispatches the slider's own 'input' event, so a
// level change here is the same request as a slider move: no eigensolve).
//
// data-testid="persistence-diagram" is the <svg> (data-steps: the marker's level, data-pairs:
// the number of cancellations); data-testid="persistence-marker" the vertical marker line.

const SVG = 'http://www.w3.org/2000/svg';
const WIDTH = 300;
const HEIGHT = 140;
const PAD = { left: 40, right: 8, top: 10, bottom: 26 };
const TYPE_CLASS = { 0: 'min', 2: 'max' };

/** @param {string} tag @param {Record<string, string | number>} attrs */
function el(tag, attrs = {}, text = '') {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text) node.textContent = text;
  return node;
}

export class PersistenceDiagram {
  /**
   * @param {SVGSVGElement} svg
   * @param {HTMLInputElement} slider  the persistence slider this diagram is linked to
   */
  constructor(svg, slider) {
    this.svg = svg;
    this.slider = slider;
    this.svg.setAttribute('viewBox', `0 0 ${WIDTH} ${HEIGHT}`);
    /** @type {{type: Int8Array, persistence: Float64Array, effectivePersistence: Float64Array} | null} */
    this.pairs = null;
    this.steps = 0;
    this.marker = null;
    this.thresholdLine = null;
    this.dragging = false;
    this.svg.addEventListener('pointerdown', (event) => {
      if (!this.pairs || this.slider.disabled) return;
      this.dragging = true;
      this.svg.setPointerCapture?.(event.pointerId);
      this.fromPointer(event);
    });
    this.svg.addEventListener('pointermove', (event) => {
      if (this.dragging) this.fromPointer(event);
    });
    const stop = () => {
      this.dragging = false;
    };
    this.svg.addEventListener('pointerup', stop);
    this.svg.addEventListener('pointercancel', stop);
    this.svg.addEventListener('keydown', (event) => {
      if (!this.pairs || this.slider.disabled) return;
      const delta = { ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1 }[event.key];
      if (delta === undefined) return;
      event.preventDefault();
      this.setSlider(this.steps + delta);
    });
    this.clear();
  }

  get count() {
    return this.pairs ? this.pairs.persistence.length : 0;
  }

  /** x of the boundary after `steps` cancellations (steps in 0..count). */
  xOfLevel(steps) {
    const n = Math.max(1, this.count);
    return PAD.left + (steps / n) * (WIDTH - PAD.left - PAD.right);
  }

  /** x of cancellation i (0-based): the middle of its column. */
  xOfPair(i) {
    return (this.xOfLevel(i) + this.xOfLevel(i + 1)) / 2;
  }

  /** @param {PointerEvent} event */
  fromPointer(event) {
    const box = this.svg.getBoundingClientRect();
    if (box.width === 0) return;
    const vx = ((event.clientX - box.left) / box.width) * WIDTH;
    const n = this.count;
    const steps = Math.round(((vx - PAD.left) / (WIDTH - PAD.left - PAD.right)) * n);
    this.setSlider(Math.max(0, Math.min(n, steps)));
  }

  /** Moves the slider as a person would: its value, then its 'input' event (main.js does the rest). */
  setSlider(steps) {
    const n = this.count;
    const s = Math.max(0, Math.min(n, steps));
    if (String(s) === this.slider.value) return;
    this.slider.value = String(s);
    this.slider.dispatchEvent(new Event('input', { bubbles: true }));
  }

  clear() {
    this.pairs = null;
    this.steps = 0;
    this.svg.replaceChildren(el('text', { x: WIDTH / 2, y: HEIGHT / 2, class: 'empty', 'text-anchor': 'middle' }, 'no complex'));
    this.svg.dataset.pairs = '0';
    delete this.svg.dataset.steps;
    this.marker = null;
    this.thresholdLine = null;
  }

  /** A new complex. @param {{type: Int8Array, persistence: Float64Array, effectivePersistence: Float64Array}} pairs */
  setPairs(pairs) {
    this.pairs = pairs;
    const svg = this.svg;
    svg.replaceChildren();
    const n = pairs.persistence.length;
    svg.dataset.pairs = String(n);
    if (n === 0) {
      svg.append(el('text', { x: WIDTH / 2, y: HEIGHT / 2, class: 'empty', 'text-anchor': 'middle' }, 'no cancellation: the raw complex is the only level'));
      this.marker = null;
      return;
    }
    let lo = Infinity;
    let hi = 0;
    for (const v of pairs.persistence) {
      if (v > 0) lo = Math.min(lo, v);
      hi = Math.max(hi, v);
    }
    if (!Number.isFinite(lo)) lo = 1e-6;
    hi = Math.max(hi, lo * 10);
    const logLo = Math.floor(Math.log10(lo));
    const logHi = Math.ceil(Math.log10(hi));
    this.floor = 10 ** logLo;
    const bottom = HEIGHT - PAD.bottom;
    this.y = (v) => {
      const t = (Math.log10(Math.max(v, this.floor)) - logLo) / (logHi - logLo || 1);
      return bottom - t * (bottom - PAD.top);
    };

    // Axes: decades on y, the step count on x.
    svg.append(el('line', { x1: PAD.left, y1: bottom, x2: WIDTH - PAD.right, y2: bottom, class: 'axis' }));
    svg.append(el('line', { x1: PAD.left, y1: PAD.top, x2: PAD.left, y2: bottom, class: 'axis' }));
    const decades = logHi - logLo;
    const stride = Math.max(1, Math.ceil(decades / 4));
    for (let e = logLo; e <= logHi; e += stride) {
      const yy = this.y(10 ** e);
      svg.append(el('line', { x1: PAD.left, y1: yy, x2: WIDTH - PAD.right, y2: yy, class: 'grid' }));
      svg.append(el('text', { x: PAD.left - 4, y: yy + 3, class: 'tick', 'text-anchor': 'end' }, `1e${e}`));
    }
    svg.append(el('text', { x: PAD.left, y: HEIGHT - 3, class: 'tick' }, '0'));
    svg.append(el('text', { x: WIDTH - PAD.right, y: HEIGHT - 3, class: 'tick', 'text-anchor': 'end' }, String(n)));
    svg.append(el('text', { x: (PAD.left + WIDTH - PAD.right) / 2, y: HEIGHT - 3, class: 'axis-label', 'text-anchor': 'middle' }, 'cancellation step'));

    // Effective persistence: a step line over the columns.
    let d = '';
    for (let i = 0; i < n; i++) {
      const yy = this.y(pairs.effectivePersistence[i]).toFixed(1);
      d += `${i === 0 ? 'M' : 'L'}${this.xOfLevel(i).toFixed(1)},${yy}L${this.xOfLevel(i + 1).toFixed(1)},${yy}`;
    }
    svg.append(el('path', { d, class: 'effective' }));

    // One point per cancellation.
    const r = n > 150 ? 1.6 : n > 60 ? 2.2 : 2.8;
    for (let i = 0; i < n; i++) {
      const dot = el('circle', {
        cx: this.xOfPair(i).toFixed(1),
        cy: this.y(pairs.persistence[i]).toFixed(1),
        r,
        class: `pair ${TYPE_CLASS[pairs.type[i]] ?? 'max'}`,
      });
      svg.append(dot);
    }

    // Marker and threshold, moved by setLevel.
    this.thresholdLine = el('line', { x1: PAD.left, x2: WIDTH - PAD.right, y1: bottom, y2: bottom, class: 'threshold' });
    this.marker = el('line', { x1: PAD.left, x2: PAD.left, y1: PAD.top - 4, y2: bottom, class: 'marker', 'data-testid': 'persistence-marker' });
    this.applied = el('rect', { x: PAD.left, y: PAD.top, width: 0, height: bottom - PAD.top, class: 'applied' });
    svg.insertBefore(this.applied, svg.firstChild);
    svg.append(this.thresholdLine, this.marker);
    this.setLevel(this.steps);
  }

  /** The shown level (the slider's value): moves the marker. @param {number} steps */
  setLevel(steps) {
    this.steps = steps;
    this.svg.dataset.steps = String(steps);
    if (!this.marker || !this.pairs) return;
    const xx = this.xOfLevel(Math.min(steps, this.count));
    this.marker.setAttribute('x1', xx.toFixed(1));
    this.marker.setAttribute('x2', xx.toFixed(1));
    this.marker.setAttribute('data-steps', String(steps));
    this.applied.setAttribute('width', Math.max(0, xx - PAD.left).toFixed(1));
    const bottom = HEIGHT - PAD.bottom;
    const yy = steps > 0 ? this.y(this.pairs.effectivePersistence[steps - 1]) : bottom;
    this.thresholdLine.setAttribute('y1', yy.toFixed(1));
    this.thresholdLine.setAttribute('y2', yy.toFixed(1));
  }
}

// The spectrum strip: the eigenvalues λ_j computed so far for the shown mesh, plotted against
// the spectrum index j, with Weyl's law λ_j ≈ 4πj / area as a dashed line (area: the mesh
// report's surface_area). The page solves in band mode (a window of about 12 eigenpairs around
// the chosen field), so the strip shows the windows computed so far, each point labelled with
// its index; the chosen field is highlighted. Clicking (or pressing Enter on) a point picks that
// field, through the same path as editing the eigenfield number.
//
// data-testid="spectrum-strip" is the <svg>; its points are <circle data-index=j data-value=λ>,
// and the svg's data-field / data-count say which field is highlighted and how many values are
// known (for tests).

const SVG = 'http://www.w3.org/2000/svg';
const WIDTH = 300;
const HEIGHT = 128;
const PAD = { left: 40, right: 8, top: 10, bottom: 30 };

/** @param {string} tag @param {Record<string, string | number>} attrs */
function el(tag, attrs = {}, text = '') {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text) node.textContent = text;
  return node;
}

/** Short number for an axis label. @param {number} v */
function short(v) {
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1000 || a < 0.01) return v.toExponential(1).replace('e+', 'e');
  return String(Number(v.toPrecision(2)));
}

export class SpectrumStrip {
  /**
   * @param {SVGSVGElement} svg  the strip
   * @param {HTMLElement} caption  the line under it: the chosen field's λ, Weyl's estimate and counts
   * @param {{onPick: (field: number) => void, minField: number, maxField: number}} options
   */
  constructor(svg, caption, { onPick, minField, maxField }) {
    this.svg = svg;
    this.caption = caption;
    this.onPick = onPick;
    this.minField = minField;
    this.maxField = maxField;
    this.svg.setAttribute('viewBox', `0 0 ${WIDTH} ${HEIGHT}`);
    /** @type {Map<number, number>} spectrum index -> eigenvalue, for the shown mesh */
    this.values = new Map();
    this.area = 0;
    this.field = -1;
    this.counts = null;
    this.busy = false;
    this.svg.addEventListener('click', (event) => {
      const target = /** @type {Element} */ (event.target).closest?.('[data-index]');
      if (target) this.pick(Number(target.getAttribute('data-index')));
    });
    this.svg.addEventListener('keydown', (event) => {
      const target = /** @type {Element} */ (event.target).closest?.('[data-index]');
      if (target && (event.key === 'Enter' || event.key === ' ')) {
        event.preventDefault();
        this.pick(Number(target.getAttribute('data-index')));
      }
    });
    this.reset();
  }

  /** @param {number} j */
  pick(j) {
    if (this.busy || !Number.isInteger(j) || j < this.minField || j > this.maxField || j === this.field) return;
    this.onPick(j);
  }

  /** A new mesh: nothing known. @param {number} area  its surface area (0: unknown) */
  reset(area = 0) {
    this.values.clear();
    this.area = area;
    this.field = -1;
    this.counts = null;
    this.draw();
  }

  /** While a complex is computed: no picking (the field input is disabled too). @param {boolean} busy */
  setBusy(busy) {
    this.busy = busy;
    this.svg.classList.toggle('busy', busy);
  }

  /**
   * Adds a computed window of the spectrum.
   * @param {number} firstIndex @param {ArrayLike<number>} values
   */
  addValues(firstIndex, values) {
    for (let i = 0; i < values.length; i++) this.values.set(firstIndex + i, values[i]);
  }

  /**
   * The chosen field and the counts of its complex: raw (level 0) and at the shown level.
   * @param {number} field
   * @param {{raw: {minima: number, saddles: number, maxima: number}, level: {minima: number, saddles: number, maxima: number, steps: number} | null} | null} counts
   */
  setField(field, counts) {
    this.field = field;
    this.counts = counts;
    this.draw();
  }

  /** @param {{minima: number, saddles: number, maxima: number, steps: number}} level  the shown level's counts */
  setLevel(level) {
    if (!this.counts) return;
    this.counts = { ...this.counts, level };
    this.writeCaption();
  }

  draw() {
    const svg = this.svg;
    svg.replaceChildren();
    const entries = [...this.values.entries()].sort((a, b) => a[0] - b[0]);
    svg.dataset.count = String(entries.length);
    svg.dataset.field = String(this.field);
    this.writeCaption();
    if (entries.length === 0) {
      svg.append(el('text', { x: WIDTH / 2, y: HEIGHT / 2, class: 'empty', 'text-anchor': 'middle' }, 'no eigenvalues computed yet'));
      return;
    }
    const jMin = Math.max(0, Math.min(entries[0][0], this.field >= 0 ? this.field : Infinity) - 1);
    const jMax = Math.max(entries[entries.length - 1][0], this.field) + 1;
    const weyl = (j) => (this.area > 0 ? (4 * Math.PI * j) / this.area : NaN);
    let yMax = Math.max(...entries.map(([, v]) => v));
    if (this.area > 0) yMax = Math.max(yMax, weyl(jMax));
    yMax = yMax > 0 ? yMax * 1.08 : 1;
    const x = (j) => PAD.left + ((j - jMin) / (jMax - jMin)) * (WIDTH - PAD.left - PAD.right);
    const y = (v) => HEIGHT - PAD.bottom - (v / yMax) * (HEIGHT - PAD.top - PAD.bottom);
    const bottom = HEIGHT - PAD.bottom;

    // Axes with a few ticks.
    svg.append(el('line', { x1: PAD.left, y1: bottom, x2: WIDTH - PAD.right, y2: bottom, class: 'axis' }));
    svg.append(el('line', { x1: PAD.left, y1: PAD.top, x2: PAD.left, y2: bottom, class: 'axis' }));
    for (const v of [0, yMax / 2, yMax / 1.08]) {
      svg.append(el('text', { x: PAD.left - 4, y: y(v) + 3, class: 'tick', 'text-anchor': 'end' }, short(v)));
    }
    svg.append(el('text', { x: 4, y: PAD.top + 6, class: 'axis-label' }, 'λ'));
    svg.append(el('text', { x: WIDTH - PAD.right, y: HEIGHT - 3, class: 'axis-label', 'text-anchor': 'end' }, 'index j'));

    // Weyl's law.
    if (this.area > 0) {
      svg.append(el('line', { x1: x(jMin), y1: y(weyl(jMin)), x2: x(jMax), y2: y(weyl(jMax)), class: 'weyl' }));
      svg.append(el('text', { x: x(jMax) - 2, y: Math.max(PAD.top + 8, y(weyl(jMax)) - 4), class: 'weyl-label', 'text-anchor': 'end' }, '4πj / area'));
    }

    // Index labels under the axis: every point when there is room, else every k-th (and the field).
    const spacing = (WIDTH - PAD.left - PAD.right) / Math.max(1, jMax - jMin);
    const every = Math.max(1, Math.ceil(14 / spacing));
    for (const [j, v] of entries) {
      const chosen = j === this.field;
      const pickable = j >= this.minField && j <= this.maxField;
      const cx = x(j);
      if (chosen || j % every === 0) {
        svg.append(el('text', { x: cx, y: bottom + 11, class: chosen ? 'index chosen' : 'index', 'text-anchor': 'middle' }, String(j)));
      }
      const point = el('circle', {
        cx,
        cy: y(v),
        r: chosen ? 5 : 3.2,
        class: `eigenvalue-point${chosen ? ' chosen' : ''}${pickable ? ' pickable' : ''}`,
        'data-index': j,
        'data-value': v,
      });
      if (pickable) {
        point.setAttribute('tabindex', '0');
        point.setAttribute('role', 'button');
        point.setAttribute('aria-label', `eigenfield ${j}, λ = ${Number(v.toPrecision(4))}`);
      }
      point.append(el('title', {}, `λ${j} = ${Number(v.toPrecision(5))}${this.area > 0 ? ` (Weyl: ${Number(weyl(j).toPrecision(3))})` : ''}${pickable && !chosen ? ' · click to pick' : ''}`));
      svg.append(point);
    }
  }

  writeCaption() {
    const v = this.values.get(this.field);
    if (this.field < 0 || v === undefined) {
      this.caption.replaceChildren();
      return;
    }
    const first = `λ${this.field} = ${Number(v.toPrecision(4))}`
      + (this.area > 0 ? ` (Weyl's estimate 4πj / area: ${Number(((4 * Math.PI * this.field) / this.area).toPrecision(3))})` : '');
    const lines = [first];
    const c = this.counts;
    const counts = (x) => `${x.minima} min · ${x.saddles} saddles · ${x.maxima} max`;
    if (c) {
      lines.push(`Field ${this.field}, raw: ${counts(c.raw)}`);
      if (c.level) lines.push(`Level ${c.level.steps}: ${counts(c.level)}`);
    }
    this.caption.replaceChildren(...lines.map((text) => {
      const line = document.createElement('span');
      line.className = 'caption-line';
      line.textContent = text;
      return line;
    }));
  }
}

// The side panel's Morse-Smale complex section: the eigenfield number, the persistence
// slider (one step = one cancellation), the counts of the shown level, the eigenvalue, a
// note when there is no complex (and why), and the worker's stage log of the last request.
//
// data-testid="complex-counts" holds the counts as JSON (and data-split-saddles: the shown
// level's saddles that are pieces of a split multi-saddle, paper Sec. 3.1), data-testid="stage-log"
// the last request's stage log as JSON (empty while a request is running): both for tests.

export const FIELD_MIN = 1;
export const FIELD_MAX = 60;

export class ComplexPanel {
  /**
   * @param {{field: HTMLInputElement, slider: HTMLInputElement, sliderValue: HTMLElement,
   *   eigenvalue: HTMLElement, counts: HTMLElement, countsTable: HTMLElement, note: HTMLElement,
   *   log: HTMLElement}} elements
   * @param {{onField: (field: number) => void, onSteps: (steps: number) => void}} handlers
   */
  constructor(elements, { onField, onSteps }) {
    this.el = elements;
    this.el.field.min = String(FIELD_MIN);
    this.el.field.max = String(FIELD_MAX);
    this.el.field.addEventListener('change', () => {
      const value = Math.round(Number(this.el.field.value));
      if (!Number.isFinite(value)) return;
      const field = Math.min(FIELD_MAX, Math.max(FIELD_MIN, value));
      this.el.field.value = String(field);
      onField(field);
    });
    this.el.slider.addEventListener('input', () => {
      const steps = Number(this.el.slider.value);
      this.el.sliderValue.textContent = `${steps} / ${this.el.slider.max}`;
      onSteps(steps);
    });
    this.reset();
  }

  /** The eigenfield number asked for. */
  get field() {
    return Math.min(FIELD_MAX, Math.max(FIELD_MIN, Math.round(Number(this.el.field.value)) || 16));
  }

  /** No complex: controls off, counts empty. */
  reset() {
    this.el.slider.disabled = true;
    this.el.slider.min = '0';
    this.el.slider.max = '0';
    this.el.slider.value = '0';
    this.el.sliderValue.textContent = '—';
    this.el.eigenvalue.textContent = 'λ = —';
    this.el.counts.textContent = '';
    delete this.el.counts.dataset.splitSaddles;
    this.el.countsTable.replaceChildren();
    this.note('');
  }

  /** @param {boolean} busy  while computing a complex: no input */
  setBusy(busy) {
    this.el.field.disabled = busy;
    if (busy) this.el.slider.disabled = true;
  }

  /** @param {string} text  why there is no complex ('' hides the note) */
  note(text) {
    this.el.note.textContent = text;
    this.el.note.hidden = text === '';
  }

  /**
   * A new complex: the slider spans its hierarchy.
   * @param {{steps: number, index: number}} complex @param {number} eigenvalue
   */
  setComplex(complex, eigenvalue) {
    this.el.slider.max = String(complex.steps);
    this.el.slider.disabled = complex.steps === 0;
    this.el.eigenvalue.textContent = `λ${subscript(complex.index)} = ${Number(eigenvalue.toPrecision(6))}`;
  }

  /** @param {{steps: number, minima: number, saddles: number, maxima: number, cells: number, splitSaddles?: number}} level */
  setLevel(level) {
    this.el.slider.value = String(level.steps);
    this.el.sliderValue.textContent = `${level.steps} / ${this.el.slider.max}`;
    const { minima, saddles, maxima } = level;
    const splitSaddles = level.splitSaddles ?? 0;
    const counts = {
      minima,
      saddles,
      maxima,
      cells: 2 * saddles,
      euler: minima - saddles + maxima,
      steps: level.steps,
      splitSaddles,
    };
    this.el.counts.dataset.splitSaddles = String(splitSaddles);
    this.el.counts.textContent = JSON.stringify(counts);
    const rows = [
      ['Minima', minima, 'min'],
      ['Saddles', saddles, 'saddle'],
      ['of them split from multi-saddles', splitSaddles, 'split'],
      ['Maxima', maxima, 'max'],
      ['χ = min − saddles + max', counts.euler, ''],
      ['Cells = 2 × saddles', counts.cells, ''],
    ];
    this.el.countsTable.replaceChildren(
      ...rows.map(([label, value, swatch]) => {
        const row = document.createElement('tr');
        const th = document.createElement('th');
        th.scope = 'row';
        if (swatch) {
          const dot = document.createElement('span');
          dot.className = `swatch swatch-${swatch}`;
          th.append(dot);
        }
        th.append(String(label));
        const td = document.createElement('td');
        td.textContent = Number(value).toLocaleString('en-US');
        row.append(th, td);
        return row;
      }),
    );
  }

  /** @param {{stage: string, seconds: number, detail: string}[] | null} entries  null: a request is running */
  setLog(entries) {
    this.el.log.textContent = entries ? JSON.stringify(entries, null, 1) : '';
  }
}

/** @param {number} n */
function subscript(n) {
  return String(n).replace(/\d/g, (d) => '₀₁₂₃₄₅₆₇₈₉'[Number(d)]);
}

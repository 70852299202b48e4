// The stage stepper: one button per stage of the method, from the raw Morse-Smale complex to the
// Catmull-Clark refined quad mesh, each with a paragraph for a learner (what the stage does,
// what the numbers mean) and a line of the current numbers. Choosing a step asks main.js to
// show that stage (onStep); main.js says which steps are available (a complex, a quad mesh).
//
// data-testid="stage-stepper" holds the buttons (data-step=id, aria-pressed on the chosen one),
// data-testid="stage-explanation" the paragraph, data-testid="stage-numbers" the numbers line.

/**
 * @typedef {'raw' | 'simplified' | 'base' | 'parameterized' | 'quads' | 'subdivided'} StepId
 * @type {{id: StepId, label: string, needs: 'complex' | 'quads', text: string}[]}
 */
export const STEPS = [
  {
    id: 'raw',
    label: 'Raw complex',
    needs: 'complex',
    text: 'An eigenfunction of the Laplace–Beltrami operator is a smooth wave on the surface. Its Morse–Smale '
      + 'complex joins every saddle to two minima along steepest-descent paths (blue arcs) and to two maxima '
      + 'along steepest-ascent paths (orange arcs). The arcs cut the surface into cells, each with one minimum, '
      + 'one maximum and two saddles: a quadrilateral. This is level 0 of the hierarchy, every critical point of '
      + 'the piecewise-linear field, noise included.',
  },
  {
    id: 'simplified',
    label: 'Simplified',
    needs: 'complex',
    text: 'Cancellation removes a saddle together with a neighbouring extremum, lowest persistence first '
      + '(persistence = the height difference of the pair, as a fraction of the field\'s range). Each step keeps '
      + 'min − saddles + max = χ and leaves cells = 2 × saddles. The persistence slider and diagram choose how many '
      + 'cancellations to apply; the auto level stops at the largest gap in persistence, where noise ends.',
  },
  {
    id: 'base',
    label: 'Base complex',
    needs: 'quads',
    text: 'The simplified complex becomes the base complex of the quad mesh: its arcs are cleaned up, '
      + 'separated and straightened into shortest paths on the surface (keeping every cell a disk), so that each '
      + 'cell is a well-shaped quadrilateral patch. Shown: the optimized arcs on the input surface.',
  },
  {
    id: 'parameterized',
    label: 'Parameterized',
    needs: 'quads',
    text: 'Each cell is cut open and mapped onto the unit square (mean-value coordinates, corners at the '
      + 'cell\'s minimum, saddle, maximum, saddle); a d × d grid in the square, mapped back, gives d² quads per '
      + 'cell, conforming across shared arcs. The page cannot show the parameterization itself (the WASM API does '
      + 'not export it): shown is its d × d sampling without relaxation.',
  },
  {
    id: 'quads',
    label: 'Quad mesh',
    needs: 'quads',
    text: 'The d × d grids of all cells form one closed quad mesh; tangential relaxation (the Relax count) '
      + 'moves vertices along the surface towards evenly shaped quads. Irregular vertices (valence ≠ 4) sit only '
      + 'at the base complex\'s corners: cyan dots valence 3, magenta 5 or more.',
  },
  {
    id: 'subdivided',
    label: 'Catmull–Clark',
    needs: 'quads',
    text: 'One step of Catmull–Clark subdivision splits every quad into four and smooths the positions: '
      + 'the mesh converges to a smooth limit surface, and stays all quads with the same irregular vertices. '
      + 'Subdivision smooths towards the limit surface, so it drifts a little from the input (see Hausdorff).',
  },
];

export class StageStepper {
  /**
   * @param {{root: HTMLElement, explanation: HTMLElement, numbers: HTMLElement}} elements
   * @param {{onStep: (id: StepId) => void}} handlers
   */
  constructor({ root, explanation, numbers }, { onStep }) {
    this.root = root;
    this.explanation = explanation;
    this.numbers = numbers;
    this.onStep = onStep;
    /** @type {StepId | null} */
    this.step = null;
    this.available = { complex: false, quads: false };
    /** @type {Map<StepId, HTMLButtonElement>} */
    this.buttons = new Map();
    for (const [i, s] of STEPS.entries()) {
      const button = document.createElement('button');
      button.type = 'button';
      button.className = 'step';
      button.dataset.step = s.id;
      button.setAttribute('aria-pressed', 'false');
      button.innerHTML = `<span class="step-number">${i + 1}</span> ${s.label}`;
      button.addEventListener('click', () => {
        if (!button.disabled) this.onStep(s.id);
      });
      this.buttons.set(s.id, button);
      root.append(button);
    }
    this.setAvailable({ complex: false, quads: false });
    this.select(null);
  }

  /** @param {{complex: boolean, quads: boolean}} available */
  setAvailable(available) {
    this.available = available;
    for (const s of STEPS) this.buttons.get(s.id).disabled = !available[s.needs];
  }

  /** Marks a step as shown and explains it (null: none). @param {StepId | null} id */
  select(id) {
    this.step = id;
    for (const [key, button] of this.buttons) button.setAttribute('aria-pressed', String(key === id));
    const s = STEPS.find((x) => x.id === id);
    this.root.dataset.step = id ?? '';
    this.explanation.textContent = s ? s.text : (this.available.complex ? 'Pick a stage to see what it does.' : 'The stages can be explored once a Morse–Smale complex has been computed.');
    if (!s) this.setNumbers('');
  }

  /** @param {string} text  the shown stage's numbers */
  setNumbers(text) {
    this.numbers.textContent = text;
    this.numbers.hidden = text === '';
  }
}

// The stage stepper: one button per stage of the method, from the raw Morse-Smale complex to the
// Catmull-Clark refined quad mesh, each with a paragraph for a learner (what the stage does,
// what the numbers mean) and a line of the current numbers. Choosing a step asks main.js to
// show that stage (onStep); main.js says which steps are available (a complex, a quad mesh).
//
// data-testid="stage-stepper" holds the buttons (data-step=id, aria-pressed on the chosen one),
// data-testid="stage-explanation" the paragraph, data-testid="stage-numbers" the numbers line.

/**
 * @typedef {'raw' | 'simplified' | 'merged' | 'straightened' | 'parameterized' | 'quads' | 'subdivided'} StepId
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
      + 'the piecewise-linear field, noise included. Where the field has a multi-saddle (a vertex around which it '
      + 'goes up and down more than twice, like a monkey saddle), the complex splits it into simple saddles; '
      + 'those carry a yellow ring.',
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
    id: 'merged',
    label: 'Slivers merged',
    needs: 'quads',
    text: 'A cell whose two saddles lie close together, compared with the distance from its minimum to its '
      + 'maximum, is a sliver: a long thin quadrilateral whose grid would be squashed. The optimizer measures every '
      + 'cell (the ratio of its saddle diagonal to its extremum diagonal: 1 for a square) and merges the two '
      + 'saddles of each cell under the threshold into one saddle of valence 6 (magenta dot; the saddle it '
      + 'absorbed is the grey dot): the sliver disappears and its three neighbours share its area. Cells can only '
      + 'be measured once the arcs no longer run together, so the arcs are separated and straightened a first '
      + 'time before; shown are the arcs right after merging.',
  },
  {
    id: 'straightened',
    label: 'Straightened',
    needs: 'quads',
    text: 'The arcs of a discrete Morse–Smale complex follow mesh edges, so they zig-zag, and after '
      + 'simplification several arcs share one detour. The optimizer reroutes each arc as the shortest path on the '
      + 'surface from its saddle to its extremum through its two cells, and keeps a move only when both cells stay '
      + 'quadrilateral disks; passes over all arcs repeat until the total length stops falling. The result is the '
      + 'base complex of the quad mesh. Shown: the straightened arcs over the arcs before rerouting (thin, dark).',
  },
  {
    id: 'parameterized',
    label: 'Parameterized',
    needs: 'quads',
    text: 'Each cell, cut open along its four arcs, is mapped onto the unit square: minimum to (0, 0), the '
      + 'saddles to (1, 0) and (0, 1), maximum to (1, 1), the sides by arc length and the inside by mean value '
      + 'weights, which make the map one-to-one. Shown: an 8 × 8 checkerboard of each cell\'s square coordinates, '
      + 'tinted per cell. Checks of even size mean an even map; a d × d grid in the square, mapped back, gives the '
      + 'cell\'s d² quads, and neighbouring cells meet along their shared arcs.',
  },
  {
    id: 'quads',
    label: 'Quad mesh',
    needs: 'quads',
    text: 'The d × d grids of all cells form one closed quad mesh; tangential relaxation (the Relax count) '
      + 'moves vertices along the surface towards evenly shaped quads, then the Square count of orthogonality steps '
      + 'pulls each corner towards 90°. Irregular vertices (valence ≠ 4) sit only '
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

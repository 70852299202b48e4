// The side panel's quad mesh section: the d slider (re-resamples the same base complex), the
// relaxation and orthogonality iterations, feature snapping and fitting (on/off), "Remesh this level" (the persistence slider's level), the export
// buttons, a table of the quality report, a note on failure, and as JSON for tests:
// data-testid="report" the quality report (the CLI's `remesh --report` keys; empty while a
// quad mesh is being made or when there is none) and data-testid="quad-log" the stage log of
// the last quad mesh request.

const integer = (v) => (typeof v === 'number' ? v.toLocaleString('en-US') : '—');
const decimal = (v, digits = 3) => (typeof v === 'number' ? Number(v.toPrecision(digits)).toLocaleString('en-US') : '—');
const percent = (v) => (typeof v === 'number' ? `${(100 * v).toPrecision(3)} %` : '—');
const seconds = (t) => (typeof t === 'number' ? `${(1000 * t).toFixed(t < 0.01 ? 1 : 0)} ms` : '—');

/** @type {{label: string, value: (r: any) => string}[]} */
const ROWS = [
  { label: 'Quads', value: (r) => integer(r.faces) },
  { label: 'Base cells', value: (r) => integer(r.cells) },
  { label: 'Level · d · relax · square', value: (r) => `${r.level} · ${r.d} · ${r.relax} · ${r.orthogonalize ?? 0}` },
  { label: 'Pure quad · closed · manifold', value: (r) => [r.pure_quad, r.closed, r.manifold].map((b) => (b ? 'yes' : 'no')).join(' · ') },
  { label: 'Genus', value: (r) => integer(r.genus) },
  { label: 'Irregular vertices', value: (r) => integer(r.irregular_vertices) },
  {
    label: 'Mean |angle − 90°|',
    value: (r) => (typeof r.angle_mean_deviation_deg !== 'number' ? '—'
      : typeof r.angle_mean_deviation_before_orthogonalize_deg === 'number'
        ? `${r.angle_mean_deviation_deg.toFixed(1)}° (${r.angle_mean_deviation_before_orthogonalize_deg.toFixed(1)}° before squaring)`
        : `${r.angle_mean_deviation_deg.toFixed(1)}°`),
  },
  { label: 'Min scaled Jacobian', value: (r) => decimal(r.scaled_jacobian_min) },
  { label: 'Hausdorff (of bbox diagonal)', value: (r) => percent(r.hausdorff) },
  { label: 'optimize · parameterize · resample', value: (r) => ['optimize', 'parameterize', 'resample'].map((k) => seconds(r.timings?.[k])).join(' · ') },
  { label: 'Snapped corners', value: (r) => (r.snap > 0 ? `${integer(r.snapped)} (at ${percent(r.snap)})` : 'off') },
  { label: 'Quads drawn along their other diagonal', value: (r) => integer(r.rotated_quads) },
  { label: 'Fitted offsets (max, of bbox diagonal)', value: (r) => (r.fit > 0 && r.fitted ? percent(r.fitted.max_offset) : 'off') },
  { label: 'relax · snap · square · diagonals · fit · quality', value: (r) => ['relax', 'snap', 'orthogonalize', 'diagonals', 'fit', 'quality'].map((k) => seconds(r.timings?.[k])).join(' · ') },
];

/** Feature snapping's tolerance when the toggle is on (a fraction of the bounding-box diagonal). */
export const SNAP_TOLERANCE = 0.004;
/** Fitting rounds when the toggle is on (the README's figures are for 3). */
export const FIT_ROUNDS = 3;

export const D_MIN = 1;
export const D_MAX = 32;
export const DEFAULT_D = 12;
export const DEFAULT_RELAX = 10;
/** Orthogonality iterations after the relaxation when the input is unreadable (the page's field says 20, the CLI's default). */
export const DEFAULT_SQUARE = 20;

export class QuadPanel {
  /**
   * @param {{d: HTMLInputElement, dValue: HTMLElement, relax: HTMLInputElement, square: HTMLInputElement, snap: HTMLInputElement, fit: HTMLInputElement, remesh: HTMLButtonElement,
   *   exportObj: HTMLButtonElement, exportPly: HTMLButtonElement, table: HTMLElement, note: HTMLElement,
   *   report: HTMLElement, log: HTMLElement}} elements
   * @param {{onD: (d: number) => void, onSnap: () => void, onFit: () => void, onRemesh: () => void, onExport: (format: 'obj' | 'ply') => void}} handlers
   */
  constructor(elements, { onD, onSnap, onFit, onRemesh, onExport }) {
    this.el = elements;
    this.el.d.min = String(D_MIN);
    this.el.d.max = String(D_MAX);
    this.el.d.value = String(DEFAULT_D);
    this.el.dValue.textContent = String(DEFAULT_D);
    this.el.d.addEventListener('input', () => {
      this.el.dValue.textContent = this.el.d.value;
      onD(this.d);
    });
    this.el.relax.addEventListener('change', () => {
      this.el.relax.value = String(this.relax);
      onRemesh();
    });
    this.el.square.addEventListener('change', () => {
      this.el.square.value = String(this.square);
      onRemesh();
    });
    this.el.snap.addEventListener('change', () => onSnap());
    this.el.fit.addEventListener('change', () => onFit());
    this.el.remesh.addEventListener('click', () => onRemesh());
    this.el.exportObj.addEventListener('click', () => onExport('obj'));
    this.el.exportPly.addEventListener('click', () => onExport('ply'));
    this.reset();
  }

  get d() {
    return Math.min(D_MAX, Math.max(D_MIN, Math.round(Number(this.el.d.value)) || DEFAULT_D));
  }

  get relax() {
    const value = Math.round(Number(this.el.relax.value));
    return Number.isFinite(value) ? Math.min(200, Math.max(0, value)) : DEFAULT_RELAX;
  }

  /** Orthogonality iterations after the relaxation (0: none), 0..200. */
  get square() {
    const value = Math.round(Number(this.el.square.value));
    return Number.isFinite(value) ? Math.min(200, Math.max(0, value)) : DEFAULT_SQUARE;
  }

  /** The snapping tolerance asked for (0: off). */
  get snap() {
    return this.el.snap.checked ? SNAP_TOLERANCE : 0;
  }

  /** The fitting rounds asked for (0: off). */
  get fit() {
    return this.el.fit.checked ? FIT_ROUNDS : 0;
  }

  /** No quad mesh (yet): the report is empty, exports off. */
  reset() {
    this.setControls(false);
    this.el.table.replaceChildren();
    this.el.report.textContent = '';
    this.el.log.textContent = '';
    this.note('');
  }

  /** @param {boolean} enabled  a complex exists: d, relax and remesh can be used */
  setControls(enabled) {
    this.el.d.disabled = !enabled;
    this.el.relax.disabled = !enabled;
    this.el.square.disabled = !enabled;
    this.el.snap.disabled = !enabled;
    this.el.fit.disabled = !enabled;
    this.el.remesh.disabled = !enabled;
    if (!enabled) this.setExports(false);
  }

  /** @param {boolean} enabled */
  setExports(enabled) {
    this.el.exportObj.disabled = !enabled;
    this.el.exportPly.disabled = !enabled;
  }

  /** A request is on its way: the old report no longer describes what will be shown. */
  pending() {
    this.el.report.textContent = '';
    this.el.log.textContent = '';
    this.note('');
  }

  /** @param {any} report  the quality report @param {any[]} log  the stage log of the request */
  show(report, log) {
    this.el.table.replaceChildren(
      ...ROWS.map(({ label, value }) => {
        const row = document.createElement('tr');
        const th = document.createElement('th');
        th.scope = 'row';
        th.textContent = label;
        const td = document.createElement('td');
        td.textContent = value(report);
        row.append(th, td);
        return row;
      }),
    );
    this.note('');
    this.el.log.textContent = JSON.stringify(log ?? [], null, 2);
    this.el.report.textContent = JSON.stringify(report, null, 2);
    this.setExports(true);
  }

  /** @param {string} text  why there is no quad mesh ('' hides the note) */
  note(text) {
    this.el.note.textContent = text;
    this.el.note.hidden = text === '';
  }
}

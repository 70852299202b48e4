// The side panel's mesh report: a table of the facts a person checks first, and the whole
// report as JSON (for copying, and for tests).

const integer = (v) => (typeof v === 'number' ? v.toLocaleString('en-US') : '—');
const yesNo = (v) => (v === true ? 'yes' : v === false ? 'no' : '—');
const decimal = (v) => (typeof v === 'number' ? Number(v.toPrecision(4)).toLocaleString('en-US') : '—');

/**
 * Rows of the table: label, how to get and format the value, and when it is a problem for
 * the later stages (closed, manifold, oriented surfaces).
 * @type {{label: string, value: (report: any, info: any) => string, warn?: (report: any) => boolean}[]}
 */
const ROWS = [
  { label: 'Vertices', value: (r) => integer(r.vertices) },
  { label: 'Faces', value: (r) => integer(r.faces) },
  { label: 'Edges', value: (r) => integer(r.edges) },
  { label: 'Components', value: (r) => integer(r.components) },
  { label: 'Genus', value: (r) => integer(r.genus) },
  { label: 'Boundary loops', value: (r) => integer(r.boundary_loops), warn: (r) => r.boundary_loops > 0 },
  { label: 'Euler characteristic', value: (r) => integer(r.euler_characteristic) },
  { label: 'Oriented', value: (r) => yesNo(r.oriented), warn: (r) => r.oriented === false },
  { label: 'Orientable', value: (r) => yesNo(r.orientable), warn: (r) => r.orientable === false },
  { label: 'Non-manifold edges', value: (r) => integer(r.non_manifold_edges), warn: (r) => r.non_manifold_edges > 0 },
  { label: 'Non-manifold vertices', value: (r) => integer(r.non_manifold_vertices), warn: (r) => r.non_manifold_vertices > 0 },
  { label: 'Degenerate faces', value: (r) => integer(r.degenerate_faces), warn: (r) => r.degenerate_faces > 0 },
  { label: 'Duplicate faces', value: (r) => integer(r.duplicate_faces), warn: (r) => r.duplicate_faces > 0 },
  { label: 'Unreferenced vertices', value: (r) => integer(r.unreferenced_vertices) },
  { label: 'Surface area', value: (r) => decimal(r.surface_area) },
  { label: 'Bounding box diagonal', value: (r) => decimal(r.bbox_diagonal) },
  { label: 'Format', value: (r, info) => (info?.format ? String(info.format).toUpperCase() : '—') },
  { label: 'Polygons read', value: (r, info) => integer(info?.polygons_read) },
  { label: 'Vertices welded', value: (r, info) => integer(info?.vertices_welded) },
];

export class ReportPanel {
  /**
   * @param {{title: HTMLElement, table: HTMLTableSectionElement, json: HTMLElement}} elements
   *   title: the file name line; table: the <tbody> to fill; json: the <pre> for the full report
   */
  constructor({ title, table, json }) {
    this.title = title;
    this.table = table;
    this.json = json;
    this.clear();
  }

  clear() {
    this.title.textContent = 'No mesh loaded';
    this.table.replaceChildren();
    this.json.textContent = '';
  }

  /**
   * @param {string} name  the file name
   * @param {object} report  the core's report (snake_case keys)
   * @param {object} info  reader facts
   * @param {number} ms  time spent in the core
   */
  show(name, report, info, ms) {
    this.title.textContent = `${name} · read in ${ms < 10 ? ms.toFixed(1) : Math.round(ms)} ms`;
    this.table.replaceChildren(
      ...ROWS.map(({ label, value, warn }) => {
        const row = document.createElement('tr');
        if (warn?.(report)) row.classList.add('warn');
        const th = document.createElement('th');
        th.scope = 'row';
        th.textContent = label;
        const td = document.createElement('td');
        td.textContent = value(report, info);
        row.append(th, td);
        return row;
      }),
    );
    this.json.textContent = JSON.stringify(report, null, 2);
  }
}

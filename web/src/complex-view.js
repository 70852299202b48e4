// The three.js objects of a Morse-Smale complex drawn on the viewer's surface: the eigenfield
// as vertex colours (blue-white-red, symmetric around 0) with isolines (a stripe texture over the
// scaled field; the zero level darker), the surviving critical points as
// small instanced spheres (minima blue, saddles green, maxima red; a saddle that is one piece of
// a split multi-saddle, paper Sec. 3.1, also gets a yellow ring in the surface's tangent plane,
// so a monkey saddle shows as two ringed saddles side by side), and the arcs of one level
// of the persistence hierarchy as screen-space thick lines (descending blue-ish, ascending
// red-ish). In 'cells' colour mode the surface is drawn instead as the complex's barycentric
// subdivision with every Morse-Smale cell of the shown level in its own colour.
//
// Everything goes into viewer.surface, whose local frame is the file's coordinates minus
// the surface's position (see viewer.js): positions from the worker are shifted by it.
import * as THREE from 'three';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { ArcLines } from './arc-lines.js';

/** Critical point colours by type: 0 minimum, 1 saddle, 2 maximum. */
const CRITICAL_COLORS = [new THREE.Color(0x2f6bff), new THREE.Color(0x2fd35a), new THREE.Color(0xff3b30)];
/** Arc colours by kind: 0 descending (saddle -> minimum), 1 ascending (saddle -> maximum). */
const ARC_COLORS = [new THREE.Color(0x4fa3ff), new THREE.Color(0xff7a45)];
/** Glyph radius as a fraction of the mesh's bounding-box diagonal. */
const GLYPH_RADIUS = 0.009;
/** The ring around a piece of a split multi-saddle: colour, radius and tube (in glyph radii). */
const SPLIT_RING_COLOR = 0xffd23f;
const SPLIT_RING_RADIUS = 2.1;
const SPLIT_RING_TUBE = 0.32;
const ARC_WIDTH_PX = 2.5;

// Diverging map end points (sRGB): a ColorBrewer-like blue, white, red.
const COLD = [0.13, 0.4, 0.85];
const NEUTRAL = [0.97, 0.97, 0.97];
const WARM = [0.85, 0.17, 0.15];

/**
 * Blue-white-red colour of t in [-1, 1] (sRGB components written to out).
 * @param {number} t @param {number[]} out
 */
export function divergingColor(t, out) {
  const s = Math.max(-1, Math.min(1, t));
  const end = s < 0 ? COLD : WARM;
  const a = Math.abs(s);
  for (let c = 0; c < 3; c++) out[c] = NEUTRAL[c] + (end[c] - NEUTRAL[c]) * a;
  return out;
}

/** Steps of the diverging map's table over [-1, 1]: far finer than 8-bit colour tells apart. */
const DIVERGING_STEPS = 4096;
/** @type {Float32Array | null} */
let divergingLinear = null;

/**
 * divergingColor at DIVERGING_STEPS + 1 equally spaced t in [-1, 1], in the working (linear)
 * colour space, 3 floats each: a table instead of a colour-space conversion per vertex.
 */
function divergingTable() {
  if (divergingLinear) return divergingLinear;
  const table = new Float32Array(3 * (DIVERGING_STEPS + 1));
  const rgb = [0, 0, 0];
  const color = new THREE.Color();
  for (let k = 0; k <= DIVERGING_STEPS; k++) {
    divergingColor((2 * k) / DIVERGING_STEPS - 1, rgb);
    color.setRGB(rgb[0], rgb[1], rgb[2], THREE.SRGBColorSpace); // to the working (linear) space
    table[3 * k] = color.r;
    table[3 * k + 1] = color.g;
    table[3 * k + 2] = color.b;
  }
  divergingLinear = table;
  return table;
}

/** Colour of sub-triangles in no cell (a level without saddles), sRGB. */
const NO_CELL = [0.78, 0.78, 0.78];
const GOLDEN = 0.618033988749895;
const CELL_LIGHTNESS = [0.6, 0.45, 0.72];
const CELL_SATURATION = [0.75, 0.85, 0.6];

/**
 * Deterministic colour of cell `c` (written as linear RGB to `color`): golden-ratio hue steps,
 * with lightness and saturation cycling so that even cells of close hues look different.
 * @param {number} c @param {THREE.Color} color
 */
export function cellColor(c, color) {
  if (c < 0) return color.setRGB(NO_CELL[0], NO_CELL[1], NO_CELL[2], THREE.SRGBColorSpace);
  const hue = (0.11 + c * GOLDEN) % 1;
  return color.setHSL(hue, CELL_SATURATION[c % 3], CELL_LIGHTNESS[(c % 7) % 3], THREE.SRGBColorSpace);
}

/** Isolines of the eigenfield: this many equal steps of the scaled field in [-1, 1]. */
export const ISOLINE_STEPS = 16;

/**
 * A 1D texture over t = (field / max|field| + 1) / 2 that is white with a dark line at every
 * isoline (a darker, wider one at the zero level, the field's nodal line). Used as the field
 * material's map with uv = (t, 0.5), so lines follow the linear interpolation of the field
 * across every triangle: exact PL isolines, whatever the mesh resolution.
 */
function isolineTexture() {
  const width = 1024;
  const data = new Uint8Array(width * 4);
  for (let x = 0; x < width; x++) {
    const t = (x + 0.5) / width;
    const s = t * ISOLINE_STEPS; // isolines at integer s
    const d = Math.abs(s - Math.round(s)) * (width / ISOLINE_STEPS); // texels to the nearest line
    const zero = Math.abs(t - 0.5) * width;
    let v = 255;
    if (zero < 2.5) v = 40;
    else if (d < 1.2) v = 110;
    data.set([v, v, v, 255], 4 * x);
  }
  const texture = new THREE.DataTexture(data, width, 1);
  texture.magFilter = THREE.LinearFilter;
  texture.minFilter = THREE.LinearFilter;
  texture.wrapS = THREE.ClampToEdgeWrapping;
  texture.needsUpdate = true;
  return texture;
}

export class ComplexView {
  /** @param {import('./viewer.js').Viewer} viewer */
  constructor(viewer) {
    this.viewer = viewer;
    this.fieldMaterial = new THREE.MeshStandardMaterial({
      color: 0xffffff,
      vertexColors: true,
      map: isolineTexture(),
      roughness: 0.7,
      metalness: 0.0,
      side: THREE.DoubleSide,
      // The arcs lie exactly on the surface: push the triangles back so the lines win.
      polygonOffset: true,
      polygonOffsetFactor: 2,
      polygonOffsetUnits: 2,
    });
    this.glyphMaterial = new THREE.MeshStandardMaterial({ color: 0xffffff, roughness: 0.35, metalness: 0.0 });
    this.ringMaterial = new THREE.MeshStandardMaterial({ color: SPLIT_RING_COLOR, roughness: 0.4, metalness: 0.0, emissive: 0x3a2c00 });
    /** @type {THREE.InstancedMesh | null} rings around the split saddles of the shown level */
    this.rings = null;
    /** split saddles of the shown level (drawn as rings) */
    this.splitShown = 0;
    this.arcMaterial = new LineMaterial({ linewidth: ARC_WIDTH_PX, vertexColors: true, worldUnits: false });
    /** @type {THREE.Material | null} the surface's own material while the field colours it */
    this.plainMaterial = null;
    /** @type {THREE.InstancedMesh | null} */
    this.glyphs = null;
    /** the shown level's arcs: one object for every level (its arrays are reused), in viewer.surface */
    this.arcs = new ArcLines(this.arcMaterial);
    this.arcs.name = 'arcs';
    viewer.surface.add(this.arcs);
    /** the surface mesh the diagonal was measured on, and the diagonal */
    this.framed = { mesh: null, diagonal: 1 };
    /** @type {{criticalPoints: any, subdivision?: {positions: Float32Array, triangles: Uint32Array}} | null} */
    this.complex = null;
    /** @type {'eigenfield' | 'cells'} */
    this.colourMode = 'eigenfield';
    /** @type {THREE.Mesh | null} the subdivision, one vertex per sub-triangle corner (cells mode) */
    this.cellsMesh = null;
    /** @type {Int32Array | null} the shown level's cell of each sub-triangle */
    this.cellOfTriangle = null;
    /** true while another view (the quad mesh) takes the surface's place */
    this.hidden = false;
  }

  /**
   * Hides the surface, the cells, the critical points and the arcs (another view is shown
   * instead), or shows them again as the colour mode asks.
   * @param {boolean} hidden
   */
  setHidden(hidden) {
    this.hidden = hidden;
    this.updateCells(); // asks for a frame if that changes what is shown
  }

  /** Applies `hidden` to everything this view draws (after updateCells chose mesh or cells). */
  applyHidden() {
    const v = this.viewer;
    if (!this.hidden) {
      v.setShown(this.glyphs, true);
      v.setShown(this.rings, true);
      v.setShown(this.arcs, this.arcs.segments > 0);
      return;
    }
    v.setShown(v.mesh, false);
    v.setShown(this.cellsMesh, false);
    v.setShown(this.glyphs, false);
    v.setShown(this.rings, false);
    v.setShown(this.arcs, false);
  }

  /**
   * Colours the surface by the eigenfield (the mesh with vertex colours) or by the cells of
   * the shown level (the barycentric subdivision, one colour per cell).
   * @param {'eigenfield' | 'cells'} mode
   */
  setColourMode(mode) {
    this.colourMode = mode === 'cells' ? 'cells' : 'eigenfield';
    this.updateCells();
    this.viewer.requestRender();
  }

  /** Shows, builds (once per complex), recolours or hides the cells mesh as the mode asks. */
  updateCells() {
    const mesh = this.viewer.mesh;
    const want = this.colourMode === 'cells' && this.complex?.subdivision && mesh;
    if (!want) {
      this.viewer.setShown(this.cellsMesh, false);
      this.viewer.setShown(mesh, true);
      this.applyHidden();
      return;
    }
    if (!this.cellsMesh) this.buildCellsMesh();
    if (this.cellsMesh) {
      this.colourCells();
      this.viewer.requestRender(); // new colours
      this.cellsMesh.visible = true;
      mesh.visible = false;
    }
    this.applyHidden();
  }

  /** The subdivision as a non-indexed geometry (smooth normals), positions shifted to the surface's frame. */
  buildCellsMesh() {
    const frame = this.frame();
    const sub = this.complex?.subdivision;
    if (!frame || !sub) return;
    const { origin } = frame;
    const src = sub.positions;
    const local = new Float32Array(src.length);
    for (let i = 0; i < src.length; i += 3) {
      local[i] = src[i] - origin.x;
      local[i + 1] = src[i + 1] - origin.y;
      local[i + 2] = src[i + 2] - origin.z;
    }
    const indexed = new THREE.BufferGeometry();
    indexed.setAttribute('position', new THREE.BufferAttribute(local, 3));
    indexed.setIndex(new THREE.BufferAttribute(sub.triangles, 1));
    indexed.computeVertexNormals();
    const geometry = indexed.toNonIndexed();
    indexed.dispose();
    const corners = geometry.getAttribute('position').count;
    geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(corners * 3), 3));
    geometry.computeBoundingSphere();
    this.cellsMesh = new THREE.Mesh(geometry, this.fieldMaterial);
    this.cellsMesh.name = 'cells';
    this.cellsMesh.visible = false;
    this.viewer.surface.add(this.cellsMesh);
  }

  /** Writes the shown level's cell colours into the cells mesh (positions untouched). */
  colourCells() {
    if (!this.cellsMesh) return;
    const attribute = /** @type {THREE.BufferAttribute} */ (this.cellsMesh.geometry.getAttribute('color'));
    const colors = /** @type {Float32Array} */ (attribute.array);
    const triangles = colors.length / 9;
    const cells = this.cellOfTriangle;
    const color = new THREE.Color();
    const cache = new Map();
    for (let t = 0; t < triangles; t++) {
      const c = cells && t < cells.length ? cells[t] : -1;
      let rgb = cache.get(c);
      if (!rgb) {
        cellColor(c, color);
        rgb = [color.r, color.g, color.b];
        cache.set(c, rgb);
      }
      for (let k = 0; k < 3; k++) {
        const w = 9 * t + 3 * k;
        colors[w] = rgb[0];
        colors[w + 1] = rgb[1];
        colors[w + 2] = rgb[2];
      }
    }
    attribute.needsUpdate = true;
  }

  /** Removes the cells mesh (a new complex or none). */
  disposeCells() {
    if (this.cellsMesh) {
      this.viewer.surface.remove(this.cellsMesh);
      this.cellsMesh.geometry.dispose();
      this.cellsMesh = null;
      this.viewer.requestRender();
    }
    this.cellOfTriangle = null;
    this.viewer.setShown(this.viewer.mesh, !this.hidden);
  }

  /** The surface mesh's local offset (its group's position) and bounding-box diagonal. */
  frame() {
    const mesh = this.viewer.mesh;
    if (!mesh) return null;
    if (this.framed.mesh !== mesh) {
      mesh.geometry.computeBoundingBox();
      const diagonal = mesh.geometry.boundingBox.getSize(new THREE.Vector3()).length();
      this.framed = { mesh, diagonal: diagonal || 1 };
    }
    return { origin: this.viewer.surface.position.clone(), diagonal: this.framed.diagonal };
  }

  /**
   * Shows a complex: its field as colours on the surface. Levels come with showLevel.
   * @param {{field: Float64Array, criticalPoints: {type: Int8Array, positions: Float64Array}}} complex
   */
  showComplex(complex) {
    this.clear();
    const mesh = this.viewer.mesh;
    if (!mesh) return;
    const { field } = complex;
    const geometry = mesh.geometry;
    const n = geometry.getAttribute('position').count;
    if (field.length !== n) throw new Error(`the field has ${field.length} values for ${n} vertices`);
    let scale = 0;
    for (let i = 0; i < n; i++) scale = Math.max(scale, Math.abs(field[i]));
    scale = scale || 1;
    const colors = new Float32Array(n * 3);
    const table = divergingTable();
    for (let i = 0; i < n; i++) {
      const k = 3 * Math.round((Math.max(-1, Math.min(1, field[i] / scale)) + 1) * (DIVERGING_STEPS / 2));
      colors[3 * i] = table[k];
      colors[3 * i + 1] = table[k + 1];
      colors[3 * i + 2] = table[k + 2];
    }
    geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    const uv = new Float32Array(n * 2);
    for (let i = 0; i < n; i++) {
      uv[2 * i] = Math.min(1, Math.max(0, (field[i] / scale + 1) / 2));
      uv[2 * i + 1] = 0.5;
    }
    geometry.setAttribute('uv', new THREE.BufferAttribute(uv, 2));
    this.viewer.container.dataset.isolines = String(ISOLINE_STEPS);
    this.plainMaterial = mesh.material;
    mesh.material = this.fieldMaterial;
    this.complex = complex;
    this.updateCells();
    this.viewer.requestRender();
  }

  /**
   * Draws one level of the current complex: its surviving critical points and its arcs.
   * @param {{survivors: Int32Array, arcs: {kind: Int8Array, offsets: Int32Array, points: Float32Array}, cellOfTriangle?: Int32Array}} level
   */
  showLevel(level) {
    this.clearLevel();
    const frame = this.frame();
    if (!this.complex || !frame) return;
    this.cellOfTriangle = level.cellOfTriangle ?? null;
    this.updateCells();
    const { origin, diagonal } = frame;
    const group = this.viewer.surface;

    // Critical points: one instanced sphere each.
    const { type, positions } = this.complex.criticalPoints;
    const survivors = level.survivors;
    const sphere = new THREE.SphereGeometry(GLYPH_RADIUS * diagonal, 16, 12);
    this.glyphs = new THREE.InstancedMesh(sphere, this.glyphMaterial, Math.max(1, survivors.length));
    this.glyphs.count = survivors.length;
    const matrix = new THREE.Matrix4();
    for (let s = 0; s < survivors.length; s++) {
      const c = survivors[s];
      matrix.makeTranslation(positions[3 * c] - origin.x, positions[3 * c + 1] - origin.y, positions[3 * c + 2] - origin.z);
      this.glyphs.setMatrixAt(s, matrix);
      this.glyphs.setColorAt(s, CRITICAL_COLORS[type[c]] ?? CRITICAL_COLORS[1]);
    }
    this.glyphs.instanceMatrix.needsUpdate = true;
    if (this.glyphs.instanceColor) this.glyphs.instanceColor.needsUpdate = true;
    this.glyphs.computeBoundingSphere();
    this.glyphs.name = 'critical-points';
    group.add(this.glyphs);
    this.showRings(survivors, origin, diagonal);

    // Arcs: consecutive points of each arc become segments.
    this.arcs.setArcs(level.arcs, ARC_COLORS, origin);
    this.applyHidden();
    this.viewer.requestRender();
  }

  /**
   * A ring around each surviving saddle of multiplicity >= 2 (a piece of a split multi-saddle),
   * lying in the tangent plane: its axis is the surface normal at the saddle's mesh vertex.
   * @param {Int32Array} survivors @param {THREE.Vector3} origin @param {number} diagonal
   */
  showRings(survivors, origin, diagonal) {
    const { type, positions, multiplicity, vertex } = this.complex.criticalPoints;
    const split = multiplicity ? Array.from(survivors).filter((c) => type[c] === 1 && multiplicity[c] >= 2) : [];
    this.splitShown = split.length;
    this.viewer.container.dataset.splitSaddles = String(split.length);
    if (split.length === 0) return;
    const r = GLYPH_RADIUS * diagonal;
    const torus = new THREE.TorusGeometry(SPLIT_RING_RADIUS * r, SPLIT_RING_TUBE * r, 8, 32);
    this.rings = new THREE.InstancedMesh(torus, this.ringMaterial, split.length);
    const normals = this.viewer.mesh.geometry.getAttribute('normal');
    const z = new THREE.Vector3(0, 0, 1);
    const n = new THREE.Vector3();
    const q = new THREE.Quaternion();
    const p = new THREE.Vector3();
    const one = new THREE.Vector3(1, 1, 1);
    const matrix = new THREE.Matrix4();
    split.forEach((c, i) => {
      n.fromBufferAttribute(normals, vertex[c]).normalize();
      q.setFromUnitVectors(z, n.lengthSq() > 0 ? n : z); // TorusGeometry lies in the xy plane
      p.set(positions[3 * c] - origin.x, positions[3 * c + 1] - origin.y, positions[3 * c + 2] - origin.z);
      this.rings.setMatrixAt(i, matrix.compose(p, q, one));
    });
    this.rings.instanceMatrix.needsUpdate = true;
    this.rings.computeBoundingSphere();
    this.rings.name = 'split-saddles';
    this.viewer.surface.add(this.rings);
  }

  clearLevel() {
    const group = this.viewer.surface;
    if (this.glyphs || this.rings || this.arcs.segments > 0) this.viewer.requestRender();
    if (this.glyphs) {
      group.remove(this.glyphs);
      this.glyphs.geometry.dispose();
      this.glyphs.dispose();
      this.glyphs = null;
    }
    if (this.rings) {
      group.remove(this.rings);
      this.rings.geometry.dispose();
      this.rings.dispose();
      this.rings = null;
    }
    this.splitShown = 0;
    delete this.viewer.container.dataset.splitSaddles;
    this.arcs.clear(); // its arrays stay for the next level
  }

  /** Back to the plain surface. */
  clear() {
    this.clearLevel();
    this.disposeCells();
    const mesh = this.viewer.mesh;
    if (mesh && this.plainMaterial) {
      mesh.material = this.plainMaterial;
      mesh.geometry.deleteAttribute('color');
      mesh.geometry.deleteAttribute('uv');
      this.viewer.requestRender();
    }
    delete this.viewer.container.dataset.isolines;
    this.plainMaterial = null;
    this.complex = null;
  }
}

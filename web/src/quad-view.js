// The three.js objects of the quad mesh, drawn in the viewer's surface group: the quads filled
// (each split into two triangles for the GPU only), the real quad edges as line segments (each
// undirected edge once; no triangle diagonals), and the extraordinary vertices (valence != 4
// inside, != 3 on the boundary) as screen-sized points: one edge short cyan, more edges than
// regular magenta, others yellow.
// The base complex view (showBase) is the input surface, plain, with the optimized base
// complex's arcs (the quad mesh reply's `arcs`, or one of its `stages`) as thick lines; for the
// stepper it can also show older arcs thin and grey (a ghost: where the arcs were before they
// were straightened) and marked points (merged saddles: valence 6 magenta, removed ones grey).
//
// Positions from the worker are in the file's coordinates; they are shifted into the
// surface group's local frame (see viewer.js) like everything else drawn on the surface.
import * as THREE from 'three';
import { LineMaterial } from 'three/addons/lines/LineMaterial.js';
import { ArcLines } from './arc-lines.js';

const QUAD_COLOR = 0xd9c7ab;
/** Corner-angle colouring: a quad's mean |angle − 90°| from 0 (the quad colour) to ANGLE_FULL_DEG and beyond (red). */
export const ANGLE_FULL_DEG = 30;
const ANGLE_STOPS = [new THREE.Color(QUAD_COLOR), new THREE.Color(0xe8893a), new THREE.Color(0xb3122e)];
const EDGE_COLOR = 0x15181c;
const VALENCE_COLORS = { low: new THREE.Color(0x2fd3e0), high: new THREE.Color(0xff3bd5), other: new THREE.Color(0xffe14d) };
const POINT_SIZE_PX = 9;
/** Base complex arcs by kind: 0 descending, 1 ascending (the complex view's colours). */
const BASE_ARC_COLORS = [new THREE.Color(0x4fa3ff), new THREE.Color(0xff7a45)];
const BASE_SURFACE_COLOR = 0xcfb89a;
/** Older arcs (before straightening), drawn thin under the current ones. */
const GHOST_ARC_COLORS = [new THREE.Color(0x3a3f47), new THREE.Color(0x6b4a3a)];
const MARK_SIZE_PX = 13;

/**
 * Distinct undirected edges of a quad mesh, as pairs of vertex indices (a < b), the valence
 * (distinct incident edges) of every vertex, and which vertices are on the boundary (on an
 * edge used by one quad).
 * @param {Int32Array} quads #F*4 @param {number} vertexCount
 * @returns {{edges: Uint32Array, valence: Int32Array, boundary: Uint8Array}}
 */
export function quadEdges(quads, vertexCount) {
  const uses = new Map();
  const edges = [];
  const valence = new Int32Array(vertexCount);
  for (let f = 0; f < quads.length; f += 4) {
    for (let k = 0; k < 4; k++) {
      const u = quads[f + k];
      const v = quads[f + ((k + 1) % 4)];
      const a = Math.min(u, v);
      const b = Math.max(u, v);
      const key = a * vertexCount + b;
      const count = uses.get(key);
      uses.set(key, (count ?? 0) + 1);
      if (count !== undefined) continue;
      edges.push(a, b);
      valence[a] += 1;
      valence[b] += 1;
    }
  }
  const boundary = new Uint8Array(vertexCount);
  for (const [key, count] of uses) {
    if (count !== 1) continue;
    boundary[Math.floor(key / vertexCount)] = 1;
    boundary[key % vertexCount] = 1;
  }
  return { edges: Uint32Array.from(edges), valence, boundary };
}

/**
 * The mean |angle − 90°| of each quad's four corners, in degrees: the angle between the
 * corner's two edges, atan2(|u × w|, u · w), as the quality report measures it (its
 * angle_mean_deviation_deg is the mean of these over the quads; a zero-length edge gives 0°).
 * @param {ArrayLike<number>} positions @param {ArrayLike<number>} quads @returns {Float64Array}
 */
export function quadAngleDeviations(positions, quads) {
  const out = new Float64Array(quads.length / 4);
  for (let f = 0; f < out.length; f++) {
    let sum = 0;
    for (let k = 0; k < 4; k++) {
      const c = 3 * quads[4 * f + k], a = 3 * quads[4 * f + ((k + 1) % 4)], b = 3 * quads[4 * f + ((k + 3) % 4)];
      const ux = positions[a] - positions[c], uy = positions[a + 1] - positions[c + 1], uz = positions[a + 2] - positions[c + 2];
      const wx = positions[b] - positions[c], wy = positions[b + 1] - positions[c + 1], wz = positions[b + 2] - positions[c + 2];
      const cx = uy * wz - uz * wy, cy = uz * wx - ux * wz, cz = ux * wy - uy * wx;
      const theta = (Math.atan2(Math.sqrt(cx * cx + cy * cy + cz * cz), ux * wx + uy * wy + uz * wz) * 180) / Math.PI;
      sum += Math.abs(theta - 90);
    }
    out[f] = sum / 4;
  }
  return out;
}

/** @param {number} deviation degrees @param {THREE.Color} into */
function angleColour(deviation, into) {
  const t = Math.min(1, Math.max(0, deviation / ANGLE_FULL_DEG)) * (ANGLE_STOPS.length - 1);
  const i = Math.min(ANGLE_STOPS.length - 2, Math.floor(t));
  return into.copy(ANGLE_STOPS[i]).lerp(ANGLE_STOPS[i + 1], t - i);
}

export class QuadView {
  /** @param {import('./viewer.js').Viewer} viewer */
  constructor(viewer) {
    this.viewer = viewer;
    // The edges lie exactly on the faces: push the faces back so the lines win.
    const faceLook = { roughness: 0.6, metalness: 0.0, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1.5, polygonOffsetUnits: 1.5 };
    this.surfaceMaterial = new THREE.MeshStandardMaterial({ color: QUAD_COLOR, ...faceLook });
    this.angleMaterial = new THREE.MeshStandardMaterial({ vertexColors: true, ...faceLook });
    this.edgeMaterial = new THREE.LineBasicMaterial({ color: EDGE_COLOR });
    this.pointMaterial = new THREE.PointsMaterial({ size: POINT_SIZE_PX, sizeAttenuation: false, vertexColors: true, depthTest: true });
    this.baseSurfaceMaterial = new THREE.MeshStandardMaterial({
      color: BASE_SURFACE_COLOR,
      roughness: 0.62,
      metalness: 0.0,
      side: THREE.DoubleSide,
      polygonOffset: true,
      polygonOffsetFactor: 2,
      polygonOffsetUnits: 2,
    });
    this.baseArcMaterial = new LineMaterial({ linewidth: 3, vertexColors: true, worldUnits: false });
    this.ghostArcMaterial = new LineMaterial({ linewidth: 1.5, vertexColors: true, worldUnits: false, transparent: true, opacity: 0.75 });
    /** @type {THREE.Group | null} */
    this.group = null;
    /** @type {THREE.Group | null} the base complex view */
    this.base = null;
    this.baseVisible = false;
    this.visible = true;
    /** each quad coloured by its corners' deviation from 90° instead of plain */
    this.byAngle = false;
    /** @type {THREE.Mesh | null} */
    this.plainFaces = null;
    /** @type {THREE.Mesh | null} */
    this.angleFaces = null;
    /** counts of what is drawn, for the page (and tests); angleDeviation: the mean over the quads of quadAngleDeviations */
    this.stats = { quads: 0, edges: 0, extraordinary: 0, angleDeviation: 0 };
  }

  /**
   * Replaces the drawn quad mesh.
   * @param {{positions: Float64Array, quads: Int32Array}} quadMesh
   */
  show({ positions, quads }) {
    this.clear();
    const origin = this.viewer.surface.position;
    const n = positions.length / 3;
    const local = new Float32Array(positions.length);
    for (let i = 0; i < positions.length; i += 3) {
      local[i] = positions[i] - origin.x;
      local[i + 1] = positions[i + 1] - origin.y;
      local[i + 2] = positions[i + 2] - origin.z;
    }
    const position = new THREE.BufferAttribute(local, 3);
    const group = new THREE.Group();
    group.name = 'quad-mesh';

    // Faces: two triangles per quad (0 1 2, 0 2 3), for shading only.
    const triangles = new Uint32Array((quads.length / 4) * 6);
    for (let f = 0, w = 0; f < quads.length; f += 4) {
      triangles[w++] = quads[f]; triangles[w++] = quads[f + 1]; triangles[w++] = quads[f + 2];
      triangles[w++] = quads[f]; triangles[w++] = quads[f + 2]; triangles[w++] = quads[f + 3];
    }
    const faces = new THREE.BufferGeometry();
    faces.setAttribute('position', position);
    faces.setIndex(new THREE.BufferAttribute(triangles, 1));
    faces.computeVertexNormals();
    faces.computeBoundingSphere();
    const plain = new THREE.Mesh(faces, this.surfaceMaterial);
    group.add(plain);

    // The same faces coloured by corner angle: unshared vertices (one colour per quad), the
    // shared vertices' smooth normals.
    const deviation = quadAngleDeviations(positions, quads);
    const normal = faces.getAttribute('normal');
    const flatPosition = new Float32Array(triangles.length * 3), flatNormal = new Float32Array(triangles.length * 3);
    const flatColour = new Float32Array(triangles.length * 3);
    const colour = new THREE.Color();
    let deviationSum = 0;
    for (let t = 0; t < triangles.length; t++) {
      const v = triangles[t];
      if (t % 6 === 0) {
        angleColour(deviation[t / 6], colour);
        deviationSum += deviation[t / 6];
      }
      for (let a = 0; a < 3; a++) {
        flatPosition[3 * t + a] = local[3 * v + a];
        flatNormal[3 * t + a] = normal.array[3 * v + a];
      }
      flatColour[3 * t] = colour.r;
      flatColour[3 * t + 1] = colour.g;
      flatColour[3 * t + 2] = colour.b;
    }
    const angleGeometry = new THREE.BufferGeometry();
    angleGeometry.setAttribute('position', new THREE.BufferAttribute(flatPosition, 3));
    angleGeometry.setAttribute('normal', new THREE.BufferAttribute(flatNormal, 3));
    angleGeometry.setAttribute('color', new THREE.BufferAttribute(flatColour, 3));
    angleGeometry.computeBoundingSphere();
    const angled = new THREE.Mesh(angleGeometry, this.angleMaterial);
    angled.name = 'quad-angles';
    group.add(angled);
    this.plainFaces = plain;
    this.angleFaces = angled;
    this.applyColouring();

    // The quad edges.
    const { edges, valence, boundary } = quadEdges(quads, n);
    const lines = new THREE.BufferGeometry();
    lines.setAttribute('position', position);
    lines.setIndex(new THREE.BufferAttribute(edges, 1));
    lines.computeBoundingSphere();
    const wire = new THREE.LineSegments(lines, this.edgeMaterial);
    wire.name = 'quad-edges';
    group.add(wire);

    // Extraordinary vertices.
    const xyz = [];
    const rgb = [];
    for (let v = 0; v < n; v++) {
      // Regular: valence 4 inside, 3 on the boundary (the core's quality report's rule).
      const regular = boundary[v] ? 3 : 4;
      if (valence[v] === 0 || valence[v] === regular) continue;
      xyz.push(local[3 * v], local[3 * v + 1], local[3 * v + 2]);
      const c = valence[v] === regular - 1 ? VALENCE_COLORS.low : valence[v] > regular ? VALENCE_COLORS.high : VALENCE_COLORS.other;
      rgb.push(c.r, c.g, c.b);
    }
    if (xyz.length > 0) {
      const points = new THREE.BufferGeometry();
      points.setAttribute('position', new THREE.BufferAttribute(new Float32Array(xyz), 3));
      points.setAttribute('color', new THREE.BufferAttribute(new Float32Array(rgb), 3));
      points.computeBoundingSphere();
      const glyphs = new THREE.Points(points, this.pointMaterial);
      glyphs.name = 'extraordinary-vertices';
      glyphs.renderOrder = 1;
      group.add(glyphs);
    }

    group.visible = this.visible;
    this.viewer.surface.add(group);
    this.group = group;
    this.stats = { quads: quads.length / 4, edges: edges.length / 2, extraordinary: xyz.length / 3, angleDeviation: quads.length > 0 ? deviationSum / (quads.length / 4) : 0 };
    this.viewer.requestRender();
  }

  /**
   * Replaces the base complex view: the viewer's input surface (its geometry shared, drawn
   * plain) with the arcs, and optionally a ghost of older arcs and marked points.
   * @param {{kind: Int8Array, offsets: Int32Array, points: Float32Array}} arcs
   * @param {{ghost?: {kind: Int8Array, offsets: Int32Array, points: Float32Array} | null,
   *   marks?: {points: Float32Array, color: number}[]}} [extras]
   */
  showBase(arcs, { ghost = null, marks = [] } = {}) {
    this.clearBase();
    const mesh = this.viewer.mesh;
    if (!mesh) return;
    const origin = this.viewer.surface.position;
    const group = new THREE.Group();
    group.name = 'base-complex';
    group.add(new THREE.Mesh(mesh.geometry, this.baseSurfaceMaterial)); // shared: not disposed here
    const lines = new ArcLines(this.baseArcMaterial);
    if (lines.setArcs(arcs, BASE_ARC_COLORS, origin) > 0) {
      lines.name = 'base-arcs';
      group.add(lines);
    }
    const ghostLines = new ArcLines(this.ghostArcMaterial);
    if (ghost && ghostLines.setArcs(ghost, GHOST_ARC_COLORS, origin) > 0) {
      ghostLines.name = 'base-ghost-arcs';
      group.add(ghostLines);
    }
    let marked = 0;
    for (const { points, color } of marks) {
      if (points.length === 0) continue;
      const local = new Float32Array(points.length);
      for (let i = 0; i < points.length; i += 3) {
        local[i] = points[i] - origin.x;
        local[i + 1] = points[i + 1] - origin.y;
        local[i + 2] = points[i + 2] - origin.z;
      }
      const pointsGeometry = new THREE.BufferGeometry();
      pointsGeometry.setAttribute('position', new THREE.BufferAttribute(local, 3));
      const material = new THREE.PointsMaterial({ size: MARK_SIZE_PX, sizeAttenuation: false, color, depthTest: false });
      const glyphs = new THREE.Points(pointsGeometry, material);
      glyphs.name = 'base-marks';
      glyphs.renderOrder = 2;
      group.add(glyphs);
      marked += points.length / 3;
    }
    this.baseStats = { arcs: arcs.kind.length, ghostArcs: ghost ? ghost.kind.length : 0, marks: marked };
    group.visible = this.baseVisible;
    this.viewer.surface.add(group);
    this.base = group;
    this.viewer.requestRender();
  }

  /** @param {boolean} on */
  setBaseVisible(on) {
    this.baseVisible = on;
    this.viewer.setShown(this.base, on);
  }

  get baseShown() {
    return this.base !== null;
  }

  clearBase() {
    if (this.base) {
      this.viewer.surface.remove(this.base);
      for (const o of this.base.children.slice(1)) { // the first is the shared input surface
        /** @type {any} */ (o).geometry.dispose();
        if (o.name === 'base-marks') /** @type {any} */ (o).material.dispose();
      }
      this.base = null;
      this.viewer.requestRender();
    }
    this.baseStats = { arcs: 0, ghostArcs: 0, marks: 0 };
  }

  /** @param {boolean} on */
  /** Colours each quad by its corners' mean deviation from 90° (true) or plainly. @param {boolean} on */
  setColourByAngle(on) {
    this.byAngle = on;
    this.applyColouring();
    this.viewer.requestRender();
  }

  applyColouring() {
    if (this.plainFaces) this.plainFaces.visible = !this.byAngle;
    if (this.angleFaces) this.angleFaces.visible = this.byAngle;
  }

  setVisible(on) {
    this.visible = on;
    this.viewer.setShown(this.group, on);
  }

  get shown() {
    return this.group !== null;
  }

  clear() {
    if (this.group) {
      this.viewer.surface.remove(this.group);
      this.group.traverse((o) => {
        if (/** @type {any} */ (o).geometry) /** @type {any} */ (o).geometry.dispose();
      });
      this.group = null;
      this.viewer.requestRender();
    }
    this.plainFaces = null;
    this.angleFaces = null;
    this.stats = { quads: 0, edges: 0, extraordinary: 0, angleDeviation: 0 };
  }
}

/**
 * Wavefront OBJ text of a quad mesh: `v x y z` lines, then one `f a b c d` line per quad
 * (1-based), so quads stay quads.
 * @param {Float64Array} positions @param {Int32Array} quads @param {string} [comment]
 */
export function quadsToObj(positions, quads, comment) {
  const lines = [];
  if (comment) lines.push(`# ${comment}`);
  for (let i = 0; i < positions.length; i += 3) lines.push(`v ${positions[i]} ${positions[i + 1]} ${positions[i + 2]}`);
  for (let f = 0; f < quads.length; f += 4) lines.push(`f ${quads[f] + 1} ${quads[f + 1] + 1} ${quads[f + 2] + 1} ${quads[f + 3] + 1}`);
  lines.push('');
  return lines.join('\n');
}

/**
 * ASCII PLY text of a quad mesh (double coordinates, one 4-vertex face per quad).
 * @param {Float64Array} positions @param {Int32Array} quads @param {string} [comment]
 */
export function quadsToPly(positions, quads, comment) {
  const lines = ['ply', 'format ascii 1.0'];
  if (comment) lines.push(`comment ${comment}`);
  lines.push(`element vertex ${positions.length / 3}`, 'property double x', 'property double y', 'property double z',
    `element face ${quads.length / 4}`, 'property list uchar int vertex_indices', 'end_header');
  for (let i = 0; i < positions.length; i += 3) lines.push(`${positions[i]} ${positions[i + 1]} ${positions[i + 2]}`);
  for (let f = 0; f < quads.length; f += 4) lines.push(`4 ${quads[f]} ${quads[f + 1]} ${quads[f + 2]} ${quads[f + 3]}`);
  lines.push('');
  return lines.join('\n');
}

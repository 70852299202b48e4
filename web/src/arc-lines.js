// Arcs (polylines given as kind / offsets / points, the WASM API's layout) as one set of thick
// line segments, coloured by kind: shared by the complex view and the base-complex view.
//
// Drawn with three.js's LineMaterial (screen-space width, round caps), but not as the instanced
// LineSegments2 / LineSegmentsGeometry: with WebGL in software (SwiftShader, what Chromium uses
// without a GPU) every instance costs a draw of its own, and the ~5k segments of a 50k-vertex
// mesh's arcs took 150-250 ms a frame. Here each segment's 8 template vertices are written out
// (the same template and the same per-segment attribute names, instanceStart, instanceEnd,
// instanceColorStart, instanceColorEnd, now per vertex), so LineMaterial's shader runs unchanged
// in one ordinary indexed draw: 30-50 ms for the same arcs, the same pixels.
import * as THREE from 'three';

/** LineSegmentsGeometry's template: 8 corners (a quad plus round caps), 6 triangles. */
const TEMPLATE_POSITION = [-1, 2, 0, 1, 2, 0, -1, 1, 0, 1, 1, 0, -1, 0, 0, 1, 0, 0, -1, -1, 0, 1, -1, 0];
const TEMPLATE_UV = [-1, 2, 1, 2, -1, 1, 1, 1, -1, -1, 1, -1, -1, -2, 1, -2];
const TEMPLATE_INDEX = [0, 2, 1, 2, 3, 1, 2, 4, 3, 4, 5, 3, 4, 6, 5, 6, 7, 5];
const CORNERS = 8;
/** Floats per vertex in the interleaved array. */
const STRIDE = 17;

const viewport = new THREE.Vector4();

/**
 * Thick line segments of arcs with a LineMaterial. One object can be given new arcs again and
 * again (a slider move's level): its arrays are rewritten in place and only grow, so a move
 * neither allocates (fresh memory costs page faults here: ~10 ms for the ~2.6 MB of a 50k-vertex
 * mesh's arcs) nor makes new GPU buffers.
 */
export class ArcLines extends THREE.Mesh {
  /** @param {THREE.Material} material  a LineMaterial */
  constructor(material) {
    super(new THREE.BufferGeometry(), material);
    /** segments the arrays hold room for, and segments drawn */
    this.capacity = 0;
    this.segments = 0;
    /** @type {Float32Array} */
    this.data = new Float32Array(0);
    this.visible = false;
  }

  /**
   * Replaces the drawn arcs (no segment: nothing drawn, and `visible` false).
   * @param {{kind: Int8Array, offsets: Int32Array, points: Float32Array}} arcs  arc i is
   *   points[3*offsets[i] .. 3*offsets[i+1])
   * @param {import('three').Color[]} colors  by kind (0 descending, 1 ascending); kind 0's for others
   * @param {{x: number, y: number, z: number}} origin  subtracted from every point (the viewer's centring)
   * @returns {number} the number of segments
   */
  setArcs({ kind, offsets, points }, colors, origin) {
    let segments = 0;
    for (let a = 0; a < kind.length; a++) segments += Math.max(0, offsets[a + 1] - offsets[a] - 1);
    if (segments > this.capacity) this.grow(Math.max(segments, Math.ceil(this.capacity * 1.5)));
    const data = this.data;
    const ox = origin.x, oy = origin.y, oz = origin.z;
    let minX = Infinity, minY = Infinity, minZ = Infinity, maxX = -Infinity, maxY = -Infinity, maxZ = -Infinity;
    let w = 0;
    for (let a = 0; a < kind.length; a++) {
      const col = colors[kind[a]] ?? colors[0];
      const r = col.r, g = col.g, b = col.b;
      for (let q = 3 * offsets[a], last = 3 * (offsets[a + 1] - 1); q < last; q += 3) {
        const x0 = points[q] - ox, y0 = points[q + 1] - oy, z0 = points[q + 2] - oz;
        const x1 = points[q + 3] - ox, y1 = points[q + 4] - oy, z1 = points[q + 5] - oz;
        if (x0 < minX) minX = x0; if (x0 > maxX) maxX = x0;
        if (y0 < minY) minY = y0; if (y0 > maxY) maxY = y0;
        if (z0 < minZ) minZ = z0; if (z0 > maxZ) maxZ = z0;
        if (x1 < minX) minX = x1; if (x1 > maxX) maxX = x1;
        if (y1 < minY) minY = y1; if (y1 > maxY) maxY = y1;
        if (z1 < minZ) minZ = z1; if (z1 > maxZ) maxZ = z1;
        // The template corner and its uv (5 floats) were written by grow().
        for (let c = 0; c < CORNERS; c++, w += STRIDE) {
          data[w + 5] = x0; data[w + 6] = y0; data[w + 7] = z0;
          data[w + 8] = x1; data[w + 9] = y1; data[w + 10] = z1;
          data[w + 11] = r; data[w + 12] = g; data[w + 13] = b;
          data[w + 14] = r; data[w + 15] = g; data[w + 16] = b;
        }
      }
    }
    this.segments = segments;
    const geometry = this.geometry;
    geometry.setDrawRange(0, segments * TEMPLATE_INDEX.length);
    const buffer = /** @type {THREE.InterleavedBufferAttribute} */ (geometry.getAttribute('instanceStart'))?.data;
    if (buffer && segments > 0) {
      buffer.clearUpdateRanges();
      buffer.addUpdateRange(0, segments * CORNERS * STRIDE);
      buffer.needsUpdate = true;
    }
    // 'position' holds the template, not the points: the bounds (for frustum culling) come from the points.
    geometry.boundingBox = new THREE.Box3(new THREE.Vector3(minX, minY, minZ), new THREE.Vector3(maxX, maxY, maxZ));
    geometry.boundingSphere = segments > 0 ? geometry.boundingBox.getBoundingSphere(new THREE.Sphere()) : new THREE.Sphere();
    this.visible = segments > 0;
    return segments;
  }

  /** New, larger arrays (and GPU buffers) with the template corners and the index written. @param {number} capacity */
  grow(capacity) {
    const data = new Float32Array(capacity * CORNERS * STRIDE);
    const index = new Uint32Array(capacity * TEMPLATE_INDEX.length);
    for (let s = 0, w = 0; s < capacity; s++) {
      for (let c = 0; c < CORNERS; c++, w += STRIDE) {
        data[w] = TEMPLATE_POSITION[3 * c];
        data[w + 1] = TEMPLATE_POSITION[3 * c + 1];
        data[w + 3] = TEMPLATE_UV[2 * c];
        data[w + 4] = TEMPLATE_UV[2 * c + 1];
      }
      const v0 = s * CORNERS;
      const i0 = s * TEMPLATE_INDEX.length;
      for (let k = 0; k < TEMPLATE_INDEX.length; k++) index[i0 + k] = v0 + TEMPLATE_INDEX[k];
    }
    this.geometry.dispose(); // the old GPU buffers
    const geometry = new THREE.BufferGeometry();
    const buffer = new THREE.InterleavedBuffer(data, STRIDE);
    geometry.setAttribute('position', new THREE.InterleavedBufferAttribute(buffer, 3, 0));
    geometry.setAttribute('uv', new THREE.InterleavedBufferAttribute(buffer, 2, 3));
    geometry.setAttribute('instanceStart', new THREE.InterleavedBufferAttribute(buffer, 3, 5));
    geometry.setAttribute('instanceEnd', new THREE.InterleavedBufferAttribute(buffer, 3, 8));
    geometry.setAttribute('instanceColorStart', new THREE.InterleavedBufferAttribute(buffer, 3, 11));
    geometry.setAttribute('instanceColorEnd', new THREE.InterleavedBufferAttribute(buffer, 3, 14));
    geometry.setIndex(new THREE.BufferAttribute(index, 1));
    this.geometry = geometry;
    this.data = data;
    this.capacity = capacity;
  }

  /** Draws nothing (keeps the arrays for the next arcs). */
  clear() {
    this.segments = 0;
    this.geometry.setDrawRange(0, 0);
    this.visible = false;
  }

  /** Frees the arrays and GPU buffers. */
  dispose() {
    this.geometry.dispose();
    this.geometry = new THREE.BufferGeometry();
    this.data = new Float32Array(0);
    this.capacity = 0;
    this.segments = 0;
    this.visible = false;
  }

  /** @param {THREE.WebGLRenderer} renderer */
  onBeforeRender(renderer) {
    // As LineSegments2 does: the material's resolution is the viewport's.
    const uniforms = /** @type {any} */ (this.material).uniforms;
    if (uniforms?.resolution) {
      renderer.getViewport(viewport);
      uniforms.resolution.value.set(viewport.z, viewport.w);
    }
  }
}

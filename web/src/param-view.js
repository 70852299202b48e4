// The parameterization view: every base cell drawn with a checkerboard of its own unit-square
// coordinates (the worker's 'parameterization' reply, quadrangulate.hpp). Each cell is its own
// patch (vertices are not shared across cells), coloured by an 8 x 8 checker texture over its uv
// and tinted in the cell's colour (the cells mode's colours), so one sees where the square's
// corners (the cell's minimum, saddles and maximum) and sides (the arcs) land on the surface and
// how evenly the map spreads the squares: a d x d grid of the quad mesh is this map sampled.
//
// Positions from the worker are in the file's coordinates, shifted into the viewer's surface
// frame like everything else drawn on it (see viewer.js).
import * as THREE from 'three';
import { cellColor } from './complex-view.js';

/** Checks per side of the unit square. */
export const CHECKS = 8;

/** An 8 x 8 texture of light and dark squares, sampled without filtering (crisp edges). */
function checkerTexture() {
  const data = new Uint8Array(CHECKS * CHECKS * 4);
  for (let y = 0; y < CHECKS; y++) {
    for (let x = 0; x < CHECKS; x++) {
      const v = (x + y) % 2 === 0 ? 255 : 92;
      data.set([v, v, v, 255], 4 * (y * CHECKS + x));
    }
  }
  const texture = new THREE.DataTexture(data, CHECKS, CHECKS);
  texture.magFilter = THREE.NearestFilter;
  texture.minFilter = THREE.NearestFilter;
  texture.wrapS = THREE.ClampToEdgeWrapping;
  texture.wrapT = THREE.ClampToEdgeWrapping;
  texture.needsUpdate = true;
  return texture;
}

export class ParamView {
  /** @param {import('./viewer.js').Viewer} viewer */
  constructor(viewer) {
    this.viewer = viewer;
    this.material = new THREE.MeshStandardMaterial({
      color: 0xffffff,
      map: checkerTexture(),
      vertexColors: true,
      roughness: 0.7,
      metalness: 0.0,
      side: THREE.DoubleSide,
    });
    /** @type {THREE.Mesh | null} */
    this.mesh = null;
    this.visible = false;
    /** the level the shown parameterization belongs to (-1: none) */
    this.level = -1;
    this.stats = { cells: 0, triangles: 0 };
  }

  get shown() {
    return this.mesh !== null;
  }

  /**
   * Replaces the drawn parameterization.
   * @param {{level: number, cells: number, vertexStart: Int32Array, positions: Float32Array, uv: Float32Array, triangles: Uint32Array}} p
   */
  show(p) {
    this.clear();
    const origin = this.viewer.surface.position;
    const n = p.positions.length / 3;
    const local = new Float32Array(p.positions.length);
    for (let i = 0; i < p.positions.length; i += 3) {
      local[i] = p.positions[i] - origin.x;
      local[i + 1] = p.positions[i + 1] - origin.y;
      local[i + 2] = p.positions[i + 2] - origin.z;
    }
    // The cell's tint per vertex (the texture's checks are multiplied by it).
    const colors = new Float32Array(3 * n);
    const color = new THREE.Color();
    for (let c = 0; c < p.cells; c++) {
      cellColor(c, color);
      for (let v = p.vertexStart[c]; v < p.vertexStart[c + 1]; v++) colors.set([color.r, color.g, color.b], 3 * v);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(local, 3));
    geometry.setAttribute('uv', new THREE.BufferAttribute(p.uv, 2));
    geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    geometry.setIndex(new THREE.BufferAttribute(p.triangles, 1));
    geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    this.mesh = new THREE.Mesh(geometry, this.material);
    this.mesh.name = 'parameterization';
    this.mesh.visible = this.visible;
    this.viewer.surface.add(this.mesh);
    this.level = p.level;
    this.stats = { cells: p.cells, triangles: p.triangles.length / 3 };
    this.viewer.requestRender();
  }

  /** @param {boolean} on */
  setVisible(on) {
    this.visible = on;
    this.viewer.setShown(this.mesh, on);
  }

  clear() {
    if (this.mesh) {
      this.viewer.surface.remove(this.mesh);
      this.mesh.geometry.dispose();
      this.mesh = null;
      this.viewer.requestRender();
    }
    this.level = -1;
    this.stats = { cells: 0, triangles: 0 };
  }
}

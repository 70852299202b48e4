// Arcs (polylines given as kind / offsets / points, the WASM API's layout) as one set of thick
// line segments, coloured by kind: shared by the complex view and the base-complex view.
import { LineSegmentsGeometry } from 'three/addons/lines/LineSegmentsGeometry.js';

/**
 * @param {{kind: Int8Array, offsets: Int32Array, points: Float32Array}} arcs  arc i is
 *   points[3*offsets[i] .. 3*offsets[i+1])
 * @param {import('three').Color[]} colors  by kind (0 descending, 1 ascending); kind 0's for others
 * @param {{x: number, y: number, z: number}} origin  subtracted from every point (the viewer's centring)
 * @returns {LineSegmentsGeometry | null}  null when no arc has a segment
 */
export function arcSegmentsGeometry({ kind, offsets, points }, colors, origin) {
  let segments = 0;
  for (let a = 0; a < kind.length; a++) segments += Math.max(0, offsets[a + 1] - offsets[a] - 1);
  if (segments === 0) return null;
  const xyz = new Float32Array(segments * 6);
  const rgb = new Float32Array(segments * 6);
  let w = 0;
  for (let a = 0; a < kind.length; a++) {
    const col = colors[kind[a]] ?? colors[0];
    for (let p = offsets[a]; p < offsets[a + 1] - 1; p++) {
      for (let end = 0; end < 2; end++) {
        const q = 3 * (p + end);
        xyz[w] = points[q] - origin.x;
        xyz[w + 1] = points[q + 1] - origin.y;
        xyz[w + 2] = points[q + 2] - origin.z;
        rgb[w] = col.r;
        rgb[w + 1] = col.g;
        rgb[w + 2] = col.b;
        w += 3;
      }
    }
  }
  const geometry = new LineSegmentsGeometry();
  geometry.setPositions(xyz);
  geometry.setColors(rgb);
  return geometry;
}

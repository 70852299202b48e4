// Meshes made in JS for the WASM tests and benchmarks (the same constructions as
// core/src/generate.cpp), so nothing depends on files outside the repository.

/** Unit icosphere: the icosahedron subdivided s times, V = 10*4^s + 2 (as core/src/generate.cpp). */
export function icosphere(s) {
  const t = (1 + Math.sqrt(5)) / 2;
  const base = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
    [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  const positions = [];
  for (const [x, y, z] of base) { const l = Math.hypot(x, y, z); positions.push(x / l, y / l, z / l); }
  let faces = [0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
    3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1];
  for (let k = 0; k < s; ++k) {
    const mids = new Map();
    const mid = (a, b) => {
      const key = a < b ? a * 0x200000 + b : b * 0x200000 + a;
      let v = mids.get(key);
      if (v === undefined) {
        const p = [0, 1, 2].map((c) => 0.5 * (positions[3 * a + c] + positions[3 * b + c]));
        const l = Math.hypot(...p);
        v = positions.length / 3;
        positions.push(p[0] / l, p[1] / l, p[2] / l);
        mids.set(key, v);
      }
      return v;
    };
    const next = [];
    for (let f = 0; f < faces.length; f += 3) {
      const [a, b, c] = [faces[f], faces[f + 1], faces[f + 2]];
      const ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.push(a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca);
    }
    faces = next;
  }
  return { positions, faces };
}

/** Torus of revolution (R, r) on an nu x nv grid, outward-oriented triangles (as makeTorus). */
export function torus(nu, nv, R = 1, r = 0.4) {
  const positions = [];
  for (let i = 0; i < nu; ++i) {
    const u = (2 * Math.PI * i) / nu;
    for (let j = 0; j < nv; ++j) {
      const v = (2 * Math.PI * j) / nv;
      const rho = R + r * Math.cos(v);
      positions.push(rho * Math.cos(u), rho * Math.sin(u), r * Math.sin(v));
    }
  }
  const id = (i, j) => ((i + nu) % nu) * nv + ((j + nv) % nv);
  const faces = [];
  for (let i = 0; i < nu; ++i) {
    for (let j = 0; j < nv; ++j) faces.push(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1));
  }
  return { positions, faces };
}

/** Two meshes side by side: two components. */
export function concatenate(a, b, shiftX = 3) {
  const n = a.positions.length / 3;
  const positions = [...a.positions];
  for (let i = 0; i < b.positions.length; i += 3) positions.push(b.positions[i] + shiftX, b.positions[i + 1], b.positions[i + 2]);
  return { positions, faces: [...a.faces, ...b.faces.map((v) => v + n)] };
}

/** Open tube of radius 1 and height 2 on an around x along grid: two boundary loops, chi = 0. */
export function tube(around, along) {
  const positions = [];
  for (let j = 0; j <= along; ++j) {
    for (let i = 0; i < around; ++i) {
      const t = (2 * Math.PI * i) / around;
      positions.push(Math.cos(t), Math.sin(t), (2 * j) / along);
    }
  }
  const id = (i, j) => j * around + (i % around);
  const faces = [];
  for (let j = 0; j < along; ++j) {
    for (let i = 0; i < around; ++i) faces.push(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1));
  }
  return { positions, faces };
}

export function toOff({ positions, faces }) {
  const lines = [`OFF\n${positions.length / 3} ${faces.length / 3} 0`];
  for (let i = 0; i < positions.length; i += 3) lines.push(`${positions[i]} ${positions[i + 1]} ${positions[i + 2]}`);
  for (let f = 0; f < faces.length; f += 3) lines.push(`3 ${faces[f]} ${faces[f + 1]} ${faces[f + 2]}`);
  return new TextEncoder().encode(lines.join('\n') + '\n');
}

/**
 * The three-fold pillow of the 'pillow' sample (wasm/bindings.cpp makePillow): a UV sphere with
 * poles at z = +-1.3, ring vertices at phi = (i + 1/2) 2 pi / nu, pushed out by
 * r = 1 + a sin^3(theta) cos(3 phi). Its mirror symmetry makes some eigenfields ~ r^3 sin(3 phi)
 * at a pole: a monkey saddle (a multi-saddle that the complex splits in two).
 */
export function pillow(nu = 48, nv = 32, a = 0.25) {
  const positions = [0, 0, 1.3];
  for (let j = 1; j < nv; j++) {
    const th = (Math.PI * j) / nv;
    for (let i = 0; i < nu; i++) {
      const ph = (2 * Math.PI * (i + 0.5)) / nu;
      const r = 1 + a * Math.sin(th) ** 3 * Math.cos(3 * ph);
      positions.push(r * Math.sin(th) * Math.cos(ph), r * Math.sin(th) * Math.sin(ph), 1.3 * r * Math.cos(th));
    }
  }
  positions.push(0, 0, -1.3);
  const south = positions.length / 3 - 1;
  const id = (j, i) => 1 + (j - 1) * nu + (((i % nu) + nu) % nu);
  const faces = [];
  for (let i = 0; i < nu; i++) faces.push(0, id(1, i), id(1, i + 1));
  for (let j = 1; j < nv - 1; j++) {
    for (let i = 0; i < nu; i++) faces.push(id(j, i), id(j + 1, i), id(j + 1, i + 1), id(j, i), id(j + 1, i + 1), id(j, i + 1));
  }
  for (let i = 0; i < nu; i++) faces.push(south, id(nv - 1, i + 1), id(nv - 1, i));
  return { positions, faces };
}

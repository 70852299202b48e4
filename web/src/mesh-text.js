// Meshes made in code, written as file text so they take the same path as a user's file.

/**
 * Wavefront OBJ text of a triangle (or polygon) mesh.
 * @param {ArrayLike<ArrayLike<number>>} positions  #V by 3 vertex positions
 * @param {ArrayLike<ArrayLike<number>>} cells      #F faces, 0-based vertex indices
 * @param {string} [comment]  written as a leading comment line
 * @returns {string}
 */
export function meshToObj(positions, cells, comment) {
  const lines = [];
  if (comment) lines.push(`# ${comment}`);
  for (const p of positions) lines.push(`v ${p[0]} ${p[1]} ${p[2]}`);
  // OBJ indices are 1-based.
  for (const c of cells) lines.push(`f ${Array.from(c, (i) => i + 1).join(' ')}`);
  lines.push('');
  return lines.join('\n');
}

// eigenquad/mesh_io.hpp: reading and writing mesh files (OBJ, OFF, PLY, STL).
//
// Readers work on bytes in memory, so the CLI (which reads a file) and the WASM module
// (which gets an ArrayBuffer from JS) share them. They never throw, never allocate more than
// a small multiple of the input size (a header that claims 2e9 faces in a 1 KB file is
// rejected before any allocation), and report the first problem with its place: "line N" for
// text formats, "vertex i" / "face j" / "byte offset b" for binary ones.
//
// What is read:
//   OBJ  'v x y z [w]' and 'f a b c ...' (a, a/t, a//n, a/t/n; negative = relative);
//        polygons are fan-triangulated; vt, vn, o, g, s, usemtl, mtllib, l, p are ignored.
//   OFF  OFF/COFF/NOFF/CNOFF headers (counts on the header line or the next), '#' comments,
//        polygon faces fan-triangulated, per-vertex/per-face colours ignored.
//   PLY  ascii, binary_little_endian, binary_big_endian; any scalar type for x/y/z;
//        face list 'vertex_indices' or 'vertex_index' with any count and index type;
//        other elements and properties are skipped.
//   STL  ascii and binary; duplicate positions (bitwise equal) are welded into one vertex.
// The output is always a triangle Mesh (degree 3). Faces with a repeated index are kept
// (MeshReport counts them as degenerate); nothing is silently dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

enum class MeshFormat { Obj, Off, Ply, Stl };

const char* formatName(MeshFormat format);  // "obj", "off", "ply", "stl"

// Format from a file name's extension (case-insensitive); error UnknownFormat otherwise.
Result<MeshFormat> formatFromPath(std::string_view path);

// Format from the content (PLY magic, OFF header, STL 'solid'/binary size, OBJ keywords).
Result<MeshFormat> sniffFormat(std::string_view bytes);

struct ReadLimits {
  std::size_t maxVertices = 50'000'000;
  std::size_t maxFaces = 100'000'000;
};

// What the reader did besides producing the mesh: the report and CLI show it.
struct ReadInfo {
  MeshFormat format = MeshFormat::Obj;
  std::size_t polygonsRead = 0;        // faces in the file before triangulation
  std::size_t polygonsTriangulated = 0;// faces with more than 3 vertices
  std::size_t verticesWelded = 0;      // STL: corners merged into an existing vertex
};

struct ReadResult {
  Mesh mesh;
  ReadInfo info;
};

Result<ReadResult> readMesh(std::string_view bytes, MeshFormat format, const ReadLimits& limits = {});

// Reads a file; the format comes from the extension, or from the content if the extension is
// unknown. I/O errors name the path.
Result<ReadResult> readMeshFile(const std::string& path, const ReadLimits& limits = {});

enum class PlyEncoding { Ascii, BinaryLittleEndian };

struct WriteOptions {
  PlyEncoding plyEncoding = PlyEncoding::BinaryLittleEndian;
};

// Serializes a triangle or quad mesh (degree 3 or 4; STL is not written). Coordinates are
// written with 17 significant digits so that text round trips are exact.
Result<std::string> writeMesh(const Mesh& mesh, MeshFormat format, const WriteOptions& options = {});

// Writes to a temporary file next to `path` and renames it over `path`, so a failure never
// leaves a half-written file behind.
Status writeMeshFile(const Mesh& mesh, const std::string& path, const WriteOptions& options = {});

// The same for any bytes (JSON reports, field files): temporary file, then rename.
Status writeFileAtomically(const std::string& path, std::string_view bytes);

}  // namespace eigenquad

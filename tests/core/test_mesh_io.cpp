// Tests for eigenquad/mesh_io.hpp: every reader and writer, round trips, and bad input.
// Test meshes are built here as strings/bytes; nothing depends on files outside the test.
#include "eigenquad/mesh_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <clocale>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

namespace eigenquad {
namespace {

// ---- helpers ---------------------------------------------------------------------------

// Checks the error code and that the message contains `where` (a location such as "line 3").
#define EXPECT_READ_ERROR(result, expectedCode, where)                                              \
  do {                                                                                               \
    const auto& r_ = (result);                                                                       \
    ASSERT_FALSE(r_.ok()) << "expected " << errorCodeName(expectedCode) << ", got a mesh";            \
    EXPECT_EQ(r_.error().code, expectedCode)                                                         \
        << "got " << errorCodeName(r_.error().code) << ": " << r_.error().message;                  \
    EXPECT_NE(r_.error().message.find(where), std::string::npos)                                     \
        << "message '" << r_.error().message << "' does not contain '" << (where) << "'";           \
  } while (0)

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectPositionsBitwise(const std::vector<double>& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i)
    EXPECT_TRUE(sameBits(actual[i], expected[i])) << "position value " << i << ": " << actual[i] << " vs " << expected[i];
}

// A mesh read from anything must be self-consistent, whatever the input was.
void expectWellFormed(const Mesh& mesh) {
  ASSERT_EQ(mesh.degree, 3);
  ASSERT_EQ(mesh.positions.size() % 3, 0u);
  ASSERT_EQ(mesh.indices.size() % 3, 0u);
  for (double x : mesh.positions) ASSERT_TRUE(std::isfinite(x));
  for (int32_t v : mesh.indices) {
    ASSERT_GE(v, 0);
    ASSERT_LT(static_cast<std::size_t>(v), mesh.vertexCount());
  }
}

// Tetrahedron with coordinates that only survive a text round trip with 17 digits.
Mesh tetrahedron() {
  Mesh m;
  m.positions = {0.1, 1.0 / 3.0, -0.0,  //
                 1e-300, 123456789.123456789, 2.0 / 7.0,
                 -1.0000000000000002, 4.9406564584124654e-324, 1e300,
                 3.141592653589793, -2.718281828459045, 0.30000000000000004};
  m.indices = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};
  m.degree = 3;
  return m;
}

// Unit cube as 6 quads, outward orientation.
Mesh quadCube() {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  for (double& x : m.positions) x = x * 0.7 + 0.1;  // not exactly representable in decimal
  m.indices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  m.degree = 4;
  return m;
}

// Fan triangulation of a degree-4 mesh, as the readers produce it.
std::vector<int32_t> fanOfQuads(const Mesh& quads) {
  std::vector<int32_t> out;
  for (std::size_t f = 0; f < quads.faceCount(); ++f) {
    const int32_t a = quads.corner(f, 0), b = quads.corner(f, 1), c = quads.corner(f, 2), d = quads.corner(f, 3);
    out.insert(out.end(), {a, b, c, a, c, d});
  }
  return out;
}

const char* kTetraObj =
    "# a tetrahedron\n"
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 0 1 0\n"
    "v 0 0 1\n"
    "f 1 3 2\n"
    "f 1 2 4\n"
    "f 2 3 4\n"
    "f 1 4 3\n";

const std::vector<double> kTetraPositions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
const std::vector<int32_t> kTetraIndices = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};

const char* kCubeOff =
    "OFF\n"
    "8 6 12\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";

const char* kTetraOff =
    "OFF\n"
    "4 4 6\n"
    "0 0 0\n"
    "1 0 0\n"
    "0 1 0\n"
    "0 0 1\n"
    "3 0 2 1\n"
    "3 0 1 3\n"
    "3 1 2 3\n"
    "3 0 3 2\n";

const char* kTetraPlyAscii =
    "ply\n"
    "format ascii 1.0\n"
    "comment a tetrahedron\n"
    "element vertex 4\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "element face 4\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 0\n"
    "1 0 0\n"
    "0 1 0\n"
    "0 0 1\n"
    "3 0 2 1\n"
    "3 0 1 3\n"
    "3 1 2 3\n"
    "3 0 3 2\n";

std::string tetraStlAscii() {
  std::string s = "solid tetra\n";
  for (std::size_t f = 0; f < 4; ++f) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const int32_t v = kTetraIndices[3 * f + static_cast<std::size_t>(k)];
      s += "      vertex " + std::to_string(static_cast<int>(kTetraPositions[3 * v])) + " " +
           std::to_string(static_cast<int>(kTetraPositions[3 * v + 1])) + " " +
           std::to_string(static_cast<int>(kTetraPositions[3 * v + 2])) + "\n";
    }
    s += "    endloop\n  endfacet\n";
  }
  s += "endsolid tetra\n";
  return s;
}

// Binary writer for test files in either byte order.
class Bytes {
 public:
  explicit Bytes(bool bigEndian = false) : bigEndian_(bigEndian) {}
  std::string data;
  void text(const std::string& s) { data += s; }
  void uint(uint64_t v, int size) {
    for (int i = 0; i < size; ++i) {
      const int shift = bigEndian_ ? 8 * (size - 1 - i) : 8 * i;
      data += static_cast<char>((v >> shift) & 0xff);
    }
  }
  void f32(float f) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    uint(bits, 4);
  }
  void f64(double d) {
    uint64_t bits;
    std::memcpy(&bits, &d, 8);
    uint(bits, 8);
  }
  // Writes a value as the named PLY scalar type.
  void plyValue(const std::string& type, double value) {
    if (type == "float" || type == "float32") f32(static_cast<float>(value));
    else if (type == "double" || type == "float64") f64(value);
    else uint(static_cast<uint64_t>(static_cast<int64_t>(value)), sizeOf(type));
  }
  static int sizeOf(const std::string& type) {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "double" || type == "float64") return 8;
    return 4;
  }

 private:
  bool bigEndian_;
};

struct PlyBinarySpec {
  bool bigEndian = false;
  std::string coordType = "float";
  std::string countType = "uchar";
  std::string indexType = "int";
  bool extras = false;  // an extra vertex property, an extra face scalar, and an 'edge' element with a list
};

// The tetrahedron (or any mesh) as binary PLY.
std::string makeBinaryPly(const PlyBinarySpec& spec, const std::vector<double>& positions,
                          const std::vector<std::vector<int32_t>>& faces) {
  Bytes b(spec.bigEndian);
  b.text(std::string("ply\nformat ") + (spec.bigEndian ? "binary_big_endian" : "binary_little_endian") + " 1.0\n");
  b.text("comment test\nobj_info generated\n");
  b.text("element vertex " + std::to_string(positions.size() / 3) + "\n");
  b.text("property " + spec.coordType + " x\nproperty " + spec.coordType + " y\n");
  if (spec.extras) b.text("property uchar red\n");
  b.text("property " + spec.coordType + " z\n");
  if (spec.extras) b.text("element edge 2\nproperty int vertex1\nproperty list uchar int path\n");
  b.text("element face " + std::to_string(faces.size()) + "\n");
  if (spec.extras) b.text("property short flags\n");
  b.text("property list " + spec.countType + " " + spec.indexType + " vertex_indices\n");
  if (spec.extras) b.text("element material 1\nproperty double shininess\n");
  b.text("end_header\n");
  for (std::size_t v = 0; v < positions.size() / 3; ++v) {
    b.plyValue(spec.coordType, positions[3 * v]);
    b.plyValue(spec.coordType, positions[3 * v + 1]);
    if (spec.extras) b.uint(200, 1);
    b.plyValue(spec.coordType, positions[3 * v + 2]);
  }
  if (spec.extras) {
    for (int e = 0; e < 2; ++e) {
      b.uint(7, 4);
      b.uint(2, 1);
      b.uint(1, 4);
      b.uint(2, 4);
    }
  }
  for (const auto& face : faces) {
    if (spec.extras) b.uint(0xfffe, 2);
    b.plyValue(spec.countType, static_cast<double>(face.size()));
    for (int32_t v : face) b.plyValue(spec.indexType, v);
  }
  if (spec.extras) b.f64(0.5);
  return b.data;
}

std::vector<std::vector<int32_t>> tetraFaces() { return {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}}; }

// Binary STL of the tetrahedron; `header` fills the 80-byte header.
std::string tetraStlBinary(const std::string& header = "binary tetrahedron") {
  Bytes b;
  std::string h = header;
  h.resize(80, ' ');
  b.text(h);
  b.uint(4, 4);
  for (std::size_t f = 0; f < 4; ++f) {
    for (int k = 0; k < 3; ++k) b.f32(0.0f);
    for (int k = 0; k < 3; ++k) {
      const int32_t v = kTetraIndices[3 * f + static_cast<std::size_t>(k)];
      for (int c = 0; c < 3; ++c) b.f32(static_cast<float>(kTetraPositions[3 * v + c]));
    }
    b.uint(0, 2);
  }
  return b.data;
}

template <class F>
double secondsFor(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A fresh temporary directory, removed (with its files) at the end of the test.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/eigenquad_mesh_io_XXXXXX";
    const char* made = mkdtemp(tmpl);
    path_ = made ? made : "/tmp";
  }
  ~TempDir() {
    for (const std::string& f : listFiles()) std::remove((path_ + "/" + f).c_str());
    rmdir(path_.c_str());
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::vector<std::string> listFiles() const {
    std::vector<std::string> out;
    DIR* d = opendir(path_.c_str());
    if (!d) return out;
    while (const dirent* entry = readdir(d)) {
      const std::string name = entry->d_name;
      if (name != "." && name != "..") out.push_back(name);
    }
    closedir(d);
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  std::string path_;
};

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

// ---- OBJ -------------------------------------------------------------------------------

TEST(ReadObj, ReadsTetrahedron) {
  auto r = readMesh(kTetraObj, MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.degree, 3);
  expectPositionsBitwise(r->mesh.positions, kTetraPositions);
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
  EXPECT_EQ(r->info.format, MeshFormat::Obj);
  EXPECT_EQ(r->info.polygonsRead, 4u);
  EXPECT_EQ(r->info.polygonsTriangulated, 0u);
  EXPECT_EQ(r->info.verticesWelded, 0u);
}

TEST(ReadObj, AcceptsAllCornerForms) {
  const char* obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
      "vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
      "f 1/1 3/3 2/2\n"
      "f 1//1 2//1 4//1\n"
      "f 2/2/1 3/3/1 4/1/1\n"
      "f 1 4/1 3//1\n";
  auto r = readMesh(obj, MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
}

TEST(ReadObj, NegativeIndicesAreRelative) {
  const char* obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
      "f -3 -1 -2\n"
      "v 0 0 1\n"
      "f -4 -3 -1\n"
      "f 2 3 -1\n"
      "f -4/1/1 4 -2//3\n";
  auto r = readMesh(obj, MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
}

TEST(ReadObj, FanTriangulatesPolygons) {
  const char* obj = "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\nf 1 2 3\n";
  auto r = readMesh(obj, MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, (std::vector<int32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 1, 2}));
  EXPECT_EQ(r->info.polygonsRead, 2u);
  EXPECT_EQ(r->info.polygonsTriangulated, 1u);
}

TEST(ReadObj, IgnoresOtherKeywordsAndComments) {
  const char* obj =
      "# comment\n"
      "mtllib cube.mtl\n"
      "o thing\n"
      "g group1 group2\n"
      "s off\n"
      "usemtl red\n"
      "v 0 0 0 1.0   # w and a comment\n"
      "v 1 0 0 0.5 0.5 0.5\n"  // vertex colours
      "vp 0.5 0.5\n"
      "v 0 1 0\n"
      "   \t \n"
      "v 0 0 1\n"
      "l 1 2\n"
      "p 3\n"
      "curv 0 1 2\n"
      "f 1 3 2 # trailing comment\n"
      "f 1 2 4\n"
      "f 2 3 4\n"
      "f 1 4 3";  // no newline at the end
  auto r = readMesh(obj, MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, kTetraPositions);
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
}

TEST(ReadObj, HandlesCrlf) {
  std::string obj;
  for (char c : std::string(kTetraObj)) {
    if (c == '\n') obj += '\r';
    obj += c;
  }
  auto r = readMesh(obj, MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
  expectPositionsBitwise(r->mesh.positions, kTetraPositions);
}

TEST(ReadObj, FacesMayPrecedeVertices) {
  auto r = readMesh("f 1 3 2\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, (std::vector<int32_t>{0, 2, 1}));
}

TEST(ReadObj, ParsesNumbersExactly) {
  auto r = readMesh("v 0.1 1e-310 -0\nv 0.30000000000000004 1.7976931348623157e308 2.5e-3\nv 1 2 3\nf 1 2 3\n",
                    MeshFormat::Obj);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, {0.1, 1e-310, -0.0, 0.30000000000000004, 1.7976931348623157e308, 2.5e-3, 1, 2, 3});
}

TEST(ReadObjErrors, IndexOutOfRange) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MeshFormat::Obj), ErrorCode::IndexOutOfRange,
                    "line 4: face references vertex 4 but the file has 3 vertices");
}

TEST(ReadObjErrors, ForwardReferenceOutOfRangeNamesTheFaceLine) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nf 1 2 3\nf 1 2 9\nv 1 0 0\nv 0 1 0\n", MeshFormat::Obj),
                    ErrorCode::IndexOutOfRange, "line 3: face references vertex 9 but the file has 3 vertices");
}

TEST(ReadObjErrors, NegativeIndexOutOfRange) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", MeshFormat::Obj), ErrorCode::IndexOutOfRange,
                    "line 4");
}

TEST(ReadObjErrors, HugeIndex) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n", MeshFormat::Obj),
                    ErrorCode::IndexOutOfRange, "line 4");
}

TEST(ReadObjErrors, IndexZero) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", MeshFormat::Obj), ErrorCode::BadFace, "line 4");
}

TEST(ReadObjErrors, FaceWithTwoVertices) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n", MeshFormat::Obj), ErrorCode::BadFace,
                    "line 5: face has 2 vertices");
}

TEST(ReadObjErrors, BadNumber) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0x 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj), ErrorCode::BadNumber, "line 2");
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1,5 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj), ErrorCode::BadNumber, "line 2");
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n", MeshFormat::Obj), ErrorCode::BadNumber,
                    "line 3: vertex 3 has 2 coordinates");
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 3\n", MeshFormat::Obj), ErrorCode::BadNumber, "line 4");
  const std::string longToken(100, '1');
  EXPECT_READ_ERROR(readMesh("v 0 0 " + longToken + "\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj),
                    ErrorCode::BadNumber, "line 1");
}

TEST(ReadObjErrors, NonFiniteCoordinates) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj), ErrorCode::NonFiniteCoordinate,
                    "line 2");
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1 2 3\n", MeshFormat::Obj),
                    ErrorCode::NonFiniteCoordinate, "line 3");
  EXPECT_READ_ERROR(readMesh("v 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj),
                    ErrorCode::NonFiniteCoordinate, "line 1");
}

TEST(ReadObjErrors, NoFaces) {
  EXPECT_READ_ERROR(readMesh("v 0 0 0\nv 1 0 0\n", MeshFormat::Obj), ErrorCode::Empty, "2 vertices but no faces");
  EXPECT_READ_ERROR(readMesh("# only a comment\n", MeshFormat::Obj), ErrorCode::Empty, "no vertices and no faces");
}

// ---- OFF -------------------------------------------------------------------------------

TEST(ReadOff, ReadsTetrahedron) {
  auto r = readMesh(kTetraOff, MeshFormat::Off);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, kTetraPositions);
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
  EXPECT_EQ(r->info.format, MeshFormat::Off);
  EXPECT_EQ(r->info.polygonsRead, 4u);
}

TEST(ReadOff, FanTriangulatesQuadCube) {
  auto r = readMesh(kCubeOff, MeshFormat::Off);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.vertexCount(), 8u);
  EXPECT_EQ(r->mesh.faceCount(), 12u);
  EXPECT_EQ(r->info.polygonsRead, 6u);
  EXPECT_EQ(r->info.polygonsTriangulated, 6u);
  EXPECT_EQ(std::vector<int32_t>(r->mesh.indices.begin(), r->mesh.indices.begin() + 6),
            (std::vector<int32_t>{0, 3, 2, 0, 2, 1}));
}

TEST(ReadOff, CountsOnHeaderLine) {
  auto r = readMesh("OFF 4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n", MeshFormat::Off);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
}

TEST(ReadOff, CommentsAndBlankLinesAnywhere) {
  const char* off =
      "# leading comment\n"
      "\n"
      "OFF # header comment\n"
      "# between\n"
      "4 4 0\n"
      "\n"
      "0 0 0 # first vertex\n"
      "# in the vertex section\n"
      "1 0 0\n"
      "   \n"
      "0 1 0\n"
      "0 0 1\n"
      "#\n"
      "3 0 2 1\n"
      "3 0 1 3   # comment\n"
      "\n"
      "3 1 2 3\n"
      "3 0 3 2";  // no final newline
  auto r = readMesh(off, MeshFormat::Off);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, kTetraPositions);
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
}

TEST(ReadOff, ColourAndNormalVariants) {
  const char* coff =
      "COFF\n4 4 0\n"
      "0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n0 0 1 1 1 1 1\n"
      "3 0 2 1 255 0 0\n3 0 1 3 0.5 0.5 0.5 1\n3 1 2 3\n3 0 3 2 9\n";
  const char* noff = "NOFF\n4 4 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n0 0 1 0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  const char* cnoff =
      "CNOFF\n4 4 0\n0 0 0 0 0 1 1 1 1\n1 0 0 0 0 1 1 1 1\n0 1 0 0 0 1 1 1 1\n0 0 1 0 0 1 1 1 1\n"
      "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  for (const char* text : {coff, noff, cnoff}) {
    auto r = readMesh(text, MeshFormat::Off);
    ASSERT_TRUE(r.ok()) << r.error().message;
    expectPositionsBitwise(r->mesh.positions, kTetraPositions);
    EXPECT_EQ(r->mesh.indices, kTetraIndices);
  }
}

TEST(ReadOff, HandlesCrlf) {
  std::string off;
  for (char c : std::string(kCubeOff)) {
    if (c == '\n') off += '\r';
    off += c;
  }
  auto r = readMesh(off, MeshFormat::Off);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.faceCount(), 12u);
}

TEST(ReadOffErrors, BadHeader) {
  EXPECT_READ_ERROR(readMesh("OFX\n4 4 0\n", MeshFormat::Off), ErrorCode::BadHeader, "line 1");
  EXPECT_READ_ERROR(readMesh("OFF\nfour 4 0\n0 0 0\n", MeshFormat::Off), ErrorCode::BadHeader, "line 2");
  EXPECT_READ_ERROR(readMesh("# c\nOFF\n4\n0 0 0\n", MeshFormat::Off), ErrorCode::BadHeader, "line 3");
  EXPECT_READ_ERROR(readMesh("OFF BINARY\n", MeshFormat::Off), ErrorCode::Unsupported, "line 1");
  EXPECT_READ_ERROR(readMesh("4OFF\n1 1 0\n0 0 0 0\n", MeshFormat::Off), ErrorCode::Unsupported, "line 1");
}

TEST(ReadOffErrors, MissingCounts) {
  EXPECT_READ_ERROR(readMesh("OFF\n# nothing else\n", MeshFormat::Off), ErrorCode::Truncated, "line 2");
}

TEST(ReadOffErrors, NegativeCount) {
  EXPECT_READ_ERROR(readMesh("OFF\n-4 4 0\n0 0 0\n", MeshFormat::Off), ErrorCode::BadCount, "line 2");
}

TEST(ReadOffErrors, ImpossibleFaceCountIsRejectedFast) {
  std::string off = "OFF\n4 2000000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n";
  Result<ReadResult> r = Error{};
  const double seconds = secondsFor([&] { r = readMesh(off, MeshFormat::Off); });
  EXPECT_READ_ERROR(r, ErrorCode::BadCount, "line 2: header declares 4 vertices and 2000000000 faces but only 32 bytes follow");
  EXPECT_LT(seconds, 0.05);
}

TEST(ReadOffErrors, ZeroFaces) {
  EXPECT_READ_ERROR(readMesh("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", MeshFormat::Off), ErrorCode::Empty, "line 2");
}

// The tetrahedron written the way real files are: longer than the minimal encoding.
const char* kTetraOffLong =
    "OFF\n"
    "4 4 6\n"
    "0.000000 0.000000 0.000000\n"
    "1.000000 0.000000 0.000000\n"
    "0.000000 1.000000 0.000000\n"
    "0.000000 0.000000 1.000000\n"
    "3 0 2 1 \n"
    "3 0 1 3 \n"
    "3 1 2 3 \n"
    "3 0 3 2 \n";

TEST(ReadOffErrors, VertexSectionCut) {
  std::string off = kTetraOffLong;
  off.resize(off.find("0.000000 0.000000 1.000000"));
  EXPECT_READ_ERROR(readMesh(off, MeshFormat::Off), ErrorCode::Truncated, "line 5: the file ends after 3 of 4 vertices");
  off.resize(off.size() - 12);  // "0.000000 1.0" then EOF
  EXPECT_READ_ERROR(readMesh(off, MeshFormat::Off), ErrorCode::Truncated,
                    "line 5: the file ends in the middle of vertex 2");
}

TEST(ReadOffErrors, FaceSectionCut) {
  std::string off = kTetraOffLong;
  off.resize(off.size() - std::string("3 0 3 2 \n").size());
  EXPECT_READ_ERROR(readMesh(off, MeshFormat::Off), ErrorCode::Truncated, "line 9: the file ends after 3 of 4 faces");
  off = kTetraOffLong;
  off.resize(off.size() - 4);  // "3 0 3" then EOF
  EXPECT_READ_ERROR(readMesh(off, MeshFormat::Off), ErrorCode::Truncated, "line 10: the file ends in the middle of face 3");
}

TEST(ReadOffErrors, CutBelowTheMinimumSizeIsTruncatedAndSaysWhereTheDataEnds) {
  // Minimal encoding: once cut, the declared counts no longer fit (nothing is reserved), but
  // the file is only a little short: Truncated, not an absurd count.
  std::string off = kTetraOff;
  off.resize(off.size() - std::string("3 0 3 2\n").size());
  EXPECT_READ_ERROR(readMesh(off, MeshFormat::Off), ErrorCode::Truncated, "line 9: the file ends after 3 of 4 faces");
  // A bad record before the end is still reported as itself.
  EXPECT_READ_ERROR(readMesh("OFF\n3 9 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n2 0 1\n", MeshFormat::Off), ErrorCode::BadFace,
                    "line 7: face 1 has 2 vertices");
}

TEST(ReadOffErrors, NonFiniteCoordinates) {
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\nNaN 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::Off),
                    ErrorCode::NonFiniteCoordinate, "line 4: vertex 1");
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 inf\n3 0 1 2\n", MeshFormat::Off),
                    ErrorCode::NonFiniteCoordinate, "line 5: vertex 2");
}

TEST(ReadOffErrors, BadNumbers) {
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", MeshFormat::Off), ErrorCode::BadNumber,
                    "line 4: vertex 1");
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", MeshFormat::Off), ErrorCode::BadNumber,
                    "line 4: vertex 1 has 2 coordinates");
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", MeshFormat::Off), ErrorCode::BadNumber,
                    "line 6: face 0");
}

TEST(ReadOffErrors, IndexOutOfRange) {
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", MeshFormat::Off), ErrorCode::IndexOutOfRange,
                    "line 6: face 0 references vertex 3 but the file has 3 vertices");
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", MeshFormat::Off), ErrorCode::IndexOutOfRange,
                    "line 6");
}

TEST(ReadOffErrors, BadFaces) {
  EXPECT_READ_ERROR(readMesh("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n2 0 1\n", MeshFormat::Off), ErrorCode::BadFace,
                    "line 7: face 1 has 2 vertices");
  EXPECT_READ_ERROR(readMesh("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n3 0 1 2\n", MeshFormat::Off),
                    ErrorCode::BadFace, "line 6: face 0 declares 4 vertices but lists only 3");
  EXPECT_READ_ERROR(readMesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1000000000 0 1 2\n", MeshFormat::Off),
                    ErrorCode::BadFace, "line 6");
}

// ---- PLY -------------------------------------------------------------------------------

TEST(ReadPly, AsciiTetrahedron) {
  auto r = readMesh(kTetraPlyAscii, MeshFormat::Ply);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, kTetraPositions);
  EXPECT_EQ(r->mesh.indices, kTetraIndices);
  EXPECT_EQ(r->info.format, MeshFormat::Ply);
  EXPECT_EQ(r->info.polygonsRead, 4u);
}

TEST(ReadPly, AsciiSkipsOtherElementsAndProperties) {
  const char* ply =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment CRLF header, extra elements\r\n"
      "element vertex 4\r\n"
      "property float nx\r\n"
      "property double x\r\n"
      "property double y\r\n"
      "property double z\r\n"
      "property list uchar float texcoord\r\n"
      "property uchar red\r\n"
      "element edge 1\r\n"
      "property int vertex1\r\n"
      "property int vertex2\r\n"
      "element face 2\r\n"
      "property uchar flags\r\n"
      "property list uint8 uint32 vertex_index\r\n"
      "element empty 5\r\n"
      "end_header\r\n"
      "9 0 0 0 2 0.5 0.5 255\r\n"
      "9 1 0 0 0 255\r\n"
      "9 1 1 0 1 7 255\r\n"
      "9 0 1 0 0 255\r\n"
      "0 1\r\n"
      "1 4 0 1 2 3\r\n"
      "1 3 0 2 3";
  auto r = readMesh(ply, MeshFormat::Ply);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});
  EXPECT_EQ(r->mesh.indices, (std::vector<int32_t>{0, 1, 2, 0, 2, 3, 0, 2, 3}));
  EXPECT_EQ(r->info.polygonsRead, 2u);
  EXPECT_EQ(r->info.polygonsTriangulated, 1u);
}

struct BinaryCase {
  bool bigEndian;
  const char* coordType;
  const char* countType;
  const char* indexType;
  bool extras;
};

class ReadPlyBinary : public ::testing::TestWithParam<BinaryCase> {};

TEST_P(ReadPlyBinary, ReadsTetrahedronAndQuadCube) {
  const BinaryCase c = GetParam();
  PlyBinarySpec spec;
  spec.bigEndian = c.bigEndian;
  spec.coordType = c.coordType;
  spec.countType = c.countType;
  spec.indexType = c.indexType;
  spec.extras = c.extras;

  const bool isFloat = spec.coordType == "float" || spec.coordType == "float32";
  const bool isDouble = spec.coordType == "double" || spec.coordType == "float64";
  std::vector<double> expected = kTetraPositions;  // integer coordinate types
  if (isDouble) expected = tetrahedron().positions;
  if (isFloat) {  // values a float holds exactly, including a subnormal and -0
    expected = {0.1f, 1.0f / 3.0f, -0.0f, 1e-30f, 123456.789f, 2.0f / 7.0f,
                -1.0000001f, 1e-40f, 3e38f, 3.14159265f, -2.71828f, 0.3f};
  }

  auto r = readMesh(makeBinaryPly(spec, expected, tetraFaces()), MeshFormat::Ply);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, expected);
  EXPECT_EQ(r->mesh.indices, kTetraIndices);

  const Mesh cube = quadCube();
  std::vector<std::vector<int32_t>> quads;
  for (std::size_t f = 0; f < cube.faceCount(); ++f)
    quads.push_back({cube.corner(f, 0), cube.corner(f, 1), cube.corner(f, 2), cube.corner(f, 3)});
  auto q = readMesh(makeBinaryPly(spec, cube.positions, quads), MeshFormat::Ply);
  ASSERT_TRUE(q.ok()) << q.error().message;
  EXPECT_EQ(q->mesh.indices, fanOfQuads(cube));
  EXPECT_EQ(q->info.polygonsRead, 6u);
  EXPECT_EQ(q->info.polygonsTriangulated, 6u);
}

INSTANTIATE_TEST_SUITE_P(
    Types, ReadPlyBinary,
    ::testing::Values(BinaryCase{false, "float", "uchar", "int", false}, BinaryCase{true, "float", "uchar", "int", false},
                      BinaryCase{false, "double", "int", "uint", false}, BinaryCase{true, "double", "int", "uint", false},
                      BinaryCase{false, "float32", "ushort", "uint16", true},
                      BinaryCase{true, "float64", "ushort", "int32", true}, BinaryCase{true, "float", "uint8", "uint8", true},
                      BinaryCase{false, "double", "char", "short", true}, BinaryCase{true, "short", "uint", "int", false},
                      BinaryCase{false, "int", "int16", "uint32", true}));

TEST(ReadPlyErrors, BadHeaders) {
  EXPECT_READ_ERROR(readMesh("plx\nformat ascii 1.0\nend_header\n", MeshFormat::Ply), ErrorCode::BadHeader, "line 1");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 2.0\nend_header\n", MeshFormat::Ply), ErrorCode::BadHeader, "line 2");
  EXPECT_READ_ERROR(readMesh("ply\nformat binary_middle_endian 1.0\nend_header\n", MeshFormat::Ply), ErrorCode::BadHeader,
                    "line 2");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", MeshFormat::Ply),
                    ErrorCode::BadHeader, "line 4: unknown property type 'quad'");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nproperty float x\nend_header\n", MeshFormat::Ply),
                    ErrorCode::BadHeader, "line 3");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelemental vertex 1\nend_header\n", MeshFormat::Ply),
                    ErrorCode::BadHeader, "line 3");
  EXPECT_READ_ERROR(readMesh("ply\nelement vertex 1\nproperty float x\nend_header\n", MeshFormat::Ply),
                    ErrorCode::BadHeader, "'format'");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0\n1 0\n0 1\n3 0 1 2\n",
                             MeshFormat::Ply),
                    ErrorCode::BadHeader, "line 3: element 'vertex' has no property 'z'");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n",
                             MeshFormat::Ply),
                    ErrorCode::BadHeader, "line 7");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
                             MeshFormat::Ply),
                    ErrorCode::BadHeader, "line 8");
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n",
                             MeshFormat::Ply),
                    ErrorCode::BadHeader, "no 'vertex' element");
}

TEST(ReadPlyErrors, HeaderWithoutEnd) {
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", MeshFormat::Ply),
                    ErrorCode::Truncated, "line 4");
  EXPECT_READ_ERROR(readMesh("ply", MeshFormat::Ply), ErrorCode::Truncated, "line 1");
}

TEST(ReadPlyErrors, PointCloudHasNoFaces) {
  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                             "property float z\nend_header\n0 0 0\n",
                             MeshFormat::Ply),
                    ErrorCode::Empty, "no 'face' element");
}

TEST(ReadPlyErrors, ImpossibleCountsAreRejectedFast) {
  std::string ascii = kTetraPlyAscii;
  ascii.replace(ascii.find("element face 4"), 14, "element face 2000000000");
  Result<ReadResult> r = Error{};
  double seconds = secondsFor([&] { r = readMesh(ascii, MeshFormat::Ply); });
  EXPECT_READ_ERROR(r, ErrorCode::BadCount, "line 8: header declares 2000000000 faces but only 56 bytes follow (each face needs at least 8)");
  EXPECT_LT(seconds, 0.05);

  std::string binary = makeBinaryPly({}, kTetraPositions, tetraFaces());
  binary.replace(binary.find("element face 4"), 14, "element face 2000000000");
  seconds = secondsFor([&] { r = readMesh(binary, MeshFormat::Ply); });
  EXPECT_READ_ERROR(r, ErrorCode::BadCount, "header declares 2000000000 faces but only 100 bytes follow (each face needs at least 13)");
  EXPECT_LT(seconds, 0.05);

  std::string vertices = makeBinaryPly({}, kTetraPositions, tetraFaces());
  vertices.replace(vertices.find("element vertex 4"), 16, "element vertex 4000000000");
  EXPECT_READ_ERROR(readMesh(vertices, MeshFormat::Ply), ErrorCode::BadCount, "header declares 4000000000 vertices");

  EXPECT_READ_ERROR(readMesh("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", MeshFormat::Ply),
                    ErrorCode::BadCount, "line 3");
}

TEST(ReadPlyErrors, AsciiTruncated) {
  // Written like real files: longer than the minimal encoding.
  std::string ply = kTetraPlyAscii;
  ply.replace(ply.find("0 0 0\n1 0 0\n0 1 0\n0 0 1\n"), 24,
              "0.000000e+00 0.000000e+00 0.000000e+00\n1.000000e+00 0.000000e+00 0.000000e+00\n"
              "0.000000e+00 1.000000e+00 0.000000e+00\n0.000000e+00 0.000000e+00 1.000000e+00\n");
  ASSERT_TRUE(readMesh(ply, MeshFormat::Ply).ok());
  std::string cut = ply.substr(0, ply.size() - 4);  // inside the last face: "3 0 "
  EXPECT_READ_ERROR(readMesh(cut, MeshFormat::Ply), ErrorCode::Truncated, "line 18: the file ends in face 3 of 4");
  cut = ply.substr(0, ply.find("0.000000e+00 1.000000e+00") + 13);
  EXPECT_READ_ERROR(readMesh(cut, MeshFormat::Ply), ErrorCode::Truncated, "line 13: the file ends in vertex 2 of 4");
  // The minimal encoding cut: the counts no longer fit, but only just: still Truncated.
  cut = std::string(kTetraPlyAscii).substr(0, std::string(kTetraPlyAscii).size() - 4);
  EXPECT_READ_ERROR(readMesh(cut, MeshFormat::Ply), ErrorCode::Truncated, "line 18: the file ends in face 3 of 4");
}

TEST(ReadPlyErrors, AsciiBadValues) {
  std::string ply = kTetraPlyAscii;
  ply.replace(ply.find("1 0 0\n"), 6, "1 nan 0\n");
  EXPECT_READ_ERROR(readMesh(ply, MeshFormat::Ply), ErrorCode::NonFiniteCoordinate, "line 12: vertex 1");
  ply = kTetraPlyAscii;
  ply.replace(ply.find("1 0 0\n"), 6, "1 0 O\n");
  EXPECT_READ_ERROR(readMesh(ply, MeshFormat::Ply), ErrorCode::BadNumber, "line 12: vertex 1");
  ply = kTetraPlyAscii;
  ply.replace(ply.find("3 1 2 3\n"), 8, "3 1 2 4\n");
  EXPECT_READ_ERROR(readMesh(ply, MeshFormat::Ply), ErrorCode::IndexOutOfRange,
                    "line 17: face 2 references vertex 4 but the file has 4 vertices");
  ply = kTetraPlyAscii;
  ply.replace(ply.find("3 1 2 3\n"), 8, "2 1 2 3\n");
  EXPECT_READ_ERROR(readMesh(ply, MeshFormat::Ply), ErrorCode::BadFace, "line 17: face 2 has 2 vertices");
}

TEST(ReadPlyErrors, BinaryCutMidRecord) {
  // Triangles are the smallest faces, so a triangle mesh cut anywhere fails the size check
  // (nothing is reserved), yet a file that holds most of its data is Truncated, with the place.
  std::string tri = makeBinaryPly({}, kTetraPositions, tetraFaces());
  const std::size_t triData = tri.find("end_header\n") + 11;
  tri.resize(tri.size() - 5);
  EXPECT_READ_ERROR(readMesh(tri, MeshFormat::Ply), ErrorCode::Truncated,
                    "face 3 at byte offset " + std::to_string(triData + 48 + 39) + ": the file ends in the middle of the face");
  tri.resize(triData + 30);
  EXPECT_READ_ERROR(readMesh(tri, MeshFormat::Ply), ErrorCode::Truncated,
                    "vertex 2 at byte offset " + std::to_string(triData + 24) + ": the file ends in the middle of the vertex");
  // Cut to under a quarter of its data, the declared counts are absurd for the file: BadCount.
  tri.resize(triData + 10);
  EXPECT_READ_ERROR(readMesh(tri, MeshFormat::Ply), ErrorCode::BadCount, "bytes follow");
  // Quads are larger than the minimum, so the counts fit and the data ends inside face 5.
  const Mesh cube = quadCube();
  std::vector<std::vector<int32_t>> quads;
  for (std::size_t f = 0; f < cube.faceCount(); ++f)
    quads.push_back({cube.corner(f, 0), cube.corner(f, 1), cube.corner(f, 2), cube.corner(f, 3)});
  std::string quad = makeBinaryPly({}, cube.positions, quads);
  const std::size_t dataStart = quad.find("end_header\n") + 11;
  quad.resize(quad.size() - 7);
  const std::size_t face5 = dataStart + 8 * 12 + 5 * 17;
  EXPECT_READ_ERROR(readMesh(quad, MeshFormat::Ply), ErrorCode::Truncated,
                    "face 5 at byte offset " + std::to_string(face5) + ": the file ends in the middle of the face");
}

TEST(ReadPlyErrors, BinaryBadValues) {
  PlyBinarySpec spec;
  std::vector<double> positions = kTetraPositions;
  positions[4] = std::numeric_limits<double>::quiet_NaN();
  std::string ply = makeBinaryPly(spec, positions, tetraFaces());
  const std::size_t dataStart = ply.find("end_header\n") + 11;
  EXPECT_READ_ERROR(readMesh(ply, MeshFormat::Ply), ErrorCode::NonFiniteCoordinate,
                    "vertex 1 at byte offset " + std::to_string(dataStart + 12) + ": coordinate y is not finite");
  positions[4] = std::numeric_limits<double>::infinity();
  spec.coordType = "double";
  EXPECT_READ_ERROR(readMesh(makeBinaryPly(spec, positions, tetraFaces()), MeshFormat::Ply),
                    ErrorCode::NonFiniteCoordinate, "vertex 1 at byte offset");

  auto faces = tetraFaces();
  faces[2] = {1, 2, 4};
  EXPECT_READ_ERROR(readMesh(makeBinaryPly({}, kTetraPositions, faces), MeshFormat::Ply), ErrorCode::IndexOutOfRange,
                    "face 2 at byte offset " + std::to_string(dataStart + 48 + 26) +
                        ": face references vertex 4 but the file has 4 vertices");
  faces[2] = {1, -2, 3};
  EXPECT_READ_ERROR(readMesh(makeBinaryPly({}, kTetraPositions, faces), MeshFormat::Ply), ErrorCode::IndexOutOfRange,
                    "face 2 at byte offset");
  faces[2] = {1, 2};
  EXPECT_READ_ERROR(readMesh(makeBinaryPly({}, kTetraPositions, faces), MeshFormat::Ply), ErrorCode::BadFace,
                    "face 2 at byte offset " + std::to_string(dataStart + 48 + 26) + ": face has 2 vertices");
}

// ---- STL -------------------------------------------------------------------------------

TEST(ReadStl, AsciiTetrahedronIsWelded) {
  auto r = readMesh(tetraStlAscii(), MeshFormat::Stl);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectWellFormed(r->mesh);
  EXPECT_EQ(r->mesh.vertexCount(), 4u);
  EXPECT_EQ(r->mesh.faceCount(), 4u);
  EXPECT_EQ(r->info.verticesWelded, 8u);
  EXPECT_EQ(r->info.polygonsRead, 4u);
  EXPECT_EQ(r->info.format, MeshFormat::Stl);
  // First-seen order: the corners of facet 0 are vertices 0, 1, 2.
  EXPECT_EQ(std::vector<int32_t>(r->mesh.indices.begin(), r->mesh.indices.begin() + 3), (std::vector<int32_t>{0, 1, 2}));
  expectPositionsBitwise(std::vector<double>(r->mesh.positions.begin(), r->mesh.positions.begin() + 3), {0, 0, 0});
}

TEST(ReadStl, AsciiIsTolerantOfLayout) {
  const char* stl =
      "  SOLID   weird name with spaces\r\n"
      "facet normal 0 0 -1 outer loop\r\n"
      "\tvertex 0 0 0\r\n\tvertex 0 1 0   vertex 1 0 0\r\n"
      "endloop endfacet\r\n"
      "FACET NORMAL 0 0 0\n OUTER LOOP\n VERTEX 0 0 0\n VERTEX 1 0 0\n VERTEX 1 1 0\n VERTEX 0 1 0\n ENDLOOP\n ENDFACET\n"
      "endsolid weird name\n"
      "solid second\n"
      "facet normal nan nan nan\nouter loop\nvertex 5 5 5\nvertex 6 5 5\nvertex 5 6 5\nendloop\nendfacet\n"
      "endsolid";
  auto r = readMesh(stl, MeshFormat::Stl);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectWellFormed(r->mesh);
  EXPECT_EQ(r->mesh.faceCount(), 4u);  // 1 + quad as 2 + 1
  EXPECT_EQ(r->mesh.vertexCount(), 7u);
  EXPECT_EQ(r->info.polygonsRead, 3u);
  EXPECT_EQ(r->info.polygonsTriangulated, 1u);
  EXPECT_EQ(r->info.verticesWelded, 3u);  // (0 0 0), (1 0 0) and (0 1 0) seen again in the quad
}

TEST(ReadStl, BinaryTetrahedronIsWelded) {
  auto r = readMesh(tetraStlBinary(), MeshFormat::Stl);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectWellFormed(r->mesh);
  EXPECT_EQ(r->mesh.vertexCount(), 4u);
  EXPECT_EQ(r->mesh.faceCount(), 4u);
  EXPECT_EQ(r->info.verticesWelded, 8u);
  EXPECT_EQ(r->info.polygonsRead, 4u);
}

TEST(ReadStl, BinaryStartingWithSolid) {
  const std::string stl = tetraStlBinary("solid tetra exported by a CAD tool");
  auto sniffed = sniffFormat(stl);
  ASSERT_TRUE(sniffed.ok());
  EXPECT_EQ(*sniffed, MeshFormat::Stl);
  auto r = readMesh(stl, MeshFormat::Stl);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.vertexCount(), 4u);
  EXPECT_EQ(r->info.verticesWelded, 8u);
  // Same file with one trailing byte: no longer an exact size, but its control bytes say binary.
  EXPECT_READ_ERROR(readMesh(stl.substr(0, stl.size() - 1), MeshFormat::Stl), ErrorCode::Truncated,
                    "face 3 at byte offset 234: the file ends in the middle of the face");
}

TEST(ReadStl, WeldingIsBitwise) {
  // +0 and -0 compare equal as doubles but differ bitwise: they stay separate vertices.
  const char* stl =
      "solid s\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 0\nouter loop\nvertex -0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid s\n";
  auto r = readMesh(stl, MeshFormat::Stl);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.vertexCount(), 4u);
  EXPECT_EQ(r->info.verticesWelded, 2u);
}

TEST(ReadStlErrors, Binary) {
  EXPECT_READ_ERROR(readMesh(std::string("\x01\x02\x03", 3), MeshFormat::Stl), ErrorCode::Truncated, "byte offset 3");
  std::string cut = tetraStlBinary();
  cut.resize(cut.size() - 20);
  EXPECT_READ_ERROR(readMesh(cut, MeshFormat::Stl), ErrorCode::Truncated, "face 3 at byte offset 234");
  cut.resize(84 + 40);  // under a quarter of the declared 4 faces
  EXPECT_READ_ERROR(readMesh(cut, MeshFormat::Stl), ErrorCode::BadCount,
                    "byte offset 80: header declares 4 faces but only 40 bytes follow (each face needs 50)");
  std::string huge = tetraStlBinary();
  huge[80] = huge[81] = huge[82] = huge[83] = '\x7f';
  Result<ReadResult> r = Error{};
  const double seconds = secondsFor([&] { r = readMesh(huge, MeshFormat::Stl); });
  EXPECT_READ_ERROR(r, ErrorCode::BadCount, "byte offset 80: header declares 2139062143 faces but only 200 bytes follow");
  EXPECT_LT(seconds, 0.05);
  std::string nan = tetraStlBinary();
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[84 + 2 * 50 + 12 + 12 + 4], &qnan, 4);
  EXPECT_READ_ERROR(readMesh(nan, MeshFormat::Stl), ErrorCode::NonFiniteCoordinate, "face 2 at byte offset 184: corner 1");
  std::string none(84, '\0');
  EXPECT_READ_ERROR(readMesh(none, MeshFormat::Stl), ErrorCode::Empty, "0 faces");
}

TEST(ReadStlErrors, Ascii) {
  std::string cut = tetraStlAscii();
  cut.resize(cut.find("endloop", cut.find("facet", 100)));
  EXPECT_READ_ERROR(readMesh(cut, MeshFormat::Stl), ErrorCode::Truncated, "line 14: the file ends in the middle of facet 1");
  std::string bad = tetraStlAscii();
  bad.replace(bad.find("outer loop", 100), 10, "outer lop");
  EXPECT_READ_ERROR(readMesh(bad, MeshFormat::Stl), ErrorCode::BadHeader, "line 10: expected 'loop' in facet 1, found 'lop'");
  bad = tetraStlAscii();
  bad.replace(bad.find("vertex 1 0 0"), 12, "vertex 1 inf 0");
  EXPECT_READ_ERROR(readMesh(bad, MeshFormat::Stl), ErrorCode::NonFiniteCoordinate, "line 6");
  bad = tetraStlAscii();
  bad.replace(bad.find("vertex 1 0 0"), 12, "vertex 1 O 0");
  EXPECT_READ_ERROR(readMesh(bad, MeshFormat::Stl), ErrorCode::BadNumber, "line 6");
  EXPECT_READ_ERROR(readMesh("solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
                             MeshFormat::Stl),
                    ErrorCode::BadFace, "line 2: facet 0 has 2 vertices");
  EXPECT_READ_ERROR(readMesh("solid x\nendsolid x\n", MeshFormat::Stl), ErrorCode::Empty, "no facets");
  EXPECT_READ_ERROR(readMesh("solid x\nfacets normal 0 0 0\n", MeshFormat::Stl), ErrorCode::BadHeader, "line 2");
}

// ---- sniffing and paths ----------------------------------------------------------------

TEST(Sniff, RecognizesEachFormat) {
  EXPECT_EQ(*sniffFormat(kTetraObj), MeshFormat::Obj);
  EXPECT_EQ(*sniffFormat("v 1 2 3\n"), MeshFormat::Obj);
  EXPECT_EQ(*sniffFormat(kTetraOff), MeshFormat::Off);
  EXPECT_EQ(*sniffFormat("# CGAL\n\nCOFF 3 1 0\n"), MeshFormat::Off);
  EXPECT_EQ(*sniffFormat(kTetraPlyAscii), MeshFormat::Ply);
  EXPECT_EQ(*sniffFormat(makeBinaryPly({}, kTetraPositions, tetraFaces())), MeshFormat::Ply);
  EXPECT_EQ(*sniffFormat(tetraStlAscii()), MeshFormat::Stl);
  EXPECT_EQ(*sniffFormat(tetraStlBinary()), MeshFormat::Stl);
}

TEST(Sniff, RejectsUnknownContent) {
  EXPECT_READ_ERROR(sniffFormat("hello world\n"), ErrorCode::UnknownFormat, "no supported format");
  EXPECT_READ_ERROR(sniffFormat(std::string("\x00\x01\x02", 3)), ErrorCode::UnknownFormat, "no supported format");
  EXPECT_READ_ERROR(sniffFormat(""), ErrorCode::Empty, "empty");
  EXPECT_READ_ERROR(sniffFormat(" \n\t\r\n"), ErrorCode::Empty, "whitespace");
}

TEST(FormatFromPath, UsesTheExtensionCaseInsensitively) {
  EXPECT_EQ(*formatFromPath("a/b/mesh.obj"), MeshFormat::Obj);
  EXPECT_EQ(*formatFromPath("MESH.OFF"), MeshFormat::Off);
  EXPECT_EQ(*formatFromPath("x.tar.Ply"), MeshFormat::Ply);
  EXPECT_EQ(*formatFromPath("C:\\models\\part.StL"), MeshFormat::Stl);
  EXPECT_READ_ERROR(formatFromPath("dir.obj/mesh"), ErrorCode::UnknownFormat, "'dir.obj/mesh'");
  EXPECT_READ_ERROR(formatFromPath("mesh.3ds"), ErrorCode::UnknownFormat, "'mesh.3ds'");
  EXPECT_READ_ERROR(formatFromPath("obj"), ErrorCode::UnknownFormat, "'obj'");
  EXPECT_STREQ(formatName(MeshFormat::Obj), "obj");
  EXPECT_STREQ(formatName(MeshFormat::Off), "off");
  EXPECT_STREQ(formatName(MeshFormat::Ply), "ply");
  EXPECT_STREQ(formatName(MeshFormat::Stl), "stl");
}

TEST(ReadMeshFile, ReadsByExtensionOrContent) {
  TempDir dir;
  writeFile(dir.file("tetra.off"), kTetraOff);
  auto r = readMeshFile(dir.file("tetra.off"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.indices, kTetraIndices);

  writeFile(dir.file("tetra.mesh"), kTetraPlyAscii);  // unknown extension: sniffed
  r = readMeshFile(dir.file("tetra.mesh"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->info.format, MeshFormat::Ply);

  writeFile(dir.file("notes.txt"), "hello\n");
  EXPECT_READ_ERROR(readMeshFile(dir.file("notes.txt")), ErrorCode::UnknownFormat, dir.file("notes.txt"));

  writeFile(dir.file("wrong.obj"), kTetraOff);  // the extension decides
  EXPECT_FALSE(readMeshFile(dir.file("wrong.obj")).ok());
}

TEST(ReadMeshFile, IoErrorsNameThePath) {
  TempDir dir;
  const std::string missing = dir.file("missing.obj");
  EXPECT_READ_ERROR(readMeshFile(missing), ErrorCode::Io, "'" + missing + "'");
  EXPECT_READ_ERROR(readMeshFile(dir.path()), ErrorCode::Io, "'" + dir.path() + "'");
}

// ---- writers ---------------------------------------------------------------------------

struct WriteCase {
  MeshFormat format;
  PlyEncoding encoding;
  const char* name;
};

class WriteRoundTrip : public ::testing::TestWithParam<WriteCase> {};

TEST_P(WriteRoundTrip, TrianglesAreExact) {
  const WriteCase c = GetParam();
  const Mesh mesh = tetrahedron();
  WriteOptions options;
  options.plyEncoding = c.encoding;
  auto written = writeMesh(mesh, c.format, options);
  ASSERT_TRUE(written.ok()) << written.error().message;
  auto r = readMesh(*written, c.format);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, mesh.positions);
  EXPECT_EQ(r->mesh.indices, mesh.indices);
  EXPECT_EQ(r->info.polygonsTriangulated, 0u);
  auto sniffed = sniffFormat(*written);
  ASSERT_TRUE(sniffed.ok());
  EXPECT_EQ(*sniffed, c.format);
}

TEST_P(WriteRoundTrip, QuadsComeBackFanTriangulated) {
  const WriteCase c = GetParam();
  const Mesh mesh = quadCube();
  WriteOptions options;
  options.plyEncoding = c.encoding;
  auto written = writeMesh(mesh, c.format, options);
  ASSERT_TRUE(written.ok()) << written.error().message;
  auto r = readMesh(*written, c.format);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, mesh.positions);
  EXPECT_EQ(r->mesh.faceCount(), 12u);
  EXPECT_EQ(r->mesh.indices, fanOfQuads(mesh));
  EXPECT_EQ(r->info.polygonsRead, 6u);
  EXPECT_EQ(r->info.polygonsTriangulated, 6u);
}

TEST_P(WriteRoundTrip, ThroughAFile) {
  const WriteCase c = GetParam();
  TempDir dir;
  const std::string path = dir.file(std::string("mesh.") + formatName(c.format));
  WriteOptions options;
  options.plyEncoding = c.encoding;
  writeFile(path, "old contents");
  Status s = writeMeshFile(tetrahedron(), path, options);
  ASSERT_TRUE(s.ok()) << s.error().message;
  auto r = readMeshFile(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expectPositionsBitwise(r->mesh.positions, tetrahedron().positions);
  EXPECT_EQ(dir.listFiles(), std::vector<std::string>{std::string("mesh.") + formatName(c.format)});  // no temp left
}

INSTANTIATE_TEST_SUITE_P(Formats, WriteRoundTrip,
                         ::testing::Values(WriteCase{MeshFormat::Obj, PlyEncoding::Ascii, "obj"},
                                           WriteCase{MeshFormat::Off, PlyEncoding::Ascii, "off"},
                                           WriteCase{MeshFormat::Ply, PlyEncoding::Ascii, "plyAscii"},
                                           WriteCase{MeshFormat::Ply, PlyEncoding::BinaryLittleEndian, "plyBinary"}),
                         [](const ::testing::TestParamInfo<WriteCase>& p) { return std::string(p.param.name); });

TEST(Write, BinaryPlyIsLittleEndianDoubles) {
  Mesh m;
  m.positions = {1.0, 2.0, 3.0, 0, 0, 0, 0, 1, 0};
  m.indices = {0, 1, 2};
  auto written = writeMesh(m, MeshFormat::Ply);  // default: binary little endian
  ASSERT_TRUE(written.ok());
  const std::string& s = *written;
  const std::size_t data = s.find("end_header\n") + 11;
  ASSERT_NE(s.find("format binary_little_endian 1.0\n"), std::string::npos);
  ASSERT_EQ(s.size(), data + 9 * 8 + 1 + 3 * 4);
  EXPECT_EQ(s.substr(data, 8), std::string("\x00\x00\x00\x00\x00\x00\xf0\x3f", 8));  // 1.0
  EXPECT_EQ(s[data + 72], '\x03');
}

TEST(Write, OffAndObjText) {
  Mesh m;
  m.positions = {0.5, 0, -2, 1, 0, 0, 0, 1, 0};
  m.indices = {0, 1, 2};
  auto off = writeMesh(m, MeshFormat::Off);
  ASSERT_TRUE(off.ok());
  EXPECT_EQ(*off, "OFF\n3 1 0\n0.5 0 -2\n1 0 0\n0 1 0\n3 0 1 2\n");
  auto obj = writeMesh(m, MeshFormat::Obj);
  ASSERT_TRUE(obj.ok());
  EXPECT_NE(obj->find("v 0.5 0 -2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), std::string::npos);
}

TEST(Write, StlIsUnsupported) {
  EXPECT_READ_ERROR(writeMesh(tetrahedron(), MeshFormat::Stl), ErrorCode::Unsupported, "STL");
  TempDir dir;
  const Status s = writeMeshFile(tetrahedron(), dir.file("out.stl"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::Unsupported);
  EXPECT_TRUE(dir.listFiles().empty());
}

TEST(Write, InvalidMeshes) {
  Mesh m = tetrahedron();
  m.degree = 5;
  EXPECT_READ_ERROR(writeMesh(m, MeshFormat::Obj), ErrorCode::InvalidArgument, "degree 5");
  m = tetrahedron();
  m.positions.push_back(1.0);
  EXPECT_READ_ERROR(writeMesh(m, MeshFormat::Off), ErrorCode::InvalidArgument, "multiple of 3");
  m = tetrahedron();
  m.indices.push_back(0);
  EXPECT_READ_ERROR(writeMesh(m, MeshFormat::Ply), ErrorCode::InvalidArgument, "multiple of its degree 3");
  m = tetrahedron();
  m.indices[7] = 4;
  EXPECT_READ_ERROR(writeMesh(m, MeshFormat::Obj), ErrorCode::InvalidArgument, "face 2 references vertex 4 but the mesh has 4 vertices");
  m = tetrahedron();
  m.indices[0] = -1;
  EXPECT_READ_ERROR(writeMesh(m, MeshFormat::Obj), ErrorCode::InvalidArgument, "face 0");
  m = tetrahedron();
  m.positions[5] = std::nan("");
  EXPECT_READ_ERROR(writeMesh(m, MeshFormat::Obj), ErrorCode::InvalidArgument, "vertex 1");
}

TEST(WriteMeshFile, FailuresLeaveNothingBehind) {
  TempDir dir;
  const std::string inMissingDir = dir.file("no/such/dir/mesh.obj");
  Status s = writeMeshFile(tetrahedron(), inMissingDir);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::Io);
  EXPECT_NE(s.error().message.find("'" + inMissingDir + "'"), std::string::npos) << s.error().message;

  // Renaming over a directory fails after the temporary file was written: it must be removed.
  const std::string dirTarget = dir.file("target.obj");
  ASSERT_EQ(mkdir(dirTarget.c_str(), 0755), 0);
  s = writeMeshFile(tetrahedron(), dirTarget);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::Io);
  EXPECT_NE(s.error().message.find("'" + dirTarget + "'"), std::string::npos) << s.error().message;
  EXPECT_EQ(dir.listFiles(), std::vector<std::string>{"target.obj"});
  rmdir(dirTarget.c_str());

  s = writeMeshFile(tetrahedron(), dir.file("mesh.xyz"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::UnknownFormat);
  Mesh bad = tetrahedron();
  bad.degree = 2;
  s = writeMeshFile(bad, dir.file("mesh.obj"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::InvalidArgument);
  EXPECT_TRUE(dir.listFiles().empty());
}

// ---- robustness ------------------------------------------------------------------------

const MeshFormat kAllFormats[] = {MeshFormat::Obj, MeshFormat::Off, MeshFormat::Ply, MeshFormat::Stl};

TEST(Robustness, EmptyAndWhitespaceOnly) {
  for (MeshFormat f : kAllFormats) {
    EXPECT_READ_ERROR(readMesh("", f), ErrorCode::Empty, "empty (0 bytes)");
    EXPECT_READ_ERROR(readMesh("  \r\n\t\n   ", f), ErrorCode::Empty, "whitespace");
  }
  EXPECT_READ_ERROR(readMesh("# just a comment\n\n", MeshFormat::Off), ErrorCode::Empty, "comments");
}

std::vector<std::string> validSamples() {
  PlyBinarySpec be;
  be.bigEndian = true;
  be.coordType = "double";
  be.countType = "int";
  be.extras = true;
  return {kTetraObj,
          kTetraOff,
          kCubeOff,
          kTetraPlyAscii,
          makeBinaryPly({}, kTetraPositions, tetraFaces()),
          makeBinaryPly(be, kTetraPositions, tetraFaces()),
          tetraStlAscii(),
          tetraStlBinary(),
          tetraStlBinary("solid but binary")};
}

TEST(Robustness, RandomGarbageIsAnErrorNotACrash) {
  std::mt19937 rng(20240611);
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t size = 1 + rng() % (trial < 150 ? 64 : 4096);
    std::string bytes(size, '\0');
    for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
    for (MeshFormat f : kAllFormats) {
      auto r = readMesh(bytes, f);
      EXPECT_FALSE(r.ok()) << "trial " << trial << " format " << formatName(f);
    }
    (void)sniffFormat(bytes);
  }
}

TEST(Robustness, GarbageAfterValidHeaders) {
  std::mt19937 rng(7);
  const std::string headers[] = {"OFF\n3 1 0\n", std::string(kTetraPlyAscii).substr(0, std::string(kTetraPlyAscii).find("end_header") + 11),
                                 "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                                 "property double z\nelement face 1\nproperty list uint uint vertex_indices\nend_header\n",
                                 "solid x\nfacet normal 0 0 0\nouter loop\n"};
  const MeshFormat formats[] = {MeshFormat::Off, MeshFormat::Ply, MeshFormat::Ply, MeshFormat::Stl};
  for (int trial = 0; trial < 200; ++trial) {
    for (int h = 0; h < 4; ++h) {
      std::string bytes = headers[h];
      const std::size_t extra = rng() % 512;
      for (std::size_t i = 0; i < extra; ++i) bytes += static_cast<char>(rng() & 0xff);
      auto r = readMesh(bytes, formats[h]);
      if (r.ok()) expectWellFormed(r->mesh);
    }
  }
}

TEST(Robustness, EveryPrefixOfValidFiles) {
  for (const std::string& sample : validSamples()) {
    for (std::size_t n = 0; n < sample.size(); ++n) {
      const std::string prefix = sample.substr(0, n);
      for (MeshFormat f : kAllFormats) {
        auto r = readMesh(prefix, f);
        if (r.ok()) {
          expectWellFormed(r->mesh);
        } else {
          EXPECT_FALSE(r.error().message.empty());
          EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
        }
      }
    }
  }
}

TEST(Robustness, RandomMutationsOfValidFiles) {
  std::mt19937 rng(12345);
  const char interesting[] = {'\0', '\n', '\r', ' ', '#', '-', '9', '/', '\xff', 'e', '.', '\x7f'};
  for (const std::string& sample : validSamples()) {
    for (int trial = 0; trial < 400; ++trial) {
      std::string bytes = sample;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = rng() % bytes.size();
        switch (rng() % 3) {
          case 0: bytes[at] = static_cast<char>(rng() & 0xff); break;
          case 1: bytes[at] = interesting[rng() % sizeof interesting]; break;
          default: bytes.insert(at, 1, interesting[rng() % sizeof interesting]); break;
        }
      }
      for (MeshFormat f : kAllFormats) {
        auto r = readMesh(bytes, f);
        if (r.ok()) expectWellFormed(r->mesh);
      }
    }
  }
}

TEST(Robustness, NulBytesInTheMiddle) {
  std::string obj = kTetraObj;
  obj.insert(obj.find("v 1 0 0") + 3, 1, '\0');
  EXPECT_READ_ERROR(readMesh(obj, MeshFormat::Obj), ErrorCode::BadNumber, "line 3");
  std::string off = kTetraOff;
  off.insert(off.find("3 1 2 3") + 2, 1, '\0');
  EXPECT_READ_ERROR(readMesh(off, MeshFormat::Off), ErrorCode::BadNumber, "line 9");
  std::string ply = kTetraPlyAscii;
  ply.insert(ply.find("0 1 0\n") + 1, 1, '\0');
  EXPECT_READ_ERROR(readMesh(ply, MeshFormat::Ply), ErrorCode::BadNumber, "line 13");
  std::string stl = tetraStlAscii();
  stl.insert(stl.find("endloop"), 1, '\0');
  EXPECT_FALSE(readMesh(stl, MeshFormat::Stl).ok());
}

TEST(Robustness, ReadLimits) {
  ReadLimits small;
  small.maxVertices = 3;
  EXPECT_READ_ERROR(readMesh(kTetraObj, MeshFormat::Obj, small), ErrorCode::TooLarge, "line 5");
  EXPECT_READ_ERROR(readMesh(kTetraOff, MeshFormat::Off, small), ErrorCode::TooLarge, "line 2");
  EXPECT_READ_ERROR(readMesh(kTetraPlyAscii, MeshFormat::Ply, small), ErrorCode::TooLarge, "line 4");
  EXPECT_READ_ERROR(readMesh(tetraStlAscii(), MeshFormat::Stl, small), ErrorCode::TooLarge, "line");
  EXPECT_READ_ERROR(readMesh(tetraStlBinary(), MeshFormat::Stl, small), ErrorCode::TooLarge, "byte offset");
  ReadLimits fewFaces;
  fewFaces.maxFaces = 3;
  EXPECT_READ_ERROR(readMesh(kTetraObj, MeshFormat::Obj, fewFaces), ErrorCode::TooLarge, "line 9");
  EXPECT_READ_ERROR(readMesh(kTetraOff, MeshFormat::Off, fewFaces), ErrorCode::TooLarge, "line 2");
  EXPECT_READ_ERROR(readMesh(kTetraPlyAscii, MeshFormat::Ply, fewFaces), ErrorCode::TooLarge, "line 8");
  EXPECT_READ_ERROR(readMesh(tetraStlAscii(), MeshFormat::Stl, fewFaces), ErrorCode::TooLarge, "line");
  EXPECT_READ_ERROR(readMesh(tetraStlBinary(), MeshFormat::Stl, fewFaces), ErrorCode::TooLarge, "byte offset 80");
  // Triangulation can exceed the face limit although the declared polygon count does not.
  ReadLimits elevenTriangles;
  elevenTriangles.maxFaces = 11;
  EXPECT_READ_ERROR(readMesh(kCubeOff, MeshFormat::Off, elevenTriangles), ErrorCode::TooLarge, "line 16");
}

TEST(Robustness, NumbersIgnoreTheLocale) {
  const char* found = nullptr;
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8", "nl_NL.UTF-8"}) {
    if (std::setlocale(LC_NUMERIC, name)) {
      found = name;
      break;
    }
  }
  if (!found) GTEST_SKIP() << "no locale with a decimal comma is installed";
  auto r = readMesh("v 0.5 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj);
  Mesh m = tetrahedron();
  auto written = writeMesh(m, MeshFormat::Off);
  auto back = written.ok() ? readMesh(*written, MeshFormat::Off) : Result<ReadResult>(written.error());
  auto comma = readMesh("v 0,5 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::Obj);
  std::setlocale(LC_NUMERIC, "C");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.positions[0], 0.5);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expectPositionsBitwise(back->mesh.positions, m.positions);
  EXPECT_FALSE(comma.ok());
}

}  // namespace
}  // namespace eigenquad

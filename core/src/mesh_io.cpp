// mesh_io.cpp: OBJ, OFF, PLY and STL readers and writers (see eigenquad/mesh_io.hpp).
//
// Robustness rules every reader follows:
//  - Bytes are only touched through bounds-checked cursors (detail/text_scan.hpp).
//  - A declared count is compared with the bytes that follow before anything is reserved:
//    each valid element has a minimum encoded size, so "count > remaining / minimum" proves
//    the count impossible. Then nothing is reserved and the data is still scanned (vectors
//    grow only with data actually present), so a bad record met first is still reported as
//    itself (BadFace, IndexOutOfRange, ...); when the data runs out the error is Truncated, or
//    BadCount where the counts are absurd for the file (over 4x what its bytes could hold),
//    naming the count and where the data ended. Data that runs out although the counts fit
//    is Truncated. Memory therefore stays a small multiple of the input size.
//  - The first problem is reported with its place: "line N" for text, "face i at byte
//    offset b" for binary data. Element numbers are the file's own: 0-based for OFF, PLY and
//    STL, 1-based for OBJ (whose indices start at 1).
#include "eigenquad/mesh_io.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <vector>

#if __has_include(<unistd.h>)
#include <unistd.h>
#define EIGENQUAD_HAVE_FSYNC 1
#endif

#include "detail/text_scan.hpp"

namespace eigenquad {
namespace {

using detail::allSpace;
using detail::cat;
using detail::equalsIgnoreCase;
using detail::IntParse;
using detail::LineCursor;
using detail::nextToken;
using detail::parseDouble;
using detail::parseInt64;
using detail::quoteToken;
using detail::startsWith;
using detail::TokenCursor;

constexpr uint64_t kInt32Max = static_cast<uint64_t>(std::numeric_limits<int32_t>::max());

// Limits as the readers apply them: Mesh indices are int32, so no more vertices than that.
struct EffectiveLimits {
  uint64_t maxVertices;
  uint64_t maxFaces;
};

EffectiveLimits effectiveLimits(const ReadLimits& limits) {
  return {std::min<uint64_t>(limits.maxVertices, kInt32Max), std::min<uint64_t>(limits.maxFaces, kInt32Max)};
}

Error tooManyVertices(std::string_view where, uint64_t limit) {
  return {ErrorCode::TooLarge, cat(where, "more than ", limit, " vertices (the configured limit)")};
}
// The same when the count is known: `where` ends in "header declares " or "the file has ".
Error tooManyVertices(std::string_view where, uint64_t limit, uint64_t count) {
  return {ErrorCode::TooLarge, cat(where, count, " vertices, more than the limit of ", limit)};
}
Error tooManyFaces(std::string_view where, uint64_t limit) {
  return {ErrorCode::TooLarge, cat(where, "more than ", limit, " triangles (the configured limit)")};
}

std::string line(std::size_t n) { return cat("line ", n, ": "); }

// Running out of data is Truncated, unless the header declared far more than the file could
// ever hold (over 4x its remaining bytes, like 2e9 faces in 1 KB): then the count itself is
// wrong, and the message says both what was declared and where the data ended.
constexpr uint64_t kImpossibleFactor = 4;
bool grosslyTooMany(uint64_t count, uint64_t minBytes, uint64_t available) {
  return count / kImpossibleFactor > available / minBytes;
}

Error explainRanOut(Error error, const std::string& sizeProblem) {
  if (error.code == ErrorCode::Truncated && !sizeProblem.empty())
    return {ErrorCode::BadCount, sizeProblem + "; " + error.message};
  return error;
}

// Emits a polygon as a triangle fan (v0 v1 v2), (v0 v2 v3), ... as its corners arrive.
class FanBuilder {
 public:
  explicit FanBuilder(std::vector<int32_t>& out) : out_(out) {}
  void begin() { n_ = 0; }
  void add(int32_t v) {
    if (n_ == 0) {
      first_ = v;
    } else if (n_ >= 2) {
      out_.push_back(first_);
      out_.push_back(prev_);
      out_.push_back(v);
    }
    prev_ = v;
    ++n_;
  }
  std::size_t corners() const { return n_; }
  std::size_t triangles() const { return out_.size() / 3; }

 private:
  std::vector<int32_t>& out_;
  int32_t first_ = 0;
  int32_t prev_ = 0;
  std::size_t n_ = 0;
};

// Strips an OFF/OBJ '#' comment.
std::string_view stripComment(std::string_view s) {
  const std::size_t hash = s.find('#');
  return hash == std::string_view::npos ? s : s.substr(0, hash);
}

// ===================================================================================== OBJ

Result<ReadResult> readObj(std::string_view bytes, const EffectiveLimits& limits) {
  const char dp = detail::localeDecimalPoint();
  ReadResult result;
  result.info.format = MeshFormat::Obj;
  Mesh& mesh = result.mesh;
  FanBuilder fan(mesh.indices);

  // Positive indices may name vertices defined further down; they are checked at the end,
  // in file order, so the error names the first offending face's line.
  struct ForwardRef {
    std::size_t line;
    int64_t index;  // 1-based, as written
  };
  std::vector<ForwardRef> forwardRefs;

  LineCursor lines(detail::skipBom(bytes));
  std::string_view text;
  while (lines.next(text)) {
    std::string_view rest = text;
    const std::string_view keyword = nextToken(rest);
    if (keyword.empty() || keyword[0] == '#') continue;
    const std::size_t ln = lines.lineNumber();

    if (keyword == "v") {
      if (mesh.positions.size() / 3 >= limits.maxVertices) {
        // Name the file's count: the rest is only scanned for 'v' lines (cheap next to parsing).
        uint64_t count = mesh.positions.size() / 3 + 1;
        for (std::string_view more; lines.next(more);) {
          std::string_view r = more;
          count += nextToken(r) == "v";
        }
        return tooManyVertices(cat(line(ln), "the file has "), limits.maxVertices, count);
      }
      double xyz[3];
      for (int k = 0; k < 3; ++k) {
        const std::string_view token = nextToken(rest);
        if (token.empty() || token[0] == '#')
          return Error{ErrorCode::BadNumber,
                       cat(line(ln), "vertex ", mesh.positions.size() / 3 + 1, " has ", k, " coordinates (x y z needed)")};
        if (!parseDouble(token, xyz[k], dp))
          return Error{ErrorCode::BadNumber,
                       cat(line(ln), "vertex ", mesh.positions.size() / 3 + 1, ": ", quoteToken(token), " is not a number")};
        if (!std::isfinite(xyz[k]))
          return Error{ErrorCode::NonFiniteCoordinate, cat(line(ln), "vertex ", mesh.positions.size() / 3 + 1,
                                                            " has a non-finite coordinate ", quoteToken(token))};
      }
      mesh.positions.insert(mesh.positions.end(), xyz, xyz + 3);
    } else if (keyword == "f") {
      const int64_t defined = static_cast<int64_t>(mesh.positions.size() / 3);
      fan.begin();
      for (std::string_view token = nextToken(rest); !token.empty() && token[0] != '#'; token = nextToken(rest)) {
        const std::string_view vertexPart = token.substr(0, token.find('/'));
        int64_t value = 0;
        const IntParse parsed = parseInt64(vertexPart, value);
        if (parsed == IntParse::NotInteger)
          return Error{ErrorCode::BadNumber, cat(line(ln), "face corner ", quoteToken(token), " is not a vertex index")};
        if (parsed == IntParse::Overflow || value > static_cast<int64_t>(kInt32Max) ||
            value < -static_cast<int64_t>(kInt32Max))
          return Error{ErrorCode::IndexOutOfRange, cat(line(ln), "face references vertex ", vertexPart,
                                                        ", beyond the largest possible index")};
        if (value == 0)
          return Error{ErrorCode::BadFace, cat(line(ln), "face index 0 is invalid (OBJ indices start at 1)")};
        int64_t resolved;
        if (value < 0) {
          resolved = defined + value;
          if (resolved < 0)
            return Error{ErrorCode::IndexOutOfRange,
                         cat(line(ln), "face references vertex ", value, " (relative) but only ", defined,
                             " vertices are defined before this line")};
        } else {
          resolved = value - 1;
          if (resolved >= defined) forwardRefs.push_back({ln, value});
        }
        fan.add(static_cast<int32_t>(resolved));
      }
      if (fan.corners() < 3)
        return Error{ErrorCode::BadFace, cat(line(ln), "face has ", fan.corners(), " vertices (at least 3 needed)")};
      ++result.info.polygonsRead;
      if (fan.corners() > 3) ++result.info.polygonsTriangulated;
      if (fan.triangles() > limits.maxFaces) return tooManyFaces(line(ln), limits.maxFaces);
    }
    // vt vn vp o g s usemtl mtllib l p and unknown keywords carry nothing we need.
  }

  const int64_t vertexCount = static_cast<int64_t>(mesh.positions.size() / 3);
  if (mesh.indices.empty())
    return Error{ErrorCode::Empty, vertexCount == 0 ? std::string("the OBJ data has no vertices and no faces")
                                                    : cat("the OBJ data has ", vertexCount, " vertices but no faces")};
  for (const ForwardRef& ref : forwardRefs) {
    if (ref.index > vertexCount)
      return Error{ErrorCode::IndexOutOfRange, cat(line(ref.line), "face references vertex ", ref.index,
                                                    " but the file has ", vertexCount, " vertices")};
  }
  return result;
}

// ===================================================================================== OFF

enum class OffKeyword { Plain, FourDimensional, NDimensional, NotOff };

// [ST][C][N]OFF: texture coordinates, colours and normals follow x y z on each vertex line
// and are ignored. 4OFF / nOFF change the number of coordinates and are not supported.
OffKeyword classifyOffKeyword(std::string_view t) {
  if (startsWith(t, "ST")) t.remove_prefix(2);
  bool colour = false, normal = false;
  for (int k = 0; k < 2; ++k) {
    if (!colour && startsWith(t, "C")) {
      colour = true;
      t.remove_prefix(1);
    } else if (!normal && startsWith(t, "N")) {
      normal = true;
      t.remove_prefix(1);
    }
  }
  if (t == "OFF") return OffKeyword::Plain;
  if (t == "4OFF") return OffKeyword::FourDimensional;
  if (t == "nOFF") return OffKeyword::NDimensional;
  return OffKeyword::NotOff;
}

// Next line that is not blank once its '#' comment is removed.
bool nextContentLine(LineCursor& lines, std::string_view& out) {
  std::string_view text;
  while (lines.next(text)) {
    text = stripComment(text);
    if (!allSpace(text)) {
      out = text;
      return true;
    }
  }
  return false;
}

Result<int64_t> parseHeaderCount(std::string_view token, std::size_t ln, const char* what) {
  int64_t value = 0;
  switch (parseInt64(token, value)) {
    case IntParse::NotInteger:
      return Error{ErrorCode::BadHeader, cat(line(ln), "the ", what, " count ", quoteToken(token), " is not an integer")};
    case IntParse::Overflow:
      return Error{ErrorCode::BadCount, cat(line(ln), "the ", what, " count ", token, " is too large")};
    case IntParse::Ok:
      break;
  }
  if (value < 0) return Error{ErrorCode::BadCount, cat(line(ln), "the ", what, " count ", value, " is negative")};
  return value;
}

// Minimum sizes of OFF records: "0 0 0\n" and "3 0 1 2\n".
constexpr uint64_t kOffMinVertexBytes = 6;
constexpr uint64_t kOffMinFaceBytes = 8;

Result<ReadResult> readOff(std::string_view bytes, const EffectiveLimits& limits) {
  const char dp = detail::localeDecimalPoint();
  ReadResult result;
  result.info.format = MeshFormat::Off;
  Mesh& mesh = result.mesh;

  LineCursor lines(detail::skipBom(bytes));
  std::string_view text;
  if (!nextContentLine(lines, text))
    return Error{ErrorCode::Empty, "the OFF data contains only comments and whitespace"};
  std::string_view rest = text;
  const std::string_view keyword = nextToken(rest);
  switch (classifyOffKeyword(keyword)) {
    case OffKeyword::Plain:
      break;
    case OffKeyword::FourDimensional:
    case OffKeyword::NDimensional:
      return Error{ErrorCode::Unsupported,
                   cat(line(lines.lineNumber()), "only 3-dimensional OFF is supported, not ", quoteToken(keyword))};
    case OffKeyword::NotOff:
      return Error{ErrorCode::BadHeader, cat(line(lines.lineNumber()),
                                             "expected an OFF header ('OFF', 'COFF', 'NOFF' or 'CNOFF'), found ",
                                             quoteToken(keyword))};
  }
  std::string_view countToken = nextToken(rest);
  if (equalsIgnoreCase(countToken, "BINARY"))
    return Error{ErrorCode::Unsupported, cat(line(lines.lineNumber()), "binary OFF is not supported")};
  if (countToken.empty()) {  // counts on the next line
    if (!nextContentLine(lines, text))
      return Error{ErrorCode::Truncated, cat(line(lines.lineNumber()),
                                             "the file ends after the OFF header, before the vertex and face counts")};
    rest = text;
    countToken = nextToken(rest);
  }
  const std::size_t countLine = lines.lineNumber();
  const std::string_view faceToken = nextToken(rest);
  if (faceToken.empty())
    return Error{ErrorCode::BadHeader,
                 cat(line(countLine), "expected the vertex, face and edge counts, found only ", quoteToken(countToken))};
  Result<int64_t> vertexCountOr = parseHeaderCount(countToken, countLine, "vertex");
  if (!vertexCountOr) return vertexCountOr.error();
  Result<int64_t> faceCountOr = parseHeaderCount(faceToken, countLine, "face");
  if (!faceCountOr) return faceCountOr.error();
  const uint64_t vertexCount = static_cast<uint64_t>(*vertexCountOr);
  const uint64_t faceCount = static_cast<uint64_t>(*faceCountOr);

  // Both sections must fit in what follows (the last line may lack its newline).
  const uint64_t remaining = lines.remainingBytes();
  const uint64_t available = remaining + 1;
  std::string sizeProblem;
  if (vertexCount > available / kOffMinVertexBytes || faceCount > available / kOffMinFaceBytes ||
      vertexCount * kOffMinVertexBytes + faceCount * kOffMinFaceBytes > available) {
    // Does not fit: reserve nothing; scanning will end Truncated, or BadCount if absurd.
    if (grosslyTooMany(vertexCount, kOffMinVertexBytes, available) || grosslyTooMany(faceCount, kOffMinFaceBytes, available))
      sizeProblem = cat(line(countLine), "header declares ", vertexCount, " vertices and ", faceCount, " faces but only ",
                        remaining, " bytes follow (each vertex needs at least ", kOffMinVertexBytes,
                        " bytes, each face at least ", kOffMinFaceBytes, ")");
  } else {
    if (vertexCount > limits.maxVertices) return tooManyVertices(cat(line(countLine), "header declares "), limits.maxVertices, vertexCount);
    if (faceCount > limits.maxFaces) return tooManyFaces(cat(line(countLine), "header declares "), limits.maxFaces);
    mesh.positions.reserve(3 * vertexCount);
    mesh.indices.reserve(3 * faceCount);
  }
  if (faceCount == 0) return Error{ErrorCode::Empty, cat(line(countLine), "the header declares 0 faces")};

  for (uint64_t v = 0; v < vertexCount; ++v) {
    if (!nextContentLine(lines, text))
      return explainRanOut({ErrorCode::Truncated,
                            cat(line(lines.lineNumber()), "the file ends after ", v, " of ", vertexCount, " vertices")},
                           sizeProblem);
    const std::size_t ln = lines.lineNumber();
    if (v >= limits.maxVertices) return tooManyVertices(line(ln), limits.maxVertices);
    rest = text;
    for (int k = 0; k < 3; ++k) {
      const std::string_view token = nextToken(rest);
      if (token.empty()) {
        if (!lines.lastHadNewline())
          return explainRanOut({ErrorCode::Truncated, cat(line(ln), "the file ends in the middle of vertex ", v)},
                               sizeProblem);
        return Error{ErrorCode::BadNumber, cat(line(ln), "vertex ", v, " has ", k, " coordinates (x y z needed)")};
      }
      double value = 0;
      if (!parseDouble(token, value, dp))
        return Error{ErrorCode::BadNumber, cat(line(ln), "vertex ", v, ": ", quoteToken(token), " is not a number")};
      if (!std::isfinite(value))
        return Error{ErrorCode::NonFiniteCoordinate,
                     cat(line(ln), "vertex ", v, " has a non-finite coordinate ", quoteToken(token))};
      mesh.positions.push_back(value);
    }
  }

  FanBuilder fan(mesh.indices);
  for (uint64_t f = 0; f < faceCount; ++f) {
    if (!nextContentLine(lines, text))
      return explainRanOut({ErrorCode::Truncated,
                            cat(line(lines.lineNumber()), "the file ends after ", f, " of ", faceCount, " faces")},
                           sizeProblem);
    const std::size_t ln = lines.lineNumber();
    rest = text;
    const std::string_view nToken = nextToken(rest);
    int64_t n = 0;
    if (parseInt64(nToken, n) != IntParse::Ok)
      return Error{ErrorCode::BadNumber,
                   cat(line(ln), "face ", f, ": the vertex count ", quoteToken(nToken), " is not an integer")};
    if (n < 3) return Error{ErrorCode::BadFace, cat(line(ln), "face ", f, " has ", n, " vertices (at least 3 needed)")};
    fan.begin();
    for (int64_t k = 0; k < n; ++k) {
      const std::string_view token = nextToken(rest);
      if (token.empty()) {
        if (!lines.lastHadNewline())
          return explainRanOut({ErrorCode::Truncated, cat(line(ln), "the file ends in the middle of face ", f)},
                               sizeProblem);
        return Error{ErrorCode::BadFace,
                     cat(line(ln), "face ", f, " declares ", n, " vertices but lists only ", k)};
      }
      int64_t index = 0;
      const IntParse parsed = parseInt64(token, index);
      if (parsed == IntParse::NotInteger)
        return Error{ErrorCode::BadNumber, cat(line(ln), "face ", f, ": ", quoteToken(token), " is not a vertex index")};
      if (parsed == IntParse::Overflow || index < 0 || static_cast<uint64_t>(index) >= vertexCount)
        return Error{ErrorCode::IndexOutOfRange, cat(line(ln), "face ", f, " references vertex ", token,
                                                      " but the file has ", vertexCount, " vertices")};
      fan.add(static_cast<int32_t>(index));
    }
    ++result.info.polygonsRead;
    if (n > 3) ++result.info.polygonsTriangulated;
    if (fan.triangles() > limits.maxFaces) return tooManyFaces(line(ln), limits.maxFaces);
  }
  return result;
}

// ===================================================================================== PLY

enum class PlyType : uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool plyTypeFromName(std::string_view name, PlyType& type) {
  struct Entry {
    const char* name;
    PlyType type;
  };
  static const Entry kEntries[] = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64},
  };
  for (const Entry& e : kEntries) {
    if (name == e.name) {
      type = e.type;
      return true;
    }
  }
  return false;
}

std::size_t plySize(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 1;
}

bool plyIsInteger(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

// Reads an integer-typed scalar (the header check guarantees the type).
int64_t plyLoadInt(const unsigned char* p, PlyType t, bool bigEndian) {
  switch (t) {
    case PlyType::Int8: return p[0] >= 0x80 ? static_cast<int64_t>(p[0]) - 0x100 : p[0];
    case PlyType::UInt8: return p[0];
    case PlyType::Int16: {
      const int64_t v = static_cast<int64_t>(detail::loadUnsigned(p, 2, bigEndian));
      return v >= 0x8000 ? v - 0x10000 : v;
    }
    case PlyType::UInt16: return static_cast<int64_t>(detail::loadUnsigned(p, 2, bigEndian));
    case PlyType::Int32: {
      const int64_t v = static_cast<int64_t>(detail::loadUnsigned(p, 4, bigEndian));
      return v >= 0x80000000LL ? v - 0x100000000LL : v;
    }
    case PlyType::UInt32: return static_cast<int64_t>(detail::loadUnsigned(p, 4, bigEndian));
    case PlyType::Float32:
    case PlyType::Float64: break;
  }
  return -1;
}

double plyLoadDouble(const unsigned char* p, PlyType t, bool bigEndian) {
  if (t == PlyType::Float32) return static_cast<double>(detail::loadFloat(p, bigEndian));
  if (t == PlyType::Float64) return detail::loadDouble(p, bigEndian);
  return static_cast<double>(plyLoadInt(p, t, bigEndian));
}

struct PlyProperty {
  std::string name;
  bool isList = false;
  PlyType type = PlyType::Float32;       // scalar type, or item type of a list
  PlyType countType = PlyType::UInt8;    // lists only
};

enum class PlyRole { Vertex, Face, Other };

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::size_t headerLine = 0;
  std::vector<PlyProperty> properties;
  PlyRole role = PlyRole::Other;
};

enum class PlyEncodingRead { Ascii, BinaryLittle, BinaryBig };

std::string elementNounPlural(const PlyElement& e) {
  if (e.role == PlyRole::Vertex) return "vertices";
  if (e.role == PlyRole::Face) return "faces";
  return cat("'", e.name, "' elements");
}
std::string elementNoun(const PlyElement& e) {
  if (e.role == PlyRole::Vertex) return "vertex";
  if (e.role == PlyRole::Face) return "face";
  return cat("'", e.name, "' element");
}

// Smallest number of bytes one instance can occupy. A face needs at least 3 indices.
uint64_t plyMinRecordBytes(const PlyElement& e, int faceListProperty, bool ascii) {
  uint64_t bytes = 0;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const PlyProperty& p = e.properties[i];
    const bool faceList = e.role == PlyRole::Face && static_cast<int>(i) == faceListProperty;
    if (ascii) {  // each value is at least one character and one separator
      bytes += p.isList ? 2 * (1 + (faceList ? 3 : 0)) : 2;
    } else {
      bytes += p.isList ? plySize(p.countType) + (faceList ? 3 * plySize(p.type) : 0) : plySize(p.type);
    }
  }
  return bytes;
}

struct PlyLayout {
  std::vector<PlyElement> elements;
  PlyEncodingRead encoding = PlyEncodingRead::Ascii;
  std::size_t dataOffset = 0;  // first byte after end_header's newline
  std::size_t headerLines = 0;
  int vertexElement = -1;
  int faceElement = -1;
  int xyz[3] = {-1, -1, -1};  // property indices in the vertex element
  int faceList = -1;          // property index of vertex_indices in the face element
};

Result<PlyLayout> parsePlyHeader(std::string_view bytes) {
  PlyLayout layout;
  LineCursor lines(bytes);
  std::string_view text;
  if (!lines.next(text)) return Error{ErrorCode::Empty, "the PLY data is empty"};
  {
    std::string_view rest = text;
    const std::string_view magic = nextToken(rest);
    if (magic != "ply" || !nextToken(rest).empty())
      return Error{ErrorCode::BadHeader, cat("line 1: expected 'ply' as the first line, found ", quoteToken(text))};
  }
  bool haveFormat = false;
  bool ended = false;
  while (lines.next(text)) {
    const std::size_t ln = lines.lineNumber();
    std::string_view rest = text;
    const std::string_view keyword = nextToken(rest);
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      ended = true;
      break;
    }
    if (keyword == "format") {
      if (haveFormat) return Error{ErrorCode::BadHeader, cat(line(ln), "a second 'format' line")};
      const std::string_view encoding = nextToken(rest);
      const std::string_view version = nextToken(rest);
      if (encoding == "ascii") layout.encoding = PlyEncodingRead::Ascii;
      else if (encoding == "binary_little_endian") layout.encoding = PlyEncodingRead::BinaryLittle;
      else if (encoding == "binary_big_endian") layout.encoding = PlyEncodingRead::BinaryBig;
      else
        return Error{ErrorCode::BadHeader, cat(line(ln), "unknown PLY format ", quoteToken(encoding),
                                               " (expected ascii, binary_little_endian or binary_big_endian)")};
      double v = 0;
      if (!parseDouble(version, v, detail::localeDecimalPoint()) || v != 1.0)
        return Error{ErrorCode::BadHeader, cat(line(ln), "unsupported PLY version ", quoteToken(version), " (expected 1.0)")};
      haveFormat = true;
    } else if (keyword == "element") {
      const std::string_view name = nextToken(rest);
      const std::string_view countToken = nextToken(rest);
      if (name.empty() || countToken.empty())
        return Error{ErrorCode::BadHeader, cat(line(ln), "'element' needs a name and a count")};
      int64_t count = 0;
      const IntParse parsed = parseInt64(countToken, count);
      if (parsed == IntParse::NotInteger)
        return Error{ErrorCode::BadHeader,
                     cat(line(ln), "the count of element ", quoteToken(name), ", ", quoteToken(countToken), ", is not an integer")};
      if (parsed == IntParse::Overflow || count < 0)
        return Error{ErrorCode::BadCount, cat(line(ln), "element ", quoteToken(name), " has an impossible count ", countToken)};
      PlyElement e;
      e.name = std::string(name);
      e.count = static_cast<uint64_t>(count);
      e.headerLine = ln;
      const int index = static_cast<int>(layout.elements.size());
      if (name == "vertex" || name == "face") {
        int& slot = name == "vertex" ? layout.vertexElement : layout.faceElement;
        if (slot >= 0) return Error{ErrorCode::BadHeader, cat(line(ln), "a second '", name, "' element")};
        slot = index;
        e.role = name == "vertex" ? PlyRole::Vertex : PlyRole::Face;
      }
      layout.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (layout.elements.empty())
        return Error{ErrorCode::BadHeader, cat(line(ln), "'property' before any 'element'")};
      PlyProperty p;
      std::string_view typeName = nextToken(rest);
      if (typeName == "list") {
        p.isList = true;
        const std::string_view countTypeName = nextToken(rest);
        if (!plyTypeFromName(countTypeName, p.countType))
          return Error{ErrorCode::BadHeader, cat(line(ln), "unknown list count type ", quoteToken(countTypeName))};
        if (!plyIsInteger(p.countType))
          return Error{ErrorCode::BadHeader, cat(line(ln), "list count type ", quoteToken(countTypeName), " is not an integer type")};
        typeName = nextToken(rest);
      }
      if (!plyTypeFromName(typeName, p.type))
        return Error{ErrorCode::BadHeader, cat(line(ln), "unknown property type ", quoteToken(typeName))};
      const std::string_view name = nextToken(rest);
      if (name.empty()) return Error{ErrorCode::BadHeader, cat(line(ln), "'property' without a name")};
      p.name = std::string(name);
      layout.elements.back().properties.push_back(std::move(p));
    } else {
      return Error{ErrorCode::BadHeader, cat(line(ln), "unknown PLY header keyword ", quoteToken(keyword))};
    }
  }
  if (!ended)
    return Error{ErrorCode::Truncated, cat(line(lines.lineNumber()), "the file ends inside the PLY header (no 'end_header' line)")};
  if (!haveFormat) return Error{ErrorCode::BadHeader, "the PLY header has no 'format' line"};
  layout.dataOffset = lines.offset();
  layout.headerLines = lines.lineNumber();

  if (layout.vertexElement < 0) return Error{ErrorCode::BadHeader, "the PLY header declares no 'vertex' element"};
  const PlyElement& vertex = layout.elements[static_cast<std::size_t>(layout.vertexElement)];
  static const char* kAxes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < vertex.properties.size(); ++i) {
      if (vertex.properties[i].name == kAxes[k]) {
        layout.xyz[k] = static_cast<int>(i);
        break;
      }
    }
    if (layout.xyz[k] < 0)
      return Error{ErrorCode::BadHeader, cat(line(vertex.headerLine), "element 'vertex' has no property '", kAxes[k], "'")};
    if (vertex.properties[static_cast<std::size_t>(layout.xyz[k])].isList)
      return Error{ErrorCode::BadHeader, cat(line(vertex.headerLine), "vertex property '", kAxes[k], "' is a list")};
  }
  if (layout.faceElement < 0)
    return Error{ErrorCode::Empty, "the PLY file has no 'face' element (a point cloud has no surface)"};
  const PlyElement& face = layout.elements[static_cast<std::size_t>(layout.faceElement)];
  for (std::size_t i = 0; i < face.properties.size(); ++i) {
    if (face.properties[i].name == "vertex_indices" || face.properties[i].name == "vertex_index") {
      layout.faceList = static_cast<int>(i);
      break;
    }
  }
  if (layout.faceList < 0)
    return Error{ErrorCode::BadHeader, cat(line(face.headerLine), "element 'face' has no property 'vertex_indices'")};
  const PlyProperty& list = face.properties[static_cast<std::size_t>(layout.faceList)];
  if (!list.isList)
    return Error{ErrorCode::BadHeader, cat(line(face.headerLine), "face property '", list.name, "' is not a list")};
  if (!plyIsInteger(list.type))
    return Error{ErrorCode::BadHeader, cat(line(face.headerLine), "face property '", list.name, "' has a non-integer item type")};
  return layout;
}

// Reads the data section of a binary PLY file.
Status readPlyBinary(std::string_view bytes, const PlyLayout& layout, ReadResult& result, const EffectiveLimits& limits) {
  const bool bigEndian = layout.encoding == PlyEncodingRead::BinaryBig;
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  std::size_t pos = layout.dataOffset;
  Mesh& mesh = result.mesh;
  FanBuilder fan(mesh.indices);
  const uint64_t vertexCount = layout.elements[static_cast<std::size_t>(layout.vertexElement)].count;

  for (const PlyElement& e : layout.elements) {
    if (e.properties.empty()) continue;
    bool fixedSize = true;
    uint64_t recordSize = 0;
    for (const PlyProperty& p : e.properties) {
      if (p.isList) fixedSize = false;
      recordSize += plySize(p.type);
    }
    if (e.role == PlyRole::Other && fixedSize) {  // skip the whole block at once
      if (e.count > (size - pos) / recordSize)
        return Error{ErrorCode::Truncated, cat("byte offset ", pos, ": the file ends inside the ", e.count, " ",
                                               elementNounPlural(e), " (", recordSize, " bytes each)")};
      pos += static_cast<std::size_t>(e.count * recordSize);
      continue;
    }
    for (uint64_t i = 0; i < e.count; ++i) {
      const std::size_t start = pos;
      auto where = [&]() { return cat(elementNoun(e), " ", i, " at byte offset ", start, ": "); };
      if (e.role == PlyRole::Vertex && i >= limits.maxVertices) return tooManyVertices(where(), limits.maxVertices);
      double xyz[3] = {0, 0, 0};
      for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        if (!p.isList) {
          const std::size_t n = plySize(p.type);
          if (size - pos < n)
            return Error{ErrorCode::Truncated, cat(where(), "the file ends in the middle of the ", elementNoun(e))};
          if (e.role == PlyRole::Vertex) {
            for (int k = 0; k < 3; ++k) {
              if (layout.xyz[k] != static_cast<int>(pi)) continue;
              xyz[k] = plyLoadDouble(data + pos, p.type, bigEndian);
              if (!std::isfinite(xyz[k]))
                return Error{ErrorCode::NonFiniteCoordinate,
                             cat(where(), "coordinate ", p.name, " is not finite (", std::isnan(xyz[k]) ? "nan" : "inf", ")")};
            }
          }
          pos += n;
          continue;
        }
        const std::size_t countBytes = plySize(p.countType);
        if (size - pos < countBytes)
          return Error{ErrorCode::Truncated, cat(where(), "the file ends in the middle of the ", elementNoun(e))};
        const int64_t n = plyLoadInt(data + pos, p.countType, bigEndian);
        pos += countBytes;
        const bool isFaceList = e.role == PlyRole::Face && static_cast<int>(pi) == layout.faceList;
        if (isFaceList && n < 3)
          return Error{ErrorCode::BadFace, cat(where(), "face has ", n, " vertices (at least 3 needed)")};
        if (n < 0) return Error{ErrorCode::BadCount, cat(where(), "list '", p.name, "' has a negative length ", n)};
        const std::size_t itemBytes = plySize(p.type);
        if (static_cast<uint64_t>(n) > (size - pos) / itemBytes)
          return Error{ErrorCode::Truncated, cat(where(), "the file ends in the middle of the ", elementNoun(e),
                                                 " (its list '", p.name, "' has ", n, " items)")};
        if (!isFaceList) {
          pos += static_cast<std::size_t>(n) * itemBytes;
          continue;
        }
        fan.begin();
        for (int64_t k = 0; k < n; ++k) {
          const int64_t index = plyLoadInt(data + pos, p.type, bigEndian);
          pos += itemBytes;
          if (index < 0 || static_cast<uint64_t>(index) >= vertexCount)
            return Error{ErrorCode::IndexOutOfRange,
                         cat(where(), "face references vertex ", index, " but the file has ", vertexCount, " vertices")};
          fan.add(static_cast<int32_t>(index));
        }
        ++result.info.polygonsRead;
        if (n > 3) ++result.info.polygonsTriangulated;
        if (fan.triangles() > limits.maxFaces) return tooManyFaces(where(), limits.maxFaces);
      }
      if (e.role == PlyRole::Vertex) mesh.positions.insert(mesh.positions.end(), xyz, xyz + 3);
    }
  }
  return Status::success();
}

// Reads the data section of an ASCII PLY file: whitespace-separated values, usually one
// element per line (line breaks are not required to match).
Status readPlyAscii(std::string_view bytes, const PlyLayout& layout, ReadResult& result, const EffectiveLimits& limits) {
  const char dp = detail::localeDecimalPoint();
  TokenCursor tokens(bytes.substr(layout.dataOffset), layout.headerLines + 1);
  Mesh& mesh = result.mesh;
  FanBuilder fan(mesh.indices);
  const uint64_t vertexCount = layout.elements[static_cast<std::size_t>(layout.vertexElement)].count;
  std::string_view token;

  for (const PlyElement& e : layout.elements) {
    if (e.properties.empty()) continue;
    for (uint64_t i = 0; i < e.count; ++i) {
      auto endsEarly = [&]() {
        return Error{ErrorCode::Truncated, cat(line(tokens.currentLine()), "the file ends in ", elementNoun(e), " ", i,
                                               " of ", e.count)};
      };
      if (e.role == PlyRole::Vertex && i >= limits.maxVertices)
        return tooManyVertices(line(tokens.currentLine()), limits.maxVertices);
      double xyz[3] = {0, 0, 0};
      for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        if (!tokens.next(token)) return endsEarly();
        const std::size_t ln = tokens.tokenLine();
        if (!p.isList) {
          if (e.role != PlyRole::Vertex) continue;
          for (int k = 0; k < 3; ++k) {
            if (layout.xyz[k] != static_cast<int>(pi)) continue;
            if (!parseDouble(token, xyz[k], dp))
              return Error{ErrorCode::BadNumber, cat(line(ln), "vertex ", i, ": ", quoteToken(token), " is not a number")};
            if (!std::isfinite(xyz[k]))
              return Error{ErrorCode::NonFiniteCoordinate,
                           cat(line(ln), "vertex ", i, " has a non-finite coordinate ", quoteToken(token))};
          }
          continue;
        }
        int64_t n = 0;
        if (parseInt64(token, n) != IntParse::Ok)
          return Error{ErrorCode::BadNumber, cat(line(ln), elementNoun(e), " ", i, ": the list length ",
                                                 quoteToken(token), " is not an integer")};
        const bool isFaceList = e.role == PlyRole::Face && static_cast<int>(pi) == layout.faceList;
        if (isFaceList && n < 3)
          return Error{ErrorCode::BadFace, cat(line(ln), "face ", i, " has ", n, " vertices (at least 3 needed)")};
        if (n < 0)
          return Error{ErrorCode::BadCount, cat(line(ln), elementNoun(e), " ", i, ": list '", p.name, "' has a negative length ", n)};
        if (isFaceList) fan.begin();
        for (int64_t k = 0; k < n; ++k) {
          if (!tokens.next(token)) return endsEarly();
          if (!isFaceList) continue;
          const std::size_t itemLine = tokens.tokenLine();
          int64_t index = 0;
          const IntParse parsed = parseInt64(token, index);
          if (parsed == IntParse::NotInteger)
            return Error{ErrorCode::BadNumber, cat(line(itemLine), "face ", i, ": ", quoteToken(token), " is not a vertex index")};
          if (parsed == IntParse::Overflow || index < 0 || static_cast<uint64_t>(index) >= vertexCount)
            return Error{ErrorCode::IndexOutOfRange, cat(line(itemLine), "face ", i, " references vertex ", token,
                                                          " but the file has ", vertexCount, " vertices")};
          fan.add(static_cast<int32_t>(index));
        }
        if (isFaceList) {
          ++result.info.polygonsRead;
          if (n > 3) ++result.info.polygonsTriangulated;
          if (fan.triangles() > limits.maxFaces) return tooManyFaces(line(ln), limits.maxFaces);
        }
      }
      if (e.role == PlyRole::Vertex) mesh.positions.insert(mesh.positions.end(), xyz, xyz + 3);
    }
  }
  return Status::success();
}

Result<ReadResult> readPly(std::string_view bytes, const EffectiveLimits& limits) {
  Result<PlyLayout> layoutOr = parsePlyHeader(bytes);
  if (!layoutOr) return layoutOr.error();
  const PlyLayout& layout = *layoutOr;
  const bool ascii = layout.encoding == PlyEncodingRead::Ascii;

  // Every declared count must fit in the data that follows, before anything is reserved.
  const uint64_t remaining = bytes.size() - layout.dataOffset;
  const uint64_t available = remaining + (ascii ? 1 : 0);  // the last ASCII value may lack a separator
  std::string sizeProblem;  // set when the counts are absurd for the file size
  bool fits = true;
  uint64_t needed = 0;
  for (const PlyElement& e : layout.elements) {
    const uint64_t minBytes = plyMinRecordBytes(e, layout.faceList, ascii);
    if (minBytes == 0) continue;
    if (e.count > available / minBytes) {
      fits = false;
      if (grosslyTooMany(e.count, minBytes, available))
        sizeProblem = cat(line(e.headerLine), "header declares ", e.count, " ", elementNounPlural(e), " but only ",
                          remaining, " bytes follow (each ", elementNoun(e), " needs at least ", minBytes, ")");
      break;
    }
    needed += e.count * minBytes;  // each term <= available: no overflow
    if (needed > available) {
      fits = false;
      if (needed / kImpossibleFactor > available)
        sizeProblem = cat(line(e.headerLine), "the header's element counts need at least ", needed,
                          " bytes of data but only ", remaining, " bytes follow");
      break;
    }
  }
  const PlyElement& vertex = layout.elements[static_cast<std::size_t>(layout.vertexElement)];
  const PlyElement& face = layout.elements[static_cast<std::size_t>(layout.faceElement)];
  if (face.count == 0) return Error{ErrorCode::Empty, cat(line(face.headerLine), "the header declares 0 faces")};

  ReadResult result;
  result.info.format = MeshFormat::Ply;
  if (fits) {
    if (vertex.count > limits.maxVertices)
      return tooManyVertices(cat(line(vertex.headerLine), "header declares "), limits.maxVertices, vertex.count);
    if (face.count > limits.maxFaces) return tooManyFaces(cat(line(face.headerLine), "header declares "), limits.maxFaces);
    result.mesh.positions.reserve(3 * vertex.count);
    result.mesh.indices.reserve(3 * face.count);
  }
  Status status = ascii ? readPlyAscii(bytes, layout, result, limits) : readPlyBinary(bytes, layout, result, limits);
  if (!status) return explainRanOut(status.error(), sizeProblem);
  return result;
}

// ===================================================================================== STL

struct PositionKey {
  uint64_t bits[3];
  bool operator==(const PositionKey& o) const {
    return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2];
  }
};

struct PositionKeyHash {
  static uint64_t mix(uint64_t x) {  // splitmix64 finalizer
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
  }
  std::size_t operator()(const PositionKey& k) const {
    return static_cast<std::size_t>(mix(mix(mix(k.bits[0]) ^ k.bits[1]) ^ k.bits[2]));
  }
};

// Merges corners whose positions are bitwise equal into one vertex.
class Welder {
 public:
  Welder(Mesh& mesh, std::size_t& welded, uint64_t maxVertices)
      : mesh_(mesh), welded_(welded), maxVertices_(maxVertices) {}
  void reserve(std::size_t corners) { map_.reserve(corners); }

  // Returns the vertex index, or -1 when the vertex limit would be exceeded.
  int32_t add(const double p[3]) {
    PositionKey key;
    for (int k = 0; k < 3; ++k) std::memcpy(&key.bits[k], &p[k], 8);
    const int32_t next = static_cast<int32_t>(mesh_.positions.size() / 3);
    auto [it, inserted] = map_.emplace(key, next);
    if (!inserted) {
      ++welded_;
      return it->second;
    }
    if (static_cast<uint64_t>(next) >= maxVertices_) return -1;
    mesh_.positions.insert(mesh_.positions.end(), p, p + 3);
    return next;
  }

 private:
  Mesh& mesh_;
  std::size_t& welded_;
  uint64_t maxVertices_;
  std::unordered_map<PositionKey, int32_t, PositionKeyHash> map_;
};

constexpr std::size_t kStlHeaderBytes = 84;
constexpr std::size_t kStlRecordBytes = 50;

bool startsWithSolid(std::string_view bytes) {
  bytes = detail::skipBom(bytes);
  std::size_t i = 0;
  while (i < bytes.size() && detail::isSpace(bytes[i])) ++i;
  return bytes.size() - i >= 5 && equalsIgnoreCase(bytes.substr(i, 5), "solid");
}

bool exactBinaryStlSize(std::string_view bytes) {
  if (bytes.size() < kStlHeaderBytes) return false;
  const uint64_t n = detail::loadUnsigned(reinterpret_cast<const unsigned char*>(bytes.data()) + 80, 4, false);
  return kStlHeaderBytes + kStlRecordBytes * n == bytes.size();
}

// Binary unless it starts with "solid" and reads like text: many binary exporters also put
// "solid" at the start of the 80-byte header, but their size then matches the count exactly
// and their bytes include control characters that ASCII STL never has.
bool looksLikeBinaryStl(std::string_view bytes) {
  if (exactBinaryStlSize(bytes)) return true;
  if (!startsWithSolid(bytes)) return true;
  const std::size_t probe = std::min<std::size_t>(bytes.size(), 1024);
  for (std::size_t i = 0; i < probe; ++i) {
    const unsigned char c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x20 && !detail::isSpace(static_cast<char>(c))) return true;
  }
  return false;
}

Result<ReadResult> readStlBinary(std::string_view bytes, const EffectiveLimits& limits) {
  ReadResult result;
  result.info.format = MeshFormat::Stl;
  if (bytes.size() < kStlHeaderBytes)
    return Error{ErrorCode::Truncated, cat("byte offset ", bytes.size(), ": the file ends inside the 84-byte binary STL header")};
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const uint64_t count = detail::loadUnsigned(data + 80, 4, false);
  const uint64_t remaining = bytes.size() - kStlHeaderBytes;
  if (count == 0) return Error{ErrorCode::Empty, "byte offset 80: the binary STL header declares 0 faces"};
  std::string sizeProblem;
  Mesh& mesh = result.mesh;
  Welder welder(mesh, result.info.verticesWelded, limits.maxVertices);
  if (count > remaining / kStlRecordBytes) {
    if (grosslyTooMany(count, kStlRecordBytes, remaining))
      sizeProblem = cat("byte offset 80: header declares ", count, " faces but only ", remaining,
                        " bytes follow (each face needs ", kStlRecordBytes, ")");
  } else {
    if (count > limits.maxFaces) return tooManyFaces("byte offset 80: header declares ", limits.maxFaces);
    mesh.indices.reserve(3 * count);
    welder.reserve(static_cast<std::size_t>(count));  // closed meshes have about count/2 vertices
  }
  for (uint64_t f = 0; f < count; ++f) {
    const std::size_t record = kStlHeaderBytes + static_cast<std::size_t>(f) * kStlRecordBytes;
    if (bytes.size() - record < kStlRecordBytes)
      return explainRanOut({ErrorCode::Truncated, cat("face ", f, " at byte offset ", record,
                                                      ": the file ends in the middle of the face")},
                           sizeProblem);
    if (f >= limits.maxFaces) return tooManyFaces(cat("face ", f, " at byte offset ", record, ": "), limits.maxFaces);
    for (int c = 0; c < 3; ++c) {
      double p[3];
      for (int k = 0; k < 3; ++k) {
        p[k] = static_cast<double>(detail::loadFloat(data + record + 12 + 12 * c + 4 * k, false));
        if (!std::isfinite(p[k]))
          return Error{ErrorCode::NonFiniteCoordinate,
                       cat("face ", f, " at byte offset ", record, ": corner ", c, " has a non-finite coordinate")};
      }
      const int32_t v = welder.add(p);
      if (v < 0) return tooManyVertices(cat("face ", f, " at byte offset ", record, ": "), limits.maxVertices);
      mesh.indices.push_back(v);
    }
  }
  result.info.polygonsRead = static_cast<std::size_t>(count);
  return result;
}

Result<ReadResult> readStlAscii(std::string_view bytes, const EffectiveLimits& limits) {
  const char dp = detail::localeDecimalPoint();
  ReadResult result;
  result.info.format = MeshFormat::Stl;
  Mesh& mesh = result.mesh;
  Welder welder(mesh, result.info.verticesWelded, limits.maxVertices);
  TokenCursor tokens(detail::skipBom(bytes));
  std::string_view token;
  std::vector<double> corners;  // of the current facet

  auto expect = [&](const char* keyword, const char* context) -> Status {
    if (!tokens.next(token))
      return Status(ErrorCode::Truncated, cat(line(tokens.currentLine()), "the file ends ", context, " (expected '", keyword, "')"));
    if (!equalsIgnoreCase(token, keyword))
      return Status(ErrorCode::BadHeader,
                    cat(line(tokens.tokenLine()), "expected '", keyword, "' ", context, ", found ", quoteToken(token)));
    return Status::success();
  };
  auto readNumbers = [&](double* out, const char* what, bool finite) -> Status {
    for (int k = 0; k < 3; ++k) {
      if (!tokens.next(token))
        return Status(ErrorCode::Truncated, cat(line(tokens.currentLine()), "the file ends in the middle of a ", what));
      if (!parseDouble(token, out[k], dp))
        return Status(ErrorCode::BadNumber, cat(line(tokens.tokenLine()), what, ": ", quoteToken(token), " is not a number"));
      if (finite && !std::isfinite(out[k]))
        return Status(ErrorCode::NonFiniteCoordinate,
                      cat(line(tokens.tokenLine()), what, " has a non-finite coordinate ", quoteToken(token)));
    }
    return Status::success();
  };

  if (Status s = expect("solid", "at the start of an ASCII STL file"); !s) return s.error();
  tokens.skipRestOfLine();  // the solid's name
  std::size_t facet = 0;
  while (tokens.next(token)) {
    if (equalsIgnoreCase(token, "endsolid")) {
      tokens.skipRestOfLine();
      if (!tokens.next(token)) break;
      if (!equalsIgnoreCase(token, "solid")) break;  // trailing bytes after the last solid are ignored
      tokens.skipRestOfLine();
      continue;
    }
    if (!equalsIgnoreCase(token, "facet"))
      return Error{ErrorCode::BadHeader,
                   cat(line(tokens.tokenLine()), "expected 'facet' or 'endsolid', found ", quoteToken(token))};
    const std::size_t facetLine = tokens.tokenLine();
    const std::string context = cat("in facet ", facet);
    double normal[3];
    if (Status s = expect("normal", context.c_str()); !s) return s.error();
    if (Status s = readNumbers(normal, "facet normal", false); !s) return s.error();
    if (Status s = expect("outer", context.c_str()); !s) return s.error();
    if (Status s = expect("loop", context.c_str()); !s) return s.error();
    corners.clear();
    for (;;) {
      if (!tokens.next(token))
        return Error{ErrorCode::Truncated, cat(line(tokens.currentLine()), "the file ends in the middle of facet ", facet)};
      if (equalsIgnoreCase(token, "endloop")) break;
      if (!equalsIgnoreCase(token, "vertex"))
        return Error{ErrorCode::BadHeader,
                     cat(line(tokens.tokenLine()), "expected 'vertex' or 'endloop' in facet ", facet, ", found ", quoteToken(token))};
      double p[3];
      if (Status s = readNumbers(p, "vertex", true); !s) return s.error();
      corners.insert(corners.end(), p, p + 3);
    }
    if (Status s = expect("endfacet", context.c_str()); !s) return s.error();
    const std::size_t n = corners.size() / 3;
    if (n < 3)
      return Error{ErrorCode::BadFace, cat(line(facetLine), "facet ", facet, " has ", n, " vertices (at least 3 needed)")};
    int32_t first = 0, prev = 0;
    for (std::size_t c = 0; c < n; ++c) {
      const int32_t v = welder.add(&corners[3 * c]);
      if (v < 0) return tooManyVertices(line(facetLine), limits.maxVertices);
      if (c == 0) first = v;
      if (c >= 2) mesh.indices.insert(mesh.indices.end(), {first, prev, v});
      prev = v;
    }
    ++result.info.polygonsRead;
    if (n > 3) ++result.info.polygonsTriangulated;
    if (mesh.indices.size() / 3 > limits.maxFaces) return tooManyFaces(line(facetLine), limits.maxFaces);
    ++facet;
  }
  if (mesh.indices.empty()) return Error{ErrorCode::Empty, "the ASCII STL data has no facets"};
  return result;
}

Result<ReadResult> readStl(std::string_view bytes, const EffectiveLimits& limits) {
  return looksLikeBinaryStl(bytes) ? readStlBinary(bytes, limits) : readStlAscii(bytes, limits);
}

// ================================================================================= writers

class Writer {
 public:
  Writer() : decimalPoint_(detail::localeDecimalPoint()) {}
  std::string out;

  void text(std::string_view s) { out += s; }
  void integer(int64_t v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
  }
  // 17 significant digits: strtod gives back the same double.
  void real(double v) {
    char buf[40];
    const int n = std::snprintf(buf, sizeof buf, "%.17g", v);
    for (int i = 0; i < n; ++i)
      if (buf[i] == decimalPoint_) buf[i] = '.';
    out.append(buf, static_cast<std::size_t>(n));
  }
  void littleEndian(uint64_t bits, int bytes) {
    for (int i = 0; i < bytes; ++i) out += static_cast<char>((bits >> (8 * i)) & 0xff);
  }
  void binaryDouble(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    littleEndian(bits, 8);
  }

 private:
  char decimalPoint_;
};

Status validateForWriting(const Mesh& mesh) {
  if (mesh.degree != 3 && mesh.degree != 4)
    return Status(ErrorCode::InvalidArgument,
                  cat("the mesh has degree ", mesh.degree, "; only triangle (3) and quad (4) meshes can be written"));
  if (mesh.positions.size() % 3 != 0)
    return Status(ErrorCode::InvalidArgument, cat("the mesh has ", mesh.positions.size(), " position values, not a multiple of 3"));
  const std::size_t degree = static_cast<std::size_t>(mesh.degree);
  if (mesh.indices.size() % degree != 0)
    return Status(ErrorCode::InvalidArgument, cat("the mesh has ", mesh.indices.size(),
                                                  " indices, not a multiple of its degree ", mesh.degree));
  const std::size_t vertexCount = mesh.vertexCount();
  if (vertexCount > kInt32Max)
    return Status(ErrorCode::InvalidArgument, cat("the mesh has ", vertexCount, " vertices, more than int32 indices can address"));
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!std::isfinite(mesh.positions[i]))
      return Status(ErrorCode::InvalidArgument, cat("vertex ", i / 3, " has a non-finite coordinate"));
  }
  for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
    const int32_t v = mesh.indices[i];
    if (v < 0 || static_cast<std::size_t>(v) >= vertexCount)
      return Status(ErrorCode::InvalidArgument, cat("face ", i / degree, " references vertex ", v, " but the mesh has ",
                                                    vertexCount, " vertices"));
  }
  return Status::success();
}

void writeVertexLines(Writer& w, const Mesh& mesh, std::string_view prefix) {
  for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
    w.text(prefix);
    for (int k = 0; k < 3; ++k) {
      if (k) w.text(" ");
      w.real(mesh.positions[3 * v + static_cast<std::size_t>(k)]);
    }
    w.text("\n");
  }
}

std::string writeObj(const Mesh& mesh) {
  Writer w;
  w.out.reserve(mesh.positions.size() * 24 + mesh.indices.size() * 8 + 64);
  w.text("# written by eigenquad: ");
  w.integer(static_cast<int64_t>(mesh.vertexCount()));
  w.text(" vertices, ");
  w.integer(static_cast<int64_t>(mesh.faceCount()));
  w.text(" faces\n");
  writeVertexLines(w, mesh, "v ");
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    w.text("f");
    for (int k = 0; k < mesh.degree; ++k) {
      w.text(" ");
      w.integer(static_cast<int64_t>(mesh.corner(f, k)) + 1);
    }
    w.text("\n");
  }
  return std::move(w.out);
}

std::string writeOff(const Mesh& mesh) {
  Writer w;
  w.out.reserve(mesh.positions.size() * 24 + mesh.indices.size() * 8 + 64);
  w.text("OFF\n");
  w.integer(static_cast<int64_t>(mesh.vertexCount()));
  w.text(" ");
  w.integer(static_cast<int64_t>(mesh.faceCount()));
  w.text(" 0\n");
  writeVertexLines(w, mesh, "");
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    w.integer(mesh.degree);
    for (int k = 0; k < mesh.degree; ++k) {
      w.text(" ");
      w.integer(mesh.corner(f, k));
    }
    w.text("\n");
  }
  return std::move(w.out);
}

std::string writePly(const Mesh& mesh, PlyEncoding encoding) {
  const bool binary = encoding == PlyEncoding::BinaryLittleEndian;
  Writer w;
  w.out.reserve(mesh.positions.size() * (binary ? 8 : 24) + mesh.indices.size() * (binary ? 4 : 8) + 256);
  w.text(binary ? "ply\nformat binary_little_endian 1.0\n" : "ply\nformat ascii 1.0\n");
  w.text("comment written by eigenquad\nelement vertex ");
  w.integer(static_cast<int64_t>(mesh.vertexCount()));
  w.text("\nproperty double x\nproperty double y\nproperty double z\nelement face ");
  w.integer(static_cast<int64_t>(mesh.faceCount()));
  w.text("\nproperty list uchar int vertex_indices\nend_header\n");
  if (binary) {
    for (double x : mesh.positions) w.binaryDouble(x);
    for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
      w.littleEndian(static_cast<uint64_t>(mesh.degree), 1);
      for (int k = 0; k < mesh.degree; ++k) w.littleEndian(static_cast<uint32_t>(mesh.corner(f, k)), 4);
    }
  } else {
    writeVertexLines(w, mesh, "");
    for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
      w.integer(mesh.degree);
      for (int k = 0; k < mesh.degree; ++k) {
        w.text(" ");
        w.integer(mesh.corner(f, k));
      }
      w.text("\n");
    }
  }
  return std::move(w.out);
}

bool isObjKeyword(std::string_view t) {
  static const char* kKeywords[] = {"v", "vt", "vn", "vp", "f", "l", "p", "o", "g", "s", "usemtl", "mtllib"};
  for (const char* k : kKeywords)
    if (t == k) return true;
  return false;
}

std::string systemError(int error) { return std::strerror(error); }

}  // namespace

// ================================================================================= public

const char* formatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::Obj: return "obj";
    case MeshFormat::Off: return "off";
    case MeshFormat::Ply: return "ply";
    case MeshFormat::Stl: return "stl";
  }
  return "obj";
}

Result<MeshFormat> formatFromPath(std::string_view path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::string_view name = slash == std::string_view::npos ? path : path.substr(slash + 1);
  const std::size_t dot = name.rfind('.');
  const std::string_view ext = dot == std::string_view::npos ? std::string_view() : name.substr(dot + 1);
  if (equalsIgnoreCase(ext, "obj")) return MeshFormat::Obj;
  if (equalsIgnoreCase(ext, "off")) return MeshFormat::Off;
  if (equalsIgnoreCase(ext, "ply")) return MeshFormat::Ply;
  if (equalsIgnoreCase(ext, "stl")) return MeshFormat::Stl;
  return Error{ErrorCode::UnknownFormat,
               cat("cannot tell the format of '", path, "' from its extension (expected .obj, .off, .ply or .stl)")};
}

Result<MeshFormat> sniffFormat(std::string_view bytes) {
  if (bytes.empty()) return Error{ErrorCode::Empty, "the input is empty (0 bytes)"};
  if (startsWith(bytes, "ply\n") || startsWith(bytes, "ply\r\n")) return MeshFormat::Ply;
  if (exactBinaryStlSize(bytes)) return MeshFormat::Stl;
  if (allSpace(bytes)) return Error{ErrorCode::Empty, "the input contains only whitespace"};
  // Text formats: look at the first keyword after comments.
  LineCursor lines(detail::skipBom(bytes));
  std::string_view text;
  for (int inspected = 0; inspected < 1000 && lines.next(text); ++inspected) {
    std::string_view rest = text;
    const std::string_view token = nextToken(rest);
    if (token.empty() || token[0] == '#') continue;
    if (classifyOffKeyword(token) != OffKeyword::NotOff) return MeshFormat::Off;
    if (equalsIgnoreCase(token, "solid")) return MeshFormat::Stl;
    if (isObjKeyword(token)) return MeshFormat::Obj;
    break;
  }
  return Error{ErrorCode::UnknownFormat, "the content matches no supported format (OBJ, OFF, PLY or STL)"};
}

Result<ReadResult> readMesh(std::string_view bytes, MeshFormat format, const ReadLimits& limits) {
  if (bytes.empty()) return Error{ErrorCode::Empty, "the input is empty (0 bytes)"};
  if (allSpace(bytes)) return Error{ErrorCode::Empty, "the input contains only whitespace"};
  const EffectiveLimits effective = effectiveLimits(limits);
  switch (format) {
    case MeshFormat::Obj: return readObj(bytes, effective);
    case MeshFormat::Off: return readOff(bytes, effective);
    case MeshFormat::Ply: return readPly(bytes, effective);
    case MeshFormat::Stl: return readStl(bytes, effective);
  }
  return Error{ErrorCode::InvalidArgument, "unknown MeshFormat value"};
}

Result<ReadResult> readMeshFile(const std::string& path, const ReadLimits& limits) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return Error{ErrorCode::Io, cat("cannot open '", path, "': ", systemError(errno))};
  std::string bytes;
  if (std::fseek(file, 0, SEEK_END) == 0) {
    // Only a hint: directories and special files report odd sizes, so cap it.
    const long long size = std::ftell(file);
    const long long cap = static_cast<long long>(std::min<uint64_t>(uint64_t{1} << 32, bytes.max_size() / 2));
    if (size > 0 && size < cap) bytes.reserve(static_cast<std::size_t>(size));
    std::rewind(file);
  }
  char buffer[1 << 16];
  for (;;) {
    const std::size_t got = std::fread(buffer, 1, sizeof buffer, file);
    bytes.append(buffer, got);
    if (got < sizeof buffer) break;
  }
  const bool failed = std::ferror(file) != 0;
  const int error = errno;
  std::fclose(file);
  if (failed) return Error{ErrorCode::Io, cat("cannot read '", path, "': ", systemError(error))};

  Result<MeshFormat> format = formatFromPath(path);
  if (!format) {
    format = sniffFormat(bytes);
    if (!format) {
      if (format.error().code == ErrorCode::UnknownFormat)
        return Error{ErrorCode::UnknownFormat, cat("cannot tell the format of '", path,
                                                   "': its extension is not .obj, .off, .ply or .stl and its content matches none of them")};
      return format.error();
    }
  }
  return readMesh(bytes, *format, limits);
}

Result<std::string> writeMesh(const Mesh& mesh, MeshFormat format, const WriteOptions& options) {
  if (format == MeshFormat::Stl) return Error{ErrorCode::Unsupported, "writing STL is not supported (use OBJ, OFF or PLY)"};
  if (Status valid = validateForWriting(mesh); !valid) return valid.error();
  switch (format) {
    case MeshFormat::Obj: return writeObj(mesh);
    case MeshFormat::Off: return writeOff(mesh);
    case MeshFormat::Ply: return writePly(mesh, options.plyEncoding);
    case MeshFormat::Stl: break;
  }
  return Error{ErrorCode::InvalidArgument, "unknown MeshFormat value"};
}

Status writeMeshFile(const Mesh& mesh, const std::string& path, const WriteOptions& options) {
  Result<MeshFormat> format = formatFromPath(path);
  if (!format) return format.error();
  Result<std::string> data = writeMesh(mesh, *format, options);
  if (!data) return data.error();
  return writeFileAtomically(path, *data);
}

Status writeFileAtomically(const std::string& path, std::string_view bytes) {
  // A fresh name next to the target ("x" = fail if it exists), so rename stays on one file
  // system and is atomic.
  static std::atomic<unsigned> counter{0};
  const auto ticks = std::chrono::steady_clock::now().time_since_epoch().count();
  std::string tempPath;
  std::FILE* file = nullptr;
  for (int attempt = 0; attempt < 100 && !file; ++attempt) {
    tempPath = cat(path, ".tmp-", static_cast<long long>(ticks % 1000000007LL), "-", counter.fetch_add(1));
    file = std::fopen(tempPath.c_str(), "wbx");
    if (!file && errno != EEXIST)
      return Status(ErrorCode::Io, cat("cannot create a temporary file next to '", path, "': ", systemError(errno)));
  }
  if (!file) return Status(ErrorCode::Io, cat("cannot create a temporary file next to '", path, "'"));

  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
  int error = ok ? 0 : errno;
  if (ok && std::fflush(file) != 0) {
    ok = false;
    error = errno;
  }
#ifdef EIGENQUAD_HAVE_FSYNC
  if (ok) (void)::fsync(::fileno(file));  // best effort: the data reaches the disk before the rename
#endif
  if (std::fclose(file) != 0 && ok) {
    ok = false;
    error = errno;
  }
  if (!ok) {
    std::remove(tempPath.c_str());
    return Status(ErrorCode::Io, cat("cannot write '", path, "': ", systemError(error)));
  }
  if (std::rename(tempPath.c_str(), path.c_str()) != 0) {
    error = errno;
    std::remove(tempPath.c_str());
    return Status(ErrorCode::Io, cat("cannot replace '", path, "': ", systemError(error)));
  }
  return Status::success();
}

}  // namespace eigenquad

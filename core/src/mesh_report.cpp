#include "eigenquad/mesh_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <nlohmann/json.hpp>

#include "detail/union_find.hpp"

namespace eigenquad {
namespace {

constexpr std::size_t kMaxSamples = 8;

// One face side: the undirected edge {lo, hi}, the face, and whether the face walks lo -> hi.
struct HalfEdge {
  int32_t lo, hi;
  int32_t face;
  bool forward;
  bool operator<(const HalfEdge& o) const {
    return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face;
  }
};

double faceArea(const Mesh& m, std::size_t f) {
  // Fan area, which is exact for triangles and planar convex polygons.
  const auto p0 = m.position(m.corner(f, 0));
  double cx = 0, cy = 0, cz = 0;
  for (int k = 1; k + 1 < m.degree; ++k) {
    const auto p1 = m.position(m.corner(f, k)), p2 = m.position(m.corner(f, k + 1));
    const double ax = p1[0] - p0[0], ay = p1[1] - p0[1], az = p1[2] - p0[2];
    const double bx = p2[0] - p0[0], by = p2[1] - p0[1], bz = p2[2] - p0[2];
    cx += ay * bz - az * by;
    cy += az * bx - ax * bz;
    cz += ax * by - ay * bx;
  }
  return 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
}

// Zero area relative to the face's own size: the sine of its shape is below 1e-12, so
// floating-point noise on exactly collinear points still counts as degenerate.
bool isZeroArea(const Mesh& m, std::size_t f, double area) {
  double maxEdge2 = 0;
  for (int k = 0; k < m.degree; ++k) {
    const auto a = m.position(m.corner(f, k)), b = m.position(m.corner(f, (k + 1) % m.degree));
    const double d2 = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
    maxEdge2 = std::max(maxEdge2, d2);
  }
  return !(area > 1e-12 * maxEdge2);
}

}  // namespace

BoundingBox boundingBox(const Mesh& m) {
  const std::size_t nv = m.vertexCount();
  std::vector<char> referenced(nv, 0);
  for (int32_t v : m.indices)
    if (v >= 0 && static_cast<std::size_t>(v) < nv) referenced[static_cast<std::size_t>(v)] = 1;
  BoundingBox box;
  bool anyPoint = false;
  for (std::size_t v = 0; v < nv; ++v) {
    if (!referenced[v]) continue;
    const auto p = m.position(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    for (int c = 0; c < 3; ++c) {
      box.min[c] = anyPoint ? std::min(box.min[c], p[c]) : p[c];
      box.max[c] = anyPoint ? std::max(box.max[c], p[c]) : p[c];
    }
    anyPoint = true;
  }
  // hypot: no overflow of the squares for extents beyond 1e154 (nor underflow below 1e-154)
  box.diagonal = std::hypot(box.max[0] - box.min[0], box.max[1] - box.min[1], box.max[2] - box.min[2]);
  return box;
}

Result<MeshReport> analyzeMesh(const Mesh& m) {
  if (m.degree < 3) return Error{ErrorCode::InvalidArgument, "mesh degree must be at least 3, got " + std::to_string(m.degree)};
  if (m.positions.size() % 3 != 0)
    return Error{ErrorCode::InvalidArgument, "positions array length " + std::to_string(m.positions.size()) + " is not a multiple of 3"};
  if (m.indices.size() % static_cast<std::size_t>(m.degree) != 0)
    return Error{ErrorCode::InvalidArgument, "indices array length " + std::to_string(m.indices.size()) +
                                                 " is not a multiple of the face degree " + std::to_string(m.degree)};
  const std::size_t nv = m.vertexCount(), nf = m.faceCount();
  const int deg = m.degree;
  for (std::size_t i = 0; i < m.indices.size(); ++i) {
    const int32_t v = m.indices[i];
    if (v < 0 || static_cast<std::size_t>(v) >= nv)
      return Error{ErrorCode::IndexOutOfRange, "face " + std::to_string(i / deg) + " references vertex " + std::to_string(v) +
                                                   " but the mesh has " + std::to_string(nv) + " vertices"};
  }

  MeshReport r;
  r.faces = nf;

  std::vector<char> referenced(nv, 0);
  for (int32_t v : m.indices) referenced[v] = 1;
  for (std::size_t v = 0; v < nv; ++v) {
    if (!referenced[v]) {
      ++r.unreferencedVertices;
      continue;
    }
    ++r.vertices;
    const auto p = m.position(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) ++r.nonFiniteVertices;
  }

  // Bounding box and degenerate faces.
  const BoundingBox box = boundingBox(m);
  r.bboxMin = box.min;
  r.bboxMax = box.max;
  r.bboxDiagonal = box.diagonal;
  for (std::size_t f = 0; f < nf; ++f) {
    bool repeated = false;
    for (int a = 0; a < deg && !repeated; ++a)
      for (int b = a + 1; b < deg; ++b)
        if (m.corner(f, a) == m.corner(f, b)) repeated = true;
    const double area = faceArea(m, f);
    if (std::isfinite(area)) r.surfaceArea += area;
    if (repeated || isZeroArea(m, f, area)) {
      if (r.degenerateFaceSamples.size() < kMaxSamples) r.degenerateFaceSamples.push_back(static_cast<int>(f));
      ++r.degenerateFaces;
    }
  }

  // Duplicate faces: same vertex set.
  {
    // Sorted corner lists, flat (one allocation): face f's key is keys[deg*f .. deg*f+deg).
    std::vector<int32_t> keys(m.indices);
    for (std::size_t f = 0; f < nf; ++f) std::sort(keys.begin() + f * deg, keys.begin() + (f + 1) * deg);
    std::vector<int32_t> order(nf);
    std::iota(order.begin(), order.end(), 0);
    auto key = [&](int32_t f) { return keys.begin() + static_cast<std::ptrdiff_t>(f) * deg; };
    std::sort(order.begin(), order.end(),
              [&](int32_t a, int32_t b) { return std::lexicographical_compare(key(a), key(a) + deg, key(b), key(b) + deg); });
    for (std::size_t i = 1; i < nf; ++i)
      if (std::equal(key(order[i]), key(order[i]) + deg, key(order[i - 1]))) ++r.duplicateFaces;
  }

  // Edges from sorted half-edges. Self-edges of faces with a repeated index are not edges.
  std::vector<HalfEdge> half;
  half.reserve(nf * deg);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < deg; ++k) {
      const int32_t a = m.corner(f, k), b = m.corner(f, (k + 1) % deg);
      if (a == b) continue;
      half.push_back({std::min(a, b), std::max(a, b), static_cast<int32_t>(f), a < b});
    }
  std::sort(half.begin(), half.end());

  // Corner union-find: corners of one vertex joined across every edge they share form one
  // fan; a vertex with several fans is non-manifold (a bow-tie).
  auto cornerId = [deg](std::size_t face, int k) { return face * deg + k; };
  auto cornerOf = [&](int32_t face, int32_t v) {
    for (int k = 0; k < deg; ++k)
      if (m.corner(face, k) == v) return cornerId(face, k);
    return cornerId(face, 0);  // unreachable: v is a corner of face
  };
  detail::UnionFind corners(nf * deg);
  detail::UnionFind vertexSets(nv);
  struct FacePair {
    int32_t a, b;
    bool sameDirection;
  };
  std::vector<FacePair> manifoldPairs;
  std::vector<std::array<int32_t, 2>> boundaryEdges;
  std::vector<std::array<int32_t, 2>> edgeList;
  std::vector<std::array<int32_t, 2>> nonManifoldEdgeList;
  std::vector<int32_t> nonManifoldVertexList;
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && half[j].lo == half[i].lo && half[j].hi == half[i].hi) ++j;
    const std::size_t count = j - i;
    const int32_t lo = half[i].lo, hi = half[i].hi;
    edgeList.push_back({lo, hi});
    vertexSets.unite(lo, hi);
    for (std::size_t k = i + 1; k < j; ++k) {
      corners.unite(cornerOf(half[i].face, lo), cornerOf(half[k].face, lo));
      corners.unite(cornerOf(half[i].face, hi), cornerOf(half[k].face, hi));
    }
    if (count == 1) {
      boundaryEdges.push_back({lo, hi});
    } else if (count == 2) {
      const bool same = half[i].forward == half[i + 1].forward;
      if (same) ++r.inconsistentEdges;
      manifoldPairs.push_back({half[i].face, half[i + 1].face, same});
    } else {
      nonManifoldEdgeList.push_back({lo, hi});
    }
    i = j;
  }
  r.edges = edgeList.size();
  r.nonManifoldEdges = nonManifoldEdgeList.size();
  r.nonManifoldEdgeSamples.assign(nonManifoldEdgeList.begin(),
                                  nonManifoldEdgeList.begin() + std::min(kMaxSamples, nonManifoldEdgeList.size()));
  r.boundaryEdges = boundaryEdges.size();
  // Faces whose corners are all the same vertex have no edges; join their corners anyway.
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 1; k < deg; ++k) vertexSets.unite(m.corner(f, 0), m.corner(f, k));

  {
    std::vector<int32_t> fanRoot(nv, -1);
    std::vector<char> counted(nv, 0);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < deg; ++k) {
        const int32_t v = m.corner(f, k);
        const auto root = static_cast<int32_t>(corners.find(cornerId(f, k)));
        if (fanRoot[v] < 0) {
          fanRoot[v] = root;
        } else if (fanRoot[v] != root && !counted[v]) {
          counted[v] = 1;
          nonManifoldVertexList.push_back(v);
        }
      }
  }

  r.nonManifoldVertices = nonManifoldVertexList.size();
  r.nonManifoldVertexSamples.assign(nonManifoldVertexList.begin(),
                                    nonManifoldVertexList.begin() + std::min(kMaxSamples, nonManifoldVertexList.size()));

  // Components (faces connected through shared vertices), indexed in order of first face.
  std::vector<int32_t> componentOfRoot(nv, -1);
  std::vector<int32_t> faceComponent(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const std::size_t root = vertexSets.find(m.corner(f, 0));
    if (componentOfRoot[root] < 0) {
      componentOfRoot[root] = static_cast<int32_t>(r.perComponent.size());
      r.perComponent.emplace_back();
    }
    faceComponent[f] = componentOfRoot[root];
    ++r.perComponent[faceComponent[f]].faces;
  }
  auto componentOfVertex = [&](int32_t v) { return componentOfRoot[vertexSets.find(v)]; };
  r.components = r.perComponent.size();
  for (std::size_t v = 0; v < nv; ++v)
    if (referenced[v]) ++r.perComponent[componentOfVertex(static_cast<int32_t>(v))].vertices;
  for (const auto& e : edgeList) ++r.perComponent[componentOfVertex(e[0])].edges;
  for (const auto& e : nonManifoldEdgeList) r.perComponent[componentOfVertex(e[0])].manifold = false;
  for (int32_t v : nonManifoldVertexList) r.perComponent[componentOfVertex(v)].manifold = false;

  // Boundary loops: split the boundary edge graph into closed walks. On a manifold boundary
  // every boundary vertex has exactly two boundary edges, so each walk is one loop.
  {
    std::vector<std::vector<std::pair<int32_t, int32_t>>> incident(nv);  // (other vertex, edge id)
    for (std::size_t e = 0; e < boundaryEdges.size(); ++e) {
      incident[boundaryEdges[e][0]].push_back({boundaryEdges[e][1], static_cast<int32_t>(e)});
      incident[boundaryEdges[e][1]].push_back({boundaryEdges[e][0], static_cast<int32_t>(e)});
    }
    std::vector<char> used(boundaryEdges.size(), 0);
    std::vector<std::size_t> cursor(nv, 0);
    for (std::size_t e0 = 0; e0 < boundaryEdges.size(); ++e0) {
      if (used[e0]) continue;
      used[e0] = 1;
      const int32_t start = boundaryEdges[e0][0];
      int32_t at = boundaryEdges[e0][1];
      while (at != start) {
        auto& list = incident[at];
        while (cursor[at] < list.size() && used[list[cursor[at]].second]) ++cursor[at];
        if (cursor[at] == list.size()) break;  // open walk (only on non-manifold boundaries)
        used[list[cursor[at]].second] = 1;
        at = list[cursor[at]].first;
      }
      ++r.boundaryLoops;
      ++r.perComponent[componentOfVertex(start)].boundaryLoops;
    }
  }

  // Orientability: propagate a face orientation across manifold edges; a contradiction
  // means no consistent orientation exists for that component.
  {
    std::vector<std::vector<std::pair<int32_t, bool>>> adjacency(nf);
    for (const auto& p : manifoldPairs) {
      adjacency[p.a].push_back({p.b, p.sameDirection});
      adjacency[p.b].push_back({p.a, p.sameDirection});
    }
    std::vector<signed char> sign(nf, 0);
    std::vector<int32_t> stack;
    for (std::size_t f0 = 0; f0 < nf; ++f0) {
      if (sign[f0]) continue;
      sign[f0] = 1;
      stack.push_back(static_cast<int32_t>(f0));
      while (!stack.empty()) {
        const int32_t f = stack.back();
        stack.pop_back();
        for (const auto& [g, same] : adjacency[f]) {
          const signed char want = same ? static_cast<signed char>(-sign[f]) : sign[f];
          if (!sign[g]) {
            sign[g] = want;
            stack.push_back(g);
          } else if (sign[g] != want) {
            r.perComponent[faceComponent[f]].orientable = false;
          }
        }
      }
    }
  }

  r.eulerCharacteristic = static_cast<long>(r.vertices) - static_cast<long>(r.edges) + static_cast<long>(r.faces);
  for (auto& c : r.perComponent) {
    c.eulerCharacteristic = static_cast<long>(c.vertices) - static_cast<long>(c.edges) + static_cast<long>(c.faces);
    const long twiceOrCross = 2 - c.eulerCharacteristic - static_cast<long>(c.boundaryLoops);
    c.genus = c.orientable ? twiceOrCross / 2 : twiceOrCross;
    r.genus += c.genus;
    if (!c.orientable) r.orientable = false;
  }
  r.oriented = r.inconsistentEdges == 0 && r.nonManifoldEdges == 0;
  return r;
}

namespace {

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

Status checkSurface(const MeshReport& r, const SurfaceRequirements& req) {
  if (r.faces == 0) return Status{ErrorCode::Empty, "the mesh has no faces"};
  if (r.nonFiniteVertices > 0)
    return Status{ErrorCode::NonFiniteCoordinate, "the mesh has " + plural(r.nonFiniteVertices, "vertex", "vertices") +
                                                      " with NaN or infinite coordinates"};
  if (req.manifold && !r.manifold()) {
    std::ostringstream s;
    s << "the mesh is not manifold:";
    if (r.nonManifoldEdges > 0) {
      s << " " << plural(r.nonManifoldEdges, "edge has", "edges have") << " more than two faces (first: vertices "
        << r.nonManifoldEdgeSamples[0][0] << "-" << r.nonManifoldEdgeSamples[0][1] << ")";
      if (r.nonManifoldVertices > 0) s << ";";
    }
    if (r.nonManifoldVertices > 0)
      s << " " << plural(r.nonManifoldVertices, "vertex joins", "vertices join")
        << " separate fans of faces (first: vertex " << r.nonManifoldVertexSamples[0] << ")";
    return Status{ErrorCode::NonManifold, s.str()};
  }
  if (req.closed && !r.closed())
    return Status{ErrorCode::NotClosed, "the mesh is not closed: " + plural(r.boundaryLoops, "boundary loop", "boundary loops") +
                                            " (" + plural(r.boundaryEdges, "boundary edge", "boundary edges") + ")"};
  if (req.oriented && !r.oriented) {
    std::string s = "the faces are not consistently oriented: " +
                    plural(r.inconsistentEdges, "edge is", "edges are") + " traversed in the same direction by both of its faces";
    if (!r.orientable) s += ", and the surface is not orientable";
    return Status{ErrorCode::NotOriented, s};
  }
  if (req.noDegenerateFaces && r.degenerateFaces > 0)
    return Status{ErrorCode::BadFace, "the mesh has " + plural(r.degenerateFaces, "degenerate (zero-area) face", "degenerate (zero-area) faces") +
                                          " (first: face " + std::to_string(r.degenerateFaceSamples[0]) + ")"};
  if (req.singleComponent && r.components != 1)
    return Status{ErrorCode::Unsupported, "the mesh has " + std::to_string(r.components) + " components; this stage needs exactly one"};
  return Status::success();
}

std::string reportToJson(const MeshReport& r, int indent) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["edges"] = r.edges;
  j["components"] = r.components;
  j["boundary_loops"] = r.boundaryLoops;
  j["boundary_edges"] = r.boundaryEdges;
  j["euler_characteristic"] = r.eulerCharacteristic;
  j["genus"] = r.genus;
  j["closed"] = r.closed();
  j["manifold"] = r.manifold();
  j["orientable"] = r.orientable;
  j["oriented"] = r.oriented;
  j["non_manifold_edges"] = r.nonManifoldEdges;
  j["non_manifold_vertices"] = r.nonManifoldVertices;
  j["inconsistent_edges"] = r.inconsistentEdges;
  j["degenerate_faces"] = r.degenerateFaces;
  j["duplicate_faces"] = r.duplicateFaces;
  j["unreferenced_vertices"] = r.unreferencedVertices;
  j["non_finite_vertices"] = r.nonFiniteVertices;
  j["bbox_min"] = r.bboxMin;
  j["bbox_max"] = r.bboxMax;
  j["bbox_diagonal"] = r.bboxDiagonal;
  j["surface_area"] = r.surfaceArea;
  ordered_json comps = ordered_json::array();
  for (const auto& c : r.perComponent) {
    comps.push_back({{"vertices", c.vertices},
                     {"edges", c.edges},
                     {"faces", c.faces},
                     {"boundary_loops", c.boundaryLoops},
                     {"euler_characteristic", c.eulerCharacteristic},
                     {"genus", c.genus},
                     {"orientable", c.orientable},
                     {"manifold", c.manifold}});
  }
  j["per_component"] = comps;
  j["samples"] = {{"non_manifold_edges", r.nonManifoldEdgeSamples},
                  {"non_manifold_vertices", r.nonManifoldVertexSamples},
                  {"degenerate_faces", r.degenerateFaceSamples}};
  return j.dump(indent);
}

Mesh removeRepeatedFaces(const Mesh& m, FaceCleanup& cleanup) {
  cleanup = {};
  const int deg = m.degree;
  const std::size_t nf = m.faceCount();
  Mesh out;
  out.degree = deg;
  out.positions = m.positions;
  if (deg < 1 || nf == 0) return out;
  std::vector<int32_t> keys(m.indices);
  for (std::size_t f = 0; f < nf; ++f) std::sort(keys.begin() + f * deg, keys.begin() + (f + 1) * deg);
  auto key = [&](std::size_t f) { return keys.begin() + static_cast<std::ptrdiff_t>(f * deg); };
  std::vector<int32_t> order(nf);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return std::lexicographical_compare(key(a), key(a) + deg, key(b), key(b) + deg); });
  std::vector<char> drop(nf, 0);
  for (std::size_t i = 0; i < nf; ++i) {
    const auto f = static_cast<std::size_t>(order[i]);
    if (std::adjacent_find(key(f), key(f) + deg) != key(f) + deg) {  // sorted: a repeat is adjacent
      drop[f] = 1;
      ++cleanup.repeatedIndexFaces;
      if (cleanup.samples.size() < kMaxSamples) cleanup.samples.push_back(static_cast<int>(f));
    } else if (i > 0 && std::equal(key(f), key(f) + deg, key(static_cast<std::size_t>(order[i - 1])))) {
      drop[f] = 1;  // a later copy (stable order: the first one in the file is kept)
      ++cleanup.duplicateFaces;
      if (cleanup.samples.size() < kMaxSamples) cleanup.samples.push_back(static_cast<int>(f));
    }
  }
  std::sort(cleanup.samples.begin(), cleanup.samples.end());
  out.indices.reserve(m.indices.size());
  for (std::size_t f = 0; f < nf; ++f)
    if (!drop[f]) out.indices.insert(out.indices.end(), m.indices.begin() + static_cast<std::ptrdiff_t>(f * deg),
                                     m.indices.begin() + static_cast<std::ptrdiff_t>((f + 1) * deg));
  return out;
}

}  // namespace eigenquad

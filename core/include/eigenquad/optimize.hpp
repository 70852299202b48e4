// eigenquad/optimize.hpp: from a simplified Morse-Smale complex to a base complex whose cells
// can be parameterized (paper Sec. 5.2): valence cleanup, arc separation, straightening.
//
// Why. The arcs of a discrete Morse-Smale complex may merge (two descending paths that reach
// one vertex follow one path from there), and a cancellation reroutes every arc of the removed
// extremum along one shared detour. A cell between two merged arcs then has no area along the
// shared part: its corner at the extremum is a point of zero width, and a grid laid into it is
// degenerate. And an extremum reached by one or two arcs becomes a vertex of valence 1 or 2 in
// the quad mesh (a slit, a doublet). This stage removes both, then makes the arcs short.
//
// Steps (all on the barycentric subdivision the complex lives on; see morse_smale.hpp):
//  1. Valence cleanup. While an extremum x is reached by fewer than `minExtremumValence` arcs
//     (default 2: a slit, whose cell wraps around x), cancel it with the
//     saddle s of one of its arcs whose other arc of that kind ends elsewhere (a legal
//     cancellation, Sec. 5.1; the pair of least persistence |f(s) - f(x)| first); the other
//     arcs of x are extended by reverse(s -> x) + (s -> x'), backtracking removed. Persistence
//     order is not required here: this removes structures the quad mesh cannot hold. When no
//     saddle is left (a field too simple: one minimum, one maximum) the stage fails, naming the
//     field's counts.
//  2. Cells are recomputed as the connected sets of sub-triangles between arcs (flood fill);
//     2 x saddles of them or an Internal error.
//  3. Rerouting. Each arc a, with cells L and R on its two sides, is replaced by the shortest
//     path (Dijkstra, Euclidean edge lengths of the subdivision) from its saddle to its
//     extremum through nodes strictly inside L u R: no node of another arc, no critical node,
//     every incident sub-triangle in L or R, every edge with both sides in L or R. L and R are
//     then relabelled as the two sides of the new path. A move is kept only when both new cells
//     are disks (cut along the arcs: one boundary loop, Euler characteristic 1) and at least as
//     many of them as before are quad disks (4 corners: min, saddle, max, saddle in order);
//     otherwise it is undone. Merged arcs cannot share nodes after their move, so a pass over
//     all arcs separates them; further passes straighten (Gauss-Seidel: each arc shortest
//     given its neighbours). Passes stop when no arc got shorter by a relative 1e-4, or after
//     `maxPasses`. Arcs that still share nodes have no room between them at this resolution
//     (an extremum reached by more arcs than its star has free edges): every sub-triangle
//     around their extremum and their shared nodes is split in 3 at its centroid (the work
//     mesh stays conforming), and the passes run again, up to 3 times, the arcs that still share
//     nodes first (OptimizeOptions::sharedArcsFirst).
//  4. Every arc must then share no node with another arc but its ends, and every cell must be
//     a quad disk: otherwise Unsupported, naming the arc (with the arc or critical point it
//     shares a node with, the node, and the extremum they run into and its arc count: no room
//     for this many cells near that extremum), or the cell and why it is no quadrilateral, from
//     the corners its boundary passes (a saddle whose two arcs of one kind bound it with nothing
//     between them, a slit inside it, or the list of its corners).
//  5. Sliver merging (Sec. 5.2): two nearby saddles joined to far-away extrema make a long thin
//     cell (min, sA, max, sB). Criterion: |sA - sB| < sliverRatio * |min - max| (Euclidean
//     distances of the corner nodes; a square cell has ratio 1, a diamond of width w and length
//     l has w / l). sB is merged into sA, which becomes a saddle of valence 6 (multiplicity 2 in
//     the Morse relation): sB's two arcs into the sliver are removed, its other two arcs are
//     rerouted from sA through the sliver to where they were, and the sliver's triangles go to
//     its three neighbours at sB. Thinnest first; a merge is kept only when the three new
//     cells are quad disks; each saddle is merged at most once. The merged saddles' arcs are
//     then straightened (step 3's passes over them and any arc sharing a node;
//     OptimizeOptions::straightenAllAfterMerging: all arcs). Cells = (sum of saddle valences) / 2.
//
// Cost: step 1 O(A^2) for A arcs (thousands at most); each pass O(S log S) for the S
// sub-triangles (every sub-triangle lies in the two cells of about 4 arcs).
// Preconditions: `raw` from extractMorseSmaleComplex, `level` from complexAtLevel of its
// hierarchy (validateSimplified holds).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "eigenquad/morse_smale.hpp"
#include "eigenquad/result.hpp"
#include "eigenquad/simplify.hpp"

namespace eigenquad {

struct OptimizeOptions {
  int maxPasses = 8;         // rerouting passes (the first separates merged arcs)
  bool straighten = true;    // false: one pass, only the arcs that share nodes are moved
  // Step 1 cancels extrema reached by fewer arcs than this. 1 (the default) keeps every
  // extremum. 2 removes slits: an extremum reached by one arc, inside the cell around that arc
  // (a cell that is no quadrilateral then fails: "... surrounds the maximum at ..."); but the
  // cancellations cascade and take tips with them (cow at 2000 quads: every candidate of the
  // target search 15-17 % of the diagonal from the input, against 9.7 % for the pick with 1).
  // 3 also cancels valence-2 extrema (quadrangulate.hpp collapses their doublets otherwise).
  int minExtremumValence = 1;
  // Step 5: a cell (min, sA, max, sB) whose saddle diagonal |sA - sB| is shorter than
  // sliverRatio x its extremum diagonal |min - max| is a sliver; its saddles are merged into
  // one of valence 6. 0 disables merging.
  double sliverRatio = 0.25;
  // Also record the arcs at two moments (OptimizedComplex::snapshots), for showing the stages
  // (the web page's stepper). Copies only: the result is the same with or without.
  bool keepSnapshots = false;
  // Moves between two simple quad cells take a shortcut that relabels only the triangles
  // between the old and the new path (the same labels as the general flood). false: every
  // move the general way (for tests that compare the two).
  bool quickMoves = true;
  // The work mesh renumbered for memory locality (faces along a Morton curve, nodes in the
  // order those faces' sub-triangles meet them; see WorkOrder in optimize.cpp), numbered back at
  // the end: the same result, faster on large meshes (bunny00: 0.30 -> 0.25 s). false: the
  // subdivision's numbering throughout (for the test that compares the two).
  bool localityOrder = true;
  // An arc is searched again only when a change of its two cells since its last search lies
  // where that search could reach (see reroute in optimize.cpp); the answer would be the
  // same. false: searched whenever its cells changed at all (for tests that compare the two).
  bool reuseSearches = true;
  // After a refinement (step 3), each pass reroutes the arcs that still share nodes before the
  // others, so the room the refinement made goes to them: in index order, a neighbouring arc's
  // straightening could take it first and leave a strip with no free node beside a bundle of
  // merged arcs (elephant, field 40: a 4-arc bundle into a valence-10 minimum). Passes before any
  // refinement keep the index order (the same results there). false: index order throughout
  // (for the test that compares the two).
  bool sharedArcsFirst = true;
  // After a refinement, an arc that still shares nodes and whose shortest path was refused
  // (a cell would stop being a quad disk) searches again within 2, 4, then 8 rings of nodes
  // around its present path. false: no retries (for the test that compares the two).
  bool corridorRetries = true;
  // A search first checks that its end can be entered at all (the start is next to it, or a
  // neighbour of it may carry the path); when not, it is answered "no path" without flooding
  // everything reachable from the start. The same answers. false: every search runs (for the
  // test that compares the two).
  bool checkEntry = true;
  // Around a saddle its arcs alternate descending / ascending. A move between two cells that
  // are not both quads (arcs still merged) may take an arc's path out of the saddle past a
  // neighbouring arc; two arcs of one kind are then neighbours and the cell between them can
  // never be a quadrilateral (it fails at the end: "has only two corners", "surrounds the
  // maximum ..."). Such moves are refused. false: allowed (for the test that compares the two).
  bool keepSaddleOrder = true;
  // After sliver merging (step 5) the passes reroute the merged saddles' arcs and those sharing
  // a node; the others were straightened already (bunny00 at field 110: one merge cost a pass
  // over all 492 arcs, 0.05 s). true: every arc (for the test that compares the two).
  bool straightenAllAfterMerging = false;
  // A refinement (step 3) splits the bridges near the arcs that still share nodes (where their
  // searches go). true: every bridge of the work mesh, as the first split does (for the test
  // that compares the two).
  bool splitBridgesEverywhere = false;
  // After sliver merging the cells are renumbered (the merges labelled their triangles).
  // true: labelled afresh by flooding the work mesh (the same cells; for the test that compares the two).
  bool relabelAfterMerging = false;

  // Every field (the pipeline caches a base complex by these; a new option belongs here too).
  bool operator==(const OptimizeOptions& o) const {
    return maxPasses == o.maxPasses && straighten == o.straighten && minExtremumValence == o.minExtremumValence &&
           sliverRatio == o.sliverRatio && keepSnapshots == o.keepSnapshots && quickMoves == o.quickMoves &&
           localityOrder == o.localityOrder && reuseSearches == o.reuseSearches && sharedArcsFirst == o.sharedArcsFirst &&
           corridorRetries == o.corridorRetries && checkEntry == o.checkEntry && keepSaddleOrder == o.keepSaddleOrder &&
           straightenAllAfterMerging == o.straightenAllAfterMerging && splitBridgesEverywhere == o.splitBridgesEverywhere &&
           relabelAfterMerging == o.relabelAfterMerging;
  }
};

struct BaseCriticalPoint {
  CriticalType type;
  int32_t node;    // subdivision node
  int32_t raw;     // index into MorseSmaleComplex::criticalPoints
  double value;
  int32_t valence; // arcs ending here (4 for a saddle, 6 for two merged saddles)
};

struct BaseArc {
  ArcKind kind;
  int32_t saddle, extremum;    // indices into OptimizedComplex::criticalPoints
  std::vector<int32_t> nodes;  // subdivision nodes, saddle first, extremum last
  double length = 0;           // 3D length of the polyline
};

struct BaseCell {
  int32_t minimum, maximum;  // OptimizedComplex::criticalPoints indices
  int32_t saddleA, saddleB;  // counter-clockwise corner order min, saddleA, max, saddleB
  // The arcs along the 4 sides (indices into arcs): min-saddleA, saddleA-max, max-saddleB,
  // saddleB-min. A side runs from its saddle when the arc does, see quadrangulate.hpp.
  int32_t sideArc[4];
  int32_t triangles = 0;     // sub-triangles
};

struct OptimizeStats {
  bool preparedWorkMesh = false;  // a prepared work mesh was copied (optimizeComplex's `work`), not built
  int cleanupCancellations = 0;  // step 1
  int passes = 0;
  int movedArcs = 0;             // accepted moves over all passes
  int quickMoves = 0;            // of them, by the shortcut between two simple quads (OptimizeOptions::quickMoves)
  int rejectedMoves = 0;
  int saddleOrderRefusals = 0;   // of rejectedMoves, paths that would have left a saddle past a neighbouring arc (keepSaddleOrder)
  int searches = 0;              // shortest-path searches run (OptimizeOptions::reuseSearches skips some)
  int unenterable = 0;           // of them, answered "no path" by OptimizeOptions::checkEntry
  int keptAfterLosses = 0;       // arcs not searched again as their cells only gave triangles up near them (reuseSearches)
  int refinedNodes = 0;          // extrema whose star was split to make room (see step 3)
  int corridorMoves = 0;         // of movedArcs, found by a near-path retry (OptimizeOptions::corridorRetries)
  int splitEdges = 0;            // bridges split (see step 3)
  double lengthBefore = 0;       // total arc length after step 1 (merged parts counted per arc)
  double lengthAfter = 0;
  int mergedSlivers = 0;              // step 5
  double smallestSliverRatio = 0;     // least |sA - sB| / |min - max| over the cells before step 5 (inf: none)
};

// The arcs at two moments of the optimization (OptimizeOptions::keepSnapshots). Their nodes
// index OptimizedComplex::positions (the work mesh only ever appends nodes); `length` is set;
// saddle and extremum index the critical points of that moment, which are the final ones except
// that beforeRerouting still has the saddles a sliver merge removes.
struct OptimizeSnapshots {
  bool kept = false;
  std::vector<BaseArc> beforeRerouting;  // after step 1: the level's arcs (merged parts shared), not yet moved
  std::vector<BaseArc> afterMerging;     // after step 5's merges, before the straightening that follows them
  std::vector<int32_t> mergedAway;       // subdivision nodes of the saddles step 5 merged into another
};

// The base complex: the subdivision (copied, so the result stands alone), its critical points,
// arcs and cells. Every arc is a simple path; two arcs share only end nodes.
struct OptimizedComplex {
  std::vector<double> positions;      // subdivision nodes * 3
  std::vector<int32_t> triangles;     // sub-triangles * 3, oriented like the mesh
  std::vector<int32_t> adjacency;     // sub-triangles * 3: across edge (v[i], v[i+1]), -1 if none
  std::vector<BaseCriticalPoint> criticalPoints;  // minima, saddles, maxima
  std::vector<BaseArc> arcs;          // grouped by saddle, descending first: 4 per saddle, 6 for a merged one
  std::vector<BaseCell> cells;
  std::vector<int32_t> cellOfTriangle;  // per sub-triangle
  std::vector<int32_t> arcEdge;         // sub-triangles * 3: arcs along edge (v[i], v[i+1]) (0 or 1)
  int minima = 0, saddles = 0, maxima = 0;
  // The input mesh's faces: sub-triangles 6f .. 6f + 5 of a face f < meshFaces are its six
  // (Subdivision's layout) unless a split of the optimizer changed them.
  int32_t meshFaces = 0;
  OptimizeStats stats;
  OptimizeSnapshots snapshots;          // empty unless OptimizeOptions::keepSnapshots
};

// The optimizer's work mesh: the subdivision renumbered for memory locality (in the order
// OptimizeOptions::localityOrder asks for), with its triangles' adjacency and the triangles
// around each node. A function of the mesh alone, so one serves every field and level of it:
// the Pipeline prepares it once per mesh (on a second core while the first complex is
// extracted) and optimizeComplex copies it instead of building it each time (bunny00: ~20 ms of
// its 0.17 s). Immutable; opaque.
struct WorkMesh;
std::shared_ptr<const WorkMesh> prepareWorkMesh(const Subdivision& sd, bool localityOrder = true);
// The memory it holds, in bytes (about 370 bytes a mesh face).
std::size_t workMeshBytes(const WorkMesh& work);

// `work` (may be null): a work mesh prepared from this complex's subdivision. One that does not
// match it (other counts, another fingerprint of the subdivision's vertex positions and edge
// and side tables, the other order) is not used: the work mesh is built here, as without one. The
// result is the same either way (stats.preparedWorkMesh tells which it was).
Result<OptimizedComplex> optimizeComplex(const MorseSmaleComplex& raw, const SimplifiedComplex& level,
                                         const OptimizeOptions& options = {}, const WorkMesh* work = nullptr);

}  // namespace eigenquad

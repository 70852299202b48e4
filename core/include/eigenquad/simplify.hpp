// eigenquad/simplify.hpp: persistence simplification of a Morse-Smale complex (paper Sec. 5.1;
// Edelsbrunner, Harer & Zomorodian 2003; Bremer, Edelsbrunner, Hamann & Pascucci 2004).
//
// A cancellation removes a saddle s and an extremum x joined by exactly one arc, the four arcs
// of s, and two cells (they merge into their neighbours). Rules:
//  - s may cancel with a minimum only if its two descending arcs end at two different minima,
//    and then only with the higher one (value, then vertex index: simulation of simplicity);
//    with a maximum only if its two ascending arcs end at two different maxima, and then only
//    with the lower one. A saddle whose two arcs of one direction meet the same extremum is a
//    strangulation in that direction: it can cancel only in the other one (paper Fig. 6b).
//  - persistence = |f(s) - f(x)| / (valueMax - valueMin); pairs go in order of increasing
//    persistence (ties: lower saddle index, then minimum before maximum), candidates kept in a
//    priority queue and invalidated lazily when a cancellation reroutes a saddle's arcs.
//  - cancelling (s, x) with surviving extremum x' (the other end of s's arcs of that kind):
//    every other arc that ended at x now ends at x', its geometry extended by s's arc to x
//    backwards and s's arc to x' (old + reverse(s->x) + s->x'; immediate back-tracking over a
//    shared raw arc is removed). Around s the arcs alternate D0 U0 D1 U1 and bound the sectors
//    C1 = (D0,U0), C2 = (D1,U0), C3 = (D1,U1), C4 = (D0,U1). With a minimum the ascending arcs
//    of s vanish, so the cells across them merge: C1+C2 and C4+C3; with a maximum the
//    descending ones vanish: C1+C4 and C2+C3 (C1 may equal C4 etc.; the merged sets stay disks).
//  - legality alone never removes the last minimum or maximum; a sphere may end with one of
//    each and no saddle (0 cells, cellOfTriangle all -1, as for the raw complex).
// The whole sequence is recorded once; its persistence is made non-decreasing by a running
// maximum ("effective persistence"), so every threshold selects a prefix, and a level is the
// complex after the first `steps` cancellations, replayed combinatorially without the mesh.
//
// Indices. Every critical point, arc and cell corner of a SimplifiedComplex is an index into
// the raw MorseSmaleComplex it was built from (stable across levels); arcs are concatenations
// of raw arcs, expanded to subdivision nodes by arcNodes().
// Cost: buildPersistenceHierarchy O(C log C + R + D + F) for C critical points, R rerouted
// arcs and D the total length of the detours (raw arcs; reduction keeps them short);
// complexAtLevel O(C + R_k + D_k + 6F) for the first k steps, with one tight table lookup per
// sub-triangle: about 0.5 ms at 100k vertices for an eigenfield, 4 ms for white noise with
// 28k saddles. validateSimplified O(F) (linear in the subdivision, ~150 ms at 100k vertices).
// Preconditions: `raw` comes from extractMorseSmaleComplex (or passed validateComplex).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "eigenquad/morse_smale.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

struct Cancellation {
  int32_t saddle;               // raw critical point index of the cancelled saddle
  int32_t extremum;             // raw index of the cancelled extremum
  int32_t survivor;             // raw index of the extremum that inherits its arcs
  CriticalType type;            // the extremum's type: Minimum or Maximum
  double persistence;           // |f(saddle) - f(extremum)| / (valueMax - valueMin)
  double effectivePersistence;  // running maximum of `persistence` up to and including this step
  int32_t rerouted;             // other arcs that ended at the extremum and now end at the survivor
};

struct ArcSegment {
  int32_t rawArc;  // index into MorseSmaleComplex::arcs
  bool reversed;   // walked from the raw arc's extremum back to its saddle
};

// The cancellation sequence of one raw complex plus the raw topology needed to replay it.
struct PersistenceHierarchy {
  std::vector<Cancellation> cancellations;  // in order; effectivePersistence non-decreasing
  int rawMinima = 0, rawSaddles = 0, rawMaxima = 0;
  int eulerCharacteristic = 0;
  std::vector<int32_t> arcExtremum;     // 4 * rawSaddles: raw arc a of raw saddle i ends here
  std::vector<int32_t> sectorCells;     // 4 * rawSaddles: raw cells of the sectors C1..C4 of each saddle
  std::vector<Cell> rawCells;           // corners and sub-triangle counts of the raw cells
  std::vector<int32_t> cellOfTriangle;  // raw cell of each sub-triangle (-1 when the raw complex has no saddle)
  // The detour cancellation k adds to every arc it reroutes, reverse(s -> x) + (s -> x') as raw
  // arcs, reduced: pathSegments[pathStart[k] .. pathStart[k + 1]). Computed once here, so a
  // level only concatenates the detours of its surviving arcs.
  std::vector<int32_t> pathStart;       // cancellations + 1
  std::vector<ArcSegment> pathSegments;
};

struct SimplifiedArc {
  ArcKind kind;
  int32_t saddle, extremum;            // raw critical point indices
  int32_t firstSegment, segmentCount;  // into SimplifiedComplex::segments; the first is the saddle's own raw arc
};

struct SimplifiedComplex {
  std::size_t steps = 0;                // cancellations applied
  int minima = 0, saddles = 0, maxima = 0;
  int eulerCharacteristic = 0;
  std::vector<int32_t> criticalPoints;  // surviving raw indices, ascending (minima, saddles, maxima)
  std::vector<SimplifiedArc> arcs;      // 4 per surviving saddle (order of criticalPoints): descending 0, 1, ascending 0, 1
  std::vector<ArcSegment> segments;     // all arcs' segments, saddle to extremum
  std::vector<Cell> cells;              // corners are raw critical point indices
  std::vector<int32_t> cellOfTriangle;  // 6F sub-triangles, cell index (-1 everywhere when saddles == 0)
};

// Cancels saddle-extremum pairs in order of increasing persistence until none is legal.
// Errors: InvalidArgument when `raw` is structurally inconsistent (sizes, indices).
Result<PersistenceHierarchy> buildPersistenceHierarchy(const MorseSmaleComplex& raw);

// The complex after the first `steps` cancellations (0 = the raw complex).
// Errors: InvalidArgument when steps > h.cancellations.size(); Internal when a replay check fails.
Result<SimplifiedComplex> complexAtLevel(const PersistenceHierarchy& h, std::size_t steps);

// The subdivision nodes of arc `arc` of `c` from its saddle to its extremum: the raw arcs'
// nodes concatenated, with immediate back-tracking removed (raw arcs may share a tail).
std::vector<int32_t> arcNodes(const MorseSmaleComplex& raw, const SimplifiedComplex& c, std::size_t arc);

// Number of cells after `steps` cancellations: 2 x surviving saddles.
std::size_t cellsAtLevel(const PersistenceHierarchy& h, std::size_t steps);

// A level picked by one of the threshold rules below.
struct LevelChoice {
  std::size_t steps = 0;         // cancellations to apply
  double threshold = 0;          // persistence fraction it corresponds to (0 when no step is taken)
  double smallestRemaining = 1;  // effective persistence of the next step, or 1 when none remains
};

// All steps whose effective persistence is <= p; threshold = p.
// Errors: InvalidArgument unless 0 <= p <= 1 (a fraction of the field's range).
Result<LevelChoice> stepsForPersistence(const PersistenceHierarchy& h, double p);

// The fewest steps leaving at most `cells` cells (all steps when even the last level has more);
// threshold = effective persistence of the last step taken. A cut inside a run of equal
// effective persistence is a valid level, but stepsForPersistence(threshold) then takes the
// whole run. Errors: InvalidArgument when cells < 0.
Result<LevelChoice> stepsForCells(const PersistenceHierarchy& h, long cells);

// Noise versus signal by the largest gap in log10(persistence) (paper Table 1: noise is
// separated from signal by orders of magnitude). With p_1 <= ... <= p_K the effective
// persistences (clamped below at 1e-12) and p_{K+1} = 1 (the pairs no legal cancellation
// removes carry the surface's topology: full range), the cut is the k in 1..K maximizing
// log10(p_{k+1} / p_k), the first on ties; it is taken only when that gap is at least
// kAutoMinGapDecades, otherwise no step is taken. So K = 0 gives 0 steps, and K = 1 cancels
// its single pair only when p_1 <= 10^-kAutoMinGapDecades. threshold = p_k.
// One decade is the paper's "orders of magnitude" (Table 1: 0.2% vs 2.3%, 0.6% vs 6.5%, 0.1%
// vs 2.8%; the moai's 0.2% vs 1.8% falls just short) and what the eigenfields of the shared
// meshes show (cow field 20: noise up to 0.08%, then 1.4%; symmetric features of a sphere's
// harmonics at 1.2% and 3.8% stay, their gap to 30% being under a decade).
constexpr double kAutoMinGapDecades = 1.0;
LevelChoice autoSteps(const PersistenceHierarchy& h);

// Structural checks of a level against its raw complex (ErrorCode::Internal naming the check):
// Morse relation; surviving critical points of each type; 4 arcs per saddle, each a chain of
// raw arcs from the saddle's node to a surviving extremum of the right type; arcs of opposite
// direction meet only at (raw) saddle nodes; cells = 2 x saddles (none and every label -1 for
// a sphere with no saddle); every sub-triangle labelled, counts right; each cell a disk
// (connected, no pinched node, Euler characteristic 1 over the subdivision's nodes, edges and
// sub-triangles); each cell's corners agree with the arcs around its saddles' sectors.
Status validateSimplified(const SimplifiedComplex& c, const MorseSmaleComplex& raw);

}  // namespace eigenquad

// eigenquad/eigenbasis.hpp: the low-frequency eigenpairs ("eigenfields") of L x = lambda M x
// (paper Sec. 4.1).
//
// Full mode computes indices 0 .. k-1: shift-invert Lanczos (Spectra SymGEigsShiftSolver)
// over sparse LDLT factorizations of L - sigma M, the first sigma slightly below 0, so the
// constant vector (lambda = 0) comes first and every eigenvalue is transformed to a well
// separated 1 / (lambda - sigma); k > 40 in spectrum slices that meet at inertia-checked gaps.
// With two threads (EigenOptions::threads) k >= 20 splits at a shift whose inertia count
// proves the split, and the two halves are solved at once. Band mode computes a few eigenpairs
// around index j only: sigma is put at Weyl's estimate lambda_j ~ 4 pi j / area, the
// eigenvalues below sigma are counted exactly by the inertia of the LDLT factor (Sylvester's
// law), and sigma moves until index j is inside the computed window; the result is labelled
// with true spectrum indices, proven by a second count (with two threads, taken on a helper
// thread during the first window). The callback is only ever called on the calling thread.
// Small problems (n <= 600) use a dense generalized solver instead.
//
// Eigenvectors are M-orthonormal (x_i^T M x_j = delta_ij); each carries its residual
//   r_i = || L x_i - lambda_i M x_i ||_2 / (||L||_1 ||x_i||_2)   (scale invariant).
// Errors: k < 1 or k >= n (InvalidArgument), a disconnected operator (Unsupported, naming the
// components' sizes), a failed factorization or no convergence (NumericalFailure),
// cancellation by the progress callback (Cancelled). Never a partial result.
// Cost: a few factorizations (nnz fill ~ n log n for these meshes) + O(iterations * ncv * n).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>

#include "eigenquad/operators.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

struct SolverProgress {
  const char* phase;  // "factorization", "iterations", "residuals"
  long operations;    // triangular solves so far (iterations phase)
  double seconds;     // since the solve started
};

// Return false to cancel; the solve then ends with ErrorCode::Cancelled.
using ProgressCallback = std::function<bool(const SolverProgress&)>;

// EigenOptions::threads lies in 0 .. kMaxSolverThreads (the CLI's and the bindings' --threads too).
constexpr int kMaxSolverThreads = 2;

struct EigenOptions {
  int k = 20;               // full mode: eigenpairs 0 .. k-1
  int band = -1;            // >= 0: band mode around this index (k is then ignored)
  int bandWidth = 8;        // band mode: at least this many eigenpairs per window (grown to reach
                            // the index the shift's inertia points to, and for clusters)
  double tolerance = 1e-10; // Spectra's relative tolerance on Ritz values
  int maxIterations = 1000; // Lanczos restarts
  int ncv = 0;              // Krylov subspace size; 0: automatic (see eigenbasis.cpp)
  int extra = -1;           // full mode: pairs computed beyond each window to find a gap; -1: automatic
  int sliceWidth = 0;       // full mode: eigenpairs per spectrum slice; 0: automatic
  int threads = 0;          // 1 or 2 solver threads (full mode with k >= 20 splits the spectrum in
                            // two; band mode factors its check shift during the first window);
                            // 0: 2 where the machine has two cores and the build has threads
                            // (not the WebAssembly build without them); at most kMaxSolverThreads
  bool compactFactor = true;  // factor and solve by our compact LDLT (up to 65536 vertices): the
                             // bits of Eigen's SimplicialLDLT, factorization ~1.7x and solves
                             // ~1.4x faster; off: SimplicialLDLT itself (for comparisons)
  ProgressCallback progress;
};

struct EigenTimings {
  double factorization = 0;  // seconds, all factorizations (summed over solver threads)
  double iterations = 0;     // Lanczos (or dense solve; summed over solver threads)
  double residuals = 0;
  double total = 0;         // wall clock
};

struct Eigenbasis {
  Eigen::VectorXd values;     // ascending
  Eigen::MatrixXd vectors;    // #V by values.size(), M-orthonormal columns
  Eigen::VectorXd residuals;  // per pair, see above
  int firstIndex = 0;         // spectrum index of column 0 (0 in full mode)
  double maxResidual = 0;
  double shift = 0;           // the (last) sigma used
  int factorizations = 0;
  long iterations = 0;        // Lanczos restarts (sum over windows)
  long operations = 0;        // triangular solves (sum over windows)
  int ncv = 0;                // Krylov subspace size (last window)
  int retries = 0;            // windows solved again after a failed inertia check
  int repairs = 0;            // deflated solves that found copies a window had missed
  bool dense = false;         // solved by the dense path
  int threads = 1;            // solver threads that ran
  bool compactFactor = false;  // factored by the compact LDLT (EigenOptions::compactFactor)
  EigenTimings timings;

  int count() const { return static_cast<int>(values.size()); }
  // Column of spectrum index j, or -1 if j is not in this basis.
  int column(int j) const { return j >= firstIndex && j < firstIndex + count() ? j - firstIndex : -1; }
};

Result<Eigenbasis> computeEigenbasis(const Operators& op, const EigenOptions& options);

// Weyl's law for a surface: lambda_j ~ 4 pi j / area.
inline double weylEstimate(int j, double area) { return 4.0 * 3.14159265358979323846 * j / area; }

}  // namespace eigenquad

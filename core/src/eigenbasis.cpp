// The Eigen/Spectra templates of the project live in this one translation unit: under em++
// it is the slow file to compile (see shared/TOOLCHAIN.md), so nothing else includes them.
#include "eigenquad/eigenbasis.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <Spectra/SymGEigsShiftSolver.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <system_error>
#include <thread>
#include <vector>

#include "detail/basis_sweep.hpp"
#include "detail/compact_ldlt.hpp"
#include "detail/parallel.hpp"
#include "detail/union_find.hpp"

namespace eigenquad {
namespace {

using Clock = std::chrono::steady_clock;
using SpMat = Eigen::SparseMatrix<double>;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Thrown inside the Spectra iteration when the callback cancels; caught in computeEigenbasis
// and never seen by callers.
struct CancelSignal {};

// (L - sigma M)^{-1} x by a sparse LDLT, factored by us (Spectra's set_shift is a no-op), with
// the pattern analysed once so a moved shift costs one numeric factorization. Up to 65536
// vertices (and unless EigenOptions::compactFactor is off) by detail::CompactLdlt, which gives
// the bits of Eigen's SimplicialLDLT in ~60 % of its factorization time and ~70 % of its solve
// time; above, by SimplicialLDLT itself.
class ShiftInvertLdlt {
 public:
  using Scalar = double;

  ShiftInvertLdlt(const SpMat& L, const Eigen::VectorXd& mass, bool compactFactor, const ProgressCallback& progress,
                  Clock::time_point start)
      : L_(L), mass_(mass), progress_(progress), start_(start), compactFactor_(compactFactor) {}

  Status factor(double sigma) {
    factored_ = false;
    SpMat A = L_;
    for (Eigen::Index i = 0; i < A.rows(); ++i) A.coeffRef(i, i) -= sigma * mass_[i];
    analyse(A);
    const bool ok = compact_.analysed() ? compact_.factorize(A) : (ldlt_.factorize(A), ldlt_.info() == Eigen::Success);
    if (!ok)
      return Status{ErrorCode::NumericalFailure, "the sparse LDLT factorization of L - sigma M failed (sigma = " + std::to_string(sigma) + ")"};
    const Eigen::VectorXd D = compact_.analysed() ? Eigen::Map<const Eigen::VectorXd>(compact_.vectorD().data(), rows()).eval()
                                                  : ldlt_.vectorD();  // (SimplicialLDLT returns a copy)
    if (!D.allFinite()) return Status{ErrorCode::NumericalFailure, "the LDLT factor of L - sigma M has non-finite pivots"};
    negatives_ = 0;
    double maxAbs = D.cwiseAbs().maxCoeff();
    for (Eigen::Index i = 0; i < D.size(); ++i) {
      if (D[i] < 0) ++negatives_;
      if (std::abs(D[i]) <= 1e-15 * maxAbs) return Status{ErrorCode::NumericalFailure, "L - sigma M is singular at this shift"};
    }
    sigma_ = sigma;
    factored_ = true;
    return Status::success();
  }
  bool factoredAt(double sigma) const { return factored_ && sigma == sigma_; }
  // The ordering and symbolic analysis (L's pattern, the diagonal included, is that of any
  // L - sigma M), ahead of the first factorization.
  void prepare() { analyse(L_); }

  Eigen::Index rows() const { return L_.rows(); }
  Eigen::Index cols() const { return L_.cols(); }
  void set_shift(const Scalar&) {}  // factor() already did it

  // Deflation: with X (M-orthonormal eigenvectors) set, the operator becomes
  // (I - X X^T M) (L - sigma M)^{-1}, which maps X to 0 and leaves the rest of the spectrum
  // alone, so a Lanczos run finds the copies of a multiple eigenvalue that an earlier run missed.
  void setDeflation(const Eigen::MatrixXd* X) { deflate_ = X; }

  void perform_op(const Scalar* x_in, Scalar* y_out) const {
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    if (compact_.analysed())
      compact_.solve(x_in, y_out);
    else
      y = ldlt_.solve(Eigen::Map<const Eigen::VectorXd>(x_in, rows()));
    if (deflate_) y.noalias() -= *deflate_ * (deflate_->transpose() * mass_.cwiseProduct(y));
    ++operations_;
    if (progress_ && operations_ % 8 == 0 && !progress_({"iterations", operations_, since(start_)})) throw CancelSignal{};
  }

  bool compact() const { return compact_.analysed(); }
  long negatives() const { return negatives_; }  // eigenvalues below sigma (Sylvester's law of inertia)
  long operations() const { return operations_; }
  double sigma() const { return sigma_; }

 private:
  void analyse(const SpMat& A) {
    if (analysed_) return;
    if (!compactFactor_ || !compact_.analyse(A)) ldlt_.analyzePattern(A);
    analysed_ = true;
  }

  const SpMat& L_;
  const Eigen::VectorXd& mass_;
  const ProgressCallback& progress_;
  Clock::time_point start_;
  detail::CompactLdlt compact_;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_;
  bool compactFactor_;
  bool analysed_ = false;
  bool factored_ = false;
  long negatives_ = 0;
  double sigma_ = 0;
  mutable long operations_ = 0;
  const Eigen::MatrixXd* deflate_ = nullptr;
};

// y = M x for the lumped (diagonal) mass matrix.
class DiagonalProduct {
 public:
  using Scalar = double;
  explicit DiagonalProduct(const Eigen::VectorXd& d) : d_(d) {}
  Eigen::Index rows() const { return d_.size(); }
  Eigen::Index cols() const { return d_.size(); }
  void perform_op(const Scalar* x_in, Scalar* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd>(y_out, rows()) = d_.cwiseProduct(x);
  }

  const Eigen::VectorXd& diagonal() const { return d_; }

 private:
  const Eigen::VectorXd& d_;
};

using ShiftInvertMode = Spectra::SymGEigsShiftInvertOp<ShiftInvertLdlt, DiagonalProduct>;

}  // namespace
}  // namespace eigenquad

// Our Lanczos step for Spectra's shift-invert solver on (L, M). Spectra's Lanczos keeps the
// residual f orthogonal to the Krylov basis V to machine precision: after each step it checks
// max |V' M f| <= eps ||f||_M and corrects f -= V (V' M f) until that holds (at most 5 times),
// each correction one pass over V for the subtraction and one for the check that follows it;
// 1.3-1.85 corrections per step measured on our meshes, 3.6-4.7 passes over a basis of n x ncv
// doubles (fandisk x1: 16 MB) per step, through Eigen's matrix-vector kernels (SSE2 in a
// portable build). Here a correction and its check are one pass (detail::SweepKernels::correct:
// each block of rows of V is subtracted and then, still in cache, multiplied for the check), and
// the restart's V Q reads each block of V once (::combine) instead of once per new column; the
// passes are our own loops with a fixed order of sums, compiled for AVX2 as well where the CPU
// has it (basis_sweep.hpp). The test, the number of corrections, the restarts and H are
// Spectra's; only the order of the sums differs, so results agree with Spectra's own Lanczos to
// rounding, not in every bit. One thread, fandisk x1, k = 60: Lanczos 0.62 -> 0.48 s. The two
// specializations are for these types only; other uses of Spectra keep its own.
namespace Spectra {

template <>
class ArnoldiOp<double, eigenquad::ShiftInvertMode, eigenquad::DiagonalProduct> {
 public:
  ArnoldiOp(const eigenquad::ShiftInvertMode& op, const eigenquad::DiagonalProduct& bop)
      : op_(op), bop_(bop), cache_(op.rows()) {}
  ArnoldiOp(ArnoldiOp&& other) noexcept : op_(other.op_), bop_(other.bop_) { cache_.swap(other.cache_); }

  Eigen::Index rows() const { return op_.rows(); }
  const Eigen::VectorXd& mass() const { return bop_.diagonal(); }

  template <typename Arg1, typename Arg2>
  double inner_product(const Arg1& x, const Arg2& y) const {
    bop_.perform_op(y.data(), cache_.data());
    return x.dot(cache_);
  }
  template <typename Arg1, typename Arg2>
  void trans_product(const Arg1& x, const Arg2& y, Eigen::Ref<Eigen::VectorXd> res) const {
    bop_.perform_op(y.data(), cache_.data());
    res.noalias() = x.transpose() * cache_;
  }
  template <typename Arg>
  double norm(const Arg& x) const {
    return std::sqrt(inner_product<Arg, Arg>(x, x));
  }
  void perform_op(const double* x_in, double* y_out) const { op_.perform_op(x_in, y_out); }

 private:
  const eigenquad::ShiftInvertMode& op_;
  const eigenquad::DiagonalProduct& bop_;
  mutable Eigen::VectorXd cache_;
};

template <>
class Lanczos<double, ArnoldiOp<double, eigenquad::ShiftInvertMode, eigenquad::DiagonalProduct>>
    : public Arnoldi<double, ArnoldiOp<double, eigenquad::ShiftInvertMode, eigenquad::DiagonalProduct>> {
  using Op = ArnoldiOp<double, eigenquad::ShiftInvertMode, eigenquad::DiagonalProduct>;
  using Base = Arnoldi<double, Op>;
  using Index = Eigen::Index;
  using Base::m_beta;
  using Base::m_eps;
  using Base::m_fac_f;
  using Base::m_fac_H;
  using Base::m_fac_V;
  using Base::m_k;
  using Base::m_m;
  using Base::m_n;
  using Base::m_near_0;
  using Base::m_op;

 public:
  template <typename T>
  Lanczos(T&& op, Index m) : Base(std::forward<T>(op), m) {}

  // Extends the factorization A V = V H + f e' from from_k to to_m columns.
  void factorize_from(Index from_k, Index to_m, Index& op_counter) override {
    if (to_m <= from_k) return;
    if (from_k > m_k)
      throw std::invalid_argument("Lanczos: from_k (= " + std::to_string(from_k) + ") is larger than the current subspace dimension (= " +
                                  std::to_string(m_k) + ")");
    const double betaFloor = m_eps * std::sqrt(static_cast<double>(m_n));
    const eigenquad::detail::SweepKernels& sweep = eigenquad::detail::sweepKernels();
    Eigen::VectorXd w(m_n), mf(m_n), h(to_m), next(to_m);
    m_fac_H.rightCols(m_m - from_k).setZero();
    m_fac_H.block(from_k, 0, m_m - from_k, from_k).setZero();
    for (Index i = from_k; i < to_m; ++i) {
      // f = 0 (V spans an invariant subspace): continue from a new vector orthogonal to V.
      bool restart = false;
      if (m_beta < m_near_0) {
        Eigen::Map<const Eigen::MatrixXd> V(m_fac_V.data(), m_n, i);
        this->expand_basis(V, 2 * i, m_fac_f, m_beta, op_counter);
        restart = true;
      }
      Eigen::Map<Eigen::VectorXd> v(&m_fac_V(0, i), m_n);
      v.noalias() = m_fac_f / m_beta;
      m_fac_H(i, i - 1) = restart ? 0.0 : m_beta;
      m_fac_H(i - 1, i) = m_fac_H(i, i - 1);
      m_op.perform_op(v.data(), w.data());
      ++op_counter;
      // The three-term recurrence: f = A v - beta v_{i-1} - alpha v.
      if (!restart) w.noalias() -= m_fac_H(i, i - 1) * m_fac_V.col(i - 1);
      m_fac_H(i, i) = m_op.inner_product(v, w);
      m_fac_f.noalias() = w - m_fac_H(i, i) * v;
      m_beta = m_op.norm(m_fac_f);
      // Full re-orthogonalization against the i + 1 columns, to machine precision.
      const Index cols = i + 1;
      const Eigen::VectorXd& mass = m_op.mass();
      mf.noalias() = mass.cwiseProduct(m_fac_f);
      sweep.dots(m_fac_V.data(), m_n, m_n, cols, mf.data(), h.data());
      double error = h.head(cols).cwiseAbs().maxCoeff();
      for (int count = 0; count < 5 && error > m_eps * m_beta; ++count) {
        // f is rounding noise (beta ~ 0): zero, so the next step restarts.
        if (m_beta < betaFloor) {
          m_fac_f.setZero();
          m_beta = 0;
          break;
        }
        m_beta = std::sqrt(sweep.correct(m_fac_V.data(), m_n, m_n, cols, h.data(), mass.data(), m_fac_f.data(), next.data()));
        m_fac_H(i - 1, i) += h[i - 1];
        m_fac_H(i, i - 1) = m_fac_H(i - 1, i);
        m_fac_H(i, i) += h[i];
        h.swap(next);
        error = h.head(cols).cwiseAbs().maxCoeff();
      }
    }
    m_k = to_m;
  }

  // H -> Q' H Q for Q from a tridiagonal QR decomposition (an implicit restart's shift).
  void compress_H(const TridiagQR<double>& decomp) {
    decomp.matrix_QtHQ(m_fac_H);
    --m_k;
  }

  // The restart's new basis V Q (the first k + 1 columns) and residual, after the k shifts
  // compress_H applied: Q's column i < k has nonzeros in rows < m - k + i + 1 only (Spectra's
  // own compress_V makes a GEMV per column and an n x (k + 1) copy; detail::SweepKernels::combine
  // reads each block of V once and works in place).
  void compress_V(const Eigen::MatrixXd& Q) {
    std::vector<std::ptrdiff_t> used(static_cast<std::size_t>(m_k + 1));
    for (Index i = 0; i < m_k; ++i) used[static_cast<std::size_t>(i)] = m_m - m_k + i + 1;
    used[static_cast<std::size_t>(m_k)] = m_m;
    eigenquad::detail::sweepKernels().combine(m_fac_V.data(), m_n, m_n, Q.data(), Q.rows(), used.data(), m_k + 1);
    Eigen::VectorXd fk = m_fac_f * Q(m_m - 1, m_k - 1) + m_fac_V.col(m_k) * m_fac_H(m_k, m_k - 1);
    m_fac_f.swap(fk);
    m_beta = m_op.norm(m_fac_f);
  }
};

}  // namespace Spectra

namespace eigenquad {
namespace {

// One counted factorization at sigma: `progress` (null on a worker thread) may cancel first; an
// exactly singular shift is nudged once. Adds the time to `seconds` and 1 to `factorizations`.
Status factorCounted(ShiftInvertLdlt& op, double sigma, double scale, const ProgressCallback* progress, Clock::time_point start,
                     double& seconds, int& factorizations) {
  if (progress && *progress && !(*progress)({"factorization", op.operations(), since(start)}))
    return Status{ErrorCode::Cancelled, "cancelled"};
  const auto t0 = Clock::now();
  Status st = op.factor(sigma);
  if (!st) st = op.factor(sigma + 1e-7 * scale);
  seconds += since(t0);
  ++factorizations;
  return st;
}

Error outOfMemory() { return Error{ErrorCode::TooLarge, "out of memory in the eigensolver"}; }

// A std::promise whose value is sent at most once: by the code that knows it, or by the join
// guard when an early exit leaves the waiting thread without it.
template <class T>
class SendOnce {
 public:
  std::future<T> future() { return promise_.get_future(); }
  void send(T value) {
    if (!sent_) promise_.set_value(std::move(value));
    sent_ = true;
  }
  bool sent() const { return sent_; }

 private:
  std::promise<T> promise_;
  bool sent_ = false;
};

// Component sizes of the graph of L's off-diagonal entries.
std::vector<std::size_t> componentSizes(const SpMat& L) {
  detail::UnionFind uf(static_cast<std::size_t>(L.rows()));
  for (Eigen::Index c = 0; c < L.outerSize(); ++c)
    for (SpMat::InnerIterator it(L, c); it; ++it)
      if (it.row() != it.col()) uf.unite(static_cast<std::size_t>(it.row()), static_cast<std::size_t>(c));
  std::vector<std::size_t> sizeOfRoot(static_cast<std::size_t>(L.rows()), 0);
  for (Eigen::Index i = 0; i < L.rows(); ++i) ++sizeOfRoot[uf.find(static_cast<std::size_t>(i))];
  std::vector<std::size_t> sizes;
  for (std::size_t s : sizeOfRoot)
    if (s > 0) sizes.push_back(s);
  return sizes;
}

struct Window {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  long iterations = 0;
  int ncv = 0;
};

// The nev eigenpairs nearest the current factorization's shift, ascending.
Result<Window> lanczosWindow(ShiftInvertLdlt& op, DiagonalProduct& bop, int nev, unsigned seed, const EigenOptions& o,
                             int minExtra = 20) {
  const auto n = static_cast<int>(op.rows());
  Window w;
  w.ncv = o.ncv > nev ? std::min(n, o.ncv) : std::min(n, std::max(2 * nev + 1, nev + minExtra));
  Spectra::SymGEigsShiftSolver<ShiftInvertLdlt, DiagonalProduct, Spectra::GEigsMode::ShiftInvert> solver(op, bop, nev, w.ncv,
                                                                                                         op.sigma());
  // A seeded pseudo-random start (deterministic; a retry uses another seed).
  Eigen::VectorXd start(n);
  std::uint64_t state = 0x9E3779B97F4A7C15ull * (seed + 1);
  for (int i = 0; i < n; ++i) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    start[i] = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  }
  solver.init(start.data());
  solver.compute(Spectra::SortRule::LargestMagn, o.maxIterations, o.tolerance, Spectra::SortRule::SmallestAlge);
  if (solver.info() != Spectra::CompInfo::Successful)
    return Error{ErrorCode::NumericalFailure, "the Lanczos iteration did not converge in " + std::to_string(o.maxIterations) +
                                                  " restarts (k = " + std::to_string(nev) + ", tolerance " + std::to_string(o.tolerance) + ")"};
  w.values = solver.eigenvalues();
  w.vectors = solver.eigenvectors();
  w.iterations = solver.num_iterations();
  // SmallestAlge already gives ascending order; keep it explicit in case of ties (a copy of the
  // n x nev vectors only then: fresh memory costs page faults, ~10 % of a solve's time).
  std::vector<int> order(w.values.size());
  for (int i = 0; i < w.values.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return w.values[a] < w.values[b]; });
  if (std::is_sorted(order.begin(), order.end())) return w;
  Window sorted = w;
  for (int i = 0; i < static_cast<int>(order.size()); ++i) {
    sorted.values[i] = w.values[order[i]];
    sorted.vectors.col(i) = w.vectors.col(order[i]);
  }
  return sorted;
}

void computeResiduals(const Operators& op, Eigenbasis& b) {
  const Eigen::Index n = op.L.rows();
  double normL = 0;
  for (Eigen::Index c = 0; c < op.L.outerSize(); ++c) {
    double s = 0;
    for (SpMat::InnerIterator it(op.L, c); it; ++it) s += std::abs(it.value());
    normL = std::max(normL, s);
  }
  normL = std::max(normL, 1e-300);
  b.residuals.resize(b.count());
  b.maxResidual = 0;
  for (int i = 0; i < b.count(); ++i) {
    const Eigen::VectorXd x = b.vectors.col(i);
    const Eigen::VectorXd r = op.L * x - b.values[i] * op.mass.cwiseProduct(x);
    b.residuals[i] = r.norm() / (normL * std::max(x.norm(), 1e-300));
    b.maxResidual = std::max(b.maxResidual, b.residuals[i]);
  }
  (void)n;
}

// Signs fixed so results are deterministic: the entry of largest magnitude is positive.
void normalizeSigns(Eigenbasis& b) {
  for (int i = 0; i < b.count(); ++i) {
    Eigen::Index at = 0;
    b.vectors.col(i).cwiseAbs().maxCoeff(&at);
    if (b.vectors(at, i) < 0) b.vectors.col(i) *= -1.0;
  }
}

Result<Eigenbasis> solveDense(const Operators& op, int first, int count) {
  const Eigen::MatrixXd A = Eigen::MatrixXd(op.L);
  const Eigen::MatrixXd B = op.mass.asDiagonal();
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(A, B);
  if (es.info() != Eigen::Success) return Error{ErrorCode::NumericalFailure, "the dense generalized eigensolver failed"};
  Eigenbasis b;
  b.dense = true;
  b.firstIndex = first;
  b.values = es.eigenvalues().segment(first, count);
  b.vectors = es.eigenvectors().middleCols(first, count);
  return b;
}

constexpr int kDenseLimit = 600;
// Full mode solves k <= kSliceMin in one window, larger k in windows of kSliceWidth.
constexpr int kSliceMin = 40;
constexpr int kSliceWidth = 30;
// A slice's shift sits this fraction of its width above the boundary (0.4 was tried: shorter
// slices, more of them, slower on bunny00).
constexpr double kSliceCentre = 0.5;
// With two solver threads full mode splits k >= kSplitMin in two halves. k = 20 / 30 / 60 on
// bunny00 (2026-12-21, two cores): 0.43 -> 0.34 s, 0.61 -> 0.43 s, 1.45 -> 0.86 s; below 20
// the two more factorizations a split costs outweigh the shorter Lanczos runs.
constexpr int kSplitMin = 20;
// Band mode's Krylov space: max(2 nev + 1, nev + kBandMinExtra) vectors (full mode: nev + 20).
// Band 30/60/100 on five meshes of 26k-46k vertices (eq_bench_eigs, 2026-12-21): a window of 8
// with 12 extra takes 656 solves and the minimum 30 factorizations in all; windows of 4-6 more
// factorizations (they miss the index more often), 10-12 more solves; the fixed window of 12
// with 20 extra used before took 809 solves and 31 factorizations.
constexpr int kBandMinExtra = 12;

// Index of the last value of the cluster that contains v[i] (relative gap below 1e-8).
int clusterEnd(const Eigen::VectorXd& v, int i) {
  while (i + 1 < v.size() && v[i + 1] - v[i] <= 1e-8 * std::max(std::abs(v[i]), std::abs(v[i + 1]))) ++i;
  return i;
}
int clusterStart(const Eigen::VectorXd& v, int i) {
  while (i > 0 && v[i] - v[i - 1] <= 1e-8 * std::max(std::abs(v[i]), std::abs(v[i - 1]))) --i;
  return i;
}

// Runs `join` once: explicitly, or at the latest when the scope is left (an error's return, an
// exception), so no joinable std::thread is ever destroyed.
class JoinOnExit {
 public:
  explicit JoinOnExit(std::function<void()> join) : join_(std::move(join)) {}
  JoinOnExit(const JoinOnExit&) = delete;
  JoinOnExit& operator=(const JoinOnExit&) = delete;
  ~JoinOnExit() { join(); }
  void join() {
    if (join_) join_();
    join_ = nullptr;
  }

 private:
  std::function<void()> join_;
};

// Solver threads full mode uses: the request, or 2 where the machine has two cores; 1 in a
// WebAssembly build without pthreads (std::thread would fail there).
int solverThreads(int requested) {
#if defined(__EMSCRIPTEN__) && !defined(__EMSCRIPTEN_PTHREADS__)
  (void)requested;
  return 1;
#else
  return requested > 0 ? requested : detail::stageThreads();
#endif
}

// The work and counters of one run of spectrum slices (one thread's share of full mode).
struct SliceStats {
  int factorizations = 0;
  long iterations = 0;
  int retries = 0;
  int repairs = 0;
  int ncv = 0;
  double factorSeconds = 0;
  double iterationSeconds = 0;
};

// Eigenpairs `begin` .. `end` - 1 of full mode. The inertia count at `boundary` is `begin`
// (boundary = -inf when begin = 0); a finite `top` is a shift whose count is already known to
// be `end`, which then proves the last window without a check of its own.
struct SliceRange {
  int begin = 0;
  int end = 0;
  double boundary = -std::numeric_limits<double>::infinity();
  double top = std::numeric_limits<double>::infinity();
  double spacing = 0;  // first estimate of the mean eigenvalue gap
  unsigned seed = 0;
};

struct SliceSettings {
  int width = 0;       // eigenpairs per slice
  int baseMargin = 0;  // pairs computed beyond a window to find a gap after it
  double scale = 0;    // a typical eigenvalue magnitude
};

struct SliceResult {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  SliceStats stats;
};

// Spectrum slicing: windows of about `width` eigenpairs, each a shift-invert solve centred on
// the eigenvalues it is to find, so the Krylov space stays small (the orthogonalization cost
// grows with its square). Consecutive windows meet at a boundary in a gap of the spectrum whose
// inertia count proves nothing in between was missed, so the indices are exact. `progress`
// (may be null: a worker thread) is told of each factorization.
Result<SliceResult> solveSliceRange(ShiftInvertLdlt& shiftOp, DiagonalProduct& massOp, const EigenOptions& o, const SliceSettings& set,
                                    const SliceRange& range, const ProgressCallback* progress, Clock::time_point start) {
  const auto n = static_cast<int>(shiftOp.rows());
  const int width = set.width;
  const double scale = set.scale;
  SliceResult out;
  SliceStats& st = out.stats;
  auto factorAt = [&](double sigma) -> Status {
    if (shiftOp.factoredAt(sigma)) return Status::success();  // already (the worker's first shift)
    return factorCounted(shiftOp, sigma, scale, progress, start, st.factorSeconds, st.factorizations);
  };
  const int count = range.end - range.begin;
  out.values.resize(count);
  out.vectors.resize(n, count);
  double spacing = range.spacing;  // mean eigenvalue gap, refined per window
  int found = range.begin;
  double boundary = range.boundary;
  int margin = set.baseMargin;
  unsigned seed = range.seed;
  int windowRetries = 0;
  while (found < range.end) {  // every accepted window adds at least one pair
    if (windowRetries > 10)
      return Error{ErrorCode::NumericalFailure, "the eigensolver kept missing eigenvalues below index " + std::to_string(range.end) +
                                                    " (checked by the inertia of L - sigma M)"};
    // A window stops early at a cluster end; when what is left after it would be a
    // short window (less than half a slice: two more factorizations and a Lanczos run
    // for a few pairs), this window takes all that is left instead.
    const int want = range.end - found <= width + width / 2 ? range.end - found : width;
    // The last window gets twice the margin: its shift is placed by the mean spacing
    // of the windows before, and where the spectrum thins out (cow, genus-3 slab) it
    // otherwise sees too few values above the boundary and leaves a window of 1-2 pairs
    // (a window proven by a known count at `top` needs no gap after it).
    const bool lastWindow = want == range.end - found && found > 0 && !std::isfinite(range.top);
    const int nev = std::min(n - 1, want + (lastWindow ? 2 * margin : margin));
    // Centred on the `want` values to find; a retry widens the window around the same
    // centre, so it reaches further down towards the boundary.
    const double sigma = found == 0 ? -1e-8 * scale : boundary + kSliceCentre * want * spacing;
    if (auto fs = factorAt(sigma); !fs) return fs.error();
    const long belowSigma = shiftOp.negatives();
    const auto t0 = Clock::now();
    auto w = lanczosWindow(shiftOp, massOp, nev, seed, o);
    st.iterationSeconds += since(t0);
    if (!w) return w.error();
    st.iterations += w->iterations;
    st.ncv = w->ncv;
    Eigen::VectorXd v = std::move(w->values);
    Eigen::MatrixXd X = std::move(w->vectors);
    auto retry = [&] {
      margin = std::min(2 * margin, n);
      ++seed;
      ++st.retries;
      ++windowRetries;
    };
    // Checks the window; on success sets first/last/nextBoundary. `missing` > 0 means the
    // inertia counts that many eigenvalues the window lacks inside its range.
    int first = 0, last = 0;
    long missing = 0;
    double nextBoundary = std::numeric_limits<double>::infinity();
    enum class Verdict { Ok, Missing, Widen };
    auto evaluate = [&]() -> Result<Verdict> {
      missing = 0;
      // Values below the boundary belong to earlier windows; every eigenvalue between
      // the boundary and sigma must be in this window.
      first = 0;
      while (first < v.size() && v[first] < boundary) ++first;
      long computedBelow = 0;
      for (int i = first; i < v.size(); ++i)
        if (v[i] < sigma) ++computedBelow;
      if (computedBelow < belowSigma - found && first > 0) {
        missing = belowSigma - found - computedBelow;  // copies between boundary and sigma
        return Verdict::Missing;
      }
      if (computedBelow != belowSigma - found) return Verdict::Widen;  // the window stops short of the boundary
      if (first >= v.size()) return Verdict::Widen;
      // A value so near `top` that its side is in doubt: prove by a gap instead.
      bool topProves = std::isfinite(range.top);
      for (int i = first; i < v.size() && topProves; ++i)
        if (std::abs(v[i] - range.top) <= 1e-9 * std::abs(range.top)) topProves = false;
      if (topProves) {
        // The count at `top` is known: the window is proven when it holds exactly that many
        // values below `top` (more would be a spurious copy: solve again).
        int below = 0;
        for (int i = first; i < v.size(); ++i)
          if (v[i] < range.top) ++below;
        if (below > range.end - found) return Verdict::Widen;
        if (below == range.end - found) {
          last = first + below - 1;
          nextBoundary = range.top;
          return Verdict::Ok;
        }
      }
      // Take up to `want` values from `first`, ending at a cluster end with a gap after
      // it inside the window (a short window is taken as it is; the next one continues
      // from its boundary).
      const int topIndex = static_cast<int>(v.size()) - 1;
      last = std::min(first + want - 1, topIndex);
      if (clusterEnd(v, last) != last && clusterEnd(v, last) < topIndex) {
        // The cluster at `last` ends inside the window, with a gap after it: take it
        // whole (a few more than `want`; cutting it instead left the last window of
        // k = 60 on the symmetric torus a single pair, two factorizations for one value).
        last = clusterEnd(v, last);
      } else if (clusterEnd(v, last) != last || (last == topIndex && nev < n - 1)) {
        // Prefer an earlier cluster end with a gap after it; if the candidates are all
        // one cluster, take the whole cluster (more than `want`).
        int back = std::min(last, topIndex - 1);
        while (back >= first && clusterEnd(v, back) != back) --back;
        last = back >= first ? back : clusterEnd(v, first);
      }
      if (last == topIndex && nev < n - 1) return Verdict::Widen;  // a cluster reaches the edge
      nextBoundary = std::numeric_limits<double>::infinity();
      if (last + 1 < v.size()) {
        nextBoundary = 0.5 * (v[last] + v[last + 1]);
        if (auto fs = factorAt(nextBoundary); !fs) return fs.error();
        missing = shiftOp.negatives() - (found + (last - first + 1));
        if (missing != 0) return missing > 0 ? Verdict::Missing : Verdict::Widen;
      }
      return Verdict::Ok;
    };
    auto verdict = evaluate();
    if (!verdict) return verdict.error();
    // Missing copies of multiple eigenvalues: find them with the window deflated, at the
    // same shift, instead of solving a wider window from scratch.
    for (int repair = 0; repair < 3 && *verdict == Verdict::Missing && X.cols() + missing + 2 < n; ++repair) {
      if (auto fs = factorAt(sigma); !fs) return fs.error();
      shiftOp.setDeflation(&X);
      const auto t1 = Clock::now();
      auto extra = lanczosWindow(shiftOp, massOp, static_cast<int>(missing) + 2, seed + 101 + repair, o);
      shiftOp.setDeflation(nullptr);
      st.iterationSeconds += since(t1);
      if (!extra) return extra.error();
      st.iterations += extra->iterations;
      ++st.repairs;
      // Merge, keeping the ascending order.
      Eigen::VectorXd mv(v.size() + extra->values.size());
      Eigen::MatrixXd mx(n, X.cols() + extra->vectors.cols());
      std::vector<std::pair<double, int>> order;
      for (int i = 0; i < v.size(); ++i) order.push_back({v[i], i});
      for (int i = 0; i < extra->values.size(); ++i) order.push_back({extra->values[i], static_cast<int>(v.size()) + i});
      std::sort(order.begin(), order.end());
      for (std::size_t i = 0; i < order.size(); ++i) {
        mv[static_cast<Eigen::Index>(i)] = order[i].first;
        const int src = order[i].second;
        if (src < v.size())
          mx.col(static_cast<Eigen::Index>(i)) = X.col(src);
        else
          mx.col(static_cast<Eigen::Index>(i)) = extra->vectors.col(src - v.size());
      }
      v = std::move(mv);
      X = std::move(mx);
      verdict = evaluate();
      if (!verdict) return verdict.error();
    }
    if (*verdict != Verdict::Ok) {
      retry();
      continue;
    }
    const int take = std::min(last - first + 1, range.end - found);
    out.values.segment(found - range.begin, take) = v.segment(first, take);
    out.vectors.middleCols(found - range.begin, take) = X.middleCols(first, take);
    if (last > first) spacing = (v[last] - v[first]) / (last - first);
    found += take;
    boundary = nextBoundary;
    margin = set.baseMargin;
    windowRetries = 0;
  }
  return out;
}

}  // namespace

Result<Eigenbasis> computeEigenbasis(const Operators& op, const EigenOptions& o) {
  const auto start = Clock::now();
  const auto n = static_cast<int>(op.L.rows());
  if (n == 0) return Error{ErrorCode::Empty, "the operator is empty (no vertices)"};
  if (op.mass.size() != n || op.L.cols() != n) return Error{ErrorCode::InvalidArgument, "L and M have different sizes"};
  if (!(op.mass.array() > 0).all()) return Error{ErrorCode::NumericalFailure, "the mass matrix has a zero or negative entry"};
  const bool band = o.band >= 0;
  if (!band && o.k < 1) return Error{ErrorCode::InvalidArgument, "k must be at least 1, got " + std::to_string(o.k)};
  if (!band && o.k >= n)
    return Error{ErrorCode::InvalidArgument, "k = " + std::to_string(o.k) + " eigenpairs asked of a mesh with " + std::to_string(n) +
                                                 " vertices; k must be below the vertex count"};
  if (band && o.band >= n)
    return Error{ErrorCode::InvalidArgument, "eigenfield index " + std::to_string(o.band) + " does not exist: the mesh has " +
                                                 std::to_string(n) + " vertices (indices 0.." + std::to_string(n - 1) + ")"};
  if (band && o.bandWidth < 1) return Error{ErrorCode::InvalidArgument, "band width must be at least 1"};
  if (!(o.tolerance > 0) || o.maxIterations < 1) return Error{ErrorCode::InvalidArgument, "tolerance must be > 0 and iterations >= 1"};
  if (o.threads < 0 || o.threads > kMaxSolverThreads)
    return Error{ErrorCode::InvalidArgument, "solver threads must be 0 (automatic), 1 or " + std::to_string(kMaxSolverThreads) + ", got " +
                                                 std::to_string(o.threads)};

  const auto sizes = componentSizes(op.L);
  if (sizes.size() > 1) {
    std::ostringstream s;
    s << "the mesh has " << sizes.size() << " connected components (vertex counts:";
    for (std::size_t i = 0; i < sizes.size() && i < 8; ++i) s << " " << sizes[i];
    if (sizes.size() > 8) s << " ...";
    s << "); each component has its own zero eigenvalue, so solve them one at a time";
    return Error{ErrorCode::Unsupported, s.str()};
  }

  Eigenbasis b;
  if (n <= kDenseLimit) {
    const auto t0 = Clock::now();
    const int first = band ? std::max(0, o.band - o.bandWidth / 2) : 0;
    const int count = band ? std::min(o.bandWidth, n - first) : o.k;
    auto dense = solveDense(op, first, count);
    if (!dense) return dense.error();
    b = std::move(dense.value());
    b.timings.iterations = since(t0);
  } else {
    // Set when one solver thread fails, so the other stops at its next solve.
    std::atomic<bool> stop{false};
    const ProgressCallback mainProgress = [&](const SolverProgress& p) { return !stop.load() && (!o.progress || o.progress(p)); };
    const ProgressCallback workerProgress = [&](const SolverProgress&) { return !stop.load(); };
    ShiftInvertLdlt shiftOp(op.L, op.mass, o.compactFactor, mainProgress, start);
    DiagonalProduct massOp(op.mass);
    const double scale = op.L.diagonal().sum() / op.mass.sum();  // a typical eigenvalue magnitude
    auto factorAt = [&](double sigma) {
      return factorCounted(shiftOp, sigma, scale, &o.progress, start, b.timings.factorization, b.factorizations);
    };
    // Lanczos finds one vector per distinct eigenvalue in exact arithmetic, so copies of an
    // exactly multiple eigenvalue (symmetric meshes) can be missed. Every window is therefore
    // checked by Sylvester's law of inertia: the LDLT of L - s M at a shift s in a gap of the
    // computed values must count exactly the computed values below s. A failed check retries
    // with a wider window and another start vector.
    auto verifyBelow = [&](double s, long expected) -> Result<bool> {
      if (auto st = factorAt(s); !st) return st.error();
      return shiftOp.negatives() == expected;
    };
    try {
      if (!band) {
        // Equal slices of at most kSliceWidth (k = 60: two of 30; k = 100: four of 25).
        const int slices = o.k <= kSliceMin ? 1 : (o.k + kSliceWidth - 1) / kSliceWidth;
        SliceSettings set;
        set.width = o.sliceWidth > 0 ? o.sliceWidth : (o.k + slices - 1) / slices;
        set.baseMargin = o.extra >= 0 ? std::max(1, o.extra) : std::max(4, set.width / 6);  // tuned on bunny00, k = 60
        set.scale = scale;
        const double area = op.identityMass ? static_cast<double>(n) : op.mass.sum();
        b.values.resize(o.k);
        b.vectors.resize(n, o.k);
        auto keep = [&](const SliceResult& part, int at) {
          b.values.segment(at, part.values.size()) = part.values;
          b.vectors.middleCols(at, part.vectors.cols()) = part.vectors;
          b.factorizations += part.stats.factorizations;
          b.iterations += part.stats.iterations;
          b.retries += part.stats.retries;
          b.repairs += part.stats.repairs;
          b.ncv = std::max(b.ncv, part.stats.ncv);
          b.timings.factorization += part.stats.factorSeconds;
          b.timings.iterations += part.stats.iterationSeconds;
        };
        // With two threads the spectrum splits at a shift s, Weyl's estimate of lambda_{k/2}:
        // the inertia count c at s proves the split wherever s falls (no gap is needed), and the
        // two halves, indices 0 .. c-1 below s and c .. k-1 above, are independent solves with
        // a factorization each: a worker thread takes the lower, this thread the upper.
        int split = 0;
        if (solverThreads(o.threads) >= 2 && o.k >= kSplitMin) {
          ShiftInvertLdlt workerOp(op.L, op.mass, o.compactFactor, workerProgress, start);
          SendOnce<std::pair<int, double>> splitAt;  // (c, s); c = 0: no split, the worker stops
          auto splitKnown = splitAt.future();
          std::optional<Result<SliceResult>> low, high;
          // Exceptions other than a cancel or a failed allocation (Spectra's, a callback's) cross
          // back to this thread after the join, as they would leave a one-thread solve.
          std::exception_ptr workerThrew, mainThrew;
          auto guarded = [](auto&& solve) -> Result<SliceResult> {
            try {
              return solve();
            } catch (const CancelSignal&) {
              return Error{ErrorCode::Cancelled, "the eigensolve was cancelled"};
            } catch (const std::bad_alloc&) {
              return outOfMemory();
            }
          };
          const double lowShift = -1e-8 * scale;  // the lower half's first shift (as one thread's)
          std::thread worker;
          // Every way out of here joins the worker first, telling it "no split" if it still waits.
          JoinOnExit joinWorker{[&] {
            splitAt.send({0, 0.0});
            if (worker.joinable()) worker.join();
          }};
          try {
            worker = std::thread([&] {
              try {
                // Factored while the other thread factors at the split shift.
                const auto t0 = Clock::now();
                const bool pre = static_cast<bool>(workerOp.factor(lowShift));
                const double preSeconds = since(t0);
                const auto [c, s] = splitKnown.get();
                if (c == 0) return;  // no split: the other thread solves it all
                SliceRange lower;
                lower.end = c;
                lower.top = s;
                lower.spacing = s / c;  // mean gap of the values below s
                low = guarded([&] { return solveSliceRange(workerOp, massOp, o, set, lower, nullptr, start); });
                if (low->ok() && pre) {
                  ++low->value().stats.factorizations;
                  low->value().stats.factorSeconds += preSeconds;
                }
              } catch (...) {
                workerThrew = std::current_exception();
              }
              if (workerThrew || (low && !low->ok())) stop = true;  // the other half ends at its next solve
            });
          } catch (const std::system_error&) {
            // no thread to be had: one thread solves it all below
          }
          if (worker.joinable()) {
            Status splitStatus = Status::success();
            double s = weylEstimate(o.k / 2, area);
            try {
              splitStatus = factorAt(s);
            } catch (const std::bad_alloc&) {
              splitStatus = outOfMemory();
            }
            s = shiftOp.sigma();
            const long c = splitStatus ? shiftOp.negatives() : 0;
            // Weyl's estimate far off (a long thin shape), or no factorization at s: one thread.
            if (c >= 2 && c <= o.k - 2) split = static_cast<int>(c);
            splitAt.send({split, s});
            if (split > 0) {
              SliceRange upper;
              upper.begin = split;
              upper.end = o.k;
              upper.boundary = s;
              upper.spacing = s / split;
              upper.seed = 1;
              try {
                high = guarded([&] { return solveSliceRange(shiftOp, massOp, o, set, upper, &o.progress, start); });
              } catch (...) {
                mainThrew = std::current_exception();
              }
              if (mainThrew || !high->ok()) stop = true;  // the worker ends at its next solve
            }
            joinWorker.join();
            if (mainThrew) std::rethrow_exception(mainThrew);
            if (workerThrew) std::rethrow_exception(workerThrew);
            if (!splitStatus && (splitStatus.error().code == ErrorCode::Cancelled || splitStatus.error().code == ErrorCode::TooLarge))
              return splitStatus.error();
            if (split > 0) {
              // The first cause: a failed half stops the other with "cancelled".
              if (!low->ok() && (low->error().code != ErrorCode::Cancelled || high->ok())) return low->error();
              if (!high->ok()) return high->error();
              if (!low->ok()) return low->error();
              keep(**low, 0);
              keep(**high, split);
              b.operations += workerOp.operations();
              b.threads = 2;
            }
          }
        }
        if (split == 0) {
          SliceRange all;
          all.end = o.k;
          all.spacing = weylEstimate(1, area);
          auto part = solveSliceRange(shiftOp, massOp, o, set, all, &o.progress, start);
          if (!part) return part.error();
          keep(*part, 0);
        }
        b.firstIndex = 0;
      } else {
        const double area = op.identityMass ? static_cast<double>(n) : op.mass.sum();
        double sigma = o.band == 0 ? -1e-8 * scale : weylEstimate(o.band, area);
        int width = std::min(o.bandWidth, n - 1);
        bool found = false;
        unsigned seed = 0;
        int aims = 0;
        // lambda_j lies in (lower, upper), as the inertia counts at the shifts tried say; a new
        // shift outside is pulled inside (the midpoint once both are known), so the shifts
        // cannot cycle between two counts.
        double lower = -std::numeric_limits<double>::infinity(), upper = std::numeric_limits<double>::infinity();
        auto inBracket = [&](double s) {
          const bool closed = std::isfinite(lower) && std::isfinite(upper);
          // A step under a tenth of a known bracket (the window all within a cluster on the far
          // side of sigma, where its spacing and radius are ~0) bisects instead.
          if (s > lower && s < upper && !(closed && std::abs(s - sigma) < 0.1 * (upper - lower))) return s;
          if (closed) return 0.5 * (lower + upper);
          const double margin = 1e-3 * scale;
          return s <= lower ? lower + (lower - s) + margin : upper - (s - upper) - margin;
        };
        // With two threads a helper factors at a second shift tau on j's side while this thread
        // runs the first Lanczos window: the inertia counts at sigma and tau then prove the labels
        // of the values between them, instead of a check factorization after the window.
        std::optional<ShiftInvertLdlt> helperOp;
        SendOnce<double> tauAt;  // NaN: nothing to factor
        auto tauKnown = tauAt.future();
        double tauFactored = 0, helperSeconds = 0;
        long tauCount = -1;  // the inertia count at tau, once factored
        std::thread helper;
        if (solverThreads(o.threads) >= 2 && o.band > 0) {
          helperOp.emplace(op.L, op.mass, o.compactFactor, workerProgress, start);
          try {
            helper = std::thread([&] {
              try {
                helperOp->prepare();  // while this thread factors at sigma
                const double tau = tauKnown.get();
                if (std::isnan(tau)) return;
                const auto t0 = Clock::now();
                if (helperOp->factor(tau)) {
                  tauFactored = helperOp->sigma();
                  tauCount = helperOp->negatives();
                }
                helperSeconds = since(t0);
              } catch (const std::bad_alloc&) {
                // no speculation: the check factorization as with one thread
              }
            });
          } catch (const std::system_error&) {
            // no thread to be had: the check factorization as with one thread
          }
          if (helper.joinable()) b.threads = 2;
        }
        // Every way out of the loop (errors, a cancel's exception) joins the helper first.
        JoinOnExit joinHelper{[&] {
          tauAt.send(std::numeric_limits<double>::quiet_NaN());
          if (helper.joinable()) helper.join();
        }};
        for (int attempt = 0; attempt < 16 && !found; ++attempt) {
          // A window widened at the same shift reuses the factorization it already has.
          if (b.factorizations == 0 || shiftOp.sigma() != sigma) {
            if (auto st = factorAt(sigma); !st) return st.error();
            sigma = shiftOp.sigma();  // factorAt may have nudged a singular shift
          }
          const long below = shiftOp.negatives();
          if (o.band < below) upper = std::min(upper, sigma);
          else lower = std::max(lower, sigma);
          // The inertia tells how far lambda_j lies from sigma in index: `steps` eigenvalues.
          // Within two windows the window grows to reach it (a longer Lanczos run costs less
          // than another factorization); farther, sigma moves first, by the count (eigenvalues
          // grow about linearly with their index, Weyl's law).
          const long steps = o.band < below ? below - o.band : o.band - below + 1;
          if (steps > 2 * width && sigma > 0 && aims < 4) {
            ++aims;
            sigma = inBracket(sigma * (below > 0 ? (o.band + 0.5) / static_cast<double>(below) : 2.0));
            continue;
          }
          // At least 2 steps + 1, so a target next to sigma is in reach on either side.
          const long reach = std::min<long>(steps, 2 * width);
          // The helper's tau lies `reach` + 2 mean spacings (Weyl: sigma / below) from sigma on
          // j's side, so that lambda_j and a neighbour or two fall between. Bands 20, 30, .., 120
          // on the five benchmark meshes: 2 of 55 windows miss (the torus), none with 2 more
          // pairs in the window, but those cost 10 % more solves; 1.5 spacings miss 4, 3 miss 8.
          const bool speculate = helper.joinable() && !tauAt.sent() && sigma > 0 && below > 0;
          if (speculate) tauAt.send(sigma + (o.band < below ? -1.0 : 1.0) * static_cast<double>(reach + 2) * sigma / static_cast<double>(below));
          const int nev = static_cast<int>(std::min<long>(n - 1, std::max<long>(width + 2 * (reach - 1), 2 * reach + 1)));
          const auto t0 = Clock::now();
          auto w = lanczosWindow(shiftOp, massOp, nev, seed, o, kBandMinExtra);
          b.timings.iterations += since(t0);
          if (speculate) {
            helper.join();
            if (tauCount >= 0) {
              ++b.factorizations;
              b.timings.factorization += helperSeconds;
            }
          }
          if (!w) return w.error();
          b.iterations += w->iterations;
          b.ncv = w->ncv;
          const Eigen::VectorXd& v = w->values;
          long computedBelow = 0;
          for (int i = 0; i < v.size(); ++i)
            if (v[i] < sigma) ++computedBelow;
          if (speculate && tauCount >= 0) {
            // Proven when the window holds as many values between sigma and tau as the counts
            // say are there (and none so near tau that its side is in doubt), with j among them.
            const double tau = tauFactored;
            const bool up = tau > sigma;
            long inside = 0;
            int lo = -1;
            bool doubt = false;
            for (int i = 0; i < v.size(); ++i) {
              if (std::abs(v[i] - tau) <= 1e-9 * std::abs(tau)) doubt = true;
              if (up ? v[i] >= sigma && v[i] < tau : v[i] >= tau && v[i] < sigma) {
                if (lo < 0) lo = i;
                ++inside;
              }
            }
            const long firstLabel = up ? below : tauCount;
            if (!doubt && inside > 0 && inside == (up ? tauCount - below : below - tauCount) && o.band >= firstLabel &&
                o.band < firstLabel + inside) {
              b.values = v.segment(lo, inside);
              b.vectors = w->vectors.middleCols(lo, inside);
              b.firstIndex = static_cast<int>(firstLabel);
              b.shift = sigma;
              found = true;
              continue;
            }
          }
          const long first = below - computedBelow;
          const long last = first + v.size() - 1;
          if (o.band < first || o.band > last) {
            // Move sigma by the index distance, using the window's mean eigenvalue spacing, and
            // at least out of the window: the window holds the eigenvalues nearest sigma, so
            // lambda_j lies farther from sigma than all of them. (Inside a cluster the spacing
            // is ~0: the sphere's band 80 sat in the gap between l = 8 and l = 9, found only
            // l = 9's copies and crept towards them 16 times.)
            const double spacing = v.size() > 1 ? (v[v.size() - 1] - v[0]) / (v.size() - 1) : scale * 1e-3;
            const double radius = std::max(std::abs(v[0] - sigma), std::abs(v[v.size() - 1] - sigma));
            const double target = o.band < first ? std::min(v[0] - (first - o.band) * spacing, sigma - 1.05 * radius)
                                                  : std::max(v[v.size() - 1] + (o.band - last) * spacing, sigma + 1.05 * radius);
            sigma = std::max(inBracket(target), -1e-8 * scale);
            continue;
          }
          // The labels are exact if nothing was missed between sigma and lambda_j's cluster,
          // which an inertia count at a gap on the far side of that cluster proves. A cluster
          // that reaches the window's edge may continue outside it: widen.
          const int c = static_cast<int>(o.band - first);
          const int lo = clusterStart(v, c), hi = clusterEnd(v, c);
          const bool above = v[c] >= sigma;
          const bool atEdge = above ? hi + 1 >= v.size() && last < n - 1 : lo == 0 && first > 0;
          if (atEdge) {
            width = std::min(2 * width, n - 1);
            continue;
          }
          // Gap g lies between window positions g - 1 and g. The check goes first to the
          // window's last gap on j's side (before its outermost cluster, which may continue
          // outside), proving the labels of everything from sigma to there; if that fails, to
          // the gap next to j's cluster. Returns the proven gap, or -1 when both fail.
          auto proveGap = [&](int farGap, int nearGap) -> Result<int> {
            for (int g : {farGap, nearGap}) {
              auto r = verifyBelow(0.5 * (v[g - 1] + v[g]), first + g);
              if (!r) return r.error();
              if (*r) return g;
              if (farGap == nearGap) break;
            }
            return -1;
          };
          const int s0 = static_cast<int>(computedBelow);  // the first position >= sigma
          int keepLo = 0, keepHi = static_cast<int>(v.size()) - 1;  // no gap to check: counted to the spectrum's end
          bool ok = true;
          if (above && hi + 1 < v.size()) {
            auto g = proveGap(std::max(hi, clusterStart(v, static_cast<int>(v.size()) - 1) - 1) + 1, hi + 1);
            if (!g) return g.error();
            ok = *g >= 0;
            keepHi = *g - 1;
          } else if (!above && lo > 0) {
            auto g = proveGap(std::min(lo, clusterEnd(v, 0) + 1), lo);
            if (!g) return g.error();
            ok = *g >= 0;
            keepLo = *g;
          }
          if (above) keepLo = s0;
          else keepHi = s0 - 1;
          if (!ok) {  // a copy was missed: more room, another start
            width = std::min(2 * width, n - 1);
            ++seed;
            ++b.retries;
            continue;
          }
          // Only values between sigma and the proven gap carry proven labels (a copy missed
          // elsewhere in the window would shift the labels past it): the result is that range.
          b.values = v.segment(keepLo, keepHi - keepLo + 1);
          b.vectors = w->vectors.middleCols(keepLo, keepHi - keepLo + 1);
          b.firstIndex = static_cast<int>(first) + keepLo;
          b.shift = sigma;
          found = true;
        }
        if (!found)
          return Error{ErrorCode::NumericalFailure, "band mode could not bracket eigenvalue index " + std::to_string(o.band)};
      }
    } catch (const CancelSignal&) {
      return Error{ErrorCode::Cancelled, "the eigensolve was cancelled"};
    }
    b.operations += shiftOp.operations();
    b.compactFactor = shiftOp.compact();
    if (!band) b.shift = -1e-8 * scale;
  }

  const auto t0 = Clock::now();
  normalizeSigns(b);
  computeResiduals(op, b);
  b.timings.residuals = since(t0);
  if (!b.values.allFinite() || !b.vectors.allFinite())
    return Error{ErrorCode::NumericalFailure, "the eigensolver produced non-finite values"};
  b.timings.total = since(start);
  return b;
}

}  // namespace eigenquad

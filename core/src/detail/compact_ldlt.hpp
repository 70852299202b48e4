// A sparse LDL^T factorization and solve that give bit for bit the results of
// Eigen::SimplicialLDLT<SparseMatrix<double>, Lower, AMDOrdering<int>>, about twice as fast.
#pragma once

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace eigenquad::detail {

// P A P^T = L D L^T (A symmetric, its lower triangle read; L unit lower triangular) with the
// same ordering, the same operations and the same order of operations as Eigen's SimplicialLDLT,
// so the factor, the inertia and every solve are the same bits (the tests compare them; written
// against Eigen 3.4's SimplicialCholesky_impl.h, and compiled without floating-point contraction,
// see core/CMakeLists.txt). Faster:
// - the row indices are 16-bit (up to kMaxRows = 65536 rows; analyse() declines larger
//   matrices): a solve reads 10 bytes per entry of L instead of 12 (the object keeps 13 bytes
//   per entry in all: values, indices, the row patterns and their groups, against Eigen's 12);
// - each row's elimination pattern (its etree reach, in Eigen's order) is found once by
//   analyse(), not again in every factorization;
// - up to four consecutive columns of a supernode (columns whose patterns below them are the
//   same) update the row's work vector in one sweep: each target is loaded and stored once for
//   the four updates and receives them in Eigen's column order. The factorization (Eigen's
//   up-looking algorithm) runs ~1.7x faster, the solve ~1.4x (its backward pass is a chain of
//   dependent subtractions per column, which the same bits allow no other order for).
class CompactLdlt {
 public:
  static constexpr Eigen::Index kMaxRows = 65536;
  using SpMat = Eigen::SparseMatrix<double>;

  // The ordering and symbolic factorization of A's pattern; false (nothing analysed) when A has
  // more than kMaxRows rows.
  bool analyse(const SpMat& A) {
    analysed_ = factored_ = false;
    const Eigen::Index size = A.rows();
    if (size > kMaxRows || size != A.cols()) return false;
    n_ = static_cast<int>(size);
    {  // as SimplicialCholeskyBase::ordering
      SpMat C;
      C = A.selfadjointView<Eigen::Lower>();
      Eigen::AMDOrdering<int> amd;
      amd(C, pinv_);
    }
    p_ = pinv_.inverse();
    permute(A);
    symbolic();
    analysed_ = true;
    return true;
  }
  bool analysed() const { return analysed_; }

  // The numeric factorization of A (same pattern as analysed). False where Eigen reports a
  // numerical issue (an exactly zero pivot).
  bool factorize(const SpMat& A) {
    factored_ = false;
    if (!analysed_) return false;
    permute(A);
    if (!numeric()) return false;
    for (int i = 0; i < n_; ++i) inverseD_[static_cast<std::size_t>(i)] = 1.0 / d_[static_cast<std::size_t>(i)];  // as Eigen's D.inverse()
    factored_ = true;
    return true;
  }
  bool factored() const { return factored_; }

  const std::vector<double>& vectorD() const { return d_; }
  // L's strictly lower entries, column by column, rows ascending (for tests).
  const std::vector<int>& columnStarts() const { return start_; }
  const std::vector<std::uint16_t>& rowIndices() const { return rows_; }
  const std::vector<double>& values() const { return values_; }
  // Columns per supernode group (1 .. 4), in column order: the solve's, and the factorization's
  // over every row's pattern (for tests).
  std::vector<int> groupSizes() const {
    std::vector<int> sizes;
    for (int j = 0; j < n_; j += groupAt_[static_cast<std::size_t>(j)]) sizes.push_back(groupAt_[static_cast<std::size_t>(j)]);
    return sizes;
  }
  std::vector<int> factorizationGroupSizes() const {
    std::vector<int> sizes;
    for (int k = 0; k < n_; ++k)
      for (int t = patternStart_[static_cast<std::size_t>(k)]; t < patternStart_[static_cast<std::size_t>(k) + 1];
           t += patternGroup_[static_cast<std::size_t>(t)])
        sizes.push_back(patternGroup_[static_cast<std::size_t>(t)]);
    return sizes;
  }

  // x = A^{-1} b (b and x of n doubles), after a successful factorize(). Not for two threads at
  // once on one object (it has one work vector).
  void solve(const double* b, double* x) const {
    double* w = work_.data();
    const int* P = p_.indices().data();
    for (int i = 0; i < n_; ++i) w[P[i]] = b[i];  // w = P b
    forward(w);
    for (int i = 0; i < n_; ++i) w[i] = inverseD_[static_cast<std::size_t>(i)] * w[i];
    const int* start = start_.data();
    const std::uint16_t* rows = rows_.data();
    const double* v = values_.data();
    for (int j = n_ - 1; j >= 0; --j) {  // L^T w' = w, row by row of L^T (dot products)
      double t = w[j];
      for (int p = start[j]; p < start[j + 1]; ++p) t -= v[p] * w[rows[p]];
      w[j] = t;
    }
    for (int i = 0; i < n_; ++i) x[i] = w[P[i]];  // x = P^{-1} w
  }

 private:
  static constexpr int kGroup = 4;

  // ap = the upper triangle of P A P^T, as Eigen builds it (so its columns list their entries
  // in Eigen's order, which sets the order of each row's pattern).
  void permute(const SpMat& A) {
    ap_.resize(A.rows(), A.cols());
    ap_.selfadjointView<Eigen::Upper>() = A.selfadjointView<Eigen::Lower>().twistedBy(p_);
  }

  // Elimination tree, column counts and L's pattern (SimplicialCholeskyBase::
  // analyzePattern_preordered), then each row's pattern in the order factorize_preordered
  // visits it, and the supernode groups.
  void symbolic() {
    const auto n = static_cast<std::size_t>(n_);
    std::vector<int> parent(n, -1), tags(n), count(n, 0);
    for (int k = 0; k < n_; ++k) {
      tags[static_cast<std::size_t>(k)] = k;
      for (SpMat::InnerIterator it(ap_, k); it; ++it) {
        int i = static_cast<int>(it.index());
        if (i >= k) continue;
        for (; tags[static_cast<std::size_t>(i)] != k; i = parent[static_cast<std::size_t>(i)]) {
          if (parent[static_cast<std::size_t>(i)] == -1) parent[static_cast<std::size_t>(i)] = k;
          ++count[static_cast<std::size_t>(i)];
          tags[static_cast<std::size_t>(i)] = k;
        }
      }
    }
    start_.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) start_[k + 1] = start_[k] + count[k];
    const auto nnz = static_cast<std::size_t>(start_[n]);
    rows_.resize(nnz);
    values_.assign(nnz, 0.0);
    pattern_.resize(nnz);
    patternStart_.assign(n + 1, 0);
    // Row k's pattern: the etree paths from each entry of ap's column k up to a node already
    // visited, stacked as Eigen stacks them; L(k, i) lands at the end of column i.
    std::vector<int> stack(n), path(n), filled(n, 0);
    std::fill(tags.begin(), tags.end(), -1);
    std::size_t out = 0;
    for (int k = 0; k < n_; ++k) {
      int top = n_;
      tags[static_cast<std::size_t>(k)] = k;
      for (SpMat::InnerIterator it(ap_, k); it; ++it) {
        int i = static_cast<int>(it.index());
        if (i > k) continue;
        int len = 0;
        for (; tags[static_cast<std::size_t>(i)] != k; i = parent[static_cast<std::size_t>(i)]) {
          path[static_cast<std::size_t>(len++)] = i;
          tags[static_cast<std::size_t>(i)] = k;
        }
        while (len > 0) stack[static_cast<std::size_t>(--top)] = path[static_cast<std::size_t>(--len)];
      }
      for (; top < n_; ++top) {
        const int i = stack[static_cast<std::size_t>(top)];
        pattern_[out++] = static_cast<std::uint16_t>(i);
        rows_[static_cast<std::size_t>(start_[static_cast<std::size_t>(i)] + filled[static_cast<std::size_t>(i)]++)] = static_cast<std::uint16_t>(k);
      }
      patternStart_[static_cast<std::size_t>(k) + 1] = static_cast<int>(out);
    }
    // Column j joins j + 1 when its rows are j + 1 followed by exactly the rows of j + 1 (then
    // at any stage of the factorization, too: rows enter both columns together).
    std::vector<char> joins(n, 0);
    for (int j = 0; j + 1 < n_; ++j) {
      const int b = start_[static_cast<std::size_t>(j)], e = start_[static_cast<std::size_t>(j) + 1];
      const int next = start_[static_cast<std::size_t>(j) + 1], nextEnd = start_[static_cast<std::size_t>(j) + 2];
      joins[static_cast<std::size_t>(j)] = e - b >= 1 && rows_[static_cast<std::size_t>(b)] == j + 1 && e - b == nextEnd - next + 1 &&
                                           std::equal(rows_.begin() + b + 1, rows_.begin() + e, rows_.begin() + next);
    }
    // Solve groups: runs of up to four joined columns.
    groupAt_.assign(n, 1);
    for (int j = 0; j < n_;) {
      int g = 1;
      while (g < kGroup && j + g < n_ && joins[static_cast<std::size_t>(j + g - 1)]) ++g;
      groupAt_[static_cast<std::size_t>(j)] = static_cast<std::uint8_t>(g);
      j += g;
    }
    // Factorization groups: in a row's pattern, up to four consecutive entries c, c+1, .. of
    // joined columns.
    patternGroup_.assign(nnz, 1);
    for (int k = 0; k < n_; ++k) {
      const int b = patternStart_[static_cast<std::size_t>(k)], e = patternStart_[static_cast<std::size_t>(k) + 1];
      for (int t = b; t < e;) {
        const int c = pattern_[static_cast<std::size_t>(t)];
        int g = 1;
        while (g < kGroup && t + g < e && pattern_[static_cast<std::size_t>(t + g)] == c + g && joins[static_cast<std::size_t>(c + g - 1)]) ++g;
        patternGroup_[static_cast<std::size_t>(t)] = static_cast<std::uint8_t>(g);
        t += g;
      }
    }
    d_.assign(n, 0.0);
    inverseD_.assign(n, 0.0);
    y_.assign(n, 0.0);
    work_.assign(n, 0.0);
  }

  // SimplicialCholeskyBase::factorize_preordered<true> with the stored patterns and grouped
  // column updates (Eigen's shift scale 1 and offset 0 kept in the pivot's formula).
  bool numeric() {
    double* y = y_.data();
    const int* start = start_.data();
    const std::uint16_t* rows = rows_.data();
    double* lx = values_.data();
    double* D = d_.data();
    std::vector<int> filled(static_cast<std::size_t>(n_), 0);  // entries of each column so far
    int* next = filled.data();
    for (int k = 0; k < n_; ++k) {
      y[k] = 0.0;
      for (SpMat::InnerIterator it(ap_, k); it; ++it)
        if (it.index() <= k) y[it.index()] += it.value();
      double d = y[k] * 1.0 + 0.0;
      y[k] = 0.0;
      const int e = patternStart_[static_cast<std::size_t>(k) + 1];
      for (int t = patternStart_[static_cast<std::size_t>(k)]; t < e;) {
        const int c = pattern_[static_cast<std::size_t>(t)];
        const int g = patternGroup_[static_cast<std::size_t>(t)];
        // Column c + q's entries so far: rows c + q + 1 .. c + g - 1 inside the group, then
        // the rows the group's last column has so far. Each column's own triangle first (its
        // targets are the group's later columns, read next), then the shared rows together.
        double yq[kGroup];
        const double* shared[kGroup];
        for (int q = 0; q < g; ++q) {
          const int i = c + q;
          const double yi = y[i];
          y[i] = 0.0;
          const double l = yi / D[i];
          const int inside = g - 1 - q;
          const int p0 = start[i];
          for (int p = p0; p < p0 + inside; ++p) y[rows[p]] -= lx[p] * yi;
          if (g == 1)
            for (int p = p0; p < p0 + next[i]; ++p) y[rows[p]] -= lx[p] * yi;
          d -= l * yi;
          lx[p0 + next[i]] = l;
          yq[q] = yi;
          shared[q] = lx + p0 + inside;
        }
        if (g > 1) {
          const int last = c + g - 1;
          subtractColumns(g, y, rows + start[last], next[last], shared, yq);
        }
        for (int q = 0; q < g; ++q) ++next[c + q];
        t += g;
      }
      D[k] = d;
      if (d == 0.0) return false;
    }
    return true;
  }

  // L w' = w (unit lower, column by column: w[r] -= w[j] L(r, j), skipping w[j] = 0 as Eigen's
  // triangular solve does), supernode groups in one sweep over their shared rows.
  void forward(double* w) const {
    const int* start = start_.data();
    const std::uint16_t* rows = rows_.data();
    const double* v = values_.data();
    for (int c = 0; c < n_;) {
      const int g = groupAt_[static_cast<std::size_t>(c)];
      if (g == 1) {
        const double t = w[c];
        if (t != 0.0)
          for (int p = start[c]; p < start[c + 1]; ++p) w[rows[p]] -= t * v[p];
        ++c;
        continue;
      }
      double t[kGroup];
      const double* shared[kGroup];
      bool zero = false;
      for (int q = 0; q < g; ++q) {
        const int inside = g - 1 - q;  // column c + q's rows c + q + 1 .. c + g - 1
        t[q] = w[c + q];
        zero |= t[q] == 0.0;
        if (t[q] != 0.0)
          for (int p = start[c + q]; p < start[c + q] + inside; ++p) w[rows[p]] -= t[q] * v[p];
        shared[q] = v + start[c + q] + inside;
      }
      const int last = c + g - 1;
      const std::uint16_t* r = rows + start[last];
      const int m = start[last + 1] - start[last];
      if (zero) {  // rare: column by column, as Eigen skips zero columns
        for (int q = 0; q < g; ++q)
          if (t[q] != 0.0)
            for (int s = 0; s < m; ++s) w[r[s]] -= t[q] * shared[q][s];
      } else {
        subtractColumns(g, w, r, m, shared, t);
      }
      c += g;
    }
  }

  // y[r[s]] -= columns[q][s] * scale[q] for q = 0 .. g-1 in this order, for s = 0 .. m-1: each
  // target loaded and stored once (the same roundings as one column after the other).
  template <int G>
  static void subtract(double* y, const std::uint16_t* r, int m, const double* const* columns, const double* scale) {
    for (int s = 0; s < m; ++s) {
      double v = y[r[s]];
      for (int q = 0; q < G; ++q) v -= columns[q][s] * scale[q];
      y[r[s]] = v;
    }
  }
  static void subtractColumns(int g, double* y, const std::uint16_t* r, int m, const double* const* columns, const double* scale) {
    switch (g) {
      case 2: subtract<2>(y, r, m, columns, scale); break;
      case 3: subtract<3>(y, r, m, columns, scale); break;
      default: subtract<4>(y, r, m, columns, scale);
    }
  }

  int n_ = 0;
  bool analysed_ = false;
  bool factored_ = false;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p_, pinv_;
  SpMat ap_;
  std::vector<int> start_;               // L's column starts
  std::vector<std::uint16_t> rows_;      // L's row indices
  std::vector<double> values_;           // L's values
  std::vector<std::uint16_t> pattern_;   // each row's elimination pattern, in Eigen's order
  std::vector<int> patternStart_;
  std::vector<std::uint8_t> patternGroup_;  // at a pattern entry: how many columns it groups
  std::vector<std::uint8_t> groupAt_;       // at a column: how many columns its solve group has
  std::vector<double> d_, inverseD_;
  std::vector<double> y_;
  mutable std::vector<double> work_;
};

}  // namespace eigenquad::detail

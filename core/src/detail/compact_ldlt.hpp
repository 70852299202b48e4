// A faster solve with the factor of an Eigen::SimplicialLDLT, bit for bit the same as its own.
#pragma once

#include <Eigen/SparseCore>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace eigenquad::detail {

// x = (L D L^T)^{-1} b with the factor of an Eigen::SimplicialLDLT: the same operations in the
// same order as its solve() (so the same bits), faster. A solve streams L twice and is bound by
// memory traffic and by the chains of dependent subtractions: here the row indices are 16-bit
// (Eigen's are 32, a third of the traffic), and the forward pass runs up to four consecutive
// columns with one shared pattern below them (a supernode of the elimination tree) in one sweep,
// so each target is loaded and stored once for the four updates, which it receives in the same
// column order as before. Empty (Eigen's solve is used) above 65536 rows.
class CompactLdltSolve {
 public:
  static constexpr Eigen::Index kMaxRows = 65536;

  // After each factorization. The pattern of L is the same for every factorization after one
  // analysis (Eigen stores every structural entry), so the indices and groups are made once,
  // until forgetPattern() (to be called after each analyzePattern).
  template <class Ldlt>
  void build(const Ldlt& ldlt) {
    const auto& L = ldlt.matrixL().nestedExpression();  // unit lower, compressed, rows ascending
    const Eigen::Index n = L.rows();
    values_ = nullptr;
    if (n > kMaxRows || !L.isCompressed()) return;
    const auto nnz = static_cast<std::size_t>(L.nonZeros());
    const int* start = L.outerIndexPtr();
    if (stale_ || rows_.size() != nnz || perm_.size() != static_cast<std::size_t>(n)) buildPattern(L, ldlt.permutationP().indices().data());
    start_ = start;
    values_ = L.valuePtr();
    const auto& D = ldlt.vectorD();
    for (Eigen::Index i = 0; i < n; ++i) inverseD_[static_cast<std::size_t>(i)] = 1.0 / D[i];  // as Eigen's D.inverse()
  }
  bool ready() const { return values_ != nullptr; }
  // Columns per forward-pass group (1 .. 4), in column order; for tests.
  std::vector<int> groupSizes() const {
    std::vector<int> sizes;
    for (const Group& g : groups_) sizes.push_back(g.size);
    return sizes;
  }
  void clear() { values_ = nullptr; }
  void forgetPattern() {
    clear();
    stale_ = true;
  }

  void solve(const double* b, double* x) const {
    const auto n = static_cast<int>(perm_.size());
    double* w = work_.data();
    const int* P = perm_.data();
    for (int i = 0; i < n; ++i) w[P[i]] = b[i];  // w = P b
    forward(w);
    for (int i = 0; i < n; ++i) w[i] = inverseD_[static_cast<std::size_t>(i)] * w[i];
    const int* start = start_;
    const std::uint16_t* rows = rows_.data();
    const double* v = values_;
    for (int j = n - 1; j >= 0; --j) {  // L^T w' = w, row by row of L^T (dot products)
      double t = w[j];
      for (int p = start[j]; p < start[j + 1]; ++p) t -= v[p] * w[rows[p]];
      w[j] = t;
    }
    for (int i = 0; i < n; ++i) x[i] = w[P[i]];  // x = P^{-1} w
  }

 private:
  template <class Matrix>
  void buildPattern(const Matrix& L, const int* P) {
    const auto n = static_cast<int>(L.rows());
    const int* start = L.outerIndexPtr();
    const int* inner = L.innerIndexPtr();
    rows_.resize(static_cast<std::size_t>(L.nonZeros()));
    for (std::size_t p = 0; p < rows_.size(); ++p) rows_[p] = static_cast<std::uint16_t>(inner[p]);
    perm_.assign(P, P + n);
    inverseD_.resize(static_cast<std::size_t>(n));
    work_.resize(static_cast<std::size_t>(n));
    // Column j joins j + 1 when its rows are j + 1 followed by exactly the rows of j + 1.
    auto joinsNext = [&](int j) {
      const int len = start[j + 1] - start[j];
      if (len < 1 || inner[start[j]] != j + 1 || len != start[j + 2] - start[j + 1] + 1) return false;
      return std::equal(inner + start[j] + 1, inner + start[j + 1], inner + start[j + 1]);
    };
    groups_.clear();
    for (int j = 0; j < n;) {
      int size = 1;
      while (size < kGroup && j + size < n && joinsNext(j + size - 1)) ++size;
      groups_.push_back({j, size});
      j += size;
    }
    stale_ = false;
  }

  // L w' = w (unit lower, column by column: w[r] -= w[j] L(r, j), skipping w[j] = 0 as Eigen does).
  void forward(double* w) const {
    const int* start = start_;
    const std::uint16_t* rows = rows_.data();
    const double* v = values_;
    auto column = [&](int j, int from) {  // column j's entries from its `from`-th on
      const double t = w[j];
      if (t != 0.0)
        for (int p = start[j] + from; p < start[j + 1]; ++p) w[rows[p]] -= t * v[p];
    };
    for (const Group& g : groups_) {
      const int c = g.first;
      if (g.size == 1) {
        column(c, 0);
        continue;
      }
      // The triangle inside the group, column by column; the values leading each column's
      // shared rows are then final.
      double t[kGroup];
      const double* shared[kGroup];
      bool zero = false;
      for (int q = 0; q < g.size; ++q) {
        const int inside = g.size - 1 - q;  // column c + q's rows c + q + 1 .. c + size - 1
        t[q] = w[c + q];
        zero |= t[q] == 0.0;
        if (t[q] != 0.0)
          for (int p = start[c + q]; p < start[c + q] + inside; ++p) w[rows[p]] -= t[q] * v[p];
        shared[q] = v + start[c + q] + inside;
      }
      const int last = c + g.size - 1;
      const std::uint16_t* r = rows + start[last];
      const int m = start[last + 1] - start[last];
      if (zero) {  // rare: per column, as Eigen skips zero columns
        for (int q = 0; q < g.size; ++q)
          if (t[q] != 0.0)
            for (int i = 0; i < m; ++i) w[r[i]] -= t[q] * shared[q][i];
        continue;
      }
      switch (g.size) {
        case 2:
          for (int i = 0; i < m; ++i) {
            double y = w[r[i]];
            y -= t[0] * shared[0][i];
            y -= t[1] * shared[1][i];
            w[r[i]] = y;
          }
          break;
        case 3:
          for (int i = 0; i < m; ++i) {
            double y = w[r[i]];
            y -= t[0] * shared[0][i];
            y -= t[1] * shared[1][i];
            y -= t[2] * shared[2][i];
            w[r[i]] = y;
          }
          break;
        default:
          for (int i = 0; i < m; ++i) {
            double y = w[r[i]];
            y -= t[0] * shared[0][i];
            y -= t[1] * shared[1][i];
            y -= t[2] * shared[2][i];
            y -= t[3] * shared[3][i];
            w[r[i]] = y;
          }
      }
    }
  }

  static constexpr int kGroup = 4;
  struct Group {
    int first;
    int size;
  };
  bool stale_ = true;
  std::vector<std::uint16_t> rows_;
  std::vector<Group> groups_;
  const int* start_ = nullptr;  // into the factor (valid until its next factorization)
  const double* values_ = nullptr;
  std::vector<double> inverseD_;
  std::vector<int> perm_;
  mutable std::vector<double> work_;
};

}  // namespace eigenquad::detail

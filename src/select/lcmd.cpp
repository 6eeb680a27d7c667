#include "alcal/select/lcmd.hpp"

#include <limits>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {

constexpr Eigen::Index kChunk = 512;  // fixed candidate chunks: thread-count independent

using Strided = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

// Rows r, r + k, r + 2k, ... of the rows [lo·k, hi·k) of f: row r of each block.
Strided block_rows(const BlockFeatures& f, Eigen::Index lo, Eigen::Index hi, Eigen::Index r) {
  const Eigen::Index k = f.rows_per_candidate;
  return Strided(f.Phi.data() + lo * k + r, hi - lo, f.Phi.cols(),
                 Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(f.Phi.rows(), k));
}

}  // namespace

Lcmd::Lcmd(const BlockFeatures& f, const BlockFeatures& centres, int threads)
    : F_(f), threads_(threads), k_(f.rows_per_candidate), n_(f.candidates()), p_(f.dimension()) {
  if (threads < 1)
    throw ConfigError("lcmd: threads = " + std::to_string(threads) + "; must be >= 1");
  if (k_ < 1 || f.Phi.rows() != n_ * k_ || p_ == 0)
    throw ConfigError("lcmd: the candidates' features are not whole blocks of " +
                      std::to_string(k_) + " rows with columns");
  const Eigen::Index m = centres.candidates();
  if (m > 0 && (centres.rows_per_candidate != k_ || centres.dimension() != p_))
    throw ConfigError("lcmd: the measured blocks are " +
                      std::to_string(centres.rows_per_candidate) + " x " +
                      std::to_string(centres.dimension()) + ", the candidates' " +
                      std::to_string(k_) + " x " + std::to_string(p_));
  for (Eigen::Index c = 0; c < m; ++c) centres_.push_back(centres.block(c));
  d_.resize(n_);
  nearest_.assign(std::size_t(n_), -1);
  Eigen::VectorXd centre_norms(m);
  for (Eigen::Index c = 0; c < m; ++c) centre_norms[c] = centres.block(c).squaredNorm();
  const Eigen::Index chunks = (n_ + kChunk - 1) / kChunk;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index ch = 0; ch < chunks; ++ch) {
    const Eigen::Index lo = ch * kChunk, hi = std::min(n_, lo + kChunk);
    for (Eigen::Index i = lo; i < hi; ++i) d_[i] = f.block(i).squaredNorm();
    if (m == 0) continue;
    // ‖Φ_i − Φ_c‖² = ‖Φ_i‖² + ‖Φ_c‖² − 2 Σ_r Φ_i[r]·Φ_c[r]: one product per block row r.
    Eigen::MatrixXd cross = Eigen::MatrixXd::Zero(hi - lo, m);
    for (Eigen::Index r = 0; r < k_; ++r)
      cross.noalias() += block_rows(f, lo, hi, r) * block_rows(centres, 0, m, r).transpose();
    for (Eigen::Index i = lo; i < hi; ++i) {
      Eigen::Index best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (Eigen::Index c = 0; c < m; ++c) {
        const double dc = d_[i] + centre_norms[c] - 2 * cross(i - lo, c);
        if (dc < best_d) best = c, best_d = dc;
      }
      nearest_[std::size_t(i)] = best;
      // The nearest's distance once more from the difference itself: no cancellation.
      d_[i] = (f.block(i) - centres.block(best)).squaredNorm();
    }
  }
}

Eigen::Index Lcmd::largest_cluster(const std::vector<std::uint8_t>& taken) const {
  if (Eigen::Index(taken.size()) != n_)
    throw ConfigError("lcmd: the mask has " + std::to_string(taken.size()) + " entries, " +
                      std::to_string(n_) + " candidates");
  // Sizes in candidate order: a fixed summation order for any thread count.
  std::vector<double> size(centres_.size() + 1, 0.0);  // slot 0: the origin
  for (Eigen::Index i = 0; i < n_; ++i)
    if (!taken[std::size_t(i)]) size[std::size_t(nearest_[std::size_t(i)] + 1)] += d_[i];
  std::size_t best = 0;
  for (std::size_t c = 1; c < size.size(); ++c)
    if (size[c] > size[best]) best = c;
  return Eigen::Index(best) - 1;
}

Eigen::Index Lcmd::next(const std::vector<std::uint8_t>& taken, double penalty,
                        const Eigen::MatrixXd* Q, const Eigen::VectorXd* previous) const {
  const Eigen::Index c = largest_cluster(taken);
  const bool penalized = penalty > 0 && Q && previous && previous->size() == Q->rows();
  Eigen::Index best = -1;
  double best_v = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n_; ++i) {
    if (taken[std::size_t(i)] || nearest_[std::size_t(i)] != c) continue;
    const double v = d_[i] - (penalized ? penalty * (Q->col(i) - *previous).norm() : 0.0);
    if (best < 0 || v > best_v) best = i, best_v = v;
  }
  return best;
}

void Lcmd::add_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi) {
  if (Phi.rows() != k_ || Phi.cols() != p_)
    throw ConfigError("lcmd: expected a " + std::to_string(k_) + " x " + std::to_string(p_) +
                      " block");
  const Eigen::Index c = Eigen::Index(centres_.size());
  centres_.push_back(Phi);
  const Eigen::MatrixXd& centre = centres_.back();
  const Eigen::Index chunks = (n_ + kChunk - 1) / kChunk;
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
  for (Eigen::Index ch = 0; ch < chunks; ++ch) {
    const Eigen::Index lo = ch * kChunk, hi = std::min(n_, lo + kChunk), rows = (hi - lo) * k_;
    // Column by column through the chunk's contiguous rows (a block's own rows lie a
    // whole column apart): squared differences summed per row, then per block.
    Eigen::VectorXd acc = Eigen::VectorXd::Zero(rows);
    for (Eigen::Index j = 0; j < p_; ++j) {
      const double* col = F_.Phi.col(j).data() + lo * k_;
      const double* cj = centre.col(j).data();
      for (Eigen::Index e = 0; e < rows; e += k_)
        for (Eigen::Index r = 0; r < k_; ++r) {
          const double t = col[e + r] - cj[r];
          acc[e + r] += t * t;
        }
    }
    for (Eigen::Index i = lo; i < hi; ++i) {
      const double di = acc.segment((i - lo) * k_, k_).sum();
      // The origin is the centre only while there is no other.
      if (c == 0 || di < d_[i]) d_[i] = di, nearest_[std::size_t(i)] = c;
    }
  }
}

std::pair<double, Eigen::Index> Lcmd::nearest(const Eigen::Ref<const Eigen::MatrixXd>& Phi) const {
  if (centres_.empty()) return {Phi.squaredNorm(), -1};
  double best = std::numeric_limits<double>::infinity();
  Eigen::Index at = 0;
  for (std::size_t c = 0; c < centres_.size(); ++c) {
    const double dc = (Phi - centres_[c]).squaredNorm();
    if (dc < best) best = dc, at = Eigen::Index(c);
  }
  return {best, at};
}

std::vector<Eigen::Index> lcmd_picks(Lcmd& lcmd, std::vector<std::uint8_t>& taken,
                                     Eigen::Index picks, double penalty, const Eigen::MatrixXd* Q,
                                     const Eigen::VectorXd* previous) {
  std::vector<Eigen::Index> out;
  Eigen::VectorXd prev = previous ? *previous : Eigen::VectorXd();
  for (Eigen::Index t = 0; t < picks; ++t) {
    const Eigen::Index i = lcmd.next(taken, penalty, Q, prev.size() ? &prev : nullptr);
    if (i < 0) throw ConfigError("lcmd: no candidate left for pick " + std::to_string(t + 1));
    taken[std::size_t(i)] = 1;
    out.push_back(i);
    if (Q) prev = Q->col(i);
    lcmd.add(i);
  }
  return out;
}

}  // namespace alcal

#include "alcal/select/lcmd.hpp"

#include <limits>
#include <string>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {

constexpr Eigen::Index kLcmdChunk = 512;  // fixed candidate chunks: thread-count independent

using Rows = Eigen::Map<const BlockFeatures::Matrix>;

// Blocks lo ... hi - 1 of f, each flattened to one row of k·p numbers (Φ is row-major).
Rows flat_blocks(const BlockFeatures& f, Eigen::Index lo, Eigen::Index hi) {
  const Eigen::Index kp = f.rows_per_candidate * f.dimension();
  return Rows(f.Phi.data() + lo * kp, hi - lo, kp);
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
  const Eigen::Index chunks = (n_ + kLcmdChunk - 1) / kLcmdChunk;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (Eigen::Index ch = 0; ch < chunks; ++ch) {
    const Eigen::Index lo = ch * kLcmdChunk, hi = std::min(n_, lo + kLcmdChunk);
    for (Eigen::Index i = lo; i < hi; ++i) d_[i] = f.block(i).squaredNorm();
    if (m == 0) continue;
    // ‖Φ_i − Φ_c‖² = ‖Φ_i‖² + ‖Φ_c‖² − 2 ⟨Φ_i, Φ_c⟩: one product of the flattened blocks.
    const Eigen::MatrixXd cross = flat_blocks(f, lo, hi) * flat_blocks(centres, 0, m).transpose();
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
  const BlockFeatures::Matrix& centre = centres_.back();
  const Eigen::Index chunks = (n_ + kLcmdChunk - 1) / kLcmdChunk;
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
  for (Eigen::Index ch = 0; ch < chunks; ++ch) {
    const Eigen::Index lo = ch * kLcmdChunk, hi = std::min(n_, lo + kLcmdChunk);
    for (Eigen::Index i = lo; i < hi; ++i) {
      const double di = (F_.block(i) - centre).squaredNorm();  // one run of memory each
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

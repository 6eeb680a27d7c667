#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "alcal/core/error.hpp"
#include "alcal/core/isa_loops.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/select/selector.hpp"
#include "design_selection.hpp"
#include "selection_checks.hpp"

namespace alcal {

Vector7d TableLabeler::label(Eigen::Index i, const double*) {
  if (i < 0 || i >= poses_.cols())
    throw ConfigError("TableLabeler: no measured pose for pool row " + std::to_string(i) +
                      " (a table labels pool points only; the table has " +
                      std::to_string(poses_.cols()) + " rows)");
  return poses_.col(i);
}

Pool::Pool(Eigen::MatrixXd candidates)
    : Q_(std::move(candidates)), taken_(std::size_t(Q_.cols()), 0), available_(Q_.cols()) {}

void Pool::take(Eigen::Index i) {
  if (!taken_[std::size_t(i)]) --available_;
  taken_[std::size_t(i)] = 1;
}

namespace {

constexpr double kTaken = -std::numeric_limits<double>::infinity();
constexpr Eigen::Index kPoolChunk = 2048;  // fixed chunks: the same reduction for any thread count
constexpr Eigen::Index kTile = 256;        // the argmax's tiles within a chunk

struct Best {
  double value = kTaken;
  Eigen::Index index = -1;
};

// d²(x_n, x) = sum over j of (X[n + j·ld] - x[j])², the columns added in order, for one
// register of points (Lane) or one point (double): the same sum either way.
template <class Lane>
ALCAL_INLINE inline void squared_distance(const double* X, Eigen::Index ld, Eigen::Index dims,
                                          const double* x, Lane& d) {
  for (Eigen::Index j = 0; j < dims; ++j) {
    Lane c;
    __builtin_memcpy(&c, X + j * ld, sizeof c);
    c -= x[j];
    d = j == 0 ? c * c : d + c * c;
  }
}

// score[n] = min(score[n], d²(x_n, x) [· d²(f_n, y)]) for n < len (F null: inputs only), in
// registers of the variant kIsa; returns the largest new score.
template <Isa kIsa>
ALCAL_INLINE inline double fold_min_distances(Eigen::Index len, Eigen::Index ld, const double* X,
                                              Eigen::Index dims, const double* x, const double* F,
                                              Eigen::Index outs, const double* y, double* score) {
  using Lane = typename IsaLane<kIsa>::type;
  constexpr Eigen::Index kWidth = sizeof(Lane) / sizeof(double);
  constexpr double kLowest = -std::numeric_limits<double>::infinity();
  Lane top = Lane{} + kLowest;
  Eigen::Index n = 0;
  for (; n + kWidth <= len; n += kWidth) {
    Lane d, e, s;
    squared_distance(X + n, ld, dims, x, d);
    if (F) {
      squared_distance(F + n, ld, outs, y, e);
      d *= e;
    }
    __builtin_memcpy(&s, score + n, sizeof s);
    s = d < s ? d : s;
    __builtin_memcpy(score + n, &s, sizeof s);
    top = s > top ? s : top;
  }
  double largest = kLowest;
  for (Eigen::Index q = 0; q < kWidth; ++q) largest = top[q] > largest ? top[q] : largest;
  for (; n < len; ++n) {
    double d = 0, e = 0;
    squared_distance(X + n, ld, dims, x, d);
    if (F) {
      squared_distance(F + n, ld, outs, y, e);
      d *= e;
    }
    score[n] = d < score[n] ? d : score[n];
    largest = score[n] > largest ? score[n] : largest;
  }
  return largest;
}

// The greedy min-distance state of GSx (outputs absent) and iGS (outputs present):
// score[n] = min over reference points r of d²(x_n, x_r) [· d²(f_n, y_r)], in squared
// form (monotone in the thesis's distances, so the same argmax and no sqrt).
class GreedyScores {
 public:
  GreedyScores(const Pool& pool, const Eigen::VectorXd& scale, const Eigen::MatrixXd* outputs,
               int threads)
      : threads_(threads) {
    X_ = pool.candidates().transpose();  // N × d: one contiguous column per joint
    if (scale.size()) X_ = X_ * scale.asDiagonal();
    if (outputs) F_ = outputs->transpose();
    score_.setConstant(pool.size(), std::numeric_limits<double>::infinity());
    for (Eigen::Index n = 0; n < pool.size(); ++n)
      if (pool.taken(n)) score_[n] = kTaken;
  }

  // Folds reference point (x [scaled], y) into every score; returns the new argmax.
  Best update(const Eigen::VectorXd& x, const Eigen::VectorXd* y) {
    const Eigen::Index N = X_.rows(), chunks = (N + kPoolChunk - 1) / kPoolChunk;
    best_.assign(static_cast<std::size_t>(chunks), Best{});
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
    for (Eigen::Index c = 0; c < chunks; ++c) {
      const Eigen::Index lo = c * kPoolChunk, hi = std::min(N, lo + kPoolChunk);
      // The fold keeps each tile's largest score; the argmax (lowest index on ties) scans
      // only the tiles that beat the best so far (rare after the first few).
      double tile_top[kPoolChunk / kTile];
      fold_distances(lo, hi, x, y, tile_top);
      Best b;
      for (Eigen::Index t0 = lo; t0 < hi; t0 += kTile) {
        const Eigen::Index len = std::min(kTile, hi - t0);
        if (weight_.size()) {
          for (Eigen::Index n = t0; n < t0 + len; ++n)
            if (score_[n] * weight_[n] > b.value) b = {score_[n] * weight_[n], n};
          continue;
        }
        if (!(tile_top[(t0 - lo) / kTile] > b.value)) continue;
        for (Eigen::Index n = t0; n < t0 + len; ++n)
          if (score_[n] > b.value) b = {score_[n], n};
      }
      best_[std::size_t(c)] = b;
    }
    Best all;
    for (const Best& b : best_)
      if (b.value > all.value) all = b;
    return all;
  }

  void take(Eigen::Index n) { score_[n] = kTaken; }

  // score[n] = min(score[n], d²(x_n, x) [· d²(f_n, y)]) for n in [lo, hi): plain loops over
  // the joints' columns, vectorized for the active instruction set (the same bits on each).
  // top[t] receives the largest score of tile t (kTile points from lo).
  void fold_distances(Eigen::Index lo, Eigen::Index hi, const Eigen::VectorXd& x,
                      const Eigen::VectorXd* y, double* top) {
    run_for_isa([&](auto isa) ALCAL_INLINE {
      for (Eigen::Index t0 = lo, t = 0; t0 < hi; t0 += kTile, ++t)
        top[t] = fold_min_distances<decltype(isa)::value>(
            std::min(kTile, hi - t0), X_.rows(), X_.data() + t0, X_.cols(), x.data(),
            y ? F_.data() + t0 : nullptr, y ? F_.cols() : 0, y ? y->data() : nullptr,
            score_.data() + t0);
    });
  }

  // The argmax of utility - λ·||q_n - prev|| (cost-sensitive selection, Cunha et al.
  // 2021): utility = sqrt(score · weight) is the thesis's distance (GSx), d^x·d^y (iGS)
  // or d·u^w (McD-diverse); Q holds the raw configurations [rad].
  Best penalized_argmax(double lambda, const Eigen::MatrixXd& Q,
                        const Eigen::VectorXd& prev) const {
    Best b;
    for (Eigen::Index n = 0; n < score_.size(); ++n) {
      if (score_[n] == kTaken) continue;
      const double v = std::sqrt(score_[n] * (weight_.size() ? weight_[n] : 1.0)) -
                       lambda * (Q.col(n) - prev).norm();
      if (v > b.value) b = {v, n};
    }
    return b;
  }
  // Multiplies each point's score in the argmax (weights > 0; empty: none).
  void set_weights(Eigen::VectorXd w) { weight_ = std::move(w); }
  Eigen::VectorXd scaled_input(Eigen::Index n) const { return X_.row(n).transpose(); }

 private:
  [[maybe_unused]] int threads_;  // unused without OpenMP
  Eigen::MatrixXd X_, F_;         // on a cache line, as every Eigen array (EIGEN_MAX_ALIGN_BYTES)
  Eigen::VectorXd score_;
  Eigen::VectorXd weight_;
  std::vector<Best> best_;  // per-chunk argmax
};

// The r-th available pool point (0-based), for uniform draws among the available.
Eigen::Index nth_available(const Pool& pool, Eigen::Index r) {
  for (Eigen::Index n = 0; n < pool.size(); ++n)
    if (!pool.taken(n) && r-- == 0) return n;
  return -1;
}

void check_inputs(const SelectorOptions& o, const Pool& pool, const SelectionInputs& in,
                  Eigen::Index k) {
  if (pool.size() == 0) throw ConfigError("the pool is empty");
  if (k < 1) throw ConfigError("batch size k = " + std::to_string(k) + "; must be >= 1");
  if (k > pool.available())
    throw ConfigError("batch size k = " + std::to_string(k) + " is larger than the pool (" +
                      std::to_string(pool.available()) + " points available)");
  check_selection_inputs(o.method, in, pool.candidates().rows(), o.input_scale, "the pool");
}

}  // namespace

Selection select_from_pool(const SelectorOptions& o, Pool& pool, const SelectionInputs& in,
                           Eigen::Index k, Rng& rng) {
  check_inputs(o, pool, in, k);
  Selection s;
  const Eigen::Index nT = in.labeled_Q ? in.labeled_Q->cols() : 0;
  switch (o.method) {
    case Method::MaxDet:
    case Method::Bait:
    case Method::Lcmd:
    case Method::Auto:
      s = select_by_design(o, pool, in, k, rng);
      break;
    case Method::Random: {
      for (Eigen::Index i = 0; i < k; ++i) {
        const Eigen::Index n =
            nth_available(pool, Eigen::Index(rng.below(std::uint64_t(pool.available()))));
        pool.take(n);
        s.indices.push_back(n);
      }
      break;
    }
    case Method::Gsx:
    case Method::Igs: {
      const bool igs = o.method == Method::Igs;
      Eigen::MatrixXd F;  // standardized predictions for the pool, once per batch
      if (igs)
        F = in.model
                ->predict_standardized(in.model->standardize_inputs(pool.candidates()), o.threads)
                .cast<double>();
      GreedyScores scores(pool, o.input_scale, igs ? &F : nullptr, o.threads);
      auto scaled = [&](const Eigen::VectorXd& q) -> Eigen::VectorXd {
        return o.input_scale.size() ? Eigen::VectorXd(q.cwiseProduct(o.input_scale)) : q;
      };
      Best next;
      for (Eigen::Index t = 0; t < nT; ++t) {
        const Eigen::VectorXd y =
            igs ? in.model->standardized_label(in.labeled_Q->col(t).data(), in.labeled_Y->col(t))
                : Eigen::VectorXd();
        next = scores.update(scaled(in.labeled_Q->col(t)), igs ? &y : nullptr);
      }
      if (igs) s.Y.resize(7, k);
      for (Eigen::Index i = 0; i < k; ++i) {
        Eigen::Index n;
        if (nT == 0 && i == 0)  // T ∪ B empty: the thesis picks the first point at random
          n = nth_available(pool, Eigen::Index(rng.below(std::uint64_t(pool.available()))));
        else if (o.movement_penalty > 0)
          n = scores
                  .penalized_argmax(o.movement_penalty, pool.candidates(),
                                    i > 0 ? Eigen::VectorXd(pool.candidates().col(s.indices.back()))
                                          : Eigen::VectorXd(in.labeled_Q->col(nT - 1)))
                  .index;
        else
          n = next.index;
        pool.take(n);
        scores.take(n);
        s.indices.push_back(n);
        if (igs) {
          const Vector7d pose = in.labeler->label(n, pool.candidates().col(n).data());
          s.Y.col(i) = pose;
          const Eigen::VectorXd y =
              in.model->standardized_label(pool.candidates().col(n).data(), pose);
          next = scores.update(scores.scaled_input(n), &y);
        } else {
          next = scores.update(scores.scaled_input(n), nullptr);
        }
      }
      break;
    }
    case Method::McdDiverse: {
      // Top-m uncertain candidates, then farthest-point selection among them with scores
      // d · u^w, so a batch is not a cluster of near-duplicates. With w = 0 and m >= the
      // pool the uncertainty plays no part and is not computed: this is GSx.
      const Eigen::Index m = o.diverse_candidates > 0
                                 ? std::min<Eigen::Index>(o.diverse_candidates, pool.available())
                                 : std::min<Eigen::Index>(5 * k, pool.available());
      const bool need_u = o.uncertainty_weight > 0 || m < pool.available();
      Eigen::VectorXf u;
      if (need_u) {
        McDropoutOptions mo{o.mc_passes, rng.key(), o.threads};
        u = mc_dropout_uncertainty(in.model->net, in.model->standardize_inputs(pool.candidates()),
                                   mo);
      }
      Pool candidates = pool;
      if (m < pool.available()) {
        std::vector<Eigen::Index> order;
        for (Eigen::Index n = 0; n < pool.size(); ++n)
          if (!pool.taken(n)) order.push_back(n);
        std::partial_sort(
            order.begin(), order.begin() + m, order.end(),
            [&](Eigen::Index a, Eigen::Index b) { return u[a] > u[b] || (u[a] == u[b] && a < b); });
        for (auto it = order.begin() + m; it != order.end(); ++it) candidates.take(*it);
      }
      GreedyScores scores(candidates, o.input_scale, nullptr, o.threads);
      if (o.uncertainty_weight > 0) {
        Eigen::VectorXd w(pool.size());
        for (Eigen::Index n = 0; n < pool.size(); ++n)
          w[n] =
              std::pow(std::max(double(u[n]), 1e-12), 2 * o.uncertainty_weight);  // squared scores
        scores.set_weights(std::move(w));
      }
      Best next;
      for (Eigen::Index t = 0; t < nT; ++t)
        next = scores.update(o.input_scale.size()
                                 ? Eigen::VectorXd(in.labeled_Q->col(t).cwiseProduct(o.input_scale))
                                 : Eigen::VectorXd(in.labeled_Q->col(t)),
                             nullptr);
      for (Eigen::Index i = 0; i < k; ++i) {
        Eigen::Index n = next.index;
        if (o.movement_penalty > 0 && (i > 0 || nT > 0))
          n = scores
                  .penalized_argmax(o.movement_penalty, pool.candidates(),
                                    i > 0 ? Eigen::VectorXd(pool.candidates().col(s.indices.back()))
                                          : Eigen::VectorXd(in.labeled_Q->col(nT - 1)))
                  .index;
        if (nT == 0 && i == 0) {
          if (o.uncertainty_weight > 0) {  // the most uncertain candidate
            n = -1;
            for (Eigen::Index c = 0; c < pool.size(); ++c)
              if (!candidates.taken(c) && (n < 0 || u[c] > u[n])) n = c;
          } else {
            n = nth_available(candidates,
                              Eigen::Index(rng.below(std::uint64_t(candidates.available()))));
          }
        }
        pool.take(n);
        candidates.take(n);
        scores.take(n);
        s.indices.push_back(n);
        next = scores.update(scores.scaled_input(n), nullptr);
      }
      break;
    }
    case Method::Mcd: {
      McDropoutOptions mo{o.mc_passes, rng.key(), o.threads};
      const Eigen::VectorXf u = mc_dropout_uncertainty(
          in.model->net, in.model->standardize_inputs(pool.candidates()), mo);
      if (o.movement_penalty > 0) {  // sequential: each pick maximizes u_n - λ·||q_n - previous||
        for (Eigen::Index i = 0; i < k; ++i) {
          const bool has_prev = i > 0 || nT > 0;
          const Eigen::VectorXd prev =
              i > 0    ? Eigen::VectorXd(pool.candidates().col(s.indices.back()))
              : nT > 0 ? Eigen::VectorXd(in.labeled_Q->col(nT - 1))
                       : Eigen::VectorXd();
          Best b;
          for (Eigen::Index n = 0; n < pool.size(); ++n) {
            if (pool.taken(n)) continue;
            const double v =
                u[n] -
                (has_prev ? o.movement_penalty * (pool.candidates().col(n) - prev).norm() : 0.0);
            if (v > b.value) b = {v, n};
          }
          pool.take(b.index);
          s.indices.push_back(b.index);
        }
        break;
      }
      std::vector<Eigen::Index> order;
      for (Eigen::Index n = 0; n < pool.size(); ++n)
        if (!pool.taken(n)) order.push_back(n);
      std::partial_sort(
          order.begin(), order.begin() + k, order.end(),
          [&](Eigen::Index a, Eigen::Index b) { return u[a] > u[b] || (u[a] == u[b] && a < b); });
      for (Eigen::Index i = 0; i < k; ++i) {
        pool.take(order[std::size_t(i)]);
        s.indices.push_back(order[std::size_t(i)]);
      }
      break;
    }
  }
  s.Q.resize(pool.candidates().rows(), k);
  for (Eigen::Index i = 0; i < k; ++i)
    s.Q.col(i) = pool.candidates().col(s.indices[std::size_t(i)]);
  return s;
}

}  // namespace alcal

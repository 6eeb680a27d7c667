#include "alcal/select/greedy_design.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "alcal/core/error.hpp"
#include "alcal/core/isa_loops.hpp"

namespace alcal {

namespace {

// Fixed candidate chunks: the same products and sums for any thread count.
constexpr Eigen::Index kChunk = 512;
// Lazy greedy: stale bounds recomputed together, enough to share among threads; a few
// more recomputations per pick than one at a time would need.
constexpr Eigen::Index kRefreshBatch = 32;
constexpr double kParallelWork = 4e6;  // multiply-adds of a batch worth two threads
// Lazy greedy up to this dimension: recomputations through A⁻¹'s Cholesky factor, which
// costs O(p³) per update (for p = 512 it would cost more than it saves).
constexpr Eigen::Index kFactorMaxDim = 128;

// Small k × k matrices without heap use for the usual block heights (pose rows, outputs).
using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 8, 8>;

// The dot kernels' lanes: core/isa_loops.hpp's WideLane, 8 doubles on every instruction
// set, so the sums are the same on each; run_for_isa compiles them for the one in use.
constexpr int kLanes = kWideLanes;
using Lane = WideLane;

ALCAL_INLINE inline double lane_sum(const Lane& a) {
  double sum = 0;
  for (int q = 0; q < kLanes; ++q) sum += a[q];
  return sum;
}

// out(r, c) = u_r · v_c for `rows` vectors u_r (stride ldu) and NC vectors v_c (stride ldv)
// of length n, R u_r at a time: their NC accumulators stay in registers, so each loaded
// vector serves NC or R products (a general product would pack the operands first and has
// kernels for far more than the k ≤ 7 columns here). R (4 or 3 where 4 × NC accumulators
// would not leave registers for the operands; 2 below AVX-512) groups rows only: the same
// sums in the same order for any R.
template <int NC, int kRegisters>
ALCAL_INLINE inline void dot_columns(Eigen::Index rows, Eigen::Index n, const double* u,
                                     Eigen::Index ldu, const double* v, Eigen::Index ldv,
                                     double* out, Eigen::Index ldo) {
  constexpr int R = kRegisters < 32                                       ? 2
                    : 4 * NC + 5 > kRegisters && 3 * NC + 4 <= kRegisters ? 3
                                                                          : 4;
  const Eigen::Index n8 = n - n % kLanes;
  Eigen::Index r = 0;
  for (; r + R <= rows; r += R) {
    Lane acc[R][NC] = {};
    for (Eigen::Index j = 0; j < n8; j += kLanes) {
      Lane x[R];
      for (int q = 0; q < R; ++q) __builtin_memcpy(&x[q], u + (r + q) * ldu + j, sizeof(Lane));
      for (int c = 0; c < NC; ++c) {
        Lane y;
        __builtin_memcpy(&y, v + c * ldv + j, sizeof(Lane));
        for (int q = 0; q < R; ++q) acc[q][c] += x[q] * y;
      }
    }
    for (int q = 0; q < R; ++q)
      for (int c = 0; c < NC; ++c) {
        double sum = lane_sum(acc[q][c]);
        for (Eigen::Index j = n8; j < n; ++j) sum += u[(r + q) * ldu + j] * v[c * ldv + j];
        out[r + q + c * ldo] = sum;
      }
  }
  for (; r < rows; ++r)
    for (int c = 0; c < NC; ++c) {
      Lane acc = {};
      for (Eigen::Index j = 0; j < n8; j += kLanes) {
        Lane x, y;
        __builtin_memcpy(&x, u + r * ldu + j, sizeof(Lane));
        __builtin_memcpy(&y, v + c * ldv + j, sizeof(Lane));
        acc += x * y;
      }
      double sum = lane_sum(acc);
      for (Eigen::Index j = n8; j < n; ++j) sum += u[r * ldu + j] * v[c * ldv + j];
      out[r + c * ldo] = sum;
    }
}

// out (rows × cols, column-major) = U Vᵀ for U rows × n with row stride ldu and V cols × n
// with row stride ldv: the products of a few long vectors, in a fixed order (the same
// bits wherever and on whichever thread they are computed).
void dot_products(Eigen::Index rows, Eigen::Index cols, Eigen::Index n, const double* u,
                  Eigen::Index ldu, const double* v, Eigen::Index ldv, double* out) {
  run_for_isa([&](auto isa) ALCAL_INLINE {
    constexpr int regs = kWideRegisters<decltype(isa)::value>;
    for (Eigen::Index c = 0; c < cols; c += 7) {
      const double* vc = v + c * ldv;
      double* oc = out + c * rows;
      switch (std::min<Eigen::Index>(7, cols - c)) {
#define ALCAL_DOT_CASE(nc)                                     \
  case nc:                                                     \
    dot_columns<nc, regs>(rows, n, u, ldu, vc, ldv, oc, rows); \
    break;
        ALCAL_DOT_CASE(1)
        ALCAL_DOT_CASE(2)
        ALCAL_DOT_CASE(3)
        ALCAL_DOT_CASE(4)
        ALCAL_DOT_CASE(5)
        ALCAL_DOT_CASE(6)
        ALCAL_DOT_CASE(7)
#undef ALCAL_DOT_CASE
        default:
          break;
      }
    }
  });
}

// G (K × K, column-major) = X Xᵀ with X = Φ L, for a K × p block Φ (row-major) and the
// lower-triangular factor L (p × pp row-major, zero above the diagonal and in the columns
// past p; pp a multiple of kLanes). Column block c of X needs L's rows m ≥ c only, half
// the work of Φ A⁻¹; each block's products are summed lane-wise, so X is never stored and
// each of the K (K + 1) / 2 entries of G is reduced across lanes once.
template <int K>
ALCAL_INLINE inline void gram_of_lower_product(Eigen::Index p, Eigen::Index pp, const double* phi,
                                               const double* L, double* G) {
  Lane gram[K * (K + 1) / 2] = {};  // the lower triangle, row by row
  for (Eigen::Index c = 0; c < pp; c += kLanes) {
    Lane x[K] = {};
    for (Eigen::Index m = c; m < p; ++m) {
      Lane l;
      __builtin_memcpy(&l, L + m * pp + c, sizeof(Lane));
      for (int r = 0; r < K; ++r) x[r] += phi[r * p + m] * l;
    }
    for (int r = 0, e = 0; r < K; ++r)
      for (int s = 0; s <= r; ++s, ++e) gram[e] += x[r] * x[s];
  }
  for (int r = 0, e = 0; r < K; ++r)
    for (int s = 0; s <= r; ++s, ++e) G[r + s * K] = G[s + r * K] = lane_sum(gram[e]);
}

// gram_of_lower_product for K = k (1 to 8), compiled for the active instruction set.
void gram_of_lower_product(Eigen::Index k, Eigen::Index p, Eigen::Index pp, const double* phi,
                           const double* L, double* G) {
  run_for_isa([&](auto) ALCAL_INLINE {
    switch (k) {
#define ALCAL_GRAM_CASE(K)                      \
  case K:                                       \
    gram_of_lower_product<K>(p, pp, phi, L, G); \
    break;
      ALCAL_GRAM_CASE(1)
      ALCAL_GRAM_CASE(2)
      ALCAL_GRAM_CASE(3)
      ALCAL_GRAM_CASE(4)
      ALCAL_GRAM_CASE(5)
      ALCAL_GRAM_CASE(6)
      ALCAL_GRAM_CASE(7)
      ALCAL_GRAM_CASE(8)
#undef ALCAL_GRAM_CASE
      default:
        break;
    }
  });
}

// log det(I + G) for a K × K block G (column-major) by an LDLᵀ factorization in registers:
// the product of the pivots, one logarithm (every pivot is ≥ 1 for G ⪰ 0).
template <int K>
double logdet_plus_identity(const double* g) {
  double L[K][K], d[K];
  double product = 1;
  for (int j = 0; j < K; ++j) {
    double pivot = 1.0 + g[j + j * K];
    for (int q = 0; q < j; ++q) pivot -= L[j][q] * L[j][q] * d[q];
    d[j] = pivot;
    product *= pivot;
    for (int i = j + 1; i < K; ++i) {
      double v = g[i + j * K];
      for (int q = 0; q < j; ++q) v -= L[i][q] * L[j][q] * d[q];
      L[i][j] = v / pivot;
    }
  }
  return std::log(product);
}

template <class Mat>
double block_gain(DesignCriterion c, const Eigen::Ref<const Eigen::MatrixXd>& G,
                  const Eigen::Ref<const Eigen::MatrixXd>& H) {
  const Eigen::Index k = G.rows();
  Mat M = G;
  M.diagonal().array() += 1.0;
  const Eigen::LLT<Mat> llt(M);
  if (c == DesignCriterion::MaxDet) {
    const auto& L = llt.matrixLLT();
    double logdet = 0;
    for (Eigen::Index r = 0; r < k; ++r) logdet += std::log(L(r, r));
    return 2 * logdet;
  }
  const Mat X = llt.solve(Mat(H));
  return X.trace();
}

double gain_of(DesignCriterion c, const Eigen::Ref<const Eigen::MatrixXd>& G,
               const Eigen::Ref<const Eigen::MatrixXd>& H) {
  if (c == DesignCriterion::MaxDet && G.outerStride() == G.rows()) {
    using LogDet = double (*)(const double*);
    static constexpr LogDet kByRows[] = {logdet_plus_identity<1>, logdet_plus_identity<2>,
                                         logdet_plus_identity<3>, logdet_plus_identity<4>,
                                         logdet_plus_identity<5>, logdet_plus_identity<6>,
                                         logdet_plus_identity<7>, logdet_plus_identity<8>};
    if (G.rows() <= 8) return kByRows[G.rows() - 1](G.data());
  }
  return G.rows() <= 8 ? block_gain<Small>(c, G, H) : block_gain<Eigen::MatrixXd>(c, G, H);
}

// (S + Sᵀ) / 2 in place: the downdates keep S symmetric only up to rounding.
void symmetrize(Eigen::Ref<Eigen::MatrixXd> S) {
  for (Eigen::Index c = 0; c < S.cols(); ++c)
    for (Eigen::Index r = 0; r < c; ++r) S(r, c) = S(c, r) = 0.5 * (S(r, c) + S(c, r));
}

// P ← P − U M Uᵀ for U (p × k) and a symmetric M (k × k): with W = U M, entry (r, c) less
// ½ (W_r · U_c + U_r · W_c), both sums over the k terms in order. Its mirror (c, r) sums the
// same products in the same order, so a symmetric P stays exactly symmetric without a
// pass over its transpose (for p = 512 that pass cost more than the update). Column by
// column, on `threads` when p is large: each entry's arithmetic is its own.
void subtract_symmetric(Eigen::MatrixXd& P, const Eigen::MatrixXd& U, const Eigen::MatrixXd& M,
                        int threads) {
  const Eigen::MatrixXd W = U * M;
  const Eigen::Index p = P.rows(), k = U.cols();
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1 && p >= 256)
  for (Eigen::Index c = 0; c < p; ++c) {
    thread_local std::vector<double> sums;
    sums.assign(std::size_t(2 * p), 0.0);
    double* x = sums.data();
    double* y = x + p;
    for (Eigen::Index a = 0; a < k; ++a) {
      const double* w = W.col(a).data();
      const double* u = U.col(a).data();
      const double uc = u[c], wc = w[c];
      for (Eigen::Index r = 0; r < p; ++r) {
        x[r] += w[r] * uc;
        y[r] += u[r] * wc;
      }
    }
    double* out = P.col(c).data();
    for (Eigen::Index r = 0; r < p; ++r) out[r] -= 0.5 * (x[r] + y[r]);
  }
}

// Asks for the cache lines of n doubles from x on, ahead of their use.
void prefetch(const double* x, Eigen::Index n) {
  const char* bytes = reinterpret_cast<const char*>(x);
  for (std::size_t b = 0; b < std::size_t(n) * sizeof(double); b += 64)
    __builtin_prefetch(bytes + b);
}

Eigen::MatrixXd inverse_spd(const Eigen::MatrixXd& A) {
  Eigen::MatrixXd P = A.llt().solve(Eigen::MatrixXd::Identity(A.rows(), A.cols()));
  return 0.5 * (P + P.transpose());
}

}  // namespace

void validate(const GreedyDesignOptions& o) {
  if (!(o.ridge > 0) || !std::isfinite(o.ridge))
    throw ConfigError("GreedyDesignOptions::ridge = " + std::to_string(o.ridge) + "; must be > 0");
  if (o.threads < 1)
    throw ConfigError("GreedyDesignOptions::threads = " + std::to_string(o.threads) +
                      "; must be >= 1");
}

double absolute_ridge(const BlockFeatures& f, double relative) {
  const double n = double(f.candidates()), p = double(f.dimension());
  const double mean = n > 0 && p > 0 ? f.Phi.squaredNorm() / (n * p) : 0.0;
  return relative * (mean > 0 ? mean : 1.0);
}

GreedyDesign::GreedyDesign(const GreedyDesignOptions& o, const BlockFeatures& f,
                           const Eigen::MatrixXd& measured, const Eigen::MatrixXd& target)
    : o_(o), F_(f), k_(f.rows_per_candidate), n_(f.candidates()), p_(f.dimension()) {
  validate(o);
  if (k_ < 1 || f.Phi.rows() != n_ * k_)
    throw ConfigError("block features: " + std::to_string(f.Phi.rows()) +
                      " rows are not a whole number of blocks of " + std::to_string(k_));
  if (p_ == 0) throw ConfigError("block features: no columns");
  if (measured.size() && measured.cols() != p_)
    throw ConfigError("measured feature rows have " + std::to_string(measured.cols()) +
                      " columns, the candidates " + std::to_string(p_));
  if (o.criterion == DesignCriterion::Bait && (target.rows() != p_ || target.cols() != p_))
    throw ConfigError("bait needs a " + std::to_string(p_) + " x " + std::to_string(p_) +
                      " target second moment");
  lambda_ = absolute_ridge(f, o.ridge);
  Eigen::MatrixXd A = lambda_ * Eigen::MatrixXd::Identity(p_, p_);
  if (measured.rows()) A.selfadjointView<Eigen::Lower>().rankUpdate(measured.transpose());
  A = A.selfadjointView<Eigen::Lower>();
  P_ = inverse_spd(A);
  const bool bait = o.criterion == DesignCriterion::Bait;
  if (bait) {
    W_ = 0.5 * (target + target.transpose());
    // W = R Rᵀ (semidefinite is fine): bait tracks Φ_i A⁻¹ R, one power of A⁻¹, whose
    // downdates lose far less to cancellation than those of Φ_i A⁻¹ W A⁻¹ Φ_iᵀ would.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(W_);
    R_ = es.eigenvectors() * es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal();
  }
  lazy_ = o.lazy && !bait;
  factored_ = lazy_ && p_ <= kFactorMaxDim && k_ <= 8;
  gains_.resize(n_);
  G_.resize(k_, n_ * k_);
  if (lazy_) {
    applied_.assign(std::size_t(n_), 0);
    const Eigen::Index chunks = (n_ + kChunk - 1) / kChunk;
#pragma omp parallel for num_threads(o.threads) schedule(static) if (o.threads > 1)
    for (Eigen::Index c = 0; c < chunks; ++c) {
      const Eigen::Index lo = c * kChunk, hi = std::min(n_, lo + kChunk);
      // T = A⁻¹ Φᵀ for the chunk, in a buffer each thread keeps: a fresh one per chunk
      // would be fresh pages, and first touching memory is slow (for grad features 40
      // chunks of 15 MB). Without measurements A⁻¹ = I/λ: no p × p product, and T only
      // block by block.
      thread_local Eigen::MatrixXd T;
      if (measured.rows()) T.noalias() = P_ * f.Phi.middleRows(lo * k_, (hi - lo) * k_).transpose();
      for (Eigen::Index i = lo; i < hi; ++i) {
        auto G = G_.middleCols(i * k_, k_);
        const double* Ti = T.data() + (i - lo) * k_ * p_;
        if (!measured.rows()) {
          T = f.block(i).transpose() / lambda_;
          Ti = T.data();
        }
        dot_products(k_, k_, p_, Ti, p_, f.Phi.row(i * k_).data(), p_, G.data());
      }
      refresh_gains(lo, hi);
    }
    return;
  }
  if (bait) E_.resize(n_ * k_, p_);
  const Eigen::MatrixXd PR = bait ? Eigen::MatrixXd(P_ * R_) : Eigen::MatrixXd();
  const Eigen::Index chunks = (n_ + kChunk - 1) / kChunk;
#pragma omp parallel for num_threads(o.threads) schedule(static) if (o.threads > 1)
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index lo = c * kChunk, hi = std::min(n_, lo + kChunk);
    const auto rows = f.Phi.middleRows(lo * k_, (hi - lo) * k_);
    const Eigen::MatrixXd T = rows * P_;
    if (bait) E_.middleRows(lo * k_, (hi - lo) * k_).noalias() = rows * PR;
    for (Eigen::Index i = lo; i < hi; ++i)
      G_.middleCols(i * k_, k_) = T.middleRows((i - lo) * k_, k_) * f.block(i).transpose();
    refresh_gains(lo, hi);
  }
}

void GreedyDesign::refresh_gains(Eigen::Index lo, Eigen::Index hi) {
  const bool bait = o_.criterion == DesignCriterion::Bait;
  for (Eigen::Index i = lo; i < hi; ++i) {
    auto G = G_.middleCols(i * k_, k_);
    symmetrize(G);
    if (bait) {
      const auto Ei = E_.middleRows(i * k_, k_);
      gains_[i] = gain_of(o_.criterion, G, Ei * Ei.transpose());
    } else {
      gains_[i] = gain_of(o_.criterion, G, G);
    }
  }
}

double GreedyDesign::bring_up_to_date(Eigen::Index i) {
  Eigen::Index& applied = applied_[std::size_t(i)];
  const Eigen::Index due = updates_ - applied;
  auto G = G_.middleCols(i * k_, k_);
  if (due > 0) {
    const double* PhiT = F_.Phi.row(i * k_).data();  // Φ_i's rows, one run of memory
    // Scratch for either way, reused: no allocation per candidate (at most p × k).
    thread_local std::vector<double> buffer;
    if (factored_ && 2 * due * k_ > p_) {
      // Φ_i A⁻¹ Φ_iᵀ = X Xᵀ with X = Φ_i L, A⁻¹ = L Lᵀ.
      gram_of_lower_product(k_, p_, factor_.cols(), PhiT, factor_.data(), G.data());
    } else if (due * k_ <= p_) {
      // Φ_i A_t⁻¹ Φ_iᵀ = Φ_i A_{t-1}⁻¹ Φ_iᵀ − (Φ_i U_t) M_t (Φ_i U_t)ᵀ for each update due.
      // Products with the k-row block on the right: k is too few rows for the kernels.
      buffer.resize(std::size_t(due * k_ * k_));
      const Eigen::Map<Eigen::MatrixXd> Zt(buffer.data(), due * k_, k_);
      dot_products(due * k_, k_, p_, U_history_.row(applied * k_).data(), p_, PhiT, p_,
                   buffer.data());
      for (Eigen::Index t = 0; t < due; ++t) {
        const auto Z = Zt.middleRows(t * k_, k_);  // (Φ_i U_t)ᵀ
        const auto M = M_history_.middleCols((applied + t) * k_, k_);
        if (k_ <= 8) {
          const Small ZM = Z.transpose() * M;
          G.noalias() -= ZM * Z;
        } else {
          G.noalias() -= Z.transpose() * M * Z;
        }
      }
    } else {
      // T = A⁻¹ Φ_iᵀ (P_ is symmetric: its columns are its rows), then Φ_i T.
      buffer.resize(std::size_t(p_ * k_));
      dot_products(p_, k_, p_, P_.data(), p_, PhiT, p_, buffer.data());
      dot_products(k_, k_, p_, PhiT, p_, buffer.data(), p_, G.data());
    }
    symmetrize(G);
    applied = updates_;
  }
  return gains_[i] = gain_of(o_.criterion, G, G);
}

void GreedyDesign::refresh(const std::vector<Eigen::Index>& candidates) {
  if (!lazy_) throw ConfigError("GreedyDesign: refreshing a batch needs a lazy design");
  const auto m = std::int64_t(candidates.size());
  recomputed_ += m;
  if (factored_ && factored_at_ != updates_) {
    // A⁻¹ = L Lᵀ once per update (O(p³), small p only), for the anew recomputations.
    const Eigen::LLT<Eigen::MatrixXd> llt(P_);
    const Eigen::Index pp = (p_ + kLanes - 1) / kLanes * kLanes;
    factor_.setZero(p_, pp);
    factor_.leftCols(p_) = llt.matrixL();
    factored_at_ = updates_;
    // A⁻¹ is positive definite (the ridge keeps it so); if rounding says otherwise, the
    // products through A⁻¹ itself from here on.
    if (llt.info() != Eigen::Success) factored_ = false;
  }
  // By size alone, never by thread count, so the bits are the same for any threads.
  if (double(m * k_) * double(p_ * p_) <= kParallelWork) {
    // Little arithmetic: no threads (a fork and join costs microseconds, and much more on
    // a loaded machine). Without the factor, one product for every stale block (a product
    // per block would spend its time packing A⁻¹, and the deferred terms theirs on small
    // temporaries); with it, each block through L on its own.
    std::vector<Eigen::Index> anew;  // those bring_up_to_date would recompute anew
    if (!factored_)
      for (Eigen::Index i : candidates)
        if ((updates_ - applied_[std::size_t(i)]) * k_ > p_) anew.push_back(i);
    if (!anew.empty()) {
      const auto cols = Eigen::Index(anew.size()) * k_;
      Eigen::MatrixXd stacked(p_, cols);  // [Φ_iᵀ ...]
      for (std::size_t j = 0; j < anew.size(); ++j)
        stacked.middleCols(Eigen::Index(j) * k_, k_) = F_.block(anew[j]).transpose();
      const Eigen::MatrixXd T = P_ * stacked;
      for (std::size_t j = 0; j < anew.size(); ++j) {
        const Eigen::Index i = anew[j];
        auto G = G_.middleCols(i * k_, k_);
        dot_products(k_, k_, p_, stacked.col(Eigen::Index(j) * k_).data(), p_,
                     T.col(Eigen::Index(j) * k_).data(), p_, G.data());
        symmetrize(G);
        applied_[std::size_t(i)] = updates_;
      }
    }
    // Each candidate's block is a random place in a pool's features (30 MB for 20 000
    // jacobian blocks): fetching the next one while the current is computed hides most of
    // the wait for memory, which otherwise costs as much as the arithmetic.
    for (std::size_t j = 0; j < candidates.size(); ++j) {
      if (j + 1 < candidates.size()) {
        const Eigen::Index next = candidates[j + 1];
        prefetch(F_.Phi.row(next * k_).data(), k_ * p_);
        prefetch(G_.col(next * k_).data(), k_ * k_);
      }
      bring_up_to_date(candidates[j]);
    }
    return;
  }
  // Each candidate's arithmetic is its own; their costs differ (by the updates due).
#pragma omp parallel for num_threads(o_.threads) schedule(dynamic, 1) if (o_.threads > 1)
  for (std::int64_t j = 0; j < m; ++j) bring_up_to_date(candidates[std::size_t(j)]);
}

double GreedyDesign::gain_of_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi) const {
  const Eigen::MatrixXd T = Phi * P_;
  const Eigen::MatrixXd G = T * Phi.transpose();
  if (o_.criterion == DesignCriterion::MaxDet) return gain_of(o_.criterion, G, G);
  const Eigen::MatrixXd H = T * W_ * T.transpose();
  return gain_of(o_.criterion, 0.5 * (G + G.transpose()), 0.5 * (H + H.transpose()));
}

void GreedyDesign::add_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi_j) { update(Phi_j, 1.0); }
void GreedyDesign::remove_block(const Eigen::Ref<const Eigen::MatrixXd>& Phi_j) {
  if (lazy_)
    throw ConfigError("GreedyDesign: a lazy design cannot remove measurements (lazy = false)");
  update(Phi_j, -1.0);
}

// A ← A + s Φ_jᵀΦ_j (s = ±1): A⁻¹ ← A⁻¹ − s U (I + s Φ_j U)⁻¹ Uᵀ with U = A⁻¹Φ_jᵀ, and the
// candidates' products by the same rank-k term. For s = −1, I − Φ_j A⁻¹ Φ_jᵀ is positive
// definite while A − Φ_jᵀΦ_j is (the ridge keeps it so).
void GreedyDesign::update(const Eigen::Ref<const Eigen::MatrixXd>& Phi_j, double sign) {
  if (Phi_j.rows() != k_ || Phi_j.cols() != p_)
    throw ConfigError("GreedyDesign: expected a " + std::to_string(k_) + " x " +
                      std::to_string(p_) + " block");
  const bool bait = o_.criterion == DesignCriterion::Bait;
  const Eigen::MatrixXd U = P_ * Phi_j.transpose();  // p × k
  Eigen::MatrixXd M = sign * (Phi_j * U);
  M = 0.5 * (M + M.transpose());
  M.diagonal().array() += 1.0;
  const Eigen::MatrixXd Minv = sign * inverse_spd(M);
  if (lazy_) {
    if (U_history_.rows() < (updates_ + 1) * k_) {  // grows by doubling
      const Eigen::Index n = std::max<Eigen::Index>(2 * U_history_.rows(), 16 * k_);
      U_history_.conservativeResize(n, p_);
      M_history_.conservativeResize(k_, n);
    }
    U_history_.middleRows(updates_ * k_, k_) = U.transpose();
    M_history_.middleCols(updates_ * k_, k_) = Minv;
    ++updates_;
    subtract_symmetric(P_, U, Minv, o_.threads);
    return;
  }
  const Eigen::MatrixXd UR =
      bait ? Eigen::MatrixXd(U.transpose() * R_) : Eigen::MatrixXd();  // k × p
  const Eigen::Index chunks = (n_ + kChunk - 1) / kChunk;
#pragma omp parallel for num_threads(o_.threads) schedule(static) if (o_.threads > 1)
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index lo = c * kChunk, hi = std::min(n_, lo + kChunk);
    const auto rows = F_.Phi.middleRows(lo * k_, (hi - lo) * k_);
    // Z = Φ_chunk U (block i: Φ_i A⁻¹ Φ_jᵀ) by the dot kernels, compiled for the active
    // instruction set: a tall product with k columns, where Eigen's would run the
    // baseline's kernel in a portable build.
    Eigen::MatrixXd Z(rows.rows(), k_);
    dot_products(rows.rows(), k_, p_, rows.data(), p_, U.data(), p_, Z.data());
    const Eigen::MatrixXd ZM = Z * Minv;
    for (Eigen::Index i = lo; i < hi; ++i)
      G_.middleCols(i * k_, k_).noalias() -=
          ZM.middleRows((i - lo) * k_, k_) * Z.middleRows((i - lo) * k_, k_).transpose();
    if (bait) E_.middleRows(lo * k_, (hi - lo) * k_).noalias() -= ZM * UR;
    refresh_gains(lo, hi);
  }
  subtract_symmetric(P_, U, Minv, o_.threads);
}

std::vector<Eigen::Index> greedy_picks(GreedyDesign& design, std::vector<std::uint8_t>& taken,
                                       Eigen::Index picks, double penalty, const Eigen::MatrixXd* Q,
                                       const Eigen::VectorXd* previous) {
  const Eigen::Index n = design.gains().size();
  if (Eigen::Index(taken.size()) != n)
    throw ConfigError("greedy_picks: the mask has " + std::to_string(taken.size()) +
                      " entries, the design " + std::to_string(n) + " candidates");
  std::vector<Eigen::Index> out;
  if (design.lazy()) {
    if (penalty > 0 && Q && previous)
      throw ConfigError("greedy_picks: a lazy design has no movement penalty (lazy = false)");
    // A max-heap of (bound, index), ties to the lower index; `fresh` marks the bounds
    // computed at the current pick, which are exact.
    if (n > std::numeric_limits<std::int32_t>::max() ||
        picks > std::numeric_limits<std::int32_t>::max())
      throw ConfigError("greedy_picks: a lazy design takes fewer than 2^31 candidates and picks");
    struct Entry {  // 16 bytes: the heap of a pool of 20 000 stays in cache
      double bound;
      std::int32_t i, fresh;
    };
    auto below = [](const Entry& a, const Entry& b) {
      return a.bound < b.bound || (a.bound == b.bound && a.i > b.i);
    };
    std::vector<Entry> heap;
    std::vector<Eigen::Index> batch;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!taken[std::size_t(i)]) heap.push_back({design.gains()[i], std::int32_t(i), -1});
    std::make_heap(heap.begin(), heap.end(), below);
    for (Eigen::Index t = 0; t < picks; ++t) {
      if (heap.empty())
        throw ConfigError("greedy_picks: no candidate left for pick " + std::to_string(t + 1));
      // Recompute the stale bounds on top a batch at a time (in parallel); the batch's size
      // is fixed, so which candidates get recomputed when does not depend on the threads.
      while (heap.front().fresh != t) {
        batch.clear();
        while (!heap.empty() && heap.front().fresh != t &&
               Eigen::Index(batch.size()) < kRefreshBatch) {
          std::pop_heap(heap.begin(), heap.end(), below);
          batch.push_back(heap.back().i);
          heap.pop_back();
        }
        design.refresh(batch);
        for (Eigen::Index i : batch) {
          heap.push_back({design.gains()[i], std::int32_t(i), std::int32_t(t)});
          std::push_heap(heap.begin(), heap.end(), below);
        }
      }
      std::pop_heap(heap.begin(), heap.end(), below);
      const Eigen::Index best = heap.back().i;
      heap.pop_back();
      taken[std::size_t(best)] = 1;
      out.push_back(best);
      design.add(best);
    }
    return out;
  }
  Eigen::VectorXd prev = previous ? *previous : Eigen::VectorXd();
  for (Eigen::Index t = 0; t < picks; ++t) {
    const bool penalized = penalty > 0 && Q && prev.size() == Q->rows();
    Eigen::Index best = -1;
    double best_value = -std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < n; ++i) {
      if (taken[std::size_t(i)]) continue;
      const double v = design.gains()[i] - (penalized ? penalty * (Q->col(i) - prev).norm() : 0.0);
      if (best < 0 || v > best_value) best = i, best_value = v;
    }
    if (best < 0)
      throw ConfigError("greedy_picks: no candidate left for pick " + std::to_string(t + 1));
    taken[std::size_t(best)] = 1;
    out.push_back(best);
    if (Q) prev = Q->col(best);
    design.add(best);
  }
  return out;
}

Eigen::Index exchange_picks(GreedyDesign& design, std::vector<std::uint8_t>& taken,
                            std::vector<Eigen::Index>& picks, int max_passes) {
  const Eigen::Index n = design.gains().size();
  if (Eigen::Index(taken.size()) != n)
    throw ConfigError("exchange_picks: the mask has " + std::to_string(taken.size()) +
                      " entries, the design " + std::to_string(n) + " candidates");
  Eigen::Index swaps = 0;
  for (int pass = 0; pass < max_passes; ++pass) {
    Eigen::Index swapped = 0;
    for (Eigen::Index& j : picks) {
      design.remove(j);
      taken[std::size_t(j)] = 0;
      const Eigen::VectorXd& g = design.gains();
      Eigen::Index best = j;
      const double threshold = g[j] + 1e-12 * std::abs(g[j]);
      for (Eigen::Index i = 0; i < n; ++i)
        if (!taken[std::size_t(i)] && g[i] > threshold && (best == j || g[i] > g[best])) best = i;
      if (best != j) ++swapped;
      j = best;
      taken[std::size_t(j)] = 1;
      design.add(j);
    }
    swaps += swapped;
    if (swapped == 0) break;
  }
  return swaps;
}

}  // namespace alcal

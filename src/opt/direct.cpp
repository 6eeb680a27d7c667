#include "alcal/opt/direct.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <queue>
#include <vector>

#include "alcal/core/error.hpp"

namespace alcal {

std::string to_string(StopReason why) {
  switch (why) {
    case StopReason::EvaluationBudget:
      return "evaluation budget";
    case StopReason::IterationBudget:
      return "iteration budget";
    case StopReason::TimeBudget:
      return "time budget";
    case StopReason::TargetReached:
      return "target value reached";
    case StopReason::NoRectangleLeft:
      return "no rectangle left to divide";
  }
  return "?";
}

void validate(const DirectOptions& o) {
  if (!(o.epsilon >= 0 && std::isfinite(o.epsilon)))
    throw ConfigError("DirectOptions::epsilon = " + std::to_string(o.epsilon) + "; must be >= 0");
  if (!(o.epsilon_abs >= 0 && std::isfinite(o.epsilon_abs)))
    throw ConfigError("DirectOptions::epsilon_abs = " + std::to_string(o.epsilon_abs) +
                      "; must be >= 0");
  if (!(o.max_seconds >= 0))
    throw ConfigError("DirectOptions::max_seconds = " + std::to_string(o.max_seconds) +
                      "; must be >= 0");
  if (o.max_evaluations <= 0 && o.max_iterations <= 0 && o.max_seconds <= 0 &&
      o.target_value == -std::numeric_limits<double>::infinity())
    throw ConfigError(
        "DirectOptions: no stopping rule (set max_evaluations, max_iterations, max_seconds or "
        "target_value)");
}

namespace {

// Sides are 3^-level; past this level a side is below double resolution on the unit cube.
constexpr int kMaxSideLevel = 33;

// A rectangle of the unit cube: its center, the level of each side, f at the center.
// Rectangles of one size group are ordered by (f, seq): seq is the insertion count, so
// equal values keep their insertion order (new ones after old ones, as in DIRECT 2.0);
// negative seqs place a rectangle before its equals (see insert_pair).
struct Entry {
  double f;
  long seq;
  long rect;
  bool operator>(const Entry& o) const { return f > o.f || (f == o.f && seq > o.seq); }
};
using Group = std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>>;

struct Stop {
  StopReason why;
};

// Append-only rows of `width` values, in blocks of 2^14 rows. Growing never moves what is
// stored, unlike a vector, whose doublings copy the whole store into a second allocation
// beside the first: at 10^7 rectangles those copies and the page faults of the fresh
// memory took half of DIRECT's time, and more the longer it ran (docs/experiments.md).
template <class T>
class RowBlocks {
 public:
  explicit RowBlocks(int width) : width_(width) {}
  T* row(long r) { return blocks_[std::size_t(r >> kShift)].get() + (r & kMask) * width_; }
  long append(const T* values) {
    if ((size_ & kMask) == 0)  // uninitialized: a row is written before it is read
      blocks_.push_back(std::make_unique_for_overwrite<T[]>(std::size_t(kRows * width_)));
    std::copy(values, values + width_, row(size_));
    return size_++;
  }
  long size() const { return size_; }

 private:
  static constexpr int kShift = 14;
  static constexpr long kRows = 1L << kShift, kMask = kRows - 1;
  std::vector<std::unique_ptr<T[]>> blocks_;
  long size_ = 0;
  long width_;
};

class Direct {
 public:
  Direct(const Objective& f, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
         const DirectOptions& o)
      : f_(f),
        o_(o),
        n_(static_cast<int>(lower.size())),
        x_(n_),
        c1_(n_),
        c2_(n_),
        centers_(n_),
        sides_(n_) {
    for (int i = 0; i < n_; ++i) {
      c1_[i] = upper[i] - lower[i];
      c2_[i] = lower[i] / c1_[i];
    }
    double p = 1;
    for (int k = 0; k <= kMaxSideLevel + 1; ++k, p *= 3) {
      third_.push_back(k == 0 ? 1.0 : 1.0 / p);
      pow3_.push_back(p);
    }
    for (int j = 0; j < n_; ++j) half_diag_.push_back(std::sqrt(n_ - j + j / 9.) * .5);
    start_ = std::chrono::steady_clock::now();
  }

  DirectResult run() {
    DirectResult r;
    try {
      initialize();
      iterations_ = 1;
      while (true) {
        if (o_.max_iterations > 0 && iterations_ >= o_.max_iterations)
          throw Stop{StopReason::IterationBudget};
        if (!iterate()) throw Stop{StopReason::NoRectangleLeft};
        ++iterations_;
        if (best_f_ <= o_.target_value) throw Stop{StopReason::TargetReached};
      }
    } catch (const Stop& s) {
      r.why = s.why;
    }
    r.evaluations = evals_;
    r.iterations = iterations_;
    r.f = best_f_;
    r.x = Eigen::VectorXd(n_);
    if (best_rect_ >= 0)
      for (int i = 0; i < n_; ++i) r.x[i] = (center(best_rect_)[i] + c2_[i]) * c1_[i];
    else
      r.x = (Eigen::Map<const Eigen::VectorXd>(c1_.data(), n_).array() *
             (0.5 + Eigen::Map<const Eigen::VectorXd>(c2_.data(), n_).array()))
                .matrix();
    return r;
  }

 private:
  double* center(long r) { return centers_.row(r); }
  std::uint8_t* sides(long r) { return sides_.row(r); }
  double& f_value(long r) { return *f_values_.row(r); }
  char& feasible(long r) { return *feasible_.row(r); }

  int min_side(long r) {
    const std::uint8_t* s = sides(r);
    return *std::min_element(s, s + n_);
  }
  // Size-group index: Jones k·n + j (j sides one level below the longest, k), DIRECT-L k.
  int group_of(long r) {
    const int k = min_side(r);
    if (o_.mode == DirectMode::LocallyBiased) return k;
    int j = 0;
    for (int i = 0; i < n_; ++i) j += sides(r)[i] != k;
    return k * n_ + j;
  }
  double size_of_group(int g) const {
    if (o_.mode == DirectMode::LocallyBiased) return third_[std::size_t(g)];
    return half_diag_[std::size_t(g % n_)] / pow3_[std::size_t(g / n_)];
  }

  long new_rect(const double* c, const std::uint8_t* s) {
    const double f = 0;
    const char ok = 0;
    f_values_.append(&f);
    feasible_.append(&ok);
    sides_.append(s);
    return centers_.append(c);
  }

  // Evaluates rectangle r's center; the budget and the clock are checked before each
  // evaluation, so a run stops at exactly max_evaluations.
  void evaluate(long r) {
    if (o_.max_evaluations > 0 && evals_ >= o_.max_evaluations)
      throw Stop{StopReason::EvaluationBudget};
    if (o_.max_seconds > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() >=
            o_.max_seconds)
      throw Stop{StopReason::TimeBudget};
    const double* c = center(r);
    for (int i = 0; i < n_; ++i) x_[i] = (c[i] + c2_[i]) * c1_[i];
    const double v = f_(x_);
    ++evals_;
    // NaN and ±Inf: the point is infeasible; it sorts last and never enters the hull.
    const bool ok = std::isfinite(v);
    f_value(r) = ok ? v : std::numeric_limits<double>::infinity();
    feasible(r) = ok;
    if (ok && v < best_f_) {
      best_f_ = v;
      best_rect_ = r;
    }
  }

  Group& group_for(long r) {
    const int g = group_of(r);
    if (g >= int(groups_.size())) groups_.resize(std::size_t(g) + 1);
    return groups_[std::size_t(g)];
  }
  void insert(long r) { group_for(r).push({f_value(r), seq_++, r}); }

  // The pair (c+δe_i, c-δe_i) of one dimension, as DIRECT 2.0's DIRInsertList orders it:
  // each after the rectangles of equal value, except that when c+δe_i becomes the new
  // head and c-δe_i ties the old head, c-δe_i goes before the old head.
  void insert_pair(long plus, long minus) {
    Group& q = group_for(plus);
    const double fp = f_value(plus), fm = f_value(minus);
    const bool before_head = !q.empty() && fm >= fp && fp < q.top().f && fm == q.top().f;
    insert(plus);
    if (before_head)
      q.push({fm, front_seq_--, minus});
    else
      insert(minus);
  }

  // Samples c ± δe_i along every longest side i of r (increasing i, + before -), then
  // trisects in increasing order of w_i = min(f+, f-), stably; inserts the pieces.
  void divide(long r) {
    const int k = min_side(r);
    const double delta = third_[std::size_t(k) + 1];
    std::vector<int>& dims = dims_;
    dims.clear();
    for (int i = 0; i < n_; ++i)
      if (sides(r)[i] == k) dims.push_back(i);
    std::vector<long>& made = made_;
    made.clear();
    for (int i : dims) {
      for (double sign : {1.0, -1.0}) {
        const long p = new_rect(center(r), sides(r));  // rows never move: r's stay valid
        center(p)[i] = center(r)[i] + sign * delta;
        made.push_back(p);
      }
    }
    for (long p : made) evaluate(p);
    order_.resize(dims.size());
    for (std::size_t a = 0; a < dims.size(); ++a) order_[a] = a;
    std::stable_sort(order_.begin(), order_.end(), [&](std::size_t a, std::size_t b) {
      return std::min(f_value(made[2 * a]), f_value(made[2 * a + 1])) <
             std::min(f_value(made[2 * b]), f_value(made[2 * b + 1]));
    });
    // The dimension of rank t shrinks the center and the pairs of rank >= t.
    for (std::size_t t = 0; t < order_.size(); ++t) {
      const int dim = dims[order_[t]];
      sides(r)[dim] = std::uint8_t(k + 1);
      for (std::size_t u = t; u < order_.size(); ++u) {
        sides(made[2 * order_[u]])[dim] = std::uint8_t(k + 1);
        sides(made[2 * order_[u] + 1])[dim] = std::uint8_t(k + 1);
      }
    }
    for (std::size_t a = 0; a < dims.size(); ++a) insert_pair(made[2 * a], made[2 * a + 1]);
    insert(r);
  }

  void initialize() {
    std::vector<double> c(std::size_t(n_), 0.5);
    std::vector<std::uint8_t> s(std::size_t(n_), 0);
    const long root = new_rect(c.data(), s.data());
    evaluate(root);
    divide(root);
  }

  // One iteration: potentially optimal rectangles by the lower-right convex hull of
  // the group heads (Jones et al. 1993, Eq. 4.8–4.9, with Gablonsky's tests), then
  // their division, largest first. Returns false when nothing can be divided.
  bool iterate() {
    heads_.clear();
    for (int g = 0; g < int(groups_.size()); ++g) {
      Group& q = groups_[std::size_t(g)];
      if (q.empty() || g / (o_.mode == DirectMode::Jones ? n_ : 1) >= kMaxSideLevel) continue;
      heads_.push_back({g, q.top()});
    }
    if (heads_.empty()) return false;
    chosen_.clear();
    if (best_rect_ < 0) {  // no feasible point yet: divide the largest rectangle
      chosen_.push_back(pop(heads_.front().group));
    } else {
      feasible_heads_.clear();
      for (const Head& h : heads_)
        if (feasible(h.entry.rect)) feasible_heads_.push_back(h);
      const auto& H = feasible_heads_;
      std::vector<char>& keep = keep_;
      keep.assign(H.size(), 1);
      const double threshold =
          std::min(best_f_ - o_.epsilon * std::fabs(best_f_), best_f_ - o_.epsilon_abs);
      for (int j = int(H.size()) - 1; j >= 0; --j) {
        const double fj = H[std::size_t(j)].entry.f, dj = size_of_group(H[std::size_t(j)].group);
        double k_up = HUGE_VAL, k_low = 0;
        bool reject = false;
        for (int i = 0; i < j && !reject; ++i) {  // larger rectangles
          const double slope =
              (H[std::size_t(i)].entry.f - fj) / (size_of_group(H[std::size_t(i)].group) - dj);
          if (slope <= 0) reject = true;
          k_up = std::min(k_up, slope);
        }
        for (int i = j + 1; i < int(H.size()) && !reject; ++i) {  // smaller ones that survived
          if (!keep[std::size_t(i)]) continue;
          const double slope =
              (H[std::size_t(i)].entry.f - fj) / (size_of_group(H[std::size_t(i)].group) - dj);
          if (slope <= 0) reject = true;
          k_low = std::max(k_low, slope);
        }
        if (!reject && (k_low > k_up || fj - k_up * dj > threshold)) reject = true;
        keep[std::size_t(j)] = !reject;
      }
      std::vector<long> followers;
      for (std::size_t j = 0; j < H.size(); ++j) {
        if (!keep[j]) continue;
        const Entry head = pop(H[j].group);
        chosen_.push_back(head);
        // Jones: every rectangle of the group tied with the head is divided too.
        Group& q = groups_[std::size_t(H[j].group)];
        while (o_.mode == DirectMode::Jones && !q.empty() && q.top().f - head.f <= 1e-13) {
          followers.push_back(q.top().rect);
          q.pop();
        }
      }
      for (long r : followers) chosen_.push_back({0, 0, r});
    }
    for (const Entry& e : chosen_) divide(e.rect);
    return true;
  }

  Entry pop(int g) {
    Group& q = groups_[std::size_t(g)];
    const Entry e = q.top();
    q.pop();
    return e;
  }

  struct Head {
    int group;
    Entry entry;
  };

  const Objective& f_;
  DirectOptions o_;
  int n_;
  Eigen::VectorXd x_;
  std::vector<double> c1_, c2_, third_, pow3_, half_diag_;
  RowBlocks<double> centers_;
  RowBlocks<std::uint8_t> sides_;
  RowBlocks<double> f_values_{1};
  RowBlocks<char> feasible_{1};
  std::vector<Group> groups_;
  std::vector<Head> heads_, feasible_heads_;
  std::vector<Entry> chosen_;
  std::vector<char> keep_;
  std::vector<int> dims_;
  std::vector<long> made_;
  std::vector<std::size_t> order_;
  long seq_ = 0, front_seq_ = -1, evals_ = 0, iterations_ = 0, best_rect_ = -1;
  double best_f_ = std::numeric_limits<double>::infinity();
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

DirectResult direct_minimize(const Objective& f, const Eigen::VectorXd& lower,
                             const Eigen::VectorXd& upper, const DirectOptions& options) {
  validate(options);
  if (lower.size() != upper.size() || lower.size() == 0)
    throw ConfigError("direct_minimize: lower and upper bounds must have the same, non-zero size");
  for (Eigen::Index i = 0; i < lower.size(); ++i)
    if (!(lower[i] < upper[i]) || !std::isfinite(lower[i]) || !std::isfinite(upper[i]))
      throw ConfigError("direct_minimize: bound " + std::to_string(i) +
                        ": need finite lower < upper");
  return Direct(f, lower, upper, options).run();
}

}  // namespace alcal

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/sampling.hpp"
#ifdef ALCAL_HAVE_NLOPT  // not in cross builds (tools/cross-test)
#include "alcal/opt/nlopt_direct.hpp"
#endif
#include "alcal/select/query_selector.hpp"

using namespace alcal;

namespace {
double min_distance(const Eigen::VectorXd& q, const Eigen::MatrixXd& T) {
  double m = std::numeric_limits<double>::infinity();
  for (Eigen::Index c = 0; c < T.cols(); ++c) m = std::min(m, (T.col(c) - q).norm());
  return m;
}
Model query_model(Rng& rng) {
  return Model{Mlp<float>(MlpConfig{{7, 16, 7}, Activation::Relu, 0.5}, rng),
               Standardizer::fit(Eigen::MatrixXd::Random(7, 50)),
               Standardizer::fit(Eigen::MatrixXd::Random(7, 50))};
}
}  // namespace

TEST_CASE("query-synthesis GSx beats 10^5 random candidates and stays in the box") {
  const DhChain robot = default_robot();
  Rng rng(4);
  const Eigen::MatrixXd TQ = sample_configurations(robot, 30, rng);
  const Eigen::MatrixXd TY = robot.forward_batch(TQ);
  QueryOptions o;
  o.method = Method::Gsx;
  const Selection s =
      synthesize_queries(o, robot.lower(), robot.upper(), {&TQ, &TY, nullptr, nullptr}, 1, rng);
  const Eigen::VectorXd q = s.Q.col(0);
  CHECK(robot.first_outside_limits(q.data()) == -1);
  const Eigen::MatrixXd candidates = sample_configurations(robot, 100000, rng);
  double best_random = 0;
  for (Eigen::Index c = 0; c < candidates.cols(); ++c)
    best_random = std::max(best_random, min_distance(candidates.col(c), TQ));
  CHECK(min_distance(q, TQ) >= best_random);
}

TEST_CASE(
    "query-synthesis batches: every method, our DIRECT or NLopt's, in the box and deterministic") {
  const DhChain robot = default_robot();
  Rng data_rng(2);
  const Model model = query_model(data_rng);
  const Eigen::MatrixXd TQ = sample_configurations(robot, 10, data_rng),
                        TY = robot.forward_batch(TQ);
  for (Method m : {Method::Random, Method::Gsx, Method::Igs, Method::Mcd}) {
    CAPTURE(to_string(m));
    QueryOptions o;
    o.method = m;
    o.direct.max_evaluations = 300;
    Selection runs[2];
    for (int rep = 0; rep < 2; ++rep) {
      SimulatedLabeler labeler(robot, {}, 9);
      Rng rng(11);
      runs[rep] =
          synthesize_queries(o, robot.lower(), robot.upper(), {&TQ, &TY, &model, &labeler}, 4, rng);
    }
    CHECK(runs[0].Q == runs[1].Q);
    for (Eigen::Index c = 0; c < 4; ++c)
      CHECK(robot.first_outside_limits(runs[0].Q.col(c).data()) == -1);
    if (m == Method::Gsx || m == Method::Mcd) {
      // The two picks of a batch differ (GSx moves away from B; McD uses new masks per query).
      CHECK(runs[0].Q.col(1) != runs[0].Q.col(2));
    }
    if (m == Method::Igs)
      CHECK((runs[0].Y - robot.forward_batch(runs[0].Q)).cwiseAbs().maxCoeff() < 1e-9);
#ifdef ALCAL_HAVE_NLOPT
    // NLopt's ORIG_DIRECT as the backend gives the same picks on a budget it meets exactly
    // (it checks its budget at the end of an iteration; ours stops inside).
    if (m == Method::Gsx) {
      o.direct.max_iterations = 5;
      o.direct.max_evaluations = 0;
      Rng r1(11), r2(11);
      const Selection a =
          synthesize_queries(o, robot.lower(), robot.upper(), {&TQ, &TY, nullptr, nullptr}, 2, r1);
      o.minimizer = [](const Objective& f, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                       DirectOptions d) {
        // NLopt stops at the end of the first iteration with more than maxeval
        // evaluations: ask for one fewer than our 5 iterations used.
        DirectOptions probe = d;
        probe.max_iterations = 5;
        probe.max_evaluations = 0;
        d.max_iterations = 0;
        d.max_evaluations = direct_minimize(f, lo, hi, probe).evaluations - 1;
        return nlopt_direct_minimize(f, lo, hi, d);
      };
      const Selection b =
          synthesize_queries(o, robot.lower(), robot.upper(), {&TQ, &TY, nullptr, nullptr}, 2, r2);
      // NLopt maps its best point back with another rounding: equal to the last bits.
      CHECK((a.Q - b.Q).cwiseAbs().maxCoeff() < 1e-12);
    }
#endif
  }
}

TEST_CASE("query synthesis rejects missing models and labelers") {
  const DhChain robot = default_robot();
  Rng rng(1);
  QueryOptions o;
  o.method = Method::Mcd;
  CHECK_THROWS_WITH_AS(synthesize_queries(o, robot.lower(), robot.upper(), {}, 2, rng),
                       "mcd needs a model (SelectionInputs::model)", ConfigError);
  o.method = Method::Gsx;
  CHECK_THROWS_WITH_AS(synthesize_queries(o, robot.lower(), robot.upper(), {}, 0, rng),
                       "batch size k = 0; must be >= 1", ConfigError);
}

// How accurately the 7-256-128-64-7 network learns the nominal iCub arm from pretraining
// alone, for the settings the default preset chose between: the hidden activation, the
// input features, the quaternion targets' branch, the number of epochs. One CSV row a
// variant on standard output (tools/pretrain-study makes the docs' table from it).
//
// Usage: alcal-pretrain-study [--quick]   (--quick: 2000 samples, 5 epochs; a smoke run)
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "alcal/calib/metrics.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/kinematics/quaternion_lift.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/trainer.hpp"

using namespace alcal;

namespace {

struct Variant {
  const char* name;
  Activation activation;
  InputFeatures features;
  bool continuous_quaternions;
  int epochs;
};

// Mean errors over the test poses whose (canonical) qw is below 0.2, near the jump of
// the qw >= 0 branch, and over the rest.
struct SplitErrors {
  PoseErrors all, near_jump, rest;
  Eigen::Index near_jump_count = 0;
};
SplitErrors split_errors(const Eigen::MatrixXd& P, const Eigen::MatrixXd& Y) {
  std::vector<Eigen::Index> near, rest;
  for (Eigen::Index k = 0; k < Y.cols(); ++k) (Y(3, k) < 0.2 ? near : rest).push_back(k);
  SplitErrors e;
  e.all = pose_errors(P, Y);
  e.near_jump = pose_errors(P(Eigen::all, near), Y(Eigen::all, near));
  e.rest = pose_errors(P(Eigen::all, rest), Y(Eigen::all, rest));
  e.near_jump_count = Eigen::Index(near.size());
  return e;
}

double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const long samples = quick ? 2000 : 20000;
  const DhChain chain = default_robot();
  // The default preset's pretraining (Adam 3e-3, cosine to 1 %, batch 64, no dropout in
  // training) and its sample counts; seeds fixed, the same samples for every variant.
  Rng standardizer_rng(11), pretrain_rng(12), test_rng(13);
  const Eigen::MatrixXd Qs = sample_configurations(chain, 1000, standardizer_rng);
  const Eigen::MatrixXd Qp = sample_configurations(chain, samples, pretrain_rng);
  const Eigen::MatrixXd Qt = sample_configurations(chain, 1000, test_rng);
  const Eigen::MatrixXd Ys = chain.forward_batch(Qs), Yp = chain.forward_batch(Qp),
                        Yt = chain.forward_batch(Qt);
  Eigen::MatrixXd Ys_lifted = Ys, Yp_lifted = Yp;
  lift_quaternions(chain, Qs, Ys_lifted);
  lift_quaternions(chain, Qp, Yp_lifted);

  const std::vector<Variant> variants = {
      {"relu", Activation::Relu, InputFeatures::Angles, false, 100},
      {"relu + continuous q", Activation::Relu, InputFeatures::Angles, true, 100},
      {"relu + sin/cos + continuous q", Activation::Relu, InputFeatures::SinCos, true, 100},
      {"tanh", Activation::Tanh, InputFeatures::Angles, false, 100},
      {"tanh + sin/cos + continuous q", Activation::Tanh, InputFeatures::SinCos, true, 100},
      {"tanh + continuous q (the default preset)", Activation::Tanh, InputFeatures::Angles, true,
       75},
      {"tanh + continuous q", Activation::Tanh, InputFeatures::Angles, true, 50},
      {"tanh + continuous q", Activation::Tanh, InputFeatures::Angles, true, 100},
  };
  std::printf(
      "variant,activation,features,quaternions,samples,epochs,position_mm,geodesic_deg,"
      "near_jump_poses,near_jump_geodesic_deg,rest_geodesic_deg,cpu_seconds\n");
  for (const Variant& v : variants) {
    MlpConfig config;
    config.activation = v.activation;
    config.dropout = 0.05;
    config.sizes.front() = v.features == InputFeatures::SinCos ? 2 * chain.dof() : chain.dof();
    Rng init(14), shuffle(15);
    const Eigen::MatrixXd& targets_s = v.continuous_quaternions ? Ys_lifted : Ys;
    const Eigen::MatrixXd& targets_p = v.continuous_quaternions ? Yp_lifted : Yp;
    Model m{Mlp<float>(config, init), Standardizer::fit(Qs), Standardizer::fit(targets_s)};
    m.features = v.features;
    m.input = Standardizer::fit(m.input_features(Qs));
    TrainOptions o;
    o.epochs = quick ? 5 : v.epochs;
    o.batch_size = 64;
    o.learning_rate = 3e-3;
    o.dropout = false;
    o.schedule = LrSchedule::Cosine;
    o.cosine_floor = 0.01;
    Adam<float> adam(m.net.num_params(), AdamOptions{});
    const double start = cpu_seconds();
    train(m.net, adam, m.standardize_inputs(Qp), m.standardize_outputs(targets_p), o, shuffle);
    const double cpu = cpu_seconds() - start;
    const SplitErrors e = split_errors(m.predict_poses(Qt), Yt);
    std::printf("%s,%s,%s,%s,%ld,%d,%.4f,%.4f,%ld,%.4f,%.4f,%.2f\n", v.name,
                v.activation == Activation::Tanh ? "tanh" : "relu",
                v.features == InputFeatures::SinCos ? "sin/cos" : "angles",
                v.continuous_quaternions ? "continuous" : "qw>=0", samples, o.epochs,
                e.all.position_mm, e.all.geodesic_deg, long(e.near_jump_count),
                e.near_jump.geodesic_deg, e.rest.geodesic_deg, cpu);
    std::fflush(stdout);
  }
}

// alcal.Model, alcal.train, alcal.presets
#include <optional>

#include "alcal/calib/preset.hpp"
#include "alcal/calib/training.hpp"
#include "alcal/core/error.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/model/model.hpp"
#include "alcal/nn/mc_dropout.hpp"
#include "alcal/nn/trainer.hpp"
#include "bindings.hpp"
#include "convert.hpp"

namespace alcal::python {

using namespace pybind11::literals;

namespace {

const DhChain& robot_or_default(const std::optional<DhChain>& robot,
                                std::optional<DhChain>& storage) {
  if (robot) return *robot;
  storage = default_robot();
  return *storage;
}

void check_joints(const Model& model, const DhChain& robot) {
  if (model.joints() != robot.dof())
    throw py::value_error("the model takes " + std::to_string(model.joints()) + " joints, robot '" +
                          robot.name() + "' has " + std::to_string(robot.dof()));
}

void check_threads(int threads) {
  if (threads < 1 || threads > 256)
    throw py::value_error("threads: must be in [1, 256], got " + std::to_string(threads));
}

Columns model_inputs(const Model& model, py::object q, const std::optional<DhChain>& robot,
                     bool clamp) {
  std::optional<DhChain> storage;
  const DhChain& r = robot_or_default(robot, storage);
  check_joints(model, r);
  return read_angles(q, r, "q", clamp);
}

py::array predict(const Model& model, py::object q, const std::optional<DhChain>& robot, bool clamp,
                  int threads, bool clip) {
  check_threads(threads);
  Columns in = model_inputs(model, q, robot, clamp);
  Eigen::MatrixXd Y;
  {
    py::gil_scoped_release nogil;
    Y = model.predict_poses(in.values, threads, clip);
  }
  return to_rows(std::move(Y), in.single);
}

py::tuple mc_predict(const Model& model, py::object q, int passes, std::uint64_t key,
                     const std::optional<DhChain>& robot, bool clamp, int threads) {
  check_threads(threads);
  if (passes < 2)
    throw py::value_error("passes: needs at least 2 stochastic passes, got " +
                          std::to_string(passes));
  Columns in = model_inputs(model, q, robot, clamp);
  Eigen::MatrixXd mean, std;
  {
    py::gil_scoped_release nogil;
    Eigen::MatrixXf m, s;
    mc_dropout(model.net, model.standardize_inputs(in.values), {passes, key, threads}, m, s);
    mean = model.output.invert(m.cast<double>());
    std = s.cast<double>().array().colwise() * model.output.std.array();
  }
  return py::make_tuple(to_rows(std::move(mean), in.single), to_rows(std::move(std), in.single));
}

py::array uncertainty(const Model& model, py::object q, int passes, std::uint64_t key,
                      const std::optional<DhChain>& robot, bool clamp, int threads) {
  check_threads(threads);
  if (passes < 2)
    throw py::value_error("passes: needs at least 2 stochastic passes, got " +
                          std::to_string(passes));
  Columns in = model_inputs(model, q, robot, clamp);
  Eigen::MatrixXd u;
  {
    py::gil_scoped_release nogil;
    u = mc_dropout_uncertainty(model.net, model.standardize_inputs(in.values),
                               {passes, key, threads})
            .cast<double>()
            .transpose();
  }
  if (in.single) return to_rows(std::move(u), true);
  Eigen::MatrixXd column = u;  // 1 × N → (N,)
  auto* owner = new Eigen::MatrixXd(std::move(column));
  py::capsule release(owner, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
  return py::array_t<double>({owner->cols()}, {py::ssize_t(sizeof(double))}, owner->data(),
                             release);
}

// `alcal train` (the same library function, calib/training.hpp): a new network (pretraining
// settings of the preset) or a copy of `model` trained further (calibration settings), or a
// new hybrid model correcting `hybrid`.
Model py_train(py::object q, py::object poses, std::uint64_t seed,
               const std::optional<Model>& start, const std::string& preset_name,
               const std::optional<DhChain>& hybrid, const std::optional<DhChain>& robot_arg,
               std::optional<int> epochs, std::optional<int> batch, std::optional<double> lr,
               py::object validation, int patience, int threads, py::object progress) {
  check_threads(threads);
  if (start && hybrid)
    throw py::value_error("train: give either model (to continue) or hybrid (a new hybrid model)");
  if (epochs && (*epochs < 0 || *epochs > 1000000))
    throw py::value_error("epochs: must be in [0, 1000000]");
  if (batch && *batch < 1) throw py::value_error("batch: must be at least 1");
  if (lr && !(*lr > 0)) throw py::value_error("lr: must be a positive number");
  if (patience < 0) throw py::value_error("patience: must be >= 0");
  (void)preset_by_name(preset_name);  // an unknown preset fails before the arrays are read
  std::optional<DhChain> storage;
  const DhChain& robot = robot_or_default(robot_arg, storage);
  const Columns Q = read_angles(q, robot, "q"), Y = read_poses(poses, "poses");
  if (Q.values.cols() != Y.values.cols())
    throw py::value_error("q has " + std::to_string(Q.values.cols()) + " rows but poses has " +
                          std::to_string(Y.values.cols()));
  if (Q.values.cols() < 2) throw py::value_error("train: needs at least 2 labeled configurations");
  Columns Qv, Yv;
  if (!validation.is_none()) {
    const auto pair = setting_cast<py::tuple>(validation, "validation", "a (q, poses) tuple");
    if (pair.size() != 2) throw py::value_error("validation: expected a (q, poses) tuple");
    Qv = read_angles(pair[0], robot, "validation q");
    Yv = read_poses(pair[1], "validation poses");
    if (Qv.values.cols() != Yv.values.cols())
      throw py::value_error("validation: q and poses differ in rows");
  }
  if (start) check_joints(*start, robot);
  if (hybrid && hybrid->dof() != robot.dof())
    throw py::value_error("hybrid: robot '" + hybrid->name() + "' has " +
                          std::to_string(hybrid->dof()) + " joints, robot '" + robot.name() +
                          "' has " + std::to_string(robot.dof()));
  ModelTrainingOptions options;
  options.preset = preset_name;
  options.seed = seed;
  options.epochs = epochs;
  options.batch_size = batch;
  options.learning_rate = lr;
  options.patience = patience;
  options.threads = threads;
  const EpochCallback on_epoch = [&](const EpochInfo& e) {
    py::gil_scoped_acquire gil;
    check_python_signals();
    if (!progress.is_none())
      progress(py::dict("epoch"_a = e.epoch, "epochs"_a = e.epochs, "train_loss"_a = e.train_loss,
                        "validation_loss"_a = e.validation_loss));
  };
  const bool validated = Qv.values.size() > 0;
  py::gil_scoped_release nogil;
  return alcal::train_model(Q.values, Y.values, options, start ? &*start : nullptr,
                            hybrid ? &*hybrid : nullptr, validated ? &Qv.values : nullptr,
                            validated ? &Yv.values : nullptr, on_epoch)
      .model;
}

}  // namespace

void bind_model(py::module_& m) {
  py::class_<Model>(m, "Model", R"(A trained forward-kinematics model: the network and its input and
output standardizers, saved as a versioned binary .alm file (the CLI's --model).
Plain models predict the pose; hybrid models predict the correction of a kinematic
base robot's pose.)")
      .def_static("load", &load_model, "path"_a,
                  "Loads a model file (.alm); OSError names what is wrong with it.")
      .def(
          "save", [](const Model& m, const std::string& path) { save_model(path, m); }, "path"_a,
          "Writes the model file (.alm) atomically.")
      .def_property_readonly("joints", &Model::joints, "Number of joint angles the model takes.")
      .def_property_readonly(
          "hybrid", [](const Model& m) { return m.base.has_value(); },
          "Whether the model corrects a base robot.")
      .def_property_readonly(
          "base_robot",
          [](const Model& m) -> py::object { return m.base ? py::cast(*m.base) : py::none(); },
          "The base robot a hybrid model corrects, or None.")
      .def_property_readonly(
          "layer_sizes", [](const Model& m) { return m.net.config().sizes; },
          "Layer sizes of the network.")
      .def_property_readonly(
          "dropout", [](const Model& m) { return m.net.config().dropout; },
          "Dropout probability of hidden units.")
      .def("predict", &predict, "q"_a, py::kw_only(), "robot"_a = py::none(), "clamp"_a = false,
           "threads"_a = 1, "clip"_a = false,
           R"(Predicted poses (N, 7) of configurations q [deg] (as `alcal predict`).

robot: whose joint limits q is checked against (default: the embedded iCub arm, as
the CLI's --robot). clip: the thesis's quaternion clip before normalizing.
threads: the result does not depend on it.)")
      .def("mc_predict", &mc_predict, "q"_a, py::kw_only(), "passes"_a = kMcPasses, "key"_a = 0,
           "robot"_a = py::none(), "clamp"_a = false, "threads"_a = 1,
           R"(Monte-Carlo dropout (thesis Eq. 3.42): `passes` stochastic forward passes with
dropout on, masks keyed by `key` and the row index (the same for any thread count).
Returns (mean, std), each (N, 7), of the network outputs in output units: the pose
(plain models; quaternion not normalized) or its correction (hybrid models).)")
      .def("uncertainty", &uncertainty, "q"_a, py::kw_only(), "passes"_a = kMcPasses, "key"_a = 0,
           "robot"_a = py::none(), "clamp"_a = false, "threads"_a = 1,
           "McD's utility of each configuration: the summed standardized std of the outputs over "
           "the passes, "
           "shape (N,).")
      .def(py::pickle(
          [](const Model& m) { return py::bytes(serialize_model(m)); },
          [](const py::bytes& b) { return deserialize_model(std::string(b), "<pickle>"); }))
      .def("__repr__", [](const Model& m) {
        std::string sizes;
        for (int s : m.net.config().sizes) sizes += (sizes.empty() ? "" : "-") + std::to_string(s);
        return "<alcal.Model " + sizes +
               (m.base ? " hybrid on '" + m.base->name() + "'>" : std::string(">"));
      });

  m.def("train", &py_train, "q"_a, "poses"_a, py::kw_only(), "seed"_a, "model"_a = py::none(),
        "preset"_a = "default", "hybrid"_a = py::none(), "robot"_a = py::none(),
        "epochs"_a = py::none(), "batch"_a = py::none(), "lr"_a = py::none(),
        "validation"_a = py::none(), "patience"_a = 0, "threads"_a = 1, "progress"_a = py::none(),
        R"(Trains a model on measured poses (as `alcal train`) and returns it.

q: configurations [deg] (N, dof); poses: their measured poses (N, 7).
seed: initialization, shuffling and dropout stream.
model: continue from this model (a copy; the preset's calibration settings), else a new
network (the preset's pretraining settings). hybrid: a new hybrid model correcting this
Robot's poses (the preset's residual settings).
preset: 'thesis', 'thesis-as-reported' or 'default'. epochs, batch, lr override it.
robot: joint limits for q (default: the embedded iCub arm).
validation: a (q, poses) tuple reported per epoch; with patience > 0, early stopping.
progress: called after every epoch with {'epoch', 'epochs', 'train_loss', 'validation_loss'};
an exception it raises (or Ctrl-C) stops the training.)");

  m.def("presets", &preset_names, "Names of the learning-setting presets.");
}

}  // namespace alcal::python

// alcal.Robot, alcal.TrueRobot, alcal.Scenario, alcal.Identification, alcal.pose_errors
#include <filesystem>

#include "alcal/calib/metrics.hpp"
#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/robot_source.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "bindings.hpp"
#include "convert.hpp"

namespace alcal::python {

using namespace pybind11::literals;

RobotSource robot_from_source(const std::string& path, const std::optional<std::string>& base,
                              const std::optional<std::string>& tip) {
  if (path.empty())  // the library's empty path is the embedded arm; here it is a mistake
    throw py::value_error("path: empty (Robot.icub_right_arm() is the embedded arm)");
  if (!is_urdf_file(path) && (base || tip))
    throw ConfigError("base and tip choose the chain of a URDF robot (a .urdf file); " + path +
                      " is not one");
  return load_robot_source(path, {.base_link = base.value_or(""), .tip_link = tip.value_or("")});
}

DhChain robot_from_file(const std::string& path, const std::optional<std::string>& base,
                        const std::optional<std::string>& tip) {
  return robot_from_source(path, base, tip).chain;
}

namespace {

// `chain` written into the URDF file `urdf` whose chain (base, tip) it was made from.
std::string urdf_text(const DhChain& chain, const std::string& urdf,
                      const std::optional<std::string>& base,
                      const std::optional<std::string>& tip) {
  if (!is_urdf_file(urdf)) throw py::value_error("urdf: " + urdf + " is not a .urdf file");
  return robot_source_text(robot_from_source(urdf, base, tip), chain, urdf);
}

py::array limits_deg(const Eigen::VectorXd& v) {
  Eigen::MatrixXd m = v / kRadPerDeg;
  return to_rows(std::move(m), true);
}

py::list vector_list(const Eigen::Vector3d& v, double scale = 1) {
  return py::cast(std::vector<double>{v[0] * scale, v[1] * scale, v[2] * scale});
}

py::list links_of(const DhChain& c) {
  py::list out;
  for (const DhLink& l : c.links()) {
    py::dict d;
    if (l.shape == LinkShape::Dh) {
      d = py::dict("shape"_a = "dh", "a"_a = l.a, "d"_a = l.d, "alpha"_a = l.alpha / kRadPerDeg);
    } else {  // a URDF joint: its origin (xyz [mm], rpy [deg]) and motion
      d = py::dict("shape"_a = "origin", "xyz"_a = vector_list(l.origin.t),
                   "rpy"_a = vector_list(rpy_from_rotation(l.origin.R), 1 / kRadPerDeg),
                   "axis"_a = vector_list(l.axis), "prismatic"_a = l.prismatic);
    }
    const double unit = l.prismatic ? 1 : kRadPerDeg;  // a prismatic joint's values are mm
    d["offset"] = l.offset / unit;
    d["fixed"] = l.fixed;
    if (l.fixed)
      d["value"] = l.fixed_value / unit;
    else {
      d["min"] = l.min / unit;
      d["max"] = l.max / unit;
    }
    out.append(d);
  }
  return out;
}

py::array base_matrix(const DhChain& c) {
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(4, 4);
  T.topLeftCorner<3, 3>() = c.base().R;
  T.topRightCorner<3, 1>() = c.base().t;
  Eigen::MatrixXd rows = T.transpose();  // (4, 4) C order: row i of T
  return to_rows(std::move(rows));
}

py::array fk(const DhChain& c, py::object q, bool clamp, int threads) {
  if (threads < 1 || threads > 256)
    throw py::value_error("threads: must be in [1, 256], got " + std::to_string(threads));
  Columns in = read_angles(q, c, "q", clamp);
  Eigen::MatrixXd Y;
  {
    py::gil_scoped_release nogil;
    Y = c.forward_batch(in.values, threads);
  }
  return to_rows(std::move(Y), in.single);
}

py::array sample(const DhChain& c, long long n, std::uint64_t seed) {
  if (n < 1) throw py::value_error("n: must be at least 1, got " + std::to_string(n));
  Eigen::MatrixXd Q;
  {
    py::gil_scoped_release nogil;
    Rng rng(seed);
    Q = sample_configurations(c, n, rng) /
        kRadPerDeg;  // as the CSV writer turns radians into degrees
  }
  return to_rows(std::move(Q));
}

DhChain perturb_robot(const DhChain& c, std::uint64_t seed, double a, double d, double alpha,
                      double offset) {
  const PerturbationSigmas s{a, d, alpha, offset};
  validate(s);
  Rng rng(seed);
  return perturb(c, s, rng);
}

IdentificationResult identify(const DhChain& c, py::object q, py::object poses, bool active_only,
                              double orientation_weight, const std::string& compliance,
                              int harmonics, int gear_harmonics,
                              const std::vector<double>& gear_ratios) {
  if (!(orientation_weight > 0) || !std::isfinite(orientation_weight))
    throw py::value_error("orientation_weight: must be a positive number, got " +
                          std::to_string(orientation_weight));
  const Columns Q = read_angles(q, c, "q"), Y = read_poses(poses, "poses");
  if (Q.values.cols() != Y.values.cols())
    throw py::value_error("q has " + std::to_string(Q.values.cols()) + " rows but poses has " +
                          std::to_string(Y.values.cols()));
  IdentificationOptions o{.include_fixed_links = !active_only};
  o.orientation_weight = orientation_weight;
  try {
    o.joint_errors = {.compliance = compliance_form_from_string(compliance),
                      .harmonics = harmonics,
                      .gear_harmonics = gear_harmonics,
                      .gear_ratios = gear_ratios};
    o.joint_errors.validate();
  } catch (const ConfigError& e) {
    throw py::value_error(std::string(e.what()));
  }
  py::gil_scoped_release nogil;
  return identify_dh(c, Q.values, Y.values, o);
}

py::array measure_poses(const TrueRobot& robot, py::object q, std::uint64_t seed,
                        MeasurementNoise noise, bool clamp) {
  validate(noise);
  Columns in = read_angles(q, robot.chain(), "q", clamp);
  Eigen::MatrixXd Y;
  {
    py::gil_scoped_release nogil;
    // The noise stream of `alcal sample --label --seed S`: fork 1 of the seed's stream.
    Rng noise_rng = Rng(seed).fork(1);
    Y = measure_batch(robot, in.values, noise, noise_rng);
  }
  return to_rows(std::move(Y), in.single);
}

// `alcal sample --label`: configurations drawn within `limits`' joint limits, labeled (from
// their radians) by the true robot in row order with noise from fork 1 of the seed's stream.
py::tuple sample_labeled(const TrueRobot& robot, const DhChain& limits, long long n,
                         std::uint64_t seed, MeasurementNoise noise) {
  if (n < 1) throw py::value_error("n: must be at least 1, got " + std::to_string(n));
  validate(noise);
  Eigen::MatrixXd Q, Y;
  {
    py::gil_scoped_release nogil;
    Rng rng(seed);
    Q = sample_configurations(limits, n, rng);
    Rng noise_rng = rng.fork(1);
    Y = measure_batch(robot, Q, noise, noise_rng);
    Q /= kRadPerDeg;
  }
  return py::make_tuple(to_rows(std::move(Q)), to_rows(std::move(Y)));
}

py::dict errors_dict(const PoseErrors& e) {
  return py::dict("position_mm"_a = e.position_mm, "angular_rad"_a = e.angular_rad,
                  "geodesic_deg"_a = e.geodesic_deg);
}

}  // namespace

void bind_kinematics(py::module_& m) {
  py::class_<DhChain>(
      m, "Robot",
      R"(A serial robot arm: a chain of links with joint limits, Denavit-Hartenberg links
from a TOML robot file or the joints of a URDF file's chain.

Angles are in degrees and lengths in millimetres, as in robot files and on the
command line. Configurations are arrays of shape (N, dof) (or (dof,) for one),
poses arrays of shape (N, 7): x, y, z [mm], qw, qx, qy, qz (unit quaternion, qw >= 0).
A Robot is immutable.)")
      .def_static(
          "from_file", &robot_from_file, "path"_a, py::kw_only(), "base"_a = py::none(),
          "tip"_a = py::none(),
          R"(Loads a robot file by its extension, as `alcal --robot FILE --base LINK --tip LINK`.

path: a TOML DH table, or a URDF file (.urdf) whose chain runs from the link `base`
  (default: the root link) to the link `tip` (default: the only leaf below the base).
  Revolute and continuous joints only (configurations are angles).
OSError: a file that cannot be read; ValueError: a malformed file, a missing or
misplaced link, a prismatic joint (the message names the file, line, link or field).)")
      .def_static(
          "from_toml",
          [](const std::string& text, const std::string& source) {
            return parse_robot(text, source);
          },
          "text"_a, "source"_a = "<string>",
          "Parses a robot description from TOML text; `source` names it in errors.")
      .def_static(
          "icub_right_arm", &default_robot,
          "The embedded iCub right arm (the CLI's default robot; data/icub_right_arm.toml).")
      .def_property_readonly("name", &DhChain::name, "The robot's name.")
      .def_property_readonly("dof", &DhChain::dof, "Number of active joints.")
      .def_property_readonly("num_links", &DhChain::num_links, "Number of links, active and fixed.")
      .def_property_readonly(
          "lower", [](const DhChain& c) { return limits_deg(c.lower()); },
          "Lower joint limits [deg], shape (dof,).")
      .def_property_readonly(
          "upper", [](const DhChain& c) { return limits_deg(c.upper()); },
          "Upper joint limits [deg], shape (dof,).")
      .def_property_readonly(
          "links", &links_of,
          "The links, one dict each: shape 'dh' (a TOML robot: a, d [mm], alpha [deg]) or "
          "'origin' (a URDF joint: xyz [mm] and rpy [deg] of its origin, axis, prismatic); "
          "offset [deg]; fixed; value [deg] of a fixed link or min, max [deg] of a joint.")
      .def_property_readonly("base", &base_matrix,
                             "The fixed base transform, a 4x4 array (translation in mm).")
      .def("to_toml", &robot_to_toml, "The robot description as TOML text (%.17g: it round-trips).")
      .def("to_urdf", &urdf_text, "urdf"_a, py::kw_only(), "base"_a = py::none(),
           "tip"_a = py::none(),
           R"(The URDF file `urdf` with the joint origins of its chain (base, tip as in from_file)
rewritten to this robot's kinematics (a robot with that chain's links, e.g. identified
from it); everything else in the file is kept. Numbers in %.17g: it reads back to this robot.)")
      .def(
          "save",
          [](const DhChain& c, const std::string& path, const std::optional<std::string>& urdf,
             const std::optional<std::string>& base, const std::optional<std::string>& tip) {
            if (is_urdf_file(path) && !urdf)
              throw py::value_error(
                  path +
                  ": a URDF robot is written into the URDF file its chain came from: give urdf=");
            if (!is_urdf_file(path) && (urdf || base || tip))
              throw py::value_error(path + ": urdf, base and tip are for a .urdf path");
            write_file_atomically(path, urdf ? urdf_text(c, *urdf, base, tip) : robot_to_toml(c));
          },
          "path"_a, py::kw_only(), "urdf"_a = py::none(), "base"_a = py::none(),
          "tip"_a = py::none(),
          R"(Writes the robot file atomically, as `alcal identify --out PATH`: a TOML DH table, or for
a .urdf path the file `urdf` rewritten with this robot's joint origins (to_urdf).)")
      .def("fk", &fk, "q"_a, py::kw_only(), "clamp"_a = false, "threads"_a = 1,
           R"(Forward kinematics (as `alcal fk`).

q: joint angles [deg], shape (N, dof) or (dof,).
clamp: clamp angles outside the limits instead of raising ValueError.
threads: threads over configurations (the result does not depend on it).
Returns the end-effector poses, shape (N, 7) or (7,): x, y, z [mm], qw, qx, qy, qz.)")
      .def("sample", &sample, "n"_a, py::kw_only(), "seed"_a,
           R"(n configurations drawn uniformly within the joint limits [deg], shape (n, dof).

The same rows as `alcal sample --n N --seed S`.)")
      .def("perturb", &perturb_robot, py::kw_only(), "seed"_a, "sigma_a"_a = 0.0, "sigma_d"_a = 0.0,
           "sigma_alpha"_a = 0.0, "sigma_offset"_a = 0.0,
           R"(A true robot for simulation: every link's a, d [mm], alpha, offset [deg] plus seeded
Gaussian errors of these standard deviations (as `alcal perturb`).)")
      .def(
          "identify", &identify, "q"_a, "poses"_a, py::kw_only(), "active_only"_a = false,
          "orientation_weight"_a = 100.0, "compliance"_a = "none", "harmonics"_a = 0,
          "gear_harmonics"_a = 0, "gear_ratios"_a = std::vector<double>{},
          R"(Classical calibration: the DH parameters that explain measured poses (as `alcal identify`).

Starts from this robot and runs Levenberg-Marquardt on position and orientation residuals.
q: measured configurations [deg] (N, dof); poses: their measured poses (N, 7).
active_only: identify the active links only (default: the fixed links too).
orientation_weight: weight of orientation residuals per rad (positions weigh 1 per mm).
compliance: "none", "lumped" or "joints" (one compliance a joint, from the robot's link
loads), joint compliance under gravity identified with the geometry;
harmonics: K, harmonics 1..K of each joint angle identified as transmission errors;
gear_harmonics: K, harmonics 1..K of each motor's angle (gear ratio x joint angle), with
gear_ratios one ratio a joint (0 where not known)
(docs/model-kinds.md, "Joint errors"). The identified robot then carries them.
Returns an Identification (the identified robot, rank, residuals).)")
      .def("__repr__", [](const DhChain& c) {
        return "<alcal.Robot '" + c.name() + "': " + std::to_string(c.dof()) + " joints, " +
               std::to_string(c.num_links()) + " links>";
      });

  py::class_<IdentificationResult>(m, "Identification",
                                   "The result of Robot.identify: the identified robot, the rank "
                                   "of the identified parameters and the residuals.")
      .def_readonly("robot", &IdentificationResult::chain, "The identified robot.")
      .def_readonly("rank", &IdentificationResult::rank, "Identifiable parameter combinations.")
      .def_readonly("parameters", &IdentificationResult::parameters, "DH parameters identified.")
      .def_readonly("iterations", &IdentificationResult::iterations,
                    "Levenberg-Marquardt iterations run.")
      .def_readonly("rms_position_mm", &IdentificationResult::rms_position_mm,
                    "RMS position residual after identification [mm].")
      .def_readonly("rms_orientation_rad", &IdentificationResult::rms_orientation_rad,
                    "RMS orientation residual after identification [rad].")
      .def_readonly("unidentifiable", &IdentificationResult::unidentifiable,
                    "The combinations the poses cannot separate: per direction, its "
                    "(parameter name, weight) pairs with |weight| >= 0.1, largest first.")
      .def("__repr__", [](const IdentificationResult& r) {
        return "<alcal.Identification: rank " + std::to_string(r.rank) + " of " +
               std::to_string(r.parameters) + ", rms " + std::to_string(r.rms_position_mm) + " mm>";
      });

  py::class_<TrueRobot>(m, "TrueRobot",
                        R"(The robot that is measured in a simulation: a DH chain plus
drawn non-geometric errors (joint compliance, encoder harmonics, backlash). A Robot
can be passed wherever a TrueRobot is expected (geometric errors only).)")
      .def(py::init<DhChain>(), "robot"_a,
           "A true robot with the geometric errors of `robot` only.")
      .def_property_readonly("robot", &TrueRobot::chain, "The true DH chain.")
      .def_property_readonly(
          "has_nongeometric_errors", [](const TrueRobot& t) { return t.errors().any(); },
          "Whether compliance, encoder or backlash errors are drawn.")
      .def(
          "measure",
          [](const TrueRobot& t, py::object q, std::uint64_t seed, double noise_pos,
             double noise_rot, bool clamp) {
            return measure_poses(t, q, seed, {noise_pos, noise_rot}, clamp);
          },
          "q"_a, py::kw_only(), "seed"_a = 1, "noise_pos"_a = 0.0, "noise_rot"_a = 0.0,
          "clamp"_a = false,
          R"(Measured poses (N, 7) of configurations q [deg], visited in row order from the start
state (backlash remembers the order), with Gaussian noise: noise_pos [mm] per axis,
noise_rot [deg] per axis of a small rotation, drawn from the stream `seed`: the poses
`alcal sample --in FILE --label --seed SEED` writes.)")
      .def(
          "sample",
          [](const TrueRobot& t, long long n, std::uint64_t seed, double noise_pos,
             double noise_rot) {
            return sample_labeled(t, t.chain(), n, seed, {noise_pos, noise_rot});
          },
          "n"_a, py::kw_only(), "seed"_a, "noise_pos"_a = 0.0, "noise_rot"_a = 0.0,
          R"(A labeled set as `alcal sample --label --true-robot FILE --seed SEED`: n configurations
[deg] (n, dof) drawn within the joint limits and their measured poses (n, 7), returned
as a (q, poses) tuple. The poses are measured at the drawn radians, so they are the CLI's
bits (measure(q) starts from the degrees).)")
      .def(
          "poses",
          [](const TrueRobot& t, py::object q, bool clamp, int threads) {
            Columns in = read_angles(q, t.chain(), "q", clamp);
            Eigen::MatrixXd Y;
            {
              py::gil_scoped_release nogil;
              Y = t.poses(in.values, threads);
            }
            return to_rows(std::move(Y), in.single);
          },
          "q"_a, py::kw_only(), "clamp"_a = false, "threads"_a = 1,
          "Noise-free true poses (N, 7) of configurations q [deg], visited in row order.")
      .def("__repr__", [](const TrueRobot& t) {
        return "<alcal.TrueRobot '" + t.chain().name() + "'" +
               (t.errors().any() ? std::string(" with non-geometric errors>") : std::string(">"));
      });
  py::implicitly_convertible<DhChain, TrueRobot>();

  py::class_<ScenarioHandle>(m, "Scenario",
                             R"(A scenario file (data/scenarios/*.toml): the nominal robot, the
perturbation of its DH parameters, non-geometric errors, measurement noise and the seed
that draws them, as `alcal calibrate --scenario FILE`.)")
      .def_static(
          "from_file",
          [](const std::string& path) {
            return ScenarioHandle{load_scenario(path), std::filesystem::path(path).stem().string()};
          },
          "path"_a, "Loads a scenario file; errors name the file, line and field.")
      .def_property_readonly(
          "name", [](const ScenarioHandle& s) { return s.scenario.name; },
          "The scenario's display name.")
      .def_property_readonly(
          "stem", [](const ScenarioHandle& s) { return s.stem; },
          "The file stem that names it in result tables.")
      .def_property_readonly(
          "nominal", [](const ScenarioHandle& s) { return s.scenario.nominal; },
          "The nominal robot.")
      .def_property_readonly(
          "seed", [](const ScenarioHandle& s) { return s.scenario.seed; },
          "The seed that draws the true robot.")
      .def_property_readonly(
          "noise_pos", [](const ScenarioHandle& s) { return s.scenario.noise.position_mm; },
          "Measurement noise on position [mm].")
      .def_property_readonly(
          "noise_rot", [](const ScenarioHandle& s) { return s.scenario.noise.rotation_deg; },
          "Measurement noise on orientation [deg].")
      .def(
          "true_robot", [](const ScenarioHandle& s) { return s.scenario.true_robot(); },
          "The true robot: the nominal robot perturbed and its non-geometric errors drawn.")
      .def(
          "measure",
          [](const ScenarioHandle& s, py::object q, std::uint64_t seed, bool clamp) {
            return measure_poses(s.scenario.true_robot(), q, seed, s.scenario.noise, clamp);
          },
          "q"_a, py::kw_only(), "seed"_a = 1, "clamp"_a = false,
          R"(Measured poses (N, 7) of configurations q [deg] on the true robot with the scenario's
noise, as `alcal sample --in FILE --scenario S --label --seed SEED`.)")
      .def(
          "sample",
          [](const ScenarioHandle& s, long long n, std::uint64_t seed) {
            return sample_labeled(s.scenario.true_robot(), s.scenario.nominal, n, seed,
                                  s.scenario.noise);
          },
          "n"_a, py::kw_only(), "seed"_a,
          R"(A labeled set as `alcal sample --scenario FILE --label --seed SEED`: n configurations
[deg] of the nominal robot and their poses measured on the true robot with the
scenario's noise, a (q (n, dof), poses (n, 7)) tuple.)")
      .def("__repr__",
           [](const ScenarioHandle& s) { return "<alcal.Scenario '" + s.scenario.name + "'>"; });

  m.def(
      "pose_errors",
      [](py::object predicted, py::object truth) {
        const Columns P = read_poses(predicted, "predicted"), T = read_poses(truth, "truth");
        if (P.values.cols() != T.values.cols())
          throw py::value_error("predicted has " + std::to_string(P.values.cols()) +
                                " rows but truth has " + std::to_string(T.values.cols()));
        return errors_dict(pose_errors(P.values, T.values));
      },
      "predicted"_a, "truth"_a,
      R"(Mean pose errors of predicted against true poses, both (N, 7) (thesis section 4.4):
{'position_mm', 'angular_rad' (mean arccos|q.q'|), 'geodesic_deg' (mean rotation angle)}.)");
}

}  // namespace alcal::python

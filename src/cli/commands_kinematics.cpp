// alcal fk | sample | perturb | identify
#include <fmt/core.h>

#include <algorithm>
#include <optional>

#include "alcal/calib/metrics.hpp"
#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"
#include "alcal/core/rng.hpp"
#include "alcal/io/csv.hpp"
#include "alcal/io/robot_file.hpp"
#include "alcal/io/scenario_file.hpp"
#include "alcal/kinematics/dh_identification.hpp"
#include "alcal/kinematics/sampling.hpp"
#include "alcal/kinematics/true_robot.hpp"
#include "cli_common.hpp"
#include "measurement_commands.hpp"

namespace alcal::cli {

void register_kinematics_commands(CLI::App& app, std::vector<Command>& out) {
  {
    auto* c =
        app.add_subcommand("fk", "Forward kinematics: poses of the configurations in a CSV file");
    auto robot = std::make_shared<RobotOption>();
    auto in = std::make_shared<std::string>();
    auto outp = std::make_shared<std::string>();
    auto clamp = std::make_shared<bool>(false);
    add_robot_option(c, *robot);
    c->add_option("--in", *in, "configurations CSV (q0..q6 in degrees)")
        ->required()
        ->check(CLI::ExistingFile);
    c->add_option("--out", *outp,
                  "output CSV (q columns then x,y,z,qw,qx,qy,qz); stdout if omitted");
    c->add_flag("--clamp", *clamp, "clamp angles outside the limits instead of rejecting them");
    out.push_back({c, [=] {
                     const DhChain chain = load_robot_or_default(*robot);
                     Dataset d = read_clampable_dataset(*in, chain,
                                                        {.require_labels = false, .clamp = *clamp});
                     d.Y = chain.forward_batch(d.Q);
                     write_output(*outp, format_dataset(d));
                     return 0;
                   }});
  }
  {
    auto* c = app.add_subcommand("sample",
                                 "Uniform random configurations within the limits, or given ones "
                                 "(--in), optionally labeled");
    struct Opts {
      RobotOption robot;
      std::string true_robot, scenario, in, out;
      long long n = 0;
      std::uint64_t seed = 1;
      bool label = false, noise_free = false;
      MeasurementNoise noise;
      std::string cell;
    };
    auto o = std::make_shared<Opts>();
    add_robot_option(c, o->robot);
    auto* n =
        c->add_option("--n", o->n, "number of configurations")->check(CLI::Range(1LL, 100000000LL));
    c->add_option(
         "--in", o->in,
         "label these configurations (CSV, q0..q6 [deg]) in row order instead of random ones")
        ->check(CLI::ExistingFile)
        ->excludes(n);
    c->add_option("--seed", o->seed, "random seed")->required();
    c->add_flag("--label", o->label, "append the measured pose (x,y,z,qw,qx,qy,qz) to each row");
    c->add_option("--true-robot", o->true_robot,
                  "robot that produces the labels (default: --robot)")
        ->check(CLI::ExistingFile);
    c->add_option("--noise-pos", o->noise.position_mm,
                  "measurement noise on position, per axis [mm]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--noise-rot", o->noise.rotation_deg,
                  "measurement noise on orientation, per axis [deg]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--scenario", o->scenario,
                  "label with a scenario's true robot and noise (visited in row order: backlash "
                  "remembers it)")
        ->check(CLI::ExistingFile)
        ->excludes("--robot")
        ->excludes("--gravity")
        ->excludes("--true-robot")
        ->excludes("--noise-pos")
        ->excludes("--noise-rot");
    c->add_flag(
        "--noise-free", o->noise_free,
        "with --scenario: the exact poses of its true robot, without its noise (a test set)");
    c->add_option("--cell", o->cell,
                  "with --label: write what this cell's sensor measures (a measurement CSV of its "
                  "targets in the sensor frame, the noise per target) instead of poses; a "
                  "--scenario with a cell does so by default, with its [sensor] noise")
        ->check(CLI::ExistingFile);
    c->add_option("--out", o->out, "output CSV")->required();
    out.push_back(
        {c, [=] {
           if (o->n == 0 && o->in.empty()) throw ConfigError("--n or --in is required");
           if (!o->cell.empty() && !o->label) throw ConfigError("--cell needs --label");
           if (o->noise_free && o->scenario.empty())
             throw ConfigError("--noise-free needs --scenario");
           std::optional<Scenario> scenario;
           if (!o->scenario.empty()) scenario = load_scenario(o->scenario);
           const DhChain chain = scenario ? scenario->nominal : load_robot_or_default(o->robot);
           Rng rng(o->seed);
           Dataset d;
           d.Q = o->in.empty() ? sample_configurations(chain, o->n, rng)
                               : read_dataset(o->in, chain).Q;
           if (o->label) {
             const TrueRobot truth =
                 scenario ? scenario->true_robot()
                 : o->true_robot.empty()
                     ? TrueRobot(chain)
                     : TrueRobot(load_robot_file(o->true_robot, o->robot).chain);
             if (truth.chain().dof() != chain.dof())
               throw ConfigError("--true-robot " + o->true_robot + " has " +
                                 std::to_string(truth.chain().dof()) + " joints, --robot has " +
                                 std::to_string(chain.dof()));
             const MeasurementNoise noise = o->noise_free ? MeasurementNoise{}
                                            : scenario    ? scenario->noise
                                                          : o->noise;
             Rng noise_rng = rng.fork(1);
             // A cell's sensor measures target rows: --cell's, else the scenario's, with
             // the scenario's sensor noise (beam ellipsoid, lost and gross rows).
             if (!o->cell.empty() || (scenario && scenario->cell)) {
               SensorNoise sensor;
               sensor.isotropic = noise;
               if (scenario && !o->noise_free) sensor = scenario->sensor;
               const SensorCell none;
               write_output(o->out, simulate_measurements(
                                        truth, d.Q, o->cell,
                                        scenario && scenario->cell ? *scenario->cell : none, sensor,
                                        noise_rng));
               return 0;
             }
             d.Y = measure_batch(truth, d.Q, noise, noise_rng);
           } else if (!o->true_robot.empty() || !o->scenario.empty() || o->noise.position_mm > 0 ||
                      o->noise.rotation_deg > 0) {
             throw ConfigError(
                 "--true-robot, --scenario, --noise-pos and --noise-rot need --label");
           }
           write_dataset(o->out, d);
           return 0;
         }});
  }
  {
    auto* c = app.add_subcommand("perturb",
                                 "Write a true robot: the nominal DH parameters (URDF: joint "
                                 "origins) with seeded Gaussian errors");
    struct Opts {
      RobotOption robot;
      std::string out;
      std::uint64_t seed = 1;
      PerturbationSigmas s;
    };
    auto o = std::make_shared<Opts>();
    add_robot_option(c, o->robot, "nominal robot description (TOML or URDF)");
    c->add_option("--seed", o->seed, "random seed")->required();
    c->add_option("--sigma-a", o->s.a_mm, "std of each link's a [mm]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--sigma-d", o->s.d_mm, "std of each link's d [mm]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--sigma-alpha", o->s.alpha_deg, "std of each link's alpha [deg]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--sigma-offset", o->s.offset_deg, "std of each link's theta offset [deg]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--out", o->out,
                  "output robot: a .urdf (--robot's URDF, joint origins rewritten) or TOML")
        ->required();
    out.push_back({c, [=] {
                     const RobotSource robot = load_robot_file(o->robot.path, o->robot);
                     Rng rng(o->seed);
                     write_file_atomically(
                         o->out, robot_source_text(robot, perturb(robot.chain, o->s, rng), o->out));
                     return 0;
                   }});
  }
  {
    auto* c = app.add_subcommand(
        "identify",
        "Classical calibration: identify the kinematic parameters (and the sensor frame and "
        "target offsets) from measured poses or sensor-frame measurements (Levenberg-Marquardt)");
    struct Opts {
      RobotOption robot;
      std::string labeled, out;
      bool active_only = false;
      IdentificationOptions id{.include_fixed_links = true};
      std::string compliance = "none";
      std::vector<double> payload_com{0, 0, 0};
      IdentifyMeasurementOptions measured;
    };
    auto o = std::make_shared<Opts>();
    add_robot_option(c, o->robot, "nominal robot description (the starting point)");
    auto* labeled =
        c->add_option("--labeled", o->labeled,
                      "measured poses CSV in the base frame (q0..q6, x,y,z,qw,qx,qy,qz)")
            ->check(CLI::ExistingFile);
    add_identify_measurement_options(c, o->measured);
    labeled->excludes("--measurements");
    c->add_flag("--active-only", o->active_only,
                "identify the active links only (default: the fixed links too)");
    c->add_option("--orientation-weight", o->id.orientation_weight,
                  "weight of orientation residuals [per rad; 1 per mm]")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    c->add_option("--compliance", o->compliance,
                  "joint compliance under gravity identified with the geometry: none | lumped "
                  "(products of compliances and mass moments) | joints (one compliance a joint, "
                  "the masses from the robot file); the robot file's gravity, in the base frame")
        ->check(CLI::IsMember({"none", "lumped", "joints"}))
        ->capture_default_str();
    c->add_option("--payload-kg", o->id.joint_errors.payload_kg,
                  "--compliance joints: a known payload at the tip [kg]")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--payload-com", o->payload_com,
                  "--compliance joints: the payload's centre of mass in the tip frame, x,y,z [mm]")
        ->expected(3)
        ->delimiter(',');
    c->add_option("--harmonics", o->id.joint_errors.harmonics,
                  "harmonics 1..K of each joint angle identified as transmission errors")
        ->check(CLI::Range(0, 16))
        ->capture_default_str();
    c->add_option("--gear-harmonics", o->id.joint_errors.gear_harmonics,
                  "harmonics 1..K of each motor's angle (the gear ratio times the joint's) "
                  "identified as transmission errors; needs --gear-ratios")
        ->check(CLI::Range(0, 16))
        ->capture_default_str();
    c->add_option("--gear-ratios", o->id.joint_errors.gear_ratios,
                  "--gear-harmonics: each joint's gear ratio N1,N2,... (the motor turns N times "
                  "per joint turn; 0 where it is not known)")
        ->delimiter(',')
        ->check(CLI::NonNegativeNumber);
    c->add_option("--out", o->out,
                  "identified robot: a .urdf (--robot's URDF, joint origins rewritten) or TOML; "
                  "with --measurements its stem names <stem>.observability.json (required but "
                  "with --hold-kinematics, whose report goes beside --cell-out)");
    out.push_back(
        {c, [=] {
           o->id.joint_errors.compliance = compliance_form_from_string(o->compliance);
           o->id.joint_errors.payload_com_mm = Eigen::Vector3d(o->payload_com.data());
           try {
             o->id.joint_errors.validate();
           } catch (const FieldError& e) {
             std::string flag = "--" + e.field();
             std::replace(flag.begin(), flag.end(), '_', '-');
             if (e.field() == "payload_com_mm") flag = "--payload-com";
             throw ConfigError(flag + e.detail());
           }
           if (!o->measured.in.measurements.empty()) {
             o->measured.id.joint_errors = o->id.joint_errors;
             o->measured.id.include_fixed_links = !o->active_only;
             return identify_measurements(o->robot, o->measured, o->out);
           }
           if (o->labeled.empty()) throw ConfigError("--labeled or --measurements is required");
           if (o->out.empty()) throw ConfigError("--out is required");
           const RobotSource robot = load_robot_file(o->robot.path, o->robot);
           const DhChain& nominal = robot.chain;
           const Dataset d = read_dataset(o->labeled, nominal, {.require_labels = true});
           IdentificationOptions id = o->id;
           id.include_fixed_links = !o->active_only;
           const PoseErrors before = pose_errors(nominal.forward_batch(d.Q), d.Y);
           const IdentificationResult r = identify_dh(nominal, d.Q, d.Y, id);
           const PoseErrors after = pose_errors(r.chain.forward_batch(d.Q), d.Y);
           // A URDF (or a TOML of origin links) cannot hold joint errors: the file gets the
           // geometry identified beside them, and the user its error exactly as written.
           const bool drop = r.chain.joint_errors() && (is_urdf_file(o->out) || !r.chain.all_dh());
           const SerialChain written = drop ? r.chain.with_joint_errors(nullptr) : r.chain;
           const std::string text = robot_source_text(robot, written, o->out);
           if (drop) {
             const PoseErrors as_written = pose_errors(written.forward_batch(d.Q), d.Y);
             fmt::print(stderr,
                        "warning: {} cannot hold the joint errors of --compliance and "
                        "--harmonics; it gets the geometry identified beside them, whose error on "
                        "the measured poses is {:.4f} mm / {:.4f} deg as written ({:.4f} mm / "
                        "{:.4f} deg with the joint errors; identify without them for the best "
                        "geometry alone)\n",
                        o->out, as_written.position_mm, as_written.geodesic_deg, after.position_mm,
                        after.geodesic_deg);
           }
           write_file_atomically(o->out, text);
           fmt::print("identified {} of {} {}{} parameters (rank) from {} poses in {} iterations\n",
                      r.rank, r.parameters, nominal.all_dh() ? "DH" : "joint origin and offset",
                      id.joint_errors.any() ? " and joint error" : "", d.size(), r.iterations);
           print_unidentifiable(r.unidentifiable);
           fmt::print(
               "on the measured poses: {:.3f} mm / {:.3f} deg before, {:.3f} mm / {:.3f} deg "
               "after; wrote {}\n",
               before.position_mm, before.geodesic_deg, after.position_mm, after.geodesic_deg,
               o->out);
           return 0;
         }});
  }
}

}  // namespace alcal::cli

#pragma once
// Scenario files: the robot a study calibrates, named in one place — the nominal
// robot, the perturbation of its DH parameters, the non-geometric errors, the
// measurement noise and the seed that draws them (data/scenarios/*.toml):
//   name = "compliant"                  # for display; tables name a scenario by its file stem
//   robot = "../icub_right_arm.toml"    # optional, relative to this file (default: embedded)
//   seed = 7
//   [perturbation]   a_mm, d_mm, alpha_deg, offset_deg       (standard deviations)
//   [errors]         compliance_deg_per_nm, link_mass_kg (number or one per link),
//                    gravity = [gx, gy, gz] [m/s^2, robot base frame], encoder_deg,
//                    encoder_harmonics, backlash_deg
//   [noise]          position_mm, rotation_deg
//   cell = "tracker_cell.toml"          # optional: a sensor cell measures target rows
//                                       # (the true cell: sensor frame, targets)
//   [sensor]         along_mm, along_mm_per_m, across_mm_per_m, lost_fraction,
//                    gross_fraction, gross_mm (simulated_cell.hpp; [noise] is its
//                    isotropic part)
// Every table and field is optional (default 0: the thesis's nominal robot).
#include <cstdint>
#include <optional>
#include <string>

#include "alcal/kinematics/true_robot.hpp"
#include "alcal/measure/cell.hpp"
#include "alcal/measure/simulated_cell.hpp"

namespace alcal {

struct Scenario {
  std::string name;
  DhChain nominal;
  PerturbationSigmas perturbation;
  NonGeometricErrors errors;
  MeasurementNoise noise;
  std::uint64_t seed = 1;
  std::optional<SensorCell> cell;  // set: the cell measures target rows, not poses
  SensorNoise sensor;              // of the cell's sensor (isotropic part: noise)

  TrueRobot true_robot() const { return make_true_robot(nominal, perturbation, errors, seed); }
};

// Throws ConfigError naming the file, line and field (unknown tables or fields, wrong
// types, negative magnitudes, a robot file that does not load).
Scenario parse_scenario(const std::string& toml_text, const std::string& source,
                        const std::string& directory);
Scenario load_scenario(const std::string& path);

}  // namespace alcal

#pragma once
// A trained model as one self-contained C99 header, for a microcontroller or any C
// toolchain: the network's float32 weights and the standardizers as static const arrays,
// the forward pass, the quaternion normalization and, for a hybrid model, its base
// robot's DH forward kinematics. The header exposes
//   void <prefix>_predict(const float q_deg[<PREFIX>_JOINTS], float pose[7]);
// (pose: x, y, z [mm], qw, qx, qy, qz with qw >= 0, as Model::predict_poses), uses no
// dynamic memory, no global mutable state and nothing of libc beyond <math.h>. Every
// function is static inline, so any number of translation units may include it.
//
// The arithmetic is float32 throughout (a Cortex-M4 has a single-precision FPU only),
// so its poses differ from the library's (float network, double kinematics) by float
// rounding: about 1e-4 mm and 1e-6 rad on the iCub arm.
#include <string>

#include "alcal/model/model.hpp"

namespace alcal {

struct CHeaderOptions {
  std::string prefix = "alcal_model";  // a C identifier: names every symbol and macro
};

// Throws ConfigError naming what the C path does not support (a network without the
// 7 pose outputs) or a prefix that is not a C identifier.
std::string export_c_header(const Model& model, const CHeaderOptions& options = {});

}  // namespace alcal

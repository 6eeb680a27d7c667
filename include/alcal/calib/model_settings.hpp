#pragma once
// What a calibration learns: the model kind and, for the hybrid model, the kinematic
// base its network corrects (docs/model-kinds.md).
//   mlp    — the thesis: the network predicts the pose, pretrained on the nominal robot.
//   hybrid — the network predicts the correction of a DH model's pose: the DH parameters
//            identified from the measured poses so far, or the nominal robot.
//   dh     — classical calibration: DH parameters identified from the measured poses.
#include <string>

#include "alcal/kinematics/dh_identification.hpp"

namespace alcal {

enum class ModelKind { Mlp, Hybrid, Dh };
ModelKind model_kind_from_string(const std::string& name);  // "mlp", "hybrid", "dh"
std::string to_string(ModelKind k);

enum class HybridBase { Identified, Nominal };
HybridBase hybrid_base_from_string(const std::string& name);  // "identified", "nominal"
std::string to_string(HybridBase b);

struct ModelSettings {
  ModelKind kind = ModelKind::Mlp;
  HybridBase base = HybridBase::Identified;                           // hybrid only
  IdentificationOptions identification{.include_fixed_links = true};  // hybrid and dh
  bool identifies_dh() const {
    return kind == ModelKind::Dh || (kind == ModelKind::Hybrid && base == HybridBase::Identified);
  }
};

}  // namespace alcal

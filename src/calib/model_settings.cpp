#include "alcal/calib/model_settings.hpp"

#include "alcal/core/error.hpp"

namespace alcal {

ModelKind model_kind_from_string(const std::string& name) {
  if (name == "mlp") return ModelKind::Mlp;
  if (name == "hybrid") return ModelKind::Hybrid;
  if (name == "dh") return ModelKind::Dh;
  throw ConfigError("unknown model kind '" + name + "' (valid: mlp, hybrid, dh)");
}

std::string to_string(ModelKind k) {
  switch (k) {
    case ModelKind::Mlp:
      return "mlp";
    case ModelKind::Hybrid:
      return "hybrid";
    case ModelKind::Dh:
      return "dh";
  }
  return "?";
}

HybridBase hybrid_base_from_string(const std::string& name) {
  if (name == "identified") return HybridBase::Identified;
  if (name == "nominal") return HybridBase::Nominal;
  throw ConfigError("unknown value '" + name + "' (valid: identified, nominal)");
}

std::string to_string(HybridBase b) { return b == HybridBase::Nominal ? "nominal" : "identified"; }

}  // namespace alcal

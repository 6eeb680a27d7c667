#pragma once
// Runs a block of a test under one instruction-set variant (core/isa.hpp), then restores
// the one that was active: for each variant this machine can run.
#include "alcal/core/isa.hpp"

namespace alcal::test {

class ForcedIsa {
 public:
  explicit ForcedIsa(Isa isa) : previous_(active_isa()) { set_isa(isa); }
  ~ForcedIsa() { set_isa(previous_); }
  ForcedIsa(const ForcedIsa&) = delete;
  ForcedIsa& operator=(const ForcedIsa&) = delete;

 private:
  Isa previous_;
};

}  // namespace alcal::test

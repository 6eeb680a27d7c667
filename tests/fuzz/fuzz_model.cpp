// libFuzzer target for the model reader (tools/fuzz model SECONDS).
#include <cstddef>
#include <cstdint>

#include "fuzz_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  alcal::fuzz::model_input(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}

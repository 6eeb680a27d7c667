// libFuzzer target for sealed cell files (tools/fuzz cell SECONDS).
#include <cstddef>
#include <cstdint>

#include "fuzz_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  alcal::fuzz::cell_input(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}

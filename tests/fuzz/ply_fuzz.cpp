// The PLY reader (binary little/big endian and ASCII, any property list).

#include "diastereo/io/ply.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  const auto path = fuzz::write_input(data, size, "cloud.ply");
  fuzz::expect_clean_refusal([&] { io::read_ply(path); });
  return 0;
}

// The LAS reader (LAS 1.0 to 1.4, point formats 0 to 10, VLRs, EVLRs, Extra Bytes, WKT).

#include "diastereo/io/las.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  const auto path = fuzz::write_input(data, size, "cloud.las");
  fuzz::expect_clean_refusal([&] { io::read_las(path); });
  return 0;
}

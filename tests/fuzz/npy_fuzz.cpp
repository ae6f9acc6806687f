// The NPY reader (the MonSter training layout's arrays, eval-disparity's .npy / .iio GT).

#include "diastereo/eval/npy.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  const auto path = fuzz::write_input(data, size, "array.npy");
  fuzz::expect_clean_refusal([&] { eval::read_npy_image(path); });
  return 0;
}

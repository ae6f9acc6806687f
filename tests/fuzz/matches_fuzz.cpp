// Match files, JSON or CSV (the first byte picks which the bytes are read as).

#include "diastereo/match/match_io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  if (size == 0) return 0;
  const auto path = fuzz::write_input(data + 1, size - 1, data[0] & 1 ? "m.csv" : "m.json");
  fuzz::expect_clean_refusal([&] { match::read_matches(path); });
  return 0;
}

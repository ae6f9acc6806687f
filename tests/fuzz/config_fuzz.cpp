// The pipeline config: every key of every stage, read and checked at load.

#include <nlohmann/json.hpp>

#include "diastereo/pipeline/config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  const nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, false);
  if (doc.is_discarded()) return 0;
  fuzz::expect_clean_refusal([&] {
    const pipeline::Config c = pipeline::parse_config(doc, fuzz::scratch(), "fuzz.json");
    pipeline::to_json(c);
  });
  return 0;
}

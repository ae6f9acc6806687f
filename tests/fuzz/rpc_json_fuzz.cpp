// The RPC JSON shapes (our sidecar, DFC2019, bare rpcm) from a parsed document.

#include <nlohmann/json.hpp>

#include "diastereo/rpc/json.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  const nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, false);
  if (doc.is_discarded()) return 0;
  fuzz::expect_clean_refusal([&] {
    const rpc::RpcModel m = rpc::rpc_from_json(doc, "fuzz.json");
    rpc::to_json(m);
  });
  return 0;
}

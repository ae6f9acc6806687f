// rpc::read_rpc on arbitrary bytes: every format is detected from the content (JSON, the XML
// dialects, RPC text, RPB, then GDAL), so one target reaches every reader.

#include "diastereo/rpc/read.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace diastereo;
  const auto path = fuzz::write_input(data, size, "camera_RPC.TXT");
  fuzz::expect_clean_refusal([&] {
    const rpc::RpcModel m = rpc::read_rpc(path);
    rpc::project(m, {m.lon_offset, m.lat_offset, m.alt_offset});  // a read model is usable
  });
  return 0;
}

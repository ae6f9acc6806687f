// read_rectification on damaged rect.json files: the regression inputs the sidecar fuzzer found
// (tests/fuzz/corpus/sidecar/regression_*) must stay clean refusals naming the file and field.

#include "diastereo/rectify/sidecar.hpp"

#include <gtest/gtest.h>

#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/io/file.hpp"
#include "support/test_support.hpp"

namespace diastereo::rectify {
namespace {

namespace fs = std::filesystem;

// The fuzzer's input: a selector byte (0 = rect.json), then the file.
std::string fuzz_reproducer(const std::string& name) {
  const std::string bytes =
      io::read_file(fs::path(DIASTEREO_SOURCE_DIR) / "tests/fuzz/corpus/sidecar" / name);
  EXPECT_FALSE(bytes.empty());
  return bytes.substr(1);
}

TEST(ReadRectification, ARectJsonWithoutItsRpcIsAnInputErrorNamingTheField) {
  test::ScratchDir dir;
  fs::create_directories(dir / "rect");
  test::write_text(dir / "rect" / "rect.json", fuzz_reproducer("regression_rect_without_rpc"));
  const Error e = test::error_from([&] { read_rectification(dir / "rect" / "rect.json"); });
  EXPECT_EQ(e.kind(), ErrorKind::Input) << e.what();
  const std::string message = e.what();
  EXPECT_NE(message.find("rect.json"), std::string::npos) << message;
  EXPECT_NE(message.find("rpc"), std::string::npos) << message;
}

}  // namespace
}  // namespace diastereo::rectify

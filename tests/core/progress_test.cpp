#include "diastereo/core/progress.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <thread>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo {
namespace {

TEST(TerminalProgress, PrintsGdalStyleTicksOnceEach) {
  std::ostringstream out;
  TerminalProgress p(out);
  for (int i = 0; i <= 100; ++i) p.update(i / 100.0);
  p.update(1.0);  // repeated completion prints nothing more
  EXPECT_EQ(out.str(), "0...10...20...30...40...50...60...70...80...90...100 - done.\n");
}

TEST(TerminalProgress, IgnoresBackwardsAndClampsOutOfRange) {
  std::ostringstream out;
  TerminalProgress p(out);
  p.update(0.5);
  p.update(0.2);
  EXPECT_EQ(out.str(), "0...10...20...30...40...50");
  p.update(7.0);
  EXPECT_EQ(out.str(), "0...10...20...30...40...50...60...70...80...90...100 - done.\n");
}

TEST(LineProgress, OneLinePerStepAndAlwaysTheEnd) {
  std::ostringstream out;
  LineProgress p(out, "warp", 0.25, std::chrono::seconds(3600));
  for (int i = 0; i <= 100; ++i) p.update(i / 100.0, "tiles");
  std::vector<std::string> lines;
  std::istringstream in(out.str());
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u);  // 0, 25, 50, 75, 100 %
  EXPECT_EQ(lines.front().rfind("warp:   0%", 0), 0u) << lines.front();
  EXPECT_NE(lines.back().find("100%"), std::string::npos);
  EXPECT_NE(lines.back().find("tiles"), std::string::npos);
}

TEST(ScaledProgress, MapsSubTaskOntoItsShare) {
  std::ostringstream out;
  TerminalProgress parent(out);
  ScaledProgress second_half(parent, 0.5, 1.0);
  second_half.update(0.0);
  EXPECT_EQ(out.str(), "0...10...20...30...40...50");
}

TEST(ProgressCounter, CountsFromManyThreads) {
  std::ostringstream out;
  TerminalProgress sink(out);
  ProgressCounter counter(sink, 400);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 100; ++i) counter.advance();
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(out.str(), "0...10...20...30...40...50...60...70...80...90...100 - done.\n");
}

TEST(MakeProgress, NoneIsSilentAndLinesWhenNotATerminal) {
  std::ostringstream out;
  make_progress(ProgressStyle::None, out)->update(1.0);
  EXPECT_TRUE(out.str().empty());
  make_progress(ProgressStyle::Auto, out, "x")->update(1.0);  // a stringstream is no terminal
  EXPECT_EQ(out.str().rfind("x: 100%", 0), 0u) << out.str();
}

TEST(Error, KindsMapToTheDocumentedExitCodes) {
  EXPECT_EQ(exit_code(ErrorKind::Usage), 2);
  EXPECT_EQ(exit_code(ErrorKind::Input), 3);
  EXPECT_EQ(exit_code(ErrorKind::Resource), 4);
  EXPECT_EQ(exit_code(ErrorKind::Runtime), 1);
  try {
    throw_input_error("a.tif", ": band ", 4, " out of range");
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Input);
    EXPECT_STREQ(e.what(), "a.tif: band 4 out of range");
  }
}

}  // namespace
}  // namespace diastereo

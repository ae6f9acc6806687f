// A run's exit status comes from its units' reports (pipeline::RunReport::exit_code), with the
// statuses of core/error.hpp: the driver only prints.

#include <gtest/gtest.h>

#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/diastereo.hpp"

namespace diastereo::pipeline {
namespace {

RunReport report_of(const std::vector<int>& codes) {  // -1: the unit succeeded
  RunReport r;
  for (std::size_t i = 0; i < codes.size(); ++i) {
    UnitReport u;
    u.index = static_cast<int>(i);
    u.status = codes[i] < 0 ? "ok" : "failed";
    u.exit_code = codes[i] < 0 ? 0 : codes[i];
    r.units.push_back(u);
  }
  return r;
}

TEST(RunExitCode, IsZeroWhenEveryUnitSucceeded) {
  EXPECT_EQ(report_of({-1, -1, -1}).exit_code(), 0);
}

TEST(RunExitCode, SomeUnitsFailedIsPartial) {
  EXPECT_EQ(report_of({-1, kExitInput, -1}).exit_code(), kExitPartial);
  EXPECT_EQ(report_of({kExitInput, -1}).exit_code(), kExitPartial);  // the first one too
}

TEST(RunExitCode, AllFailedForOneReasonIsThatReason) {
  EXPECT_EQ(report_of({kExitResource}).exit_code(), kExitResource);
  EXPECT_EQ(report_of({kExitInput, kExitInput}).exit_code(), kExitInput);
  EXPECT_EQ(report_of({kExitInput, kExitResource}).exit_code(), kExitPartial);
  EXPECT_EQ(report_of({kExitPartial, kExitPartial}).exit_code(), kExitPartial);
}

}  // namespace
}  // namespace diastereo::pipeline

// The stage list is defined once (pipeline/diastereo.hpp kStages): names and order come from it.
#include <gtest/gtest.h>

#include "diastereo/core/error.hpp"
#include "diastereo/pipeline/diastereo.hpp"

namespace diastereo::pipeline {
namespace {

TEST(Stages, NamesRoundTripInRunOrder) {
  const std::vector<std::string> names = stage_names();
  ASSERT_EQ(names.size(), kStages.size());
  EXPECT_EQ(names, (std::vector<std::string>{"rectify", "match", "triangulate", "merge"}));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const Stage s = parse_stage(names[i]);
    EXPECT_EQ(static_cast<std::size_t>(s), i);  // --from compares stages by order
    EXPECT_EQ(to_string(s), names[i]);
  }
}

TEST(Stages, AnUnknownNameListsTheStages) {
  try {
    parse_stage("dense");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Usage);
    EXPECT_NE(std::string(e.what()).find("rectify, match, triangulate, merge"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace diastereo::pipeline

// The sidecars stages read back (the first byte picks which): rect.json, plan.json, a
// pointcloud sidecar (cloud.json), survey.json, unit.json (through the completeness check of a
// unit), bundle.json (through the reuse check), and disp.json / height.json as the generic
// sidecar reader and its typed fields see them.

#include "diastereo/bundle/bundle_adjust.hpp"
#include "diastereo/dsm/sources.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/pipeline/diastereo.hpp"
#include "diastereo/pipeline/plan.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/rectify/survey.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace diastereo;

const pipeline::Plan& one_unit_plan() {
  static const pipeline::Plan plan = [] {
    pipeline::Plan p;
    p.config.images = {{fuzz::scratch() / "a.tif", {}, "", {}},
                       {fuzz::scratch() / "b.tif", {}, "", {}}};
    p.config.output = fuzz::scratch() / "run";
    p.pairs = {{0, 1}};
    p.units = {{0, 0, 1, {0, 0, 64, 64}, "pairs/00_01/tile"}};
    return p;
  }();
  return plan;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t which = data[0] % 7;
  ++data, --size;
  switch (which) {
    case 0: {
      const auto path = fuzz::write_input(data, size, "rect/rect.json");
      fuzz::expect_clean_refusal([&] { rectify::read_rectification(path); });
      break;
    }
    case 1: {
      const auto path = fuzz::write_input(data, size, "plan.json");
      fuzz::expect_clean_refusal([&] { pipeline::read_plan(path); });
      break;
    }
    case 2: {
      const auto path = fuzz::write_input(data, size, "cloud.json");
      fuzz::expect_clean_refusal([&] { dsm::open_source(path, 32631); });
      break;
    }
    case 3: {
      const auto path = fuzz::write_input(data, size, "survey.json");
      fuzz::expect_clean_refusal(
          [&] { rectify::read_survey_if_current(path, "0123456789abcdef"); });
      break;
    }
    case 4: {
      fuzz::write_input(data, size, "run/pairs/00_01/tile/unit.json");
      const pipeline::Plan& plan = one_unit_plan();
      fuzz::expect_clean_refusal([&] { pipeline::unit_complete(plan, plan.units[0]); });
      break;
    }
    case 5: {
      fuzz::write_input(data, size, "ba/bundle.json");
      bundle::BundleJob job;
      job.images = {{fuzz::scratch() / "a.tif", {}, {}}, {fuzz::scratch() / "b.tif", {}, {}}};
      job.output_dir = fuzz::scratch() / "ba";
      fuzz::expect_clean_refusal([&] { bundle::reusable_result(job); });
      break;
    }
    default: {
      const auto path = fuzz::write_input(data, size, "disp.json");
      fuzz::expect_clean_refusal([&] {
        const nlohmann::json doc = io::read_sidecar(path, "disparity");
        io::sidecar_field<double>(doc, "/disparity_range/0", path);
        io::sidecar_field_or<std::string>(doc, "/files/disparity", path, "disp.tif");
      });
    }
  }
  return 0;
}

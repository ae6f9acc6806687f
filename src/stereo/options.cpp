#include "diastereo/stereo/options.hpp"

namespace diastereo::stereo {
namespace {

using io::OptionSpec;
using io::OptionType;
using nlohmann::json;

bool supported_census(const CensusWindow& w) {
  return w.width % 2 == 1 && w.height % 2 == 1 && w.width >= 3 && w.width <= 9 && w.height >= 3 &&
         w.height <= 7;
}

io::OptionTable<SgmOptions> make_sgm_options() {
  io::OptionTable<SgmOptions> t;
  t.custom(
      {.key = "census",
       .type = OptionType::Integers,
       .help = "Census window W H",
       .expected = "odd sizes W H, width 3 to 9 and height 3 to 7 (e.g. 5 5, 7 5, 9 7)",
       .count = 2},
      [](const SgmOptions& o) {
        return json{o.census.width, o.census.height};
      },
      [](SgmOptions& o, const json& v) {
        o.census = {v[0].get<int>(), v[1].get<int>()};
      },
      [](const SgmOptions& o) { return supported_census(o.census); });
  t.field(
      {.key = "paths", .help = "Aggregation paths (MGM: 4 or 8)", .expected = "4, 5, 8 or 16"},
      [](auto& o) -> auto& { return o.paths; },
      [](int p) { return p == 4 || p == 5 || p == 8 || p == 16; });
  t.field(
      {.key = "mgm", .help = "MGM: each recursion averages several neighbours (s2p's 'mgm')"},
      [](auto& o) -> auto& { return o.mgm; });
  t.field(
      {.key = "mgm_neighbours", .help = "Neighbours per MGM recursion", .expected = "2 to 4"},
      [](auto& o) -> auto& { return o.mgm_neighbours; }, io::from_to(2, 4));
  t.field(
      {.key = "p1", .help = "Penalty of a 1-px disparity step (5x5 census scale)"},
      [](auto& o) -> auto& { return o.p1; }, io::at_least(0));
  t.field(
      {.key = "p2", .help = "Penalty of a larger step (5x5 census scale)", .expected = ">= p1"},
      [](auto& o) -> auto& { return o.p2; }, [](double p) { return p >= 0; });
  t.name(
      {.key = "subpixel", .help = "Sub-pixel refinement"},
      [](auto& o) -> auto& { return o.subpixel; }, subpixel_names());
  t.name(
      {.key = "subpixel_from",
       .help = "Fit on the 3x3 census costs (costs) or on the aggregated S (aggregate, as s2p)"},
      [](auto& o) -> auto& { return o.subpixel_from_costs; }, subpixel_source_names());
  t.field(
      {.key = "uniqueness",
       .help = "Keep a pixel when best < R x the best cost 2+ px away (1: off)",
       .expected = "in (0, 1]"},
      [](auto& o) -> auto& { return o.uniqueness; }, [](double u) { return u > 0 && u <= 1; });
  t.field(
      {.key = "left_right",
       .help = "Left-right consistency check",
       .former_flags = {"!--no-lr-check"}},
      [](auto& o) -> auto& { return o.left_right; });
  t.field(
      {.key = "left_right_tau",
       .help = "Left-right tolerance",
       .unit = "px",
       .former_flags = {"--lr-tau"}},
      [](auto& o) -> auto& { return o.left_right_tau; }, io::at_least(0));
  t.field(
      {.key = "median", .help = "3x3 median of the disparity"},
      [](auto& o) -> auto& { return o.median; });
  t.field(
      {.key = "speckle_size", .help = "Remove regions up to this many px (0: off)"},
      [](auto& o) -> auto& { return o.speckle_size; }, io::at_least(0));
  t.field(
      {.key = "speckle_range", .help = "Disparity step inside a region", .unit = "px"},
      [](auto& o) -> auto& { return o.speckle_range; }, io::at_least(0));
  t.field(
      {.key = "rim_jump",
       .help = "Drop pixels this many px above the nearest valid pixel of a row or column "
               "(foreground rims; 0: off)",
       .unit = "px"},
      [](auto& o) -> auto& { return o.rim_jump; }, io::at_least(0));
  t.field(
      {.key = "rim_reach", .help = "How far across a hole the rim test looks", .unit = "px"},
      [](auto& o) -> auto& { return o.rim_reach; }, io::at_least(0));
  t.field(
      {.key = "overcount_fix",
       .help = "Choose on S - (paths - 1) C instead of S (null / auto: on with mgm)"},
      [](auto& o) -> auto& { return o.overcount_fix; });
  t.field(
      {.key = "memory_limit_mb", .help = "Refuse to run above this", .unit = "MiB"},
      [](auto& o) -> auto& { return o.memory_limit_mb; }, io::positive());
  t.check([](const SgmOptions& o) {
    if (!(o.p2 >= o.p1))
      throw_usage_error("the penalties need 0 <= p1 <= p2, got p1 ", o.p1, " and p2 ", o.p2);
    check_aggregation_options(aggregation_options(o), census_bits(o.census));
  });
  return t;
}

io::OptionTable<MonsterInferJob> make_monster_options() {
  io::OptionTable<MonsterInferJob> t;
  t.field(
      {.key = "model", .help = "TorchScript export of scripts/export_monster.py"},
      [](auto& j) -> auto& { return j.model; });
  t.field(
      {.key = "device", .help = "auto, cpu, cuda or cuda:N"},
      [](auto& j) -> auto& { return j.device; });
  t.field(
      {.key = "precision",
       .help = "fp32 (paper), fp16 or bf16 (autocast)",
       .names = {"fp32", "fp16", "bf16"}},
      [](auto& j) -> auto& { return j.precision; });
  t.field(
      {.key = "overlap", .help = "Overlap of neighbouring tiles", .unit = "px", .in_config = false},
      [](auto& j) -> auto& { return j.overlap; }, io::at_least(0));
  t.field(
      {.key = "centre_crop",
       .help = "Centre-crop sides longer than N (paper: 1024; 0: none); NaN outside the crop",
       .unit = "px",
       .in_config = false,
       .former_flags = {"--center-crop"}},
      [](auto& j) -> auto& { return j.centre_crop; }, io::at_least(0));
  t.field(
      {.key = "normalize",
       .help = "paper, or percentile:P1,P2 (e.g. percentile:1,99)",
       .in_config = false},
      [](auto& j) -> auto& { return j.normalize; });
  t.field(
      {.key = "iterations",
       .help = "Refuse an export whose GRU iteration count is not N (paper: 32; 0: any)",
       .in_config = false,
       .former_flags = {"--iters-check"}},
      [](auto& j) -> auto& { return j.iterations; }, io::at_least(0));
  t.field(
      {.key = "batch",
       .help = "Pairs per forward call; must equal the export's (0: the export's)",
       .in_config = false},
      [](auto& j) -> auto& { return j.batch; }, io::at_least(0));
  t.field(
      {.key = "architecture",
       .help = "Required diastereo.json architecture (empty: any)",
       .in_config = false},
      [](auto& j) -> auto& { return j.architecture; });
  t.field(
      {.key = "strict_range",
       .help = "Refuse a disparity range outside [0, max_disp] instead of shifting the right "
               "image into it",
       .in_config = false},
      [](auto& j) -> auto& { return j.strict_range; });
  return t;
}

}  // namespace

const io::OptionTable<SgmOptions>& sgm_options() {
  return io::table_of<make_sgm_options>();
}

const io::OptionTable<MonsterInferJob>& monster_options() {
  return io::table_of<make_monster_options>();
}

}  // namespace diastereo::stereo

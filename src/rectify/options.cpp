#include "diastereo/rectify/options.hpp"

#include "diastereo/match/features.hpp"
#include "diastereo/rectify/warp.hpp"

namespace diastereo::rectify {
namespace {

io::OptionTable<RectifyJob> make_rectify_options() {
  io::OptionTable<RectifyJob> t;
  t.field(
      {.key = "matcher",
       .help = "Sparse matcher of the rectification",
       .names = match::feature_method_names().names()},
      [](auto& j) -> auto& { return j.matcher; });
  t.field(
      {.key = "model", .help = "Learned matcher model file (disk-lightglue)"},
      [](auto& j) -> auto& { return j.model; });
  t.field(
      {.key = "warp",
       .help = "float (bicubic, NaN outside) or paper (bilinear, 0 outside, 8-bit)",
       .names = warp_mode_names().names()},
      [](auto& j) -> auto& { return j.warp; });
  t.field(
      {.key = "margin_px",
       .help = "Minimum disparity after the translation",
       .unit = "px",
       .former_flags = {"--margin"}},
      [](auto& j) -> auto& { return j.options.margin_px; });
  t.field(
      {.key = "quantile",
       .help = "Quantile of the matches' heights taken on each side of the range",
       .expected = "a share in [0, 0.5)"},
      [](auto& j) -> auto& { return j.options.quantile; },
      [](double q) { return q >= 0 && q < 0.5; });
  t.field(
      {.key = "vertical_gate_px",
       .help = "Drop matches this far from the median vL - vR",
       .unit = "px",
       .former_flags = {"--vertical-gate"}},
      [](auto& j) -> auto& { return j.options.vertical_gate_px; }, io::positive());
  t.field(
      {.key = "min_matches", .help = "Fewer usable matches: altitude-range fallback"},
      [](auto& j) -> auto& { return j.options.min_matches; }, io::at_least(0));
  t.field(
      {.key = "survey_max_pixels",
       .help = "Match the survey on an overview of at most this many pixels",
       .expected = "a number >= 10000"},
      [](auto& j) -> auto& { return j.survey_max_pixels; }, [](double p) { return p >= 1e4; });
  t.field(
      {.key = "row_band_px",
       .help = "Look for a keypoint's match this many rows around it on the rectified "
               "canvas (0: anywhere)",
       .unit = "px",
       .expected = "a number >= 0 (0: no band)"},
      [](auto& j) -> auto& { return j.row_band_px; }, io::at_least(0));
  t.field(
      {.key = "roi_margin_px",
       .help = "Grow the ROI by this many pixels",
       .unit = "px",
       .in_config = false,
       .former_flags = {"--roi-margin"}},
      [](auto& j) -> auto& { return j.options.roi_margin_px; }, io::at_least(0));
  t.field(
      {.key = "virtual_grid",
       .help = "Virtual RPC matches per axis",
       .expected = "at least 2",
       .in_config = false},
      [](auto& j) -> auto& { return j.options.virtual_grid; }, io::at_least(2));
  t.field(
      {.key = "extend_left",
       .help = "Widen the canvas to the left by d_max so every ROI pixel can be matched",
       .in_config = false},
      [](auto& j) -> auto& { return j.options.extend_left; });
  t.field(
      {.key = "survey_context_px",
       .help = "Survey the ROI grown by this many pixels (< 0: by the ROI's larger side)",
       .unit = "px",
       .in_config = false,
       .former_flags = {"--survey-context"}},
      [](auto& j) -> auto& { return j.survey_context_px; });
  return t;
}

}  // namespace

const io::OptionTable<RectifyJob>& rectify_options() {
  return io::table_of<make_rectify_options>();
}

}  // namespace diastereo::rectify

// rpc-info: what an RPC camera model says — summary, footprint, projection and localization.

#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/rpc/rpc_info.hpp"

namespace {

using nlohmann::json;

struct Options {
  std::string input;
  std::optional<int> model_index;
  std::optional<double> footprint_height;
  std::vector<double> project;   // lon lat h
  std::vector<double> localize;  // x y h
  bool as_json = false;
};

void print_summary(const json& s, std::ostream& out) {
  const json& rpc = s["rpc"];
  out << "File:        " << s["file"].get<std::string>() << '\n'
      << "Format:      " << s["format"].get<std::string>() << '\n'
      << "Sensor:      " << (s["sensor"].is_null() ? "unknown" : s["sensor"].get<std::string>())
      << '\n';
  const json& d = s["image_domain"];
  if (s.contains("image_size"))
    out << "Image size:  " << s["image_size"][0] << " x " << s["image_size"][1] << " pixels\n";
  else
    out << "Image size:  unknown (RPC domain x " << d["x_min"] << " .. " << d["x_max"] << ", y "
        << d["y_min"] << " .. " << d["y_max"] << ")\n";
  if (s.contains("crop_offset") && !s["crop_offset"].is_null())
    out << "Crop:        of the product the RPC file describes, at pixel offset ("
        << s["crop_offset"]["x"] << ", " << s["crop_offset"]["y"]
        << ") (the image's geotransform; included in the offsets)\n";
  if (s.contains("correction") && !s["correction"].is_null())
    out << "Correction:  dx " << s["correction"]["dx_px"] << " px, dy " << s["correction"]["dy_px"]
        << " px against " << s["correction"]["reference"].get<std::string>()
        << " (bundle-adjust; included in the offsets)\n";
  out << std::setprecision(12) << "Offsets:     row " << rpc["row_offset"] << ", col "
      << rpc["col_offset"] << ", lat " << rpc["lat_offset"] << ", lon " << rpc["lon_offset"]
      << ", alt " << rpc["alt_offset"] << '\n'
      << "Scales:      row " << rpc["row_scale"] << ", col " << rpc["col_scale"] << ", lat "
      << rpc["lat_scale"] << ", lon " << rpc["lon_scale"] << ", alt " << rpc["alt_scale"] << '\n'
      << "Altitudes:   " << s["altitude_range_m"][0] << " .. " << s["altitude_range_m"][1] << " m\n"
      << "Inverse:     " << (s["has_inverse_coefficients"].get<bool>() ? "yes" : "no") << '\n';
  if (s["gsd_m"].is_null()) {
    out << "GSD:         unknown (localization did not converge at the image centre)\n";
  } else {
    out << std::setprecision(3) << "GSD:         " << s["gsd_m"]["along_x"].get<double>()
        << " m (x) x " << s["gsd_m"]["along_y"].get<double>() << " m (y) at "
        << s["gsd_m"]["height_m"] << " m\n";
  }
}

int run(const Options& opt) {
  diastereo::rpc::RpcInfoJob job{opt.input, opt.model_index, opt.footprint_height, {}, {}};
  if (opt.project.size() == 3) job.project = {opt.project[0], opt.project[1], opt.project[2]};
  if (opt.localize.size() == 3) job.localize = {opt.localize[0], opt.localize[1], opt.localize[2]};
  const bool only_queries = job.footprint_height || job.project || job.localize;
  const json out = diastereo::rpc::run_rpc_info(job);

  std::cout << std::setprecision(15);
  if (opt.as_json) {
    std::cout << out.dump(2) << '\n';
    return 0;
  }
  if (!only_queries) print_summary(out, std::cout);
  if (out.contains("footprint")) std::cout << out["footprint"].dump() << '\n';
  if (out.contains("projection")) {
    std::cout << out["projection"]["x"].get<double>() << ' ' << out["projection"]["y"].get<double>()
              << '\n';
  }
  if (out.contains("localization")) {
    const json& g = out["localization"];
    std::cout << g["lon"].get<double>() << ' ' << g["lat"].get<double>();
    if (!g["converged"].get<bool>())
      std::cout << " (did not converge: residual " << g["residual_px"].get<double>() << " px)";
    std::cout << '\n';
    if (!g["converged"].get<bool>()) return diastereo::kExitOther;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  diastereo::cli::Tool tool(
      {"rpc-info",
       "Print what an RPC camera model says: format, sensor, image size, offsets and scales, "
       "altitude range and approximate ground sampling distance; its footprint as GeoJSON; the "
       "projection of a ground point or the localization of a pixel. IMAGE_OR_RPC_FILE is an "
       "image with RPC metadata (GeoTIFF tags, .RPB or _RPC.TXT beside it) or a standalone RPC "
       "file (DigitalGlobe or DIMAP XML, RPC text, RPB, rpcm/DFC2019 JSON, diastereo sidecar). "
       "Pixel coordinates are 0-based with integers at pixel centres.",
       "rpc-info img_01.tif\n  rpc-info rpc_WV3.xml --footprint 50\n"
       "  rpc-info img_01.tif --localize 511.5 511.5 100 --json"});
  Options opt;
  CLI::App& app = tool.app();
  app.add_option("IMAGE_OR_RPC_FILE", opt.input, "Image or RPC file")->required();
  app.add_option("--model-index", opt.model_index,
                 "Which model of a file holding several (ENMAP: band number, 1-based)");
  app.add_option("--footprint", opt.footprint_height,
                 "Print the image footprint at this height (m above the ellipsoid) as GeoJSON");
  app.add_option("--project", opt.project, "Project a ground point: LON LAT H (degrees, m)")
      ->expected(3);
  app.add_option("--localize", opt.localize, "Localize a pixel: X Y H (column, row, m)")
      ->expected(3);
  app.add_flag("--json", opt.as_json, "Print JSON instead of text");
  return tool.run(argc, argv, [&](const diastereo::cli::Context&) { return run(opt); });
}

// synth-scene: a synthetic town seen by satellites on several dates, with exact ground truth.

#include <cmath>
#include <iostream>
#include <optional>

#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/synth/synth_scene.hpp"

namespace {

using namespace diastereo;

struct Options {
  std::string preset = "diachronic";
  std::string scene_file;
  std::string out_dir;
  int views = 6;
  std::optional<std::uint64_t> seed;
  std::optional<double> lon, lat, size_m, gsd_m;
  std::optional<int> epsg;
  bool hilly = false, water = false, rgb = false;
  int clouds = 0, cloud_view = -1;
  bool write_xyz = false, quicklook = false;
  std::string layout = "plain";
  std::string aoi = "SYN_001";
  std::vector<double> rpc_bias;                            // x y for every view but the first
  std::vector<std::string> view_bias, view_bias_epipolar;  // "I,X,Y" and "I,J,D" each
  io::OutputFormat raster_format;
};

// "I,A,B": a view index (0-based, below `views`) and two numbers; Error(Usage) naming `flag`.
std::vector<double> numbers_of(const std::string& text, const char* flag, std::size_t views) {
  std::vector<double> f;
  std::size_t start = 0;
  try {
    while (start <= text.size()) {
      const std::size_t comma = text.find(',', start);
      const std::string part =
          text.substr(start, comma == std::string::npos ? comma : comma - start);
      std::size_t used = 0;
      f.push_back(std::stod(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  } catch (const std::exception&) {
    f.clear();
  }
  if (f.size() != 3 || f[0] != std::floor(f[0]) || f[0] < 0 || f[0] >= double(views) ||
      !std::isfinite(f[1]) || !std::isfinite(f[2]))
    throw_usage_error(flag, " \"", text, "\": expected VIEW,A,B with VIEW a view index from 0 to ",
                      views - 1, " and two numbers");
  return f;
}

synth::DatasetSpec resolve_spec(const Options& opt) {
  synth::DatasetSpec spec = synth::preset_spec(opt.preset, opt.views);
  if (!opt.scene_file.empty()) {
    const std::string text = io::read_file(opt.scene_file);
    nlohmann::json overrides;
    try {
      overrides = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      throw_input_error(opt.scene_file, ": not valid JSON (", e.what(), ")");
    }
    spec = synth::apply_overrides(spec, overrides, opt.scene_file);
  }
  synth::SceneSpec& s = spec.scene;
  if (opt.seed) s.seed = *opt.seed;
  if (opt.lon) s.center_lon = *opt.lon;
  if (opt.lat) s.center_lat = *opt.lat;
  if (opt.size_m) s.size_m = *opt.size_m;
  if (opt.gsd_m) s.gsd_m = *opt.gsd_m;
  if (opt.epsg) s.epsg = *opt.epsg;
  if (opt.hilly) s.relief_m = 30;
  if (opt.water) s.water = true;
  for (std::size_t i = 0; i < spec.views.size(); ++i) {
    synth::ViewSpec& v = spec.views[i];
    if (opt.rgb) v.rgb = true;
    if (!opt.rpc_bias.empty() && i > 0)
      v.rpc_bias_x_px = opt.rpc_bias[0], v.rpc_bias_y_px = opt.rpc_bias[1];
  }
  if (opt.clouds > 0) {  // in one view: the last unless --cloud-view says which
    const int k = opt.cloud_view >= 0 ? opt.cloud_view : static_cast<int>(spec.views.size()) - 1;
    if (k >= static_cast<int>(spec.views.size()))
      throw_usage_error("--cloud-view ", k, ": the preset has ", spec.views.size(),
                        " views (0-based)");
    spec.views[std::size_t(k)].clouds = opt.clouds;
  }
  for (const std::string& text : opt.view_bias) {
    const std::vector<double> f = numbers_of(text, "--view-bias", spec.views.size());
    spec.views[std::size_t(f[0])].rpc_bias_x_px += f[1];
    spec.views[std::size_t(f[0])].rpc_bias_y_px += f[2];
  }
  for (const std::string& text : opt.view_bias_epipolar) {
    const std::vector<double> f = numbers_of(text, "--view-bias-epipolar", spec.views.size());
    synth::ViewSpec& v = spec.views[std::size_t(f[0])];
    v.rpc_bias_epipolar_px = f[2];
    v.rpc_bias_epipolar_view = static_cast<int>(f[1]);
  }
  return spec;
}

void print_summary(const nlohmann::json& doc, std::ostream& out) {
  out << "scene: " << doc["grid"]["width"] << "x" << doc["grid"]["height"] << " cells at "
      << doc["grid"]["gsd_m"] << " m, EPSG:" << doc["epsg"] << ", " << doc["counts"]["buildings"]
      << " buildings, " << doc["counts"]["trees"] << " trees\n";
  for (const auto& v : doc["views"])
    out << "view " << v["name"].get<std::string>() << ": season " << v["season"].get<std::string>()
        << ", sun " << v["sun"]["elevation_deg"].get<double>() << "° at "
        << v["sun"]["azimuth_deg"].get<double>() << "°, RPC fit check max "
        << v["rpc_fit_check"]["max_px"].get<double>() << " px, rms "
        << v["rpc_fit_check"]["rms_px"].get<double>() << " px\n";
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"synth-scene",
       "Generate a synthetic town seen by satellites on several dates, with exact ground truth: a "
       "GT DSM and LAS classification (UTM, ellipsoidal heights), one uint16 GeoTIFF per view with "
       "its fitted RPC in the RPC metadata domain and the acquisition time in TIFFTAG_DATETIME, "
       "optional exact xyz rasters of the visible surface, PNG quicklooks, and scene.json with "
       "every parameter, the seed and the RPC fit residuals. Deterministic: the same seed and "
       "options give byte-identical rasters.",
       "synth-scene --preset diachronic --out demo --quicklook --write-xyz\n"
       "  synth-scene --preset multidate --views 8 --layout dfc --aoi SYN_002 --out multi\n"
       "  synth-scene --preset synchronic --scene my_scene.json --out custom"});
  Options opt;
  CLI::App& app = tool.app();
  app.add_option("--preset", opt.preset, "synchronic, diachronic, multidate or hard")
      ->check(CLI::IsMember({"synchronic", "diachronic", "multidate", "hard"}))
      ->capture_default_str();
  app.add_option("--scene", opt.scene_file,
                 "JSON file overriding the preset: {\"scene\": {...}, \"views\": [...]}")
      ->check(CLI::ExistingFile);
  tool.add_output(opt.out_dir, "Output folder (created)");
  app.add_option("--views", opt.views, "Number of views of the multidate preset")
      ->capture_default_str();
  app.add_option("--seed", opt.seed, "Scene seed");
  app.add_option("--lon", opt.lon, "Scene centre longitude (degrees)");
  app.add_option("--lat", opt.lat, "Scene centre latitude (degrees)");
  app.add_option("--size", opt.size_m, "Scene side in metres (default 256)");
  app.add_option("--gsd", opt.gsd_m, "Ground-truth grid spacing in metres (default 0.5)");
  app.add_option("--epsg", opt.epsg,
                 "Projected CRS of the scene (default: UTM zone of the centre)");
  app.add_flag("--hilly", opt.hilly, "Terrain with tens of metres of relief");
  app.add_flag("--water", opt.water, "Add a pond");
  app.add_option("--clouds", opt.clouds,
                 "Clouds (and their shadows) over one view, their outlines written as "
                 "<view>.clouds.geojson")
      ->check(CLI::Range(0, 20));
  app.add_option("--cloud-view", opt.cloud_view,
                 "The view with the clouds (0-based; default: last)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--rgb", opt.rgb, "3-band RGB views instead of panchromatic");
  app.add_option("--rpc-bias", opt.rpc_bias,
                 "Pointing error X Y (pixels) written into the RPCs of all views but the first")
      ->expected(2);
  app.add_option("--view-bias", opt.view_bias,
                 "I,X,Y: a pointing error of X columns (across the track) and Y rows (along it), "
                 "in pixels, written into the RPC of view I (0-based; any view, the first too); "
                 "repeatable, added to --rpc-bias");
  app.add_option("--view-bias-epipolar", opt.view_bias_epipolar,
                 "I,J,D: a pointing error of D pixels written into view I's RPC along its "
                 "epipolar direction against view J (positive: the pair's heights come out "
                 "higher by D pixels of parallax); repeatable");
  app.add_flag("--write-xyz", opt.write_xyz,
               "Write <view>.xyz.tif: E, N, h of the surface seen at each pixel");
  app.add_flag("--quicklook", opt.quicklook, "Write <view>.png quicklooks");
  app.add_option("--layout", opt.layout, "plain, or dfc for <AOI>_DSM.tif/.txt and <AOI>_CLS.tif")
      ->check(CLI::IsMember({"plain", "dfc"}))
      ->capture_default_str();
  app.add_option("--aoi", opt.aoi, "AOI name of the dfc layout")->capture_default_str();
  tool.add_output_format(opt.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) {
    const synth::DatasetSpec spec = resolve_spec(opt);
    synth::WriteSpec out{opt.out_dir, opt.write_xyz, opt.quicklook,
                         opt.layout,  opt.aoi,       opt.raster_format};
    const auto progress = ctx.progress();
    const io::Provenance provenance = ctx.provenance();
    const nlohmann::json doc =
        synth::write_dataset(spec, out, provenance, ctx.execution(progress.get()));
    if (!ctx.quiet()) print_summary(doc, std::cerr);
    return 0;
  });
}

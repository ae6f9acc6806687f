// Writes a synthetic dataset: GT rasters, one image (+ xyz, quicklook, sidecar) per view, and
// scene.json.

#include "diastereo/synth/synth_scene.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <set>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/io/quicklook.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/fit.hpp"
#include "diastereo/rpc/json.hpp"
#include "diastereo/rpc/write.hpp"
#include "diastereo/synth/clouds.hpp"
#include "diastereo/synth/heightfield.hpp"
#include "diastereo/synth/noise.hpp"

namespace diastereo::synth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void check_views(const DatasetSpec& spec) {
  if (spec.views.empty()) throw_usage_error("a dataset needs at least one view");
  std::set<std::string> names;
  for (const ViewSpec& v : spec.views) {
    if (v.name.empty() || v.name.find_first_of("/\\ ") != std::string::npos)
      throw_usage_error("view name '", v.name, "' must be non-empty, without spaces or slashes");
    if (!names.insert(v.name).second) throw_usage_error("two views are named '", v.name, "'");
    if (v.width < 16 || v.height < 16 || v.width > 20000 || v.height > 20000)
      throw_usage_error("view ", v.name, ": size ", v.width, "x", v.height,
                        " out of range (16 to 20000)");
    if (v.sun_elevation_deg.has_value() != v.sun_azimuth_deg.has_value())
      throw_usage_error("view ", v.name,
                        ": give both sun_elevation_deg and sun_azimuth_deg, or neither");
    if (v.sun_elevation_deg && !(*v.sun_elevation_deg > 0 && *v.sun_elevation_deg <= 90))
      throw_usage_error("view ", v.name, ": sun elevation ", *v.sun_elevation_deg,
                        "° is impossible (expected 0 to 90°)");
    if (v.season) season_names().parse(*v.season);
    parse_utc_seconds(v.datetime_utc);
  }
}

int month_of(const std::string& utc) {
  return std::stoi(utc.substr(5, 2));
}

// "2015-01-21T16:10:00Z" → "2015:01:21 16:10:00", the TIFF DateTime form.
std::string tiff_datetime(const std::string& utc) {
  std::string t = utc.substr(0, 19);
  t[4] = t[7] = ':';
  t[10] = ' ';
  return t;
}

struct ViewGeometry {
  PushbroomCamera camera;
  SunPosition sun;
  Season season;
};

ViewGeometry view_geometry(const Scene& scene, const ViewSpec& v) {
  const SunPosition sun =
      v.sun_elevation_deg
          ? SunPosition{*v.sun_elevation_deg, *v.sun_azimuth_deg}
          : sun_position(v.datetime_utc, scene.spec.center_lon, scene.spec.center_lat);
  if (sun.elevation_deg <= 0)
    throw_usage_error("view ", v.name, ": the sun is below the horizon at ", v.datetime_utc,
                      " (elevation ", sun.elevation_deg, "°); choose a daytime acquisition");
  const Season season = v.season
                            ? season_names().parse(*v.season)
                            : season_for_month(month_of(v.datetime_utc), scene.spec.center_lat);
  return {view_camera(scene, v), sun, season};
}

// The ground the RPC must cover: the scene plus what oblique looks see beyond it.
rpc::GroundVolume fit_volume(const Scene& scene, int epsg) {
  io::CrsTransform to_lonlat("EPSG:" + std::to_string(epsg), "EPSG:4326");
  const double margin = 60.0 + 0.5 * (scene.max_height() - scene.min_height());
  rpc::GroundVolume g{1e9, -1e9, 1e9, -1e9, scene.min_height() - 5, scene.max_height() + 5};
  const double e0 = scene.origin_e - margin,
               e1 = scene.origin_e + scene.width * scene.spec.gsd_m + margin;
  const double n1 = scene.origin_n + margin,
               n0 = scene.origin_n - scene.height * scene.spec.gsd_m - margin;
  for (double e : {e0, e1})
    for (double n : {n0, n1}) {
      double x = e, y = n;
      to_lonlat.forward(x, y);
      g.lon_min = std::min(g.lon_min, x), g.lon_max = std::max(g.lon_max, x);
      g.lat_min = std::min(g.lat_min, y), g.lat_max = std::max(g.lat_max, y);
    }
  return g;
}

// The pointing error of a view as an image-space map: rotation about the centre, then shift.
Point2 biased(const ViewSpec& v, const Point2& p) {
  const double a = v.rpc_rotation_deg * std::numbers::pi / 180.0;
  const double cx = 0.5 * v.width - 0.5, cy = 0.5 * v.height - 0.5;
  const double dx = p.x - cx, dy = p.y - cy;
  return {cx + std::cos(a) * dx - std::sin(a) * dy + v.rpc_bias_x_px,
          cy + std::sin(a) * dx + std::cos(a) * dy + v.rpc_bias_y_px};
}

json residuals_json(const rpc::FitResiduals& r) {
  return {{"max_px", r.max_px}, {"rms_px", r.rms_px}, {"points", r.points}};
}

struct FittedRpcs {
  rpc::FitResult exact;
  std::optional<rpc::FitResult> written;  // the biased one, when the view asks for a bias
};

FittedRpcs fit_view_rpcs(const Scene& scene, const ViewSpec& v, const PushbroomCamera& camera) {
  io::CrsTransform to_utm("EPSG:4326", "EPSG:" + std::to_string(scene.epsg));
  const rpc::GroundVolume volume = fit_volume(scene, scene.epsg);
  const auto exact = [&](const GeoPoint& g) {
    double e = g.lon, n = g.lat;
    to_utm.forward(e, n);
    return camera.project({e, n, g.h});
  };
  FittedRpcs out{rpc::fit_rpc(exact, volume), std::nullopt};
  if (v.rpc_bias_x_px != 0 || v.rpc_bias_y_px != 0 || v.rpc_rotation_deg != 0)
    out.written = rpc::fit_rpc([&](const GeoPoint& g) { return biased(v, exact(g)); }, volume);
  for (rpc::FitResult* r : {&out.exact, out.written ? &*out.written : nullptr}) {
    if (!r) continue;
    r->model.image_size = std::array<int, 2>{v.width, v.height};
    r->model.sensor = "diastereo synthetic pushbroom";
  }
  return out;
}

ImageF to_float(const Image<std::uint16_t>& image) {
  ImageF out(image.width(), image.height(), image.bands());
  for (std::size_t i = 0; i < image.size(); ++i) out.data()[i] = image.data()[i];
  return out;
}

ImageF dsm_with_geometry_nodata(const SurfaceRasters& s) {
  return s.dsm;
}

void write_gt(const Scene& scene, const SurfaceRasters& gt, const WriteSpec& out, json& files) {
  io::WriteOptions geo;
  geo.use(out.raster_format);
  geo.geotransform = scene.geotransform();
  geo.crs = "EPSG:" + std::to_string(scene.epsg);
  const bool dfc = out.layout == "dfc";
  const std::string dsm_name = dfc ? out.aoi + "_DSM.tif" : "gt_dsm.tif";
  const std::string cls_name = dfc ? out.aoi + "_CLS.tif" : "gt_cls.tif";
  io::write_raster(out.out_dir / dsm_name, dsm_with_geometry_nodata(gt), geo);
  io::write_raster(out.out_dir / cls_name, gt.cls, geo);
  files["gt_dsm"] = dsm_name;
  files["gt_cls"] = cls_name;
  if (dfc) {
    // DFC2019 Track-3 georeferencing: easting and northing of the lower-left corner, size, GSD.
    char text[256];
    std::snprintf(text, sizeof text, "%.3f\n%.3f\n%d\n%.3f\n", scene.origin_e,
                  scene.origin_n - scene.height * scene.spec.gsd_m, scene.width, scene.spec.gsd_m);
    io::write_file_atomically(out.out_dir / (out.aoi + "_DSM.txt"), text);
    files["gt_dsm_txt"] = out.aoi + "_DSM.txt";
  }
}

json write_view(const Scene& scene, const ViewSpec& v, const WriteSpec& out,
                const io::Provenance& provenance, const Execution& execution, std::size_t index) {
  const ViewGeometry geometry = view_geometry(scene, v);
  std::vector<int> absent;
  if (v.building_absent) absent.push_back(changeable_building(scene));
  const std::uint64_t cars_seed = v.cars_seed
                                      ? *v.cars_seed
                                      : hash_combine(7, std::stoll(v.datetime_utc.substr(0, 4)),
                                                     std::stoll(v.datetime_utc.substr(5, 2)),
                                                     std::stoll(v.datetime_utc.substr(8, 2)));
  // The town continues past the GT tile as far as this view can see past it (its corners,
  // turned by the flight direction, and its relief displacement), so the image has no edge
  // artefacts: without it the edge cells would extend as endless walls and shadows.
  const double relief = (scene.max_height() - scene.min_height()) *
                        std::tan(v.incidence_deg * std::numbers::pi / 180);
  const double extent = std::max(v.width, v.height) * v.gsd_m;
  const int margin = static_cast<int>(std::ceil((16 + 0.25 * extent + relief) / scene.spec.gsd_m));
  const SurfaceRasters surface = rasterize(scene, scene_state(scene, cars_seed, absent), margin);
  const HeightField field(surface);

  Radiometry rad;
  rad.season = geometry.season;
  rad.wet_ground = v.wet_ground;
  rad.gain = v.gain, rad.offset_dn = v.offset_dn, rad.haze = v.haze, rad.noise_dn = v.noise_dn;
  rad.supersampling = v.supersampling, rad.rgb = v.rgb;
  rad.noise_seed = hash_combine(scene.spec.seed, static_cast<std::int64_t>(index), 0x501);
  RenderedView rendered =
      render_view(scene, surface, field, geometry.camera, geometry.sun, rad, execution);
  const FittedRpcs rpcs = fit_view_rpcs(scene, v, geometry.camera);
  const rpc::RpcModel& written = rpcs.written ? rpcs.written->model : rpcs.exact.model;
  if (v.clouds < 0 || v.clouds > 20)
    throw_usage_error("view ", v.name, ": clouds must be 0 to 20, got ", v.clouds);
  json cloud_file = nullptr;
  if (v.clouds > 0) {
    // The exact camera draws them; the mask is what the product ships: outlines on the ground
    // through the written RPC (with its pointing error), at the scene's ground height.
    const std::vector<CloudBlob> clouds =
        place_clouds(v.width, v.height, v.clouds,
                     hash_combine(scene.spec.seed, static_cast<std::int64_t>(index), 0xc1),
                     geometry.sun.azimuth_deg);
    draw_clouds(rendered.image, clouds);
    cloud_file = v.name + ".clouds.geojson";
    io::write_file_atomically(
        out.out_dir / cloud_file.get<std::string>(),
        clouds_geojson(clouds, written, scene.spec.ground_height_m).dump(1) + "\n");
  }

  io::WriteOptions image_options;
  image_options.use(out.raster_format);
  image_options.metadata["RPC"] = rpc::to_gdal_metadata(written);
  image_options.metadata[""]["TIFFTAG_DATETIME"] = tiff_datetime(v.datetime_utc);
  const std::string image_name = v.name + ".tif";
  io::write_raster(out.out_dir / image_name, rendered.image, image_options);

  json files = {{"image", image_name}};
  if (!cloud_file.is_null()) files["clouds"] = cloud_file;
  if (rpcs.written) {
    const json true_rpc = rpc::to_json(rpcs.exact.model);
    io::write_file_atomically(out.out_dir / (v.name + ".true_rpc.json"), true_rpc.dump(2) + "\n");
    files["true_rpc"] = v.name + ".true_rpc.json";
  }
  if (out.write_xyz) {
    io::WriteOptions xyz;
    xyz.use(out.raster_format);
    xyz.band_descriptions = {"easting", "northing", "height"};
    xyz.metadata[""]["CRS"] = "EPSG:" + std::to_string(scene.epsg);
    io::write_raster(out.out_dir / (v.name + ".xyz.tif"), rendered.xyz, xyz);
    files["xyz"] = v.name + ".xyz.tif";
  }
  if (out.quicklook) {
    io::write_png(out.out_dir / (v.name + ".png"), io::stretch_to_u8(to_float(rendered.image)));
    files["quicklook"] = v.name + ".png";
  }
  json view = to_json(DatasetSpec{"", {}, {v}})["views"][0];
  json sidecar = io::make_sidecar("synthetic_view", provenance, {{"scene", "scene.json"}}, view);
  sidecar["acquisition_utc"] = v.datetime_utc;
  sidecar["sun"] = {{"elevation_deg", geometry.sun.elevation_deg},
                    {"azimuth_deg", geometry.sun.azimuth_deg}};
  sidecar["season"] = to_string(geometry.season);
  sidecar["cars_seed"] = cars_seed;
  sidecar["absent_buildings"] = absent;
  sidecar["rpc_fit"] = {{"fit", residuals_json(rpcs.exact.fit)},
                        {"check", residuals_json(rpcs.exact.check)}};
  if (rpcs.written)
    sidecar["rpc_fit_written"] = {{"fit", residuals_json(rpcs.written->fit)},
                                  {"check", residuals_json(rpcs.written->check)}};
  sidecar["rpc"] = rpc::to_json(written);
  sidecar["files"] = files;
  io::write_sidecar(out.out_dir / (v.name + ".json"), sidecar);
  return sidecar;
}

}  // namespace

Point2 epipolar_direction(const Scene& scene, const ViewSpec& view, const ViewSpec& against) {
  const PushbroomCamera seen = view_camera(scene, view), other = view_camera(scene, against);
  const Eigen::Vector3d x0 = seen.spec().target;
  const Ray ray = other.ray(other.project(x0));
  const Eigen::Vector3d x1 = x0 - ray.direction * (10.0 / -ray.direction.z());  // 10 m higher
  const Point2 a = seen.project(x0), b = seen.project(x1);
  const double norm = std::hypot(b.x - a.x, b.y - a.y);
  if (!(norm > 1e-9))
    throw_usage_error("view ", view.name, " and view ", against.name,
                      " see the same way: their pair has no epipolar direction");
  return {(b.x - a.x) / norm, (b.y - a.y) / norm};
}

namespace {

// The epipolar biases (ViewSpec::rpc_bias_epipolar_px) turned into image shifts.
DatasetSpec with_epipolar_biases(DatasetSpec spec, const Scene& scene) {
  for (ViewSpec& v : spec.views) {
    if (v.rpc_bias_epipolar_px == 0) continue;
    const int j = v.rpc_bias_epipolar_view;
    if (j < 0 || j >= static_cast<int>(spec.views.size()) || &spec.views[j] == &v)
      throw_usage_error("view ", v.name, ": rpc_bias_epipolar_view ", j,
                        " must be another view's index (0 to ", spec.views.size() - 1, ")");
    const Point2 d = epipolar_direction(scene, v, spec.views[j]);
    v.rpc_bias_x_px += v.rpc_bias_epipolar_px * d.x;
    v.rpc_bias_y_px += v.rpc_bias_epipolar_px * d.y;
    v.rpc_bias_epipolar_px = 0;  // now in the shift
  }
  return spec;
}

}  // namespace

PushbroomCamera view_camera(const Scene& scene, const ViewSpec& v) {
  PushbroomSpec p;
  p.target = {scene.origin_e + 0.5 * scene.width * scene.spec.gsd_m,
              scene.origin_n - 0.5 * scene.height * scene.spec.gsd_m, scene.spec.ground_height_m};
  p.incidence_deg = v.incidence_deg;
  p.azimuth_deg = v.azimuth_deg;
  p.track_azimuth_deg = v.track_azimuth_deg;
  p.gsd_m = v.gsd_m;
  p.width = v.width;
  p.height = v.height;
  return PushbroomCamera(p);
}

namespace {

// The DFC2019 Track-3 names: view i is <AOI>_<NNN>_RGB (NNN from 001), as the dataset's images.
DatasetSpec with_dfc_view_names(DatasetSpec spec, const std::string& aoi) {
  for (std::size_t i = 0; i < spec.views.size(); ++i) {
    std::string number = std::to_string(i + 1);
    number.insert(0, number.size() < 3 ? 3 - number.size() : 0, '0');
    spec.views[i].name = aoi + "_" + number + "_RGB";
  }
  return spec;
}

}  // namespace

json write_dataset(const DatasetSpec& given, const WriteSpec& out, const io::Provenance& provenance,
                   const Execution& execution) {
  const DatasetSpec named = out.layout == "dfc" ? with_dfc_view_names(given, out.aoi) : given;
  check_views(named);
  if (out.layout != "plain" && out.layout != "dfc")
    throw_usage_error("layout '", out.layout, "': expected plain or dfc");
  // Everything that can be refused is refused before the first file is written.
  const Scene scene = generate_scene(named.scene);
  const DatasetSpec spec = with_epipolar_biases(named, scene);
  for (const ViewSpec& v : spec.views) view_geometry(scene, v);
  std::error_code ec;
  fs::create_directories(out.out_dir, ec);
  if (ec)
    throw_runtime_error("cannot create the output folder ", out.out_dir.string(), " (",
                        ec.message(), "); give a folder this user can write");

  Progress& progress = execution.progress_sink();
  // The ground truth is the town as the first view sees it (its cars, its buildings), as a
  // LiDAR survey is one date too.
  const ViewSpec& first = spec.views.front();
  std::vector<int> absent;
  if (first.building_absent) absent.push_back(changeable_building(scene));
  json files = json::object();
  const std::uint64_t gt_cars = first.cars_seed
                                    ? *first.cars_seed
                                    : hash_combine(7, std::stoll(first.datetime_utc.substr(0, 4)),
                                                   std::stoll(first.datetime_utc.substr(5, 2)),
                                                   std::stoll(first.datetime_utc.substr(8, 2)));
  write_gt(scene, rasterize(scene, scene_state(scene, gt_cars, absent)), out, files);

  json views = json::array();
  for (std::size_t i = 0; i < spec.views.size(); ++i) {
    ScaledProgress part(progress, double(i) / spec.views.size(), double(i + 1) / spec.views.size());
    Execution sub = execution;
    sub.progress = &part;
    views.push_back(write_view(scene, spec.views[i], out, provenance, sub, i));
  }
  json doc = io::make_sidecar("synthetic_scene", provenance, json::object(), to_json(spec));
  doc["epsg"] = scene.epsg;
  doc["grid"] = {{"origin_e", scene.origin_e},
                 {"origin_n", scene.origin_n},
                 {"width", scene.width},
                 {"height", scene.height},
                 {"gsd_m", scene.spec.gsd_m}};
  doc["height_range_m"] = {scene.min_height(), scene.max_height()};
  doc["counts"] = {{"buildings", scene.buildings.size()},
                   {"trees", scene.trees.size()},
                   {"roads", scene.roads.size()}};
  doc["changeable_building"] = scene.buildings.empty() ? json() : json(changeable_building(scene));
  doc["files"] = files;
  json summary = json::array();
  for (const json& v : views)
    summary.push_back({{"name", v["params"]["name"]},
                       {"sidecar", v["params"]["name"].get<std::string>() + ".json"},
                       {"rpc_fit_check", v["rpc_fit"]["check"]},
                       {"sun", v["sun"]},
                       {"season", v["season"]}});
  doc["views"] = summary;
  io::write_sidecar(out.out_dir / "scene.json", doc);
  progress.update(1.0);
  return doc;
}

}  // namespace diastereo::synth

#include "diastereo/gt/dsm_to_disparity.hpp"

#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/eval/npy.hpp"
#include "diastereo/gt/gt_disparity.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/quicklook.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/match_io.hpp"
#include "diastereo/rectify/sidecar.hpp"

namespace diastereo::gt {

using eval::GroundTruth;
using eval::GroundTruthOptions;
using eval::npy_matrix3;
using eval::read_ground_truth;
using eval::write_npy_image;
using eval::write_npz;
namespace fs = std::filesystem;
using nlohmann::json;

fs::path dv_path_for(const fs::path& disparity) {
  fs::path p = disparity;
  p.replace_extension();
  return p.string() + ".dv.tif";
}

std::string npy_pair_name(const fs::path& left, const fs::path& right) {
  return left.stem().string() + "-" + right.stem().string();
}

namespace {

// H × W × 3 in [0, 255] as the network's training images: 8-bit warps (rpc-rectify --warp
// paper) as they are, others stretched between their 0.5 and 99.5 percentiles per band; one
// band is replicated to three.
ImageF training_image(const fs::path& path, rectify::WarpMode warp) {
  ImageF img = io::read_raster(path);
  if (warp != rectify::WarpMode::Paper) {
    const ImageU8 u8 = io::stretch_to_u8(img);
    for (std::size_t i = 0; i < img.size(); ++i) img.data()[i] = u8.data()[i];
  } else {
    for (float& v : img.values())
      if (!std::isfinite(v)) v = 0;
  }
  ImageF out(img.width(), img.height(), 3);
  for (int b = 0; b < 3; ++b) {
    const float* src = img.band_data(std::min(b, img.bands() - 1));
    std::copy(src, src + img.band_size(), out.band_data(b));
  }
  return out;
}

// Adds the pair to the split's CSV unless it is listed already (header as the paper's files).
void list_pair(const NpyExport& npy, const std::string& left, const std::string& right) {
  const bool diachronic = npy.split == "diachronic";
  const fs::path csv = npy.root / (diachronic ? "diachronic_pairs.csv" : "sinchronic_pairs.csv");
  std::string text = fs::exists(csv) ? io::read_file(csv) : "";
  if (text.empty())
    text = diachronic ? "left_image,right_image,num_sift_matches\n" : "left_image,right_image\n";
  const std::string key = left + "," + right;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line == key || line.rfind(key + ",", 0) == 0) return;
  if (text.back() != '\n') text += '\n';
  text += key + (diachronic ? "," + std::to_string(npy.sift_matches) : "") + "\n";
  io::write_file_atomically(csv, text);
}

json export_npy(const NpyExport& npy, const rectify::RectifiedPair& pair, const GtDisparity& gt) {
  if (npy.split != "synchronic" && npy.split != "diachronic")
    throw_usage_error("split must be synchronic or diachronic, got '", npy.split, "'");
  const std::string name = npy_pair_name(pair.left_source, pair.right_source);
  for (const char* dir : {"L", "R", "disparity", "homography"})
    fs::create_directories(npy.root / dir);
  write_npy_image(npy.root / "L" / (name + ".iio"), training_image(pair.left_image, pair.warp));
  write_npy_image(npy.root / "R" / (name + ".iio"), training_image(pair.right_image, pair.warp));
  write_npy_image(npy.root / "disparity" / (name + ".iio"), gt.d);
  write_npz(npy.root / "homography" / (name + ".npz"),
            {{"Hleft", npy_matrix3(pair.rectification.h_left.row_major())},
             {"Hright", npy_matrix3(pair.rectification.h_right.row_major())}});
  list_pair(npy, pair.left_source.stem().string() + ".tif",
            pair.right_source.stem().string() + ".tif");
  return {{"root", fs::absolute(npy.root).string()},
          {"name", name},
          {"split", npy.split},
          {"images", pair.warp == rectify::WarpMode::Paper ? "8-bit warp as is"
                                                           : "stretched 0.5-99.5 % to [0, 255]"}};
}

ImageF read_same_size(const fs::path& path, int width, int height, const char* what) {
  const ImageF img = io::read_raster(path, {{1}, std::nullopt});
  if (img.width() != width || img.height() != height)
    throw_input_error(path.string(), ": the ", what, " is ", img.width(), "x", img.height(),
                      " but the rectified canvas is ", width, "x", height);
  return img;
}

}  // namespace

json run_dsm_to_disparity(const DsmToDisparityJob& job, const io::Provenance& provenance,
                          const Execution& execution) {
  if (job.output.empty()) throw_usage_error("no output path given");
  const rectify::RectifiedPair pair = rectify::read_rectification(job.rectification);
  const rectify::Rectification& r = pair.rectification;
  GroundTruthOptions dsm_options = job.dsm_options;
  dsm_options.no_classes = true;
  const GroundTruth dsm = read_ground_truth(job.dsm, dsm_options);
  Progress& progress = execution.progress_sink();
  const Window window = left_window_for(r, pair.inputs.left_size);
  ScaledProgress project_progress(progress, 0.0, 0.5), lookup_progress(progress, 0.5, 0.95);
  const ProjectedDsm projected = project_dsm(dsm.dsm, dsm.grid, pair.inputs.left_rpc, window,
                                             job.upsample, {execution.threads, &project_progress});
  const GtDisparity gt =
      gt_disparity(projected, pair.inputs, r, {execution.threads, &lookup_progress});

  json qa = gt_disparity_qa(gt, r);
  long hit = 0;
  for (float z : projected.height.values()) hit += std::isfinite(z);
  qa["projected_dsm"] = {{"window", {window.x, window.y, window.width, window.height}},
                         {"samples", projected.samples},
                         {"pixels_hit_fraction", double(hit) / projected.height.size()}};
  if (!job.matches.empty())
    qa["match_offset"] = match_offset_qa(match::read_matches(job.matches).matches, gt, r);
  if (!job.disparity.empty())
    qa["disparity_offset"] =
        disparity_offset_qa(read_same_size(job.disparity, r.width, r.height, "disparity"), gt);

  if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
  const fs::path dv = job.dv_output.empty() ? dv_path_for(job.output) : job.dv_output;
  io::WriteOptions o;
  o.use(job.raster_format);
  o.band_descriptions = {"GT disparity D = u - u_R (right pixel = (u - D, v))"};
  io::write_raster(job.output, gt.d, o);
  o.band_descriptions = {"GT vertical disparity Dv = v - v_R"};
  io::write_raster(dv, gt.dv, o);
  json npy = job.npy ? export_npy(*job.npy, pair, gt) : json();

  const fs::path sidecar = io::sidecar_path_for(job.output);
  json inputs = {{"rectification", io::path_for_sidecar(sidecar, fs::absolute(job.rectification))},
                 {"dsm", io::path_for_sidecar(sidecar, fs::absolute(job.dsm))}};
  if (!job.matches.empty())
    inputs["matches"] = io::path_for_sidecar(sidecar, fs::absolute(job.matches));
  if (!job.disparity.empty())
    inputs["disparity"] = io::path_for_sidecar(sidecar, fs::absolute(job.disparity));
  json params = {{"upsample", job.upsample},
                 {"splat", "nearest pixel, z-buffer max"},
                 {"lookup", "bilinear, NaN if any of 4 pixels is NaN, edge-clamped"},
                 {"dsm_sentinels", job.dsm_options.sentinels},
                 {"format", job.npy ? "tif+npy" : "tif"}};
  json doc = io::make_sidecar(kGtDisparityKind, provenance, inputs, params);
  doc["size"] = {r.width, r.height};
  doc["convention"] = "left (u, v) matches right (u - D, v); Dv = v - v_R; NaN = no GT";
  doc["files"] = {{"disparity", io::path_for_sidecar(sidecar, fs::absolute(job.output))},
                  {"dv", io::path_for_sidecar(sidecar, fs::absolute(dv))}};
  doc["dsm_nodata_cells"] = dsm.nodata.total();
  doc["qa"] = qa;
  doc["npy"] = npy;
  io::write_sidecar(sidecar, doc);
  progress.update(1.0, "done");
  return doc;
}

}  // namespace diastereo::gt

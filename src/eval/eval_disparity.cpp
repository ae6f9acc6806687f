#include "diastereo/eval/eval_disparity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/eval/npy.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "text.hpp"

namespace diastereo::eval {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using detail::lower;

json number_or_null(double v) {
  return std::isfinite(v) ? json(v) : json();
}

json metrics_json(const DisparityMetrics& m) {
  return {{"valid_gt_pixels", m.valid_gt},
          {"compared_pixels", m.compared},
          {"coverage", number_or_null(m.coverage())},
          {"epe", number_or_null(m.epe)},
          {"rmse", number_or_null(m.rmse)},
          {"good1", number_or_null(m.good1)},
          {"good3", number_or_null(m.good3)},
          {"good5", number_or_null(m.good5)}};
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  char text[40];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',')
      out.emplace_back();
    else if (c != '\r')
      out.back() += c;
  }
  return out;
}

}  // namespace

namespace {

ImageF read_gt_values(const fs::path& path) {
  const std::string extension = lower(path.extension().string());
  if (extension == ".png") {
    const io::RasterInfo info = io::raster_info(path);
    if (info.bands.empty() || info.bands[0].type != io::PixelType::UInt16)
      throw_input_error(path.string(), ": a KITTI-style disparity PNG must be 16-bit, it is ",
                        info.bands.empty() ? "empty" : io::to_string(info.bands[0].type));
    const ImageU16 raw = io::read_raster_as<std::uint16_t>(path, {{1}, std::nullopt});
    ImageF out(raw.width(), raw.height(), 1, NAN);
    for (std::size_t i = 0; i < raw.size(); ++i)
      if (raw.data()[i] > 0) out.data()[i] = raw.data()[i] / 256.0f;
    return out;
  }
  ImageF out;
  if (extension == ".npy" || extension == ".iio") {  // the MonSter training layout's disparity/
    out = read_npy_image(path);
    if (out.bands() != 1)
      throw_input_error(path.string(), ": a disparity array must have 1 channel, it has ",
                        out.bands());
  } else {
    out = io::read_raster(path, {{1}, std::nullopt});
  }
  for (float& v : out.values())
    if (!std::isfinite(v)) v = NAN;
  return out;
}

}  // namespace

ImageF read_disparity_gt(const fs::path& path, const GtReading& reading) {
  if (reading.nodata && !std::isfinite(*reading.nodata))
    throw_usage_error("gt_nodata must be a finite value (NaN always counts), got ",
                      *reading.nodata);
  ImageF out = read_gt_values(path);
  const float nodata = reading.nodata ? static_cast<float>(*reading.nodata) : NAN;
  for (float& v : out.values()) {
    if (v == nodata) v = NAN;  // never true without a nodata: NaN equals nothing
    if (reading.negate) v = -v;
  }
  return out;
}

DisparityMetrics disparity_metrics(const ImageF& pred, const ImageF& gt) {
  if (pred.width() > gt.width() || pred.height() > gt.height())
    throw_input_error("the prediction (", pred.width(), "x", pred.height(),
                      ") is larger than the GT (", gt.width(), "x", gt.height(), ")");
  const int x0 = (gt.width() - pred.width()) / 2, y0 = (gt.height() - pred.height()) / 2;
  DisparityMetrics m;
  double sum_abs = 0, sum_sq = 0;
  long g1 = 0, g3 = 0, g5 = 0;
  for (int y = 0; y < pred.height(); ++y)
    for (int x = 0; x < pred.width(); ++x) {
      const float g = gt(x + x0, y + y0), p = pred(x, y);
      if (!std::isfinite(g)) continue;
      ++m.valid_gt;
      if (!std::isfinite(p)) continue;
      ++m.compared;
      const double e = std::abs(double(p) - g);
      sum_abs += e, sum_sq += e * e;
      g1 += e <= 1, g3 += e <= 3, g5 += e <= 5;
    }
  if (m.compared) m.epe = sum_abs / m.compared, m.rmse = std::sqrt(sum_sq / m.compared);
  if (m.valid_gt)
    m.good1 = double(g1) / m.valid_gt, m.good3 = double(g3) / m.valid_gt,
    m.good5 = double(g5) / m.valid_gt;
  return m;
}

PooledDisparityMetrics pool(const std::vector<DisparityMetrics>& pairs) {
  PooledDisparityMetrics p;
  double epe = 0, sq = 0, g1 = 0, g3 = 0, g5 = 0, rmse = 0;
  for (const DisparityMetrics& m : pairs) {
    ++p.pairs;
    if (m.valid_gt == 0) continue;
    p.valid_gt += m.valid_gt, p.compared += m.compared;
    g1 += m.good1 * m.valid_gt, g3 += m.good3 * m.valid_gt, g5 += m.good5 * m.valid_gt;
    if (m.compared == 0) continue;
    epe += m.epe * m.compared, sq += m.rmse * m.rmse * m.compared, rmse += m.rmse * m.valid_gt;
  }
  if (p.valid_gt) p.good1 = g1 / p.valid_gt, p.good3 = g3 / p.valid_gt, p.good5 = g5 / p.valid_gt;
  if (p.compared) {
    p.epe = epe / p.compared, p.rmse_pooled = std::sqrt(sq / p.compared);
    long weight = 0;
    for (const DisparityMetrics& m : pairs) weight += m.compared ? m.valid_gt : 0;
    p.rmse_reference = rmse / weight;
  }
  return p;
}

std::vector<DisparityPair> read_disparity_pair_list(const fs::path& csv) {
  std::istringstream in(io::read_file(csv));
  std::string line;
  if (!std::getline(in, line)) throw_input_error(csv.string(), ": empty pair list");
  const std::vector<std::string> header = split_fields(line);
  int pred = -1, gt = -1, name = -1;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    const std::string h = lower(header[i]);
    if (h == "pred" || h == "prediction") pred = i;
    if (h == "gt") gt = i;
    if (h == "name") name = i;
  }
  if (pred < 0 || gt < 0)
    throw_input_error(csv.string(), ": the header must name 'pred' and 'gt' columns, got '", line,
                      "'");
  std::vector<DisparityPair> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> f = split_fields(line);
    if (f.size() != header.size())
      throw_input_error(csv.string(), ": line ", number, " has ", f.size(), " fields, the header ",
                        header.size());
    const auto resolve = [&](const std::string& p) {
      return fs::path(p).is_absolute() ? fs::path(p) : csv.parent_path() / p;
    };
    out.push_back({resolve(f[pred]), resolve(f[gt]), name >= 0 ? f[name] : ""});
  }
  if (out.empty()) throw_input_error(csv.string(), ": no pairs listed");
  return out;
}

json run_eval_disparity(const EvalDisparityJob& job, const io::Provenance& provenance,
                        const Execution& execution) {
  if (job.pairs.empty()) throw_usage_error("no disparity pairs to evaluate");
  if (job.output.empty()) throw_usage_error("no output path given");
  std::vector<DisparityMetrics> metrics;
  json pairs = json::array(), inputs = json::array();
  std::ostringstream csv;
  csv << "file,epe,rmse,good1,good3,good5,valid_gt_pixels,compared_pixels,coverage\n";
  for (std::size_t k = 0; k < job.pairs.size(); ++k) {
    const DisparityPair& p = job.pairs[k];
    const ImageF gt = read_disparity_gt(p.ground_truth, job.gt);
    const ImageF pred = io::read_raster(p.prediction, {{1}, std::nullopt});
    DisparityMetrics m;
    try {
      m = disparity_metrics(pred, gt);
    } catch (const Error& e) {
      throw_input_error(p.prediction.string(), " vs ", p.ground_truth.string(), ": ", e.what());
    }
    metrics.push_back(m);
    const std::string name = p.name.empty() ? p.prediction.filename().string() : p.name;
    json entry = metrics_json(m);
    entry["name"] = name;
    entry["gt_center_cropped"] = pred.width() != gt.width() || pred.height() != gt.height();
    pairs.push_back(entry);
    inputs.push_back(
        {{"prediction", io::path_for_sidecar(job.output, fs::absolute(p.prediction))},
         {"ground_truth", io::path_for_sidecar(job.output, fs::absolute(p.ground_truth))}});
    csv << name << "," << csv_number(m.epe) << "," << csv_number(m.rmse) << ","
        << csv_number(m.good1) << "," << csv_number(m.good3) << "," << csv_number(m.good5) << ","
        << m.valid_gt << "," << m.compared << "," << csv_number(m.coverage()) << "\n";
    execution.progress_sink().update(double(k + 1) / job.pairs.size());
  }
  const PooledDisparityMetrics g = pool(metrics);
  json doc = io::make_sidecar(kDisparityEvaluationKind, provenance, {{"pairs", inputs}},
                              {{"good_thresholds_px", {1, 3, 5}},
                               {"missing_prediction", "not good; left out of EPE and RMSE"},
                               {"gt_nodata", job.gt.nodata ? json(*job.gt.nodata) : json()},
                               {"gt_sign", job.gt.negate ? "negated" : "same"}});
  doc["pairs"] = pairs;
  doc["global"] = {{"pairs", g.pairs},
                   {"valid_gt_pixels", g.valid_gt},
                   {"compared_pixels", g.compared},
                   {"epe", number_or_null(g.epe)},
                   {"rmse", number_or_null(g.rmse_reference)},
                   {"rmse_pooled", number_or_null(g.rmse_pooled)},
                   {"good1", number_or_null(g.good1)},
                   {"good3", number_or_null(g.good3)},
                   {"good5", number_or_null(g.good5)}};
  doc["rmse_note"] =
      "global rmse = pixel-weighted mean of per-pair RMSEs (the reference's "
      "evaluate_all_aerial.py); rmse_pooled = sqrt of the pooled mean square";
  if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
  if (!job.pairs_csv.empty()) {
    io::write_file_atomically(job.pairs_csv, csv.str());
    doc["pairs_csv"] = io::path_for_sidecar(job.output, fs::absolute(job.pairs_csv));
  }
  io::write_sidecar(job.output, doc);
  return doc;
}

}  // namespace diastereo::eval

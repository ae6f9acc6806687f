// stereo_bench: our census SGM against OpenCV's StereoSGBM on the same rectified pair, the same
// disparity range and the same number of paths, in one run. Not a test: it asserts nothing and
// prints a table — throughput (million pixel-disparities per second, median of N runs), peak
// memory (VmHWM growth of a child process running one match), and accuracy against the exact
// disparity of a synthetic scene.
//
//   stereo_bench [--preset hard|synchronic|diachronic] [--size PX] [--runs N]
//                [--threads 1,2] [--pleiades] [--keep DIR] [--methods A,B]
//
// The pair is a synthetic preset (views of PX × PX at 0.5 m, rectified by rpc-rectify), and
// with --pleiades also the Pléiades crop of the shared test data (no truth: speed, memory and
// the agreement of the two matchers only).

#include <omp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "diastereo/core/simd.hpp"
#include "diastereo/gt/synthetic_truth.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/stereo/sgm.hpp"
#include "diastereo/synth/synth_scene.hpp"

namespace {

using namespace diastereo;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// The pair both matchers get: the same 8-bit values (OpenCV takes 8-bit images only), ours as
// float with NaN kept where the rectified image has no data (OpenCV sees 0 there).

struct Pair {
  std::string name;
  ImageF left, right;  // 8-bit values as float, NaN = no data
  cv::Mat left8, right8;
  int d_min = 0, d_max = 0;  // a whole number of 16 disparities (OpenCV's constraint)
  bool has_truth = false;
  gt::DisparityTruth truth;
};

// Linear stretch of the 1st–99th percentile of the finite values of both images to 0–255.
std::pair<double, double> stretch(const ImageF& a, const ImageF& b) {
  std::vector<float> v;
  for (const ImageF* img : {&a, &b})
    for (float x : img->values())
      if (std::isfinite(x)) v.push_back(x);
  std::sort(v.begin(), v.end());
  return {v[v.size() / 100], v[v.size() * 99 / 100]};
}

void quantise(const ImageF& in, double lo, double hi, ImageF& out, cv::Mat& out8) {
  out = ImageF(in.width(), in.height());
  out8 = cv::Mat(in.height(), in.width(), CV_8U);
  for (int y = 0; y < in.height(); ++y)
    for (int x = 0; x < in.width(); ++x) {
      const float v = in(x, y);
      const int q =
          std::isfinite(v)
              ? static_cast<int>(std::clamp(std::lround(255 * (v - lo) / (hi - lo)), 0L, 255L))
              : 0;
      out8.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(q);
      out(x, y) = std::isfinite(v) ? static_cast<float>(q) : NAN;
    }
}

Pair load_pair(const std::string& name, const fs::path& rect_json) {
  const rectify::RectifiedPair rp = rectify::read_rectification(rect_json);
  Pair p;
  p.name = name;
  const ImageF l = io::read_raster(rp.left_image), r = io::read_raster(rp.right_image);
  const auto [lo, hi] = stretch(l, r);
  quantise(l, lo, hi, p.left, p.left8);
  quantise(r, lo, hi, p.right, p.right8);
  p.d_min = static_cast<int>(std::floor(rp.rectification.d_min));
  const int width = static_cast<int>(std::ceil(rp.rectification.d_max)) - p.d_min + 1;
  p.d_max = p.d_min + (width + 15) / 16 * 16 - 1;
  return p;
}

int run_command(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string quoted(const fs::path& p) {
  return "'" + p.string() + "'";
}

void rectify_or_die(const fs::path& left, const fs::path& right, const fs::path& out,
                    const std::string& extra) {
  const std::string command = std::string(DIASTEREO_BIN_DIR) + "/rpc-rectify " + quoted(left) +
                              " " + quoted(right) + " -o " + quoted(out) + " --quiet " + extra;
  if (run_command(command) != 0) {
    std::fprintf(stderr, "stereo_bench: failed: %s\n", command.c_str());
    std::exit(1);
  }
}

Pair synthetic_pair(const std::string& preset, int size, const fs::path& dir) {
  synth::DatasetSpec spec = synth::preset_spec(preset);
  spec.scene.size_m = 0.5 * size;  // the views' 0.5 m GSD
  for (synth::ViewSpec& v : spec.views) v.width = v.height = size;
  std::fprintf(stderr, "rendering the %s preset (%d px views)...\n", preset.c_str(), size);
  const nlohmann::json doc = synth::write_dataset(spec, {dir, true, false, "plain", "SYN", {}},
                                                  {"stereo_bench", "0", "", ""}, Execution{});
  const std::string l = spec.views[0].name, r = spec.views[1].name;
  // The scenes' heights: synchronic and diachronic −28 … +40 m, hard up to its 60 m towers.
  rectify_or_die(dir / (l + ".tif"), dir / (r + ".tif"), dir / "rect",
                 preset == "hard" ? "--alt-range -40 100" : "--alt-range -40 60");
  Pair p = load_pair(preset, dir / "rect" / "rect.json");
  const rectify::RectifiedPair rp = rectify::read_rectification(dir / "rect" / "rect.json");
  p.truth = gt::disparity_truth(dir, l, r, doc["epsg"].get<int>(), rp.rectification);
  p.has_truth = true;
  return p;
}

// ---------------------------------------------------------------------------------------------
// The matchers.

struct Method {
  std::string name;
  int paths = 8;
  bool opencv = false;
  bool mgm = false;
  int cv_mode = 0;           // OpenCV's StereoSGBM mode
  bool whole_width = false;  // OpenCV on the pair padded so that it matches every column
  bool confidence = false;   // ours: the confidence raster too (OpenCV computes none)
};

// Every method the bench knows. The "-whole" OpenCV runs get both images padded on the left by
// d_max + 1 columns (on the right by −d_min): OpenCV leaves its first d_max + 1 columns
// unmatched, so unpadded it evaluates fewer pixel-disparities than W × H × D (42 % of the
// columns on the hard preset). Padded, it evaluates exactly W × H × D, which is what a user who
// wants the whole map runs, and the work ours does.
std::vector<Method> all_methods() {
  using cv::StereoSGBM;
  return {{"ours-sgm8", 8, false},
          {"ours-sgm8-conf", 8, false, false, 0, false, true},
          {"opencv-HH", 8, true, false, StereoSGBM::MODE_HH},
          {"opencv-HH-whole", 8, true, false, StereoSGBM::MODE_HH, true},
          {"opencv-3WAY", 8, true, false, StereoSGBM::MODE_SGBM_3WAY},
          {"opencv-3WAY-whole", 8, true, false, StereoSGBM::MODE_SGBM_3WAY, true},
          {"ours-sgm5", 5, false},
          {"opencv-SGBM", 5, true, false, StereoSGBM::MODE_SGBM},
          {"opencv-SGBM-whole", 5, true, false, StereoSGBM::MODE_SGBM, true},
          {"ours-mgm8", 8, false, true}};
}

std::string method_names() {
  std::string names;
  for (const Method& m : all_methods()) names += (names.empty() ? "" : ", ") + m.name;
  return names;
}

stereo::SgmOptions our_options(const Method& m) {
  stereo::SgmOptions o;  // the stage's defaults (sgm.hpp)
  o.paths = m.paths;
  o.mgm = m.mgm;
  o.memory_limit_mb = 1 << 20;
  // The disparity map, what OpenCV computes and the pipeline asks for; "-conf" adds the
  // confidence raster that sgm-match writes by default.
  o.confidence = m.confidence;
  return o;
}

// OpenCV's settings chosen to match ours: a 5×5 block (the census window), P1/P2 = 8/32 per
// pixel of the block (OpenCV's documented recipe), the same 1-px left-right tolerance and
// speckle filter, no uniqueness test (ours has it off by default).
cv::Ptr<cv::StereoSGBM> make_sgbm(const Pair& p, int mode) {
  const int block = 5;
  return cv::StereoSGBM::create(p.d_min, p.d_max - p.d_min + 1, block, 8 * block * block,
                                32 * block * block, /*disp12MaxDiff*/ 1, /*preFilterCap*/ 63,
                                /*uniquenessRatio*/ 0, /*speckleWindowSize*/ 25,
                                /*speckleRange*/ 1, mode);
}

// OpenCV's CV_16S output has 4 fractional bits; (minDisparity − 1)·16 marks invalid pixels.
// Its sign is ours: left x matches right x − d.
ImageF from_opencv(const cv::Mat& raw, int d_min, const ImageF& left) {
  ImageF d(raw.cols, raw.rows);
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x) {
      const int v = raw.at<std::int16_t>(y, x);
      d(x, y) = v <= (d_min - 1) * 16 || !std::isfinite(left(x, y)) ? NAN : v / 16.0f;
    }
  return d;
}

// Runs one match; `seconds` is the call itself (no conversion), `stages` ours per stage.
ImageF run_method(const Method& m, const Pair& p, int threads, double& seconds,
                  std::map<std::string, double>* stages = nullptr) {
  if (m.opencv) {
    cv::setNumThreads(threads);
    const int pad_left = m.whole_width ? std::max(p.d_max + 1, 0) : 0;
    const int pad_right = m.whole_width ? std::max(-p.d_min, 0) : 0;
    cv::Mat left8 = p.left8, right8 = p.right8;
    if (m.whole_width) {  // outside the timing, as the 8-bit conversion is
      cv::copyMakeBorder(p.left8, left8, 0, 0, pad_left, pad_right, cv::BORDER_REPLICATE);
      cv::copyMakeBorder(p.right8, right8, 0, 0, pad_left, pad_right, cv::BORDER_REPLICATE);
    }
    const auto start = std::chrono::steady_clock::now();
    const cv::Ptr<cv::StereoSGBM> sgbm = make_sgbm(p, m.cv_mode);
    cv::Mat raw;
    sgbm->compute(left8, right8, raw);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return from_opencv(raw(cv::Rect(pad_left, 0, p.left8.cols, p.left8.rows)), p.d_min, p.left);
  }
  const auto start = std::chrono::steady_clock::now();
  ImageF out;
  const stereo::DisparityWindows windows =
      stereo::uniform_windows(p.left.width(), p.left.height(), p.d_min, p.d_max);
  stereo::SgmResult result =
      stereo::match_sgm(p.left, p.right, windows, our_options(m), {threads, nullptr});
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out = std::move(result.disparity);
  if (stages) *stages = result.stats.seconds;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Peak memory: a child process (this program again, --child) loads the pair, notes its resident
// size, runs one match and reports how far its high-water mark rose above that.

long status_kb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field, 0) == 0)
      return std::strtol(line.c_str() + std::strlen(field), nullptr, 10);
  return -1;
}

double child_peak_mb(const fs::path& self, const fs::path& pair_dir, const Method& m, int threads) {
  const std::string command =
      quoted(self) + " --child " + quoted(pair_dir) + " " + m.name + " " + std::to_string(threads);
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return NAN;
  double kb = NAN;
  if (std::fscanf(pipe, "%lf", &kb) != 1) kb = NAN;
  pclose(pipe);
  return kb / 1024;
}

// The pair as the child reads it back: the two float images and the range.
void save_for_child(const Pair& p, const fs::path& dir) {
  fs::create_directories(dir);
  io::write_raster(dir / "left.tif", p.left);
  io::write_raster(dir / "right.tif", p.right);
  std::ofstream(dir / "range.txt") << p.d_min << " " << p.d_max;
}

int child_main(char** argv) {
  const fs::path dir = argv[2];
  const std::vector<Method> methods = all_methods();
  const auto known = std::find_if(methods.begin(), methods.end(),
                                  [&](const Method& m) { return m.name == argv[3]; });
  if (known == methods.end()) return 2;
  const Method m = *known;
  const int threads = std::atoi(argv[4]);
  Pair p;
  p.left = io::read_raster(dir / "left.tif");
  p.right = io::read_raster(dir / "right.tif");
  std::ifstream(dir / "range.txt") >> p.d_min >> p.d_max;
  const auto to8 = [](const ImageF& f) {
    cv::Mat m(f.height(), f.width(), CV_8U);
    for (int y = 0; y < f.height(); ++y)
      for (int x = 0; x < f.width(); ++x)
        m.at<std::uint8_t>(y, x) = std::isfinite(f(x, y)) ? static_cast<std::uint8_t>(f(x, y)) : 0;
    return m;
  };
  p.left8 = to8(p.left);
  p.right8 = to8(p.right);
  omp_set_num_threads(threads);
  cv::setNumThreads(threads);
  const long before = status_kb("VmRSS:");
  double seconds = 0;
  run_method(m, p, threads, seconds);
  std::printf("%ld\n", status_kb("VmHWM:") - before);
  return 0;
}

// ---------------------------------------------------------------------------------------------

struct Row {
  Method method;
  int threads = 1;
  double median_s = 0, mpds = 0, computed_mpds = 0, computed_share = 1, peak_mb = 0;
  ImageF disparity;
  gt::Accuracy accuracy;
  double bias = 0, occluded_nan = 0;
  std::map<std::string, std::vector<double>> stage_times;  // ours: per stage, per run
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double signed_bias(const ImageF& d, const std::vector<gt::TruthSample>& truth) {
  double sum = 0;
  int n = 0;
  for (const auto& s : truth) {
    const double e = gt::sample_bilinear(d, s.u, s.v) - s.d;
    if (std::isfinite(e) && std::abs(e) <= 1) sum += e, ++n;
  }
  return n ? sum / n : NAN;
}

// Share of pixels where both maps are finite and within 1 px of each other.
double agreement(const ImageF& a, const ImageF& b) {
  std::size_t both = 0, close = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::isfinite(a.data()[i]) && std::isfinite(b.data()[i]))
      ++both, close += std::abs(a.data()[i] - b.data()[i]) <= 1;
  return both ? double(close) / both : 0;
}

void bench_pair(const Pair& p, const fs::path& self, const fs::path& work, int runs,
                const std::vector<int>& thread_counts, const std::string& only) {
  std::vector<Method> methods = all_methods();
  if (!only.empty())  // a comma-separated list of method names (for profiling one of them)
    methods.erase(std::remove_if(methods.begin(), methods.end(),
                                 [&](const Method& m) {
                                   return ("," + only + ",").find("," + m.name + ",") ==
                                          std::string::npos;
                                 }),
                  methods.end());
  if (methods.empty()) {
    std::fprintf(stderr, "stereo_bench: --methods %s names none of %s\n", only.c_str(),
                 method_names().c_str());
    std::exit(2);
  }
  const fs::path pair_dir = work / ("child-" + p.name);
  save_for_child(p, pair_dir);
  const double pd = double(p.left.width()) * p.left.height() * (p.d_max - p.d_min + 1);
  std::printf("\n## %s: %dx%d px, disparities [%d, %d] (%d), %.1f M pixel-disparities\n",
              p.name.c_str(), p.left.width(), p.left.height(), p.d_min, p.d_max,
              p.d_max - p.d_min + 1, pd / 1e6);
  std::vector<Row> rows;
  for (int t : thread_counts)
    for (const Method& m : methods) {
      Row row;
      row.method = m, row.threads = t;
      rows.push_back(row);
    }
  // Runs interleaved, so that a busy machine slows every method alike.
  std::vector<std::vector<double>> times(rows.size());
  for (int r = 0; r < runs; ++r)
    for (std::size_t i = 0; i < rows.size(); ++i) {
      double s = 0;
      std::map<std::string, double> stages;
      rows[i].disparity = run_method(rows[i].method, p, rows[i].threads, s, &stages);
      times[i].push_back(s);
      for (const auto& [stage, seconds] : stages) rows[i].stage_times[stage].push_back(seconds);
    }
  // OpenCV evaluates only the columns x in [max(d_max + 1, 0), width + min(d_min, 0)): its
  // documented left band of numDisparities + minDisparity columns stays invalid. The second
  // throughput counts the pixel-disparities each matcher actually computes.
  const int w = p.left.width();
  const double opencv_columns = std::max(0, w + std::min(p.d_min, 0) - std::max(p.d_max + 1, 0));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    Row& row = rows[i];
    row.median_s = median(times[i]);
    row.mpds = pd / row.median_s / 1e6;
    row.computed_share = row.method.opencv && !row.method.whole_width ? opencv_columns / w : 1.0;
    row.computed_mpds = row.mpds * row.computed_share;
    row.peak_mb = child_peak_mb(self, pair_dir, row.method, row.threads);
    if (p.has_truth) {
      row.accuracy = gt::accuracy(row.disparity, p.truth.visible);
      row.bias = signed_bias(row.disparity, p.truth.visible);
      row.occluded_nan = gt::occluded_nan_fraction(row.disparity, p.truth.occluded);
    }
  }
  std::printf(
      "\n| method | paths | threads | median s | Mpd/s | columns computed %% | Mpd/s computed | "
      "peak MiB | bytes/pd | valid %% | bad-1px %% of valid | bad-1px or missing %% | mean abs px "
      "| median abs px | bias px | occluded NaN %% |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    std::printf("| %s | %d | %d | %.3f | %.0f | %.0f | %.0f | %.0f | %.2f |", r.method.name.c_str(),
                r.method.paths, r.threads, r.median_s, r.mpds, 100 * r.computed_share,
                r.computed_mpds, r.peak_mb, r.peak_mb * 1048576 / pd);
    if (p.has_truth)
      std::printf(" %.1f | %.2f | %.2f | %.3f | %.3f | %+.3f | %.1f |\n",
                  100 * r.accuracy.valid_fraction(), 100 * r.accuracy.bad1_rate(),
                  100 * r.accuracy.bad1_or_missing(), r.accuracy.mean_abs, r.accuracy.median_abs,
                  r.bias, 100 * r.occluded_nan);
    else
      std::printf(" - | - | - | - | - | - | - |\n");
  }
  // Where our time goes (the aggregation's time includes the selection of the rows it hands
  // over: aggregation.hpp).
  std::printf(
      "\nOurs per stage, median s:\n\n| method | threads | census | cost | aggregation + "
      "selection | post-processing |\n|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    if (r.method.opencv) continue;
    const auto stage = [&](const char* name) {
      const auto it = r.stage_times.find(name);
      return it == r.stage_times.end() ? NAN : median(it->second);
    };
    std::printf("| %s | %d | %.4f | %.4f | %.4f | %.4f |\n", r.method.name.c_str(), r.threads,
                stage("census"), stage("cost"), stage("aggregation") + stage("selection"),
                stage("post_processing"));
  }
  std::printf(
      "\nRatios, ours / OpenCV at the same path count and threads (throughput on the same "
      "W x H x D, and per pixel-disparity each evaluates):\n\n"
      "| pair | threads | throughput | throughput computed | peak memory | "
      "bad-1px-or-missing difference (points) | agreement within 1 px |\n"
      "|---|---|---|---|---|---|---|\n");
  // 3WAY is OpenCV's fastest 8-direction-class mode (it scans 3 directions per row, then
  // combines); the bar for our 8 paths.
  const std::pair<const char*, const char*> compared[] = {{"ours-sgm8", "opencv-HH"},
                                                          {"ours-sgm8", "opencv-HH-whole"},
                                                          {"ours-sgm8", "opencv-3WAY"},
                                                          {"ours-sgm8", "opencv-3WAY-whole"},
                                                          {"ours-sgm8-conf", "opencv-HH-whole"},
                                                          {"ours-sgm8-conf", "opencv-3WAY-whole"},
                                                          {"ours-sgm5", "opencv-SGBM"},
                                                          {"ours-sgm5", "opencv-SGBM-whole"}};
  for (const auto& [ours, theirs] : compared)
    for (const Row& a : rows)
      for (const Row& b : rows) {
        if (a.method.name != ours || b.method.name != theirs || a.threads != b.threads) continue;
        std::printf(
            "| %s vs %s | %d | %.2fx | %.2fx | %.2fx | %+.2f | %.1f%% |\n", a.method.name.c_str(),
            b.method.name.c_str(), a.threads, a.mpds / b.mpds, a.computed_mpds / b.computed_mpds,
            a.peak_mb / b.peak_mb,
            p.has_truth ? 100 * (a.accuracy.bad1_or_missing() - b.accuracy.bad1_or_missing()) : NAN,
            100 * agreement(a.disparity, b.disparity));
      }
}

std::vector<int> parse_threads(const std::string& list) {
  std::vector<int> out;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 5 && std::string(argv[1]) == "--child") return child_main(argv);
  std::string preset = "hard", keep, only;
  int size = 512, runs = 5;
  bool pleiades = false;
  std::vector<int> threads = {1,
                              static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "stereo_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--preset")
      preset = next();
    else if (a == "--size")
      size = std::atoi(next().c_str());
    else if (a == "--runs")
      runs = std::max(1, std::atoi(next().c_str()));
    else if (a == "--threads")
      threads = parse_threads(next());
    else if (a == "--pleiades")
      pleiades = true;
    else if (a == "--keep")
      keep = next();
    else if (a == "--methods")
      only = next();
    else {
      std::fprintf(stderr,
                   "usage: stereo_bench [--preset hard|synchronic|diachronic] [--size PX] "
                   "[--runs N] [--threads 1,2] [--pleiades] [--keep DIR] [--methods A,B]\n");
      return 2;
    }
  }
  const fs::path self = fs::read_symlink("/proc/self/exe");
  const fs::path work =
      keep.empty() ? fs::temp_directory_path() / ("stereo_bench-" + std::to_string(getpid()))
                   : fs::path(keep);
  fs::create_directories(work);
  std::printf(
      "# stereo_bench: ours on %s (detected %s; DIASTEREO_SIMD caps it), %d cores; "
      "OpenCV %s (%s); median of %d runs\n",
      to_string(simd_level()), to_string(detected_simd_level()),
      static_cast<int>(std::thread::hardware_concurrency()), CV_VERSION,
      cv::checkHardwareSupport(CV_CPU_AVX2) ? "AVX2 available" : "no AVX2", runs);
  try {
    bench_pair(synthetic_pair(preset, size, work / preset), self, work, runs, threads, only);
    if (pleiades) {
      const fs::path data = fs::path(DIASTEREO_DEFAULT_TEST_DATA) / "pleiades_pair";
      if (fs::exists(data / "img_01.tif")) {
        rectify_or_die(data / "img_01.tif", data / "img_02.tif", work / "pleiades",
                       "--roi 150 150 700 700");
        bench_pair(load_pair("pleiades", work / "pleiades" / "rect.json"), self, work, runs,
                   threads, only);
      } else {
        std::printf("\n(no Pléiades pair at %s)\n", data.c_str());
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stereo_bench: %s\n", e.what());
    return 1;
  }
  if (keep.empty()) fs::remove_all(work);
  return 0;
}

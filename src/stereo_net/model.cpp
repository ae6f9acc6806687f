// The stereo runner: metadata checks, then prepare → (crop) → tiles → pad → forward → unpad →
// blend, with the whole-image statistics and the export's batch.
#include "diastereo/stereo_net/model.hpp"

#include <ATen/Context.h>
#include <torch/cuda.h>
#include <torch/script.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "diastereo/net/error.hpp"
#include "diastereo/net/torch_support.hpp"
#include "network.hpp"

namespace diastereo::stereo_net {
namespace {

using diastereo::net::guarded;
using diastereo::net::NetErrorKind;
using diastereo::net::throw_net_error;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void check_request(const StereoMetadata& m, const ModelRequest& r, const std::string& path) {
  if (!r.architecture.empty() && m.architecture != r.architecture)
    throw_net_error(NetErrorKind::Input, path, " is a '", m.architecture,
                    "' network (diastereo.json \"architecture\"), not '", r.architecture, "'");
  if (r.iterations > 0 && m.iterations != r.iterations)
    throw_net_error(NetErrorKind::Input, path, " was exported with ",
                    m.iterations ? std::to_string(m.iterations) : std::string("unrecorded"),
                    " iterations (diastereo.json \"iterations\"), not the ", r.iterations,
                    " asked for");
  if (r.batch < 0 || (r.batch > 0 && r.batch != m.batch))
    throw_net_error(NetErrorKind::Usage, "batch ", r.batch, " asked for, but ", path,
                    " was traced at batch ", m.batch,
                    " (diastereo.json \"batch\"); a traced MonSter run at another batch gives "
                    "silently wrong disparities, so only batch ",
                    m.batch, " is allowed");
}

torch::ScalarType input_dtype(const StereoMetadata& m) {
  if (m.dtype == "float16") return torch::kHalf;
  if (m.dtype == "bfloat16") return torch::kBFloat16;
  return torch::kFloat32;
}

void check_precision(Precision precision, const torch::Device& device, const StereoMetadata& m,
                     const std::string& path) {
  if (precision == Precision::Fp16 && device.is_cpu())
    throw_net_error(NetErrorKind::Usage,
                    "precision fp16 needs CUDA (LibTorch has no half-precision autocast on the "
                    "CPU); use fp32, or bf16 on the CPU");
  if (precision != Precision::Fp32 && m.dtype != "float32")
    throw_net_error(NetErrorKind::Usage, path, " is already a ", m.dtype,
                    " export (diastereo.json \"dtype\"); autocast applies to float32 exports "
                    "only, use --precision fp32");
}

void check_pair(const PlanarImage& left, const PlanarImage& right) {
  if (left.width != right.width || left.height != right.height || left.channels != right.channels)
    throw_net_error(NetErrorKind::Usage, "left image ", left.width, "x", left.height, "x",
                    left.channels, " and right image ", right.width, "x", right.height, "x",
                    right.channels, " differ; a rectified pair has one size");
}

// The image moved right by `shift` px (left by −shift), the uncovered columns repeating its
// edge column: the network then sees disparities smaller by `shift` (RunOptions::right_shift).
PlanarImage shifted_right(PlanarImage image, int shift) {
  if (shift == 0 || image.width == 0) return image;
  const PlanarImage source = image;
  for (int c = 0; c < image.channels; ++c)
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const int from = std::clamp(x - shift, 0, image.width - 1);
        image.data[(static_cast<std::size_t>(c) * image.height + y) * image.width + x] =
            source.at(c, from, y);
      }
  return image;
}

PlanarImage crop(const PlanarImage& image, const Window& w) {
  if (w.x == 0 && w.y == 0 && w.width == image.width && w.height == image.height) return image;
  PlanarImage out{w.width, w.height, image.channels, {}};
  out.data.reserve(static_cast<std::size_t>(w.width) * w.height * image.channels);
  for (int c = 0; c < image.channels; ++c)
    for (int y = 0; y < w.height; ++y)
      for (int x = 0; x < w.width; ++x) out.data.push_back(image.at(c, w.x + x, w.y + y));
  return out;
}

// Accumulates weighted tile disparities (in double, so equal values blend to exactly that value).
class Blender {
 public:
  Blender(int width, int height, int overlap, int reach)
      : width_(width),
        height_(height),
        overlap_(overlap),
        reach_(reach),
        sum_(static_cast<std::size_t>(width) * height, 0.0),
        weight_(sum_.size(), 0.0) {}

  // `disparity`: the padded network output of `tile` (shape.height × shape.width).
  void add(const Tile& tile, const float* disparity) {
    const std::vector<float> weights = tile_weights(tile, width_, height_, overlap_, reach_);
    const Window& w = tile.window;
    for (int y = 0; y < w.height; ++y) {
      const float* row =
          disparity + static_cast<std::size_t>(y + tile.pad_top) * tile.shape.width + tile.pad_left;
      for (int x = 0; x < w.width; ++x) {
        const float d = row[x];
        const double k = weights[static_cast<std::size_t>(y) * w.width + x];
        if (!std::isfinite(d) || k <= 0) continue;
        const std::size_t i = static_cast<std::size_t>(w.y + y) * width_ + w.x + x;
        sum_[i] += k * d;
        weight_[i] += k;
      }
    }
  }

  // The blend plus `offset` written into `out` (full image of `full_width`) at `origin`; NaN
  // where no tile gave a finite value.
  void write(std::vector<float>& out, int full_width, const Window& origin, double offset) const {
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
        out[static_cast<std::size_t>(origin.y + y) * full_width + origin.x + x] =
            weight_[i] > 0 ? static_cast<float>(sum_[i] / weight_[i] + offset) : NAN;
      }
  }

 private:
  int width_, height_, overlap_, reach_;
  std::vector<double> sum_, weight_;
};

torch::Tensor stack_inputs(const std::vector<PlanarImage>& images, torch::ScalarType dtype,
                           const torch::Device& device) {
  std::vector<torch::Tensor> parts;
  for (const PlanarImage& p : images)
    parts.push_back(torch::from_blob(const_cast<float*>(p.data.data()),
                                     {1, p.channels, p.height, p.width}, torch::kFloat32));
  return torch::cat(parts, 0).to(device, dtype).contiguous();
}

}  // namespace

bool stereo_aoti_available() {
#if defined(DIASTEREO_WITH_AOTI)
  return true;
#else
  return false;
#endif
}

struct StereoModel::Impl {
  std::string path;
  StereoMetadata metadata;
  torch::Device device;
  Precision precision;
  std::unique_ptr<Network> network;
  double load_seconds = 0;

  // Runs `tiles` of the prepared pair in batches of metadata.batch (the last one completed by
  // repeating its last tile, whose copies are dropped), grouped by method.
  void run_tiles(const PlanarImage& left, const PlanarImage& right, const std::vector<Tile>& tiles,
                 Blender& blender, StereoResult& result,
                 const std::function<void(double)>& progress) const;
};

StereoModel::StereoModel(const std::string& path, const ModelRequest& request) {
  const auto start = Clock::now();
  StereoMetadata metadata = read_stereo_metadata(path);
  check_request(metadata, request, path);
  const torch::Device device =
      diastereo::net::resolve_device(request.device, metadata.device, path);
  check_precision(request.precision, device, metadata, path);
  // The paper's evaluation keeps TF32 off (docs/design/monster-contract.md §2.6); LibTorch allows
  // it for cuDNN.
  if (device.is_cuda()) at::globalContext().setAllowTF32CuDNN(false);
  auto network = guarded(path, [&] { return std::make_unique<Network>(path, metadata, device); });
  impl_ = std::make_unique<Impl>(
      Impl{path, std::move(metadata), device, request.precision, std::move(network), 0});
  impl_->load_seconds = seconds_since(start);
}

StereoModel::~StereoModel() = default;
StereoModel::StereoModel(StereoModel&&) noexcept = default;
StereoModel& StereoModel::operator=(StereoModel&&) noexcept = default;

const StereoMetadata& StereoModel::metadata() const {
  return impl_->metadata;
}
std::string StereoModel::device() const {
  return impl_->device.str();
}
Precision StereoModel::precision() const {
  return impl_->precision;
}
double StereoModel::load_seconds() const {
  return impl_->load_seconds;
}

void StereoModel::Impl::run_tiles(const PlanarImage& left, const PlanarImage& right,
                                  const std::vector<Tile>& tiles, Blender& blender,
                                  StereoResult& result,
                                  const std::function<void(double)>& progress) const {
  std::map<std::string, std::vector<std::size_t>> by_method;
  for (std::size_t i = 0; i < tiles.size(); ++i) by_method[tiles[i].shape.method].push_back(i);
  const auto batch = static_cast<std::size_t>(metadata.batch);
  std::size_t done = 0;
  for (const auto& [method, indices] : by_method) {
    for (std::size_t first = 0; first < indices.size(); first += batch) {
      const auto start = Clock::now();
      std::vector<PlanarImage> lefts, rights;
      std::vector<std::size_t> members;
      for (std::size_t k = 0; k < batch; ++k) {
        const std::size_t i = indices[std::min(first + k, indices.size() - 1)];
        const Tile& t = tiles[i];
        if (first + k < indices.size()) members.push_back(i);
        lefts.push_back(pad_window(left, t.window, t.shape.width, t.shape.height));
        rights.push_back(pad_window(right, t.window, t.shape.width, t.shape.height));
      }
      const torch::ScalarType dtype = input_dtype(metadata);
      const std::string context = path + " (method '" + method + "', input " +
                                  std::to_string(batch) + "x" + std::to_string(metadata.channels) +
                                  "x" + std::to_string(lefts[0].height) + "x" +
                                  std::to_string(lefts[0].width) + ")";
      const torch::Tensor out = guarded(context, [&] {
        return network->forward(method, stack_inputs(lefts, dtype, device),
                                stack_inputs(rights, dtype, device), precision);
      });
      const double seconds = seconds_since(start);
      for (std::size_t k = 0; k < members.size(); ++k) {
        blender.add(tiles[members[k]], out[static_cast<int64_t>(k)].data_ptr<float>());
        result.tiles.push_back({tiles[members[k]], seconds / members.size()});
      }
      result.forward_seconds += seconds;
      ++result.calls;
      done += members.size();
      if (progress) progress(static_cast<double>(done) / tiles.size());
    }
  }
}

StereoResult StereoModel::run(const PlanarImage& left, const PlanarImage& right,
                              const RunOptions& options) const {
  const Impl& m = *impl_;
  check_pair(left, right);
  auto start = Clock::now();
  StereoResult result;
  result.width = left.width, result.height = left.height;
  // Statistics of the whole image first (docs/design/monster-contract.md §2.2), then the crop and
  // the tiles.
  const PlanarImage left_full =
      prepare_image(left, m.metadata, options.normalization, &result.left_stats);
  const PlanarImage right_full =
      shifted_right(prepare_image(right, m.metadata, options.normalization, &result.right_stats),
                    options.right_shift);
  result.crop = centre_crop(left.width, left.height, options.centre_crop);
  const PlanarImage l = crop(left_full, result.crop), r = crop(right_full, result.crop);
  const std::vector<Tile> tiles = plan_tiles(m.metadata, l.width, l.height, options.tiles);
  result.prepare_seconds = seconds_since(start);

  Blender blender(l.width, l.height, options.tiles.overlap, options.tiles.reach);
  m.run_tiles(l, r, tiles, blender, result, options.progress);

  start = Clock::now();
  result.disparity.assign(static_cast<std::size_t>(left.width) * left.height, NAN);
  blender.write(result.disparity, left.width, result.crop, options.right_shift);
  result.blend_seconds = seconds_since(start);
  return result;
}

}  // namespace diastereo::stereo_net

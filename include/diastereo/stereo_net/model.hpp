#pragma once
// The stereo network runner (docs/architecture.md §2: LibTorch and the standard library only, plain
// float buffers across the boundary): loads a MonSter export (TorchScript always, AOTInductor
// `.pt2` with LibTorch >= 2.6), checks its diastereo.json, and turns a rectified pair into a
// left-referenced disparity (right pixel = (u − d, v), docs/design/monster-contract.md §2.4):
// whole-image normalisation, optional centre crop, windows or blended tiles, centred replicate
// padding, forward at the export's batch, unpadding. docs/monster-infer.md describes the choices.
//
// A model object is not meant to be shared between threads running at the same time.

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/stereo_net/metadata.hpp"
#include "diastereo/stereo_net/prepare.hpp"
#include "diastereo/stereo_net/tiles.hpp"

namespace diastereo::stereo_net {

enum class Precision { Fp32, Fp16, Bf16 };
Precision parse_precision(const std::string& text);  // fp32|fp16|bf16; NetError(Usage)
const char* to_string(Precision precision);

struct ModelRequest {
  std::string device = "auto";  // auto | cpu | cuda | cuda:N
  // fp16/bf16 run the fp32 export under CUDA autocast. On the CPU bf16 uses CPU autocast and
  // fp16 is refused (LibTorch has no CPU half autocast).
  Precision precision = Precision::Fp32;
  std::string architecture = "monster";  // required diastereo.json architecture; empty: any
  int iterations = 0;                    // required iterations; 0: any
  int batch = 0;                         // pairs per call; 0: the export's; else must equal it
};

struct RunOptions {
  Normalization normalization;
  TileRequest tiles;
  int centre_crop = 0;  // >0: centre-crop both images to this (paper: 1024)
  // The prepared right image is moved right by this many px before the network, which then sees
  // disparities smaller by as much, and it is added back to the output: the whole-pixel
  // translation that brings a rectified range into the network's reach [0, max_disp].
  int right_shift = 0;
  std::function<void(double)> progress;  // fraction of the tiles done; may be empty
};

struct TileTiming {
  Tile tile;
  double seconds = 0;  // forward + copy back, shared equally by the tiles of one batch
};

struct StereoResult {
  int width = 0, height = 0;  // the input size; outside `crop` the disparity is NaN
  std::vector<float> disparity;
  Window crop;  // the processed part (the whole image without a centre crop)
  NormalizationStats left_stats, right_stats;
  std::vector<TileTiming> tiles;
  int calls = 0;  // forward calls (tiles / batch, rounded up)
  double prepare_seconds = 0, forward_seconds = 0, blend_seconds = 0;
};

class StereoModel {
 public:
  // Throws NetError: Input for a missing, corrupt or unsuitable model (metadata mismatch), Usage
  // for a bad device, precision or batch request, Resource when CUDA is asked for and absent.
  StereoModel(const std::string& path, const ModelRequest& request = {});
  ~StereoModel();
  StereoModel(StereoModel&&) noexcept;
  StereoModel& operator=(StereoModel&&) noexcept;

  // Both images have the same size and band count. NetError(Usage) for inconsistent buffers or
  // tile options, Input for images the model cannot take, Runtime/Resource when it fails.
  StereoResult run(const PlanarImage& left, const PlanarImage& right,
                   const RunOptions& options = {}) const;

  const StereoMetadata& metadata() const;
  std::string device() const;  // resolved: "cpu" or "cuda:N"
  Precision precision() const;
  double load_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Whether this build can load AOTInductor packages (LibTorch >= 2.6).
bool stereo_aoti_available();

}  // namespace diastereo::stereo_net

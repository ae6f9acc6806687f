#pragma once
// monster-infer as a library call (the executable and the pipeline driver both use it): reads
// rect.json and its rectified pair, or two images rectified elsewhere (stereo/pair_input.hpp),
// checks the disparity range against what the network can
// output, runs the stereo network runner (stereo/net, LibTorch) and writes the disparity and the
// "disparity" sidecar with the fields sgm-match writes, data first and sidecar last. In a build
// without LibTorch it throws Error(Usage) saying so. docs/monster-infer.md.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/output_format.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/stereo/pair_input.hpp"

namespace diastereo::stereo {

struct MonsterInferJob {
  PairSource input;                         // rect.json, or LEFT RIGHT
  std::optional<std::array<int, 2>> range;  // replaces rect.json's [d_min, d_max]
  std::filesystem::path model;              // TorchScript .pt (or AOTInductor .pt2)
  std::filesystem::path output;             // disp.tif; its sidecar is disp.json
  std::string device = "auto";              // auto | cpu | cuda | cuda:N
  std::string precision = "fp32";           // fp32 | fp16 | bf16
  std::string normalize = "paper";          // paper | percentile:P1,P2
  std::optional<std::array<int, 2>> tile;   // W H: one of the export's shapes
  int overlap = 64;
  int centre_crop = 0;  // >0: the paper's centre crop (1024)
  int iterations = 0;   // >0: refuse an export with another iteration count
  int batch = 0;        // 0: the export's
  std::string architecture = "monster";
  bool strict_range = false;       // refuse (instead of warn) when the range only partly fits
  io::OutputFormat raster_format;  // --of / --co of every raster written
};

// True when this build has LibTorch (DIASTEREO_WITH_TORCH); the runners are loaded on the first
// run (net/runners.hpp).
bool monster_available();

// Runs the job and returns the sidecar it wrote; its "warnings" list what the caller should
// show. Errors: Usage (options, no LibTorch), Input (rect.json, images, model, range), Resource
// (device, memory), Runtime (the network failed).
nlohmann::json run_monster_infer(const MonsterInferJob& job, const io::Provenance& provenance,
                                 const Execution& execution = {});

}  // namespace diastereo::stereo

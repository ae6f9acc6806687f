#pragma once
// Runners for learned keypoint detectors (DISK) and matchers (LightGlue) exported with
// scripts/export_lightglue.py. Models are files given by path, checked against their
// diastereo.json before use; images and results cross this boundary as plain buffers, so callers
// need no LibTorch header. docs/learned-matching.md describes the contract and the choices.
//
// A model object is not meant to be shared between threads running at the same time: use one
// per thread, or serialise the calls.

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "diastereo/match_net/metadata.hpp"
#include "diastereo/match_net/preprocess.hpp"

namespace diastereo::match_net {

// Keypoints of one image in full-image coordinates (pixel-centre convention).
struct Keypoints {
  std::vector<float> xy;           // n×2: x0, y0, x1, y1, ...
  std::vector<float> scores;       // n, the model's detection scores (higher is stronger)
  std::vector<float> descriptors;  // n×dim, row-major
  int dim = 0;
  std::array<int, 2> image_size{0, 0};  // [w, h] of the image the coordinates refer to
  std::size_t size() const { return scores.size(); }
};

struct KeypointOptions {
  int max_keypoints = -1;    // <0: the model's max_keypoints; 0: all; else the strongest n
  std::string architecture;  // required diastereo.json architecture; empty: any
};

class KeypointModel {
 public:
  // `device`: "auto" (CUDA when there is one and the export allows it), "cpu", "cuda",
  // "cuda:N". Throws NetError: Input for a missing, corrupt or unsuitable model, Usage for a
  // bad device string, Resource when CUDA is asked for and absent.
  explicit KeypointModel(const std::string& path, const std::string& device = "auto",
                         const KeypointOptions& options = {});
  ~KeypointModel();
  KeypointModel(KeypointModel&&) noexcept;
  KeypointModel& operator=(KeypointModel&&) noexcept;

  // Detects and describes keypoints. `mask` (width×height, nonzero = keep) is optional.
  Keypoints run(const ImageBuffer& image, std::span<const float> mask = {}) const;

  const ModelMetadata& metadata() const;
  std::string device() const;  // resolved: "cpu" or "cuda:N"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct Matches {
  std::vector<std::array<int, 2>> pairs;  // (index in a, index in b), one-to-one
  std::vector<float> scores;              // matching confidence in [0, 1]
  std::size_t size() const { return scores.size(); }
};

struct MatcherOptions {
  std::string architecture;  // required diastereo.json architecture; empty: any
};

class MatcherModel {
 public:
  explicit MatcherModel(const std::string& path, const std::string& device = "auto",
                        const MatcherOptions& options = {});
  ~MatcherModel();
  MatcherModel(MatcherModel&&) noexcept;
  MatcherModel& operator=(MatcherModel&&) noexcept;

  // Mutual matches between the keypoints of two images whose score exceeds `threshold` (0.1 is
  // LightGlue's default), in the order the model gives them.
  Matches match(const Keypoints& a, const Keypoints& b, float threshold = 0.1f) const;

  const ModelMetadata& metadata() const;
  std::string device() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace diastereo::match_net

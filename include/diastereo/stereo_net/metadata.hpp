#pragma once
// What a stereo network file says about itself: diastereo.json, the TorchScript archive's extra
// file (or X.json beside an AOTInductor package X.pt2), written by scripts/export_monster.py.
// A traced MonSter runs only at the shape and batch it was traced with and only on the device it
// was traced on (docs/design/monster-contract.md §4), so the runner reads this first and refuses a
// mismatch instead of returning a silently wrong disparity. docs/monster-infer.md lists the fields.

#include <array>
#include <string>
#include <vector>

namespace diastereo::stereo_net {

// One exported input size: a fixed-shape trace has one per method.
struct InputShape {
  int width = 0, height = 0;
  std::string method;  // "forward" for a single shape, else forward_<H>x<W> unless given
};

struct StereoMetadata {
  int version = 1;
  std::string architecture;       // "monster", ...
  std::string output;             // must be "disparity"
  std::string device = "any";     // where it was traced: "cpu", "cuda" or "any"
  std::string dtype = "float32";  // of the weights and the inputs: float32, float16, bfloat16
  // Fixed shapes, smallest area first. Empty: any size that is a multiple of size_multiple (a
  // scripted or dynamic export), method "forward".
  std::vector<InputShape> shapes;
  int size_multiple = 32;
  int iterations = 0;  // GRU iterations baked into the export; 0: not recorded
  int max_disp = 192;  // the network's disparity reach in pixels
  int channels = 3;    // 1 or 3
  std::array<float, 2> value_range{0.f, 255.f};  // [0, 1] after normalisation maps onto this
  int batch = 1;                                 // pairs per call the export was traced with
};

// Parses diastereo.json text; `source` names the file in messages. Throws NetError(Input) on
// malformed JSON, a wrong type, an unknown value, or output other than "disparity".
StereoMetadata parse_stereo_metadata(const std::string& json_text, const std::string& source);

// Reads the metadata of `model_path` without loading the network. NetError(Input) when the file
// is missing, is no TorchScript archive or has no diastereo.json.
StereoMetadata read_stereo_metadata(const std::string& model_path);

// The smallest-area exported shape that holds a width×height image, or nullptr.
const InputShape* smallest_fitting(const StereoMetadata& metadata, int width, int height);

// The largest-area exported shape (nullptr for a dynamic export).
const InputShape* largest_shape(const StereoMetadata& metadata);

}  // namespace diastereo::stereo_net

#pragma once
// The metadata every learned model carries (docs/architecture.md §5): `diastereo.json`, stored as
// the extra file of a TorchScript archive, or as `X.json` beside an AOTInductor package `X.pt2`.
// The runners read it first and refuse a model that does not fit the request, so a wrong file
// fails with a message instead of producing garbage matches. docs/learned-matching.md lists
// the fields.

#include <array>
#include <optional>
#include <string>

namespace diastereo::match_net {

// Which contract the model's methods follow (docs/learned-matching.md, "Model I/O contract").
enum class ModelRole {
  Keypoints,  // forward(image) -> (keypoints, scores, descriptors)
  Matcher,    // forward(kpts0, desc0, kpts1, desc1, size0, size1) -> (matches, scores)
  Both,       // extract(image) and match(...) in one archive ("keypoints+matches")
};

// How the image is extended to a multiple of the stride (right and bottom only).
enum class Padding { Zero, Replicate };

// How the image is low-passed before a bilinear resize that shrinks it.
enum class Antialias {
  Gaussian,  // kornia's resize(antialias=True), which LightGlue uses: Gaussian, then bilinear
  Triangle,  // torch interpolate(antialias=True): a PIL-style triangle filter
  None,      // plain bilinear
};

struct ModelMetadata {
  int version = 1;                        // of this metadata format; only 1 exists
  std::string architecture;               // "disk", "lightglue", "disk+lightglue", ...
  ModelRole role = ModelRole::Keypoints;  // from "output"
  std::string output;                     // "keypoints", "matches" or "keypoints+matches"
  // Where the export was traced. A trace fixes the device of the tensors it creates, so a model
  // traced on the CPU cannot run on CUDA and the reverse: "cpu", "cuda", or "any".
  std::string device = "any";

  // Keypoint models: the preprocessing, applied exactly as given.
  int channels = 3;                            // 1 or 3; a grey image is stacked to 3
  std::array<float, 2> value_range{0.f, 1.f};  // the image's range maps to this
  int long_side = 1024;                        // resize so the long side has this length; 0: none
  Antialias antialias = Antialias::Gaussian;
  int stride = 1;  // the network input is padded to a multiple of it
  Padding padding = Padding::Zero;
  std::optional<std::array<int, 2>> tile_size;  // [w, h] of a fixed-shape export
  int max_keypoints = 0;                        // default cap (strongest first); 0: all
  int descriptor_dim = 0;                       // 0: not checked

  // Matchers: the score threshold the export already applied; a lower one cannot be honoured.
  float filter_threshold = 0.f;
};

// Parses diastereo.json text; `source` names the file in error messages. Throws
// NetError(Input) on malformed JSON, a wrong field type, an unknown value or version.
ModelMetadata parse_metadata(const std::string& json_text, const std::string& source);

// Reads the metadata of `model_path` without loading the network: the archive's extra file
// diastereo.json, or X.json beside X.pt2. Throws NetError(Input) when the file is missing, is not
// a TorchScript archive, or has no metadata.
ModelMetadata read_metadata(const std::string& model_path);

// Whether this build can load AOTInductor `.pt2` packages (LibTorch >= 2.6 only).
bool aoti_available();

}  // namespace diastereo::match_net

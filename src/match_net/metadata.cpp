// diastereo.json: parsing, validation, and reading it from a model file without loading the
// network (the archive is a zip; its extra files are plain records).
#include "diastereo/match_net/metadata.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diastereo/net/error.hpp"
#include "diastereo/net/metadata.hpp"

namespace diastereo::match_net {

using net::NetErrorKind;
using net::throw_net_error;
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using FieldReader = net::MetadataFields;

ModelRole parse_role(const FieldReader& reader, const std::string& output) {
  if (output == "keypoints") return ModelRole::Keypoints;
  if (output == "matches") return ModelRole::Matcher;
  if (output == "keypoints+matches") return ModelRole::Both;
  reader.fail("output", "must be \"keypoints\", \"matches\" or \"keypoints+matches\", not \"" +
                            output + "\"");
}

Antialias parse_antialias(const FieldReader& reader) {
  const std::string value = reader.text("antialias", "gaussian");
  if (value == "gaussian") return Antialias::Gaussian;
  if (value == "triangle") return Antialias::Triangle;
  if (value == "none") return Antialias::None;
  reader.fail("antialias", "must be \"gaussian\", \"triangle\" or \"none\", not \"" + value + "\"");
}

Padding parse_padding(const FieldReader& reader) {
  const std::string value = reader.text("padding", "zero");
  if (value == "zero") return Padding::Zero;
  if (value == "replicate") return Padding::Replicate;
  reader.fail("padding", "must be \"zero\" or \"replicate\", not \"" + value + "\"");
}

void read_identity(const FieldReader& reader, ModelMetadata& m) {
  m.version = reader.integer("version", 0);
  if (m.version != 1) {
    reader.fail("version",
                "must be 1 (the only version this build knows), not " + std::to_string(m.version));
  }
  m.architecture = reader.required_text("architecture");
  m.output = reader.required_text("output");
  m.role = parse_role(reader, m.output);
  m.device = reader.text("device", "any");
  if (m.device != "any" && m.device != "cpu" && m.device != "cuda") {
    reader.fail("device", "must be \"any\", \"cpu\" or \"cuda\", not \"" + m.device + "\"");
  }
}

void read_input(const FieldReader& reader, ModelMetadata& m) {
  m.channels = reader.integer("channels", m.channels);
  if (m.channels != 1 && m.channels != 3) reader.fail("channels", "must be 1 or 3");
  m.value_range = reader.pair<float>("value_range").value_or(m.value_range);
  if (m.value_range[0] == m.value_range[1]) reader.fail("value_range", "must not be empty");
  m.long_side = reader.integer("long_side", m.long_side);
  if (m.long_side < 0) reader.fail("long_side", "must be 0 (no resize) or positive");
  m.antialias = parse_antialias(reader);
  m.stride = reader.integer("stride", m.stride);
  if (m.stride < 1) reader.fail("stride", "must be positive");
  m.padding = parse_padding(reader);
  m.tile_size = reader.pair<int>("tile_size");
  if (m.tile_size && ((*m.tile_size)[0] <= 0 || (*m.tile_size)[1] <= 0 ||
                      (*m.tile_size)[0] % m.stride != 0 || (*m.tile_size)[1] % m.stride != 0)) {
    reader.fail("tile_size", "must be positive multiples of \"stride\"");
  }
}

void read_outputs(const FieldReader& reader, ModelMetadata& m) {
  m.max_keypoints = reader.integer("max_keypoints", m.max_keypoints);
  if (m.max_keypoints < 0) reader.fail("max_keypoints", "must be 0 (all) or positive");
  m.descriptor_dim = reader.integer("descriptor_dim", m.descriptor_dim);
  if (m.descriptor_dim < 0) reader.fail("descriptor_dim", "must be 0 (any) or positive");
  m.filter_threshold = reader.number("filter_threshold", m.filter_threshold);
  if (m.filter_threshold < 0) reader.fail("filter_threshold", "must not be negative");
}

}  // namespace

ModelMetadata parse_metadata(const std::string& json_text, const std::string& source) {
  const json doc = net::parse_metadata_document(json_text, source);
  const FieldReader reader(doc, source);
  ModelMetadata metadata;
  read_identity(reader, metadata);
  read_input(reader, metadata);
  read_outputs(reader, metadata);
  return metadata;
}

ModelMetadata read_metadata(const std::string& model_path) {
  const net::MetadataText m = net::read_metadata_text(
      model_path, "export it with scripts/export_lightglue.py (docs/learned-matching.md)");
  return parse_metadata(m.text, m.source);
}

bool aoti_available() {
#if defined(DIASTEREO_WITH_AOTI)
  return true;
#else
  return false;
#endif
}

}  // namespace diastereo::match_net

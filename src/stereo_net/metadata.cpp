// diastereo.json of a stereo network: parsing with every field's type checked, and reading it
// from a model file without loading the network.
#include "diastereo/stereo_net/metadata.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diastereo/net/error.hpp"
#include "diastereo/net/metadata.hpp"

namespace diastereo::stereo_net {
namespace {

namespace fs = std::filesystem;
using diastereo::net::NetErrorKind;
using diastereo::net::throw_net_error;
using nlohmann::json;

using Fields = net::MetadataFields;

InputShape parse_shape(const Fields& fields, const json& item, std::size_t count, int multiple) {
  const auto positive = [](const json& v) { return v.is_number_integer() && v.get<int>() > 0; };
  if (!item.is_object() || !item.contains("width") || !item.contains("height") ||
      !positive(item["width"]) || !positive(item["height"]))
    fields.fail("input_shapes", "must hold objects {\"width\": W, \"height\": H[, \"method\"]}");
  InputShape shape{item["width"].get<int>(), item["height"].get<int>(), ""};
  if (shape.width % multiple != 0 || shape.height % multiple != 0)
    fields.fail("input_shapes",
                "must be multiples of \"size_multiple\" (" + std::to_string(multiple) + "), not " +
                    std::to_string(shape.width) + "x" + std::to_string(shape.height));
  if (item.contains("method")) {
    if (!item["method"].is_string() || item["method"].get<std::string>().empty())
      fields.fail("input_shapes", "\"method\" must be a non-empty string");
    shape.method = item["method"].get<std::string>();
  } else {
    shape.method =
        count == 1 ? "forward"
                   : "forward_" + std::to_string(shape.height) + "x" + std::to_string(shape.width);
  }
  return shape;
}

std::vector<InputShape> parse_shapes(const Fields& fields, int multiple) {
  if (!fields.has("input_shapes")) return {};
  const json& list = fields.at("input_shapes");
  if (!list.is_array() || list.empty())
    fields.fail("input_shapes", "must be a non-empty list (or absent for a dynamic export)");
  std::vector<InputShape> shapes;
  for (const json& item : list) shapes.push_back(parse_shape(fields, item, list.size(), multiple));
  std::stable_sort(shapes.begin(), shapes.end(), [](const InputShape& a, const InputShape& b) {
    return static_cast<long>(a.width) * a.height < static_cast<long>(b.width) * b.height;
  });
  for (std::size_t i = 1; i < shapes.size(); ++i) {
    if (shapes[i].method == shapes[i - 1].method)
      fields.fail("input_shapes", "names method \"" + shapes[i].method + "\" twice");
  }
  return shapes;
}

}  // namespace

StereoMetadata parse_stereo_metadata(const std::string& json_text, const std::string& source) {
  const json doc = net::parse_metadata_document(json_text, source);
  const Fields f(doc, source);
  StereoMetadata m;
  m.version = f.integer("version", 0, 0);
  if (m.version != 1) f.fail("version", "must be 1, not " + std::to_string(m.version));
  if (!f.has("architecture")) f.fail("architecture", "is required");
  m.architecture = f.nonempty_text("architecture", "");
  if (!f.has("output")) f.fail("output", "is required");
  m.output = f.nonempty_text("output", "");
  if (m.output != "disparity")
    f.fail("output", "is \"" + m.output + "\": this is not a stereo (disparity) network");
  m.device = f.one_of("device", "any", {"any", "cpu", "cuda"});
  m.dtype = f.one_of("dtype", "float32", {"float32", "float16", "bfloat16"});
  m.size_multiple = f.integer("size_multiple", 32, 1);
  m.shapes = parse_shapes(f, m.size_multiple);
  m.iterations = f.integer("iterations", 0, 0);
  m.max_disp = f.integer("max_disp", 192, 1);
  m.channels = f.integer("channels", 3, 1);
  if (m.channels != 1 && m.channels != 3) f.fail("channels", "must be 1 or 3");
  m.value_range = f.range("value_range", m.value_range);
  m.batch = f.integer("batch", 1, 1);
  return m;
}

StereoMetadata read_stereo_metadata(const std::string& model_path) {
  const net::MetadataText m = net::read_metadata_text(
      model_path, "export it with scripts/export_monster.py (docs/monster.md)");
  return parse_stereo_metadata(m.text, m.source);
}

const InputShape* smallest_fitting(const StereoMetadata& metadata, int width, int height) {
  for (const InputShape& s : metadata.shapes) {  // sorted by area
    if (s.width >= width && s.height >= height) return &s;
  }
  return nullptr;
}

const InputShape* largest_shape(const StereoMetadata& metadata) {
  return metadata.shapes.empty() ? nullptr : &metadata.shapes.back();
}

}  // namespace diastereo::stereo_net

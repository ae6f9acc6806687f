// diastereo.json of a stereo network: parsing with every field's type checked, and reading it
// from a model file without loading the network.
#include "diastereo/stereo/net/metadata.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diastereo/match/net/error.hpp"
#include "diastereo/match/net/torch_support.hpp"

namespace diastereo::stereo::net {
namespace {

namespace fs = std::filesystem;
using diastereo::net::NetErrorKind;
using diastereo::net::throw_net_error;
using nlohmann::json;

class Fields {
 public:
  Fields(const json& doc, const std::string& source) : doc_(doc), source_(source) {}

  bool has(const char* key) const { return doc_.contains(key) && !doc_.at(key).is_null(); }

  int integer(const char* key, int fallback, int minimum) const {
    if (!has(key)) return fallback;
    const json& v = doc_.at(key);
    if (!v.is_number_integer() || v.get<long long>() < minimum)
      fail(key, "must be an integer of at least " + std::to_string(minimum));
    return v.get<int>();
  }

  std::string text(const char* key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    const json& v = doc_.at(key);
    if (!v.is_string() || v.get<std::string>().empty()) fail(key, "must be a non-empty string");
    return v.get<std::string>();
  }

  std::string one_of(const char* key, const std::string& fallback,
                     const std::vector<std::string>& allowed) const {
    const std::string value = text(key, fallback);
    if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return value;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    fail(key, "must be one of " + list + ", not \"" + value + "\"");
  }

  std::array<float, 2> range(const char* key, std::array<float, 2> fallback) const {
    if (!has(key)) return fallback;
    const json& v = doc_.at(key);
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number() ||
        !(v[0].get<double>() < v[1].get<double>()))
      fail(key, "must be two increasing numbers [low, high]");
    return {v[0].get<float>(), v[1].get<float>()};
  }

  const json& at(const char* key) const { return doc_.at(key); }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw_net_error(NetErrorKind::Input, source_, ": diastereo.json field \"", key, "\" ", what);
  }

 private:
  const json& doc_;
  const std::string& source_;
};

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

std::string read_text_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw_net_error(NetErrorKind::Input, "cannot read ", path.string());
  return text.str();
}

}  // namespace

StereoMetadata parse_stereo_metadata(const std::string& json_text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::exception& error) {
    throw_net_error(NetErrorKind::Input, source, ": diastereo.json is not valid JSON (",
                    error.what(), ")");
  }
  if (!doc.is_object())
    throw_net_error(NetErrorKind::Input, source, ": diastereo.json must be a JSON object");
  const Fields f(doc, source);
  StereoMetadata m;
  m.version = f.integer("version", 0, 0);
  if (m.version != 1) f.fail("version", "must be 1, not " + std::to_string(m.version));
  if (!f.has("architecture")) f.fail("architecture", "is required");
  m.architecture = f.text("architecture", "");
  if (!f.has("output")) f.fail("output", "is required");
  m.output = f.text("output", "");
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
  if (!fs::exists(model_path))
    throw_net_error(NetErrorKind::Input, "model file not found: ", model_path);
  if (!fs::is_regular_file(model_path))
    throw_net_error(NetErrorKind::Input, "model path is not a file: ", model_path);
  if (fs::path(model_path).extension() == ".pt2") {
    const fs::path sidecar = fs::path(model_path).replace_extension(".json");
    if (!fs::is_regular_file(sidecar))
      throw_net_error(NetErrorKind::Input, model_path,
                      ": an AOTInductor package needs its metadata in ", sidecar.string());
    return parse_stereo_metadata(read_text_file(sidecar), sidecar.string());
  }
  const std::string text = diastereo::net::read_archive_extra(model_path, "diastereo.json");
  if (text.empty())
    throw_net_error(NetErrorKind::Input, model_path,
                    " has no diastereo.json extra file, so nothing says which shapes, batch and "
                    "device it was traced for; export it with scripts/export_monster.py "
                    "(docs/monster.md)");
  return parse_stereo_metadata(text, model_path);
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

}  // namespace diastereo::stereo::net

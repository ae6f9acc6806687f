// Where diastereo.json comes from (include/diastereo/net/metadata.hpp).
#include "diastereo/net/metadata.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "diastereo/net/torch_support.hpp"

namespace diastereo::net {
namespace {

namespace fs = std::filesystem;

std::string read_text_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw_net_error(NetErrorKind::Input, "cannot read ", path.string());
  return text.str();
}

}  // namespace

MetadataText read_metadata_text(const std::string& model_path, const std::string& export_hint) {
  if (!fs::exists(model_path))
    throw_net_error(NetErrorKind::Input, "model file not found: ", model_path);
  if (!fs::is_regular_file(model_path))
    throw_net_error(NetErrorKind::Input, "model path is not a file: ", model_path);
  // The AOTInductor package X.pt2 keeps its metadata beside it as X.json, like any sidecar.
  if (fs::path(model_path).extension() == ".pt2") {
    const fs::path sidecar = fs::path(model_path).replace_extension(".json");
    if (!fs::is_regular_file(sidecar))
      throw_net_error(NetErrorKind::Input, model_path,
                      ": an AOTInductor package needs its metadata in ", sidecar.string(),
                      " (the diastereo.json fields)");
    return {read_text_file(sidecar), sidecar.string()};
  }
  const std::string text = read_archive_extra(model_path, "diastereo.json");
  if (text.empty())
    throw_net_error(NetErrorKind::Input, model_path,
                    " has no diastereo.json extra file, so nothing says what the model expects; ",
                    export_hint);
  return {text, model_path};
}

nlohmann::json parse_metadata_document(const std::string& text, const std::string& source) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& error) {
    throw_net_error(NetErrorKind::Input, source, ": diastereo.json is not valid JSON (",
                    error.what(), ")");
  }
  if (!doc.is_object())
    throw_net_error(NetErrorKind::Input, source, ": diastereo.json must be a JSON object");
  return doc;
}

}  // namespace diastereo::net

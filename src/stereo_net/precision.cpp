// The precision names of a stereo request (include/diastereo/stereo_net/model.hpp). No LibTorch
// here: the option tables check and print them before any network is loaded.
#include "diastereo/net/error.hpp"
#include "diastereo/stereo_net/model.hpp"

namespace diastereo::stereo_net {

using net::NetErrorKind;
using net::throw_net_error;

Precision parse_precision(const std::string& text) {
  if (text == "fp32") return Precision::Fp32;
  if (text == "fp16") return Precision::Fp16;
  if (text == "bf16") return Precision::Bf16;
  throw_net_error(NetErrorKind::Usage, "precision must be fp32, fp16 or bf16, not \"", text, "\"");
}

const char* to_string(Precision precision) {
  switch (precision) {
    case Precision::Fp16: return "fp16";
    case Precision::Bf16: return "bf16";
    default: return "fp32";
  }
}

}  // namespace diastereo::stereo_net

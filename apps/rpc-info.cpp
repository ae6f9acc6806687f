#include "diastereo/cli/tool.hpp"

int main(int argc, char** argv) {
  diastereo::cli::Tool tool({"rpc-info", "Print an RPC camera model summary.", "rpc-info img.tif"});
  return tool.run(argc, argv, [](const diastereo::cli::Context&) { return 0; });
}

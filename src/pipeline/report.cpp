#include "diastereo/pipeline/report.hpp"

#include "diastereo/io/atomic_file.hpp"
#include "report_sections.hpp"

namespace diastereo::pipeline {

namespace fs = std::filesystem;

std::string report_html(const fs::path& output) {
  return report_detail::report_page(report_detail::read_run_folder(output));
}

nlohmann::json dsm_stac_item(const fs::path& output) {
  return report_detail::stac_item(report_detail::read_run_folder(output));
}

void write_report(const fs::path& output) {
  const report_detail::RunFolder folder = report_detail::read_run_folder(output);
  io::write_file_atomically(output / kReportFile, report_detail::report_page(folder));
  // After the page, so that the item's link to it holds.
  const nlohmann::json item = report_detail::stac_item(folder);
  if (item.is_null()) {
    std::error_code ignored;
    fs::remove(output / kStacItemFile, ignored);
    return;
  }
  io::write_file_atomically(output / kStacItemFile, item.dump(2) + "\n");
}

}  // namespace diastereo::pipeline

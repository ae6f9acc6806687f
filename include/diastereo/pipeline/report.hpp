#pragma once
// The run's report (docs/report.md), made from an output folder's files alone: report.html for
// a person (the DSM quicklook, each pair's tiles by status with their reasons, the pairs'
// agreement, the surveys, the masks, the timings; one self-contained file) and dsm.stac.json,
// the DSM as a STAC 1.0.0 Item for catalogues. `diastereo run` and `diastereo merge` write both;
// `diastereo report OUT` makes them again.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace diastereo::pipeline {

inline constexpr const char* kReportFile = "report.html";
inline constexpr const char* kStacItemFile = "dsm.stac.json";

// The page for the folder. Error(Input) when it holds neither run.json nor plan.json (a batch
// run's folder has plan.json and the units' records).
std::string report_html(const std::filesystem::path& output);

// The DSM's STAC Item; null when the run wrote no DSM. Errors as report_html.
nlohmann::json dsm_stac_item(const std::filesystem::path& output);

// Writes report.html, then dsm.stac.json (each atomically); without a DSM, no item, and an
// older one is removed so that no catalogue lists a DSM the run did not make.
void write_report(const std::filesystem::path& output);

}  // namespace diastereo::pipeline

// `depthgrasp batch report`: every item's summaries in one table and figure.
#pragma once

#include <cstdint>
#include <filesystem>

namespace depthgrasp {

struct BatchReportOptions {
  std::filesystem::path manifest;  // the report is derived: it is always rewritten
};

// Merges every item's summaries into <output>/report/: report.csv (one row per
// recording; a step that did not complete is "missing" or "failed", never
// averaged in), report.png and summary.json. Returns the rows written.
int64_t WriteBatchReport(const BatchReportOptions& options);

}  // namespace depthgrasp

// The files one part of batch writes and another reads back: the failures
// table (run writes it, report reads it) and the summaries' JSON.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace depthgrasp {

// `s` as one CSV cell: quoted (RFC 4180) when it holds a comma, a quote or a line break.
std::string Csv(const std::string& s);
// Rows of a CSV file whose cells may be quoted (RFC 4180), as Csv() writes them.
std::vector<std::vector<std::string>> ReadQuotedCsv(const std::filesystem::path& path);
// The JSON file at `p`, or null if it is missing or not JSON.
nlohmann::json ReadJsonOr(const std::filesystem::path& p);

}  // namespace depthgrasp

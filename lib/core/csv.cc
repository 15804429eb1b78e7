#include "core/csv.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/files.h"

namespace depthgrasp {
namespace {
std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}
}  // namespace

CsvTable CsvTable::Read(const std::filesystem::path& path) {
  return Parse(ReadFileBytes(path), path.string());
}

CsvTable CsvTable::Parse(const std::string& text, const std::string& path) {
  CsvTable t;
  t.path_ = path;
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw DataError({path}, "empty CSV file (no header)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  t.header_ = Split(line);
  for (size_t i = 0; i < t.header_.size(); ++i) t.index_[t.header_[i]] = static_cast<int>(i);
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    auto cells = Split(line);
    if (cells.size() != t.header_.size())
      throw DataError({path}, "line " + std::to_string(line_no) + ": " +
                                  std::to_string(cells.size()) + " cells, the header has " +
                                  std::to_string(t.header_.size()));
    t.cells_.push_back(std::move(cells));
  }
  return t;
}

int CsvTable::Column(const std::string& column) const {
  const auto it = index_.find(column);
  if (it == index_.end()) throw DataError({path_}, "no column '" + column + "'");
  return it->second;
}

double CsvTable::Number(size_t row, int column) const {
  const std::string& s = cells_[row][static_cast<size_t>(column)];
  if (s.empty()) return NAN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0')
    throw DataError({path_}, "line " + std::to_string(row + 2) + ", column " +
                                 header_[static_cast<size_t>(column)] + ": '" + s +
                                 "' is not a number");
  return v;
}

double CsvTable::Finite(size_t row, int column) const {
  const double v = Number(row, column);
  if (!std::isfinite(v))
    throw DataError({path_}, "line " + std::to_string(row + 2) + ", column " +
                                 header_[static_cast<size_t>(column)] + ": '" +
                                 cells_[row][static_cast<size_t>(column)] +
                                 "': expected a finite number");
  return v;
}

int64_t CsvTable::Integer(size_t row, int column, int64_t lo, int64_t hi) const {
  const double v = Number(row, column);
  if (!(v >= static_cast<double>(lo) && v <= static_cast<double>(hi)) || v != std::floor(v))
    throw DataError({path_}, "line " + std::to_string(row + 2) + ", column " +
                                 header_[static_cast<size_t>(column)] + ": '" +
                                 cells_[row][static_cast<size_t>(column)] +
                                 "': expected a whole number from " + std::to_string(lo) + " to " +
                                 std::to_string(hi));
  return static_cast<int64_t>(v);
}

std::optional<cv::Vec3d> CsvTable::Point3(size_t row, const std::string& prefix) const {
  if (!Has(prefix + "_x") || !Has(prefix + "_y") || !Has(prefix + "_z")) return std::nullopt;
  const double x = Number(row, Column(prefix + "_x")), y = Number(row, Column(prefix + "_y")),
               z = Number(row, Column(prefix + "_z"));
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return std::nullopt;
  return cv::Vec3d(x, y, z);
}

}  // namespace depthgrasp

// Small CSV tables with a header row: numeric cells by column name, empty cells as NaN.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace depthgrasp {

// The largest frame number a table may hold (about 9500 years at 30 Hz).
inline constexpr int64_t kMaxFrame = int64_t(1) << 43;

class CsvTable {
 public:
  // Throws DataError naming the file and line for a missing file or a ragged row.
  static CsvTable Read(const std::filesystem::path& path);
  // The same from text in memory; `path` names it in errors.
  static CsvTable Parse(const std::string& text, const std::string& path);
  const std::vector<std::string>& header() const { return header_; }
  size_t rows() const { return cells_.size(); }
  bool Has(const std::string& column) const { return index_.count(column) > 0; }
  // Throws DataError if the column is absent.
  int Column(const std::string& column) const;
  // NaN for an empty cell; DataError for text that is not a number.
  double Number(size_t row, int column) const;
  // A finite number; DataError naming the line and column otherwise, an empty cell included.
  double Finite(size_t row, int column) const;
  // A whole number in [lo, hi] (frame numbers, device clock ticks); DataError
  // naming the line and column otherwise, an empty cell included.
  int64_t Integer(size_t row, int column, int64_t lo, int64_t hi) const;
  const std::string& Text(size_t row, int column) const {
    return cells_[row][static_cast<size_t>(column)];
  }
  // The point in columns <prefix>_x, _y, _z; nothing if a column is absent or a cell empty.
  std::optional<cv::Vec3d> Point3(size_t row, const std::string& prefix) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::map<std::string, int> index_;
  std::vector<std::vector<std::string>> cells_;
};

}  // namespace depthgrasp

#include "core/output.h"

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <fstream>

#include "core/error.h"
#include "core/version.h"

namespace fs = std::filesystem;

namespace depthgrasp {

void CheckOutputFree(const fs::path& path, bool overwrite) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  const bool non_empty = fs::is_directory(path, ec) ? !fs::is_empty(path, ec) : true;
  if (non_empty && !overwrite)
    throw UsageError(path.string() + ": already holds results; pass --overwrite to replace them");
}

StagedOutputDir::StagedOutputDir(fs::path final_dir, bool overwrite)
    : final_(std::move(final_dir)), overwrite_(overwrite) {
  if (final_.empty()) throw UsageError("output folder: empty path");
  CheckOutputFree(final_, overwrite_);
  fs::path parent = fs::absolute(final_).parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw IoError(parent.string() + ": cannot create output parent folder: " + ec.message());
  staging_ = parent / ("." + final_.filename().string() + ".partial-" + std::to_string(getpid()));
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw IoError(staging_.string() + ": cannot create folder: " + ec.message());
}

StagedOutputDir::~StagedOutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagedOutputDir::Commit() {
  std::error_code ec;
  if (fs::exists(final_, ec)) {
    CheckOutputFree(final_, overwrite_);
    fs::remove_all(final_, ec);
    if (ec) throw IoError(final_.string() + ": cannot replace: " + ec.message());
  }
  fs::rename(staging_, final_, ec);
  if (ec) throw IoError(final_.string() + ": cannot move results into place: " + ec.message());
  committed_ = true;
}

StagedFiles::StagedFiles(std::vector<fs::path> finals, bool overwrite)
    : finals_(std::move(finals)), overwrite_(overwrite) {
  for (const fs::path& f : finals_) {
    CheckOutputFree(f, overwrite_);
    const fs::path parent = fs::absolute(f).parent_path();
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw IoError(parent.string() + ": cannot create output folder: " + ec.message());
    staged_.push_back(parent /
                      ("." + f.filename().string() + ".partial-" + std::to_string(getpid())));
  }
}

StagedFiles::~StagedFiles() {
  if (committed_) return;
  std::error_code ec;
  for (const fs::path& s : staged_) fs::remove(s, ec);
}

void StagedFiles::Commit() {
  for (size_t k = 0; k < finals_.size(); ++k) {
    std::error_code ec;
    if (!fs::exists(staged_[k], ec)) throw IoError(finals_[k].string() + ": was not written");
    fs::rename(staged_[k], finals_[k], ec);
    if (ec)
      throw IoError(finals_[k].string() + ": cannot move the result into place: " + ec.message());
  }
  committed_ = true;
}

void WriteFileAtomic(const fs::path& path, const std::string& text) {
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(tmp.string() + ": cannot open for writing");
    out << text;
    out.flush();
    if (!out) throw IoError(tmp.string() + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError(path.string() + ": cannot rename into place: " + ec.message());
}

void WriteJsonAtomic(const fs::path& path, const nlohmann::json& value) {
  WriteFileAtomic(path, value.dump(2) + "\n");
}

nlohmann::json OptionalJson(const std::string& value) {
  return value.empty() ? nlohmann::json(nullptr) : nlohmann::json(value);
}

nlohmann::json SummaryHeader(const std::string& command, nlohmann::json options, bool timestamped) {
  nlohmann::json j = {{"tool", "depthgrasp " + command}, {"version", kVersion}};
  if (timestamped) j["created"] = IsoTimestampUtc();
  j["options"] = std::move(options);
  return j;
}

std::string IsoTimestampUtc() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace depthgrasp

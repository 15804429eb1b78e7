#include "core/output.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

#include <chrono>
#include <ctime>
#include <fstream>

#include "core/error.h"
#include "core/version.h"

namespace fs = std::filesystem;

namespace depthgrasp {

namespace {

std::string HostName() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "localhost";
  std::string h = host;
  for (char& c : h)
    if (c == '/' || c == '.') c = '_';
  return h;
}

// The staging name of `final`'s output for this process: ".NAME.partial-PID.HOST",
// so that a folder shared between cluster nodes tells whose process left it.
fs::path StagingName(const fs::path& parent, const fs::path& final_path) {
  return parent / ("." + final_path.filename().string() + ".partial-" + std::to_string(getpid()) +
                   "." + HostName());
}

// The PID of a staging folder of this host beside `final`, or -1 for any other name.
long PartialPid(const fs::path& entry, const std::string& prefix) {
  const std::string name = entry.filename().string();
  const std::string suffix = "." + HostName();
  if (name.rfind(prefix, 0) != 0 || name.size() <= prefix.size() + suffix.size() ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
    return -1;
  long pid = 0;
  for (size_t i = prefix.size(); i < name.size() - suffix.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || pid > (1L << 30)) return -1;
    pid = pid * 10 + (name[i] - '0');
  }
  return pid;
}

}  // namespace

std::vector<fs::path> RemoveStalePartials(const fs::path& final_path) {
  std::vector<fs::path> removed;
  const fs::path abs = fs::absolute(final_path);
  const std::string prefix = "." + abs.filename().string() + ".partial-";
  std::error_code ec;
  for (fs::directory_iterator it(abs.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const long pid = PartialPid(it->path(), prefix);
    if (pid <= 0 || pid == static_cast<long>(getpid())) continue;
    // kill(pid, 0) fails with ESRCH when no such process exists on this host.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    fs::remove_all(it->path(), rm);
    if (!rm) removed.push_back(it->path());
  }
  for (const fs::path& p : removed)
    std::fprintf(stderr, "depthgrasp: removed %s, left by process %ld, which no longer runs\n",
                 p.string().c_str(), PartialPid(p, prefix));
  return removed;
}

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
  RemoveStalePartials(final_);
  staging_ = StagingName(parent, final_);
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
    RemoveStalePartials(f);
    staged_.push_back(StagingName(parent, f));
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

CommandOutput::CommandOutput(std::string command, nlohmann::json options, fs::path output,
                             bool overwrite, Summary summary)
    : command_(std::move(command)),
      options_(std::move(options)),
      output_(std::move(output)),
      overwrite_(overwrite),
      summary_(std::move(summary)) {
  CheckOutputFree(output_, overwrite_);
}

const fs::path& CommandOutput::dir() {
  if (!staged_) staged_.emplace(output_, overwrite_);
  return staged_->staging();
}

double CommandOutput::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void CommandOutput::Commit(const nlohmann::json& sections) {
  nlohmann::json j = SummaryHeader(command_, options_, summary_.timestamped);
  if (!sections.is_null()) j.update(sections);  // {} is null: no sections
  WriteJsonAtomic(dir() / summary_.file, j);
  staged_->Commit();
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

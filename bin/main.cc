// depthgrasp: one binary, many subcommands. Exit codes: 0 success, 1 bad input
// or failure, 2 bad usage, 130 interrupted.

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

#include "commands/command.h"
#include "commands/flags.h"
#include "core/error.h"
#include "core/files.h"
#include "core/interrupt.h"
#include "core/version.h"

namespace {

// Levenshtein distance, for "did you mean".
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// CLI11's message in one line: its own errors may span lines.
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

// An option check names a library field ("background.frames = -3: must be >= 0");
// the user typed a flag. The field's flag is the registered one (commands::FlagForKey),
// else the subcommand's option spelt like the field's last parts.
std::string InTheUsersWords(const std::string& message, const CLI::App* sub) {
  static const std::regex kField(R"(^([a-z][a-z0-9_]*(?:\.[a-z][a-z0-9_]*)*) = (.*)$)");
  std::smatch m;
  if (!sub || !std::regex_match(message, m, kField)) return message;
  const std::string key = m[1];
  std::string flag = depthgrasp::commands::FlagForKey(key);
  if (flag.empty() || sub->get_option_no_throw(flag) == nullptr) {
    flag.clear();
    // "tracking.segment.far_m" -> --far-m, then --segment-far-m.
    std::vector<std::string> parts;
    for (size_t start = 0;;) {
      const size_t dot = key.find('.', start);
      parts.push_back(key.substr(start, dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    std::string name;
    for (size_t k = parts.size(); k-- > 1 && flag.empty();) {
      name = parts[k] + (name.empty() ? "" : "_" + name);
      std::string dashed = "--" + name;
      std::replace(dashed.begin(), dashed.end(), '_', '-');
      if (sub->get_option_no_throw(dashed) != nullptr) flag = dashed;
    }
  }
  return flag.empty() ? message : flag + " " + m[2].str();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace depthgrasp;
  KeepFrameBuffersInHeap();
  CLI::App app{
      "depthgrasp: Kinect v1 depth recordings to calibrated clouds, hand tracks and grasp forces"};
  app.set_version_flag("--version", std::string("depthgrasp ") + kVersion);
  app.require_subcommand(1);
  std::function<int()> action;
  const std::vector<commands::Command>& all = commands::Commands();
  for (const commands::Command& c : all) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    auto run = c.setup(sub);
    sub->callback([&action, run] { action = run; });
  }
  auto usage_error = [](const std::string& message) {
    std::fprintf(stderr, "depthgrasp: error: %s\n", OneLine(message).c_str());
    return 2;
  };
  // A first word that is no command and no flag: say which command was meant.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string word = argv[1];
    std::string best;
    size_t best_d = 0;
    for (const commands::Command& c : all) {
      if (c.name == word) {
        best.clear();
        best_d = 0;
        break;
      }
      const size_t d = EditDistance(word, c.name);
      if (best.empty() || d < best_d) best = c.name, best_d = d;
    }
    if (!best.empty()) {
      std::string names;
      for (const commands::Command& c : all) names += (names.empty() ? "" : ", ") + c.name;
      return usage_error("unknown command '" + word + "'" +
                         (best_d <= std::max<size_t>(2, word.size() / 3)
                              ? "; did you mean '" + best + "'?"
                              : "; the commands are " + names));
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, the prefix, exit 2; which command's --help to read.
    const CLI::App* sub = nullptr;
    for (const CLI::App* s : app.get_subcommands()) sub = s;
    const std::string help =
        sub ? "depthgrasp " + sub->get_name() + " --help" : "depthgrasp --help";
    std::string what = e.what();
    if (what == "A subcommand is required") what = "a command is required";
    return usage_error(what + " (see " + help + ")");
  }
  const CLI::App* active = nullptr;
  for (const CLI::App* s : app.get_subcommands()) active = s;
  InstallInterruptHandlers();
  try {
    return action ? action() : 2;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "depthgrasp: interrupted; %s\n",
                 e.kept().empty() ? "no partial output was kept" : e.kept().c_str());
    return 130;
  } catch (const UsageError& e) {
    return usage_error(InTheUsersWords(e.what(), active));
  } catch (const DataError& e) {
    std::fprintf(stderr, "depthgrasp: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "depthgrasp: error: %s\n", e.what());
    return 1;
  }
}

#include "core/plugin.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"

namespace depthgrasp {

const void* LoadPlugin(const PluginSpec& spec, const void* (*call)(void* entry)) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv(spec.env)) candidates.emplace_back(env);
  if (const std::filesystem::path dir = ProgramDir(); !dir.empty()) {
    candidates.push_back((dir / spec.file).string());
    candidates.push_back((dir.parent_path() / "lib" / spec.file).string());
  }
  if (spec.build_path) candidates.emplace_back(spec.build_path);
  candidates.emplace_back(spec.file);
  std::string tried;
  for (const std::string& path : candidates) {
    if (path.find('/') != std::string::npos && !std::filesystem::exists(path)) continue;
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      tried += (tried.empty() ? "" : "; ") + std::string(dlerror());
      continue;
    }
    void* entry = dlsym(handle, spec.entry);
    const void* api = entry ? call(entry) : nullptr;
    if (api && *static_cast<const int*>(api) == spec.version) return api;
    tried += (tried.empty() ? "" : "; ") + path + ": not a depthgrasp plugin of this version";
  }
  throw IoError(std::string(spec.file) + " (" + spec.what + ") could not be loaded: " +
                (tried.empty() ? "not found beside the program or in the build tree" : tried));
}

}  // namespace depthgrasp

// The project's plugins: shared modules built beside the depthgrasp program and
// loaded on first use, so that the libraries behind them (OpenCV's image and
// video codecs and windows; PCL with VTK for ASCII clouds) cost a command
// nothing until it needs them.
#pragma once

namespace depthgrasp {

struct PluginSpec {
  const char* file;        // e.g. "libdepthgrasp_media.so"
  const char* env;         // an environment variable that may name the file's path
  const char* entry;       // the exported function that returns the plugin's Api
  int version;             // the Api's first member: an int that must equal this
  const char* build_path;  // where the build tree put the plugin, or nullptr
  const char* what;        // what the plugin does, for the error message
};

// The plugin's Api, looked for at $env, beside the running program, in ../lib
// of the program, at build_path, then on the loader's own search path. `call`
// calls the entry found (dlsym's address) through its own type and returns its
// Api. Throws IoError naming what it tried.
const void* LoadPlugin(const PluginSpec& spec, const void* (*call)(void* entry));

// LoadPlugin for an entry `const Api* entry()`.
template <typename Api>
const Api* LoadPluginApi(const PluginSpec& spec) {
  return static_cast<const Api*>(LoadPlugin(spec, [](void* entry) -> const void* {
    return reinterpret_cast<const Api* (*)()>(entry)();
  }));
}

}  // namespace depthgrasp

#include "app/common/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "core/environment.h"

#ifndef REGIONTRACK_MODULE_DIR_FROM_BIN
#define REGIONTRACK_MODULE_DIR_FROM_BIN "../lib/regiontrack"
#endif

namespace rt {
namespace {

namespace fs = std::filesystem;

/// Where `file` is looked for, in order.
std::vector<fs::path> Candidates(const std::string& file) {
  std::optional<std::string> dir;
  try {
    dir = EnvDirectory("REGIONTRACK_MODULE_DIR");
  } catch (const EnvironmentError& e) {
    throw ModuleError(e.what());  // an installation problem, as a missing module
  }
  if (dir) return {fs::path(*dir) / file};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path bin = exe.parent_path();
  return {bin / file, (bin / REGIONTRACK_MODULE_DIR_FROM_BIN / file).lexically_normal()};
}

std::string Joined(const std::vector<fs::path>& paths) {
  std::string text;
  for (const fs::path& p : paths) text += (text.empty() ? "" : ", ") + p.string();
  return text.empty() ? "nowhere (/proc/self/exe is unreadable)" : text;
}

}  // namespace

void* LoadModuleSymbol(const std::string& file, const char* symbol, bool global,
                       const std::string& what) {
  static std::mutex mutex;  // one dlopen/dlerror pair at a time
  const std::lock_guard<std::mutex> lock(mutex);
  const std::vector<fs::path> candidates = Candidates(file);
  for (const fs::path& path : candidates) {
    std::error_code ec;
    if (!fs::exists(path, ec)) continue;
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL));
    if (!handle) {
      const char* error = ::dlerror();
      throw ModuleError("cannot load " + what + " (" + path.string() +
                        "): " + (error ? error : "dlopen failed"));
    }
    void* factory = ::dlsym(handle, symbol);
    if (!factory)
      throw ModuleError("cannot load " + what + ": " + path.string() + " has no " + symbol);
    return factory;
  }
  throw ModuleError("cannot load " + what + ": module " + file + " not found (looked for " +
                    Joined(candidates) + "; REGIONTRACK_MODULE_DIR names its directory)");
}

}  // namespace rt

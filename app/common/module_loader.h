#pragma once
/// Optional parts of the binary that are loaded only when used (dlopen): the OSMesa renderer
/// (`run --frames/--video`, app/output/frame_renderer.h) and the MPI cluster (`batch` under
/// mpirun, app/study/cluster.h). Linking them would make every process pay their start-up:
/// libOSMesa pulls in libLLVM (about 0.07 s before main() on this machine) and Open MPI its own
/// libraries (docs/performance.md).
///
/// A module is a CMake MODULE library exporting one extern "C" factory. It is looked for
///   1. only in $REGIONTRACK_MODULE_DIR, when that is set (tests, programs linking the
///      installed libraries); set, it must name an existing directory (else ModuleError);
///   2. otherwise next to the executable (the build tree: build/app/), then in the install
///      prefix's module directory relative to the executable (bin/../lib/regiontrack).
#include <stdexcept>
#include <string>

namespace rt {

/// A module that cannot be found or loaded, or lacks its factory: the message names the file
/// and where it was looked for. The command line exits with status 2.
class ModuleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The factory `symbol` of module `file` (e.g. "regiontrack_osmesa.so"), loaded once and never
/// unloaded. `global`: RTLD_GLOBAL (libraries that dlopen plugins of their own, like Open MPI).
/// `what` names the module in messages ("the OSMesa renderer"). Throws ModuleError.
void* LoadModuleSymbol(const std::string& file, const char* symbol, bool global,
                       const std::string& what);

}  // namespace rt

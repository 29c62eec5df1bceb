#pragma once
/// Scene loader: YAML text (plus command-line overrides) -> a validated, fully resolved Scene.
///
/// Parsing is strict (an unknown key, a wrong type, a missing required key or an out-of-range
/// value is an error) and every error names where it happened: the file, the 1-based line and
/// column of the offending YAML node, the dotted key path and the broken rule. The schema, with
/// units and defaults, is documented in docs/reference/scenes.md.
#include <stdexcept>
#include <string>
#include <vector>

#include "core/validation_error.h"
#include "scenes/scene.h"

namespace rt {

/// Bad scene input. what() reads "file:line:column: key.path: rule"; a part that is unknown
/// (line 0, column 0, empty key path) is left out, e.g. "--set controller.kg=1: controller.kg:
/// unknown key (did you mean k_g?)" for an override. what() is printable UTF-8: the input bytes
/// it quotes are escaped (EscapeForMessage, scenes/message_text.h); the fields keep them as given.
class SceneError : public std::runtime_error {
 public:
  SceneError(std::string file, int line, int column, std::string key_path, std::string rule);
  std::string file;      ///< scene file, source name, or "--set key=value" of an override
  int line = 0;          ///< 1-based, 0 if unknown
  int column = 0;        ///< 1-based, 0 if unknown
  std::string key_path;  ///< dotted path, list entries by index ("region.rows.0.semi_axes")
  std::string rule;      ///< what is wrong, in words
};

/// Loads a scene file. `overrides` are "key.path=value" with value parsed as YAML, applied in
/// order on top of the file before it is compiled. Throws SceneError.
Scene LoadSceneFile(const std::string& path, const std::vector<std::string>& overrides = {});

/// Loads a scene from YAML text; `source_name` stands in for the file name in errors and in
/// Scene::source. Throws SceneError.
Scene LoadSceneString(const std::string& yaml_text, const std::string& source_name,
                      const std::vector<std::string>& overrides = {});

/// Largest scene or study file the loaders read (bytes): a listed 1e6-robot scene is ~100 MB.
constexpr size_t kMaxInputFileBytes = size_t{256} << 20;

/// Reads a whole input file of at most kMaxInputFileBytes into `text`. Returns "" on success,
/// else what went wrong ("cannot open ...", "... larger than ..."), with `what` naming the file's
/// role ("scene file"). Reads no further than the limit (a device such as /dev/zero included).
std::string ReadInputFile(const std::string& path, const std::string& what, std::string& text);

/// Memory a scene or study may be estimated to need (bytes): the machine's physical memory, or
/// the environment variable REGIONTRACK_MEMORY_LIMIT (bytes) when set (tests, fuzzing, a
/// shared machine); any other value than a finite number > 0 throws EnvironmentError
/// (core/environment.h). Physical, not available, memory: the same input is accepted on every
/// load.
double MemoryBudgetBytes();

/// The scene key path a core ValidationError is about, from its structured fields only (the
/// message text plays no part): `row_owner` maps core region rows to scene rows (an annulus is
/// two core rows) and `row_axes_key` names each core row's semi-axes key ("semi_axes", or
/// "outer" / "inner" of an annulus). Exposed for its test.
std::string SceneKeyOf(const ValidationError& e, const std::vector<int>& row_owner,
                       const std::vector<std::string>& row_axes_key);

}  // namespace rt

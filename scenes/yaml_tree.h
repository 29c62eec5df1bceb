#pragma once
/// A plain YAML document tree with source locations: the only interface between yaml-cpp
/// (hidden in yaml_tree.cpp, the one file that includes it) and the scene loader.
///
/// Why a tree of our own rather than YAML::Node: overrides graft nodes that come from the
/// command line into the file's tree, and every node must keep its own origin (file and line,
/// or the override text) for error messages; the loader also builds the resolved scene as a
/// tree and hands it back here to be emitted.
#include <cstddef>
#include <string>
#include <vector>

namespace rt::yaml {

/// Where a node came from. line and column are 1-based, 0 when unknown (override values).
struct Location {
  std::string source;
  int line = 0;
  int column = 0;
};

struct Entry;

/// One YAML node: null, scalar, sequence or map (map entries in document order).
struct Node {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  std::string scalar;          ///< kScalar: the text
  bool plain = true;           ///< kScalar: false when quoted or tagged !!str (always a string)
  bool flow = false;           ///< emitting only: flow style ([a, b] / {k: v})
  std::vector<Node> items;     ///< kSequence
  std::vector<Entry> entries;  ///< kMap
  Location where;

  static Node Null();
  static Node Scalar(std::string text, bool plain_scalar = true);
  static Node Sequence(bool flow_style = false);
  static Node Map(bool flow_style = false);

  /// Map entry with this key, nullptr if absent (first one when duplicated).
  const Node* Find(const std::string& key) const;
  Node* Find(const std::string& key);
  /// Appends a map entry and returns its value.
  Node& Add(const std::string& key, Node value);
};

struct Entry {
  std::string key;
  Location key_where;
  Node value;
};

/// Deepest nesting of lists and maps Parse accepts (a scene needs about 8).
constexpr int kMaxDepth = 64;
/// Most nodes that anchors and aliases may copy in one text (a scene needs a handful).
constexpr size_t kMaxAliasNodes = 100'000;

/// Parses the one document of `text` (none: a null node). Throws SceneError
/// (scenes/scene_loader.h) on a syntax error, on text that is not valid UTF-8, on a second
/// document, on nesting deeper than kMaxDepth, on a recursive alias or aliases that expand
/// beyond kMaxAliasNodes nodes, on a non-scalar map key and on an unsupported tag. Time and
/// memory are linear in the text's size; no input makes it recurse deeper than kMaxDepth.
Node Parse(const std::string& text, const std::string& source);

/// Block-style YAML of a tree, `comments` as leading "# ..." lines.
std::string Emit(const Node& root, const std::vector<std::string>& comments);

}  // namespace rt::yaml

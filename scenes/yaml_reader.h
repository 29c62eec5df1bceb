#pragma once
/// Strict, typed reading of a yaml::Node tree, and the few builders the resolved scene needs.
///
/// Every reader takes a Ref (a node and its dotted key path) and throws SceneError at the
/// node's location when the node has the wrong type or breaks a rule. Numbers are parsed here
/// (std::from_chars), not by yaml-cpp, so that "1.5" and the shortest round-trip text that
/// FormatNumber writes map to the same bits on every platform.
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "core/types.h"
#include "scenes/yaml_tree.h"

namespace rt::yaml {

/// "path.key" ("key" at the root).
std::string ChildPath(const std::string& path, const std::string& key);
/// "path.index".
std::string ChildPath(const std::string& path, size_t index);

/// Throws SceneError at `where`.
[[noreturn]] void Fail(const Location& where, const std::string& path, const std::string& rule);

/// A node and its key path.
struct Ref {
  const Node* node = nullptr;
  std::string path;

  [[noreturn]] void Fail(const std::string& rule) const;
  bool IsNull() const { return node->kind == Node::Kind::kNull; }
  bool IsScalar() const { return node->kind == Node::Kind::kScalar; }
  bool IsSequence() const { return node->kind == Node::Kind::kSequence; }
  bool IsMap() const { return node->kind == Node::Kind::kMap; }
};

/// A short description of a node for type errors ("a list", "the string 'abc'").
std::string Describe(const Node& node);

/// " (did you mean x?)" for the candidate closest to `word`, or "" when none is close.
std::string Suggestion(const std::string& word, const std::vector<std::string>& candidates);

/// A finite number (a plain scalar).
double ReadNumber(const Ref& ref);
/// A number > 0.
double ReadPositive(const Ref& ref);
/// A number >= 0.
double ReadNonNegative(const Ref& ref);
/// An integer in [lo, hi] (a plain scalar without fraction or exponent).
int64_t ReadInteger(const Ref& ref, int64_t lo, int64_t hi);
/// An unsigned 64-bit integer.
uint64_t ReadUnsigned(const Ref& ref);
/// true / false (also True, TRUE, False, FALSE).
bool ReadBool(const Ref& ref);
/// Any scalar, as text.
std::string ReadString(const Ref& ref);
/// A scene or study name: a plain file name (it names the output directory), so not empty,
/// not "." or "..", at most 255 bytes, without '/', '\\', NUL or other control characters.
std::string ReadName(const Ref& ref);
/// "" when `name` is such a plain file name, else the rule it breaks.
std::string NameProblem(const std::string& name);
/// One of `choices`; the error lists them and suggests the closest.
std::string ReadChoice(const Ref& ref, const std::vector<std::string>& choices);
/// The entries of a list with at least `min_size` entries.
std::vector<Ref> ReadList(const Ref& ref, size_t min_size = 0);
/// A list of finite numbers.
std::vector<double> ReadNumberList(const Ref& ref, size_t min_size = 0);
/// A vector with exactly `dim` entries; z is `fill_z` in 2D.
Vec3 ReadVector(const Ref& ref, int dim, double fill_z = 0.0);

/// A bound on the magnitude of a number: |x| <= limit.
struct NumberBound {
  double limit = 0.0;
  std::string limit_text;  ///< the limit as the documentation writes it ("1e6")
  std::string unit;        ///< "m", "m/s", "" when dimensionless
  std::string quantity;    ///< what the bound is for ("lengths and coordinates")
};

/// The bound of the number found under this chain of map keys (list indices left out), or
/// nullopt when the number has none (an integer with its own range, a name).
using NumberBoundOf = std::function<std::optional<NumberBound>(const std::vector<std::string>&)>;

/// Checks every plain scalar of the tree that is a finite number against its bound and throws
/// SceneError at the first one beyond it ("must be within ±1e6 m (...), got ..."). Scalars that
/// are not numbers, or not finite, are left to the typed readers and their messages.
void CheckNumberBounds(const Ref& root, const NumberBoundOf& bound_of);

/// A map with a fixed set of allowed keys. The constructor rejects a non-map, duplicate keys
/// and unknown keys (suggesting the closest allowed key).
class MapReader {
 public:
  MapReader(const Ref& ref, std::vector<std::string> allowed);

  const Ref& self() const { return ref_; }
  bool Has(const std::string& key) const;
  /// The value of an optional key.
  std::optional<Ref> Get(const std::string& key) const;
  /// The value of a required key; a missing key is an error at the map's location.
  Ref Require(const std::string& key) const;

  double Number(const std::string& key, double fallback) const;
  double Positive(const std::string& key, double fallback) const;
  double NonNegative(const std::string& key, double fallback) const;
  bool Bool(const std::string& key, bool fallback) const;

 private:
  void CheckAllowed(const std::string& key) const;
  Ref ref_;
  std::vector<std::string> allowed_;
};

/// Checks that a map's keys are among `allowed` (used before the full key set is known).
void CheckKeys(const Ref& ref, const std::vector<std::string>& allowed);

// builders for the resolved scene

/// Shortest text that parses back to exactly `value` ("0.1", "1.0e-05", "-0").
std::string FormatNumber(double value);
Node NumberNode(double value);
Node IntegerNode(int64_t value);
Node UnsignedNode(uint64_t value);
Node BoolNode(bool value);
/// A plain word (enum values: "grid", "proposed").
Node WordNode(const std::string& word);
/// A double-quoted string (names: always read back as a string).
Node StringNode(const std::string& text);
/// A list of numbers, flow style.
Node NumberListNode(const std::vector<double>& values, bool flow = true);
/// The first `dim` entries of v, flow style.
Node VectorNode(const Vec3& v, int dim);

}  // namespace rt::yaml

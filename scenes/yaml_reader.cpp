#include "scenes/yaml_reader.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <system_error>
#include <utility>

#include "scenes/scene_loader.h"

namespace rt::yaml {
namespace {

/// Parses a plain scalar as a double; "inf"/"nan" words count (they are rejected as not
/// finite by the caller, with a clearer message than "not a number").
std::optional<double> ParseDouble(const std::string& text) {
  std::string s = text;
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf")
    return std::numeric_limits<double>::infinity();
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") return -std::numeric_limits<double>::infinity();
  if (s == ".nan" || s == ".NaN" || s == ".NAN") return std::numeric_limits<double>::quiet_NaN();
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  if (s.empty() || s[0] == '+') return std::nullopt;
  double value = 0.0;
  const char* end = s.data() + s.size();
  const auto result = std::from_chars(s.data(), end, value, std::chars_format::general);
  if (result.ec == std::errc::result_out_of_range && result.ptr == end)
    return std::numeric_limits<double>::infinity();
  if (result.ec != std::errc() || result.ptr != end) return std::nullopt;
  return value;
}

/// Parses a plain scalar as a decimal integer (optional sign).
template <typename Int>
std::optional<Int> ParseInt(const std::string& text, bool* out_of_range) {
  std::string s = text;
  if (!s.empty() && s[0] == '+') s.erase(0, 1);
  if (s.empty() || s[0] == '+') return std::nullopt;
  Int value = 0;
  const char* end = s.data() + s.size();
  const auto result = std::from_chars(s.data(), end, value, 10);
  if (result.ec == std::errc::result_out_of_range && result.ptr == end) {
    *out_of_range = true;
    return std::nullopt;
  }
  if (result.ec != std::errc() || result.ptr != end) return std::nullopt;
  return value;
}

bool IsPlainScalar(const Ref& ref) { return ref.IsScalar() && ref.node->plain; }

std::string Lower(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// Levenshtein distance, case-insensitive.
size_t EditDistance(const std::string& a_in, const std::string& b_in) {
  const std::string a = Lower(a_in), b = Lower(b_in);
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string JoinWords(const std::vector<std::string>& words) {
  std::string out;
  for (size_t i = 0; i < words.size(); ++i) out += (i ? ", " : "") + words[i];
  return out;
}

}  // namespace

std::string ChildPath(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string ChildPath(const std::string& path, size_t index) {
  return ChildPath(path, std::to_string(index));
}

void Fail(const Location& where, const std::string& path, const std::string& rule) {
  throw SceneError(where.source, where.line, where.column, path, rule);
}

void Ref::Fail(const std::string& rule) const { yaml::Fail(node->where, path, rule); }

std::string Describe(const Node& node) {
  switch (node.kind) {
    case Node::Kind::kNull:
      return "nothing (null)";
    case Node::Kind::kSequence:
      return "a list";
    case Node::Kind::kMap:
      return "a map";
    case Node::Kind::kScalar:
      if (node.plain && ParseDouble(node.scalar)) return "the number " + node.scalar;
      return "the string '" + node.scalar + "'";
  }
  return "?";
}

std::string Suggestion(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string* best = nullptr;
  size_t best_distance = std::numeric_limits<size_t>::max();
  for (const std::string& c : candidates) {
    const size_t d = EditDistance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = &c;
    }
  }
  const size_t limit = std::max<size_t>(1, word.size() / 3);
  if (best && best_distance <= limit) return " (did you mean " + *best + "?)";
  // a prefix ("frequency" for "frequency_hz") is close too
  const std::string lower = Lower(word);
  if (lower.size() >= 3)
    for (const std::string& c : candidates) {
      const std::string lc = Lower(c);
      if (lc.rfind(lower, 0) == 0 || lower.rfind(lc, 0) == 0) return " (did you mean " + c + "?)";
    }
  return "";
}

double ReadNumber(const Ref& ref) {
  const std::optional<double> value =
      IsPlainScalar(ref) ? ParseDouble(ref.node->scalar) : std::nullopt;
  if (!value) ref.Fail("expected a number, got " + Describe(*ref.node));
  if (!std::isfinite(*value)) ref.Fail("must be a finite number, got " + ref.node->scalar);
  return *value;
}

double ReadPositive(const Ref& ref) {
  const double value = ReadNumber(ref);
  if (!(value > 0.0)) ref.Fail("must be > 0, got " + FormatNumber(value));
  return value;
}

double ReadNonNegative(const Ref& ref) {
  const double value = ReadNumber(ref);
  if (!(value >= 0.0)) ref.Fail("must be >= 0, got " + FormatNumber(value));
  return value;
}

int64_t ReadInteger(const Ref& ref, int64_t lo, int64_t hi) {
  bool out_of_range = false;
  const std::optional<int64_t> parsed =
      IsPlainScalar(ref) ? ParseInt<int64_t>(ref.node->scalar, &out_of_range) : std::nullopt;
  auto range = [&] {
    // appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on "[" + std::to_string()
    std::string text = "[";
    text += std::to_string(lo);
    text += ", ";
    text += std::to_string(hi);
    text += "]";
    return text;
  };
  if (out_of_range) ref.Fail("must be an integer in " + range() + ", got " + ref.node->scalar);
  if (!parsed.has_value()) ref.Fail("expected an integer, got " + Describe(*ref.node));
  const int64_t value = parsed.value_or(0);
  if (value < lo || value > hi)
    ref.Fail("must be an integer in " + range() + ", got " + ref.node->scalar);
  return value;
}

uint64_t ReadUnsigned(const Ref& ref) {
  bool out_of_range = false;
  const bool negative = IsPlainScalar(ref) && !ref.node->scalar.empty() &&
                        ref.node->scalar[0] == '-' && ParseDouble(ref.node->scalar);
  const std::optional<uint64_t> value =
      IsPlainScalar(ref) ? ParseInt<uint64_t>(ref.node->scalar, &out_of_range) : std::nullopt;
  if (negative || out_of_range)
    ref.Fail("must be an integer in [0, 2^64 - 1], got " + ref.node->scalar);
  if (!value) ref.Fail("expected an unsigned integer, got " + Describe(*ref.node));
  return *value;
}

bool ReadBool(const Ref& ref) {
  if (IsPlainScalar(ref)) {
    const std::string& s = ref.node->scalar;
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  ref.Fail("expected true or false, got " + Describe(*ref.node));
}

std::string ReadString(const Ref& ref) {
  if (!ref.IsScalar()) ref.Fail("expected a string, got " + Describe(*ref.node));
  return ref.node->scalar;
}

std::string NameProblem(const std::string& name) {
  if (name.empty()) return "must not be empty";
  if (name == "." || name == "..") return "must be a plain file name, not '" + name + "'";
  if (name.size() > 255) return "must be at most 255 bytes long (a file name)";
  for (const char c : name) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '/' || c == '\\')
      return "must be a plain file name (it names the output directory): no '/' or '\\'";
    if (byte < 0x20 || byte == 0x7F)
      return "must be a plain file name: no NUL or other control characters (byte " +
             std::to_string(byte) + ")";
  }
  return "";
}

std::string ReadName(const Ref& ref) {
  const std::string name = ReadString(ref);
  const std::string problem = NameProblem(name);
  if (!problem.empty()) ref.Fail(problem);
  return name;
}

std::string ReadChoice(const Ref& ref, const std::vector<std::string>& choices) {
  if (!ref.IsScalar())
    ref.Fail("expected one of " + JoinWords(choices) + ", got " + Describe(*ref.node));
  const std::string& s = ref.node->scalar;
  if (std::find(choices.begin(), choices.end(), s) == choices.end())
    ref.Fail("must be one of " + JoinWords(choices) + ", not '" + s + "'" + Suggestion(s, choices));
  return s;
}

std::vector<Ref> ReadList(const Ref& ref, size_t min_size) {
  if (!ref.IsSequence()) ref.Fail("expected a list, got " + Describe(*ref.node));
  if (ref.node->items.size() < min_size)
    ref.Fail("needs at least " + std::to_string(min_size) +
             (min_size == 1 ? " entry" : " entries") + ", got " +
             std::to_string(ref.node->items.size()));
  std::vector<Ref> out;
  out.reserve(ref.node->items.size());
  for (size_t i = 0; i < ref.node->items.size(); ++i)
    out.push_back(Ref{&ref.node->items[i], ChildPath(ref.path, i)});
  return out;
}

std::vector<double> ReadNumberList(const Ref& ref, size_t min_size) {
  std::vector<double> out;
  for (const Ref& item : ReadList(ref, min_size)) out.push_back(ReadNumber(item));
  return out;
}

Vec3 ReadVector(const Ref& ref, int dim, double fill_z) {
  if (!ref.IsSequence())
    ref.Fail("expected a vector of " + std::to_string(dim) + " numbers, got " +
             Describe(*ref.node));
  const size_t n = ref.node->items.size();
  if (dim == 2 && n == 3) ref.Fail("a 2D scene has no z: expected 2 entries [x, y], got 3");
  if (n != static_cast<size_t>(dim))
    ref.Fail("expected " + std::to_string(dim) + " entries in a " + std::to_string(dim) +
             "D scene, got " + std::to_string(n));
  Vec3 v(0.0, 0.0, fill_z);
  const std::vector<Ref> items = ReadList(ref);
  for (int k = 0; k < dim; ++k) v[k] = ReadNumber(items[k]);
  return v;
}

void CheckKeys(const Ref& ref, const std::vector<std::string>& allowed) {
  if (!ref.IsMap()) ref.Fail("expected a map, got " + Describe(*ref.node));
  const std::vector<Entry>& entries = ref.node->entries;
  for (size_t a = 0; a < entries.size(); ++a) {
    const Entry& e = entries[a];
    const std::string path = ChildPath(ref.path, e.key);
    for (size_t b = 0; b < a; ++b)
      if (entries[b].key == e.key)
        Fail(e.key_where, path,
             "duplicate key" +
                 (entries[b].key_where.line > 0
                      ? " (first given at line " + std::to_string(entries[b].key_where.line) + ")"
                      : std::string()));
    if (std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
      const std::string hint = Suggestion(e.key, allowed);
      Fail(e.key_where, path,
           "unknown key" + (hint.empty() ? " (allowed here: " + JoinWords(allowed) + ")" : hint));
    }
  }
}

MapReader::MapReader(const Ref& ref, std::vector<std::string> allowed)
    : ref_(ref), allowed_(std::move(allowed)) {
  CheckKeys(ref_, allowed_);
}

void MapReader::CheckAllowed(const std::string& key) const {
  // a key the code reads but did not declare is a programming error
  if (std::find(allowed_.begin(), allowed_.end(), key) == allowed_.end()) std::abort();
}

bool MapReader::Has(const std::string& key) const {
  CheckAllowed(key);
  return ref_.node->Find(key) != nullptr;
}

std::optional<Ref> MapReader::Get(const std::string& key) const {
  CheckAllowed(key);
  const Node* value = ref_.node->Find(key);
  if (!value) return std::nullopt;
  return Ref{value, ChildPath(ref_.path, key)};
}

Ref MapReader::Require(const std::string& key) const {
  std::optional<Ref> value = Get(key);
  if (!value) Fail(ref_.node->where, ChildPath(ref_.path, key), "required key is missing");
  return *value;
}

double MapReader::Number(const std::string& key, double fallback) const {
  const std::optional<Ref> value = Get(key);
  return value ? ReadNumber(*value) : fallback;
}

double MapReader::Positive(const std::string& key, double fallback) const {
  const std::optional<Ref> value = Get(key);
  return value ? ReadPositive(*value) : fallback;
}

double MapReader::NonNegative(const std::string& key, double fallback) const {
  const std::optional<Ref> value = Get(key);
  return value ? ReadNonNegative(*value) : fallback;
}

bool MapReader::Bool(const std::string& key, bool fallback) const {
  const std::optional<Ref> value = Get(key);
  return value ? ReadBool(*value) : fallback;
}

namespace {

void CheckNumberBoundsUnder(const Ref& ref, std::vector<std::string>& keys,
                            const NumberBoundOf& bound_of) {
  switch (ref.node->kind) {
    case Node::Kind::kNull:
      return;
    case Node::Kind::kScalar: {
      if (!ref.node->plain) return;
      const std::optional<double> value = ParseDouble(ref.node->scalar);
      if (!value || !std::isfinite(*value)) return;
      const std::optional<NumberBound> bound = bound_of(keys);
      if (bound && !(std::abs(*value) <= bound->limit))
        ref.Fail("must be within \u00b1" + bound->limit_text +
                 (bound->unit.empty() ? "" : " " + bound->unit) + " (the bound on " +
                 bound->quantity + "), got " + ref.node->scalar);
      return;
    }
    case Node::Kind::kSequence:
      for (size_t i = 0; i < ref.node->items.size(); ++i)
        CheckNumberBoundsUnder(Ref{&ref.node->items[i], ChildPath(ref.path, i)}, keys, bound_of);
      return;
    case Node::Kind::kMap:
      for (const Entry& entry : ref.node->entries) {
        keys.push_back(entry.key);
        CheckNumberBoundsUnder(Ref{&entry.value, ChildPath(ref.path, entry.key)}, keys, bound_of);
        keys.pop_back();
      }
      return;
  }
}

}  // namespace

void CheckNumberBounds(const Ref& root, const NumberBoundOf& bound_of) {
  std::vector<std::string> keys;
  CheckNumberBoundsUnder(root, keys, bound_of);
}

std::string FormatNumber(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, result.ptr);
  // "1e-05" is a string to YAML 1.1 readers (PyYAML); "1.0e-05" is a float everywhere
  const size_t e = text.find('e');
  if (e != std::string::npos && text.find('.') == std::string::npos) text.insert(e, ".0");
  return text;
}

Node NumberNode(double value) { return Node::Scalar(FormatNumber(value)); }
Node IntegerNode(int64_t value) { return Node::Scalar(std::to_string(value)); }
Node UnsignedNode(uint64_t value) { return Node::Scalar(std::to_string(value)); }
Node BoolNode(bool value) { return Node::Scalar(value ? "true" : "false"); }
Node WordNode(const std::string& word) { return Node::Scalar(word); }
Node StringNode(const std::string& text) { return Node::Scalar(text, false); }

Node NumberListNode(const std::vector<double>& values, bool flow) {
  Node node = Node::Sequence(flow);
  for (double v : values) node.items.push_back(NumberNode(v));
  return node;
}

Node VectorNode(const Vec3& v, int dim) {
  Node node = Node::Sequence(true);
  for (int k = 0; k < dim; ++k) node.items.push_back(NumberNode(v[k]));
  return node;
}

}  // namespace rt::yaml

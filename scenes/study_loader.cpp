#include "scenes/study_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "scenes/scene_loader.h"
#include "scenes/yaml_reader.h"
#include "scenes/yaml_tree.h"

namespace rt {
namespace {

namespace fs = std::filesystem;
using yaml::ChildPath;
using yaml::Location;
using yaml::MapReader;
using yaml::Node;
using yaml::Ref;

constexpr int64_t kMaxRuns = 1'000'000'000;
// Memory of one run's record (one controller) until the outputs are written, in bytes: a fixed
// part, the summary's numbers (about 40 cells) and the parameter columns, 16 bytes a cell
// (the number and its place in the journal record), 8 bytes per per-robot draw.
constexpr int64_t kRecordBaseBytes = 512;
constexpr int64_t kSummaryCells = 40;
constexpr int64_t kBytesPerCell = 16;
/// Cells of a sweep (the product of its lists' lengths; so also the values of one swept key).
constexpr int64_t kMaxCells = 100'000;
/// Values of one choice distribution.
constexpr int64_t kMaxChoices = 100'000;
/// Entries (the value and, in a list or map, every entry inside it) of one value of `set`, of a
/// controller's `set`, of a sweep or of a choice: each is an override that every scene of the
/// study parses.
constexpr size_t kMaxValueEntries = 10'000;
/// A truncated normal is drawn by rejection: refuse intervals that would need too many tries.
constexpr double kMinTruncatedMass = 1.0e-3;

const std::vector<std::string> kDistributionWords = {
    "uniform",       "normal",       "log_normal",       "truncated_normal",       "choice",
    "scale_uniform", "scale_normal", "scale_log_normal", "scale_truncated_normal", "scale_choice"};

std::string Num(double value) { return yaml::FormatNumber(value); }

/// The entries of a value, counted up to just beyond `limit`.
size_t CountEntries(const Node& node, size_t limit) {
  size_t count = 1;
  for (const Node& item : node.items) {
    if (count > limit) return count;
    count += CountEntries(item, limit - count);
  }
  for (const yaml::Entry& entry : node.entries) {
    if (count > limit) return count;
    count += CountEntries(entry.value, limit - count);
  }
  return count;
}

/// Refuses a value of more than kMaxValueEntries entries, at the value.
void CheckValueSize(const Node& node, const std::string& path) {
  if (CountEntries(node, kMaxValueEntries) > kMaxValueEntries)
    yaml::Fail(node.where, path,
               "a value of more than " + std::to_string(kMaxValueEntries) +
                   " entries (its list entries counted): every scene of the study reads it as an "
                   "override");
}

uint64_t Fnv1a(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string Hex(uint64_t value) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(value));
  return hex;
}

void SetFlow(Node& node) {
  if (node.kind == Node::Kind::kSequence || node.kind == Node::Kind::kMap) node.flow = true;
  for (Node& item : node.items) SetFlow(item);
  for (yaml::Entry& entry : node.entries) SetFlow(entry.value);
}

/// A node as one line of YAML (flow style), the value of a "key=value" override.
std::string FlowText(const Node& node) {
  Node copy = node;
  SetFlow(copy);
  std::string text = yaml::Emit(copy, {});
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

/// The node at a dotted path (list entries by index), nullptr when absent.
const Node* FindPath(const Node& root, const std::string& path) {
  const Node* node = &root;
  size_t begin = 0;
  for (;;) {
    const size_t dot = path.find('.', begin);
    const std::string segment = path.substr(begin, dot - begin);
    const Node* next = nullptr;
    if (node->kind == Node::Kind::kMap) {
      next = node->Find(segment);
    } else if (node->kind == Node::Kind::kSequence && !segment.empty() && segment.size() < 10 &&
               std::all_of(segment.begin(), segment.end(),
                           [](char c) { return c >= '0' && c <= '9'; })) {
      const size_t index = std::stoul(segment);
      if (index < node->items.size()) next = &node->items[index];
    }
    if (!next) return nullptr;
    node = next;
    if (dot == std::string::npos) return node;
    begin = dot + 1;
  }
}

/// The numbers of a scalar or a list of scalars, nullopt when the node is anything else.
std::optional<std::vector<double>> NumbersOf(const Node& node, const std::string& path) {
  try {
    if (node.kind == Node::Kind::kScalar)
      return std::vector<double>{yaml::ReadNumber({&node, path})};
    if (node.kind == Node::Kind::kSequence && !node.items.empty())
      return yaml::ReadNumberList({&node, path});
  } catch (const SceneError&) {
  }
  return std::nullopt;
}

/// A key path "a.b.0.c": non-empty parts.
void CheckKeyPath(const std::string& key, const Location& where, const std::string& path) {
  if (key.empty() || key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
    yaml::Fail(where, path, "a scene key path has no empty parts (robots.mass, disturbance.bound)");
  if (key == "seed")
    yaml::Fail(where, path,
               "every run's scene seed is derived from the study's seed and the run index; set "
               "the study's `seed` instead");
  if (key == "controller.type")
    yaml::Fail(where, path, "the controllers are compared through the study's `controllers` list");
}

/// True when one key path is the other or lies inside it.
bool Overlaps(const std::string& a, const std::string& b) {
  auto inside = [](const std::string& outer, const std::string& inner) {
    return inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
           inner[outer.size()] == '.';
  };
  return a == b || inside(a, b) || inside(b, a);
}

/// Whether a SceneError raised by an override says that the key or the shape of its value does
/// not fit the scene at all (as opposed to one drawn value breaking a rule).
bool IsStructuralError(const SceneError& e, const std::string& label) {
  if (e.file != label) return false;
  const std::string& r = e.rule;
  return r.rfind("unknown key", 0) == 0 || r.rfind("expected ", 0) == 0 ||
         r.find(" is a list: address") != std::string::npos ||
         r.find(" is out of range: ") != std::string::npos ||
         r.find(" is a single value") != std::string::npos || r.rfind("an override", 0) == 0;
}

/// Text of an inline base scene that keeps the study file's lines and columns: every line
/// outside the `base` value is blanked, so that errors in the scene point into the study file.
/// Falls back to re-emitting the node (locations of the emitted text) when the slice does not
/// parse back to the same map (a study written in flow style).
std::pair<std::string, std::string> InlineBaseText(const std::string& study_text,
                                                   const std::string& source, const Node& root,
                                                   size_t entry_index) {
  const Node& base = root.entries[entry_index].value;
  const int first_line = base.where.line;
  const int first_column = base.where.column;
  const int end_line = entry_index + 1 < root.entries.size()
                           ? root.entries[entry_index + 1].key_where.line
                           : 1 << 30;
  if (first_line > 0) {
    std::string out;
    std::istringstream in(study_text);
    std::string line;
    for (int number = 1; std::getline(in, line) && number < end_line; ++number) {
      if (number == first_line)
        out += std::string(static_cast<size_t>(std::max(0, first_column - 1)), ' ') +
               line.substr(std::min(line.size(), static_cast<size_t>(first_column - 1)));
      else if (number > first_line)
        out += line;
      out += '\n';
    }
    try {
      const Node slice = yaml::Parse(out, source);
      if (slice.kind == Node::Kind::kMap && slice.entries.size() == base.entries.size())
        return {out, source};
    } catch (const SceneError&) {
    }
  }
  return {yaml::Emit(base, {}), source + " (inline base scene, re-emitted)"};
}

/// Reads `{uniform: ...}`, `{scale_normal: ...}`, ... plus the optional `per_entry`.
void ReadDistribution(const Ref& ref, StudyParameter& p) {
  if (!ref.IsMap())
    ref.Fail(
        "expected a distribution such as {uniform: [lo, hi]} or {scale_uniform: [0.5, 1.5]}"
        " (a fixed value goes in `set`), got " +
        yaml::Describe(*ref.node));
  std::vector<std::string> allowed = kDistributionWords;
  allowed.push_back("per_entry");
  const MapReader m(ref, allowed);
  std::string word;
  for (const yaml::Entry& e : ref.node->entries)
    if (e.key != "per_entry") {
      if (!word.empty())
        yaml::Fail(e.key_where, ChildPath(ref.path, e.key),
                   "a parameter has exactly one distribution (already given: " + word + ")");
      word = e.key;
    }
  if (word.empty())
    ref.Fail(
        "needs a distribution: uniform, normal, log_normal, truncated_normal or choice "
        "(scale_... to multiply the base scene's value)");
  p.per_entry = m.Bool("per_entry", true);
  p.relative = word.rfind("scale_", 0) == 0;
  const std::string kind = p.relative ? word.substr(6) : word;
  const Ref body = m.Require(word);
  Distribution& d = p.distribution;

  if (kind == "uniform") {
    d.kind = DistributionKind::kUniform;
    const std::vector<double> range = yaml::ReadNumberList(body);
    if (range.size() != 2)
      body.Fail("expected [lo, hi], got " + std::to_string(range.size()) + " entries");
    if (!(range[1] >= range[0]))
      body.Fail("needs lo <= hi, got [" + Num(range[0]) + ", " + Num(range[1]) + "]");
    d.lo = range[0];
    d.hi = range[1];
  } else if (kind == "normal") {
    d.kind = DistributionKind::kNormal;
    const MapReader n(body, {"mean", "std"});
    d.mean = yaml::ReadNumber(n.Require("mean"));
    d.std = yaml::ReadNonNegative(n.Require("std"));
  } else if (kind == "log_normal") {
    d.kind = DistributionKind::kLogNormal;
    const MapReader n(body, {"mu", "sigma"});
    d.mu = yaml::ReadNumber(n.Require("mu"));
    d.sigma = yaml::ReadNonNegative(n.Require("sigma"));
  } else if (kind == "truncated_normal") {
    d.kind = DistributionKind::kTruncatedNormal;
    const MapReader n(body, {"mean", "std", "min", "max"});
    d.mean = yaml::ReadNumber(n.Require("mean"));
    d.std = yaml::ReadPositive(n.Require("std"));
    if (!n.Has("min") && !n.Has("max")) body.Fail("needs min, max or both (else use normal)");
    d.lo = n.Number("min", -std::numeric_limits<double>::infinity());
    d.hi = n.Number("max", std::numeric_limits<double>::infinity());
    if (!(d.lo < d.hi)) body.Fail("needs min < max, got " + Num(d.lo) + " >= " + Num(d.hi));
    auto cdf = [&](double x) { return 0.5 * std::erfc(-(x - d.mean) / (d.std * std::sqrt(2.0))); };
    const double mass = cdf(d.hi) - cdf(d.lo);
    if (!(mass >= kMinTruncatedMass))
      body.Fail("[min, max] holds only " + Num(mass) +
                " of the normal's probability (at least 0.001 is needed): move the mean inside "
                "or use uniform");
  } else {
    d.kind = DistributionKind::kChoice;
    std::vector<Ref> values;
    std::optional<Ref> weights_ref;
    if (body.IsMap()) {
      const MapReader n(body, {"values", "weights"});
      values = yaml::ReadList(n.Require("values"), 1);
      weights_ref = n.Get("weights");
    } else if (body.IsSequence()) {
      values = yaml::ReadList(body, 1);
    } else {
      body.Fail("expected a list of values or {values: [...], weights: [...]}, got " +
                yaml::Describe(*body.node));
    }
    if (static_cast<int64_t>(values.size()) > kMaxChoices)
      body.Fail("has " + std::to_string(values.size()) + " values, more than the " +
                std::to_string(kMaxChoices) + " a choice may have");
    bool all_numbers = true;
    for (const Ref& v : values) {
      CheckValueSize(*v.node, v.path);
      d.choices.push_back(FlowText(*v.node));
      if (const auto numbers = NumbersOf(*v.node, v.path); numbers && v.IsScalar())
        d.numbers.push_back(numbers->front());
      else
        all_numbers = false;
    }
    if (!all_numbers) d.numbers.clear();
    if (weights_ref) {
      d.weights = yaml::ReadNumberList(*weights_ref);
      if (d.weights.size() != values.size())
        weights_ref->Fail("has " + std::to_string(d.weights.size()) + " entries, values has " +
                          std::to_string(values.size()));
      double total = 0.0;
      const std::vector<Ref> items = yaml::ReadList(*weights_ref);
      for (size_t i = 0; i < d.weights.size(); ++i) {
        if (!(d.weights[i] >= 0.0)) items[i].Fail("must be >= 0, got " + Num(d.weights[i]));
        total += d.weights[i];
      }
      if (!(total > 0.0)) weights_ref->Fail("must not all be zero");
      for (double& w : d.weights) w /= total;
    } else {
      d.weights.assign(values.size(), 1.0 / static_cast<double>(values.size()));
    }
    if (p.relative && d.numbers.empty())
      body.Fail("scale_choice multiplies the base value: every value must be a number");
  }
}

/// A representative draw, for checking the key: off-centre by 1/pi of the spread, so that it
/// is not a round number (an integer key then fails the check, as it would fail every run).
double Representative(const Distribution& d) {
  constexpr double kOffset = 0.3183098861837907;
  switch (d.kind) {
    case DistributionKind::kUniform:
      return d.lo + kOffset * (d.hi - d.lo);
    case DistributionKind::kNormal:
      return d.mean + kOffset * d.std;
    case DistributionKind::kLogNormal:
      return std::exp(d.mu + kOffset * d.sigma);
    case DistributionKind::kTruncatedNormal:
      return std::clamp(d.mean + kOffset * d.std, d.lo, d.hi);
    case DistributionKind::kChoice:
      return d.numbers.empty() ? 0.0 : d.numbers.front();
  }
  return 0.0;
}

std::string DescribeForFingerprint(const StudyParameter& p) {
  const Distribution& d = p.distribution;
  std::string text = p.key + (p.relative ? " scale " : " ") +
                     std::to_string(static_cast<int>(d.kind)) +
                     (p.per_entry ? " per_entry" : " shared");
  for (double v : {d.lo, d.hi, d.mean, d.std, d.mu, d.sigma}) {
    text += ' ';
    text += Num(v);
  }
  for (const std::string& c : d.choices) {
    text += " [";
    text += c;
    text += ']';
  }
  for (double w : d.weights) {
    text += ' ';
    text += Num(w);
  }
  return text;
}

class StudyCompiler {
 public:
  StudyCompiler(const std::string& text, std::string source, std::string base_dir,
                const StudyLoadOptions& options)
      : text_(text),
        source_(std::move(source)),
        base_dir_(std::move(base_dir)),
        options_(options) {}

  Study Compile();

 private:
  void ReadBase(const MapReader& top);
  void ReadSet(const Ref& ref);
  void CompileBase();
  void ReadParameters(const Ref& ref);
  void CheckParameter(const StudyParameter& p, const yaml::Entry& entry);
  const Node* BaseValue(const std::string& key) const;
  void ReadControllers(const Ref& ref);
  void CheckControllerSets() const;
  void ReadSweep(const Ref& ref);
  void CheckCells();
  [[noreturn]] void FailInCell(const SceneError& e, const std::vector<std::string>& overrides,
                               int64_t cell, size_t variant) const;

  /// Adds the files `scene` read (its meshes) to study_.inputs.
  void NoteInputs(const Scene& scene);
  /// Compiles one scene of the study, noting the files it read.
  void CompileNoting(const std::vector<std::string>& overrides);

  const std::string& text_;
  std::string source_, base_dir_;
  const StudyLoadOptions& options_;
  Node root_;
  Study study_;
  bool inline_base_ = false;
  std::vector<std::pair<std::string, Location>> set_keys_;  // key, where its value is
  std::string base_file_;                                   // the base scene's file, if any
  std::set<std::string> input_paths_;                       // study_.inputs' paths
  Node base_tree_, resolved_tree_, set_tree_;
  std::vector<double> base_mass_, base_damping_;
  // where things are in the study file, for errors found after parsing
  struct VariantSet {
    std::string key;
    Location key_where, value_where;
  };
  std::vector<std::vector<VariantSet>> variant_sets_;             // per variant
  std::vector<Location> variant_where_;                           // per variant: its entry
  std::vector<std::pair<std::string, Location>> parameter_keys_;  // key, where
  std::vector<std::vector<Location>> sweep_value_where_;          // per axis, per value
  std::vector<Location> sweep_key_where_;                         // per axis
};

Study StudyCompiler::Compile() {
  root_ = yaml::Parse(text_, source_);
  const Ref root{&root_, ""};
  if (root.IsNull())
    yaml::Fail(Location{source_, 0, 0}, "",
               "the study is empty: expected a map with base, runs and parameters");
  if (!root.IsMap()) root.Fail("a study is a map of keys, got " + yaml::Describe(root_));
  const MapReader top(
      root, {"name", "base", "runs", "seed", "controllers", "set", "parameters", "sweep"});
  study_.source = source_;

  study_.name = fs::path(source_).stem().string();
  if (const std::optional<Ref> name = top.Get("name")) study_.name = yaml::ReadName(*name);
  if (!yaml::NameProblem(study_.name).empty()) study_.name = "study";  // an odd file stem
  const Ref runs_ref = top.Require("runs");
  study_.runs = yaml::ReadInteger(runs_ref, 1, kMaxRuns);
  if (const std::optional<Ref> seed = top.Get("seed")) study_.seed = yaml::ReadUnsigned(*seed);

  if (const std::optional<Ref> controllers = top.Get("controllers")) {
    ReadControllers(*controllers);
  } else {
    for (const char* type : {"proposed", "conventional"}) {
      study_.controllers.push_back(type);
      study_.variants.push_back(ControllerVariant{type, type, {}});
      variant_sets_.emplace_back();
      variant_where_.push_back(root_.where);
    }
  }

  ReadBase(top);
  if (const std::optional<Ref> set = top.Get("set")) ReadSet(*set);
  CompileBase();
  if (const std::optional<Ref> parameters = top.Get("parameters")) ReadParameters(*parameters);
  if (const std::optional<Ref> sweep = top.Get("sweep")) ReadSweep(*sweep);
  CheckControllerSets();
  CheckCells();
  if (const std::string problem = StudySizeProblem(study_, study_.runs); !problem.empty())
    runs_ref.Fail(problem);

  std::string canonical = "regiontrack study v1\nseed " + std::to_string(study_.seed) + "\n";
  for (const ControllerVariant& v : study_.variants) {
    // a plain controller keeps the fingerprint of studies written before variants existed
    canonical += "controller " + v.name;
    if (v.name != v.type || !v.set.empty()) {
      canonical += " type " + v.type;
      for (const std::string& o : v.set) canonical += " set " + o;
    }
    canonical += "\n";
  }
  for (const std::string& s : study_.set) canonical += "set " + s + "\n";
  for (const StudyParameter& p : study_.parameters)
    canonical += "parameter " + DescribeForFingerprint(p) + "\n";
  for (const SweepAxis& axis : study_.sweep) {
    canonical += "sweep " + axis.key;
    for (const std::string& v : axis.values) canonical += " [" + v + "]";
    canonical += "\n";
  }
  canonical += "base\n" + study_.base_yaml;
  // the meshes' bytes (the base scene's are its text, above): a study without meshes keeps the
  // fingerprint it had before meshes were covered
  for (size_t k = study_.base_source == base_file_ ? 1 : 0; k < study_.inputs.size(); ++k)
    canonical += "\nfile " + study_.inputs[k].digest;
  study_.fingerprint = Hex(Fnv1a(canonical));
  return study_;
}

void StudyCompiler::NoteInputs(const Scene& scene) {
  for (const Obstacle& o : scene.controller.obstacles.obstacles) {
    if (o.mesh_file.empty() || !input_paths_.insert(o.mesh_file).second) continue;
    std::error_code ec;
    if (!fs::is_regular_file(o.mesh_file, ec))  // never open a device or a FIFO
      throw SceneError(o.mesh_file, 0, 0, "", "a mesh file must be a regular file");
    std::string bytes;
    if (const std::string problem = ReadInputFile(o.mesh_file, "mesh file", bytes);
        !problem.empty())
      throw SceneError(o.mesh_file, 0, 0, "",
                       problem + " (read again for the study's fingerprint)");
    study_.inputs.push_back(StudyInput{o.mesh_file, Hex(Fnv1a(bytes))});
  }
}

void StudyCompiler::CompileNoting(const std::vector<std::string>& overrides) {
  NoteInputs(LoadSceneString(study_.base_yaml, study_.base_source, overrides));
}

void StudyCompiler::ReadBase(const MapReader& top) {
  const Ref base = top.Require("base");
  if (base.IsScalar()) {
    const std::string given = yaml::ReadString(base);
    if (given.empty()) base.Fail("must name a scene file");
    fs::path path(given);
    if (path.is_relative()) path = fs::path(base_dir_) / path;
    path = path.lexically_normal();
    const std::string problem = ReadInputFile(path.string(), "base scene", study_.base_yaml);
    if (!problem.empty())
      base.Fail(problem + " " + path.string() + " (a relative path is relative to the study file)");
    study_.base_source = path.string();
    base_file_ = study_.base_source;
    study_.inputs.push_back(StudyInput{base_file_, Hex(Fnv1a(study_.base_yaml))});
    base_tree_ = yaml::Parse(study_.base_yaml, study_.base_source);
  } else if (base.IsMap()) {
    inline_base_ = true;
    size_t index = 0;
    while (root_.entries[index].key != "base") ++index;
    std::tie(study_.base_yaml, study_.base_source) = InlineBaseText(text_, source_, root_, index);
    base_tree_ = *base.node;
  } else {
    base.Fail("expected a scene file (relative to the study file) or an inline scene map, got " +
              yaml::Describe(*base.node));
  }
}

void StudyCompiler::ReadSet(const Ref& ref) {
  if (!ref.IsMap())
    ref.Fail("expected a map of scene key paths to values (duration: 5), got " +
             yaml::Describe(*ref.node));
  set_tree_ = Node::Map();
  const std::vector<yaml::Entry>& entries = ref.node->entries;
  for (size_t a = 0; a < entries.size(); ++a) {
    const yaml::Entry& e = entries[a];
    const std::string path = ChildPath(ref.path, e.key);
    CheckKeyPath(e.key, e.key_where, path);
    for (size_t b = 0; b < a; ++b)
      if (Overlaps(entries[b].key, e.key))
        yaml::Fail(e.key_where, path,
                   "overlaps with " + entries[b].key + " (one override would replace the other)");
    CheckValueSize(e.value, path);
    study_.set.push_back(e.key + "=" + FlowText(e.value));
    set_keys_.emplace_back(e.key, e.value.where);
    set_tree_.Add(e.key, e.value);
  }
}

void StudyCompiler::CompileBase() {
  try {
    const Scene scene = LoadSceneString(study_.base_yaml, study_.base_source, study_.set);
    NoteInputs(scene);
    study_.base_robots = scene.n_robots();
    for (const RobotSpec& r : scene.robots) {
      base_mass_.push_back(r.mass);
      base_damping_.push_back(r.damping);
    }
    resolved_tree_ = yaml::Parse(scene.resolved_yaml, "<resolved base scene>");
  } catch (const SceneError& e) {
    // an error in a `set` override points at the study's set entry
    for (size_t i = 0; i < study_.set.size(); ++i)
      if (e.file == "--set " + study_.set[i])
        yaml::Fail(set_keys_[i].second,
                   ChildPath("set", e.key_path.empty() ? set_keys_[i].first : e.key_path), e.rule);
    if (inline_base_ && e.file == source_)
      throw SceneError(e.file, e.line, e.column, ChildPath("base", e.key_path), e.rule);
    throw;
  }
}

const Node* StudyCompiler::BaseValue(const std::string& key) const {
  if (const Node* node = set_tree_.Find(key)) return node;
  if (const Node* node = FindPath(resolved_tree_, key)) return node;
  return FindPath(base_tree_, key);
}

void StudyCompiler::ReadParameters(const Ref& ref) {
  if (!ref.IsMap())
    ref.Fail("expected a map of scene key paths to distributions, got " +
             yaml::Describe(*ref.node));
  const std::vector<yaml::Entry>& entries = ref.node->entries;
  for (size_t a = 0; a < entries.size(); ++a) {
    const yaml::Entry& e = entries[a];
    const std::string path = ChildPath(ref.path, e.key);
    CheckKeyPath(e.key, e.key_where, path);
    for (size_t b = 0; b < a; ++b)
      if (Overlaps(entries[b].key, e.key))
        yaml::Fail(e.key_where, path,
                   "overlaps with " + entries[b].key + " (one override would replace the other)");
    for (const auto& [key, where] : set_keys_)
      if (Overlaps(key, e.key))
        yaml::Fail(e.key_where, path, "overlaps with set." + key + " (fixed and sampled)");

    StudyParameter p;
    p.key = e.key;
    p.stream = Fnv1a(e.key);
    parameter_keys_.emplace_back(e.key, e.key_where);
    const Ref value{&e.value, path};
    ReadDistribution(value, p);
    const Distribution& d = p.distribution;
    const bool choice = d.kind == DistributionKind::kChoice;

    // the shape of the value at the key in the base scene
    const Node* base = BaseValue(e.key);
    const std::optional<std::vector<double>> base_numbers =
        base ? NumbersOf(*base, e.key) : std::nullopt;
    if (IsPerRobotKey(e.key)) {
      p.shape = ParameterShape::kPerRobot;
      if (choice && d.numbers.empty())
        value.Fail(e.key + " holds one number per robot: every choice must be a number");
    } else if (base && base->kind == Node::Kind::kSequence && base_numbers &&
               !(choice && !p.relative)) {
      p.shape = ParameterShape::kList;
    } else {
      p.shape = ParameterShape::kScalar;
    }
    if (p.shape == ParameterShape::kScalar && value.node->Find("per_entry"))
      value.Fail("per_entry applies to numeric draws on lists and per-robot keys; here " + e.key +
                 " takes one value");
    if (p.relative && p.shape != ParameterShape::kPerRobot) {
      if (!base_numbers)
        value.Fail(
            "a scale_ draw multiplies the base scene's value, but the base scene has no "
            "number (or list of numbers) at " +
            e.key);
      p.base = *base_numbers;
    }

    // columns of runs.csv
    if (p.shape == ParameterShape::kPerRobot) {
      p.columns = {e.key + ".mean", e.key + ".min", e.key + ".max"};
    } else if (p.shape == ParameterShape::kList) {
      for (size_t k = 0; k < base_numbers->size(); ++k)
        p.columns.push_back(e.key + "." + std::to_string(k));
    } else {
      p.columns = {e.key};
    }
    CheckParameter(p, e);
    study_.parameters.push_back(std::move(p));
  }
}

/// Compiles the base scene with a representative value of the parameter, to catch a key that
/// the scene does not have or a value shape it cannot take (every run would fail).
void StudyCompiler::CheckParameter(const StudyParameter& p, const yaml::Entry& entry) {
  const Distribution& d = p.distribution;
  const double centre = Representative(d);
  std::string value;
  if (p.shape == ParameterShape::kPerRobot) {
    const std::vector<double>& base = p.key == "robots.mass" ? base_mass_ : base_damping_;
    value = "[";
    for (size_t i = 0; i < base.size(); ++i)
      value += (i ? ", " : "") + Num(p.relative ? centre * base[i] : centre);
    value += "]";
  } else if (d.kind == DistributionKind::kChoice && !p.relative) {
    value = d.choices.front();
  } else if (p.shape == ParameterShape::kList) {
    value = "[";
    for (size_t i = 0; i < p.columns.size(); ++i)
      value += (i ? ", " : "") + Num(p.relative ? centre * p.base[i] : centre);
    value += "]";
  } else {
    value = Num(p.relative ? centre * p.base.front() : centre);
  }
  std::vector<std::string> overrides = study_.set;
  overrides.push_back(p.key + "=" + value);
  try {
    CompileNoting(overrides);
  } catch (const SceneError& e) {
    if (IsStructuralError(e, "--set " + overrides.back()))
      yaml::Fail(entry.key_where, ChildPath("parameters", e.key_path.empty() ? p.key : e.key_path),
                 e.rule + (d.kind == DistributionKind::kChoice && !p.relative
                               ? std::string(" (the first choice)")
                               : " (a representative draw; an integer key takes choice)"));
    // any other error depends on the drawn value: such a run becomes a failed row
  }
}

/// The index of every axis's value in cell `cell` (the last axis fastest).
std::vector<size_t> CellIndices(const std::vector<SweepAxis>& sweep, int64_t cell) {
  std::vector<size_t> out(sweep.size());
  for (size_t a = sweep.size(); a-- > 0;) {
    const auto n = static_cast<int64_t>(sweep[a].values.size());
    out[a] = static_cast<size_t>(cell % n);
    cell /= n;
  }
  return out;
}

bool IsControllerName(const std::string& name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.' || c == '+';
  });
}

void StudyCompiler::ReadControllers(const Ref& ref) {
  const std::vector<std::string> types = {"proposed", "conventional"};
  for (const Ref& item : yaml::ReadList(ref, 1)) {
    ControllerVariant v;
    std::vector<VariantSet> sets;
    if (item.IsMap()) {
      const MapReader m(item, {"name", "controller", "set"});
      const Ref name = m.Require("name");
      v.name = yaml::ReadString(name);
      if (!IsControllerName(v.name))
        name.Fail("a controller's name is 1 to 64 letters, digits or _ - . +, got '" + v.name +
                  "'");
      if (const std::optional<Ref> type = m.Get("controller")) {
        v.type = yaml::ReadChoice(*type, types);
      } else if (std::find(types.begin(), types.end(), v.name) != types.end()) {
        v.type = v.name;
      } else {
        yaml::Fail(item.node->where, ChildPath(item.path, "controller"),
                   "required key is missing: the controller type of '" + v.name +
                       "' (proposed or conventional)");
      }
      if (const std::optional<Ref> set = m.Get("set")) {
        if (!set->IsMap())
          set->Fail("expected a map of scene key paths to values ({controller.k_s: 2.0}), got " +
                    yaml::Describe(*set->node));
        const std::vector<yaml::Entry>& entries = set->node->entries;
        for (size_t a = 0; a < entries.size(); ++a) {
          const yaml::Entry& e = entries[a];
          const std::string path = ChildPath(set->path, e.key);
          CheckKeyPath(e.key, e.key_where, path);
          for (size_t b = 0; b < a; ++b)
            if (Overlaps(entries[b].key, e.key))
              yaml::Fail(
                  e.key_where, path,
                  "overlaps with " + entries[b].key + " (one override would replace the other)");
          CheckValueSize(e.value, path);
          v.set.push_back(e.key + "=" + FlowText(e.value));
          sets.push_back(VariantSet{e.key, e.key_where, e.value.where});
        }
      }
    } else if (item.IsScalar()) {
      v.name = v.type = yaml::ReadChoice(item, types);
    } else {
      item.Fail(
          "expected proposed, conventional or {name: ..., controller: proposed, set: {...}}, "
          "got " +
          yaml::Describe(*item.node));
    }
    if (std::find(study_.controllers.begin(), study_.controllers.end(), v.name) !=
        study_.controllers.end())
      item.Fail("'" + v.name + "' is listed twice");
    study_.controllers.push_back(v.name);
    study_.variants.push_back(std::move(v));
    variant_sets_.push_back(std::move(sets));
    variant_where_.push_back(item.node->where);
  }
}

void StudyCompiler::ReadSweep(const Ref& ref) {
  if (!ref.IsMap())
    ref.Fail(
        "expected a map of scene key paths to lists of values (robots.max_force: [5, 10, "
        "null]), got " +
        yaml::Describe(*ref.node));
  if (ref.node->entries.empty())
    ref.Fail("names no key: give scene key paths, each with its list of values");
  int64_t cells = 1;
  const std::vector<yaml::Entry>& entries = ref.node->entries;
  for (size_t a = 0; a < entries.size(); ++a) {
    const yaml::Entry& e = entries[a];
    const std::string path = ChildPath(ref.path, e.key);
    CheckKeyPath(e.key, e.key_where, path);
    for (size_t b = 0; b < a; ++b)
      if (Overlaps(entries[b].key, e.key))
        yaml::Fail(e.key_where, path,
                   "overlaps with " + entries[b].key + " (one value would replace the other)");
    for (const auto& [key, where] : set_keys_)
      if (Overlaps(key, e.key))
        yaml::Fail(e.key_where, path, "overlaps with set." + key + " (fixed and swept)");
    for (const auto& [key, where] : parameter_keys_)
      if (Overlaps(key, e.key))
        yaml::Fail(e.key_where, path,
                   "overlaps with parameters." + key +
                       ": a key is either swept (the same value for every draw of a cell) or "
                       "sampled (a value per draw), not both");
    const Ref list{&e.value, path};
    if (!list.IsSequence())
      list.Fail("expected a list of the values to sweep ([5, 10, 20, null]), got " +
                yaml::Describe(*list.node));
    if (list.node->items.empty())
      list.Fail("is an empty list: a swept key needs at least one value");
    // the bound before any value is read: a list of millions is refused at once
    if (static_cast<int64_t>(list.node->items.size()) > kMaxCells)
      list.Fail("has " + std::to_string(list.node->items.size()) + " values, more than the " +
                std::to_string(kMaxCells) + " cells a sweep may have");
    SweepAxis axis{e.key, {}};
    std::vector<Location> wheres;
    std::set<std::string> seen;
    for (const Ref& item : yaml::ReadList(list, 1)) {
      CheckValueSize(*item.node, item.path);
      const std::string text = item.IsNull() ? "null" : FlowText(*item.node);
      if (!seen.insert(text).second) item.Fail("the value " + text + " is listed twice");
      if (item.IsNull() && FindPath(base_tree_, e.key))
        item.Fail("null stands for " + e.key +
                  " absent (the scene's default), but the base scene gives it a value: write "
                  "the value itself");
      axis.values.push_back(text);
      wheres.push_back(item.node->where);
    }
    cells *= static_cast<int64_t>(axis.values.size());
    if (cells > kMaxCells)
      list.Fail("the sweep has more than " + std::to_string(kMaxCells) +
                " cells (the product of its lists' lengths)");
    study_.sweep.push_back(std::move(axis));
    sweep_value_where_.push_back(std::move(wheres));
    sweep_key_where_.push_back(e.key_where);
  }
}

void StudyCompiler::CheckControllerSets() const {
  for (size_t v = 0; v < variant_sets_.size(); ++v)
    for (const VariantSet& vs : variant_sets_[v]) {
      const std::string path = ChildPath(ChildPath(ChildPath("controllers", v), "set"), vs.key);
      for (const auto& [key, where] : parameter_keys_)
        if (Overlaps(key, vs.key))
          yaml::Fail(vs.key_where, path,
                     "overlaps with parameters." + key + " (a controller's override and a draw)");
      for (const SweepAxis& axis : study_.sweep)
        if (Overlaps(axis.key, vs.key))
          yaml::Fail(vs.key_where, path,
                     "overlaps with sweep." + axis.key + " (a controller's override and a cell)");
    }
}

/// Locates a SceneError of the scene of (cell, variant) in the study file.
void StudyCompiler::FailInCell(const SceneError& e, const std::vector<std::string>& overrides,
                               int64_t cell, size_t variant) const {
  const std::vector<size_t> index = CellIndices(study_.sweep, cell);
  std::string context;
  for (size_t a = 0; a < study_.sweep.size(); ++a)
    context += (a ? ", " : "in the cell ") + study_.sweep[a].key + " = " +
               study_.sweep[a].values[index[a]];
  if (variant < study_.variants.size())
    context += (context.empty() ? "controller " : "; controller ") + study_.variants[variant].name;
  const std::string rule = e.rule + " (" + context + ")";
  const std::string label = e.file.rfind("--set ", 0) == 0 ? e.file.substr(6) : std::string();
  if (!label.empty() && std::find(overrides.begin(), overrides.end(), label) != overrides.end()) {
    for (size_t i = 0; i < study_.set.size(); ++i)
      if (study_.set[i] == label)
        yaml::Fail(set_keys_[i].second,
                   ChildPath("set", e.key_path.empty() ? set_keys_[i].first : e.key_path), rule);
    for (size_t a = 0; a < study_.sweep.size(); ++a) {
      const SweepAxis& axis = study_.sweep[a];
      if (axis.key + "=" + axis.values[index[a]] != label) continue;
      // a key the scene does not have: at the key; a value it refuses: at the value
      if (IsStructuralError(e, e.file) && e.rule.rfind("expected ", 0) != 0)
        yaml::Fail(sweep_key_where_[a],
                   ChildPath("sweep", e.key_path.empty() ? axis.key : e.key_path), e.rule);
      yaml::Fail(sweep_value_where_[a][index[a]], ChildPath(ChildPath("sweep", axis.key), index[a]),
                 rule);
    }
    if (variant < study_.variants.size())
      for (size_t j = 0; j < study_.variants[variant].set.size(); ++j)
        if (study_.variants[variant].set[j] == label) {
          const VariantSet& vs = variant_sets_[variant][j];
          yaml::Fail(vs.value_where,
                     ChildPath(ChildPath(ChildPath("controllers", variant), "set"), vs.key), rule);
        }
  }
  // an error of the combination: at the swept value whose key holds the error, else the first
  for (size_t a = study_.sweep.size(); a-- > 0;)
    if (a == 0 || Overlaps(study_.sweep[a].key, e.key_path))
      yaml::Fail(sweep_value_where_[a][index[a]],
                 ChildPath(ChildPath("sweep", study_.sweep[a].key), index[a]),
                 (e.key_path.empty() ? "" : e.key_path + ": ") + rule);
  yaml::Fail(variant_where_.at(variant), ChildPath("controllers", variant),
             (e.key_path.empty() ? "" : e.key_path + ": ") + rule);
}

/// Compiles the scene of every cell with every controller (without the draws): a swept value
/// or a controller's override that the scene refuses is an error here, before any simulation.
/// CellCheck::kEachValue: only the cells that hold each swept value once (cell 0, then each
/// further value of each key with the other keys at their first value), at most
/// PlanSceneLimit scenes.
void StudyCompiler::CheckCells() {
  const int64_t cells = CellCount(study_);
  std::vector<int64_t> plan;  // the cells to compile, in order
  int64_t values = 0;         // swept values held by the planned cells
  const auto n_variants = static_cast<int64_t>(study_.variants.size());
  if (options_.cells == CellCheck::kEveryCell) {
    plan.resize(static_cast<size_t>(cells));
    for (int64_t cell = 0; cell < cells; ++cell) plan[static_cast<size_t>(cell)] = cell;
    for (const SweepAxis& axis : study_.sweep) values += static_cast<int64_t>(axis.values.size());
  } else {
    const int64_t max_cells = PlanSceneLimit(study_.base_robots, n_variants) / n_variants;
    plan.push_back(0);
    values = static_cast<int64_t>(study_.sweep.size());
    int64_t stride = 1;
    std::vector<int64_t> strides(study_.sweep.size());
    for (size_t a = study_.sweep.size(); a-- > 0;) {
      strides[a] = stride;
      stride *= static_cast<int64_t>(study_.sweep[a].values.size());
    }
    for (size_t a = 0; a < study_.sweep.size(); ++a)
      for (size_t i = 1; i < study_.sweep[a].values.size(); ++i) {
        if (static_cast<int64_t>(plan.size()) >= max_cells) break;
        plan.push_back(static_cast<int64_t>(i) * strides[a]);
        ++values;
      }
  }
  const int64_t total = static_cast<int64_t>(plan.size()) * n_variants;
  int64_t done = 0;
  for (const int64_t cell : plan)
    for (size_t v = 0; v < study_.variants.size(); ++v) {
      const ControllerVariant& variant = study_.variants[v];
      std::vector<std::string> overrides = study_.set;
      for (const std::string& o : CellOverrides(study_, cell)) overrides.push_back(o);
      for (const std::string& o : variant.set) overrides.push_back(o);
      overrides.push_back("controller.type=" + variant.type);
      try {
        CompileNoting(overrides);
      } catch (const SceneError& e) {
        FailInCell(e, overrides, cell, v);
      }
      if (options_.progress) options_.progress(++done, total);
    }
  study_.cells_checked = static_cast<int64_t>(plan.size());
  study_.values_checked = study_.sweep.empty() ? 0 : values;
  study_.every_cell_checked = study_.cells_checked == cells;
}
}  // namespace

int64_t PlanSceneLimit(int64_t robots, int64_t controllers) {
  const int64_t n = std::max<int64_t>(1, controllers);
  const int64_t scenes = std::min(kMaxPlanScenes, kMaxPlanRobots / std::max<int64_t>(1, robots));
  return std::max(n, scenes / n * n);
}

std::string StudySizeProblem(const Study& study, int64_t runs) {
  // one record per run and controller: the summary's cells, the parameter columns and the
  // per-robot draws, kept until the outputs are written
  int64_t columns = kSummaryCells;
  int64_t per_robot = 0;
  for (const StudyParameter& p : study.parameters) {
    columns += static_cast<int64_t>(p.columns.size());
    if (p.shape == ParameterShape::kPerRobot) per_robot += study.base_robots;
  }
  const int64_t record_bytes = kRecordBaseBytes + kBytesPerCell * columns + 8 * per_robot;
  const int64_t controllers = std::max<int64_t>(1, static_cast<int64_t>(study.controllers.size()));
  const int64_t cells = std::max<int64_t>(1, CellCount(study));
  int64_t records = 0, bytes = 0;
  if (runs < 1) return "must be at least 1";
  if (__builtin_mul_overflow(runs, controllers, &records) ||
      __builtin_mul_overflow(records, cells, &records) ||
      __builtin_mul_overflow(records, record_bytes, &bytes))
    return "runs x controllers x cells overflows a 64-bit count: lower runs";
  const double memory = MemoryBudgetBytes();
  if (static_cast<double>(bytes) > memory) {
    char text[256];
    std::snprintf(text, sizeof text,
                  "%lld runs x %lld controller(s) x %lld cell(s) keep about %.3g GB of results "
                  "(%lld bytes a run), more than this machine's %.3g GB of memory: lower runs",
                  static_cast<long long>(runs), static_cast<long long>(controllers),
                  static_cast<long long>(cells), static_cast<double>(bytes) / 1.0e9,
                  static_cast<long long>(record_bytes), memory / 1.0e9);
    return text;
  }
  return "";
}

int64_t CellCount(const Study& study) {
  int64_t n = 1;
  for (const SweepAxis& axis : study.sweep) n *= static_cast<int64_t>(axis.values.size());
  return n;
}

std::vector<std::string> CellValues(const Study& study, int64_t cell) {
  const std::vector<size_t> index = CellIndices(study.sweep, cell);
  std::vector<std::string> out;
  for (size_t a = 0; a < study.sweep.size(); ++a) out.push_back(study.sweep[a].values[index[a]]);
  return out;
}

std::vector<std::string> CellOverrides(const Study& study, int64_t cell) {
  const std::vector<std::string> values = CellValues(study, cell);
  std::vector<std::string> out;
  for (size_t a = 0; a < values.size(); ++a)
    if (values[a] != "null") out.push_back(study.sweep[a].key + "=" + values[a]);
  return out;
}

const ControllerVariant* FindVariant(const Study& study, const std::string& name) {
  for (const ControllerVariant& v : study.variants)
    if (v.name == name) return &v;
  return nullptr;
}

bool IsPerRobotKey(const std::string& key) {
  return key == "robots.mass" || key == "robots.damping";
}

Study LoadStudyString(const std::string& yaml_text, const std::string& source_name,
                      const std::string& base_dir, const StudyLoadOptions& options) {
  StudyCompiler compiler(yaml_text, source_name, base_dir, options);
  return compiler.Compile();
}

Study LoadStudyFile(const std::string& path, const StudyLoadOptions& options) {
  std::string text;
  if (const std::string problem = ReadInputFile(path, "study file", text); !problem.empty())
    throw SceneError(path, 0, 0, "", problem);
  const fs::path dir = fs::path(path).parent_path();
  return LoadStudyString(text, path, dir.empty() ? "." : dir.string(), options);
}

}  // namespace rt

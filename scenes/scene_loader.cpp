#include "scenes/scene_loader.h"

#include <unistd.h>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "core/environment.h"
#include "core/neighbors.h"
#include "core/obstacle_field.h"
#include "core/obstacle_mesh_check.h"
#include "core/random.h"
#include "core/region.h"
#include "core/region_motion.h"
#include "core/time_function.h"
#include "core/triangle_mesh.h"
#include "core/validation_error.h"
#include "scenes/message_text.h"
#include "scenes/obj_mesh.h"
#include "scenes/yaml_reader.h"
#include "scenes/yaml_tree.h"

namespace rt {
namespace {

using yaml::ChildPath;
using yaml::Location;
using yaml::MapReader;
using yaml::Node;
using yaml::Ref;

// Random streams of a scene, DeriveSeed(seed, stream): one per purpose, so that changing one
// draw (the layout jitter, say) leaves the others (the masses) as they were. The values are
// ASCII tags, far from the small integers other code uses as streams (robot and run indices).
constexpr uint64_t kJitterStream = 0x7363656e656a6974ULL;        // "scenejit"
constexpr uint64_t kRandomLayoutStream = 0x7363656e656c6179ULL;  // "scenelay"
constexpr uint64_t kMassStream = 0x7363656e656d6173ULL;          // "scenemas"
constexpr uint64_t kDampingStream = 0x7363656e6564616dULL;       // "scenedam"
constexpr uint64_t kMaxForceStream = 0x7363656e656d6178ULL;      // "scenemax"

constexpr int64_t kMaxRobots = 10'000'000;
constexpr int kPlacementTries = 10'000;  // per robot, random layout
constexpr double kMaxSteps = 1.0e9;
/// duration must be a whole number of steps of dt within this relative tolerance.
constexpr double kStepTolerance = 1.0e-9;

// Memory of a run, per robot and per neighbour pair within controller.R at the start (bytes).
// Peak RSS of `regiontrack run --no-robots-csv` (2 steps, a grid) was 114 MB at 1e4 robots and
// 535 MB at 1e5 (5.4 kB a robot); 11.4 GB was reported at 1e6. The estimate takes the larger.
constexpr double kBytesPerRobot = 12'000.0;
constexpr double kBytesPerPair = 16.0;  // both neighbour list entries and the grid's candidates
constexpr double kBytesBase = 64.0e6;   // the process without robots
// Memory of a run per triangle of a mesh obstacle (bytes): the mesh, its edge tables and
// pseudo-normals, FCL's trees and Bullet's, the resolved scene's OBJ text. Peak RSS of
// `regiontrack run` (gate3d, 10 steps) with a closed torus of 1e5, 2e5 and 4e5 triangles was
// 299, 580 and 1144 MB: 2.82 kB a triangle.
constexpr double kBytesPerMeshFace = 3'000.0;

// ---- world bounds (docs/reference/scenes.md, "World bounds") ----
// Every number a scene gives has a finite bound on its magnitude, stated once here: large
// enough for any scene this simulator is for, small enough that squares and products of such
// numbers (distances, potentials, FCL's and Bullet's arithmetic) stay far from overflow.
/// |x| <= kWorldBound in the number's own unit, for every quantity below.
constexpr double kWorldBound = 1.0e6;
constexpr const char* kWorldBoundText = "1e6";
/// A random disturbance's sinusoids per robot and axis (each is evaluated at every step).
constexpr int64_t kMaxDisturbanceComponents = 1000;

enum class Quantity {
  kLength,        ///< coordinates, sizes, radii, distances (m; T units for controller.R, r)
  kSpeed,         ///< m/s
  kAcceleration,  ///< m/s^2
  kTime,          ///< s
  kFrequency,     ///< Hz
  kAngle,         ///< rad
  kAngularRate,   ///< rad/s
  kFactor,        ///< dimensionless: directions, axes, exponents, weights, scale, shear
  kFactorRate,    ///< 1/s: the rate of a scale or shear
  kMass,          ///< kg
  kDamping,       ///< N s/m
  kForce,         ///< N
  kGain,          ///< controller gains (units of their law)
  kUnbounded,     ///< a threshold that never enters arithmetic (monitor.bounds)
  kOwnRange,      ///< integers and names: their readers check their own ranges
};

yaml::NumberBound BoundOf(Quantity q) {
  static const std::map<Quantity, std::pair<const char*, const char*>> kUnits = {
      {Quantity::kLength, {"m", "lengths and coordinates"}},
      {Quantity::kSpeed, {"m/s", "speeds"}},
      {Quantity::kAcceleration, {"m/s^2", "accelerations"}},
      {Quantity::kTime, {"s", "times"}},
      {Quantity::kFrequency, {"Hz", "frequencies"}},
      {Quantity::kAngle, {"rad", "angles"}},
      {Quantity::kAngularRate, {"rad/s", "angular rates"}},
      {Quantity::kFactor, {"", "dimensionless numbers"}},
      {Quantity::kFactorRate, {"1/s", "rates of dimensionless numbers"}},
      {Quantity::kMass, {"kg", "masses"}},
      {Quantity::kDamping, {"N s/m", "damping"}},
      {Quantity::kForce, {"N", "forces"}},
      {Quantity::kGain, {"", "controller gains"}}};
  const auto& [unit, what] = kUnits.at(q);
  return yaml::NumberBound{kWorldBound, kWorldBoundText, unit, what};
}

/// The rate of a quantity (what a time function's `rate` and derivative are measured in).
Quantity RateOf(Quantity q) {
  return q == Quantity::kLength  ? Quantity::kSpeed
         : q == Quantity::kAngle ? Quantity::kAngularRate
                                 : Quantity::kFactorRate;
}

/// What the number under this chain of map keys measures.
Quantity QuantityOfKeys(const std::vector<std::string>& keys) {
  if (keys.empty()) return Quantity::kOwnRange;  // a document that is one number: not a map
  static const std::map<std::string, Quantity> kByKey = {
      // own ranges (integers, strings)
      {"name", Quantity::kOwnRange},
      {"file", Quantity::kOwnRange},
      {"seed", Quantity::kOwnRange},
      {"dim", Quantity::kOwnRange},
      {"counts", Quantity::kOwnRange},
      {"count", Quantity::kOwnRange},
      {"check_every", Quantity::kOwnRange},
      {"record_every", Quantity::kOwnRange},
      {"components", Quantity::kOwnRange},
      // lengths
      {"center", Quantity::kLength},
      {"positions", Quantity::kLength},
      {"box_min", Quantity::kLength},
      {"box_max", Quantity::kLength},
      {"spacing", Quantity::kLength},
      {"jitter", Quantity::kLength},
      {"min_spacing", Quantity::kLength},
      {"radius", Quantity::kLength},
      {"half_extents", Quantity::kLength},
      {"from", Quantity::kLength},
      {"to", Quantity::kLength},
      {"vertices", Quantity::kLength},
      {"offset", Quantity::kLength},
      {"semi_axes", Quantity::kLength},
      {"inner", Quantity::kLength},
      {"outer", Quantity::kLength},
      {"inside_tolerance", Quantity::kLength},
      {"R", Quantity::kLength},
      {"r", Quantity::kLength},
      // the rest
      {"velocities", Quantity::kSpeed},
      {"gravity", Quantity::kAcceleration},
      {"duration", Quantity::kTime},
      {"dt", Quantity::kTime},
      {"t_start", Quantity::kTime},
      {"t_end", Quantity::kTime},
      {"orbit_period", Quantity::kTime},
      {"trail_seconds", Quantity::kTime},
      {"frequencies_hz", Quantity::kFrequency},
      {"frequency_min_hz", Quantity::kFrequency},
      {"frequency_max_hz", Quantity::kFrequency},
      {"rotation", Quantity::kAngle},
      {"angle", Quantity::kAngle},
      {"normal", Quantity::kFactor},
      {"axis", Quantity::kFactor},
      {"direction", Quantity::kFactor},
      {"exponent", Quantity::kFactor},
      {"weights", Quantity::kFactor},
      {"region_smoothing_width", Quantity::kFactor},
      {"mass", Quantity::kMass},
      {"damping", Quantity::kDamping},
      {"max_force", Quantity::kForce},
      {"bound", Quantity::kForce},
      {"beta_hat0", Quantity::kForce},
      {"delta0", Quantity::kForce},
      {"bounds", Quantity::kUnbounded}};
  // a time function of a motion (region.motion.*, obstacles.N.motion.*): its channel's unit
  const auto motion = std::find(keys.begin(), keys.end(), "motion");
  if (motion != keys.end() && motion + 1 != keys.end()) {
    const std::string& channel = *(motion + 1);
    const Quantity value = channel == "origin"     ? Quantity::kLength
                           : channel == "rotation" ? Quantity::kAngle
                                                   : Quantity::kFactor;  // scale, shear, axis
    const std::string& field = keys.back();
    if (field == "rate") return RateOf(value);
    if (field == "frequency_hz") return Quantity::kFrequency;
    if (field == "phase") return Quantity::kAngle;
    if (field == "t0" || field == "t1" || field == "times") return Quantity::kTime;
    return value;  // a constant, initial, offset, amplitude, from, to, values
  }
  // a per-robot {uniform: [lo, hi]} is measured like its key
  for (auto key = keys.rbegin(); key != keys.rend(); ++key) {
    if (*key == "uniform") continue;
    const auto found = kByKey.find(*key);
    if (found != kByKey.end()) return found->second;
    break;
  }
  return Quantity::kGain;  // k_g, alpha, k_p, k_s, k_beta, k_delta, k_theta, k, theta_hat0
}

std::optional<yaml::NumberBound> NumberBoundOfKeys(const std::vector<std::string>& keys) {
  const Quantity q = QuantityOfKeys(keys);
  if (q == Quantity::kOwnRange || q == Quantity::kUnbounded) return std::nullopt;
  return BoundOf(q);
}

/// 12 significant digits: a duration suggested to the user (whole steps within kStepTolerance).
std::string Short(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

std::string Gigabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g GB", bytes / 1.0e9);
  return text;
}

std::string FormatWhat(const std::string& file, int line, int column, const std::string& key_path,
                       const std::string& rule) {
  std::string what = file;
  if (line > 0) {
    what += ":" + std::to_string(line);
    if (column > 0) what += ":" + std::to_string(column);
  }
  if (!key_path.empty()) what += ": " + key_path;
  return EscapeForMessage(what + ": " + rule);
}

std::string Num(double value) { return yaml::FormatNumber(value); }

std::string AxisName(int k) { return k == 0 ? "x" : k == 1 ? "y" : "z"; }

/// Removes a trailing " (robot N)" from a core message: the loader's gains are shared.
std::string StripRobotSuffix(std::string message) {
  const size_t at = message.rfind(" (robot ");
  if (at != std::string::npos && message.back() == ')') message.erase(at);
  return message;
}

/// The first pair (i < j, smallest i, then j) of points within `radius` for which `close`
/// holds. Uses core's O(N) grid; falls back to all pairs when the coordinates in cells would
/// not fit the grid's integer keys (absurd radius-to-extent ratios).
std::optional<std::pair<int, int>> FirstClosePair(const std::vector<Vec3>& points, double radius,
                                                  int dim,
                                                  const std::function<bool(int, int)>& close) {
  const int n = static_cast<int>(points.size());
  double extent = 0.0;
  for (const Vec3& p : points) extent = std::max(extent, p.cwiseAbs().maxCoeff());
  const double search = radius * (1.0 + 1e-9);  // keep boundary pairs, `close` decides
  if (extent / search < 1.0e15) {
    NeighborGrid grid;
    NeighborList list;
    grid.Find(points, search, dim, list);
    for (int i = 0; i < n; ++i)
      for (int j : list.Of(i))
        if (j > i && close(i, j)) return std::pair{i, j};
    return std::nullopt;
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (close(i, j)) return std::pair{i, j};
  return std::nullopt;
}

/// Every vertex of a mesh within the world bound on lengths (the scene gives them by file).
/// `name` names the mesh in the message ("mesh 'rock.obj'").
void CheckMeshWithinBound(const TriangleMesh& mesh, const std::string& name, const Ref& at) {
  const yaml::NumberBound bound = BoundOf(Quantity::kLength);
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    for (int k = 0; k < 3; ++k)
      if (!(std::abs(mesh.vertices[v][k]) <= bound.limit))
        at.Fail(name + " vertex " + std::to_string(v + 1) + " has " + AxisName(k) + " = " +
                Num(mesh.vertices[v][k]) + ": every vertex must be within \u00b1" +
                bound.limit_text + " " + bound.unit + " (the bound on " + bound.quantity + ")");
}

/// Sets every location of an override's value to the override text (no line, no column).
void Relocate(Node& node, const Location& where) {
  node.where = where;
  for (Node& item : node.items) Relocate(item, where);
  for (yaml::Entry& entry : node.entries) {
    entry.key_where = where;
    Relocate(entry.value, where);
  }
}

/// Applies "key.path=value" to the tree: creates missing maps on the way, replaces the value
/// at the end (a list entry by index; index == size appends).
void ApplyOverride(Node& root, const std::string& text) {
  const std::string label = "--set " + text;
  const Location where{label, 0, 0};
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SceneError(label, 0, 0, "", "an override reads key.path=value");
  const std::string key = text.substr(0, eq);
  std::vector<std::string> segments;
  for (size_t begin = 0;;) {
    const size_t dot = key.find('.', begin);
    segments.push_back(key.substr(begin, dot - begin));
    if (segments.back().empty())
      throw SceneError(label, 0, 0, key, "an override key has no empty parts (key.path=value)");
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }

  Node value;
  try {
    value = yaml::Parse(text.substr(eq + 1), label);
  } catch (const SceneError& e) {
    throw SceneError(label, 0, 0, key, "the value is not valid YAML: " + e.rule);
  }
  Relocate(value, where);

  // the document itself: an empty one becomes a map (keeping its file for errors); anything
  // but a map is the document's fault, not the override's
  if (root.kind == Node::Kind::kNull) {
    const Location file = root.where;
    root = Node::Map();
    root.where = file;
  }
  if (root.kind != Node::Kind::kMap)
    yaml::Fail(root.where, "", "a scene is a map of keys, got " + yaml::Describe(root));
  Node* current = &root;
  std::string path;
  for (size_t s = 0; s < segments.size(); ++s) {
    const std::string& segment = segments[s];
    const bool last = s + 1 == segments.size();
    const std::string parent_path = path;
    path = ChildPath(path, segment);
    if (current->kind == Node::Kind::kNull) *current = Node::Map();
    Node* child = nullptr;
    if (current->kind == Node::Kind::kMap) {
      child = current->Find(segment);
      if (!child) {
        Node fresh = last ? value : Node::Map();
        fresh.where = where;
        child = &current->Add(segment, std::move(fresh));
        current->entries.back().key_where = where;
        if (last) return;
      }
    } else if (current->kind == Node::Kind::kSequence) {
      const size_t size = current->items.size();
      size_t index = 0;
      bool ok =
          !segment.empty() && segment.size() < 10 &&
          std::all_of(segment.begin(), segment.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (ok) index = std::stoul(segment);
      if (!ok)
        throw SceneError(label, 0, 0, path,
                         parent_path + " is a list: address its entries by index 0.." +
                             std::to_string(size == 0 ? 0 : size - 1));
      if (index > size)
        throw SceneError(label, 0, 0, path,
                         "index " + segment + " is out of range: " + parent_path + " has " +
                             std::to_string(size) + " entries (" + std::to_string(size) +
                             " appends one)");
      if (index == size) {
        Node fresh = last ? value : Node::Map();
        fresh.where = where;
        current->items.push_back(std::move(fresh));
        if (last) return;
      }
      child = &current->items[index];
    } else {
      throw SceneError(label, 0, 0, path,
                       parent_path + " is a single value, it has no key '" + segment + "'");
    }
    if (last) {
      *child = value;
      return;
    }
    current = child;
  }
}

/// Compiles a (possibly overridden) document tree into a Scene.
class SceneCompiler {
 public:
  SceneCompiler(const Node& root, std::string source, std::vector<std::string> overrides)
      : root_{&root, ""}, source_(std::move(source)), overrides_(std::move(overrides)) {
    empty_.kind = Node::Kind::kMap;
    empty_.where = root.where;
  }

  Scene Compile();

 private:
  struct ParsedTf {
    TimeFunction fn;
    Node canonical;
  };

  Ref Section(const MapReader& top, const std::string& key) const;
  void ReadPhysics(const Ref& ref);
  void ReadMonitor(const Ref& ref);
  void ReadOutput(const Ref& ref);
  void ReadRender(const Ref& ref);
  void ReadRobots(const Ref& ref);
  void ReadLayout(const Ref& ref, double radius);
  std::vector<double> ReadPerRobot(const std::optional<Ref>& ref, double fallback, bool positive,
                                   uint64_t stream) const;
  void ReadRegion(const Ref& ref);
  void ReadRow(const Ref& ref);
  void ReadMotion(const Ref& ref);
  std::vector<ParsedTf> ReadAxes(const std::optional<Ref>& ref, size_t count, double fallback,
                                 bool allow_uniform, const std::string& what) const;
  ParsedTf ReadTimeFunction(const Ref& ref) const;
  ParsedTf ReadTerm(const Ref& ref) const;
  void ReadController(const Ref& ref);
  void ReadDisturbance(const Ref& ref);
  // obstacles (docs/obstacles.md): the list, the controller.obstacle gains, start clearances
  void ReadObstacleGains(const Ref& ref);
  void ReadObstacles(const std::optional<Ref>& ref);
  Obstacle ReadObstacle(const Ref& ref, Node& canonical);
  void ReadMesh(const MapReader& m, const Ref& shape_ref, Obstacle& o, Node& canonical);
  void ValidateObstacles() const;
  void Validate();
  void CheckRobotCount(int64_t count, const Ref& at) const;
  void CheckPairMemory(const std::vector<Vec3>& T) const;
  void CheckFinite();
  Node Resolve() const;

  /// Location of the node at `path`, or of its nearest existing parent.
  Location Locate(const std::string& path) const;
  [[noreturn]] void FailAt(const std::string& path, const std::string& rule) const {
    yaml::Fail(Locate(path), path, rule);
  }

  Ref root_;
  std::string source_;
  std::vector<std::string> overrides_;
  Node empty_;  // stands in for an absent optional section

  Scene scene_;
  int dim_ = 2;
  std::vector<Vec3> positions_, velocities_;
  std::vector<std::string> robot_paths_;  // where each robot was placed, for pair errors
  RobotGains gains_;
  std::vector<double> max_force_;  // robots.max_force per robot, +inf when absent

  // canonical (resolved) forms of what the Scene cannot give back exactly
  std::vector<Node> row_nodes_;
  std::vector<int> row_owner_;             // core row -> scene row (an annulus is two core rows)
  std::vector<std::string> row_axes_key_;  // core row -> key of its semi-axes in the scene row
  Node origin_node_, rotation_node_, axis_node_, scale_node_, shear_node_;
  std::vector<Node> obstacle_nodes_;
  std::vector<std::string> obstacle_paths_;
  double mesh_bytes_ = 0.0;  // the memory estimate of the mesh obstacles read so far
};

Location SceneCompiler::Locate(const std::string& path) const {
  const Node* node = root_.node;
  size_t begin = 0;
  while (begin <= path.size() && !path.empty()) {
    const size_t dot = path.find('.', begin);
    const std::string segment = path.substr(begin, dot - begin);
    const Node* next = nullptr;
    if (node->kind == Node::Kind::kMap) {
      next = node->Find(segment);
    } else if (node->kind == Node::Kind::kSequence && !segment.empty() &&
               std::all_of(segment.begin(), segment.end(),
                           [](char c) { return c >= '0' && c <= '9'; }) &&
               segment.size() < 10) {
      const size_t index = std::stoul(segment);
      if (index < node->items.size()) next = &node->items[index];
    }
    if (!next) break;
    node = next;
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  return node->where;
}

Ref SceneCompiler::Section(const MapReader& top, const std::string& key) const {
  std::optional<Ref> ref = top.Get(key);
  return ref ? *ref : Ref{&empty_, key};
}

Scene SceneCompiler::Compile() {
  if (root_.IsNull())
    yaml::Fail(Location{source_, 0, 0}, "",
               "the scene is empty: expected a map with name, dim, duration, robots and region");
  if (!root_.IsMap()) root_.Fail("a scene is a map of keys, got " + yaml::Describe(*root_.node));
  const MapReader top(
      root_, {"name", "dim", "duration", "dt", "seed", "inside_tolerance", "robots", "region",
              "controller", "disturbance", "physics", "monitor", "output", "render", "obstacles"});
  scene_.source = source_;

  // dimension first: every vector's length depends on it
  const Ref dim_ref = top.Require("dim");
  const int64_t dim = yaml::ReadInteger(dim_ref, INT64_MIN, INT64_MAX);
  if (dim != 2 && dim != 3) dim_ref.Fail("must be 2 or 3, got " + std::to_string(dim));
  dim_ = scene_.dim = static_cast<int>(dim);

  scene_.name = yaml::ReadName(top.Require("name"));
  const Ref duration_ref = top.Require("duration");
  scene_.duration = yaml::ReadPositive(duration_ref);
  scene_.dt = top.Positive("dt", scene_.dt);
  if (scene_.duration / scene_.dt > kMaxSteps)
    FailAt("dt", "duration / dt = " + Num(scene_.duration / scene_.dt) +
                     " steps exceeds the limit of 1e9 steps");
  {
    // a whole number of steps, at least one: the run simulates exactly `duration`
    const double dt = scene_.dt, duration = scene_.duration;
    const double steps = std::round(duration / dt);
    if (duration / dt < 1.0 - kStepTolerance)
      duration_ref.Fail("duration = " + Num(duration) + " s is shorter than one step of dt = " +
                        Num(dt) + " s: the shortest valid duration is " + Num(dt) + " s");
    if (!(std::abs(steps * dt - duration) <= kStepTolerance * duration)) {
      const double below = std::max(1.0, std::floor(duration / dt));
      const double above = std::max(below + 1.0, std::ceil(duration / dt));
      duration_ref.Fail("duration = " + Num(duration) +
                        " s is not a whole number of steps of dt = " + Num(dt) + " s (" +
                        Short(duration / dt) + " steps): the nearest valid durations are " +
                        Short(below * dt) + " s and " + Short(above * dt) + " s (or change dt)");
    }
  }
  if (const std::optional<Ref> seed = top.Get("seed")) scene_.seed = yaml::ReadUnsigned(*seed);
  scene_.inside_tolerance = top.NonNegative("inside_tolerance", scene_.inside_tolerance);

  ReadPhysics(Section(top, "physics"));
  ReadMonitor(Section(top, "monitor"));
  ReadOutput(Section(top, "output"));
  ReadRender(Section(top, "render"));
  ReadRobots(top.Require("robots"));
  ReadRegion(top.Require("region"));
  ReadController(Section(top, "controller"));
  ReadDisturbance(Section(top, "disturbance"));
  ReadObstacles(top.Get("obstacles"));
  Validate();
  CheckFinite();

  std::vector<std::string> comments = {
      "regiontrack resolved scene: every default filled in, every random draw made",
      "source: " + source_};
  for (const std::string& o : overrides_) comments.push_back("override: " + o);
  scene_.resolved_yaml = yaml::Emit(Resolve(), comments);
  return scene_;
}

void SceneCompiler::ReadPhysics(const Ref& ref) {
  const MapReader m(ref, {"gravity", "contacts"});
  scene_.physics.gravity = m.Number("gravity", scene_.physics.gravity);
  if (dim_ == 2 && scene_.physics.gravity != 0.0)
    FailAt("physics.gravity",
           "must be 0 in a 2D scene (gravity acts along -z), got " + Num(scene_.physics.gravity));
  scene_.physics.contacts = m.Bool("contacts", scene_.physics.contacts);
}

void SceneCompiler::ReadMonitor(const Ref& ref) {
  const MapReader m(ref, {"check_every", "bounds"});
  if (const std::optional<Ref> every = m.Get("check_every"))
    scene_.monitor.check_every = static_cast<int>(yaml::ReadInteger(*every, 1, INT_MAX));
  scene_.monitor.bounds = m.Positive("bounds", scene_.monitor.bounds);
}

void SceneCompiler::ReadOutput(const Ref& ref) {
  const MapReader m(ref, {"record_every"});
  if (const std::optional<Ref> every = m.Get("record_every"))
    scene_.output.record_every = static_cast<int>(yaml::ReadInteger(*every, 1, INT_MAX));
}

void SceneCompiler::ReadRender(const Ref& ref) {
  const MapReader m(ref, {"camera", "orbit_period", "trail_seconds"});
  if (const std::optional<Ref> camera = m.Get("camera"))
    scene_.render.camera = yaml::ReadChoice(*camera, {"fixed", "orbit", "follow"});
  scene_.render.orbit_period = m.Positive("orbit_period", scene_.render.orbit_period);
  scene_.render.trail_seconds = m.NonNegative("trail_seconds", scene_.render.trail_seconds);
}

void SceneCompiler::ReadRobots(const Ref& ref) {
  const MapReader m(ref, {"layout", "radius", "mass", "damping", "max_force"});
  const RobotSpec defaults;
  const double radius = m.Positive("radius", defaults.radius);
  ReadLayout(m.Require("layout"), radius);
  const std::vector<double> mass = ReadPerRobot(m.Get("mass"), defaults.mass, true, kMassStream);
  const std::vector<double> damping =
      ReadPerRobot(m.Get("damping"), defaults.damping, false, kDampingStream);
  max_force_ = ReadPerRobot(m.Get("max_force"), std::numeric_limits<double>::infinity(), true,
                            kMaxForceStream);
  scene_.robots.resize(positions_.size());
  for (size_t i = 0; i < positions_.size(); ++i) {
    RobotSpec& robot = scene_.robots[i];
    robot.position = positions_[i];
    robot.velocity = velocities_[i];
    robot.radius = radius;
    robot.mass = mass[i];
    robot.damping = damping[i];
  }
}

void SceneCompiler::ReadLayout(const Ref& ref, double radius) {
  if (!ref.IsMap()) ref.Fail("expected a map with a type (grid, list or random)");
  const Node* type_node = ref.node->Find("type");
  if (!type_node)
    yaml::Fail(ref.node->where, ChildPath(ref.path, "type"),
               "required key is missing (grid, list or random)");
  const std::string type =
      yaml::ReadChoice(Ref{type_node, ChildPath(ref.path, "type")}, {"grid", "list", "random"});
  const int dim = dim_;

  if (type == "grid") {
    const MapReader m(ref, {"type", "counts", "spacing", "center", "jitter"});
    const Ref counts_ref = m.Require("counts");
    const std::vector<Ref> count_items = yaml::ReadList(counts_ref);
    if (count_items.size() != static_cast<size_t>(dim))
      counts_ref.Fail("expected " + std::to_string(dim) + " counts (" +
                      (dim == 2 ? "[nx, ny]" : "[nx, ny, nz]") + "), got " +
                      std::to_string(count_items.size()));
    int64_t counts[3] = {1, 1, 1};
    int64_t total = 1;
    for (int k = 0; k < dim; ++k) {
      counts[k] = yaml::ReadInteger(count_items[k], 1, kMaxRobots);
      total *= counts[k];
      if (total > kMaxRobots)
        counts_ref.Fail("places more than " + std::to_string(kMaxRobots) + " robots");
    }
    CheckRobotCount(total, counts_ref);
    Vec3 spacing = Vec3::Zero();
    const Ref spacing_ref = m.Require("spacing");
    if (spacing_ref.IsScalar()) {
      spacing.setConstant(yaml::ReadPositive(spacing_ref));
    } else {
      spacing = yaml::ReadVector(spacing_ref, dim);
      const std::vector<Ref> items = yaml::ReadList(spacing_ref);
      for (int k = 0; k < dim; ++k)
        if (!(spacing[k] > 0.0)) items[k].Fail("must be > 0, got " + Num(spacing[k]));
    }
    const std::optional<Ref> center_ref = m.Get("center");
    const Vec3 center = center_ref ? yaml::ReadVector(*center_ref, dim) : Vec3::Zero();
    const double jitter = m.NonNegative("jitter", 0.0);

    // x fastest, then y, then z; the grid is centred on `center`
    SplitMix64 rng(DeriveSeed(scene_.seed, kJitterStream));
    for (int64_t iz = 0; iz < counts[2]; ++iz)
      for (int64_t iy = 0; iy < counts[1]; ++iy)
        for (int64_t ix = 0; ix < counts[0]; ++ix) {
          const int64_t index[3] = {ix, iy, iz};
          Vec3 p = Vec3::Zero();
          for (int k = 0; k < dim; ++k)
            p[k] = center[k] +
                   (static_cast<double>(index[k]) - 0.5 * static_cast<double>(counts[k] - 1)) *
                       spacing[k];
          if (jitter > 0.0)
            for (int k = 0; k < dim; ++k) p[k] += rng.Uniform(-jitter, jitter);
          positions_.push_back(p);
        }
    velocities_.assign(positions_.size(), Vec3::Zero());
    robot_paths_.assign(positions_.size(), ref.path);
  } else if (type == "list") {
    const MapReader m(ref, {"type", "positions", "velocities"});
    const Ref positions_ref = m.Require("positions");
    CheckRobotCount(static_cast<int64_t>(yaml::ReadList(positions_ref, 1).size()), positions_ref);
    for (const Ref& item : yaml::ReadList(positions_ref, 1)) {
      positions_.push_back(yaml::ReadVector(item, dim));
      robot_paths_.push_back(item.path);
    }
    if (static_cast<int64_t>(positions_.size()) > kMaxRobots)
      m.Require("positions").Fail("lists more than " + std::to_string(kMaxRobots) + " robots");
    if (const std::optional<Ref> velocities = m.Get("velocities")) {
      const std::vector<Ref> items = yaml::ReadList(*velocities);
      if (items.size() != positions_.size())
        velocities->Fail("has " + std::to_string(items.size()) + " entries, positions has " +
                         std::to_string(positions_.size()));
      for (const Ref& item : items) velocities_.push_back(yaml::ReadVector(item, dim));
    } else {
      velocities_.assign(positions_.size(), Vec3::Zero());
    }
  } else {
    const MapReader m(ref, {"type", "count", "box_min", "box_max", "min_spacing"});
    const Ref count_ref = m.Require("count");
    const int64_t count = yaml::ReadInteger(count_ref, 1, kMaxRobots);
    CheckRobotCount(count, count_ref);
    const Vec3 box_min = yaml::ReadVector(m.Require("box_min"), dim);
    const Ref box_max_ref = m.Require("box_max");
    const Vec3 box_max = yaml::ReadVector(box_max_ref, dim);
    for (int k = 0; k < dim; ++k)
      if (!(box_max[k] >= box_min[k]))
        box_max_ref.Fail("must be >= box_min on every axis (" + AxisName(k) + ": " +
                         Num(box_max[k]) + " < " + Num(box_min[k]) + ")");
    double min_spacing = 2.0 * radius;
    if (const std::optional<Ref> spacing_ref = m.Get("min_spacing")) {
      min_spacing = yaml::ReadPositive(*spacing_ref);
      if (!(min_spacing >= 2.0 * radius))
        spacing_ref->Fail("must be >= 2 * robots.radius = " + Num(2.0 * radius) + ", got " +
                          Num(min_spacing));
    }

    // rejection sampling, accepted points hashed into cells of size min_spacing
    SplitMix64 rng(DeriveSeed(scene_.seed, kRandomLayoutStream));
    std::unordered_map<uint64_t, std::vector<int>> cells;
    auto cell_of = [&](const Vec3& p, int k) {
      return static_cast<int64_t>(std::clamp(std::floor(p[k] / min_spacing), -1.0e15, 1.0e15));
    };
    auto key_of = [](int64_t cx, int64_t cy, int64_t cz) {
      return static_cast<uint64_t>(cx) * 0x9e3779b97f4a7c15ULL ^
             static_cast<uint64_t>(cy) * 0xc2b2ae3d27d4eb4fULL ^
             static_cast<uint64_t>(cz) * 0x165667b19e3779f9ULL;
    };
    const int zr = dim == 3 ? 1 : 0;
    for (int64_t i = 0; i < count; ++i) {
      bool placed = false;
      for (int attempt = 0; attempt < kPlacementTries && !placed; ++attempt) {
        Vec3 p = Vec3::Zero();
        for (int k = 0; k < dim; ++k) p[k] = rng.Uniform(box_min[k], box_max[k]);
        const int64_t c[3] = {cell_of(p, 0), cell_of(p, 1), dim == 3 ? cell_of(p, 2) : 0};
        bool free = true;
        for (int64_t dx = -1; dx <= 1 && free; ++dx)
          for (int64_t dy = -1; dy <= 1 && free; ++dy)
            for (int64_t dz = -zr; dz <= zr && free; ++dz) {
              const auto it = cells.find(key_of(c[0] + dx, c[1] + dy, c[2] + dz));
              if (it == cells.end()) continue;
              for (int j : it->second)
                if ((p - positions_[j]).norm() < min_spacing) {
                  free = false;
                  break;
                }
            }
        if (!free) continue;
        cells[key_of(c[0], c[1], c[2])].push_back(static_cast<int>(positions_.size()));
        positions_.push_back(p);
        placed = true;
      }
      if (!placed)
        ref.Fail("could not place robot " + std::to_string(i) + " of " + std::to_string(count) +
                 " at least min_spacing = " + Num(min_spacing) + " m from the others after " +
                 std::to_string(kPlacementTries) + " tries: enlarge the box or lower count");
    }
    velocities_.assign(positions_.size(), Vec3::Zero());
    robot_paths_.assign(positions_.size(), ref.path);
  }
}

std::vector<double> SceneCompiler::ReadPerRobot(const std::optional<Ref>& ref, double fallback,
                                                bool positive, uint64_t stream) const {
  const size_t n = positions_.size();
  if (!ref) return std::vector<double>(n, fallback);
  auto check = [&](double value, const Ref& at) {
    if (positive ? !(value > 0.0) : !(value >= 0.0))
      at.Fail(std::string(positive ? "must be > 0" : "must be >= 0") + ", got " + Num(value));
    return value;
  };
  if (ref->IsScalar()) return std::vector<double>(n, check(yaml::ReadNumber(*ref), *ref));
  if (ref->IsMap()) {
    const MapReader m(*ref, {"uniform"});
    const Ref range_ref = m.Require("uniform");
    const std::vector<double> range = yaml::ReadNumberList(range_ref);
    if (range.size() != 2)
      range_ref.Fail("expected [lo, hi], got " + std::to_string(range.size()) + " entries");
    check(range[0], yaml::ReadList(range_ref)[0]);
    if (!(range[1] >= range[0])) range_ref.Fail("needs lo <= hi");
    SplitMix64 rng(DeriveSeed(scene_.seed, stream));
    std::vector<double> out(n);
    for (double& v : out) v = rng.Uniform(range[0], range[1]);
    return out;
  }
  if (ref->IsSequence()) {
    const std::vector<Ref> items = yaml::ReadList(*ref);
    if (items.size() != n)
      ref->Fail("has " + std::to_string(items.size()) + " entries but the layout places " +
                std::to_string(n) + " robots");
    std::vector<double> out;
    for (const Ref& item : items) out.push_back(check(yaml::ReadNumber(item), item));
    return out;
  }
  ref->Fail("expected a number, {uniform: [lo, hi]} or a list with one value per robot, got " +
            yaml::Describe(*ref->node));
}

void SceneCompiler::ReadRegion(const Ref& ref) {
  const MapReader m(ref, {"rows", "motion"});
  scene_.controller.region.dim = dim_;
  for (const Ref& row : yaml::ReadList(m.Require("rows"), 1)) ReadRow(row);
  ReadMotion(m.Get("motion") ? *m.Get("motion") : Ref{&empty_, ChildPath(ref.path, "motion")});
}

void SceneCompiler::ReadRow(const Ref& ref) {
  if (!ref.IsMap()) ref.Fail("expected a map with a shape, got " + yaml::Describe(*ref.node));
  const Node* shape_node = ref.node->Find("shape");
  const std::string shape_path = ChildPath(ref.path, "shape");
  if (!shape_node) yaml::Fail(ref.node->where, shape_path, "required key is missing");
  const std::string shape = yaml::ReadChoice(
      Ref{shape_node, shape_path},
      {"ellipse", "ellipsoid", "superellipse", "superellipsoid", "halfspace", "annulus"});
  const int dim = dim_;
  auto positive_vector = [&](const Ref& vector_ref) {
    const Vec3 v = yaml::ReadVector(vector_ref, dim, 1.0);
    const std::vector<Ref> items = yaml::ReadList(vector_ref);
    for (int k = 0; k < dim; ++k)
      if (!(v[k] > 0.0)) items[k].Fail("must be > 0, got " + Num(v[k]));
    return v;
  };
  auto read_center = [&](const MapReader& m) {
    const std::optional<Ref> center = m.Get("center");
    return center ? yaml::ReadVector(*center, dim) : Vec3::Zero();
  };

  std::vector<RegionRow> rows;
  Node canonical = Node::Map();
  canonical.Add("shape", yaml::WordNode(shape));
  if (shape == "halfspace") {
    const MapReader m(ref, {"shape", "normal", "offset", "center"});
    const Ref normal_ref = m.Require("normal");
    const Vec3 normal = yaml::ReadVector(normal_ref, dim);
    if (!(normal.norm() > 0.0)) normal_ref.Fail("must be a non-zero vector");
    const double offset = m.Number("offset", 0.0);
    const Vec3 center = read_center(m);
    rows.push_back(MakeHalfSpace(center, normal, offset));
    canonical.Add("normal", yaml::VectorNode(normal, dim));
    canonical.Add("offset", yaml::NumberNode(offset));
    canonical.Add("center", yaml::VectorNode(center, dim));
  } else if (shape == "annulus") {
    const MapReader m(ref, {"shape", "inner", "outer", "center"});
    const Ref inner_ref = m.Require("inner");
    const Vec3 inner = positive_vector(inner_ref);
    const Vec3 outer = positive_vector(m.Require("outer"));
    for (int k = 0; k < dim; ++k)
      if (!(inner[k] < outer[k]))
        inner_ref.Fail("must be smaller than outer on every axis (" + AxisName(k) + ": " +
                       Num(inner[k]) + " >= " + Num(outer[k]) + ")");
    const Vec3 center = read_center(m);
    rows = MakeAnnulus(center, inner, outer);
    canonical.Add("inner", yaml::VectorNode(inner, dim));
    canonical.Add("outer", yaml::VectorNode(outer, dim));
    canonical.Add("center", yaml::VectorNode(center, dim));
  } else {
    const bool super = shape.rfind("super", 0) == 0;
    const MapReader m(
        ref, super ? std::vector<std::string>{"shape", "semi_axes", "exponent", "center", "outside"}
                   : std::vector<std::string>{"shape", "semi_axes", "center", "outside"});
    const Vec3 semi_axes = positive_vector(m.Require("semi_axes"));
    const double exponent = super ? yaml::ReadNumber(m.Require("exponent")) : 2.0;
    const Vec3 center = read_center(m);
    const bool outside = m.Bool("outside", false);
    RegionRow row =
        super ? MakeSuperellipsoid(center, semi_axes, exponent) : MakeEllipsoid(center, semi_axes);
    row.outside = outside;
    rows.push_back(row);
    canonical.Add("semi_axes", yaml::VectorNode(semi_axes, dim));
    if (super) canonical.Add("exponent", yaml::NumberNode(exponent));
    canonical.Add("center", yaml::VectorNode(center, dim));
    canonical.Add("outside", yaml::BoolNode(outside));
  }
  for (size_t k = 0; k < rows.size(); ++k) {
    scene_.controller.region.rows.push_back(rows[k]);
    row_owner_.push_back(static_cast<int>(row_nodes_.size()));
    row_axes_key_.push_back(shape == "annulus" ? (k == 0 ? "outer" : "inner") : "semi_axes");
  }
  row_nodes_.push_back(std::move(canonical));
}

void SceneCompiler::ReadMotion(const Ref& ref) {
  const MapReader m(ref, {"origin", "rotation", "axis", "scale", "shear"});
  RegionMotion& motion = scene_.controller.motion;
  motion.dim = dim_;
  auto to_list = [](const std::vector<ParsedTf>& tfs) {
    Node node = Node::Sequence(true);
    for (const ParsedTf& tf : tfs) node.items.push_back(tf.canonical);
    return node;
  };

  const std::vector<ParsedTf> origin =
      ReadAxes(m.Get("origin"), dim_, 0.0, false, "one time function per axis");
  for (int k = 0; k < dim_; ++k) motion.origin[k] = origin[k].fn;
  origin_node_ = to_list(origin);

  if (const std::optional<Ref> rotation = m.Get("rotation")) {
    ParsedTf tf = ReadTimeFunction(*rotation);
    motion.rotation_angle = tf.fn;
    rotation_node_ = tf.canonical;
  } else {
    motion.rotation_angle = TimeFunction::Constant(0.0);
    rotation_node_ = yaml::NumberNode(0.0);
  }

  const std::optional<Ref> axis_ref = m.Get("axis");
  if (dim_ == 2) {
    if (axis_ref) axis_ref->Fail("is for 3D scenes only (a 2D region rotates about z)");
  } else {
    const Vec3 axis = axis_ref ? yaml::ReadVector(*axis_ref, 3) : Vec3::UnitZ();
    if (!(axis.norm() > 0.0)) axis_ref->Fail("must be a non-zero vector");
    motion.rotation_axis = axis / axis.norm();
    axis_node_ = yaml::VectorNode(axis, 3);
  }

  const std::vector<ParsedTf> scale = ReadAxes(m.Get("scale"), dim_, 1.0, true,
                                               "one time function per axis, or one for every axis");
  for (int k = 0; k < dim_; ++k) motion.scale[k] = scale[k].fn;
  scale_node_ = to_list(scale);

  const size_t shear_count = dim_ == 2 ? 1 : 3;
  const std::vector<ParsedTf> shear =
      ReadAxes(m.Get("shear"), shear_count, 0.0, false, dim_ == 2 ? "[xy]" : "[xy, xz, yz]");
  for (size_t k = 0; k < shear_count; ++k) motion.shear[k] = shear[k].fn;
  shear_node_ = to_list(shear);
}

std::vector<SceneCompiler::ParsedTf> SceneCompiler::ReadAxes(const std::optional<Ref>& ref,
                                                             size_t count, double fallback,
                                                             bool allow_uniform,
                                                             const std::string& what) const {
  if (!ref)
    return std::vector<ParsedTf>(
        count, ParsedTf{TimeFunction::Constant(fallback), yaml::NumberNode(fallback)});
  if (ref->IsSequence()) {
    const std::vector<Ref> items = yaml::ReadList(*ref);
    if (items.size() != count)
      ref->Fail("expected " + std::to_string(count) + (count == 1 ? " entry" : " entries") + " (" +
                what + "), got " + std::to_string(items.size()));
    std::vector<ParsedTf> out;
    for (const Ref& item : items) out.push_back(ReadTimeFunction(item));
    return out;
  }
  if (!allow_uniform)
    ref->Fail("expected a list of " + std::to_string(count) + " (" + what + "), got " +
              yaml::Describe(*ref->node));
  return std::vector<ParsedTf>(count, ReadTimeFunction(*ref));
}

SceneCompiler::ParsedTf SceneCompiler::ReadTimeFunction(const Ref& ref) const {
  if (!ref.IsSequence()) return ReadTerm(ref);
  // a list is the sum of its terms
  ParsedTf sum{TimeFunction(), Node::Sequence(true)};
  const std::vector<Ref> items = yaml::ReadList(ref, 1);
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].IsSequence())
      items[i].Fail("a sum of time functions is one flat list (no nested lists)");
    ParsedTf term = ReadTerm(items[i]);
    sum.fn = i == 0 ? term.fn : sum.fn + term.fn;
    sum.canonical.items.push_back(std::move(term.canonical));
  }
  return sum;
}

SceneCompiler::ParsedTf SceneCompiler::ReadTerm(const Ref& ref) const {
  if (ref.IsScalar()) {
    const double value = yaml::ReadNumber(ref);
    return {TimeFunction::Constant(value), yaml::NumberNode(value)};
  }
  if (!ref.IsMap())
    ref.Fail(
        "expected a time function (a number, {ramp: ...}, {sinusoid: ...}, {smooth_step: ...}, "
        "{spline: ...} or a list of these), got " +
        yaml::Describe(*ref.node));
  yaml::CheckKeys(ref, {"ramp", "sinusoid", "smooth_step", "spline"});
  if (ref.node->entries.size() != 1)
    ref.Fail(
        "a time function map has exactly one key (ramp, sinusoid, smooth_step or spline); "
        "add terms with a list");
  const std::string kind = ref.node->entries[0].key;
  const Ref body{&ref.node->entries[0].value, ChildPath(ref.path, kind)};
  Node fields = Node::Map(true);
  auto term = [&](TimeFunction fn) {
    Node canonical = Node::Map(true);
    canonical.Add(kind, std::move(fields));
    return ParsedTf{std::move(fn), std::move(canonical)};
  };

  if (kind == "ramp") {
    const MapReader m(body, {"initial", "rate"});
    const double initial = m.Number("initial", 0.0);
    const double rate = yaml::ReadNumber(m.Require("rate"));
    fields.Add("initial", yaml::NumberNode(initial));
    fields.Add("rate", yaml::NumberNode(rate));
    return term(TimeFunction::Ramp(initial, rate));
  }
  if (kind == "sinusoid") {
    const MapReader m(body, {"offset", "amplitude", "frequency_hz", "phase"});
    const double offset = m.Number("offset", 0.0);
    const double amplitude = yaml::ReadNumber(m.Require("amplitude"));
    const double frequency = yaml::ReadNonNegative(m.Require("frequency_hz"));
    const double phase = m.Number("phase", 0.0);
    fields.Add("offset", yaml::NumberNode(offset));
    fields.Add("amplitude", yaml::NumberNode(amplitude));
    fields.Add("frequency_hz", yaml::NumberNode(frequency));
    fields.Add("phase", yaml::NumberNode(phase));
    return term(TimeFunction::Sinusoid(offset, amplitude, frequency, phase));
  }
  if (kind == "smooth_step") {
    const MapReader m(body, {"from", "to", "t0", "t1"});
    const double from = yaml::ReadNumber(m.Require("from"));
    const double to = yaml::ReadNumber(m.Require("to"));
    const double t0 = yaml::ReadNumber(m.Require("t0"));
    const Ref t1_ref = m.Require("t1");
    const double t1 = yaml::ReadNumber(t1_ref);
    fields.Add("from", yaml::NumberNode(from));
    fields.Add("to", yaml::NumberNode(to));
    fields.Add("t0", yaml::NumberNode(t0));
    fields.Add("t1", yaml::NumberNode(t1));
    try {
      return term(TimeFunction::SmoothStep(from, to, t0, t1));
    } catch (const ValidationError& e) {
      t1_ref.Fail(e.what());
    }
  }
  // spline
  const MapReader m(body, {"times", "values"});
  const Ref times_ref = m.Require("times");
  const Ref values_ref = m.Require("values");
  const std::vector<double> times = yaml::ReadNumberList(times_ref);
  const std::vector<double> values = yaml::ReadNumberList(values_ref);
  fields.Add("times", yaml::NumberListNode(times));
  fields.Add("values", yaml::NumberListNode(values));
  try {
    return term(TimeFunction::Spline(times, values));
  } catch (const ValidationError& e) {
    (e.parameter == "values" ? values_ref : times_ref).Fail(e.what());
  }
}

void SceneCompiler::ReadController(const Ref& ref) {
  const MapReader m(ref,
                    {"type", "k_g", "alpha", "k_p", "R", "r", "k_s", "k_beta", "k_delta", "k_theta",
                     "theta_hat0", "beta_hat0", "delta0", "saturation", "collision_potential",
                     "region_smoothing", "region_smoothing_width", "obstacle"});
  ControllerModel& model = scene_.controller;
  model.dim = dim_;
  if (const std::optional<Ref> type = m.Get("type"))
    model.kind = ParseControllerKind(yaml::ReadChoice(*type, {"proposed", "conventional"}));
  RobotGains& g = gains_;
  g.k_g = m.Number("k_g", g.k_g);
  g.alpha = m.Number("alpha", g.alpha);
  g.k_p = m.Number("k_p", g.k_p);
  g.R = m.Number("R", g.R);
  g.r = m.Number("r", g.r);
  g.k_s = m.Number("k_s", g.k_s);
  g.k_beta = m.Number("k_beta", g.k_beta);
  g.k_delta = m.Number("k_delta", g.k_delta);
  g.k_theta = m.Number("k_theta", g.k_theta);
  if (const std::optional<Ref> theta = m.Get("theta_hat0")) {
    const std::vector<double> values = yaml::ReadNumberList(*theta);
    if (values.size() != 2)
      theta->Fail("expected 2 entries [M_hat kg, eta_hat N s/m], got " +
                  std::to_string(values.size()));
    g.theta_hat0 = Vec2(values[0], values[1]);
  }
  g.beta_hat0 = m.Number("beta_hat0", g.beta_hat0);
  g.delta0 = m.Number("delta0", g.delta0);
  if (const std::optional<Ref> obstacle = m.Get("obstacle")) ReadObstacleGains(*obstacle);
  model.gains.assign(positions_.size(), g);
  for (size_t i = 0; i < model.gains.size(); ++i) model.gains[i].max_force = max_force_[i];
  model.gravity = scene_.physics.gravity;
  // actuator limits and smooth potentials (docs/saturation.md, docs/smooth_potentials.md)
  if (const std::optional<Ref> mode = m.Get("saturation"))
    model.saturation = ParseSaturationMode(yaml::ReadChoice(*mode, {"none", "freeze_adaptation"}));
  if (const std::optional<Ref> kind = m.Get("collision_potential"))
    model.collision_potential =
        ParseCollisionPotential(yaml::ReadChoice(*kind, {"paper", "smooth"}));
  if (const std::optional<Ref> smoothing = m.Get("region_smoothing"))
    model.region_smoothing =
        ParseRegionSmoothing(yaml::ReadChoice(*smoothing, {"paper", "cubic_blend"}));
  model.region_smoothing_width = m.Positive("region_smoothing_width", model.region_smoothing_width);
}

void SceneCompiler::ReadDisturbance(const Ref& ref) {
  const MapReader m(ref,
                    {"type", "bound", "direction", "t_start", "t_end", "frequencies_hz", "weights",
                     "random_phase", "components", "frequency_min_hz", "frequency_max_hz"});
  DisturbanceSpec& d = scene_.disturbance;
  if (const std::optional<Ref> type = m.Get("type"))
    d.kind = ParseDisturbanceKind(
        yaml::ReadChoice(*type, {"none", "constant", "step", "sinusoid", "random"}));
  d.bound = m.Number("bound", d.bound);
  if (const std::optional<Ref> direction = m.Get("direction")) {
    if (direction->IsSequence()) {
      d.random_direction = false;
      d.direction = yaml::ReadVector(*direction, dim_);
    } else if (direction->IsScalar() && direction->node->scalar == "random") {
      d.random_direction = true;
    } else {
      direction->Fail("expected 'random' or a vector of " + std::to_string(dim_) +
                      " numbers, got " + yaml::Describe(*direction->node));
    }
  }
  d.t_start = m.Number("t_start", d.t_start);
  d.t_end = m.Number("t_end", d.t_end);
  if (const std::optional<Ref> f = m.Get("frequencies_hz"))
    d.frequencies_hz = yaml::ReadNumberList(*f);
  if (const std::optional<Ref> w = m.Get("weights")) d.weights = yaml::ReadNumberList(*w);
  d.random_phase = m.Bool("random_phase", d.random_phase);
  if (const std::optional<Ref> c = m.Get("components"))
    d.components = static_cast<int>(yaml::ReadInteger(*c, 1, kMaxDisturbanceComponents));
  d.frequency_min_hz = m.Number("frequency_min_hz", d.frequency_min_hz);
  d.frequency_max_hz = m.Number("frequency_max_hz", d.frequency_max_hz);
}

// ---- obstacles ----

void SceneCompiler::ReadObstacleGains(const Ref& ref) {
  const MapReader m(ref, {"k", "R", "r", "potential", "smoothing_width"});
  ObstacleGains& g = scene_.controller.obstacles.gains;
  g.k = m.Positive("k", g.k);
  g.R = m.Positive("R", g.R);
  g.r = m.Positive("r", g.r);
  // the smooth (C2) barrier and distance, docs/obstacles.md section 2a
  if (const std::optional<Ref> kind = m.Get("potential"))
    g.potential = ParseObstaclePotential(yaml::ReadChoice(*kind, {"paper", "smooth"}));
  g.smoothing_width = m.Positive("smoothing_width", g.smoothing_width);
  if (!(g.r < g.R))
    FailAt(ChildPath(ref.path, "r"), "must be smaller than R = " + Num(g.R) + ", got " + Num(g.r));
}

void SceneCompiler::ReadObstacles(const std::optional<Ref>& ref) {
  ObstacleField& field = scene_.controller.obstacles;
  if (!ref) return;
  const std::vector<Ref> items = yaml::ReadList(*ref);
  for (const Ref& item : items) {
    Node canonical = Node::Map(true);
    field.obstacles.push_back(ReadObstacle(item, canonical));
    obstacle_nodes_.push_back(std::move(canonical));
    obstacle_paths_.push_back(item.path);
  }
  field.robot_radius.clear();
  for (const RobotSpec& robot : scene_.robots) field.robot_radius.push_back(robot.radius);
}

Obstacle SceneCompiler::ReadObstacle(const Ref& ref, Node& canonical) {
  if (!ref.IsMap()) ref.Fail("expected a map with a shape, got " + yaml::Describe(*ref.node));
  const Node* shape_node = ref.node->Find("shape");
  if (!shape_node)
    yaml::Fail(ref.node->where, ChildPath(ref.path, "shape"), "required key is missing");
  const Ref shape_ref{shape_node, ChildPath(ref.path, "shape")};
  const std::string shape =
      yaml::ReadChoice(shape_ref, {"sphere", "box", "capsule", "polygon", "mesh"});
  static const std::map<std::string, std::vector<std::string>> kKeys = {
      {"sphere", {"shape", "center", "radius", "motion"}},
      {"box", {"shape", "center", "half_extents", "rotation", "motion"}},
      {"capsule", {"shape", "from", "to", "radius", "motion"}},
      {"polygon", {"shape", "vertices", "motion"}},
      {"mesh", {"shape", "file", "obj", "motion"}}};
  const MapReader m(ref, kKeys.at(shape));
  Obstacle o;
  o.dim = dim_;
  canonical.Add("shape", yaml::WordNode(shape));
  auto vector = [&](const std::string& key) {
    const Vec3 v = yaml::ReadVector(m.Require(key), dim_);
    canonical.Add(key, yaml::VectorNode(v, dim_));
    return v;
  };
  auto positive = [&](const std::string& key) {
    const double v = yaml::ReadPositive(m.Require(key));
    canonical.Add(key, yaml::NumberNode(v));
    return v;
  };
  if (shape == "sphere") {
    o.shape = ObstacleShape::kSphere;
    o.center = vector("center");
    o.radius = positive("radius");
  } else if (shape == "box") {
    o.shape = ObstacleShape::kBox;
    o.center = vector("center");
    const Ref h_ref = m.Require("half_extents");
    o.half_extents = yaml::ReadVector(h_ref, dim_);
    for (int k = 0; k < dim_; ++k)
      if (!(o.half_extents[k] > 0.0))
        h_ref.Fail("must be > 0 on every axis (" + AxisName(k) + ": " + Num(o.half_extents[k]) +
                   ")");
    canonical.Add("half_extents", yaml::VectorNode(o.half_extents, dim_));
    const std::optional<Ref> rotation = m.Get("rotation");
    if (dim_ == 2) {
      const double angle = rotation ? yaml::ReadNumber(*rotation) : 0.0;
      o.orientation = AxisAngleRotation(Vec3::UnitZ(), angle);
      canonical.Add("rotation", yaml::NumberNode(angle));
    } else {
      Vec3 axis = Vec3::UnitZ();
      double angle = 0.0;
      if (rotation) {
        if (!rotation->IsMap())
          rotation->Fail("in 3D, expected {axis: [x, y, z], angle: rad}, got " +
                         yaml::Describe(*rotation->node));
        const MapReader r(*rotation, {"axis", "angle"});
        const Ref axis_ref = r.Require("axis");
        axis = yaml::ReadVector(axis_ref, 3);
        if (!(axis.norm() > 0.0)) axis_ref.Fail("must be a non-zero vector");
        angle = yaml::ReadNumber(r.Require("angle"));
      }
      o.orientation = AxisAngleRotation(axis / axis.norm(), angle);
      Node r = Node::Map(true);
      r.Add("axis", yaml::VectorNode(axis, 3));
      r.Add("angle", yaml::NumberNode(angle));
      canonical.Add("rotation", std::move(r));
    }
  } else if (shape == "capsule") {
    o.shape = ObstacleShape::kCapsule;
    o.from = vector("from");
    o.to = vector("to");
    if (!((o.to - o.from).norm() > 0.0)) m.Require("to").Fail("must differ from 'from'");
    o.radius = positive("radius");
  } else if (shape == "polygon") {
    o.shape = ObstacleShape::kPolygon;
    const Ref v_ref = m.Require("vertices");
    if (dim_ != 2) shape_ref.Fail("a polygon is 2D only (use a box, capsule or mesh in 3D)");
    Node list = Node::Sequence(true);
    for (const Ref& item : yaml::ReadList(v_ref)) {
      const Vec3 v = yaml::ReadVector(item, 2);
      o.vertices.emplace_back(v.x(), v.y());
      list.items.push_back(yaml::VectorNode(v, 2));
    }
    if (!IsConvexCounterClockwise(o.vertices))
      v_ref.Fail("must be at least 3 vertices of a convex polygon in counter-clockwise order");
    canonical.Add("vertices", std::move(list));
  } else {
    o.shape = ObstacleShape::kMesh;
    ReadMesh(m, shape_ref, o, canonical);
  }

  // optional rigid motion: origin per axis, rotation angle, axis in 3D
  if (const std::optional<Ref> motion_ref = m.Get("motion")) {
    const MapReader mm(*motion_ref, {"origin", "rotation", "axis"});
    Node motion = Node::Map(true);
    const std::vector<ParsedTf> origin =
        ReadAxes(mm.Get("origin"), dim_, 0.0, false, "one time function per axis");
    Node origin_list = Node::Sequence(true);
    for (int k = 0; k < dim_; ++k) {
      o.motion.origin[k] = origin[k].fn;
      origin_list.items.push_back(origin[k].canonical);
    }
    motion.Add("origin", std::move(origin_list));
    if (const std::optional<Ref> rotation = mm.Get("rotation")) {
      ParsedTf tf = ReadTimeFunction(*rotation);
      o.motion.rotation_angle = tf.fn;
      motion.Add("rotation", std::move(tf.canonical));
    } else {
      motion.Add("rotation", yaml::NumberNode(0.0));
    }
    const std::optional<Ref> axis_ref = mm.Get("axis");
    if (dim_ == 2) {
      if (axis_ref) axis_ref->Fail("is for 3D scenes only (a 2D obstacle rotates about z)");
    } else {
      const Vec3 axis = axis_ref ? yaml::ReadVector(*axis_ref, 3) : Vec3::UnitZ();
      if (!(axis.norm() > 0.0)) axis_ref->Fail("must be a non-zero vector");
      o.motion.rotation_axis = axis / axis.norm();
      motion.Add("axis", yaml::VectorNode(axis, 3));
    }
    canonical.Add("motion", std::move(motion));
  }
  return o;
}

void SceneCompiler::ValidateObstacles() const {
  const ObstacleField& field = scene_.controller.obstacles;
  if (field.empty()) return;
  try {
    ValidateObstacleField(field, dim_, scene_.n_robots());
  } catch (const std::invalid_argument& e) {
    FailAt("obstacles", e.what());
  }
  // no robot starts within obstacle.r of an obstacle (at load time, every pair once)
  for (size_t k = 0; k < field.obstacles.size(); ++k) {
    const Obstacle& o = field.obstacles[k];
    const ObstaclePose pose = EvaluateObstaclePose(o, 0.0);
    for (int i = 0; i < scene_.n_robots(); ++i) {
      const double clearance =
          DistanceToObstacle(o, pose, positions_[i]).distance - scene_.robots[i].radius;
      if (clearance <= field.gains.r)
        FailAt(robot_paths_[i], "robot " + std::to_string(i) + " starts at clearance " +
                                    Num(clearance) + " m from obstacle " + std::to_string(k) +
                                    " (" + ObstacleShapeName(o.shape) + ", " + obstacle_paths_[k] +
                                    ") <= controller.obstacle.r = " + Num(field.gains.r) + " m");
    }
  }
}

void SceneCompiler::Validate() {
  ControllerModel& model = scene_.controller;
  // core's rules: each ValidationError says which parameter (and row) broke a rule, and
  // SceneKeyOf maps that to the scene key; the message text plays no part in the location
  auto fail = [&](const ValidationError& e) {
    std::string message = e.what();
    if (e.subject == ValidationSubject::kController && e.index >= 0)
      message = StripRobotSuffix(message);  // the scene's gains are shared by every robot
    if (e.subject == ValidationSubject::kRegion && e.index >= 0) {
      const size_t colon = message.find(": ");  // "region row N: " numbers core rows
      if (colon != std::string::npos) message = message.substr(colon + 2);
    }
    FailAt(SceneKeyOf(e, row_owner_, row_axes_key_), message);
  };
  try {
    ValidateRegion(model.region);
    ValidateMotion(model.motion);
  } catch (const ValidationError& e) {
    fail(e);
  }
  // region motion: a regular transform at t = 0
  try {
    (void)EvaluateMotion(model.motion, 0.0);
  } catch (const SingularTransformError& e) {
    std::string path = "region.motion";
    const size_t bracket = e.parameter.find("scale[");
    if (bracket != std::string::npos)
      path = ChildPath("region.motion.scale", std::string(1, e.parameter[bracket + 6]));
    FailAt(path, e.what());
  }
  try {
    ValidateControllerModel(model);
    ValidateDisturbance(scene_.disturbance, scene_.dim);
  } catch (const ValidationError& e) {
    fail(e);
  }

  ValidateObstacles();

  // initial robot states: a layout's numbers are within their bounds, the robots it places
  // (a grid's centre plus counts times spacing) must be too
  const int n = scene_.n_robots();
  const yaml::NumberBound world = BoundOf(Quantity::kLength);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < dim_; ++k)
      if (!(std::abs(positions_[i][k]) <= world.limit))
        FailAt(robot_paths_[i], "robot " + std::to_string(i) + " starts at " + AxisName(k) + " = " +
                                    Num(positions_[i][k]) +
                                    " m: every robot must start "
                                    "within \u00b1" +
                                    world.limit_text + " m (the bound on " + world.quantity + ")");
  for (int i = 0; i < n; ++i)
    if (!(positions_[i].norm() <= scene_.monitor.bounds))
      FailAt(robot_paths_[i],
             "robot " + std::to_string(i) + " starts " + Num(positions_[i].norm()) +
                 " m from the origin, beyond monitor.bounds = " + Num(scene_.monitor.bounds) +
                 " m");

  // no two robots overlap physically: world distance >= r_i + r_j
  double max_radius = 0.0;
  for (const RobotSpec& robot : scene_.robots) max_radius = std::max(max_radius, robot.radius);
  auto world_distance = [&](int i, int j) { return (positions_[i] - positions_[j]).norm(); };
  if (const auto pair = FirstClosePair(positions_, 2.0 * max_radius, dim_, [&](int i, int j) {
        return world_distance(i, j) < scene_.robots[i].radius + scene_.robots[j].radius;
      })) {
    const auto [i, j] = *pair;
    FailAt(robot_paths_[j],
           "robots " + std::to_string(i) + " and " + std::to_string(j) +
               " overlap: world distance " + Num(world_distance(i, j)) +
               " m < r_i + r_j = " + Num(scene_.robots[i].radius + scene_.robots[j].radius) + " m");
  }

  // no two robots start at T-distance <= r (outside the collision potential's domain)
  const RegionFrame frame = EvaluateMotion(model.motion, 0.0);
  std::vector<Vec3> T(n);
  for (int i = 0; i < n; ++i) T[i] = frame.A * (positions_[i] - frame.origin);
  CheckPairMemory(T);
  const double r = gains_.r;
  auto t_distance = [&](int i, int j) { return (T[i] - T[j]).norm(); };
  if (const auto pair =
          FirstClosePair(T, r, dim_, [&](int i, int j) { return t_distance(i, j) <= r; })) {
    const auto [i, j] = *pair;
    FailAt(robot_paths_[j],
           "robots " + std::to_string(i) + " and " + std::to_string(j) + " start at T-distance " +
               Num(t_distance(i, j)) + " <= controller.r = " + Num(r) +
               " (T = A(0) (x - x_o(0))): the collision potential is undefined there");
  }
}

void SceneCompiler::ReadMesh(const MapReader& m, const Ref& shape_ref, Obstacle& o,
                             Node& canonical) {
  // a file, or the OBJ text inline (what the resolved scene writes)
  const std::optional<Ref> file_ref = m.Get("file"), obj_ref = m.Get("obj");
  if (file_ref && obj_ref) obj_ref->Fail("a mesh is either a file or its OBJ text, not both");
  const Ref where = file_ref ? *file_ref : obj_ref ? *obj_ref : m.Require("file");
  if (dim_ != 3) shape_ref.Fail("a mesh is 3D only (use a polygon in 2D)");

  // the memory estimate bounds the triangles before they are stored (docs/reference/scenes.md)
  const double memory = MemoryBudgetBytes();
  const double used =
      kBytesBase + kBytesPerRobot * static_cast<double>(scene_.robots.size()) + mesh_bytes_;
  const size_t max_faces =
      used >= memory ? 0 : static_cast<size_t>(std::min((memory - used) / kBytesPerMeshFace, 1e15));

  std::string name = "the OBJ text";  // for messages
  auto at_line = [&](int line) {
    return file_ref ? " (" + o.mesh_file + ":" + std::to_string(line) + ")"
                    : " (line " + std::to_string(line) + " of the OBJ text)";
  };
  TriangleMesh mesh;
  std::vector<int> face_lines;  // the OBJ line of each triangle
  try {
    if (file_ref) {
      std::filesystem::path path(yaml::ReadString(*file_ref));
      if (path.is_relative()) path = std::filesystem::path(source_).parent_path() / path;
      o.mesh_file = path.string();
      name = "the mesh file '" + o.mesh_file + "'";
      mesh = ReadObjFile(o.mesh_file, max_faces, &face_lines);
    } else {
      mesh = ParseObj(yaml::ReadString(*obj_ref), max_faces, &face_lines);
    }
  } catch (const ObjFaceLimitError& e) {
    where.Fail(name + " has " + std::to_string(e.faces) + " triangles: a run needs about " +
               Gigabytes(used + kBytesPerMeshFace * static_cast<double>(e.faces)) + " (" +
               Num(kBytesPerMeshFace / 1000.0) + " kB per triangle), more than this machine's " +
               Gigabytes(memory) + " of memory: use a coarser mesh");
  } catch (const ObjError& e) {
    where.Fail(std::string(e.what()) + (e.line > 0 ? at_line(e.line) : ""));
  }
  mesh_bytes_ += kBytesPerMeshFace * static_cast<double>(mesh.faces.size());

  // within the world bound, a solid the load check and the run's checks agree on
  // (core/triangle_mesh.h), and convex (core/obstacle_mesh_check.h)
  const std::string mesh_name = file_ref ? "mesh '" + o.mesh_file + "'" : "mesh";
  CheckMeshWithinBound(mesh, mesh_name, where);
  int face = -1;
  if (const std::string problem = CheckClosed(mesh, &face); !problem.empty())
    where.Fail(mesh_name + " " + problem +
               (face >= 0 ? at_line(face_lines[static_cast<size_t>(face)]) : ""));
  if (const std::string convex = CheckConvex(mesh); !convex.empty())
    where.Fail(mesh_name + " " + convex +
               "; mesh obstacles must be convex, since above a concavity the distance's gradient "
               "flips and the barrier is not C1 (docs/obstacles.md section 1a): split the shape "
               "into convex meshes");

  // the resolved scene carries the mesh as OBJ text (its triangles after fanning, numbers that
  // read back to the same bits): it re-runs wherever it is copied
  std::string obj;
  for (const Vec3& v : mesh.vertices)
    obj += "v " + Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()) + "\n";
  for (const auto& f : mesh.faces)
    obj += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " +
           std::to_string(f[2] + 1) + "\n";
  canonical.flow = false;
  canonical.Add("obj", yaml::StringNode(obj));
  o.mesh = std::make_shared<TriangleMeshDistance>(std::move(mesh));
}

void SceneCompiler::CheckRobotCount(int64_t count, const Ref& at) const {
  const double estimate = kBytesBase + kBytesPerRobot * static_cast<double>(count);
  const double memory = MemoryBudgetBytes();
  if (estimate > memory)
    at.Fail("places " + std::to_string(count) + " robots: a run needs about " +
            Gigabytes(estimate) + " (" + Num(kBytesPerRobot / 1000.0) +
            " kB per robot), more than " + "this machine's " + Gigabytes(memory) +
            " of memory: lower the robot count here");
}

void SceneCompiler::CheckPairMemory(const std::vector<Vec3>& T) const {
  // Neighbour pairs within R at the start, bounded below without visiting pairs: two points in
  // one grid cell of side R / sqrt(dim) are within R of each other. O(N) hashing per grid; the
  // grid is also shifted by half a cell along every axis combination (a cluster split by a cell
  // boundary in one grid is whole in another), and the largest count is the bound.
  const double R = gains_.R;
  const double cell = R / std::sqrt(static_cast<double>(dim_));
  double extent = 0.0;
  for (const Vec3& p : T) extent = std::max(extent, p.cwiseAbs().maxCoeff());
  double pairs = 0.0;
  if (extent / cell < 1.0e15) {
    using Cell = std::array<int64_t, 3>;  // exact keys: a merged cell would overcount
    struct CellHash {
      size_t operator()(const Cell& c) const {
        return static_cast<size_t>(static_cast<uint64_t>(c[0]) * 0x9e3779b97f4a7c15ULL ^
                                   static_cast<uint64_t>(c[1]) * 0xc2b2ae3d27d4eb4fULL ^
                                   static_cast<uint64_t>(c[2]) * 0x165667b19e3779f9ULL);
      }
    };
    std::unordered_map<Cell, int64_t, CellHash> counts;
    counts.reserve(T.size());
    for (int shift = 0; shift < (1 << dim_); ++shift) {
      counts.clear();
      for (const Vec3& p : T) {
        Cell key = {0, 0, 0};
        for (int k = 0; k < dim_; ++k) {
          const double offset = (shift >> k) & 1 ? 0.5 : 0.0;
          key[k] = static_cast<int64_t>(std::floor(p[k] / cell + offset));
        }
        ++counts[key];
      }
      double in_cells = 0.0;
      for (const auto& [key, c] : counts)
        in_cells += 0.5 * static_cast<double>(c) * static_cast<double>(c - 1);
      pairs = std::max(pairs, in_cells);
    }
  }
  const double estimate = kBytesBase + kBytesPerRobot * static_cast<double>(T.size()) +
                          kBytesPerPair * pairs + mesh_bytes_;
  const double memory = MemoryBudgetBytes();
  if (estimate > memory)
    FailAt("controller.R",
           "controller.R = " + Num(R) + " puts at least " + Num(pairs) +
               " pairs of robots within sensing range at the start: a run needs at least " +
               Gigabytes(estimate) + ", more than this machine's " + Gigabytes(memory) +
               " of memory: lower controller.R (or the robot count)");
}

void SceneCompiler::CheckFinite() {
  // Numbers that are finite each but too large together (a centre near 1.8e308, a ramp of
  // 1e308 m/s) make derived quantities infinite: evaluate them where the run will.
  const ControllerModel& model = scene_.controller;
  const RegionMotion& motion = model.motion;
  constexpr int kSamples = 64;
  auto finite = [](const TimeSample& s) {
    return std::isfinite(s.value) && std::isfinite(s.rate) && std::isfinite(s.accel);
  };
  // each number is within its bound (CheckNumberBounds); a motion's value and rate must stay
  // within theirs over the run too (a ramp's rate times the duration can leave the world)
  auto check_function = [&](const TimeFunction& fn, const std::string& path, Quantity quantity) {
    const yaml::NumberBound value_bound = BoundOf(quantity);
    const yaml::NumberBound rate_bound = BoundOf(RateOf(quantity));
    auto beyond = [](double x, const yaml::NumberBound& bound, const char* what, double t) {
      return std::string("this time function's ") + what + " reaches " + Num(x) +
             (bound.unit.empty() ? "" : " " + bound.unit) + " at t = " + Num(t) +
             " s: it must stay within \u00b1" + bound.limit_text +
             (bound.unit.empty() ? "" : " " + bound.unit) + " (the bound on " + bound.quantity +
             ") over the run";
    };
    for (int k = 0; k <= kSamples; ++k) {
      const double t = scene_.duration * static_cast<double>(k) / kSamples;
      const TimeSample sample = fn.Eval(t);
      if (!finite(sample))
        FailAt(path, "this time function is not finite at t = " + Num(t) +
                         " s (value or derivative too large)");
      if (!(std::abs(sample.value) <= value_bound.limit))
        FailAt(path, beyond(sample.value, value_bound, "value", t));
      if (!(std::abs(sample.rate) <= rate_bound.limit))
        FailAt(path, beyond(sample.rate, rate_bound, "rate", t));
    }
  };
  for (int k = 0; k < dim_; ++k) {
    check_function(motion.origin[k], ChildPath("region.motion.origin", static_cast<size_t>(k)),
                   Quantity::kLength);
    check_function(motion.scale[k], ChildPath("region.motion.scale", static_cast<size_t>(k)),
                   Quantity::kFactor);
  }
  check_function(motion.rotation_angle, "region.motion.rotation", Quantity::kAngle);
  for (size_t k = 0; k < (dim_ == 2 ? 1u : 3u); ++k)
    check_function(motion.shear[k], ChildPath("region.motion.shear", k), Quantity::kFactor);
  // every obstacle's placement over the run: the run evaluates it at every step
  const std::vector<Obstacle>& obstacles = model.obstacles.obstacles;
  for (size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleMotion& om = obstacles[i].motion;
    const std::string at = ChildPath(obstacle_paths_[i], "motion");
    if (om.IsStatic()) continue;
    for (int k = 0; k < dim_; ++k)
      check_function(om.origin[k], ChildPath(ChildPath(at, "origin"), static_cast<size_t>(k)),
                     Quantity::kLength);
    check_function(om.rotation_angle, ChildPath(at, "rotation"), Quantity::kAngle);
  }

  // the transform over the run (a singular one at t > 0 stops the run, not the load)
  for (int k = 0; k <= kSamples; ++k) {
    const double t = scene_.duration * static_cast<double>(k) / kSamples;
    RegionFrame frame;
    try {
      frame = EvaluateMotion(motion, t);
    } catch (const SingularTransformError&) {
      continue;
    }
    if (!(frame.A.allFinite() && frame.A_dot.allFinite() && frame.A_ddot.allFinite() &&
          frame.origin.allFinite() && frame.origin_dot.allFinite() &&
          frame.origin_ddot.allFinite()))
      FailAt("region.motion",
             "the region's transform is not finite at t = " + Num(t) + " s (values too large)");
  }

  // every row at every robot's start, then the whole control law at t = 0
  const int n = scene_.n_robots();
  const RegionFrame frame = EvaluateMotion(motion, 0.0);
  const Region& region = model.region;
  for (int i = 0; i < n; ++i) {
    const Vec3 T = frame.A * (positions_[i] - frame.origin);
    if (!T.allFinite())
      FailAt(robot_paths_[i], "robot " + std::to_string(i) +
                                  "'s normalised position T = A(0) (x - x_o(0)) is not finite");
    for (size_t l = 0; l < region.rows.size(); ++l) {
      const RowEval row = EvaluateRow(region.rows[l], T, dim_);
      if (!(std::isfinite(row.value) && row.gradient.allFinite() && row.hessian.allFinite()))
        FailAt(ChildPath("region.rows", static_cast<size_t>(row_owner_[l])),
               "this row is not finite at robot " + std::to_string(i) +
                   "'s start (its numbers are too large)");
    }
  }
  // both controllers: a study or the command line may run the scene with either
  for (const ControllerKind kind : {ControllerKind::kProposed, ControllerKind::kConventional}) {
    ControllerModel trial = model;
    trial.kind = kind;
    ControllerData data = MakeControllerData(trial);
    ComputeTrackingTerms(trial, 0.0, positions_, velocities_, data);
    IntegrateAdaptiveLaws(trial, scene_.dt, data);
    ComputeControlInput(trial, data);
    const std::string which = " with the " + ControllerName(kind) + " controller";
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(data.region_potential[i])) {
        // the row with the largest value at this robot makes the potential overflow
        const Vec3 T = data.T[i];
        size_t worst = 0;
        for (size_t l = 1; l < region.rows.size(); ++l)
          if (RowValue(region.rows[l], T, dim_) > RowValue(region.rows[worst], T, dim_)) worst = l;
        FailAt(ChildPath("region.rows", static_cast<size_t>(row_owner_[worst])),
               "the region potential at robot " + std::to_string(i) + "'s start is not finite" +
                   which + " (this row's value times controller.k_g overflows)");
      }
      if (!(data.tau[i].allFinite() && data.s[i].allFinite() && data.xddot_r[i].allFinite() &&
            data.theta_hat[i].allFinite() && std::isfinite(data.beta_hat[i]) &&
            std::isfinite(data.collision_potential[i])))
        FailAt("controller", "the control input of robot " + std::to_string(i) +
                                 " at t = 0 is not finite" + which +
                                 ": the gains, region or start are too large together");
    }
  }
}

Node SceneCompiler::Resolve() const {
  const int dim = dim_;
  const size_t n = scene_.robots.size();
  Node root = Node::Map();
  root.Add("name", yaml::StringNode(scene_.name));
  root.Add("dim", yaml::IntegerNode(dim));
  root.Add("duration", yaml::NumberNode(scene_.duration));
  root.Add("dt", yaml::NumberNode(scene_.dt));
  root.Add("seed", yaml::UnsignedNode(scene_.seed));
  root.Add("inside_tolerance", yaml::NumberNode(scene_.inside_tolerance));

  // robots: the layout as an explicit list, parameters as explicit per-robot lists
  const bool flow = n <= 8;
  Node robots = Node::Map();
  Node layout = Node::Map();
  layout.Add("type", yaml::WordNode("list"));
  Node positions = Node::Sequence();
  Node velocities = Node::Sequence();
  std::vector<double> mass, damping;
  for (const RobotSpec& robot : scene_.robots) {
    positions.items.push_back(yaml::VectorNode(robot.position, dim));
    velocities.items.push_back(yaml::VectorNode(robot.velocity, dim));
    mass.push_back(robot.mass);
    damping.push_back(robot.damping);
  }
  layout.Add("positions", std::move(positions));
  layout.Add("velocities", std::move(velocities));
  robots.Add("layout", std::move(layout));
  robots.Add("radius", yaml::NumberNode(scene_.robots.front().radius));
  robots.Add("mass", yaml::NumberListNode(mass, flow));
  robots.Add("damping", yaml::NumberListNode(damping, flow));
  if (std::any_of(max_force_.begin(), max_force_.end(), [](double f) { return std::isfinite(f); }))
    robots.Add("max_force", yaml::NumberListNode(max_force_, flow));
  root.Add("robots", std::move(robots));

  Node region = Node::Map();
  Node rows = Node::Sequence();
  rows.items = row_nodes_;
  region.Add("rows", std::move(rows));
  Node motion = Node::Map();
  motion.Add("origin", origin_node_);
  motion.Add("rotation", rotation_node_);
  if (dim == 3) motion.Add("axis", axis_node_);
  motion.Add("scale", scale_node_);
  motion.Add("shear", shear_node_);
  region.Add("motion", std::move(motion));
  root.Add("region", std::move(region));

  const RobotGains& g = gains_;
  Node controller = Node::Map();
  controller.Add("type", yaml::WordNode(ControllerName(scene_.controller.kind)));
  controller.Add("k_g", yaml::NumberNode(g.k_g));
  controller.Add("alpha", yaml::NumberNode(g.alpha));
  controller.Add("k_p", yaml::NumberNode(g.k_p));
  controller.Add("R", yaml::NumberNode(g.R));
  controller.Add("r", yaml::NumberNode(g.r));
  controller.Add("k_s", yaml::NumberNode(g.k_s));
  controller.Add("k_beta", yaml::NumberNode(g.k_beta));
  controller.Add("k_delta", yaml::NumberNode(g.k_delta));
  controller.Add("k_theta", yaml::NumberNode(g.k_theta));
  controller.Add("theta_hat0", yaml::NumberListNode({g.theta_hat0[0], g.theta_hat0[1]}));
  controller.Add("beta_hat0", yaml::NumberNode(g.beta_hat0));
  controller.Add("delta0", yaml::NumberNode(g.delta0));
  const ControllerModel& model = scene_.controller;
  controller.Add("saturation", yaml::WordNode(SaturationModeName(model.saturation)));
  controller.Add("collision_potential",
                 yaml::WordNode(CollisionPotentialName(model.collision_potential)));
  controller.Add("region_smoothing", yaml::WordNode(RegionSmoothingName(model.region_smoothing)));
  controller.Add("region_smoothing_width", yaml::NumberNode(model.region_smoothing_width));
  if (!scene_.controller.obstacles.empty()) {
    const ObstacleGains& og = scene_.controller.obstacles.gains;
    Node obstacle = Node::Map(true);
    obstacle.Add("k", yaml::NumberNode(og.k));
    obstacle.Add("R", yaml::NumberNode(og.R));
    obstacle.Add("r", yaml::NumberNode(og.r));
    if (og.potential != ObstaclePotentialKind::kPaper) {
      obstacle.Add("potential", yaml::WordNode(ObstaclePotentialName(og.potential)));
      obstacle.Add("smoothing_width", yaml::NumberNode(og.smoothing_width));
    }
    controller.Add("obstacle", std::move(obstacle));
  }
  root.Add("controller", std::move(controller));
  if (!obstacle_nodes_.empty()) {
    Node obstacles = Node::Sequence();
    obstacles.items = obstacle_nodes_;
    root.Add("obstacles", std::move(obstacles));
  }

  const DisturbanceSpec& d = scene_.disturbance;
  Node disturbance = Node::Map();
  disturbance.Add("type", yaml::WordNode(DisturbanceName(d.kind)));
  disturbance.Add("bound", yaml::NumberNode(d.bound));
  disturbance.Add("direction", d.random_direction ? yaml::WordNode("random")
                                                  : yaml::VectorNode(d.direction, dim));
  disturbance.Add("t_start", yaml::NumberNode(d.t_start));
  disturbance.Add("t_end", yaml::NumberNode(d.t_end));
  disturbance.Add("frequencies_hz", yaml::NumberListNode(d.frequencies_hz));
  disturbance.Add("weights", yaml::NumberListNode(d.weights));
  disturbance.Add("random_phase", yaml::BoolNode(d.random_phase));
  disturbance.Add("components", yaml::IntegerNode(d.components));
  disturbance.Add("frequency_min_hz", yaml::NumberNode(d.frequency_min_hz));
  disturbance.Add("frequency_max_hz", yaml::NumberNode(d.frequency_max_hz));
  root.Add("disturbance", std::move(disturbance));

  Node physics = Node::Map();
  physics.Add("gravity", yaml::NumberNode(scene_.physics.gravity));
  physics.Add("contacts", yaml::BoolNode(scene_.physics.contacts));
  root.Add("physics", std::move(physics));

  Node monitor = Node::Map();
  monitor.Add("check_every", yaml::IntegerNode(scene_.monitor.check_every));
  monitor.Add("bounds", yaml::NumberNode(scene_.monitor.bounds));
  root.Add("monitor", std::move(monitor));

  Node output = Node::Map();
  output.Add("record_every", yaml::IntegerNode(scene_.output.record_every));
  root.Add("output", std::move(output));

  Node render = Node::Map();
  render.Add("camera", yaml::WordNode(scene_.render.camera));
  render.Add("orbit_period", yaml::NumberNode(scene_.render.orbit_period));
  render.Add("trail_seconds", yaml::NumberNode(scene_.render.trail_seconds));
  root.Add("render", std::move(render));
  return root;
}

Scene Compile(Node root, const std::string& source, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) ApplyOverride(root, o);
  yaml::CheckNumberBounds(Ref{&root, ""}, NumberBoundOfKeys);
  SceneCompiler compiler(root, source, overrides);
  return compiler.Compile();
}

}  // namespace

std::string SceneKeyOf(const ValidationError& e, const std::vector<int>& row_owner,
                       const std::vector<std::string>& row_axes_key) {
  switch (e.subject) {
    case ValidationSubject::kController:
      if (e.parameter == "gravity") return "physics.gravity";
      if (e.parameter == "dim") return "dim";
      if (e.parameter == "max_force") return "robots.max_force";
      return ChildPath("controller", e.parameter);
    case ValidationSubject::kRegion: {
      if (e.parameter == "dim") return "dim";
      if (e.index < 0 || static_cast<size_t>(e.index) >= row_owner.size()) return "region.rows";
      const std::string row = ChildPath("region.rows", static_cast<size_t>(row_owner[e.index]));
      if (e.parameter == "centre") return ChildPath(row, "center");
      if (e.parameter == "semi_axes" && static_cast<size_t>(e.index) < row_axes_key.size())
        return ChildPath(row, row_axes_key[e.index]);
      return ChildPath(row, e.parameter);  // exponent, normal, offset
    }
    case ValidationSubject::kMotion:
      if (e.parameter == "rotation_axis") return "region.motion.axis";
      if (e.parameter == "dim") return "dim";
      return "region.motion";
    case ValidationSubject::kDisturbance:
      return ChildPath("disturbance", e.parameter);  // core's names are the scene's keys
    case ValidationSubject::kTimeFunction:
      return e.parameter;
  }
  return "";
}

SceneError::SceneError(std::string file_in, int line_in, int column_in, std::string key_path_in,
                       std::string rule_in)
    : std::runtime_error(FormatWhat(file_in, line_in, column_in, key_path_in, rule_in)),
      file(std::move(file_in)),
      line(line_in),
      column(column_in),
      key_path(std::move(key_path_in)),
      rule(std::move(rule_in)) {}

Scene LoadSceneString(const std::string& yaml_text, const std::string& source_name,
                      const std::vector<std::string>& overrides) {
  return Compile(yaml::Parse(yaml_text, source_name), source_name, overrides);
}

Scene LoadSceneFile(const std::string& path, const std::vector<std::string>& overrides) {
  std::string text;
  if (const std::string problem = ReadInputFile(path, "scene file", text); !problem.empty())
    throw SceneError(path, 0, 0, "", problem);
  return LoadSceneString(text, path, overrides);
}

std::string ReadInputFile(const std::string& path, const std::string& what, std::string& text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "cannot open the " + what;
  text.clear();
  std::vector<char> chunk(size_t{1} << 16);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    text.append(chunk.data(), static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxInputFileBytes)
      return "the " + what + " is larger than " + std::to_string(kMaxInputFileBytes >> 20) + " MB";
  }
  if (in.bad()) return "cannot read the " + what;
  return "";
}

double MemoryBudgetBytes() {
  if (const std::optional<double> bytes = EnvPositiveNumber("REGIONTRACK_MEMORY_LIMIT", "bytes"))
    return *bytes;
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return 1.0e18;  // unknown: no limit
  return static_cast<double>(pages) * static_cast<double>(page_size);
}

}  // namespace rt

// Tests for scenes/scene_loader: defaults, every time-function form, the three layouts, per-robot
// parameters, overrides, the resolved-YAML round trip (bit for bit), one test per validation
// rule (each checking the error's line, column and key path), and every shipped scene.
#include "scenes/scene_loader.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/region.h"
#include "core/time_function.h"
#include "core/validation_error.h"

namespace rt {
namespace {

// --- helpers ---------------------------------------------------------------------------------

/// The first three lines of most test scenes: name (line 1), dim (2), duration (3).
constexpr const char* kHead2d = "name: t\ndim: 2\nduration: 1.0\n";
constexpr const char* kHead3d = "name: t\ndim: 3\nduration: 1.0\n";
/// Two robots one metre apart (lines 4-5 after a head).
constexpr const char* kTwoRobots2d =
    "robots:\n  layout: {type: list, positions: [[0, 0], [1, 0]]}\n";
/// An ellipse region (two lines).
constexpr const char* kEllipse = "region:\n  rows: [{shape: ellipse, semi_axes: [2, 1]}]\n";

/// A valid minimal 2D scene: lines 1-7; tests append lines from line 8 on.
std::string Minimal2d() { return std::string(kHead2d) + kTwoRobots2d + kEllipse; }

Scene Load(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  return LoadSceneString(yaml, "test.yaml", overrides);
}

/// Loads `yaml` expecting a SceneError, and returns it.
SceneError LoadError(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  try {
    Load(yaml, overrides);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError for:\n" << yaml;
  return SceneError("", 0, 0, "", "");
}

/// Loads a scene file expecting a SceneError, and returns it.
SceneError LoadFileError(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    LoadSceneFile(path, overrides);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError for " << path;
  return SceneError("", 0, 0, "", "");
}

/// Checks where an error points and that its rule mentions `rule_part`.
void ExpectErrorAt(const SceneError& e, int line, int column, const std::string& key_path,
                   const std::string& rule_part, const std::string& file = "test.yaml") {
  EXPECT_EQ(e.file, file) << e.what();
  EXPECT_EQ(e.line, line) << e.what();
  EXPECT_EQ(e.column, column) << e.what();
  EXPECT_EQ(e.key_path, key_path) << e.what();
  EXPECT_NE(e.rule.find(rule_part), std::string::npos)
      << "rule '" << e.rule << "' does not mention '" << rule_part << "'";
}

bool SameBits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

#define EXPECT_SAME_BITS(a, b) EXPECT_TRUE(SameBits((a), (b))) << #a << ": " << (a) << " vs " << (b)

void ExpectSameVec(const Vec3& a, const Vec3& b) {
  for (int k = 0; k < 3; ++k) EXPECT_SAME_BITS(a[k], b[k]);
}

/// Same description and bit-identical samples over a spread of times.
void ExpectSameFunction(const TimeFunction& a, const TimeFunction& b) {
  EXPECT_EQ(a.Describe(), b.Describe());
  EXPECT_EQ(a.IsConstant(), b.IsConstant());
  for (double t : {-1.0, 0.0, 0.013, 0.5, 1.0, 2.5, 7.25, 100.0}) {
    const TimeSample sa = a.Eval(t), sb = b.Eval(t);
    EXPECT_SAME_BITS(sa.value, sb.value);
    EXPECT_SAME_BITS(sa.rate, sb.rate);
    EXPECT_SAME_BITS(sa.accel, sb.accel);
  }
}

/// Every field of two scenes, bit for bit (source and resolved_yaml excepted).
void ExpectSameScene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.dim, b.dim);
  EXPECT_SAME_BITS(a.duration, b.duration);
  EXPECT_SAME_BITS(a.dt, b.dt);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_SAME_BITS(a.inside_tolerance, b.inside_tolerance);

  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (size_t i = 0; i < a.robots.size(); ++i) {
    SCOPED_TRACE("robot " + std::to_string(i));
    ExpectSameVec(a.robots[i].position, b.robots[i].position);
    ExpectSameVec(a.robots[i].velocity, b.robots[i].velocity);
    EXPECT_SAME_BITS(a.robots[i].radius, b.robots[i].radius);
    EXPECT_SAME_BITS(a.robots[i].mass, b.robots[i].mass);
    EXPECT_SAME_BITS(a.robots[i].damping, b.robots[i].damping);
  }

  const ControllerModel &ca = a.controller, &cb = b.controller;
  EXPECT_EQ(ca.kind, cb.kind);
  EXPECT_EQ(ca.dim, cb.dim);
  EXPECT_SAME_BITS(ca.gravity, cb.gravity);
  EXPECT_EQ(ca.region.dim, cb.region.dim);
  ASSERT_EQ(ca.region.rows.size(), cb.region.rows.size());
  for (size_t l = 0; l < ca.region.rows.size(); ++l) {
    SCOPED_TRACE("row " + std::to_string(l));
    const RegionRow &ra = ca.region.rows[l], &rb = cb.region.rows[l];
    EXPECT_EQ(ra.shape, rb.shape);
    ExpectSameVec(ra.centre, rb.centre);
    ExpectSameVec(ra.semi_axes, rb.semi_axes);
    EXPECT_SAME_BITS(ra.exponent, rb.exponent);
    EXPECT_EQ(ra.outside, rb.outside);
    ExpectSameVec(ra.normal, rb.normal);
    EXPECT_SAME_BITS(ra.offset, rb.offset);
  }
  EXPECT_EQ(ca.motion.dim, cb.motion.dim);
  ExpectSameVec(ca.motion.rotation_axis, cb.motion.rotation_axis);
  ExpectSameFunction(ca.motion.rotation_angle, cb.motion.rotation_angle);
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE("axis " + std::to_string(k));
    ExpectSameFunction(ca.motion.origin[k], cb.motion.origin[k]);
    ExpectSameFunction(ca.motion.scale[k], cb.motion.scale[k]);
    ExpectSameFunction(ca.motion.shear[k], cb.motion.shear[k]);
  }
  ASSERT_EQ(ca.gains.size(), cb.gains.size());
  for (size_t i = 0; i < ca.gains.size(); ++i) {
    const RobotGains &ga = ca.gains[i], &gb = cb.gains[i];
    EXPECT_SAME_BITS(ga.k_g, gb.k_g);
    EXPECT_SAME_BITS(ga.alpha, gb.alpha);
    EXPECT_SAME_BITS(ga.k_p, gb.k_p);
    EXPECT_SAME_BITS(ga.R, gb.R);
    EXPECT_SAME_BITS(ga.r, gb.r);
    EXPECT_SAME_BITS(ga.k_s, gb.k_s);
    EXPECT_SAME_BITS(ga.k_beta, gb.k_beta);
    EXPECT_SAME_BITS(ga.k_delta, gb.k_delta);
    EXPECT_SAME_BITS(ga.k_theta, gb.k_theta);
    EXPECT_SAME_BITS(ga.theta_hat0[0], gb.theta_hat0[0]);
    EXPECT_SAME_BITS(ga.theta_hat0[1], gb.theta_hat0[1]);
    EXPECT_SAME_BITS(ga.beta_hat0, gb.beta_hat0);
    EXPECT_SAME_BITS(ga.delta0, gb.delta0);
    EXPECT_SAME_BITS(ga.max_force, gb.max_force);
  }
  EXPECT_EQ(ca.saturation, cb.saturation);
  EXPECT_EQ(ca.collision_potential, cb.collision_potential);
  EXPECT_EQ(ca.region_smoothing, cb.region_smoothing);
  EXPECT_SAME_BITS(ca.region_smoothing_width, cb.region_smoothing_width);

  const DisturbanceSpec &da = a.disturbance, &db = b.disturbance;
  EXPECT_EQ(da.kind, db.kind);
  EXPECT_SAME_BITS(da.bound, db.bound);
  EXPECT_EQ(da.random_direction, db.random_direction);
  ExpectSameVec(da.direction, db.direction);
  EXPECT_SAME_BITS(da.t_start, db.t_start);
  EXPECT_SAME_BITS(da.t_end, db.t_end);
  ASSERT_EQ(da.frequencies_hz.size(), db.frequencies_hz.size());
  for (size_t k = 0; k < da.frequencies_hz.size(); ++k)
    EXPECT_SAME_BITS(da.frequencies_hz[k], db.frequencies_hz[k]);
  ASSERT_EQ(da.weights.size(), db.weights.size());
  for (size_t k = 0; k < da.weights.size(); ++k) EXPECT_SAME_BITS(da.weights[k], db.weights[k]);
  EXPECT_EQ(da.random_phase, db.random_phase);
  EXPECT_EQ(da.components, db.components);
  EXPECT_SAME_BITS(da.frequency_min_hz, db.frequency_min_hz);
  EXPECT_SAME_BITS(da.frequency_max_hz, db.frequency_max_hz);

  EXPECT_SAME_BITS(a.physics.gravity, b.physics.gravity);
  EXPECT_EQ(a.physics.contacts, b.physics.contacts);
  EXPECT_EQ(a.monitor.check_every, b.monitor.check_every);
  EXPECT_SAME_BITS(a.monitor.bounds, b.monitor.bounds);
  EXPECT_EQ(a.output.record_every, b.output.record_every);
}

/// resolved_yaml without its leading comment lines (source and overrides).
std::string WithoutComments(const std::string& yaml) {
  std::istringstream in(yaml);
  std::string line, out;
  while (std::getline(in, line))
    if (line.rfind("#", 0) != 0) out += line + "\n";
  return out;
}

/// Loads the scene's resolved YAML and checks that it gives the same scene, and the same
/// resolved YAML again.
void ExpectRoundTrip(const Scene& scene) {
  SCOPED_TRACE(scene.resolved_yaml);
  const Scene again = LoadSceneString(scene.resolved_yaml, scene.source);
  ExpectSameScene(scene, again);
  EXPECT_EQ(WithoutComments(scene.resolved_yaml), WithoutComments(again.resolved_yaml));
}

// --- defaults --------------------------------------------------------------------------------

TEST(SceneLoader, MinimalSceneGetsEveryDefault) {
  const Scene s = Load(Minimal2d());
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.source, "test.yaml");
  EXPECT_EQ(s.dim, 2);
  EXPECT_EQ(s.duration, 1.0);
  EXPECT_EQ(s.dt, 1.0e-3);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.inside_tolerance, 0.05);
  ASSERT_EQ(s.n_robots(), 2);
  for (const RobotSpec& r : s.robots) {
    EXPECT_EQ(r.radius, 0.1);
    EXPECT_EQ(r.mass, 1.0);
    EXPECT_EQ(r.damping, 1.0);
    EXPECT_EQ(r.velocity, Vec3::Zero());
    EXPECT_EQ(r.position.z(), 0.0);
  }
  EXPECT_EQ(s.robots[1].position, Vec3(1.0, 0.0, 0.0));

  const ControllerModel& c = s.controller;
  EXPECT_EQ(c.kind, ControllerKind::kProposed);
  EXPECT_EQ(c.dim, 2);
  EXPECT_EQ(c.gravity, 0.0);
  ASSERT_EQ(c.gains.size(), 2u);
  const RobotGains defaults;
  for (const RobotGains& g : c.gains) {
    EXPECT_EQ(g.k_g, defaults.k_g);
    EXPECT_EQ(g.alpha, defaults.alpha);
    EXPECT_EQ(g.k_p, defaults.k_p);
    EXPECT_EQ(g.R, defaults.R);
    EXPECT_EQ(g.r, defaults.r);
    EXPECT_EQ(g.k_s, defaults.k_s);
    EXPECT_EQ(g.k_beta, defaults.k_beta);
    EXPECT_EQ(g.k_delta, defaults.k_delta);
    EXPECT_EQ(g.k_theta, defaults.k_theta);
    EXPECT_EQ(g.theta_hat0, defaults.theta_hat0);
    EXPECT_EQ(g.beta_hat0, defaults.beta_hat0);
    EXPECT_EQ(g.delta0, defaults.delta0);
  }
  ASSERT_EQ(c.region.rows.size(), 1u);
  EXPECT_EQ(c.region.dim, 2);
  EXPECT_EQ(c.region.rows[0].shape, RowShape::kSuperellipsoid);
  EXPECT_EQ(c.region.rows[0].exponent, 2.0);
  EXPECT_FALSE(c.region.rows[0].outside);
  EXPECT_EQ(c.region.rows[0].semi_axes.head<2>(), Vec2(2.0, 1.0));
  EXPECT_EQ(c.region.rows[0].centre, Vec3::Zero());

  // the region stays put: identity transform at the origin
  EXPECT_EQ(c.motion.dim, 2);
  for (double t : {0.0, 3.0}) {
    const RegionFrame f = EvaluateMotion(c.motion, t);
    EXPECT_EQ(f.A, Mat3::Identity());
    EXPECT_EQ(f.origin, Vec3::Zero());
    EXPECT_EQ(f.A_dot, Mat3::Zero());
  }

  const DisturbanceSpec& d = s.disturbance;
  EXPECT_EQ(d.kind, DisturbanceKind::kNone);
  EXPECT_EQ(d.bound, 0.0);
  EXPECT_TRUE(d.random_direction);
  EXPECT_EQ(d.t_start, 0.0);
  EXPECT_EQ(d.t_end, -1.0);
  EXPECT_EQ(d.frequencies_hz, std::vector<double>{0.5});
  EXPECT_TRUE(d.weights.empty());
  EXPECT_TRUE(d.random_phase);
  EXPECT_EQ(d.components, 8);
  EXPECT_EQ(d.frequency_min_hz, 0.1);
  EXPECT_EQ(d.frequency_max_hz, 2.0);

  EXPECT_EQ(s.physics.gravity, 0.0);
  EXPECT_TRUE(s.physics.contacts);
  EXPECT_EQ(s.monitor.check_every, 1);
  EXPECT_EQ(s.monitor.bounds, 1000.0);
  EXPECT_EQ(s.output.record_every, 10);
}

TEST(SceneLoader, EveryKeyIsRead) {
  const Scene s = Load(std::string(kHead2d) + R"(dt: 0.002
seed: 18446744073709551615
inside_tolerance: 0.2
robots:
  layout: {type: list, positions: [[0, 0], [1, 0]], velocities: [[0.5, 0], [0, -0.5]]}
  radius: 0.2
  mass: 2.5
  damping: 0.75
region:
  rows: [{shape: ellipse, semi_axes: [2, 1], center: [0.5, -0.5]}]
controller:
  type: conventional
  k_g: 2
  alpha: 3
  k_p: 4
  R: 0.9
  r: 0.4
  k_s: 5
  k_beta: 6
  k_delta: 7
  k_theta: 8
  theta_hat0: [1.5, 0.5]
  beta_hat0: 0.25
  delta0: 2
disturbance:
  type: step
  bound: 0.3
  direction: [0, 2]
  t_start: 0.5
  t_end: 0.75
  frequencies_hz: [1, 2]
  weights: [3, 1]
  random_phase: false
  components: 4
  frequency_min_hz: 0.2
  frequency_max_hz: 3
physics: {contacts: false}
monitor: {check_every: 5, bounds: 50}
output: {record_every: 3}
)");
  EXPECT_EQ(s.dt, 0.002);
  EXPECT_EQ(s.seed, 18446744073709551615ull);
  EXPECT_EQ(s.inside_tolerance, 0.2);
  EXPECT_EQ(s.robots[0].velocity, Vec3(0.5, 0.0, 0.0));
  EXPECT_EQ(s.robots[1].velocity, Vec3(0.0, -0.5, 0.0));
  EXPECT_EQ(s.robots[1].radius, 0.2);
  EXPECT_EQ(s.robots[1].mass, 2.5);
  EXPECT_EQ(s.robots[1].damping, 0.75);
  EXPECT_EQ(s.controller.region.rows[0].centre, Vec3(0.5, -0.5, 0.0));
  EXPECT_EQ(s.controller.kind, ControllerKind::kConventional);
  const RobotGains& g = s.controller.gains[1];
  EXPECT_EQ(g.k_g, 2.0);
  EXPECT_EQ(g.alpha, 3.0);
  EXPECT_EQ(g.k_p, 4.0);
  EXPECT_EQ(g.R, 0.9);
  EXPECT_EQ(g.r, 0.4);
  EXPECT_EQ(g.k_s, 5.0);
  EXPECT_EQ(g.k_beta, 6.0);
  EXPECT_EQ(g.k_delta, 7.0);
  EXPECT_EQ(g.k_theta, 8.0);
  EXPECT_EQ(g.theta_hat0, Vec2(1.5, 0.5));
  EXPECT_EQ(g.beta_hat0, 0.25);
  EXPECT_EQ(g.delta0, 2.0);
  const DisturbanceSpec& d = s.disturbance;
  EXPECT_EQ(d.kind, DisturbanceKind::kStep);
  EXPECT_EQ(d.bound, 0.3);
  EXPECT_FALSE(d.random_direction);
  EXPECT_EQ(d.direction, Vec3(0.0, 2.0, 0.0));
  EXPECT_EQ(d.t_start, 0.5);
  EXPECT_EQ(d.t_end, 0.75);
  EXPECT_EQ(d.frequencies_hz, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(d.weights, (std::vector<double>{3.0, 1.0}));
  EXPECT_FALSE(d.random_phase);
  EXPECT_EQ(d.components, 4);
  EXPECT_EQ(d.frequency_min_hz, 0.2);
  EXPECT_EQ(d.frequency_max_hz, 3.0);
  EXPECT_FALSE(s.physics.contacts);
  EXPECT_EQ(s.monitor.check_every, 5);
  EXPECT_EQ(s.monitor.bounds, 50.0);
  EXPECT_EQ(s.output.record_every, 3);
  ExpectRoundTrip(s);
}

// --- time functions --------------------------------------------------------------------------

/// The x origin of a 2D scene whose motion is `origin_x` (a time function in YAML).
TimeFunction OriginX(const std::string& origin_x) {
  const Scene s = Load(Minimal2d() + "  motion:\n    origin: [" + origin_x + ", 0]\n");
  return s.controller.motion.origin[0];
}

TEST(SceneLoader, TimeFunctionConstant) {
  ExpectSameFunction(OriginX("1.5"), TimeFunction::Constant(1.5));
  ExpectSameFunction(OriginX("-2"), TimeFunction::Constant(-2.0));
}

TEST(SceneLoader, TimeFunctionRamp) {
  ExpectSameFunction(OriginX("{ramp: {initial: 1, rate: 0.25}}"), TimeFunction::Ramp(1.0, 0.25));
  // initial defaults to 0
  ExpectSameFunction(OriginX("{ramp: {rate: 2}}"), TimeFunction::Ramp(0.0, 2.0));
}

TEST(SceneLoader, TimeFunctionSinusoid) {
  ExpectSameFunction(
      OriginX("{sinusoid: {offset: 1, amplitude: 0.5, frequency_hz: 0.2, phase: 0.3}}"),
      TimeFunction::Sinusoid(1.0, 0.5, 0.2, 0.3));
  // offset and phase default to 0
  ExpectSameFunction(OriginX("{sinusoid: {amplitude: 2, frequency_hz: 1}}"),
                     TimeFunction::Sinusoid(0.0, 2.0, 1.0, 0.0));
}

TEST(SceneLoader, TimeFunctionSmoothStep) {
  ExpectSameFunction(OriginX("{smooth_step: {from: 0, to: 2, t0: 0.5, t1: 1.5}}"),
                     TimeFunction::SmoothStep(0.0, 2.0, 0.5, 1.5));
}

TEST(SceneLoader, TimeFunctionSpline) {
  ExpectSameFunction(OriginX("{spline: {times: [0, 1, 2.5], values: [0, 1, -1]}}"),
                     TimeFunction::Spline({0.0, 1.0, 2.5}, {0.0, 1.0, -1.0}));
}

TEST(SceneLoader, TimeFunctionListIsASum) {
  ExpectSameFunction(OriginX("[0.5, {ramp: {initial: 0, rate: 1}}, {sinusoid: {amplitude: 0.1, "
                             "frequency_hz: 2}}]"),
                     TimeFunction::Constant(0.5) + TimeFunction::Ramp(0.0, 1.0) +
                         TimeFunction::Sinusoid(0.0, 0.1, 2.0, 0.0));
  // a one-entry list is that entry
  ExpectSameFunction(OriginX("[{ramp: {rate: 1}}]"), TimeFunction::Ramp(0.0, 1.0));
}

TEST(SceneLoader, MotionKeysIn2d) {
  const Scene s = Load(Minimal2d() + R"(  motion:
    origin: [1, {ramp: {rate: 0.5}}]
    rotation: {ramp: {rate: 0.1}}
    scale: [0.5, {sinusoid: {offset: 1, amplitude: 0.1, frequency_hz: 0.5}}]
    shear: [0.25]
)");
  const RegionMotion& m = s.controller.motion;
  ExpectSameFunction(m.origin[0], TimeFunction::Constant(1.0));
  ExpectSameFunction(m.origin[1], TimeFunction::Ramp(0.0, 0.5));
  ExpectSameFunction(m.rotation_angle, TimeFunction::Ramp(0.0, 0.1));
  ExpectSameFunction(m.scale[0], TimeFunction::Constant(0.5));
  ExpectSameFunction(m.scale[1], TimeFunction::Sinusoid(1.0, 0.1, 0.5, 0.0));
  ExpectSameFunction(m.shear[0], TimeFunction::Constant(0.25));
  ExpectRoundTrip(s);

  // one time function for scale applies to every axis
  const Scene uniform = Load(Minimal2d() + "  motion: {scale: 0.25}\n");
  ExpectSameFunction(uniform.controller.motion.scale[0], TimeFunction::Constant(0.25));
  ExpectSameFunction(uniform.controller.motion.scale[1], TimeFunction::Constant(0.25));
}

TEST(SceneLoader, MotionKeysIn3d) {
  const Scene s = Load(std::string(kHead3d) + R"(robots:
  layout: {type: list, positions: [[0, 0, 0], [1, 0, 1]]}
region:
  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]
  motion:
    origin: [0, 0, {ramp: {rate: 1}}]
    rotation: 0.5
    axis: [0, 0, 2]
    scale: [1, 2, 3]
    shear: [0.1, 0.2, 0.3]
physics: {gravity: 9.81}
)");
  const RegionMotion& m = s.controller.motion;
  EXPECT_EQ(m.dim, 3);
  EXPECT_EQ(m.rotation_axis, Vec3(0.0, 0.0, 1.0));  // normalised
  ExpectSameFunction(m.origin[2], TimeFunction::Ramp(0.0, 1.0));
  ExpectSameFunction(m.scale[2], TimeFunction::Constant(3.0));
  ExpectSameFunction(m.shear[1], TimeFunction::Constant(0.2));
  ExpectSameFunction(m.shear[2], TimeFunction::Constant(0.3));
  EXPECT_EQ(s.physics.gravity, 9.81);
  EXPECT_EQ(s.controller.gravity, 9.81);
  EXPECT_EQ(s.robots[1].position, Vec3(1.0, 0.0, 1.0));
  ExpectRoundTrip(s);
}

// --- region rows -----------------------------------------------------------------------------

TEST(SceneLoader, EveryRowShape) {
  const Scene s = Load(std::string(kHead2d) + kTwoRobots2d + R"(region:
  rows:
    - {shape: superellipse, semi_axes: [3, 2], exponent: 4, center: [1, 0]}
    - {shape: halfspace, normal: [0, 2], offset: 0.5}
    - {shape: annulus, inner: [1, 1], outer: [5, 4], center: [0, 1]}
    - {shape: ellipse, semi_axes: [9, 9], outside: true}
)");
  const std::vector<RegionRow>& rows = s.controller.region.rows;
  ASSERT_EQ(rows.size(), 5u);  // the annulus is two rows
  EXPECT_EQ(rows[0].exponent, 4.0);
  EXPECT_EQ(rows[0].centre, Vec3(1.0, 0.0, 0.0));
  EXPECT_EQ(rows[1].shape, RowShape::kHalfSpace);
  EXPECT_EQ(rows[1].normal, Vec3(0.0, 1.0, 0.0));  // normalised
  EXPECT_EQ(rows[1].offset, 0.5);
  EXPECT_FALSE(rows[2].outside);
  EXPECT_EQ(rows[2].semi_axes.head<2>(), Vec2(5.0, 4.0));
  EXPECT_TRUE(rows[3].outside);
  EXPECT_EQ(rows[3].semi_axes.head<2>(), Vec2(1.0, 1.0));
  EXPECT_EQ(rows[3].centre, Vec3(0.0, 1.0, 0.0));
  EXPECT_TRUE(rows[4].outside);
  ExpectRoundTrip(s);
}

// --- layouts ---------------------------------------------------------------------------------

TEST(SceneLoader, GridLayoutIsCentredXFastest) {
  const Scene s = Load(std::string(kHead2d) + R"(robots:
  layout: {type: grid, counts: [3, 2], spacing: [1, 2], center: [5, 0]}
)" + kEllipse + "  motion: {origin: [5, 0]}\n");
  ASSERT_EQ(s.n_robots(), 6);
  EXPECT_EQ(s.robots[0].position, Vec3(4.0, -1.0, 0.0));
  EXPECT_EQ(s.robots[1].position, Vec3(5.0, -1.0, 0.0));
  EXPECT_EQ(s.robots[2].position, Vec3(6.0, -1.0, 0.0));
  EXPECT_EQ(s.robots[3].position, Vec3(4.0, 1.0, 0.0));
  EXPECT_EQ(s.robots[5].position, Vec3(6.0, 1.0, 0.0));
  ExpectRoundTrip(s);

  // a 3D grid, one spacing for every axis
  const Scene s3 = Load(std::string(kHead3d) + R"(robots:
  layout: {type: grid, counts: [2, 2, 2], spacing: 1}
region:
  rows: [{shape: ellipsoid, semi_axes: [2, 2, 2]}]
)");
  ASSERT_EQ(s3.n_robots(), 8);
  EXPECT_EQ(s3.robots[0].position, Vec3(-0.5, -0.5, -0.5));
  EXPECT_EQ(s3.robots[7].position, Vec3(0.5, 0.5, 0.5));
}

TEST(SceneLoader, GridJitterIsSeededAndBounded) {
  auto grid = [](double jitter, int seed) {
    return Load(std::string(kHead2d) + "seed: " + std::to_string(seed) + R"(
robots:
  layout: {type: grid, counts: [4, 4], spacing: 1, jitter: )" +
                std::to_string(jitter) + R"(}
  mass: {uniform: [1, 2]}
region:
  rows: [{shape: ellipse, semi_axes: [3, 3]}]
)");
  };
  const Scene plain = grid(0.0, 7), a = grid(0.1, 7), b = grid(0.1, 7), c = grid(0.1, 8),
              wider = grid(0.2, 7);
  bool moved = false, differs = false;
  for (int i = 0; i < plain.n_robots(); ++i) {
    const Vec3 offset = a.robots[i].position - plain.robots[i].position;
    EXPECT_LE(offset.cwiseAbs().maxCoeff(), 0.1);
    EXPECT_EQ(offset.z(), 0.0);
    moved = moved || offset.norm() > 0.0;
    EXPECT_EQ(a.robots[i].position, b.robots[i].position);  // same seed, same draw
    differs = differs || c.robots[i].position != a.robots[i].position;
    // the mass draws do not depend on the jitter (separate random streams)
    EXPECT_EQ(a.robots[i].mass, plain.robots[i].mass);
    EXPECT_EQ(wider.robots[i].mass, plain.robots[i].mass);
  }
  EXPECT_TRUE(moved);
  EXPECT_TRUE(differs);
  ExpectRoundTrip(a);
}

TEST(SceneLoader, RandomLayoutRespectsMinSpacingAndSeed) {
  auto random = [](int seed) {
    return Load(std::string(kHead2d) + "seed: " + std::to_string(seed) + R"(
robots:
  layout: {type: random, count: 40, box_min: [-3, -2], box_max: [3, 2], min_spacing: 0.6}
region:
  rows: [{shape: ellipse, semi_axes: [3, 3]}]
)");
  };
  const Scene a = random(3), b = random(3), c = random(4);
  ASSERT_EQ(a.n_robots(), 40);
  bool differs = false;
  for (int i = 0; i < a.n_robots(); ++i) {
    const Vec3& p = a.robots[i].position;
    EXPECT_GE(p.x(), -3.0);
    EXPECT_LE(p.x(), 3.0);
    EXPECT_GE(p.y(), -2.0);
    EXPECT_LE(p.y(), 2.0);
    EXPECT_EQ(p.z(), 0.0);
    for (int j = 0; j < i; ++j) EXPECT_GE((p - a.robots[j].position).norm(), 0.6);
    EXPECT_EQ(p, b.robots[i].position);
    differs = differs || p != c.robots[i].position;
  }
  EXPECT_TRUE(differs);
  ExpectRoundTrip(a);
}

TEST(SceneLoader, RandomLayoutMinSpacingDefaultsToADiameter) {
  const Scene s = Load(std::string(kHead2d) + R"(robots:
  layout: {type: random, count: 30, box_min: [-2, -2], box_max: [2, 2]}
  radius: 0.3
)" + kEllipse + "controller: {r: 0.1, R: 0.2}\n");
  for (int i = 0; i < s.n_robots(); ++i)
    for (int j = 0; j < i; ++j)
      EXPECT_GE((s.robots[i].position - s.robots[j].position).norm(), 0.6);
}

// --- per-robot parameters --------------------------------------------------------------------

TEST(SceneLoader, PerRobotListsAndUniformDraws) {
  const std::string robots = R"(robots:
  layout: {type: list, positions: [[0, 0], [1, 0], [2, 0]]}
  mass: [1, 2, 3]
  damping: {uniform: [0.5, 1.5]}
)";
  const Scene s = Load(std::string(kHead2d) + robots + kEllipse);
  EXPECT_EQ(s.robots[0].mass, 1.0);
  EXPECT_EQ(s.robots[1].mass, 2.0);
  EXPECT_EQ(s.robots[2].mass, 3.0);
  for (const RobotSpec& r : s.robots) {
    EXPECT_GE(r.damping, 0.5);
    EXPECT_LT(r.damping, 1.5);
  }
  EXPECT_NE(s.robots[0].damping, s.robots[1].damping);
  // the same seed draws the same values; another seed others
  const Scene again = Load(std::string(kHead2d) + robots + kEllipse);
  const Scene other = Load(std::string(kHead2d) + "seed: 99\n" + robots + kEllipse);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.robots[i].damping, again.robots[i].damping);
    EXPECT_NE(s.robots[i].damping, other.robots[i].damping);
  }
  ExpectRoundTrip(s);
}

// --- actuator limits and smooth potentials ---------------------------------------------------

TEST(SceneLoader, ActuatorLimitsAndSmoothPotentials) {
  // defaults: unlimited, the paper's law and potentials
  const Scene d = Load(Minimal2d());
  for (const RobotGains& g : d.controller.gains)
    EXPECT_EQ(g.max_force, std::numeric_limits<double>::infinity());
  EXPECT_EQ(d.controller.saturation, SaturationMode::kNone);
  EXPECT_EQ(d.controller.collision_potential, CollisionPotentialKind::kPaper);
  EXPECT_EQ(d.controller.region_smoothing, RegionSmoothing::kPaper);
  EXPECT_EQ(d.controller.region_smoothing_width, 0.1);
  EXPECT_EQ(d.resolved_yaml.find("max_force"), std::string::npos);  // absent stays absent
  EXPECT_NE(d.resolved_yaml.find("saturation: none"), std::string::npos);
  ExpectRoundTrip(d);

  const std::string robots = R"(robots:
  layout: {type: list, positions: [[0, 0], [1, 0], [2, 0]]}
  max_force: [5, 7.5, 10]
controller:
  saturation: freeze_adaptation
  collision_potential: smooth
  region_smoothing: cubic_blend
  region_smoothing_width: 0.25
)";
  const Scene s = Load(std::string(kHead2d) + robots + kEllipse);
  EXPECT_EQ(s.controller.gains[0].max_force, 5.0);
  EXPECT_EQ(s.controller.gains[1].max_force, 7.5);
  EXPECT_EQ(s.controller.gains[2].max_force, 10.0);
  EXPECT_EQ(s.controller.saturation, SaturationMode::kFreezeAdaptation);
  EXPECT_EQ(s.controller.collision_potential, CollisionPotentialKind::kSmooth);
  EXPECT_EQ(s.controller.region_smoothing, RegionSmoothing::kCubicBlend);
  EXPECT_EQ(s.controller.region_smoothing_width, 0.25);
  ExpectRoundTrip(s);

  // a number for every robot, a seeded uniform draw, and --set
  const Scene one = Load(Minimal2d(), {"robots.max_force=20"});
  EXPECT_EQ(one.controller.gains[1].max_force, 20.0);
  ExpectRoundTrip(one);
  const Scene drawn = Load(Minimal2d(), {"robots.max_force={uniform: [10, 20]}"});
  EXPECT_GE(drawn.controller.gains[0].max_force, 10.0);
  EXPECT_LT(drawn.controller.gains[0].max_force, 20.0);
  EXPECT_NE(drawn.controller.gains[0].max_force, drawn.controller.gains[1].max_force);
  ExpectRoundTrip(drawn);
  // a limit draw does not change the other draws (its own stream)
  const Scene masses = Load(Minimal2d(), {"robots.mass={uniform: [1, 2]}"});
  const Scene both =
      Load(Minimal2d(), {"robots.mass={uniform: [1, 2]}", "robots.max_force={uniform: [10, 20]}"});
  EXPECT_EQ(masses.robots[1].mass, both.robots[1].mass);
}

TEST(SceneErrors, ActuatorLimitAndPotentialNames) {
  ExpectErrorAt(LoadError(std::string(kHead2d) +
                          "robots:\n  layout: {type: list, positions: [[0, 0], [1, 0]]}\n"
                          "  max_force: 0\n" +
                          kEllipse),
                6, 14, "robots.max_force", "must be > 0, got 0");
  {
    const SceneError e = LoadError(std::string(kHead2d) +
                                   "robots:\n  layout: {type: list, positions: [[0, 0], [1, 0]]}\n"
                                   "  max_force: [3, -1]\n" +
                                   kEllipse);
    ExpectErrorAt(e, 6, 18, "robots.max_force.1", "must be > 0, got -1");
  }
  ExpectErrorAt(LoadError(Minimal2d() + "controller: {saturation: clip}\n"), 8, 26,
                "controller.saturation", "must be one of none, freeze_adaptation, not 'clip'");
  ExpectErrorAt(LoadError(Minimal2d() + "controller: {collision_potential: smoth}\n"), 8, 35,
                "controller.collision_potential", "(did you mean smooth?)");
  ExpectErrorAt(LoadError(Minimal2d() + "controller: {region_smoothing: cubic}\n"), 8, 32,
                "controller.region_smoothing", "must be one of paper, cubic_blend");
  ExpectErrorAt(LoadError(Minimal2d() + "controller: {region_smoothing_width: 0}\n"), 8, 38,
                "controller.region_smoothing_width", "> 0");
}

// --- overrides -------------------------------------------------------------------------------

TEST(SceneLoader, OverridesReplaceValues) {
  const Scene s = Load(
      Minimal2d(), {"controller.k_g=2", "robots.mass=[1.5, 2.5]", "controller.type=conventional",
                    "region.motion.origin=[0, {ramp: {initial: 0, rate: 1}}]",
                    "region.rows.0.semi_axes=[3,2]", "name=renamed", "dt=0.01", "dt=0.005"});
  EXPECT_EQ(s.controller.gains[0].k_g, 2.0);
  EXPECT_EQ(s.robots[0].mass, 1.5);
  EXPECT_EQ(s.robots[1].mass, 2.5);
  EXPECT_EQ(s.controller.kind, ControllerKind::kConventional);
  ExpectSameFunction(s.controller.motion.origin[1], TimeFunction::Ramp(0.0, 1.0));
  EXPECT_EQ(s.controller.region.rows[0].semi_axes.head<2>(), Vec2(3.0, 2.0));
  EXPECT_EQ(s.name, "renamed");
  EXPECT_EQ(s.dt, 0.005);  // the last override wins
  EXPECT_NE(s.resolved_yaml.find("# override: controller.k_g=2"), std::string::npos);
  ExpectRoundTrip(s);
}

TEST(SceneLoader, OverridesCreateSectionsAndAppendListEntries) {
  const Scene s =
      Load(Minimal2d() + "disturbance:\n",
           {"disturbance.type=constant", "disturbance.bound=0.5", "physics.contacts=false",
            "region.rows.1={shape: halfspace, normal: [1, 0]}"});
  EXPECT_EQ(s.disturbance.kind, DisturbanceKind::kConstant);
  EXPECT_EQ(s.disturbance.bound, 0.5);
  EXPECT_FALSE(s.physics.contacts);
  ASSERT_EQ(s.controller.region.rows.size(), 2u);
  EXPECT_EQ(s.controller.region.rows[1].shape, RowShape::kHalfSpace);
}

// --- resolved YAML ---------------------------------------------------------------------------

TEST(SceneLoader, ResolvedYamlReloadsBitForBit) {
  const Scene s = Load(std::string(kHead2d) + R"(dt: 0.0008
seed: 12345
robots:
  layout: {type: grid, counts: [3, 3], spacing: 0.9, center: [-4, 0.1], jitter: 0.05}
  radius: 0.15
  mass: {uniform: [1, 2]}
  damping: {uniform: [0.1, 0.3]}
region:
  rows:
    - {shape: ellipse, semi_axes: [4, 3]}
    - {shape: halfspace, normal: [0.3, 0.7], offset: 0.1}
    - {shape: annulus, inner: [0.5, 0.5], outer: [6, 6]}
  motion:
    origin: [{ramp: {initial: 0.1, rate: 0.3}}, [0.2, {sinusoid: {amplitude: 1.5, frequency_hz: 0.05}}]]
    rotation: {smooth_step: {from: 0, to: 1.2, t0: 1, t1: 4}}
    scale: [{spline: {times: [0, 1, 3], values: [1, 1.3, 0.9]}}, 1.1]
    shear: [0.05]
controller: {k_g: 8, alpha: 2, R: 0.5, r: 0.25, k_theta: 0.05}
disturbance: {type: sinusoid, bound: 0.5, frequencies_hz: [0.2, 0.5], weights: [0.3, 0.7]}
)");
  ExpectRoundTrip(s);
  // the resolved scene lists every robot explicitly
  EXPECT_NE(s.resolved_yaml.find("type: list"), std::string::npos);
  EXPECT_EQ(s.resolved_yaml.find("uniform"), std::string::npos);
}

TEST(SceneLoader, ResolvedYamlOf3dScene) {
  const Scene s = Load(std::string(kHead3d) + R"(robots:
  layout: {type: random, count: 12, box_min: [-1, -1, 0], box_max: [1, 1, 2], min_spacing: 0.6}
  mass: {uniform: [0.5, 0.7]}
region:
  rows: [{shape: superellipsoid, semi_axes: [2, 2, 1], exponent: 6, center: [0, 0, 1]}]
  motion: {rotation: {ramp: {rate: 0.2}}, axis: [1, 1, 1], shear: [0, {ramp: {rate: 0.01}}, 0]}
disturbance: {type: random, bound: 0.2, components: 3}
physics: {gravity: 9.81}
)",
                       {"controller.r=0.2", "controller.R=0.4"});
  ExpectRoundTrip(s);
}

// --- shipped scenes --------------------------------------------------------------------------

TEST(SceneLoader, SmokeSceneLoads) {
  const Scene s = LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/smoke.yaml");
  EXPECT_EQ(s.name, "smoke");
  EXPECT_EQ(s.dim, 2);
  EXPECT_EQ(s.n_robots(), 3);
  EXPECT_EQ(s.duration, 2.0);
  EXPECT_EQ(s.controller.gains[0].k_g, 8.0);
  EXPECT_EQ(s.controller.gains[0].R, 0.6);
  EXPECT_EQ(s.controller.gains[0].r, 0.3);
  EXPECT_FALSE(s.controller.motion.origin[0].IsConstant());
  ExpectRoundTrip(s);
}

TEST(SceneLoader, EveryShippedSceneLoads) {
  const std::filesystem::path dir = std::filesystem::path(REGIONTRACK_SOURCE_DIR) / "scenes";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    ++count;
    try {
      const Scene s = LoadSceneFile(entry.path().string());
      EXPECT_GT(s.n_robots(), 0);
      ExpectRoundTrip(s);
    } catch (const SceneError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(count, 1);
}

// --- errors: one test per rule, each checking file, line, column and key path ---------------

TEST(SceneErrors, WhatReadsFileLineColumnKeyRule) {
  const SceneError e = LoadError(Minimal2d() + "dt: 0\n");
  EXPECT_STREQ(e.what(), "test.yaml:8:5: dt: must be > 0, got 0");
}

TEST(SceneErrors, UnknownKeySuggestsTheClosest) {
  ExpectErrorAt(LoadError(Minimal2d() + "duraton: 2\n"), 8, 1, "duraton",
                "unknown key (did you mean duration?)");
  ExpectErrorAt(LoadError(Minimal2d() + "controller:\n  kg: 2\n"), 9, 3, "controller.kg",
                "unknown key (did you mean k_g?)");
  // nothing close: the allowed keys are listed
  ExpectErrorAt(LoadError(Minimal2d() + "physics: {zzzzzz: 1}\n"), 8, 11, "physics.zzzzzz",
                "allowed here: gravity, contacts");
}

TEST(SceneErrors, UnknownKeyOfALayoutType) {
  // 'positions' belongs to the list layout, not to a grid
  const std::string yaml = std::string(kHead2d) + R"(robots:
  layout: {type: grid, counts: [2, 1], spacing: 1, positions: [[0, 0]]}
)" + kEllipse;
  ExpectErrorAt(LoadError(yaml), 5, 52, "robots.layout.positions", "unknown key");
}

TEST(SceneErrors, DuplicateKey) {
  ExpectErrorAt(LoadError(Minimal2d() + "dt: 0.1\ndt: 0.2\n"), 9, 1, "dt",
                "duplicate key (first given at line 8)");
}

TEST(SceneErrors, WrongType) {
  ExpectErrorAt(LoadError(Minimal2d() + "dt: fast\n"), 8, 5, "dt",
                "expected a number, got the string 'fast'");
  // a quoted number is a string
  ExpectErrorAt(LoadError(Minimal2d() + "dt: \"0.1\"\n"), 8, 5, "dt", "expected a number");
  ExpectErrorAt(LoadError(Minimal2d() + "physics: {contacts: 1}\n"), 8, 21, "physics.contacts",
                "expected true or false");
  ExpectErrorAt(LoadError(Minimal2d() + "output: {record_every: 2.5}\n"), 8, 24,
                "output.record_every", "expected an integer");
  ExpectErrorAt(LoadError(Minimal2d() + "controller: [1, 2]\n"), 8, 13, "controller",
                "expected a map, got a list");
}

TEST(SceneErrors, UnknownChoiceSuggestsTheClosest) {
  ExpectErrorAt(LoadError(Minimal2d() + "controller: {type: conventinal}\n"), 8, 20,
                "controller.type",
                "must be one of proposed, conventional, not 'conventinal' "
                "(did you mean conventional?)");
}

TEST(SceneErrors, MissingRequiredKeyPointsAtItsMap) {
  // no duration: the root map (line 1, column 1)
  ExpectErrorAt(LoadError("name: t\ndim: 2\n" + std::string(kTwoRobots2d) + kEllipse), 1, 1,
                "duration", "required key is missing");
  // no positions in a list layout: the layout map
  ExpectErrorAt(LoadError(std::string(kHead2d) + "robots:\n  layout: {type: list}\n" + kEllipse), 5,
                11, "robots.layout.positions", "required key is missing");
}

TEST(SceneErrors, EmptySceneAndSyntaxError) {
  ExpectErrorAt(LoadError(""), 0, 0, "", "the scene is empty");
  ExpectErrorAt(LoadError("name: t\ndim: [2\n"), 3, 1, "", "end of sequence flow not found");
  try {
    LoadSceneFile("/nonexistent/scene.yaml");
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    ExpectErrorAt(e, 0, 0, "", "cannot open", "/nonexistent/scene.yaml");
  }
}

TEST(SceneErrors, DtMustBePositive) {
  ExpectErrorAt(LoadError(Minimal2d() + "dt: -0.001\n"), 8, 5, "dt", "must be > 0");
}

TEST(SceneErrors, DurationMustBePositive) {
  ExpectErrorAt(LoadError("name: t\ndim: 2\nduration: 0\n" + std::string(kTwoRobots2d) + kEllipse),
                3, 11, "duration", "must be > 0");
}

TEST(SceneErrors, AtMostABillionSteps) {
  ExpectErrorAt(LoadError(Minimal2d() + "dt: 1.0e-10\n"), 8, 5, "dt", "exceeds the limit of 1e9");
}

TEST(SceneErrors, DimMustBe2Or3) {
  ExpectErrorAt(LoadError("name: t\ndim: 4\nduration: 1\n" + std::string(kTwoRobots2d) + kEllipse),
                2, 6, "dim", "must be 2 or 3");
}

TEST(SceneErrors, RadiusMustBePositive) {
  const std::string yaml = std::string(kHead2d) + kTwoRobots2d + "  radius: 0\n" + kEllipse;
  ExpectErrorAt(LoadError(yaml), 6, 11, "robots.radius", "must be > 0, got 0");
}

TEST(SceneErrors, MassMustBePositive) {
  const std::string yaml = std::string(kHead2d) + kTwoRobots2d + "  mass: [1, 0]\n" + kEllipse;
  ExpectErrorAt(LoadError(yaml), 6, 13, "robots.mass.1", "must be > 0, got 0");
  const std::string uniform =
      std::string(kHead2d) + kTwoRobots2d + "  mass: {uniform: [-1, 2]}\n" + kEllipse;
  ExpectErrorAt(LoadError(uniform), 6, 20, "robots.mass.uniform.0", "must be > 0");
}

TEST(SceneErrors, DampingMustBeNonNegative) {
  const std::string yaml = std::string(kHead2d) + kTwoRobots2d + "  damping: -0.5\n" + kEllipse;
  ExpectErrorAt(LoadError(yaml), 6, 12, "robots.damping", "must be >= 0, got -0.5");
}

TEST(SceneErrors, PerRobotListNeedsOneValuePerRobot) {
  const std::string yaml = std::string(kHead2d) + kTwoRobots2d + "  mass: [1, 2, 3]\n" + kEllipse;
  ExpectErrorAt(LoadError(yaml), 6, 9, "robots.mass", "has 3 entries but the layout places 2");
}

TEST(SceneErrors, CountsMustBePositive) {
  const std::string grid = std::string(kHead2d) +
                           "robots:\n  layout: {type: grid, counts: [0, 2], spacing: 1}\n" +
                           kEllipse;
  ExpectErrorAt(LoadError(grid), 5, 33, "robots.layout.counts.0", "must be an integer in [1, ");
  const std::string random =
      std::string(kHead2d) +
      "robots:\n  layout: {type: random, count: 0, box_min: [0, 0], box_max: [1, 1]}\n" + kEllipse;
  ExpectErrorAt(LoadError(random), 5, 33, "robots.layout.count", "must be an integer in [1, ");
}

TEST(SceneErrors, RandomLayoutThatCannotBePlaced) {
  const std::string yaml =
      std::string(kHead2d) +
      "robots:\n  layout: {type: random, count: 10, box_min: [0, 0], box_max: [0.5, 0.5]}\n" +
      kEllipse;
  ExpectErrorAt(LoadError(yaml), 5, 11, "robots.layout", "could not place robot");
}

TEST(SceneErrors, RandomLayoutMinSpacingBelowADiameter) {
  const std::string yaml = std::string(kHead2d) +
                           "robots:\n  layout: {type: random, count: 2, box_min: [0, 0], "
                           "box_max: [5, 5], min_spacing: 0.1}\n" +
                           kEllipse;
  ExpectErrorAt(LoadError(yaml), 5, 83, "robots.layout.min_spacing",
                "must be >= 2 * robots.radius");
}

TEST(SceneErrors, SmallRMustBeBelowR) {
  ExpectErrorAt(LoadError(Minimal2d() + "controller:\n  R: 0.5\n  r: 0.5\n"), 10, 6, "controller.r",
                "r must be smaller than R");
}

TEST(SceneErrors, CoreGainRuleNamesTheGain) {
  const SceneError e = LoadError(Minimal2d() + "controller:\n  k_s: -1\n");
  ExpectErrorAt(e, 9, 8, "controller.k_s", "k_s must be positive and finite");
  EXPECT_EQ(e.rule.find("robot"), std::string::npos) << e.rule;  // gains are shared
}

TEST(SceneErrors, CoreRegionRuleNamesTheRowKey) {
  const std::string yaml = std::string(kHead2d) + kTwoRobots2d +
                           "region:\n  rows:\n    - {shape: superellipse, semi_axes: [2, 1], "
                           "exponent: 1.5}\n";
  ExpectErrorAt(LoadError(yaml), 8, 58, "region.rows.0.exponent", "exponent must be >= 2");
}

TEST(SceneErrors, AnnulusInnerMustBeInsideOuter) {
  const std::string yaml = std::string(kHead2d) + kTwoRobots2d +
                           "region:\n  rows: [{shape: annulus, inner: [3, 1], outer: [2, 2]}]\n";
  ExpectErrorAt(LoadError(yaml), 7, 34, "region.rows.0.inner", "must be smaller than outer");
}

TEST(SceneErrors, CoreDisturbanceRuleNamesTheKey) {
  ExpectErrorAt(LoadError(Minimal2d() + "disturbance:\n  type: sinusoid\n  frequencies_hz: [1, "
                                        "2]\n  weights: [1]\n"),
                11, 12, "disturbance.weights", "weights must have one entry per frequency");
}

TEST(SceneErrors, SingularTransformAtTimeZero) {
  ExpectErrorAt(
      LoadError(Minimal2d() + "  motion:\n    scale: [1, {ramp: {initial: 0, rate: 1}}]\n"), 9, 16,
      "region.motion.scale.1", "singular at t = 0");
}

TEST(SceneErrors, RotationAxisMustBeNonZeroAnd3dOnly) {
  ExpectErrorAt(LoadError(Minimal2d() + "  motion: {axis: [0, 0, 1]}\n"), 8, 18,
                "region.motion.axis", "3D scenes only");
  const std::string yaml = std::string(kHead3d) +
                           "robots:\n  layout: {type: list, positions: [[0, 0, 0]]}\n"
                           "region:\n  rows: [{shape: ellipsoid, semi_axes: [1, 1, 1]}]\n"
                           "  motion: {axis: [0, 0, 0]}\n";
  ExpectErrorAt(LoadError(yaml), 8, 18, "region.motion.axis", "non-zero");
}

TEST(SceneErrors, RobotsWithinRInTSpace) {
  // 0.4 m apart: no contact (radius 0.1), but T-distance 0.4 <= r = 0.5
  const std::string yaml = std::string(kHead2d) +
                           "robots:\n  layout: {type: list, positions: [[0, 0], [5, 5], [0.4, "
                           "0]]}\n" +
                           kEllipse;
  const SceneError e = LoadError(yaml);
  ExpectErrorAt(e, 5, 52, "robots.layout.positions.2", "robots 0 and 2 start at T-distance 0.4");
}

TEST(SceneErrors, RobotsOverlapPhysically) {
  // 0.15 m apart with radius 0.1; the region is scaled by 0.1, so T-distance is 1.5 > r
  const std::string yaml = std::string(kHead2d) +
                           "robots:\n  layout: {type: list, positions: [[0, 0], [0.15, 0]]}\n" +
                           kEllipse + "  motion: {scale: 0.1}\n";
  ExpectErrorAt(LoadError(yaml), 5, 44, "robots.layout.positions.1",
                "robots 0 and 1 overlap: world distance 0.15 m < r_i + r_j = 0.2 m");
}

TEST(SceneErrors, RobotBeyondMonitorBounds) {
  ExpectErrorAt(LoadError(Minimal2d() + "monitor: {bounds: 0.5}\n"), 5, 44,
                "robots.layout.positions.1", "beyond monitor.bounds");
}

TEST(SceneErrors, NoZInA2dScene) {
  const std::string yaml = std::string(kHead2d) +
                           "robots:\n  layout: {type: list, positions: [[0, 0, 1], [1, 0]]}\n" +
                           kEllipse;
  ExpectErrorAt(LoadError(yaml), 5, 36, "robots.layout.positions.0", "a 2D scene has no z");
  // and a 3D vector needs three entries
  const std::string three = std::string(kHead3d) +
                            "robots:\n  layout: {type: list, positions: [[0, 0]]}\n"
                            "region:\n  rows: [{shape: ellipsoid, semi_axes: [1, 1, 1]}]\n";
  ExpectErrorAt(LoadError(three), 5, 36, "robots.layout.positions.0", "expected 3 entries");
}

TEST(SceneErrors, NoGravityInA2dScene) {
  ExpectErrorAt(LoadError(Minimal2d() + "physics:\n  gravity: 9.81\n"), 9, 12, "physics.gravity",
                "must be 0 in a 2D scene");
}

TEST(SceneErrors, RecordEveryAtLeastOne) {
  ExpectErrorAt(LoadError(Minimal2d() + "output: {record_every: 0}\n"), 8, 24,
                "output.record_every", "must be an integer in [1, ");
}

TEST(SceneErrors, CheckEveryAtLeastOne) {
  ExpectErrorAt(LoadError(Minimal2d() + "monitor: {check_every: -2}\n"), 8, 24,
                "monitor.check_every", "must be an integer in [1, ");
}

TEST(SceneErrors, InsideToleranceNonNegative) {
  ExpectErrorAt(LoadError(Minimal2d() + "inside_tolerance: -0.01\n"), 8, 19, "inside_tolerance",
                "must be >= 0");
}

TEST(SceneErrors, TimeFunctionErrors) {
  // two kinds in one map
  ExpectErrorAt(LoadError(Minimal2d() + "  motion: {rotation: {ramp: {rate: 1}, spline: {}}}\n"), 8,
                22, "region.motion.rotation", "exactly one key");
  // smooth step backwards in time
  ExpectErrorAt(LoadError(Minimal2d() +
                          "  motion: {rotation: {smooth_step: {from: 0, to: 1, t0: 2, t1: 1}}}\n"),
                8, 64, "region.motion.rotation.smooth_step.t1", "t1 must be greater than t0");
  // a spline needs increasing times
  ExpectErrorAt(
      LoadError(Minimal2d() + "  motion: {rotation: {spline: {times: [0, 0], values: [1, 2]}}}\n"),
      8, 39, "region.motion.rotation.spline.times", "strictly increasing");
  // origin needs one function per axis
  ExpectErrorAt(LoadError(Minimal2d() + "  motion: {origin: [0]}\n"), 8, 20, "region.motion.origin",
                "expected 2 entries");
}

TEST(SceneErrors, OverrideOfAnUnknownKey) {
  const SceneError e = LoadError(Minimal2d(), {"controller.kg=1"});
  ExpectErrorAt(e, 0, 0, "controller.kg", "unknown key (did you mean k_g?)",
                "--set controller.kg=1");
  EXPECT_STREQ(e.what(), "--set controller.kg=1: controller.kg: unknown key (did you mean k_g?)");
}

TEST(SceneErrors, OverrideWithABadValue) {
  ExpectErrorAt(LoadError(Minimal2d(), {"dt=abc"}), 0, 0, "dt", "expected a number",
                "--set dt=abc");
  ExpectErrorAt(LoadError(Minimal2d(), {"dt=[1"}), 0, 0, "dt", "not valid YAML", "--set dt=[1");
}

TEST(SceneErrors, OverrideSyntaxAndPath) {
  ExpectErrorAt(LoadError(Minimal2d(), {"dt"}), 0, 0, "", "key.path=value", "--set dt");
  ExpectErrorAt(LoadError(Minimal2d(), {"region.rows.5.semi_axes=[1, 1]"}), 0, 0, "region.rows.5",
                "out of range", "--set region.rows.5.semi_axes=[1, 1]");
  ExpectErrorAt(LoadError(Minimal2d(), {"region.rows.first=1"}), 0, 0, "region.rows.first",
                "is a list", "--set region.rows.first=1");
  ExpectErrorAt(LoadError(Minimal2d(), {"duration.x=1"}), 0, 0, "duration.x", "single value",
                "--set duration.x=1");
}

// --- hardening: hostile input, structured core errors ----------------------------------------

TEST(SceneHardening, NamesArePlainFileNames) {
  ExpectErrorAt(LoadError(Minimal2d(), {"name=../../../escaped"}), 0, 0, "name", "plain file name",
                "--set name=../../../escaped");
  const std::string tail = std::string("dim: 2\nduration: 1.0\n") + kTwoRobots2d + kEllipse;
  ExpectErrorAt(LoadError("name: ../../../escaped\n" + tail), 1, 7, "name", "no '/'");
  ExpectErrorAt(LoadError("name: a\\b\n" + tail), 1, 7, "name", "no '/' or '\\'");
  ExpectErrorAt(LoadError("name: ..\n" + tail), 1, 7, "name", "not '..'");
  ExpectErrorAt(LoadError("name: \"\"\n" + tail), 1, 7, "name", "must not be empty");
  ExpectErrorAt(LoadError("name: \"a\\0b\"\n" + tail), 1, 7, "name", "control characters");
  ExpectErrorAt(LoadError("name: \"a\\tb\"\n" + tail), 1, 7, "name", "control characters");
  ExpectErrorAt(LoadError("name: " + std::string(300, 'x') + "\n" + tail), 1, 7, "name",
                "at most 255 bytes");
  EXPECT_EQ(Load("name: paper2d-v2.final_\xc3\xa9\n" + tail).name, "paper2d-v2.final_\xc3\xa9");
}

TEST(SceneHardening, NonFiniteDerivedValuesAreRefused) {
  // each number within its bound, the row's value at a robot infinite: (1 / 1e-200)^2
  const SceneError row = LoadError(Minimal2d(), {"region.rows.0.semi_axes=[1.0e-200, 1.0e-200]"});
  EXPECT_EQ(row.key_path, "region.rows.0") << row.what();
  EXPECT_NE(row.rule.find("not finite"), std::string::npos) << row.what();
  // the same row in paper3d
  const SceneError paper3d =
      LoadFileError(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper3d.yaml",
                    {"region.rows.0.semi_axes=[1.0e-200, 1.0e-200, 1.0e-200]"});
  EXPECT_EQ(paper3d.key_path.rfind("region.rows.0", 0), 0u) << paper3d.what();
}

// ---- world bounds: every number a scene gives, and every motion over the run ----

TEST(SceneWorldBounds, EveryNumberIsWithinItsBound) {
  // numbers at the largest double were finite and passed; each is now refused where it stands
  ExpectErrorAt(LoadError(Minimal2d(), {"region.rows.0.center=[0, 1.7976931348623157e308]"}), 0, 0,
                "region.rows.0.center.1", "must be within \u00b11e6 m (the bound on lengths",
                "--set region.rows.0.center=[0, 1.7976931348623157e308]");
  ExpectErrorAt(LoadError(Minimal2d() + "  motion: {origin: [{ramp: {rate: 1.0e308}}, 0]}\n"), 8,
                35, "region.motion.origin.0.ramp.rate",
                "within \u00b11e6 m/s (the bound on speeds)");
  const SceneError gain = LoadError(Minimal2d(), {"controller.k_s=1.0e308"});
  EXPECT_EQ(gain.key_path, "controller.k_s") << gain.what();
  EXPECT_NE(gain.rule.find("controller gains"), std::string::npos) << gain.what();
  // one of every kind of number: the key path and the unit in the rule
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"robots.layout.velocities=[[2.0e6, 0], [0, 0]]", "m/s"},
      {"robots.radius=2.0e6", " m "},
      {"robots.mass=2.0e6", "kg"},
      {"robots.mass={uniform: [1, 2.0e6]}", "kg"},
      {"robots.damping=2.0e6", "N s/m"},
      {"robots.max_force=2.0e6", "N"},
      {"duration=2.0e6", " s "},
      {"dt=2.0e6", " s "},
      {"inside_tolerance=2.0e6", " m "},
      {"controller.R=2.0e6", " m "},
      {"controller.theta_hat0=[1, 2.0e6]", "gains"},
      {"controller.obstacle.k=2.0e6", "gains"},
      {"disturbance.bound=2.0e6", "N"},
      {"disturbance.frequencies_hz=[2.0e6]", "Hz"},
      {"disturbance.t_end=-2.0e6", " s "},
      {"region.rows.0.semi_axes=[2.0e6, 1]", " m "},
      {"region.motion.rotation={sinusoid: {amplitude: 1, frequency_hz: 1, phase: 2.0e6}}", "rad"},
      {"region.motion.scale={ramp: {initial: 1, rate: 2.0e6}}", "1/s"},
      {"region.motion.origin=[{spline: {times: [0, 2.0e6], values: [0, 1]}}, 0]", " s "},
      {"render.orbit_period=2.0e6", " s "},
      {"obstacles=[{shape: sphere, center: [5, 5], radius: 2.0e6}]", " m "},
      {"obstacles=[{shape: box, center: [5, 5], half_extents: [1, 1], rotation: 2.0e6}]", "rad"},
      {"obstacles=[{shape: capsule, from: [5, 5], to: [-2.0e6, 5], radius: 1}]", " m "},
  };
  for (const auto& [set, unit] : cases) {
    SCOPED_TRACE(set);
    const SceneError e = LoadError(Minimal2d(), {set});
    EXPECT_EQ(e.file, "--set " + set) << e.what();
    EXPECT_NE(e.rule.find("must be within \u00b11e6"), std::string::npos) << e.what();
    EXPECT_NE(e.rule.find(unit), std::string::npos) << e.what();
  }
  // the robots a layout places, not only its numbers: 2000 robots 2 km apart reach 2e6 m
  const SceneError grid = LoadError(
      Minimal2d(),
      {"robots.layout={type: grid, counts: [2000, 1], spacing: 2000}", "monitor.bounds=1.0e300"});
  EXPECT_EQ(grid.key_path, "robots.layout") << grid.what();
  EXPECT_NE(grid.rule.find("robot 0 starts at x = -1999000 m"), std::string::npos) << grid.what();
  // a count of sinusoids evaluated at every step: 2e9 of them hung the run
  ExpectErrorAt(LoadError(Minimal2d() + "disturbance: {type: random, components: 2000000000}\n"), 8,
                41, "disturbance.components", "must be an integer in [1, 1000]");
  // the bound itself is allowed, and monitor.bounds is a threshold without one
  EXPECT_EQ(Load(Minimal2d(), {"controller.k_s=1.0e6"}).controller.gains[0].k_s, 1.0e6);
  EXPECT_EQ(Load(Minimal2d(), {"monitor.bounds=1.0e300"}).monitor.bounds, 1.0e300);
  // integers keep their own ranges
  EXPECT_EQ(Load(Minimal2d(), {"seed=18446744073709551615"}).seed, 18446744073709551615ULL);
}

TEST(SceneWorldBounds, HugeObstaclesAreRefusedAtTheirNumber) {
  // a sphere far away, and a huge sphere across the robots' path
  ExpectErrorAt(LoadError(Minimal2d() + "obstacles:\n  - {shape: sphere, center: [1e300, 0], "
                                        "radius: 1.0}\n"),
                9, 30, "obstacles.0.center.0", "within \u00b11e6 m");
  ExpectErrorAt(LoadError(Minimal2d() + "obstacles:\n  - {shape: sphere, center: [0, 1e160], "
                                        "radius: 1e160}\n"),
                9, 33, "obstacles.0.center.1", "within \u00b11e6 m");
  // a far polygon was refused with a wrong start clearance ("-0.1 m"): now at its vertex
  const SceneError polygon =
      LoadError(Minimal2d() +
                "obstacles:\n  - {shape: polygon, vertices: [[1e300, 0], [1.1e300, 0], "
                "[1e300, 1e299]]}\n");
  EXPECT_EQ(polygon.key_path, "obstacles.0.vertices.0.0") << polygon.what();
  EXPECT_EQ(polygon.rule.find("clearance"), std::string::npos) << polygon.what();
}

TEST(SceneWorldBounds, MotionsStayWithinTheBoundOverTheRun) {
  // a region ramp within its bound whose value leaves the world before the end (2e6 m at 2 s)
  ExpectErrorAt(
      LoadError(Minimal2d() + "  motion: {origin: [{ramp: {rate: 1.0e6}}, 0]}\n", {"duration=2"}),
      8, 21, "region.motion.origin.0", "value reaches");
  // an obstacle's motion: its number, then its value over the run, then its rate
  const std::string sphere = "obstacles:\n  - {shape: sphere, center: [5, 5], radius: 1, motion: ";
  ExpectErrorAt(LoadError(Minimal2d() + sphere + "{origin: [{ramp: {rate: 1e308}}, 0]}}\n"), 9, 80,
                "obstacles.0.motion.origin.0.ramp.rate", "within \u00b11e6 m/s");
  const SceneError value =
      LoadError(Minimal2d() + sphere + "{origin: [{ramp: {rate: 1.0e6}}, 0]}}\n", {"duration=2"});
  ExpectErrorAt(value, 9, 66, "obstacles.0.motion.origin.0",
                "value reaches 1031250 m at t = 1.03125 s");
  const SceneError rate =
      LoadError(Minimal2d() + sphere +
                "{origin: [0, {sinusoid: {amplitude: 1.0e6, frequency_hz: 1, phase: 0}}]}}\n");
  ExpectErrorAt(rate, 9, 69, "obstacles.0.motion.origin.1", "rate reaches");
  const SceneError angle = LoadError(
      Minimal2d() + sphere + "{rotation: {ramp: {initial: 0, rate: 1.0e6}}}}\n", {"duration=2"});
  EXPECT_EQ(angle.key_path, "obstacles.0.motion.rotation") << angle.what();
  EXPECT_NE(angle.rule.find("rad"), std::string::npos) << angle.what();
  // a motion within the bounds loads
  EXPECT_EQ(Load(Minimal2d() + sphere + "{origin: [{ramp: {rate: 1.0e3}}, 0]}}\n")
                .controller.obstacles.obstacles.size(),
            1u);
}

TEST(SceneHardening, DurationIsAWholeNumberOfSteps) {
  ExpectErrorAt(LoadError(Minimal2d(), {"duration=1.0e-9"}), 0, 0, "duration",
                "shorter than one step of dt = 0.001 s", "--set duration=1.0e-9");
  ExpectErrorAt(LoadError(Minimal2d(), {"dt=1", "duration=0.5"}), 0, 0, "duration",
                "shortest valid duration is 1 s", "--set duration=0.5");
  const SceneError e = LoadError(Minimal2d(), {"dt=0.3"});
  ExpectErrorAt(e, 3, 11, "duration", "not a whole number of steps of dt = 0.3 s");
  EXPECT_NE(e.rule.find("nearest valid durations are 0.9 s and 1.2 s"), std::string::npos)
      << e.rule;
  // the suggestions are valid, and so are durations that are whole steps up to rounding
  EXPECT_EQ(Load(Minimal2d(), {"dt=0.3", "duration=0.9"}).steps(), 3);
  EXPECT_EQ(Load(Minimal2d(), {"duration=0.05"}).steps(), 50);
  EXPECT_EQ(Load(Minimal2d(), {"dt=0.001", "duration=0.001"}).steps(), 1);
}

TEST(SceneHardening, MemoryIsEstimatedBeforeRobotsAreMade) {
  // 1e7 robots: refused from the counts, before a single robot is placed
  const SceneError grid = LoadError(std::string(kHead2d) +
                                    "robots:\n  layout: {type: grid, counts: [10000, 1000], "
                                    "spacing: 1}\n" +
                                    kEllipse);
  ExpectErrorAt(grid, 5, 32, "robots.layout.counts", "GB");
  EXPECT_NE(grid.rule.find("10000000 robots"), std::string::npos) << grid.rule;
  const SceneError random = LoadError(
      std::string(kHead2d) +
      "robots:\n  layout: {type: random, count: 10000000, box_min: [0, 0], box_max: [1, 1]}\n" +
      kEllipse);
  ExpectErrorAt(random, 5, 33, "robots.layout.count", "lower the robot count");
  // 2e5 robots all within R = 1e6 of each other: ~2e10 neighbour pairs, refused at R
  const SceneError pairs = LoadError(
      std::string(kHead2d) + "robots:\n  layout: {type: grid, counts: [500, 400], spacing: 1}\n" +
      "region:\n  rows: [{shape: ellipse, semi_axes: [400, 400]}]\ncontroller: {R: 1.0e6}\n");
  ExpectErrorAt(pairs, 8, 17, "controller.R", "pairs of robots within sensing range");
  EXPECT_NE(pairs.rule.find("lower controller.R"), std::string::npos) << pairs.rule;
}

TEST(SceneHardening, ErrorsOfADocumentNameItsFile) {
  // an empty scene plus an override: the file, not an empty name
  const SceneError empty = LoadError("", {"dt=0.001"});
  EXPECT_EQ(empty.file, "test.yaml") << empty.what();
  EXPECT_EQ(empty.key_path, "dim");
  EXPECT_EQ(std::string(empty.what()).rfind("test.yaml: dim: ", 0), 0u) << empty.what();
  EXPECT_EQ(LoadError("# only a comment\n", {"name=x"}).file, "test.yaml");
  // a document that is not a map: the document's fault, not the override's
  ExpectErrorAt(LoadError("5\n", {"dt=0.001"}), 1, 1, "", "a scene is a map of keys");
  ExpectErrorAt(LoadError("[1, 2]\n", {"dim=2"}), 1, 1, "", "a scene is a map of keys");
}

TEST(SceneHardening, CoreErrorsAreMappedByTheirFieldsNotTheirText) {
  // the same fields with any message map to the same key
  for (const std::string message : {"k_g must be positive", "reworded entirely", ""}) {
    EXPECT_EQ(
        SceneKeyOf(ValidationError(ValidationSubject::kController, "k_g", message, 3), {}, {}),
        "controller.k_g");
    EXPECT_EQ(SceneKeyOf(ValidationError(ValidationSubject::kRegion, "semi_axes", message, 2),
                         {0, 1, 1}, {"semi_axes", "outer", "inner"}),
              "region.rows.1.inner");
    EXPECT_EQ(SceneKeyOf(ValidationError(ValidationSubject::kRegion, "centre", message, 0), {0},
                         {"semi_axes"}),
              "region.rows.0.center");
    EXPECT_EQ(
        SceneKeyOf(ValidationError(ValidationSubject::kDisturbance, "frequencies_hz", message), {},
                   {}),
        "disturbance.frequencies_hz");
    EXPECT_EQ(
        SceneKeyOf(ValidationError(ValidationSubject::kController, "gravity", message), {}, {}),
        "physics.gravity");
    EXPECT_EQ(
        SceneKeyOf(ValidationError(ValidationSubject::kMotion, "rotation_axis", message), {}, {}),
        "region.motion.axis");
  }
  // core says which parameter and robot, as data
  ControllerModel model;
  model.region.rows.push_back(MakeEllipsoid(Vec3::Zero(), Vec3::Ones()));
  model.gains.assign(3, RobotGains{});
  model.gains[2].k_beta = -1.0;
  try {
    ValidateControllerModel(model);
    ADD_FAILURE() << "expected a ValidationError";
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.subject, ValidationSubject::kController);
    EXPECT_EQ(e.parameter, "k_beta");
    EXPECT_EQ(e.index, 2);
  }
  // and through a scene: an annulus's inner semi-axes at its own key
  ExpectErrorAt(LoadError(std::string(kHead2d) + kTwoRobots2d +
                          "region:\n  rows: [{shape: ellipse, semi_axes: [2, 1]}]\n" +
                          "disturbance: {type: sinusoid, bound: 1, frequencies_hz: []}\n"),
                8, 57, "disturbance.frequencies_hz", "at least one frequency");
}

}  // namespace
}  // namespace rt

// Tests for the obstacle keys of scenes/scene_loader (obstacles: [...], controller.obstacle) and
// for scenes/obj_mesh: every shape in 2D and 3D with its motion, the resolved-YAML round trip
// (bit for bit), and one test per rule (each checking where the error points): unknown shape
// or key, a clockwise or non-convex polygon, a polygon in 3D and a mesh in 2D, a missing,
// malformed or open mesh file, r >= R, and a robot starting within obstacle.r of an obstacle.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/obstacle.h"
#include "scenes/obj_mesh.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

// lines 1-7: head, two robots at (0, 0) and (1, 0) (radius 0.1), an ellipse
constexpr const char* kMinimal2d =
    "name: t\ndim: 2\nduration: 1.0\n"
    "robots:\n  layout: {type: list, positions: [[0, 0], [1, 0]]}\n"
    "region:\n  rows: [{shape: ellipse, semi_axes: [2, 1]}]\n";
constexpr const char* kMinimal3d =
    "name: t\ndim: 3\nduration: 1.0\n"
    "robots:\n  layout: {type: list, positions: [[0, 0, 0], [1, 0, 0]]}\n"
    "region:\n  rows: [{shape: ellipsoid, semi_axes: [2, 1, 1]}]\n";

Scene Load(const std::string& yaml) { return LoadSceneString(yaml, "test.yaml"); }

SceneError LoadError(const std::string& yaml) {
  try {
    Load(yaml);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError for:\n" << yaml;
  return SceneError("", 0, 0, "", "");
}

void ExpectErrorAt(const SceneError& e, int line, int column, const std::string& key_path,
                   const std::string& rule_part) {
  EXPECT_EQ(e.file, "test.yaml") << e.what();
  EXPECT_EQ(e.line, line) << e.what();
  EXPECT_EQ(e.column, column) << e.what();
  EXPECT_EQ(e.key_path, key_path) << e.what();
  EXPECT_NE(e.rule.find(rule_part), std::string::npos)
      << "rule '" << e.rule << "' does not mention '" << rule_part << "'";
}

/// A closed unit cube (or with its last face missing) as an OBJ file in the temp directory.
std::string WriteCube(const std::string& name, bool closed) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream out(path);
  out << "# cube\no cube\n";
  for (int k = 0; k < 8; ++k)
    out << "v " << ((k & 1) ? 0.5 : -0.5) << " " << ((k & 2) ? 0.5 : -0.5) << " "
        << ((k & 4) ? 0.5 : -0.5) << "\n";
  // quads, counter-clockwise seen from outside, 1-based
  out << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\n";
  if (closed) out << "f 2/1/1 4/1/1 8/1/1 6/1/1\n";
  return path.string();
}

double DistanceAt(const Obstacle& o, double t, const Vec3& x) {
  return DistanceToObstacle(o, EvaluateObstaclePose(o, t), x).distance;
}

bool SameBits(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

TEST(SceneObstacles, EveryShapeIn2dWithMotionAndGains) {
  const Scene scene =
      Load(std::string(kMinimal2d) +
           "controller:\n  obstacle: {k: 0.7, R: 0.8, r: 0.3}\n"
           "obstacles:\n"
           "  - {shape: sphere, center: [2.0, 3.5], radius: 0.6}\n"
           "  - {shape: box, center: [6.0, -2.0], half_extents: [0.5, 2.0], "
           "rotation: 0.3}\n"
           "  - {shape: capsule, from: [0, 4], to: [3, 5], radius: 0.2}\n"
           "  - {shape: polygon, vertices: [[8, 1], [9, 1], [8.5, 2.5]]}\n"
           "  - shape: sphere\n"
           "    center: [0, 0]\n"
           "    radius: 1\n"
           "    motion: {origin: [{ramp: {initial: -5, rate: 0.5}}, 0], rotation: 0.1}\n");
  const ObstacleField& f = scene.controller.obstacles;
  ASSERT_EQ(f.obstacles.size(), 5u);
  EXPECT_EQ(f.gains.k, 0.7);
  EXPECT_EQ(f.gains.R, 0.8);
  EXPECT_EQ(f.gains.r, 0.3);
  EXPECT_EQ(f.robot_radius, std::vector<double>({0.1, 0.1}));
  EXPECT_EQ(f.obstacles[0].shape, ObstacleShape::kSphere);
  EXPECT_DOUBLE_EQ(DistanceAt(f.obstacles[0], 0.0, Vec3(2.0, 5.0, 0.0)), 0.9);
  EXPECT_EQ(f.obstacles[1].shape, ObstacleShape::kBox);
  EXPECT_NEAR(f.obstacles[1].orientation(1, 0), std::sin(0.3), 1e-15);
  EXPECT_EQ(f.obstacles[2].shape, ObstacleShape::kCapsule);
  EXPECT_EQ(f.obstacles[3].vertices.size(), 3u);
  EXPECT_TRUE(f.obstacles[4].motion.IsStatic() == false);
  // the moving sphere is at x = -5 + 0.5 t
  EXPECT_DOUBLE_EQ(DistanceAt(f.obstacles[4], 4.0, Vec3(-3.0, 3.0, 0.0)), 2.0);
  EXPECT_NO_THROW(ValidateControllerModel(scene.controller));
}

TEST(SceneObstacles, EveryShapeIn3dAndMeshFiles) {
  const std::string cube = WriteCube("regiontrack_scene_obstacles_cube.obj", true);
  const Scene scene =
      Load(std::string(kMinimal3d) +
           "obstacles:\n"
           "  - {shape: sphere, center: [2, 3, 1], radius: 0.6}\n"
           "  - {shape: box, center: [6, -2, 0], half_extents: [0.5, 2, 1], "
           "rotation: {axis: [0, 0, 2], angle: 0.3}}\n"
           "  - {shape: capsule, from: [0, 4, 0], to: [3, 5, 1], radius: 0.2}\n"
           "  - shape: mesh\n"
           "    file: " +
           cube +
           "\n"
           "    motion: {origin: [4, 0, {sinusoid: {amplitude: 1, "
           "frequency_hz: 0.5}}], rotation: {ramp: {rate: 0.2}}, axis: [1, 0, 0]}\n");
  const ObstacleField& f = scene.controller.obstacles;
  ASSERT_EQ(f.obstacles.size(), 4u);
  EXPECT_EQ(f.gains.k, ObstacleGains().k);  // defaults
  EXPECT_NEAR(f.obstacles[1].orientation(1, 0), std::sin(0.3), 1e-15);
  ASSERT_EQ(f.obstacles[3].shape, ObstacleShape::kMesh);
  ASSERT_TRUE(f.obstacles[3].mesh);
  // the cube (half extent 0.5) is centred at (4, 0, 0) at t = 0: 1 m above its top face
  EXPECT_NEAR(DistanceAt(f.obstacles[3], 0.0, Vec3(4.0, 0.0, 1.5)), 1.0, 1e-12);
  EXPECT_NO_THROW(ValidateControllerModel(scene.controller));
}

TEST(SceneObstacles, ResolvedYamlReloadsBitForBit) {
  const std::string cube = WriteCube("regiontrack_scene_obstacles_cube2.obj", true);
  const Scene a = Load(std::string(kMinimal3d) +
                       "controller: {obstacle: {k: 0.25}}\n"
                       "obstacles:\n"
                       "  - {shape: box, center: [6, -2, 0], half_extents: [0.5, 2, 1], "
                       "rotation: {axis: [0.3, 0, 1], angle: 0.3}}\n"
                       "  - {shape: mesh, file: " +
                       cube +
                       ", motion: {origin: [{ramp: {initial: 4, rate: -0.3}}, 0.1, 0], "
                       "rotation: {sinusoid: {amplitude: 0.5, frequency_hz: 0.2}}}}\n");
  EXPECT_NE(a.resolved_yaml.find("obstacles:"), std::string::npos);
  const Scene b = Load(a.resolved_yaml);
  EXPECT_EQ(a.resolved_yaml, b.resolved_yaml);
  ASSERT_EQ(b.controller.obstacles.obstacles.size(), 2u);
  EXPECT_EQ(b.controller.obstacles.gains.k, 0.25);
  for (size_t k = 0; k < 2; ++k)
    for (double t : {0.0, 1.3, 7.0}) {
      const Vec3 x(3.0, 1.0, -0.5);
      EXPECT_TRUE(SameBits(DistanceAt(a.controller.obstacles.obstacles[k], t, x),
                           DistanceAt(b.controller.obstacles.obstacles[k], t, x)));
    }
  // a scene without obstacles resolves without the keys
  const Scene plain = Load(kMinimal2d);
  EXPECT_EQ(plain.resolved_yaml.find("obstacle"), std::string::npos);
  EXPECT_TRUE(plain.controller.obstacles.empty());
}

TEST(SceneObstacleErrors, ShapeAndKeys) {
  ExpectErrorAt(LoadError(std::string(kMinimal2d) + "obstacles:\n  - {shape: cone}\n"), 9, 13,
                "obstacles.0.shape", "must be one of");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) + "obstacles:\n  - {center: [1, 1]}\n"), 9, 5,
                "obstacles.0.shape", "required key is missing");
  ExpectErrorAt(
      LoadError(std::string(kMinimal2d) + "obstacles:\n  - {shape: sphere, center: [5, 5]}\n"), 9,
      5, "obstacles.0.radius", "required key is missing");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) +
                          "obstacles:\n  - {shape: sphere, center: [5, 5], radius: 1, "
                          "half_extents: [1, 1]}\n"),
                9, 48, "obstacles.0.half_extents", "unknown key");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) +
                          "obstacles:\n  - {shape: sphere, center: [5, 5], radius: -1}\n"),
                9, 45, "obstacles.0.radius", "> 0");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) +
                          "obstacles:\n  - {shape: sphere, center: [5, 5], radius: 1, "
                          "motion: {axis: [0, 0, 1]}}\n"),
                9, 63, "obstacles.0.motion.axis", "3D scenes only");
}

TEST(SceneObstacleErrors, PolygonMustBeConvexAndCounterClockwise) {
  ExpectErrorAt(LoadError(std::string(kMinimal2d) +
                          "obstacles:\n  - {shape: polygon, vertices: [[8, 1], [8.5, 2.5], "
                          "[9, 1]]}\n"),
                9, 32, "obstacles.0.vertices", "counter-clockwise");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) +
                          "obstacles:\n  - {shape: polygon, vertices: [[5, 5], [7, 5], [6, 5.5], "
                          "[7, 7], [5, 7]]}\n"),
                9, 32, "obstacles.0.vertices", "convex");
  ExpectErrorAt(LoadError(std::string(kMinimal3d) +
                          "obstacles:\n  - {shape: polygon, vertices: [[5, 5], [7, 5], [6, 7]]}\n"),
                9, 13, "obstacles.0.shape", "2D only");
}

TEST(SceneObstacleErrors, MeshMustExistParseAndBeClosed) {
  ExpectErrorAt(LoadError(std::string(kMinimal3d) +
                          "obstacles:\n  - {shape: mesh, file: /nonexistent/rock.obj}\n"),
                9, 25, "obstacles.0.file", "cannot open");
  const std::filesystem::path bad =
      std::filesystem::temp_directory_path() / "regiontrack_scene_obstacles_bad.obj";
  std::ofstream(bad) << "v 0 0 0\nv 1 0 zero\n";
  const SceneError e = LoadError(std::string(kMinimal3d) +
                                 "obstacles:\n  - {shape: mesh, file: " + bad.string() + "}\n");
  ExpectErrorAt(e, 9, 25, "obstacles.0.file", "'zero' is not a finite number");
  EXPECT_NE(e.rule.find(":2)"), std::string::npos) << e.rule;  // the OBJ line
  const std::string open = WriteCube("regiontrack_scene_obstacles_open.obj", false);
  ExpectErrorAt(
      LoadError(std::string(kMinimal3d) + "obstacles:\n  - {shape: mesh, file: " + open + "}\n"), 9,
      25, "obstacles.0.file", "is not closed");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) + "obstacles:\n  - {shape: mesh, file: " +
                          WriteCube("regiontrack_scene_obstacles_cube3.obj", true) + "}\n"),
                9, 13, "obstacles.0.shape", "3D only");
}

TEST(SceneObstacleErrors, GainsAndStartClearance) {
  ExpectErrorAt(LoadError(std::string(kMinimal2d) + "controller:\n  obstacle: {R: 0.5, r: 0.5}\n"),
                9, 25, "controller.obstacle.r", "smaller than R");
  ExpectErrorAt(LoadError(std::string(kMinimal2d) + "controller:\n  obstacle: {k: 0}\n"), 9, 17,
                "controller.obstacle.k", "> 0");
  // robot 1 at (1, 0), radius 0.1: the sphere's surface is 0.3 m from its centre, clearance 0.2
  ExpectErrorAt(LoadError(std::string(kMinimal2d) +
                          "obstacles:\n  - {shape: sphere, center: [1.8, 0], radius: 0.5}\n"),
                5, 44, "robots.layout.positions.1", "robot 1 starts at clearance 0.2");
  EXPECT_NE(
      LoadError(std::string(kMinimal2d) +
                "obstacles:\n  - {shape: sphere, center: [1.8, 0], radius: 0.5}\n")
          .rule.find("m from obstacle 0 (sphere, obstacles.0) <= controller.obstacle.r = 0.25 m"),
      std::string::npos);
  // clearance 0.3 > r: accepted
  EXPECT_NO_THROW(Load(std::string(kMinimal2d) +
                       "obstacles:\n  - {shape: sphere, center: [1.9, 0], radius: 0.5}\n"));
}

TEST(ObjMesh, ParsesFacesAndRejectsBadLines) {
  const TriangleMesh m = ParseObj(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n"
      "f 1 3 2\nf 1//1 2//1 4//1\nf -4 -1 -2\nf 2 3 4\n");
  EXPECT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(m.faces[2], (std::array<int, 3>{0, 3, 2}));
  EXPECT_EQ(CheckClosed(m), "");
  try {
    ParseObj("v 0 0 0\nf 1 2 3\n");
    ADD_FAILURE();
  } catch (const ObjError& e) {
    EXPECT_EQ(e.line, 2);
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos);
  }
  EXPECT_THROW(ParseObj("v 0 0 0\n"), ObjError);
  EXPECT_THROW(ParseObj("v 0 0\n"), ObjError);
}

}  // namespace

TEST(SceneObstacleErrors, MeshVerticesAreWithinTheWorldBound) {
  // a closed cube with corners at +-half: FCL's broadphase crashed on corners from about 1e155
  auto write_cube = [](const std::string& name, const std::string& half) {
    const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
    std::ofstream out(path);
    for (int k = 0; k < 8; ++k)
      out << "v " << ((k & 1) ? "" : "-") << half << " " << ((k & 2) ? "" : "-") << half << " "
          << ((k & 4) ? "" : "-") << half << "\n";
    out << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
    return path.string();
  };
  const std::string huge = write_cube("regiontrack_scene_obstacles_huge.obj", "1e300");
  const SceneError e =
      LoadError(std::string(kMinimal3d) + "obstacles:\n  - {shape: mesh, file: " + huge + "}\n");
  ExpectErrorAt(e, 9, 25, "obstacles.0.file", "vertex 1 has x = -1.0e+300");
  EXPECT_NE(e.rule.find("within \u00b11e6 m"), std::string::npos) << e.rule;
  // at the bound the vertices pass: the robots, inside this cube, fail the start clearance
  const std::string large = write_cube("regiontrack_scene_obstacles_large.obj", "1e6");
  EXPECT_NE(
      LoadError(std::string(kMinimal3d) + "obstacles:\n  - {shape: mesh, file: " + large + "}\n")
          .rule.find("clearance"),
      std::string::npos);
}

}  // namespace rt

// Tests for the obstacle keys of scenes/scene_loader (obstacles: [...], controller.obstacle) and
// for scenes/obj_mesh: every shape in 2D and 3D with its motion, the resolved-YAML round trip
// (bit for bit), and one test per rule (each checking where the error points): unknown shape
// or key, a clockwise or non-convex polygon, a polygon in 3D and a mesh in 2D, a missing,
// malformed or open mesh file, r >= R, and a robot starting within obstacle.r of an obstacle.
// Mesh files are regular files of bounded size, read without blocking; the memory estimate
// bounds their triangles; inverted, flat and non-manifold meshes are refused; meshes may be
// inline (vertices and faces), which is how the resolved scene carries them; odd bytes in a
// mesh error are escaped.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <bit>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/obstacle.h"
#include "core/triangle_mesh.h"
#include "scenes/message_text.h"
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

/// A file in the temp directory with these bytes.
std::string WriteTemp(const std::string& name, const std::string& bytes) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path.string();
}

/// The scene kMinimal3d with one mesh obstacle, its file at `file`; the file key is on line 9,
/// column 25.
std::string MeshScene(const std::string& file) {
  return std::string(kMinimal3d) + "obstacles:\n  - {shape: mesh, file: " + file + "}\n";
}

/// OBJ text of a closed unit cube at x = 4 (faces counter-clockwise seen from outside unless
/// `reversed`), triangles only, one face per line from line 9.
std::string CubeObj(bool reversed) {
  std::string text;
  for (int k = 0; k < 8; ++k)
    text += "v " + std::to_string((k & 1) ? 4.5 : 3.5) + " " + ((k & 2) ? "0.5" : "-0.5") + " " +
            ((k & 4) ? "0.5" : "-0.5") + "\n";
  const int faces[12][3] = {{1, 3, 2}, {2, 3, 4}, {5, 6, 7}, {6, 8, 7}, {1, 2, 5}, {2, 6, 5},
                            {3, 7, 4}, {4, 7, 8}, {1, 5, 3}, {3, 5, 7}, {2, 4, 6}, {4, 8, 6}};
  for (const auto& f : faces)
    text += "f " + std::to_string(f[0]) + " " + std::to_string(reversed ? f[2] : f[1]) + " " +
            std::to_string(reversed ? f[1] : f[2]) + "\n";
  return text;
}

TEST(SceneObstacleErrors, MeshFileMustBeARegularFileOfBoundedSize) {
  // a FIFO without a writer: refused at once, not waited on
  const std::filesystem::path fifo =
      std::filesystem::temp_directory_path() / "regiontrack_scene_obstacles_fifo.obj";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  ExpectErrorAt(LoadError(MeshScene(fifo.string())), 9, 25, "obstacles.0.file",
                "is a FIFO, not a regular file");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  std::filesystem::remove(fifo);
  ExpectErrorAt(LoadError(MeshScene("/dev/zero")), 9, 25, "obstacles.0.file",
                "is a character device, not a regular file");
  ExpectErrorAt(LoadError(MeshScene(std::filesystem::temp_directory_path().string())), 9, 25,
                "obstacles.0.file", "is a directory, not a regular file");
  // larger than the cap: refused from its size, without reading it (a sparse file)
  const std::string big = WriteTemp("regiontrack_scene_obstacles_big.obj", "");
  std::filesystem::resize_file(big, kMaxObjFileBytes + 1);
  ExpectErrorAt(LoadError(MeshScene(big)), 9, 25, "obstacles.0.file", "is larger than 256 MB");
  std::filesystem::remove(big);
}

/// Sets REGIONTRACK_MEMORY_LIMIT for the lifetime of the object.
class MemoryLimit {
 public:
  explicit MemoryLimit(const std::string& bytes) {
    setenv("REGIONTRACK_MEMORY_LIMIT", bytes.c_str(), 1);
  }
  ~MemoryLimit() { unsetenv("REGIONTRACK_MEMORY_LIMIT"); }
};

TEST(SceneObstacleErrors, TheMemoryEstimateBoundsAMeshsTriangles) {
  const std::string cube = WriteTemp("regiontrack_scene_obstacles_budget.obj", CubeObj(false));
  const std::string inline_cube = Load(MeshScene(cube)).resolved_yaml;
  {
    // 64 MB for the process, 12 kB for each of the 2 robots, 3 kB for each of 9 triangles
    const MemoryLimit limit("64052000");
    const SceneError e = LoadError(MeshScene(cube));
    ExpectErrorAt(e, 9, 25, "obstacles.0.file", "has 12 triangles");
    EXPECT_NE(e.rule.find("a run needs about 0.0641 GB (3 kB per triangle), more than this "
                          "machine's 0.0641 GB of memory"),
              std::string::npos)
        << e.rule;
    // inline OBJ text too
    const SceneError f = LoadError(inline_cube);
    EXPECT_EQ(f.key_path, "obstacles.0.obj");
    EXPECT_NE(f.rule.find("the OBJ text has 12 triangles"), std::string::npos) << f.rule;
  }
  {
    const MemoryLimit limit("64080000");  // room for 18 triangles: one cube, not two
    EXPECT_NO_THROW(Load(MeshScene(cube)));
    const SceneError e = LoadError(MeshScene(cube) + "  - {shape: mesh, file: " + cube + "}\n");
    ExpectErrorAt(e, 10, 25, "obstacles.1.file", "has 12 triangles");
  }
}

TEST(SceneObstacleErrors, InvertedFlatAndNonManifoldMeshesAreRefused) {
  // the cube with every face reversed: its inside would be outside
  const SceneError inverted =
      LoadError(MeshScene(WriteTemp("regiontrack_scene_obstacles_inverted.obj", CubeObj(true))));
  ExpectErrorAt(inverted, 9, 25, "obstacles.0.file", "is inside out");
  EXPECT_NE(inverted.rule.find("reverse the order of every face's vertices"), std::string::npos);
  EXPECT_NE(inverted.rule.find("_inverted.obj:9)"), std::string::npos) << inverted.rule;
  // one face reversed
  std::string text = CubeObj(false);
  text.replace(text.find("f 2 3 4"), 7, "f 2 4 3");
  ExpectErrorAt(LoadError(MeshScene(WriteTemp("regiontrack_scene_obstacles_flip.obj", text))), 9,
                25, "obstacles.0.file", "is not consistently oriented");
  // a two-sided triangle: closed and oriented, but encloses nothing
  ExpectErrorAt(LoadError(MeshScene(WriteTemp("regiontrack_scene_obstacles_sheet.obj",
                                              "v 4 0 0\nv 5 0 0\nv 4 1 0\nf 1 2 3\nf 1 3 2\n"))),
                9, 25, "obstacles.0.file", "encloses no volume");
  // the cube and a two-sided sheet beside it
  ExpectErrorAt(
      LoadError(MeshScene(WriteTemp("regiontrack_scene_obstacles_cube_sheet.obj",
                                    CubeObj(false) + "v 4 3 0\nv 5 3 0\nv 4 4 0\nf 9 10 11\n"
                                                     "f 9 11 10\n"))),
      9, 25, "obstacles.0.file", "encloses no volume (the part with face 13)");
  // two cubes that share one corner vertex
  std::string bowtie = CubeObj(false);
  for (int k = 1; k < 8; ++k)  // the second cube's vertices 9..15, its corner 1 is the first's 8
    bowtie += "v " + std::to_string((k & 1) ? 5.5 : 4.5) + " " + ((k & 2) ? "1.5" : "0.5") + " " +
              ((k & 4) ? "1.5" : "0.5") + "\n";
  const std::string second = CubeObj(false).substr(CubeObj(false).find("f "));
  std::istringstream lines(second);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line.substr(2));
    bowtie += "f";
    for (int v; words >> v;) {
      bowtie += ' ';
      bowtie += std::to_string(v == 1 ? 8 : v + 7);
    }
    bowtie += "\n";
  }
  ExpectErrorAt(LoadError(MeshScene(WriteTemp("regiontrack_scene_obstacles_bowtie.obj", bowtie))),
                9, 25, "obstacles.0.file", "is not manifold at vertex 8");
  // a face with two equal corners
  text = CubeObj(false) + "f 1 1 2\n";
  ExpectErrorAt(LoadError(MeshScene(WriteTemp("regiontrack_scene_obstacles_zero.obj", text))), 9,
                25, "obstacles.0.file", "face 13 is degenerate (zero area)");
}

TEST(SceneObstacles, InlineMeshesEqualTheirFileAndResolveInline) {
  const std::string cube = WriteTemp("regiontrack_scene_obstacles_inline.obj", CubeObj(false));
  const Scene from_file = Load(MeshScene(cube));
  // the resolved scene carries the OBJ text, not the path: it loads from anywhere
  EXPECT_EQ(from_file.resolved_yaml.find("file:"), std::string::npos) << from_file.resolved_yaml;
  EXPECT_NE(from_file.resolved_yaml.find("  - shape: mesh\n    obj: \"v 3.5 -0.5 -0.5\\nv 4.5 "
                                         "-0.5 -0.5\\n"),
            std::string::npos)
      << from_file.resolved_yaml;
  EXPECT_NE(from_file.resolved_yaml.find("\\nf 1 3 2\\nf 2 3 4\\n"), std::string::npos);
  const Scene inline_mesh = LoadSceneString(from_file.resolved_yaml, "/elsewhere/scene.yaml");
  EXPECT_EQ(inline_mesh.resolved_yaml.substr(inline_mesh.resolved_yaml.find("\nname:")),
            from_file.resolved_yaml.substr(from_file.resolved_yaml.find("\nname:")));
  const Obstacle &a = from_file.controller.obstacles.obstacles[0],
                 &b = inline_mesh.controller.obstacles.obstacles[0];
  EXPECT_EQ(a.mesh->Triangles()->faces, b.mesh->Triangles()->faces);
  for (const Vec3& x : {Vec3(4.0, 0.0, 1.5), Vec3(4.2, 0.1, 0.0), Vec3(-1.0, 2.0, 0.3)})
    EXPECT_TRUE(SameBits(DistanceAt(a, 0.0, x), DistanceAt(b, 0.0, x)));
  // written by hand as a literal block; its errors name the OBJ text's line
  const std::string head = std::string(kMinimal3d) + "obstacles:\n  - shape: mesh\n    obj: |\n";
  const std::string tetrahedron = "      v 0 0 3\n      v 1 0 3\n      v 0 1 3\n      v 0 0 4\n";
  EXPECT_NO_THROW(Load(head + tetrahedron +
                       "      f 1 3 2\n      f 1 2 4\n      f 1 4 3\n"
                       "      f 2 3 4\n"));
  ExpectErrorAt(LoadError(head + tetrahedron +
                          "      f 1 2 3\n      f 1 2 4\n      f 1 4 3\n"
                          "      f 2 3 4\n"),
                10, 10, "obstacles.0.obj",
                "mesh is not consistently oriented: face 1 and face 2 both run edge (1, 2) the "
                "same way (every face counter-clockwise seen from outside) (line 6 of the OBJ "
                "text)");
  ExpectErrorAt(LoadError(head + tetrahedron + "      f 1 3 9\n"), 10, 10, "obstacles.0.obj",
                "vertex index 9 is out of range (4 vertices so far) (line 5 of the OBJ text)");
  ExpectErrorAt(LoadError(std::string(kMinimal3d) + "obstacles:\n  - {shape: mesh, file: x.obj, "
                                                    "obj: \"f 1 2 3\"}\n"),
                9, 37, "obstacles.0.obj", "either a file or its OBJ text");
  ExpectErrorAt(LoadError(std::string(kMinimal3d) + "obstacles:\n  - {shape: mesh}\n"), 9, 5,
                "obstacles.0.file", "required key is missing");
}

TEST(SceneObstacleErrors, OddBytesInAMeshErrorAreEscaped) {
  using Case = std::pair<std::string, std::string>;  // bytes, as escaped
  // a mesh's token: a byte that is not UTF-8, and a NUL that ended the message in C
  for (const auto& [token, escaped] :
       {Case{"\xff", "\\xff"}, Case{std::string("1\0002", 3), "1\\x002"}}) {
    const std::string mesh =
        WriteTemp("regiontrack_scene_obstacles_odd.obj", "v 0 0 0\nv 1 0 " + token + "\n");
    const SceneError e = LoadError(MeshScene(mesh));
    const std::string what = e.what();
    EXPECT_EQ(what, EscapeForMessage(what)) << "printable UTF-8 only";
    EXPECT_NE(what.find("'" + escaped + "' is not a finite number (" + mesh + ":2)"),
              std::string::npos)
        << what;
  }
  // a mesh's file name (a control character and a NUL, as YAML escapes)
  for (const auto& [name, escaped] : {Case{"ro\\x01k", "ro\\x01k"}, Case{"ro\\0k", "ro\\x00k"}}) {
    const SceneError e = LoadError(MeshScene("\"/nonexistent/" + name + ".obj\""));
    EXPECT_NE(std::string(e.what()).find(" '/nonexistent/" + escaped + ".obj'"), std::string::npos)
        << e.what();
  }
  // a scene's file name that is not UTF-8
  try {
    LoadSceneFile("/nonexistent/sc\xffne.yaml");
    ADD_FAILURE();
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/sc\\xffne.yaml: cannot open", 0), 0u)
        << e.what();
  }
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
  std::vector<int> lines;
  const TriangleMesh m = ParseObj(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n"
      "f 1 3 2\nf 1//1 2//1 4//1\nf -4 -1 -2\nf 2 3 4\n",
      100, &lines);
  EXPECT_EQ(lines, (std::vector<int>{6, 7, 8, 9}));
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
  // a polygon is fanned; more triangles than allowed stop the parse at their line
  ParseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", 100, &lines);
  EXPECT_EQ(lines, (std::vector<int>{5, 5}));
  try {
    ParseObj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 2 3 4\nf 1 2 3\n", 2);
    ADD_FAILURE();
  } catch (const ObjFaceLimitError& e) {
    EXPECT_EQ(e.line, 6);
    EXPECT_EQ(e.max_faces, 2u);
    EXPECT_EQ(e.faces, 4u);  // counted to the end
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

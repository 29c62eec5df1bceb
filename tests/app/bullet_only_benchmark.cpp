// The physics alone, the yardstick of the closed loop's speed: the same Bullet world as a run
// of the scene (the robots' true masses and radii, double precision, planar in 2D, contacts
// as in the scene), with a force set on every body and every state read back every step, for
// the scene's number of steps (every body gets the same acceleration, so none touch). No
// controller, no monitors, no metrics, no outputs.
//   build/tests/app/bullet_only_benchmark [SCENE.yaml] [DURATION_S] [--stock]
// (--stock: Bullet's own per-body loops, without BulletWorld's shortcuts for bodies that do not
// rotate, which give the same states bit for bit: physics/bullet_world.cpp, RobotWorld)
// prints the wall time of the stepping loop and of the whole process so far;
// tools/bench_ratio.sh runs it interleaved with `regiontrack run` and prints the ratio.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app/common/exit_status.h"
#include "physics/bullet_world.h"
#include "scenes/scene_loader.h"

int main(int argc, char** argv) {
  const auto process_start = std::chrono::steady_clock::now();
  // [SCENE.yaml] [DURATION_S] in this order, --stock anywhere; anything else is refused
  std::vector<std::string> positional;
  bool stock = false;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg == "--stock") {
      stock = true;
    } else if (arg.starts_with("-") || positional.size() == 2) {
      std::fprintf(stderr, "usage: %s [SCENE.yaml] [DURATION_S] [--stock]\n", argv[0]);
      return rt::kExitBadInput;
    } else {
      positional.push_back(arg);
    }
  }
  const std::string path = !positional.empty()
                               ? positional[0]
                               : std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml";
  std::vector<std::string> overrides;
  if (positional.size() > 1) overrides.push_back("duration=" + positional[1]);
  rt::Scene scene;
  try {
    scene = rt::LoadSceneFile(path, overrides);
  } catch (const std::exception& e) {
    // a scene error (with its file, line and rule) or a bad duration: said, not an abort
    std::fprintf(stderr, "bullet_only_benchmark: %s\n", e.what());
    return rt::kExitBadInput;
  }
  const int n = scene.n_robots();
  std::vector<rt::PhysicsRobot> bodies(n);
  for (int i = 0; i < n; ++i) {
    const rt::RobotSpec& r = scene.robots[i];
    bodies[i] = rt::PhysicsRobot{r.position, r.velocity, r.radius, r.mass};
  }
  rt::BulletWorldOptions options;
  options.dim = scene.dim;
  options.dt = scene.dt;
  options.gravity = scene.physics.gravity;
  options.contacts = scene.physics.contacts;
  options.bullet_shortcuts = !stock;
  rt::BulletWorld world(options, bodies);
  std::vector<rt::Vec3> x(n), v(n), force(n);
  const long steps = scene.steps();
  const auto start = std::chrono::steady_clock::now();
  double checksum = 0.0;
  for (long k = 0; k < steps; ++k) {
    world.ReadState(x, v);
    // the same acceleration for every body (M_i a(t)): the swarm translates as a whole, no
    // contacts, like the closed loop's robots that keep their distance
    const double t = static_cast<double>(k) * scene.dt;
    const rt::Vec3 a(0.5 * std::cos(t), 0.5 * std::sin(t), 0.0);
    for (int i = 0; i < n; ++i) force[i] = scene.robots[i].mass * a;
    world.ApplyForces(force);
    world.Step();
  }
  world.ReadState(x, v);
  for (const rt::Vec3& p : x) checksum += p.norm();
  const auto end = std::chrono::steady_clock::now();
  std::printf("%d bodies, %ld steps: stepping %.4f s wall, process %.4f s (checksum %.6g)\n", n,
              steps, std::chrono::duration<double>(end - start).count(),
              std::chrono::duration<double>(end - process_start).count(), checksum);
  return std::isfinite(checksum) ? 0 : 1;
}

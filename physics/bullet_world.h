#pragma once
/// The robots' true rigid-body dynamics, simulated by Bullet (double precision).
///
/// Each robot is one point-like sphere: a btRigidBody with its true mass, no rotation (angular
/// factor 0, which also keeps FCL's spheres at identity rotation), no Bullet damping and no
/// sleeping. The viscous damping of the paper's model, -eta_i xdot_i, is part of the force the
/// caller passes to ApplyForces (Bullet's own damping is v *= (1 - d)^dt, not a viscous force).
/// In 2D the bodies are locked to the plane z = 0 (linear factor (1, 1, 0)), so every z
/// component read back is exactly 0.
///
/// One step of the simulation loop reads as
///   world.ReadState(x, xdot);   // state at t_k
///   world.ApplyForces(tau);     // net external force held over [t_k, t_k + dt)
///   world.Step();               // exactly one semi-implicit Euler step of dt
/// Bullet clears the forces at the end of every step, so ApplyForces comes before every Step.
///
/// Contacts between robots are on by default: if the controller fails, the robots collide
/// physically and the separation monitor sees it. Bullet is deterministic for an identical
/// sequence of calls, so two worlds built and driven alike give bit-identical states.
///
/// Obstacles (core/obstacle.h) are bodies of infinite mass: static when they do not move,
/// kinematic when they do (PlaceObstacles sets their transform, and Bullet derives their
/// velocity from the change, before every Step), so a robot that reaches one is stopped or
/// pushed by contact. A sphere is a btSphereShape, a box a btBoxShape, a capsule a
/// btCapsuleShapeZ, a 2D polygon a btConvexHullShape prism (2D boxes and prisms are 2 m tall),
/// a mesh a btBvhTriangleMeshShape. Robots collide with obstacles even when they pass through
/// each other (contacts = false).
///
/// This header exposes plain Eigen types only; physics/bullet_world.cpp is the one file that
/// includes Bullet.
#include <memory>
#include <span>
#include <vector>

#include "core/obstacle.h"
#include "core/types.h"

namespace rt {

/// One robot's initial state and true physical parameters.
struct PhysicsRobot {
  Vec3 position = Vec3::Zero();  ///< centre, m (z exactly 0 in 2D)
  Vec3 velocity = Vec3::Zero();  ///< m/s (z exactly 0 in 2D)
  double radius = 0.5;           ///< sphere radius > 0, m
  double mass = 1.0;             ///< true mass M_i > 0, kg
};

/// Options of the physics world.
struct BulletWorldOptions {
  int dim = 2;           ///< 2 (plane z = 0) or 3
  double dt = 1e-3;      ///< step length > 0, s
  double gravity = 0.0;  ///< m/s^2 along -z, >= 0, 3D only (must be 0 in 2D)
  bool contacts = true;  ///< robots collide physically; false lets them pass through each other
  /// Skip the work of Bullet's per-body loops that provably changes nothing for bodies that do
  /// not rotate (physics/bullet_world.cpp, RobotWorld): the same states bit for bit, in about
  /// half the time (when ShortcutsAvailable()). false runs Bullet's own loops (tests compare the
  /// two).
  bool bullet_shortcuts = true;
};

/// A Bullet dynamics world holding one sphere per robot.
class BulletWorld {
 public:
  /// Builds the world; robots are inserted in index order. Throws std::invalid_argument on bad
  /// options or robots (dim not 2/3, dt <= 0, radius or mass <= 0, non-finite values, non-zero z
  /// in 2D, gravity in 2D or < 0).
  BulletWorld(const BulletWorldOptions& options, std::span<const PhysicsRobot> robots,
              std::span<const Obstacle> obstacles = {});
  ~BulletWorld();
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;
  BulletWorld(BulletWorld&&) noexcept;
  BulletWorld& operator=(BulletWorld&&) noexcept;

  /// Centres (m) and linear velocities (m/s) of all robots, each span of size(); from the
  /// centre-of-mass transform, not the (interpolated) motion state.
  void ReadState(std::span<Vec3> positions, std::span<Vec3> velocities) const;
  /// Net external force on each robot (N, size() entries) for the coming step; replaces any
  /// force set before (gravity is added by Step). In 2D the z component is ignored. Forces are
  /// not checked: a non-finite force makes the state non-finite, which SeparationMonitor::Check
  /// reports by throwing std::domain_error.
  void ApplyForces(std::span<const Vec3> forces);
  /// Exactly one step of dt: stepSimulation(dt, 0), no sub-steps, no interpolation.
  void Step();
  /// Places the moving obstacles at their pose at time t (s); call before every Step with the
  /// time of the step's start. Static obstacles never move.
  void PlaceObstacles(double t);
  /// World position of obstacle k's frame origin (m), as Bullet holds it (for tests).
  Vec3 ObstacleOrigin(int k) const;

  /// True when this build has bullet_shortcuts (they were derived from Bullet 3.24's loops;
  /// against another version they stay off and bullet_shortcuts changes nothing).
  static bool ShortcutsAvailable();
  /// How many body predictions the shortcuts made so far (bullet_shortcuts; tests, diagnostics).
  long ShortcutPredictions() const;
  /// How many steps' solver the contact-free shortcut replaced so far (bullet_shortcuts; tests,
  /// diagnostics).
  long ShortcutSolves() const;
  /// How many steps ran Bullet's per-body loops fused into two passes (bullet_shortcuts; tests,
  /// diagnostics).
  long FusedSteps() const;
  /// How many steps wrote the robots' broadphase boxes out (bullet_shortcuts; tests).
  long ShortcutBoxes() const;
  /// Every figure Bullet keeps of robot i's motion (tests comparing two worlds bit for bit):
  /// the world and interpolation transforms (basis rows, origin), the linear, angular and
  /// interpolation velocities, the total force and torque, the world inverse inertia, the hit
  /// fraction, the broadphase's box, and the bookkeeping of the solver and the islands (companion
  /// id, island tag, activation state, deactivation time, update revision).
  std::vector<double> MotionStateForTests(int i) const;
  /// The same figures of obstacle k's body.
  std::vector<double> ObstacleMotionStateForTests(int k) const;

  /// Number of robots.
  int size() const;
  /// The options the world was built with.
  const BulletWorldOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rt

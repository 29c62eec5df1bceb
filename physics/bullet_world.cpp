#include "physics/bullet_world.h"

// The one file of regiontrack that includes Bullet.
#include <BulletCollision/CollisionDispatch/btSimulationIslandManager.h>
#include <BulletCollision/CollisionShapes/btTriangleMesh.h>
#include <btBulletDynamicsCommon.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/triangle_mesh.h"

#ifndef BT_USE_DOUBLE_PRECISION
#error "physics/bullet_world.cpp must be built against double-precision Bullet (bullet-float64)"
#endif
static_assert(sizeof(btScalar) == 8, "Bullet must use double precision");

namespace rt {
namespace {

// Contact material of every robot. Robots are point-like (no rotation), so friction only damps
// the tangential relative velocity of two robots in contact; restitution 0 makes a collision
// perfectly inelastic, so two colliding robots stay in contact instead of bouncing apart.
constexpr double kFriction = 0.5;
constexpr double kRestitution = 0.0;

// Collision filter of contacts = false: every body is in this group and collides with no group
// (mask 0), so the broadphase never creates a pair.
constexpr int kNoContactGroup = 1 << 6;
constexpr int kNoContactMask = 0;

// Collision filter of robots and obstacles when robots do not collide with each other: robots
// collide with obstacles only.
constexpr int kRobotGroup = 1 << 7;
constexpr int kObstacleGroup = 1 << 8;
// Half height (m) of the bodies that stand for 2D boxes and polygons.
constexpr double kHalfHeight2d = 1.0;
// Collision margin of the polygon prisms (Bullet's convex hulls are inflated by their margin).
constexpr double kHullMargin = 1e-3;

// A programming error (wrong span size) aborts loudly.
void Demand(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "regiontrack: BulletWorld: %s\n", what);
    std::abort();
  }
}

// Software prefetch for the contact-free solver's pass over the bodies (below), which walks
// btRigidBody objects of 1,304 bytes (13 MB at 10,000 robots) through an array of pointers.
// With the monitors' FCL trees and the controller's rows competing for the cache on the other
// core it otherwise waits on memory at each body's first fields (perf annotate on
// step_benchmark's 10,000-robot step: a quarter of its samples on one multiply fed by a body's
// first loads). Touching a body a few places ahead changes what is in the cache, never a value.
// Measured (bullet_only_benchmark tools/bench/grid10k.yaml 0.3, interleaved rounds): 0.36 to
// 0.39 s against 0.41 to 0.55 s without (16 lines from the first byte), and 0.51 to 0.57 s
// against 0.64 to 0.78 s in a noisier hour (these 17 lines). Slower than none: the same lines
// prefetched in the prediction's and the boxes' passes as well, and the whole object
// prefetched in every per-body loop (the passes, ApplyForces, ReadState).
constexpr int kPrefetchAhead = 3;  // bodies ahead
// the first bytes of a btRigidBody, which hold every field the solver's pass reads and writes:
// the collision object's (transforms, flags, ids) and the rigid body's up to its total torque,
// which ends at byte 984 in Debian's Bullet 3.24 (a layout where they did not fit would only be
// slower). Bullet aligns a body to 16 bytes, not to a cache line, so the lines are counted from
// the line holding its first byte: 17 of them cover the 984 bytes at any offset within it.
constexpr uintptr_t kStepFieldBytes = 984;
constexpr int kStepFieldLines = static_cast<int>((63 + kStepFieldBytes + 63) / 64);
void PrefetchStepFields(const btCollisionObject* object) {
  // addresses as integers: the lines may reach past a smaller object, which is no pointer
  // arithmetic (a prefetch never faults)
  const uintptr_t line = reinterpret_cast<uintptr_t>(object) & ~uintptr_t{63};
  for (int k = 0; k < kStepFieldLines; ++k)
    __builtin_prefetch(reinterpret_cast<const void*>(line + 64 * static_cast<uintptr_t>(k)), 1);
}

btVector3 ToBt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 FromBt(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }

void Validate(const BulletWorldOptions& options, std::span<const PhysicsRobot> robots) {
  if (options.dim != 2 && options.dim != 3) {
    throw std::invalid_argument("BulletWorld: dim must be 2 or 3");
  }
  if (!(options.dt > 0.0) || !std::isfinite(options.dt)) {
    throw std::invalid_argument("BulletWorld: dt must be positive and finite");
  }
  if (!(options.gravity >= 0.0) || !std::isfinite(options.gravity)) {
    throw std::invalid_argument("BulletWorld: gravity must be finite and >= 0");
  }
  if (options.dim == 2 && options.gravity != 0.0) {
    throw std::invalid_argument("BulletWorld: gravity must be 0 in 2D scenes");
  }
  for (size_t i = 0; i < robots.size(); ++i) {
    const PhysicsRobot& r = robots[i];
    const std::string robot = " (robot " + std::to_string(i) + ")";
    if (!(r.radius > 0.0) || !std::isfinite(r.radius)) {
      throw std::invalid_argument("BulletWorld: radius must be positive and finite" + robot);
    }
    if (!(r.mass > 0.0) || !std::isfinite(r.mass)) {
      throw std::invalid_argument("BulletWorld: mass must be positive and finite" + robot);
    }
    if (!r.position.allFinite() || !r.velocity.allFinite()) {
      throw std::invalid_argument("BulletWorld: position and velocity must be finite" + robot);
    }
    if (options.dim == 2 && (r.position.z() != 0.0 || r.velocity.z() != 0.0)) {
      throw std::invalid_argument("BulletWorld: z must be exactly 0 in 2D scenes" + robot);
    }
  }
}

// Bullet's world with three of its per-body loops shortened for bodies that do not rotate.
//
// Every step, btDiscreteDynamicsWorld (Bullet 3.24; the loops read off its source and checked
// against the calls in Debian's library) does for each dynamic body:
// - predictUnconstraintMotion: applyDamping (v *= pow(1 - d, dt), also for the angular
//   velocity) and predictIntegratedTransform into the interpolation transform;
// - createPredictiveContacts: setHitFraction(1) and predictIntegratedTransform, whose result
//   is used only when the body has a CCD motion threshold;
// - integrateTransforms: setHitFraction(1), predictIntegratedTransform and proceedToTransform.
// predictIntegratedTransform is btTransformUtil::integrateTransform: origin + v dt, and the
// rotation by the exponential map of the angular velocity: the basis to a quaternion, times
// the rotation quaternion, normalised, back to a basis (about 300 instructions). For a body
// whose basis is exactly the identity (+0 off the diagonal) and whose angular velocity is
// exactly +0, every one of those operations gives back exactly the identity: the quaternion
// of the identity is (+0, +0, +0, 1) (trace 3, sqrt(3 + 1) = 2, w = 2 * 0.5 = 1, each (m_ij - m_ji)
// * 0.5 / 2 = +0), the rotation quaternion is (+0 (0.5 dt - 0), ..., cos 0 = 1), their product (+0,
// +0, +0, 1), of length 1, and its basis has 1 - (+0 + +0) = 1 on the diagonal and +0 - +0 = +0 off
// it. The robots are such bodies (angular factor 0, no torque: the solver adds 0 * impulse to a +0
// angular velocity, which stays +0), so for them the prediction is the identity basis with origin +
// v dt, computed here with the same two roundings. With zero damping, pow(1, dt) is exactly 1 (C:
// pow(+1, y) = 1 for every y) and v * 1 = v, so applyDamping changes nothing; the robots are built
// with no damping and Bullet's additional damping off (which has no getter to check here: the
// constructor below sets it off explicitly). A body that is not such (a rotated or spinning body, a
// damped one, one with a CCD threshold) takes Bullet's own code, as does the whole loop when
// speculative contact restitution is on. So every state is bit for bit Bullet's
// (BulletWorldTest.ShortcutsAreBitIdenticalToBullet), at about half the instructions of a step
// (docs/performance.md).
//
// The loops were read for Bullet 3.24; CMake defines REGIONTRACK_BULLET_FAST_PATH only when the
// Bullet it finds is that version (physics/CMakeLists.txt). Against another version the shortcuts
// stay off (BulletWorld::ShortcutsAvailable) until someone reads that version's loops.
#if defined(REGIONTRACK_BULLET_FAST_PATH) && BT_BULLET_VERSION == 324
constexpr bool kShortcutsAvailable = true;
#else
constexpr bool kShortcutsAvailable = false;
#endif

class RobotWorld final : public btDiscreteDynamicsWorld {
 public:
  using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;
  bool shortcuts = true;          // false: Bullet's own loops (tests)
  long shortcut_predictions = 0;  // predictions the shortcut made (tests, diagnostics)
  long shortcut_solves = 0;       // steps whose solver the shortcut replaced (tests, diagnostics)
  long fused_steps = 0;           // steps whose per-body passes were fused (tests, diagnostics)
  long shortcut_boxes = 0;        // updateAabbs calls that wrote the robots' boxes out (tests)
  // the solver BulletWorld made, and whether every body was built as the contact-free solver
  // and the fused passes require (see below); set by BulletWorld's constructor
  const btSequentialImpulseConstraintSolver* own_solver = nullptr;
  bool bodies_allow_solver_shortcut = false;
  bool bodies_allow_fusion = false;
  std::vector<btRigidBody*> kinematic_bodies;  // every kinematic body of the world
  // the robots' sphere margins (btSphereShape::getMargin, the radius), robot i being
  // m_collisionObjects[i]; empty: updateAabbs is Bullet's own (set by BulletWorld)
  std::vector<btScalar> robot_margins;

  // The passes assume one internal step per stepSimulation (the variable time step,
  // maxSubSteps = 0, as BulletWorld::Step calls it): with sub-steps, gravity would be applied
  // once and the forces cleared once for several integrations.
  int stepSimulation(btScalar dt, int max_sub_steps, btScalar fixed_dt) override {
    single_internal_step_ = max_sub_steps == 0;
    const int steps = btDiscreteDynamicsWorld::stepSimulation(dt, max_sub_steps, fixed_dt);
    single_internal_step_ = false;
    return steps;
  }

 protected:
  // Fused passes. stepSimulation(dt, 0) runs these loops over the bodies, in this order:
  // saveKinematicState, applyGravity, predictUnconstraintMotion, createPredictiveContacts,
  // (collision detection, islands), solveConstraints, integrateTransforms, updateActions,
  // updateActivationState, synchronizeMotionStates, clearForces. Without a CCD threshold, an
  // action, a tick callback or speculative restitution, each of them reads and writes one body
  // at a time and nothing else, so the loops on either side of collision detection can be run
  // as one pass each, every body seeing the same operations in the same order (pass A in
  // predictUnconstraintMotion, pass B in the contact-free solveConstraints). At 10,000 robots
  // every separate pass is a walk over 10,000 btRigidBody objects of 1,304 bytes each (13 MB). For
  // the bodies BulletWorld builds (never deactivated, no motion state) updateActivationState and
  // synchronizeMotionStates do nothing: updateDeactivation returns at once for
  // DISABLE_DEACTIVATION, wantsSleeping is false, and a body without a motion state is not
  // synchronised. (A robot's activation state never changes: updateSingleAabb's DISABLE_SIMULATION
  // for an overflowing, non-finite AABB goes through setActivationState, which leaves a
  // DISABLE_DEACTIVATION body as it is; BulletWorldTest.ShortcutsFollowBulletAfterANonFiniteForce.)
  void saveKinematicState(btScalar dt) override {
    fused_step_ = shortcuts && single_internal_step_ && bodies_allow_fusion &&
                  m_actions.size() == 0 && !m_internalTickCallback && !m_internalPreTickCallback &&
                  !m_applySpeculativeContactRestitution;
    solved_and_integrated_ = false;
    if (!fused_step_) return btDiscreteDynamicsWorld::saveKinematicState(dt);
    ++fused_steps;
    // Bullet's loop over every collision object, for the few that are kinematic (the moving
    // obstacles: mass 0 makes them static too, so they are not in m_nonStaticRigidBodies)
    for (btRigidBody* body : kinematic_bodies)
      if (body->getActivationState() != ISLAND_SLEEPING && body->isKinematicObject())
        body->saveKinematicState(dt);
  }
  void applyGravity() override {
    if (fused_step_) return;  // in pass A
    btDiscreteDynamicsWorld::applyGravity();
  }
  void predictUnconstraintMotion(btScalar dt) override {
    if (!shortcuts) return btDiscreteDynamicsWorld::predictUnconstraintMotion(dt);
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      btRigidBody* body = m_nonStaticRigidBodies[i];
      if (fused_step_) {
        // pass A: applyGravity, and createPredictiveContacts, which without a CCD threshold only
        // sets the hit fraction
        if (body->isActive()) body->applyGravity();
        body->setHitFraction(1.0);
      }
      if (body->isStaticOrKinematicObject()) continue;
      if (body->getLinearDamping() == 0.0 && body->getAngularDamping() == 0.0 &&
          PredictWithoutRotation(*body, dt, body->getInterpolationWorldTransform()))
        continue;
      body->applyDamping(dt);
      body->predictIntegratedTransform(dt, body->getInterpolationWorldTransform());
    }
  }
  // Bullet's updateAabbs (every object with m_forceUpdateAllAabbs, as here, in the order of
  // m_collisionObjects) with each robot's updateSingleAabb written out for its sphere.
  // updateSingleAabb (Bullet 3.24, read off its source and checked against Debian's library's
  // disassembly) takes the shape's AABB at the world transform (btSphereShape::getAabb: the
  // origin -/+ getMargin(), which is the radius, in each component), widens it by
  // gContactBreakingThreshold, and, with continuous collision detection on for a dynamic rigid
  // body, merges the same box at the interpolation transform (setMin and setMax); it passes the
  // box to the broadphase unless its squared diagonal is not below 1e12 (a non-finite state),
  // where Bullet's own updateSingleAabb takes the object's overflow branch. The same operations
  // in the same order, without the two virtual calls into each robot's shape (at 10,000
  // robots a walk over 10,000 more cache lines per step).
  void updateAabbs() override {
    if (!shortcuts || robot_margins.empty()) return btDiscreteDynamicsWorld::updateAabbs();
    ++shortcut_boxes;
    const btScalar threshold = gContactBreakingThreshold;
    const btVector3 contact(threshold, threshold, threshold);
    const bool continuous = getDispatchInfo().m_useContinuous;
    const int robots = static_cast<int>(robot_margins.size());
    for (int i = 0; i < m_collisionObjects.size(); ++i) {
      btCollisionObject* object = m_collisionObjects[i];
      if (!m_forceUpdateAllAabbs && !object->isActive()) continue;
      if (i >= robots) {
        updateSingleAabb(object);
        continue;
      }
      const btScalar r = robot_margins[static_cast<size_t>(i)];
      const btVector3 extent(r, r, r);
      const btVector3& centre = object->getWorldTransform().getOrigin();
      btVector3 low = centre - extent;
      btVector3 high = centre + extent;
      low -= contact;
      high += contact;
      if (continuous && object->getInternalType() == btCollisionObject::CO_RIGID_BODY &&
          !object->isStaticOrKinematicObject()) {
        const btVector3& predicted = object->getInterpolationWorldTransform().getOrigin();
        btVector3 low2 = predicted - extent;
        btVector3 high2 = predicted + extent;
        low2 -= contact;
        high2 += contact;
        low.setMin(low2);
        high.setMax(high2);
      }
      if (object->isStaticObject() || (high - low).length2() < btScalar(1e12))
        m_broadphasePairCache->setAabb(object->getBroadphaseHandle(), low, high, m_dispatcher1);
      else
        updateSingleAabb(object);
    }
  }
  void createPredictiveContacts(btScalar dt) override {
    if (!shortcuts) return btDiscreteDynamicsWorld::createPredictiveContacts(dt);
    releasePredictiveContacts();
    if (fused_step_) return;  // the hit fractions were set in pass A
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      btRigidBody* body = m_nonStaticRigidBodies[i];
      // without a CCD threshold Bullet's loop only sets the hit fraction
      if (body->getCcdSquareMotionThreshold() != 0.0)
        createPredictiveContactsInternal(&m_nonStaticRigidBodies[i], 1, dt);
      else
        body->setHitFraction(1.0);
    }
  }
  void integrateTransforms(btScalar dt) override {
    if (solved_and_integrated_) return;  // in pass B
    if (!shortcuts || m_applySpeculativeContactRestitution)
      return btDiscreteDynamicsWorld::integrateTransforms(dt);
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      btRigidBody* body = m_nonStaticRigidBodies[i];
      if (body->getCcdSquareMotionThreshold() != 0.0) {
        integrateTransformsInternal(&m_nonStaticRigidBodies[i], 1, dt);
        continue;
      }
      IntegrateWithoutCcd(*body, dt);
    }
  }
  void updateActivationState(btScalar dt) override {
    if (fused_step_) return;  // nothing for these bodies (above)
    btDiscreteDynamicsWorld::updateActivationState(dt);
  }
  void synchronizeMotionStates() override {
    if (fused_step_) return;  // no body has a motion state
    btDiscreteDynamicsWorld::synchronizeMotionStates();
  }
  void clearForces() override {
    const bool cleared = solved_and_integrated_;
    fused_step_ = false;
    solved_and_integrated_ = false;
    if (cleared) return;  // in pass B
    btDiscreteDynamicsWorld::clearForces();
  }
  // Bullet's solver for a step in which nothing touches: the solver of Bullet 3.24
  // (btDiscreteDynamicsWorld::solveConstraints, with split islands off one
  // btSequentialImpulseConstraintSolver::solveGroup over every collision object and manifold;
  // read off its source and checked against the calls in Debian's library) does, when the
  // world has no constraint and no manifold holds a contact point:
  // - convertBodies: every object's companion id set to -1; each body with a non-zero inverse
  //   mass or kinematic gets a solver body (initSolverBody: velocity copies, deltas set to +0,
  //   the external impulses F * (1/m) * dt and T * I_world^-1 * dt, a copy of the world
  //   transform) and its index as companion id; static objects share the fixed body. The
  //   gyroscopic terms are added only for bodies with their flags set, and BulletWorld clears
  //   them on every robot (mass-0 obstacles never get them).
  // - convertContacts over the manifolds, which with no contact point adds nothing; no joints,
  //   so the iterations run over empty pools (the random order, which would draw from the
  //   solver's seed, draws only for non-empty pools).
  // - writeBackBodies, per solver body: v += delta (+0), w += delta (+0) (writebackVelocity, or
  //   writebackVelocityAndTransform with split impulse, whose push and turn velocities are +0 so
  //   it leaves the transform); then setLinearVelocity(v + force impulse),
  //   setAngularVelocity(w + torque impulse), with split impulse setWorldTransform(the copy),
  //   and companion id -1. The + 0 is kept below: it turns a -0 velocity component into +0.
  // - buildIslands before it (islands of bodies joined by broadphase pairs): with every dynamic
  //   body DISABLE_DEACTIVATION, no island is all asleep and no body changes its activation
  //   state; a manifold with a kinematic body calls activate() on the other body, which for a
  //   DISABLE_DEACTIVATION body only sets its deactivation time to 0, which such a body always
  //   has (updateDeactivation leaves it alone). The union-find's sort and the island manifold
  //   list are scratch, rebuilt by the next step's calculateSimulationIslands.
  // So every figure of every body (velocities, transforms, companion ids, island tags,
  // activation states, deactivation times, update revisions) comes out bit for bit as from
  // Bullet's solver (BulletWorldTest.ShortcutsAreBitIdenticalToBullet); only the solver's own
  // analytics counters, which nothing reads, are not advanced. One exception (which holds for
  // the prediction's origin + v dt above as well): when both operands of a sum are NaN, which
  // of the two the sum returns depends on the operand order the compiler chose (Debian's build
  // has the impulse first in x and y, the velocity first in z), which the source cannot fix;
  // Simulation stops at the first non-finite state, so only a direct BulletWorld user stepping
  // NaNs could see it. Any other step (a contact point, a constraint, another solver, split
  // islands on, bodies built otherwise) takes Bullet's own solver.
  void solveConstraints(btContactSolverInfo& info) override {
    if (!shortcuts || !bodies_allow_solver_shortcut || !NothingToSolve())
      return btDiscreteDynamicsWorld::solveConstraints(info);
    const btScalar dt = info.m_timeStep;
    const btVector3 zero(0.0, 0.0, 0.0);  // the solver body's delta velocities
    for (int i = 0; i < m_collisionObjects.size(); ++i) {
      if (i + kPrefetchAhead < m_collisionObjects.size())
        PrefetchStepFields(m_collisionObjects[i + kPrefetchAhead]);
      btCollisionObject* object = m_collisionObjects[i];
      object->setCompanionId(-1);
      btRigidBody* body = btRigidBody::upcast(object);
      if (!body) continue;
      // getOrInitSolverBody's test for a body of its own (the same truth value for a NaN)
      if (body->getInvMass() != 0.0 || body->isKinematicObject()) {
        // initSolverBody's impulses and writeBackBodies' sums, in Bullet's operand order
        const btVector3 force_impulse = body->getTotalForce() * body->getInvMass() * dt;
        const btVector3 torque_impulse =
            body->getTotalTorque() * body->getInvInertiaTensorWorld() * dt;
        btVector3 linear = body->getLinearVelocity();
        btVector3 angular = body->getAngularVelocity();
        linear += zero;
        angular += zero;
        body->setLinearVelocity(linear + force_impulse);
        body->setAngularVelocity(angular + torque_impulse);
        if (info.m_splitImpulse) {
          const btTransform same = body->getWorldTransform();
          body->setWorldTransform(same);  // the solver body's copy: the same bits, revision + 1
        }
      }
      // pass B: integrateTransforms and clearForces for the bodies of m_nonStaticRigidBodies
      // (every body with a shape that is not static; BulletWorld's all have shapes)
      if (fused_step_ && !body->isStaticObject()) {
        IntegrateWithoutCcd(*body, dt);
        body->clearForces();
      }
    }
    solved_and_integrated_ = fused_step_;
    ++shortcut_solves;
  }

 private:
  static bool IsBits(double value, double expected) {
    return std::bit_cast<uint64_t>(value) == std::bit_cast<uint64_t>(expected);
  }
  // Bullet's predictIntegratedTransform for a body with no rotation (see above); false, and
  // `out` untouched, for any other body
  bool PredictWithoutRotation(const btRigidBody& body, btScalar dt, btTransform& out) {
    const btMatrix3x3& basis = body.getWorldTransform().getBasis();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (!IsBits(basis[r][c], r == c ? 1.0 : 0.0)) return false;
    const btVector3& w = body.getAngularVelocity();
    if (!IsBits(w.x(), 0.0) || !IsBits(w.y(), 0.0) || !IsBits(w.z(), 0.0)) return false;
    out.getBasis().setIdentity();
    out.setOrigin(body.getWorldTransform().getOrigin() + body.getLinearVelocity() * dt);
    ++shortcut_predictions;
    return true;
  }
  // one body of Bullet's integrateTransforms, for a body without a CCD threshold
  void IntegrateWithoutCcd(btRigidBody& body, btScalar dt) {
    body.setHitFraction(1.0);
    if (!body.isActive() || body.isStaticOrKinematicObject()) return;
    btTransform predicted;
    if (!PredictWithoutRotation(body, dt, predicted))
      body.predictIntegratedTransform(dt, predicted);
    body.proceedToTransform(predicted);
  }
  bool single_internal_step_ = false;   // inside stepSimulation(dt, 0)
  bool fused_step_ = false;             // this step runs passes A and B
  bool solved_and_integrated_ = false;  // pass B ran (integration and clearing done)
  // no constraint, Bullet's plain solver as BulletWorld made it, split islands off, and no
  // manifold (contact or predictive) holding a contact point
  bool NothingToSolve() {
    // (own_solver is the btSequentialImpulseConstraintSolver BulletWorld made, of that exact
    // type; setConstraintSolver would replace it)
    if (m_constraints.size() != 0 || m_constraintSolver != own_solver ||
        getSimulationIslandManager()->getSplitIslands())
      return false;
    btDispatcher* dispatcher = getDispatcher();
    const int manifolds = dispatcher->getNumManifolds();
    for (int k = 0; k < manifolds; ++k)
      if (dispatcher->getManifoldByIndexInternal(k)->getNumContacts() != 0) return false;
    return true;
  }
};

}  // namespace

// Members are declared in construction order and destroyed in reverse order, except the world,
// which ~Impl destroys first (before the bodies it holds and the parts it points to).
struct BulletWorld::Impl {
  BulletWorldOptions options;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<RobotWorld> world;
  std::vector<std::unique_ptr<btSphereShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  // obstacles: shapes (with the triangle data of meshes), bodies, and their model
  std::vector<std::unique_ptr<btTriangleMesh>> triangles;
  std::vector<std::unique_ptr<btCollisionShape>> obstacle_shapes;
  std::vector<std::unique_ptr<btRigidBody>> obstacle_bodies;
  std::vector<Obstacle> obstacles;
  std::vector<btTransform> obstacle_local;  // shape frame -> obstacle frame p

  // Fast teardown. Bullet's removeRigidBody searches its body array linearly, and removing a
  // proxy scans every overlapping pair, so removing N bodies one by one is O(N^2) (0.5 s for
  // 10,000 robots in contact). Instead: drop all overlapping pairs (O(1) each), then destroy
  // the world while bodies, broadphase and dispatcher are still alive; its destructor releases
  // each body's proxy, which now scans no pair.
  ~Impl() {
    if (!world) return;
    btOverlappingPairCache* pairs = world->getPairCache();
    while (pairs->getNumOverlappingPairs() > 0) {
      btBroadphasePair& last =
          pairs->getOverlappingPairArray()[pairs->getNumOverlappingPairs() - 1];
      pairs->removeOverlappingPair(last.m_pProxy0, last.m_pProxy1, dispatcher.get());
    }
    world.reset();
  }
};

namespace {

btTransform MakeBtTransform(const Mat3& rotation, const Vec3& translation) {
  btMatrix3x3 basis(rotation(0, 0), rotation(0, 1), rotation(0, 2), rotation(1, 0), rotation(1, 1),
                    rotation(1, 2), rotation(2, 0), rotation(2, 1), rotation(2, 2));
  return btTransform(basis, ToBt(translation));
}

// The Bullet shape of one obstacle and the transform of the shape in the obstacle's frame.
std::unique_ptr<btCollisionShape> MakeObstacleShape(const Obstacle& o,
                                                    std::unique_ptr<btTriangleMesh>& triangles,
                                                    btTransform& local) {
  local.setIdentity();
  switch (o.shape) {
    case ObstacleShape::kSphere:
      local.setOrigin(ToBt(o.center));
      return std::make_unique<btSphereShape>(o.radius);
    case ObstacleShape::kBox: {
      Vec3 half = o.half_extents;
      if (o.dim == 2) half.z() = kHalfHeight2d;
      local = MakeBtTransform(o.orientation, o.center);
      return std::make_unique<btBoxShape>(ToBt(half));
    }
    case ObstacleShape::kCapsule: {
      const Vec3 axis = o.to - o.from;
      const Mat3 rotation =
          Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis.normalized()).toRotationMatrix();
      local = MakeBtTransform(rotation, 0.5 * (o.from + o.to));
      return std::make_unique<btCapsuleShapeZ>(o.radius, axis.norm());
    }
    case ObstacleShape::kPolygon: {
      auto hull = std::make_unique<btConvexHullShape>();
      for (double z : {-kHalfHeight2d, kHalfHeight2d})
        for (const Vec2& p : o.vertices) hull->addPoint(btVector3(p.x(), p.y(), z), false);
      hull->recalcLocalAabb();
      hull->setMargin(kHullMargin);
      return hull;
    }
    case ObstacleShape::kMesh: {
      const auto* mesh = dynamic_cast<const TriangleMeshDistance*>(o.mesh.get());
      if (!mesh)
        throw std::invalid_argument(
            "BulletWorld: a mesh obstacle's query must be a TriangleMeshDistance");
      triangles = std::make_unique<btTriangleMesh>(true, false);
      const auto& v = mesh->mesh().vertices;
      for (const auto& f : mesh->mesh().faces)
        triangles->addTriangle(ToBt(v[f[0]]), ToBt(v[f[1]]), ToBt(v[f[2]]));
      return std::make_unique<btBvhTriangleMeshShape>(triangles.get(), true);
    }
  }
  return nullptr;
}

btTransform ObstacleTransformAt(const Obstacle& o, const btTransform& local, double t) {
  const ObstaclePose pose = EvaluateObstaclePose(o, t);
  return MakeBtTransform(pose.rotation, pose.origin) * local;
}

}  // namespace

BulletWorld::BulletWorld(const BulletWorldOptions& options, std::span<const PhysicsRobot> robots,
                         std::span<const Obstacle> obstacles)
    : impl_(std::make_unique<Impl>()) {
  for (const Obstacle& o : obstacles) ValidateObstacle(o);
  Validate(options, robots);
  Impl& m = *impl_;
  m.options = options;

  // collision configuration: pools of four broadphase pairs per robot (a dense planar crowd),
  // between 64 and Bullet's default 4,096 (beyond the pool Bullet allocates from the heap).
  // Preparing the pools costs about 9 us per entry (measured: 36 ms for the default 4,096, 0.9 ms
  // for 128), which would dominate building a small world.
  btDefaultCollisionConstructionInfo info;
  const int pool = std::clamp(4 * static_cast<int>(robots.size()), 64, 4096);
  info.m_defaultMaxPersistentManifoldPoolSize = pool;
  info.m_defaultMaxCollisionAlgorithmPoolSize = pool;
  m.configuration = std::make_unique<btDefaultCollisionConfiguration>(info);
  m.dispatcher = std::make_unique<btCollisionDispatcher>(m.configuration.get());
  // broadphase: a dynamic AABB tree (btDbvtBroadphase) needs no world bounds and scales to
  // 10,000 moving bodies (see tests/physics/physics_benchmark.cpp)
  m.broadphase = std::make_unique<btDbvtBroadphase>();
  m.solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  m.world = std::make_unique<RobotWorld>(m.dispatcher.get(), m.broadphase.get(), m.solver.get(),
                                         m.configuration.get());
  m.world->shortcuts = options.bullet_shortcuts && kShortcutsAvailable;
  // one solver group for all contacts instead of one per island: robots never sleep, so
  // islands buy nothing and sorting them costs (measured 4% of a 2,000-robot step)
  m.world->getSimulationIslandManager()->setSplitIslands(false);
  // the world's default gravity is (0, -10, 0): set ours before adding bodies, which copy it
  m.world->setGravity(btVector3(0.0, 0.0, options.dim == 3 ? -options.gravity : 0.0));

  // one sphere per robot, inserted in index order (insertion order matters for determinism)
  m.shapes.reserve(robots.size());
  m.bodies.reserve(robots.size());
  const btVector3 linear_factor = options.dim == 2 ? btVector3(1, 1, 0) : btVector3(1, 1, 1);
  for (const PhysicsRobot& r : robots) {
    auto shape = std::make_unique<btSphereShape>(r.radius);
    btVector3 inertia(0, 0, 0);
    shape->calculateLocalInertia(r.mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo body_info(r.mass, nullptr, shape.get(), inertia);
    body_info.m_startWorldTransform.setIdentity();
    body_info.m_startWorldTransform.setOrigin(ToBt(r.position));
    body_info.m_linearDamping = 0.0;
    body_info.m_angularDamping = 0.0;
    // RobotWorld's shortcut skips applyDamping, exact only without Bullet's additional damping
    body_info.m_additionalDamping = false;
    body_info.m_friction = kFriction;
    body_info.m_restitution = kRestitution;
    auto body = std::make_unique<btRigidBody>(body_info);
    body->setLinearFactor(linear_factor);
    body->setAngularFactor(0.0);
    body->setLinearVelocity(ToBt(r.velocity));
    body->setAngularVelocity(btVector3(0, 0, 0));
    body->setDamping(0.0, 0.0);
    body->setActivationState(DISABLE_DEACTIVATION);  // a sleeping body has its velocity zeroed
    // no gyroscopic term (on by default): the bodies never rotate, and it cost 18% of a step
    body->setFlags(0);
    if (options.contacts) {
      m.world->addRigidBody(body.get());
    } else if (obstacles.empty()) {
      m.world->addRigidBody(body.get(), kNoContactGroup, kNoContactMask);
    } else {
      m.world->addRigidBody(body.get(), kRobotGroup, kObstacleGroup);
    }
    m.shapes.push_back(std::move(shape));
    m.bodies.push_back(std::move(body));
  }

  // obstacles after the robots, in list order: static (mass 0) or kinematic bodies
  m.obstacles.assign(obstacles.begin(), obstacles.end());
  for (const Obstacle& o : m.obstacles) {
    std::unique_ptr<btTriangleMesh> triangles;
    btTransform local;
    std::unique_ptr<btCollisionShape> shape = MakeObstacleShape(o, triangles, local);
    btRigidBody::btRigidBodyConstructionInfo body_info(0.0, nullptr, shape.get());
    body_info.m_startWorldTransform = ObstacleTransformAt(o, local, 0.0);
    body_info.m_friction = kFriction;
    body_info.m_restitution = kRestitution;
    auto body = std::make_unique<btRigidBody>(body_info);
    if (!o.motion.IsStatic()) {
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
    }
    if (options.contacts) {
      m.world->addRigidBody(body.get());
    } else {
      m.world->addRigidBody(body.get(), kObstacleGroup, kRobotGroup);
    }
    m.triangles.push_back(std::move(triangles));
    m.obstacle_shapes.push_back(std::move(shape));
    m.obstacle_bodies.push_back(std::move(body));
    m.obstacle_local.push_back(local);
  }

  // What RobotWorld's shortcuts require of the bodies, which holds by the construction above
  // and which nothing changes later:
  // - the contact-free solver (solveConstraints): every robot without gyroscopic terms, never
  //   deactivated (deactivation time +0); every obstacle of mass 0;
  // - the fused passes (saveKinematicState): no body with a CCD threshold or a motion state,
  //   every body that is not static (the robots) never deactivated; the robots are the only
  //   dynamic bodies, the moving obstacles the only kinematic ones;
  // - the written-out boxes (updateAabbs): robot i is the world's i-th collision object (its
  //   shape is the btSphereShape made above).
  m.world->own_solver = m.solver.get();
  const auto fusable = [](const btRigidBody& body) {
    return !body.getMotionState() && body.getCcdSquareMotionThreshold() == 0.0;
  };
  bool allow = true, fuse = true, robots_first = true;
  const btCollisionObjectArray& objects = m.world->getCollisionObjectArray();
  for (size_t i = 0; i < m.bodies.size(); ++i) {
    const btRigidBody& body = *m.bodies[i];
    const bool never_deactivated = body.getActivationState() == DISABLE_DEACTIVATION;
    allow = allow && body.getFlags() == 0 && never_deactivated &&
            std::bit_cast<uint64_t>(body.getDeactivationTime()) == 0;
    fuse = fuse && fusable(body) && never_deactivated;
    robots_first = robots_first && objects.size() > static_cast<int>(i) &&
                   objects[static_cast<int>(i)] == &body;
  }
  for (const auto& body : m.obstacle_bodies) {
    allow = allow && body->getInvMass() == 0.0;
    fuse = fuse && fusable(*body) &&
           (body->isStaticObject() || body->getActivationState() == DISABLE_DEACTIVATION);
    if (body->isKinematicObject()) m.world->kinematic_bodies.push_back(body.get());
  }
  m.world->bodies_allow_solver_shortcut = allow;
  m.world->bodies_allow_fusion = fuse;
  if (robots_first)
    for (const auto& shape : m.shapes) m.world->robot_margins.push_back(shape->getMargin());
}

void BulletWorld::PlaceObstacles(double t) {
  Impl& m = *impl_;
  for (size_t k = 0; k < m.obstacles.size(); ++k) {
    if (m.obstacles[k].motion.IsStatic()) continue;
    // Bullet derives a kinematic body's velocity from the change of its world transform
    // (btRigidBody::saveKinematicState at the start of stepSimulation)
    m.obstacle_bodies[k]->setWorldTransform(
        ObstacleTransformAt(m.obstacles[k], m.obstacle_local[k], t));
  }
}

Vec3 BulletWorld::ObstacleOrigin(int k) const {
  const Impl& m = *impl_;
  const btTransform frame =
      m.obstacle_bodies.at(k)->getWorldTransform() * m.obstacle_local.at(k).inverse();
  return FromBt(frame.getOrigin());
}

BulletWorld::~BulletWorld() = default;
BulletWorld::BulletWorld(BulletWorld&&) noexcept = default;
BulletWorld& BulletWorld::operator=(BulletWorld&&) noexcept = default;

void BulletWorld::ReadState(std::span<Vec3> positions, std::span<Vec3> velocities) const {
  const auto& bodies = impl_->bodies;
  Demand(positions.size() == bodies.size(), "ReadState: positions must have size() entries");
  Demand(velocities.size() == bodies.size(), "ReadState: velocities must have size() entries");
  for (size_t i = 0; i < bodies.size(); ++i) {
    positions[i] = FromBt(bodies[i]->getCenterOfMassTransform().getOrigin());
    velocities[i] = FromBt(bodies[i]->getLinearVelocity());
  }
}

void BulletWorld::ApplyForces(std::span<const Vec3> forces) {
  const auto& bodies = impl_->bodies;
  Demand(forces.size() == bodies.size(), "ApplyForces: forces must have size() entries");
  for (size_t i = 0; i < bodies.size(); ++i) {
    // replace, not accumulate; gravity is added by stepSimulation itself
    bodies[i]->clearForces();
    bodies[i]->applyCentralForce(ToBt(forces[i]));  // scaled by the linear factor (z = 0 in 2D)
  }
}

void BulletWorld::Step() {
  // one internal step of dt (maxSubSteps 0: the variable time step; Bullet then ignores the
  // fixed step, passed here at its default)
  impl_->world->stepSimulation(impl_->options.dt, 0, btScalar(1.) / btScalar(60.));
}

bool BulletWorld::ShortcutsAvailable() { return kShortcutsAvailable; }

long BulletWorld::ShortcutPredictions() const { return impl_->world->shortcut_predictions; }

long BulletWorld::ShortcutSolves() const { return impl_->world->shortcut_solves; }

long BulletWorld::FusedSteps() const { return impl_->world->fused_steps; }

long BulletWorld::ShortcutBoxes() const { return impl_->world->shortcut_boxes; }

namespace {

std::vector<double> MotionState(const btRigidBody& b) {
  std::vector<double> out;
  const auto add_vector = [&out](const btVector3& v) {
    out.insert(out.end(), {v.x(), v.y(), v.z()});
  };
  const auto add_basis = [&](const btMatrix3x3& m) {
    for (int r = 0; r < 3; ++r) add_vector(m[r]);
  };
  for (const btTransform* t : {&b.getWorldTransform(), &b.getInterpolationWorldTransform()}) {
    add_basis(t->getBasis());
    add_vector(t->getOrigin());
  }
  for (const btVector3* v :
       {&b.getLinearVelocity(), &b.getAngularVelocity(), &b.getInterpolationLinearVelocity(),
        &b.getInterpolationAngularVelocity(), &b.getTotalForce(), &b.getTotalTorque()})
    add_vector(*v);
  add_basis(b.getInvInertiaTensorWorld());
  out.push_back(b.getHitFraction());
  // the box the broadphase holds
  add_vector(b.getBroadphaseHandle()->m_aabbMin);
  add_vector(b.getBroadphaseHandle()->m_aabbMax);
  // the solver's and the island manager's bookkeeping (integers, exact as doubles)
  out.insert(out.end(),
             {static_cast<double>(b.getCompanionId()), static_cast<double>(b.getIslandTag()),
              static_cast<double>(b.getActivationState()), b.getDeactivationTime(),
              static_cast<double>(b.getUpdateRevisionInternal())});
  return out;
}

}  // namespace

std::vector<double> BulletWorld::MotionStateForTests(int i) const {
  return MotionState(*impl_->bodies.at(static_cast<size_t>(i)));
}

std::vector<double> BulletWorld::ObstacleMotionStateForTests(int k) const {
  return MotionState(*impl_->obstacle_bodies.at(static_cast<size_t>(k)));
}

int BulletWorld::size() const { return static_cast<int>(impl_->bodies.size()); }

const BulletWorldOptions& BulletWorld::options() const { return impl_->options; }

}  // namespace rt

// Benchmark of FCL's broadphase managers for the separation monitor's query (one self-collide()
// over N spheres inflated by margin/2, every candidate pair measured in closed form), to choose
// the manager per N (physics/separation_monitor.cpp). Each iteration moves every sphere
// (setTranslation + computeAABB), updates the manager and collides, alternating two jittered
// configurations so that every AABB changes every call, as in a run.
//   build/tests/physics/broadphase_benchmark [--benchmark_filter=...]
// Configurations (N on a square-ish grid, jitter +-0.05 m):
//   sparse: paper2d's world monitor (radius 0.1 m, spacing 1 m, margin 0.2 m): no candidate;
//   dense:  radius 0.5 m, spacing 1.5 m, margin 1 m: every grid neighbour is a candidate.
#include <benchmark/benchmark.h>
#include <fcl/broadphase/broadphase_SSaP.h>
#include <fcl/broadphase/broadphase_SaP.h>
#include <fcl/broadphase/broadphase_bruteforce.h>
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/broadphase_dynamic_AABB_tree_array.h>
#include <fcl/broadphase/broadphase_spatialhash.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>

#include <climits>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "physics/fcl_sphere_object.h"

namespace {

using Object = fcl::CollisionObject<double>;
using Vec3 = Eigen::Vector3d;

struct Config {
  double radius, spacing, margin;
};
constexpr Config kSparse{0.1, 1.0, 0.2};
constexpr Config kDense{0.5, 1.5, 1.0};

std::vector<Vec3> Grid(int n, double spacing, unsigned seed) {
  const int columns = static_cast<int>(std::ceil(std::sqrt(n)));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Vec3> centres;
  for (int i = 0; i < n; ++i)
    centres.emplace_back(spacing * (i % columns) + u(rng), spacing * (i / columns) + u(rng), 0.0);
  return centres;
}

struct Accumulator {
  const std::vector<Vec3>* centres;
  double radius, margin;
  double min_clearance;
  int candidates;
};

bool Accumulate(Object* a, Object* b, void* data) {
  auto& acc = *static_cast<Accumulator*>(data);
  const int i = static_cast<int>(reinterpret_cast<std::intptr_t>(a->getUserData()));
  const int j = static_cast<int>(reinterpret_cast<std::intptr_t>(b->getUserData()));
  const double c = ((*acc.centres)[i] - (*acc.centres)[j]).norm() - 2.0 * acc.radius;
  ++acc.candidates;
  if (c < acc.min_clearance) acc.min_clearance = c;
  return false;
}

// the monitor's own sphere, whose MoveTo sets the box directly (physics/fcl_sphere_object.h)
using Sphere = rt::FclSphereObject;

bool g_direct = false;  // Move by Sphere::MoveTo instead of setTranslation + computeAABB

struct Objects {
  std::vector<std::unique_ptr<Sphere>> owned;
  std::vector<Object*> raw;
  Objects(int n, double inflated_radius, const std::vector<Vec3>& at) {
    for (int i = 0; i < n; ++i) {
      auto object = std::make_unique<Sphere>(inflated_radius);
      object->setUserData(reinterpret_cast<void*>(static_cast<std::intptr_t>(i)));
      object->setTranslation(at[i]);
      object->computeAABB();
      raw.push_back(object.get());
      owned.push_back(std::move(object));
    }
  }
  void Move(const std::vector<Vec3>& to) {
    if (g_direct) {
      for (size_t i = 0; i < raw.size(); ++i) owned[i]->MoveTo(to[i]);
      return;
    }
    for (size_t i = 0; i < raw.size(); ++i) {
      raw[i]->setTranslation(to[i]);
      raw[i]->computeAABB();
    }
  }
};

template <class MakeManager>
void Run(benchmark::State& state, const Config& config, MakeManager make) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Vec3> a = Grid(n, config.spacing, 1), b = Grid(n, config.spacing, 2);
  Objects objects(n, config.radius + 0.5 * config.margin, a);
  g_direct = true;  // as the monitor moves them
  auto manager = make(a, config);
  manager->registerObjects(objects.raw);
  manager->setup();
  bool flip = false;
  int candidates = 0;
  for (auto _ : state) {
    const std::vector<Vec3>& at = flip ? a : b;
    objects.Move(at);
    manager->update();
    Accumulator acc{&at, config.radius, config.margin, config.margin, 0};
    manager->collide(&acc, Accumulate);
    benchmark::DoNotOptimize(acc.min_clearance);
    candidates = acc.candidates;
    flip = !flip;
  }
  g_direct = false;
  state.counters["candidates"] = candidates;
}

// setTranslation + computeAABB of every object alone: the part every manager pays
void BM_MoveObjects(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Vec3> a = Grid(n, 1.0, 1), b = Grid(n, 1.0, 2);
  Objects objects(n, 0.2, a);
  bool flip = false;
  for (auto _ : state) {
    objects.Move(flip ? a : b);
    benchmark::ClobberMemory();
    flip = !flip;
  }
}

auto Tree = [](const std::vector<Vec3>&, const Config&) {
  return std::make_unique<fcl::DynamicAABBTreeCollisionManager<double>>();
};
auto TreeNoRebalance = [](const std::vector<Vec3>&, const Config&) {
  auto m = std::make_unique<fcl::DynamicAABBTreeCollisionManager<double>>();
  m->tree_incremental_balance_pass = 0;     // balanceIncremental(0) does nothing
  m->max_tree_nonbalanced_level = INT_MAX;  // and never balanceTopdown
  return m;
};
auto TreeArray = [](const std::vector<Vec3>&, const Config&) {
  return std::make_unique<fcl::DynamicAABBTreeCollisionManager_Array<double>>();
};
auto Naive = [](const std::vector<Vec3>&, const Config&) {
  return std::make_unique<fcl::NaiveCollisionManager<double>>();
};
auto SaP = [](const std::vector<Vec3>&, const Config&) {
  return std::make_unique<fcl::SaPCollisionManager<double>>();
};
auto SSaP = [](const std::vector<Vec3>&, const Config&) {
  return std::make_unique<fcl::SSaPCollisionManager<double>>();
};
auto Hash = [](const std::vector<Vec3>& at, const Config& c) {
  Vec3 lo = at[0], hi = at[0];
  for (const Vec3& p : at) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double cell = 2.0 * (c.radius + 0.5 * c.margin);
  return std::make_unique<fcl::SpatialHashingCollisionManager<double>>(
      cell, lo - Vec3::Constant(cell), hi + Vec3::Constant(cell));
};

#define REGIONTRACK_BROADPHASE(name, make)                                       \
  void BM_##name##Sparse(benchmark::State& s) { Run(s, kSparse, make); }         \
  void BM_##name##Dense(benchmark::State& s) { Run(s, kDense, make); }           \
  BENCHMARK(BM_##name##Sparse)->Arg(16)->Arg(49)->Arg(100)->Arg(225)->Arg(2025); \
  BENCHMARK(BM_##name##Dense)->Arg(16)->Arg(49)->Arg(100)->Arg(225)->Arg(2025);

REGIONTRACK_BROADPHASE(Tree, Tree)
REGIONTRACK_BROADPHASE(TreeNoRebalance, TreeNoRebalance)
REGIONTRACK_BROADPHASE(TreeArray, TreeArray)
REGIONTRACK_BROADPHASE(Naive, Naive)
REGIONTRACK_BROADPHASE(SaP, SaP)
REGIONTRACK_BROADPHASE(SSaP, SSaP)
REGIONTRACK_BROADPHASE(Hash, Hash)
BENCHMARK(BM_MoveObjects)->Arg(49)->Arg(2025);
void BM_MoveObjectsDirect(benchmark::State& state) {
  g_direct = true;
  BM_MoveObjects(state);
  g_direct = false;
}
BENCHMARK(BM_MoveObjectsDirect)->Arg(49)->Arg(2025);

}  // namespace

BENCHMARK_MAIN();

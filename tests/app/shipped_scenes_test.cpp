// The paper's claims, measured on the shipped scenes through Bullet and FCL.
#include <gtest/gtest.h>

#include <string>

#include "app/sim/simulation.h"
#include "scenes/scene_loader.h"

namespace rt {
namespace {

Scene LoadShipped(const std::string& name, const std::string& controller) {
  return LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name + ".yaml",
                       {"controller.type=" + controller});
}

/// Every robot inside by the end and staying there, no pair within r in T space, no physical
/// contact, small |s| and |dzeta| at the end.
void ExpectTracked(const RunSummary& s) {
  SCOPED_TRACE(s.scene + " / " + s.controller);
  EXPECT_TRUE(s.completed) << s.failure_reason.value_or("");
  EXPECT_TRUE(s.success) << s.failure_reason.value_or("");
  ASSERT_TRUE(s.time_all_inside.has_value());
  EXPECT_LT(*s.time_all_inside, s.duration);
  EXPECT_EQ(s.final_n_inside, s.n_robots);
  EXPECT_LE(s.final_max_violation, s.inside_tolerance);
  EXPECT_GT(s.min_sep_T, s.safe_distance_r);
  EXPECT_EQ(s.collision_steps, 0);
  EXPECT_GT(s.min_clearance_world, 0.0);
  EXPECT_LT(s.final_max_s, 0.1);
  EXPECT_LT(s.final_max_dzeta, 0.1);
}

class PaperComparison : public ::testing::TestWithParam<std::string> {};

// Both controllers complete soundly with the same gains, and the proposed one needs a lower
// peak input (the paper's Remark 1 and Appendix C).
TEST_P(PaperComparison, ProposedTracksWithLowerPeakInputThanConventional) {
  const RunSummary proposed = RunScene(LoadShipped(GetParam(), "proposed"));
  const RunSummary conventional = RunScene(LoadShipped(GetParam(), "conventional"));
  ExpectTracked(proposed);
  ExpectTracked(conventional);
  EXPECT_LT(proposed.peak_tau_norm, conventional.peak_tau_norm);
  RecordProperty("peak_ratio", std::to_string(proposed.peak_tau_norm / conventional.peak_tau_norm));
  std::printf("%s: peak |tau| proposed %.3f N, conventional %.3f N, ratio %.3f\n",
              GetParam().c_str(), proposed.peak_tau_norm, conventional.peak_tau_norm,
              proposed.peak_tau_norm / conventional.peak_tau_norm);
}

INSTANTIATE_TEST_SUITE_P(Scenes, PaperComparison, ::testing::Values("paper2d", "paper3d"));

TEST(ShippedScenes, RingRegionIsTracked) {
  ExpectTracked(RunScene(LoadShipped("ring2d", "proposed")));
}

// A region too small for all robots: they spread around it and balance the region force
// against the collision force (the paper's dxi != 0 case): |dzeta| small, no collision, but
// the robots are not all strictly inside.
TEST(ShippedScenes, TightRegionBalancesForces) {
  const Scene scene = LoadShipped("tight2d", "proposed");
  Simulation sim(scene);
  while (sim.step_index() < scene.steps() && sim.Step()) {
  }
  ASSERT_FALSE(sim.stop_reason().has_value()) << *sim.stop_reason();
  const ControllerData& c = sim.controller();
  double max_dzeta = 0.0, max_dxi = 0.0, total_alpha_dxi = 0.0, total_drho = 0.0;
  Vec3 sum_alpha_dxi = Vec3::Zero(), sum_drho = Vec3::Zero();
  for (int i = 0; i < scene.n_robots(); ++i) {
    const double alpha = scene.controller.gains[i].alpha;
    max_dzeta = std::max(max_dzeta, c.dzeta[i].norm());
    max_dxi = std::max(max_dxi, alpha * c.dxi[i].norm());
    sum_alpha_dxi += alpha * c.dxi[i];
    total_alpha_dxi += alpha * c.dxi[i].norm();
    sum_drho += c.drho[i];
    total_drho += c.drho[i].norm();
  }
  EXPECT_GT(max_dxi, 0.1) << "the region should be too small: some robots stay outside";
  EXPECT_LT(max_dzeta, 0.1 * max_dxi) << "region and collision forces should balance";
  // pairwise collision forces cancel (up to rounding), hence so do the region forces at rest
  EXPECT_LT(sum_drho.norm(), 1e-12 * (1.0 + total_drho));
  EXPECT_LT(sum_alpha_dxi.norm(), 0.1 * total_alpha_dxi);
  EXPECT_GT(sim.separation().min_sep_T, scene.controller.gains[0].r);
  EXPECT_EQ(sim.separation().penetrating_pairs, 0);
}

}  // namespace
}  // namespace rt

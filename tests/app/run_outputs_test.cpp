// The run's CSV files (RunRecorder, app/output/run_outputs.h) hold exactly the rows that fmt
// wrote before the recorder formatted its numbers itself: the old recorder's formatting code
// stays here, verbatim, as the reference observer, on a 2D, a 3D and an obstacle scene.
#include "app/output/run_outputs.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/region_metrics.h"
#include "scenes/scene_loader.h"
#include "tests/cli_util.h"

namespace rt {
namespace {

/// timeseries.csv, robots.csv and region.csv rows as fmt formatted them (RunRecorder::OnStep
/// before csv_text.h, its headers left out).
class FmtReference : public RunObserver {
 public:
  explicit FmtReference(const Scene& scene) : scene_(scene) {
    outline_every_ = std::max(1L, scene.steps() / 6);
  }
  void OnStep(const Simulation& sim) override {
    const StepMetrics& m = sim.metrics();
    const long k = static_cast<long>(std::llround(m.time / scene_.dt));
    if (scene_.dim == 2 && (k % outline_every_ == 0 || k + 1 == scene_.steps())) {
      const Region& region = scene_.controller.region;
      for (size_t row = 0; row < region.rows.size(); ++row)
        for (const Vec3& p : RowOutline2d(region.rows[row], sim.controller().frame, 121))
          region_ += fmt::format("{},{},{},{}\n", m.time, row, p.x(), p.y());
    }
    if (k % scene_.output.record_every != 0) return;
    timeseries_ +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}", m.time, m.max_tau, m.mean_tau,
                    m.max_violation, m.max_row, m.n_inside, m.n_inside_strict, m.min_sep_T,
                    m.min_clearance_world, m.max_s, m.max_dzeta, m.max_tau_applied, m.n_saturated);
    if (!scene_.controller.obstacles.empty())
      timeseries_ +=
          fmt::format(",{},{}", m.min_clearance_obstacles, m.min_clearance_obstacles_controller);
    timeseries_ += "\n";
    const ControllerData& c = sim.controller();
    const auto& x = sim.positions();
    const auto& v = sim.velocities();
    const auto& tau = sim.applied_input();
    const int dim = scene_.dim;
    for (int i = 0; i < scene_.n_robots(); ++i) {
      auto out = std::back_inserter(robots_);
      fmt::format_to(out, "{},{}", m.time, i);
      for (int k2 = 0; k2 < dim; ++k2) fmt::format_to(out, ",{}", x[i][k2]);
      for (int k2 = 0; k2 < dim; ++k2) fmt::format_to(out, ",{}", v[i][k2]);
      for (int k2 = 0; k2 < dim; ++k2) fmt::format_to(out, ",{}", tau[i][k2]);
      for (int k2 = 0; k2 < dim; ++k2) fmt::format_to(out, ",{}", sim.saturated_input()[i][k2]);
      fmt::format_to(out, ",{},{},{},{},{}\n", c.s[i].norm(), sim.robot_violation()[i],
                     c.beta_hat[i], c.theta_hat[i][0], c.theta_hat[i][1]);
    }
  }
  std::string timeseries_, robots_, region_;

 private:
  const Scene& scene_;
  long outline_every_ = 1;
};

/// A file without its header line.
std::string Rows(const std::string& text) {
  const size_t end = text.find('\n');
  return end == std::string::npos ? std::string() : text.substr(end + 1);
}

class RunOutputsTest : public test::TempDirTest {
 protected:
  RunOutputsTest() : TempDirTest("regiontrack_outputs_") {}

  /// Runs `name` with the recorder and the reference side by side; compares the files.
  /// Returns the run's summary and timeseries rows.
  std::pair<RunSummary, std::string> ExpectFmtRows(const std::string& name,
                                                   const std::vector<std::string>& overrides) {
    const Scene scene =
        LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/" + name, overrides);
    const std::filesystem::path out = dir_ / "run";
    FmtReference reference(scene);
    RunSummary summary;
    {
      RunRecorder recorder(out, scene, true);
      summary = RunScene(scene, {&recorder, &reference});
      recorder.Finish(summary);
    }
    EXPECT_TRUE(summary.completed);
    EXPECT_GT(reference.robots_.size(), 1000u);
    EXPECT_EQ(Rows(test::ReadFile(out / "timeseries.csv")), reference.timeseries_);
    EXPECT_EQ(Rows(test::ReadFile(out / "robots.csv")), reference.robots_);
    if (scene.dim == 2) {
      EXPECT_GT(reference.region_.size(), 1000u);
      EXPECT_EQ(Rows(test::ReadFile(out / "region.csv")), reference.region_);
    } else {
      EXPECT_FALSE(std::filesystem::exists(out / "region.csv"));
    }
    return {summary, reference.timeseries_};
  }
};

TEST_F(RunOutputsTest, CsvFilesEqualFmtRowsIn2d) { ExpectFmtRows("paper2d.yaml", {"duration=2"}); }

TEST_F(RunOutputsTest, CsvFilesEqualFmtRowsIn3d) { ExpectFmtRows("paper3d.yaml", {"duration=1"}); }

TEST_F(RunOutputsTest, CsvFilesEqualFmtRowsWithObstaclesAndInfinities) {
  // no obstacle within reach before t = 10.47 s: the clearance columns are `inf`, then finite
  const auto [summary, timeseries] = ExpectFmtRows("forest2d.yaml", {"duration=11"});
  EXPECT_NE(timeseries.find(",inf,inf\n"), std::string::npos);
  EXPECT_TRUE(std::isfinite(summary.min_clearance_obstacles_controller));
}

TEST_F(RunOutputsTest, CsvFilesEqualFmtRowsWithSaturation) {
  // tau_applied (saturated) differs from tau in the robots' rows
  const auto [summary, timeseries] =
      ExpectFmtRows("smoke.yaml", {"robots.max_force=5", "output.record_every=1"});
  EXPECT_GT(summary.saturated_fraction, 0.0);
}

/// In a child process whose files may not grow past 256 kB (EFBIG, as a full disk's ENOSPC):
/// steps paper2d with a recorder until OnStep throws, then calls OnStep and Finish again.
/// 0 when both rethrow the first error, 1 when no error came, 2 when a later call said
/// something else or nothing.
[[noreturn]] void RecordPastAWriteError(const std::filesystem::path& out) {
  std::signal(SIGXFSZ, SIG_IGN);
  const Scene scene = LoadSceneFile(std::string(REGIONTRACK_SOURCE_DIR) + "/scenes/paper2d.yaml");
  Simulation sim(scene);
  RunRecorder recorder(out, scene, true);
  const rlimit limit{256 << 10, 256 << 10};
  setrlimit(RLIMIT_FSIZE, &limit);
  std::string first;
  while (first.empty() && sim.Step()) {
    try {
      recorder.OnStep(sim);
    } catch (const std::runtime_error& e) {
      first = e.what();
    }
  }
  if (first.empty() || first.find("robots.csv") == std::string::npos) std::_Exit(1);
  int status = 0;
  sim.Step();
  try {
    recorder.OnStep(sim);
    status = 2;
  } catch (const std::runtime_error& e) {
    if (e.what() != first) status = 2;  // was "cannot write robots.csv: closed"
  }
  try {
    recorder.Finish(RunSummary{});
    status = 2;
  } catch (const std::runtime_error& e) {
    if (e.what() != first) status = 2;
  }
  std::_Exit(status);
}

TEST_F(RunOutputsTest, TheFirstWriteErrorIsRethrownByEveryLaterCall) {
  EXPECT_EXIT(RecordPastAWriteError(dir_ / "run"), testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace rt

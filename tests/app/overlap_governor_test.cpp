// Tests for app/sim/overlap_governor.h: when a small run's step stops handing its monitors
// and disturbances to the second core. The policy decides wall time only (whichever thread
// runs a part, the results are the same: Simulation.MonitorsOnTheSecondCoreAreBitIdentical),
// so it is tested here on the events it is given.
#include "app/sim/overlap_governor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <vector>

namespace rt {
namespace {

constexpr int kWindow = OverlapGovernor::kWindow;
constexpr long kFirstPause = OverlapGovernor::kFirstPause;
constexpr long kLongestPause = OverlapGovernor::kLongestPause;

/// Steps one window starting at `first`; `event(governor, k)` is called at each step k of it
/// that does not run in place. Returns how many of its steps ran in place.
int StepWindow(OverlapGovernor& g, long first,
               const std::function<void(OverlapGovernor&, int)>& event) {
  int in_place = 0;
  for (int k = 0; k < kWindow; ++k) {
    if (g.BeginStep(first + k)) {
      ++in_place;
    } else {
      event(g, k);
    }
  }
  return in_place;
}

TEST(OverlapGovernor, AWorkerThatIsAlwaysOnTimeIsNeverPaused) {
  OverlapGovernor g;
  for (int w = 0; w < 20; ++w)
    EXPECT_EQ(StepWindow(g, static_cast<long>(w) * kWindow,
                         [](OverlapGovernor& gov, int) { gov.Saved(10e-6); }),
              0);
  EXPECT_EQ(g.pauses(), 0);
}

TEST(OverlapGovernor, AShortBurstOfAbsenceDoesNotPause) {
  // a quiet machine: another process takes the worker's core for a few milliseconds (the old
  // rule paused 4,096 steps after 33 late steps of 256)
  OverlapGovernor g;
  const int burst = kWindow / 2;  // exactly half: not more than half
  StepWindow(g, 0, [&](OverlapGovernor& gov, int k) {
    if (k < burst)
      gov.Absent();
    else
      gov.Saved(10e-6);
  });
  EXPECT_EQ(StepWindow(g, kWindow, [](OverlapGovernor&, int) {}), 0);
  EXPECT_EQ(g.pauses(), 0);
}

TEST(OverlapGovernor, AWorkerAbsentMostOfAWindowPausesTheOverlap) {
  OverlapGovernor g;
  StepWindow(g, 0, [&](OverlapGovernor& gov, int k) {
    if (k <= kWindow / 2) gov.Absent();  // one more than half
  });
  EXPECT_EQ(g.pauses(), 0);  // judged when the window closes, at the next window's first step
  long step = kWindow;
  EXPECT_TRUE(g.BeginStep(step));
  EXPECT_EQ(g.pauses(), 1);
  // in place for kFirstPause steps from there, then the worker is tried again
  for (++step; step < kWindow + kFirstPause; ++step) ASSERT_TRUE(g.BeginStep(step)) << step;
  EXPECT_FALSE(g.BeginStep(step));
  EXPECT_EQ(g.pauses(), 1);
}

TEST(OverlapGovernor, WaitsLongerThanHalfTheSavedTimePause) {
  // a worker descheduled inside a part it claimed keeps the main thread waiting; a window
  // pauses when those waits exceed half of what the worker's parts took
  OverlapGovernor g;
  const double saved_per_step = 10e-6;
  const double saved = saved_per_step * kWindow;
  StepWindow(g, 0, [&](OverlapGovernor& gov, int k) {
    gov.Saved(saved_per_step);
    if (k == 100) gov.Waited(0.49 * saved);
  });
  // the next window's first step judges the first window: not bad
  long step = kWindow;
  ASSERT_FALSE(g.BeginStep(step));
  EXPECT_EQ(g.pauses(), 0);
  // the rest of the second window, its waits just over half of its saved time
  g.Saved(saved_per_step);
  for (int k = 1; k < kWindow; ++k) {
    ASSERT_FALSE(g.BeginStep(++step));
    g.Saved(saved_per_step);
    if (k == 100) g.Waited(0.51 * saved);
  }
  EXPECT_EQ(g.pauses(), 0);  // judged only when the window is full, at the next step
  EXPECT_TRUE(g.BeginStep(++step));
  EXPECT_EQ(g.pauses(), 1);
}

TEST(OverlapGovernor, AnyWaitWithNothingSavedPauses) {
  OverlapGovernor g;
  StepWindow(g, 0, [](OverlapGovernor& gov, int k) {
    if (k == 0) gov.Waited(1e-9);
  });
  EXPECT_TRUE(g.BeginStep(kWindow));
  EXPECT_EQ(g.pauses(), 1);
}

TEST(OverlapGovernor, EachWindowIsJudgedOnItsOwnEvents) {
  // two windows each absent at just under half their steps: the counts do not carry over
  OverlapGovernor g;
  for (int w = 0; w < 2; ++w)
    StepWindow(g, static_cast<long>(w) * kWindow, [](OverlapGovernor& gov, int k) {
      if (k % 2 == 0) gov.Absent();  // exactly half
    });
  EXPECT_FALSE(g.BeginStep(2L * kWindow));
  EXPECT_EQ(g.pauses(), 0);
}

/// Steps `steps` steps from `step`, the worker absent at every step it is given the parts
/// when `absent`; returns the lengths of the alternating runs of steps given to the worker and
/// steps in place, starting with a run given to the worker.
std::vector<long> Runs(OverlapGovernor& g, long& step, long steps, bool absent) {
  std::vector<long> runs{0};
  bool in_place = false;
  for (long end = step + steps; step < end; ++step) {
    const bool now = g.BeginStep(step);
    if (now != in_place) runs.push_back(0);
    in_place = now;
    ++runs.back();
    if (!now && absent) g.Absent();
  }
  return runs;
}

TEST(OverlapGovernor, BadWindowsInARowDoubleThePauseUpToTheLongest) {
  // a machine that stays loaded: the worker is absent whenever it is tried
  OverlapGovernor g;
  long step = 0;
  const std::vector<long> runs = Runs(g, step, 200'000, true);
  std::vector<long> expected;
  for (long pause = kFirstPause, total = 0; total < 200'000;
       pause = std::min(2 * pause, kLongestPause)) {
    expected.push_back(kWindow);
    expected.push_back(pause);
    total += kWindow + pause;
  }
  ASSERT_GE(runs.size(), 12u);
  for (size_t k = 0; k + 1 < runs.size(); ++k) EXPECT_EQ(runs[k], expected[k]) << "run " << k;
  EXPECT_EQ(expected[9], kLongestPause);  // 2048 doubled 4 times
  // the worker on time again: one good window, and the next bad one pauses for kFirstPause
  Runs(g, step, kWindow + kLongestPause, false);
  const std::vector<long> after = Runs(g, step, 20'000, true);
  ASSERT_GE(after.size(), 2u);
  EXPECT_EQ(after[1], kFirstPause);
}

}  // namespace
}  // namespace rt

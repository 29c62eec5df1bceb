// A tiny program against the installed regiontrack: the core math directly, then a shipped
// scene through the closed loop. Prints "consumer: ok" when every check holds.
#include <cmath>
#include <cstdio>

#include "app/sim/scene_checks.h"
#include "app/sim/simulation.h"
#include "core/controller.h"
#include "scenes/scene_loader.h"

int main() {
  const rt::Scene scene =
      rt::LoadSceneFile(SCENES_DIR "/smoke.yaml", {"duration=0.5", "controller.type=proposed"});
  // core: the tracking terms of the initial state
  rt::ControllerData data = rt::MakeControllerData(scene.controller);
  std::vector<rt::Vec3> x, v;
  for (const rt::RobotSpec& r : scene.robots) {
    x.push_back(r.position);
    v.push_back(r.velocity);
  }
  rt::ComputeTrackingTerms(scene.controller, 0.0, x, v, data);
  rt::IntegrateAdaptiveLaws(scene.controller, scene.dt, data);
  rt::ComputeControlInput(scene.controller, data);
  bool finite = true;
  for (const rt::Vec3& tau : data.tau) finite = finite && tau.allFinite();
  // sim: the scene's description and load warnings (formatted with fmt, which sim links)
  std::printf("%s\n", rt::DescribeScene(scene).c_str());
  for (const std::string& w : rt::SceneWarnings(scene)) std::printf("warning: %s\n", w.c_str());
  // sim: the whole closed loop
  const rt::RunSummary summary = rt::RunScene(scene);
  std::printf("%s: %d robots, %ld steps, completed %d, peak |tau| %.6g N\n", summary.scene.c_str(),
              summary.n_robots, summary.steps, summary.completed, summary.peak_tau_norm);
  if (!finite || !summary.completed || summary.steps != scene.steps()) return 1;
  std::printf("consumer: ok\n");
  return 0;
}

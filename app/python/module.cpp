// _regiontrack: the C++ side of the Python module `regiontrack` (app/python/regiontrack/ is the
// Python side). Every C++ exception is caught at this boundary and becomes a Python exception
// carrying the text the command line prints; long runs release the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/common/option_bounds.h"
#include "app/output/run_outputs.h"
#include "app/sim/run_tally.h"
#include "app/sim/scene_checks.h"
#include "app/sim/simulation.h"
#include "app/study/batch.h"
#include "scenes/scene_loader.h"
#ifdef REGIONTRACK_HAVE_RENDER
#include "app/python/frame_snapshot.h"
#endif

namespace py = pybind11;

namespace rt {
namespace {

using ScenePtr = std::shared_ptr<Scene>;

/// (N, dim) float64 copy of per-robot vectors.
py::array_t<double> RobotArray(const std::vector<Vec3>& values, int dim) {
  py::array_t<double> out({static_cast<py::ssize_t>(values.size()), static_cast<py::ssize_t>(dim)});
  auto view = out.mutable_unchecked<2>();
  for (size_t i = 0; i < values.size(); ++i)
    for (int k = 0; k < dim; ++k) view(static_cast<py::ssize_t>(i), k) = values[i][k];
  return out;
}

// The C++ API for an external input (Simulation::ComputeControl and Simulation::Step(tau)) is
// used when this build's Simulation has it; the module builds against either.
template <typename Sim>
concept HasExternalControl = requires(Sim& s, std::span<const Vec3> tau) {
  s.ComputeControl();
  s.Step(tau);
};

template <typename Sim>
std::vector<Vec3> BuiltInControl(Sim& sim) {
  if constexpr (HasExternalControl<Sim>) {
    const auto& tau = sim.ComputeControl();
    return std::vector<Vec3>(tau.begin(), tau.end());
  } else {
    throw std::logic_error(
        "this regiontrack build has no external-control API (Simulation::ComputeControl)");
  }
}

template <typename Sim>
bool ExternalStep(Sim& sim, const std::vector<Vec3>& tau) {
  if constexpr (HasExternalControl<Sim>) {
    return sim.Step(std::span<const Vec3>(tau));
  } else {
    (void)sim;
    (void)tau;
    throw std::logic_error(
        "this regiontrack build has no external-control API (Simulation::Step(tau))");
  }
}

constexpr bool kHasExternalControl = HasExternalControl<Simulation>;

/// A thread count given from Python (`threads`, `jobs`): 0 (every core) up to MaxThreads(), the
/// command line's bound of --jobs.
int CheckedThreads(const char* name, int64_t value) {
  if (value < 0 || value > MaxThreads())
    throw py::value_error(std::string(name) + " must be an integer in [0, " +
                          std::to_string(MaxThreads()) + "] (0: every core; at most " +
                          std::to_string(kThreadsPerCore) + " x the " + std::to_string(Cores()) +
                          " cores of this machine), not " + std::to_string(value));
  return static_cast<int>(value);
}

/// Marks a Simulation busy for one call: a second call from another thread while one runs
/// (run() and render_frame() release the GIL) raises instead of racing with it.
class BusyGuard {
 public:
  explicit BusyGuard(std::atomic<bool>& busy) : busy_(busy) {
    if (busy_.exchange(true, std::memory_order_acquire))
      throw std::runtime_error(
          "Simulation is already running in another thread: one Simulation takes one call at a "
          "time");
  }
  ~BusyGuard() { busy_.store(false, std::memory_order_release); }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  std::atomic<bool>& busy_;
};

/// A Simulation driven from Python step by step, keeping the figures RunScene keeps (the same
/// RunTally, app/sim/run_tally.h) and optionally writing a run directory as `regiontrack run` does.
class PySimulation {
 public:
  PySimulation(ScenePtr scene, bool external_control, const std::optional<std::string>& out,
               bool robots_csv, int64_t threads)
      : scene_(std::move(scene)), external_(external_control), tally_(*scene_) {
    if (external_ && !kHasExternalControl)
      throw std::logic_error(
          "external_control=True needs Simulation::ComputeControl and Simulation::Step(tau), "
          "which this regiontrack build does not have");
    SimulationOptions options;
    options.threads = CheckedThreads("threads", threads);
    sim_ = std::make_unique<Simulation>(*scene_, options);
    if (out) {
      recorder_ = std::make_unique<RunRecorder>(*out, *scene_, robots_csv);
      run_id_ = recorder_->run_id();
      out_dir_ = *out;
    }
  }

  /// Held by every call from Python for its duration (BusyGuard).
  [[nodiscard]] BusyGuard Use() const { return BusyGuard(busy_); }

  /// One step with the built-in law (tau empty) or with the given input. False once the run
  /// has ended (its duration reached) or stopped. The first error (a full disk under the run
  /// directory, a failed step) ends the run: this and every later call rethrow it and advance
  /// nothing.
  bool Step(const std::optional<std::vector<Vec3>>& tau) {
    if (failure_) std::rethrow_exception(failure_);
    if (finished_) return false;
    try {
      return Advance(tau);
    } catch (...) {
      failure_ = std::current_exception();
      recorder_.reset();  // its temporaries go; no file of this run is left under a final name
      throw;
    }
  }

  /// Runs to the end (built-in law), without the GIL.
  void RunToEnd() {
    py::gil_scoped_release release;
    while (Step(std::nullopt)) {
    }
  }

  std::vector<Vec3> Control() {
    if (failure_) std::rethrow_exception(failure_);
    if (finished_) throw std::logic_error("the run has ended: there is no next step to control");
    return BuiltInControl(*sim_);
  }

  /// Checks an external input: shape (N, dim), every entry finite. Names the robot.
  std::vector<Vec3> CheckInput(const py::array_t<double, py::array::forcecast>& tau) const {
    const int n = scene_->n_robots(), dim = scene_->dim;
    if (tau.ndim() != 2 || tau.shape(0) != n || tau.shape(1) != dim) {
      std::string shape = "(";
      for (py::ssize_t k = 0; k < tau.ndim(); ++k)
        shape += (k ? ", " : "") + std::to_string(tau.shape(k));
      shape += tau.ndim() == 1 ? ",)" : ")";
      throw py::value_error("tau must have shape (" + std::to_string(n) + ", " +
                            std::to_string(dim) + ") (robots, dim), not " + shape);
    }
    auto view = tau.unchecked<2>();
    std::vector<Vec3> out(n, Vec3::Zero());
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < dim; ++k) {
        const double value = view(i, k);
        if (!std::isfinite(value)) {
          std::ostringstream text;
          text << "tau of robot " << i << " is not finite (component "
               << "xyz"[k] << " = " << value << ")";
          throw py::value_error(text.str());
        }
        out[i][k] = value;
      }
    return out;
  }

  std::string SummaryJsonText() const {
    return SummaryJson(CurrentSummary(), run_id_);  // run_id_: empty without a run directory
  }

  RunSummary CurrentSummary() const {
    if (finished_ && !failure_) return final_summary_;
    return tally_.Partial(*sim_, wall_, recording_);
  }

  py::dict Metrics() const {
    py::dict d;
    const StepMetrics& m = sim_->metrics();
    d["t"] = m.time;
    d["max_tau"] = m.max_tau;
    d["mean_tau"] = m.mean_tau;
    d["max_violation"] = m.max_violation;
    d["max_row"] = m.max_row;
    d["n_inside"] = m.n_inside;
    d["n_inside_strict"] = m.n_inside_strict;
    d["min_sep_T"] = m.min_sep_T;
    d["min_clearance_world"] = m.min_clearance_world;
    d["max_s"] = m.max_s;
    d["max_dzeta"] = m.max_dzeta;
    d["max_tau_applied"] = m.max_tau_applied;
    d["n_saturated"] = m.n_saturated;
    return d;
  }

  const Scene& scene() const { return *scene_; }
  const ScenePtr& scene_ptr() const { return scene_; }
  const Simulation& sim() const { return *sim_; }
  bool external() const { return external_; }
  /// The run has ended: its duration reached, stopped, or failed (failure()).
  bool finished() const { return finished_ || failure_; }
  /// The input applied over the last step (zeros before the first).
  const std::vector<Vec3>& last_tau() const { return last_tau_; }

 private:
  /// The step itself: the simulation, the tally, the run directory, the end of the run.
  bool Advance(const std::optional<std::vector<Vec3>>& tau) {
    const auto start = std::chrono::steady_clock::now();
    bool ok = false;
    if (tau)
      ok = ExternalStep(*sim_, *tau);
    else
      ok = sim_->Step();
    if (sim_->step_metrics_fresh()) last_tau_ = sim_->applied_input();
    wall_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    tally_.OnStep(*sim_);
    if (sim_->step_metrics_fresh()) {
      if (recorder_) {
        const auto recording = std::chrono::steady_clock::now();
        recorder_->OnStep(*sim_);
        recording_ +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - recording).count();
      }
    }
    if (!ok || sim_->step_index() >= scene_->steps()) Finish();
    return !finished_;
  }

  void Finish() {
    finished_ = true;
    if (recorder_) recorder_->OnEnd(*sim_);  // as RunScene: observers hear of the end first
    final_summary_ = tally_.Finish(*sim_, wall_, recording_);
    if (recorder_) recorder_->Finish(final_summary_);
    recorder_.reset();
  }

  ScenePtr scene_;
  bool external_;
  std::unique_ptr<Simulation> sim_;
  RunTally tally_;
  std::unique_ptr<RunRecorder> recorder_;
  std::string run_id_;  // the run directory's run id (summary.json), empty without one
  std::string out_dir_;
  double wall_ = 0.0, recording_ = 0.0;
  bool finished_ = false;
  std::exception_ptr failure_;  // the error that ended the run, rethrown by every later step
  mutable std::atomic<bool> busy_{false};  // a call from Python is under way (BusyGuard)
  RunSummary final_summary_;
  std::vector<Vec3> last_tau_ = std::vector<Vec3>(scene_->n_robots(), Vec3::Zero());
};

/// Runs a scene as `regiontrack run` does (without the GIL); the summary as summary.json text.
std::string RunSceneJson(const ScenePtr& scene, const std::optional<std::string>& out,
                         bool robots_csv) {
  py::gil_scoped_release release;
  if (out) {
    RunRecorder recorder(*out, *scene, robots_csv);
    const RunSummary summary = RunScene(*scene, {&recorder});
    recorder.Finish(summary);
    return SummaryJson(summary, recorder.run_id());  // exactly the written summary.json
  }
  return SummaryJson(RunScene(*scene));
}

/// `regiontrack batch` into `out`: what it prints on stderr, and its exit status.
std::pair<int, std::string> RunStudy(const std::string& path, std::optional<int64_t> runs,
                                     int64_t jobs, const std::string& out, bool resume) {
  BatchOptions options;
  options.study_path = path;
  options.runs = runs;
  options.jobs = CheckedThreads("jobs", jobs);
  options.out_dir = out;
  options.resume = resume;
  options.quiet = true;
  std::ostringstream errors;
  int status = 0;
  {
    py::gil_scoped_release release;
    std::streambuf* saved = std::cerr.rdbuf(errors.rdbuf());
    try {
      status = RunBatchCommand(options);
    } catch (...) {
      std::cerr.rdbuf(saved);
      throw;
    }
    std::cerr.rdbuf(saved);
  }
  return {status, errors.str()};
}

}  // namespace
}  // namespace rt

PYBIND11_MODULE(_regiontrack, m) {
  using namespace rt;
  m.doc() = "regiontrack's C++ core; use the package `regiontrack`.";

  static py::exception<SceneError> scene_error(m, "SceneError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SceneError& e) {
      scene_error(e.what());
    }
  });
  // std::logic_error -> RuntimeError, std::invalid_argument -> ValueError and std::exception ->
  // RuntimeError are pybind11's own translations; nothing escapes as a C++ exception.

  m.attr("version") = REGIONTRACK_VERSION;
  m.attr("source_dir") = REGIONTRACK_SOURCE_DIR;
  m.attr("has_external_control") = kHasExternalControl;
  m.attr("max_threads") = MaxThreads();
  m.attr("frame_side_range") = py::make_tuple(kMinFrameSide, kMaxFrameSide);
#ifdef REGIONTRACK_HAVE_RENDER
  m.attr("has_render") = true;
#else
  m.attr("has_render") = false;
#endif

  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "A loaded, validated, resolved scene.")
      .def_readonly("name", &Scene::name)
      .def_readonly("source", &Scene::source)
      .def_readonly("dim", &Scene::dim)
      .def_readonly("duration", &Scene::duration, "s")
      .def_readonly("dt", &Scene::dt, "s")
      .def_readonly("seed", &Scene::seed)
      .def_readonly("inside_tolerance", &Scene::inside_tolerance, "m")
      .def_readonly("resolved_yaml", &Scene::resolved_yaml)
      .def_property_readonly("n_robots", &Scene::n_robots)
      .def_property_readonly("steps", &Scene::steps)
      .def_property_readonly("controller",
                             [](const Scene& s) { return ControllerName(s.controller.kind); })
      .def_property_readonly("masses",
                             [](const Scene& s) {
                               std::vector<double> v;
                               for (const RobotSpec& r : s.robots) v.push_back(r.mass);
                               return v;
                             })
      .def("describe", &DescribeScene)
      .def("warnings", &SceneWarnings)
      .def("__repr__", [](const Scene& s) {
        return "<regiontrack.Scene " + s.name + ": " + std::to_string(s.n_robots()) + " robots, " +
               std::to_string(s.dim) + "D, " + ControllerName(s.controller.kind) + ">";
      });

  m.def(
      "load_scene",
      [](const std::string& path, const std::vector<std::string>& overrides) {
        return std::make_shared<Scene>(LoadSceneFile(path, overrides));
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::string>{});
  m.def(
      "load_scene_string",
      [](const std::string& text, const std::vector<std::string>& overrides,
         const std::string& source) {
        return std::make_shared<Scene>(LoadSceneString(text, source, overrides));
      },
      py::arg("text"), py::arg("overrides") = std::vector<std::string>{},
      py::arg("source") = "<string>");

  m.def(
      "run_json",
      [](std::shared_ptr<Scene> scene, std::optional<std::string> out, bool robots_csv) {
        return RunSceneJson(scene, out, robots_csv);
      },
      py::arg("scene"), py::arg("out") = py::none(), py::arg("robots_csv") = true);

  m.def("run_study", &RunStudy, py::arg("path"), py::arg("runs"), py::arg("jobs"), py::arg("out"),
        py::arg("resume"));

  py::class_<PySimulation>(m, "Simulation")
      .def(py::init([](std::shared_ptr<Scene> scene, bool external_control,
                       std::optional<std::string> out, bool robots_csv, int64_t threads) {
             return std::make_unique<PySimulation>(scene, external_control, out, robots_csv,
                                                   threads);
           }),
           py::arg("scene"), py::arg("external_control") = false, py::arg("out") = py::none(),
           py::arg("robots_csv") = true, py::arg("threads") = 0)
      .def(
          "step",
          [](PySimulation& self, std::optional<py::array_t<double, py::array::forcecast>> tau) {
            const BusyGuard busy = self.Use();
            if (tau && !self.external())
              throw py::value_error(
                  "step(tau) needs Simulation(scene, external_control=True); this simulation "
                  "applies the built-in law");
            if (!tau && self.external())
              throw py::value_error(
                  "this simulation has external_control=True: pass the input, step(tau) with "
                  "tau of shape (N, dim) (sim.control() is the built-in law's)");
            if (!tau) return self.Step(std::nullopt);
            std::vector<Vec3> input = self.CheckInput(*tau);
            return self.Step(std::move(input));
          },
          py::arg("tau") = py::none())
      .def("run",
           [](PySimulation& self) {
             const BusyGuard busy = self.Use();
             self.RunToEnd();
           })
      .def("control",
           [](PySimulation& self) {
             const BusyGuard busy = self.Use();
             return RobotArray(self.Control(), self.scene().dim);
           })
      .def("summary_json",
           [](const PySimulation& self) {
             const BusyGuard busy = self.Use();
             return self.SummaryJsonText();
           })
      .def_property_readonly("scene", &PySimulation::scene_ptr)
      .def_property_readonly("external_control", &PySimulation::external)
      .def_property_readonly("finished",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return self.finished();
                             })
      .def_property_readonly("time",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return self.sim().time();
                             })
      .def_property_readonly("step_index",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return self.sim().step_index();
                             })
      .def_property_readonly("positions",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return RobotArray(self.sim().current_positions(), self.scene().dim);
                             })
      .def_property_readonly("velocities",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return RobotArray(self.sim().current_velocities(), self.scene().dim);
                             })
      .def_property_readonly("tau",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return RobotArray(self.last_tau(), self.scene().dim);
                             })
      .def_property_readonly("metrics",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return self.Metrics();
                             })
      .def("terms",
           [](const PySimulation& self) {
             const BusyGuard busy = self.Use();
             // the built-in law's terms where it was last evaluated (sim.control(): the current
             // state; after step(): the step's start)
             const ControllerData& c = self.sim().controller();
             const int dim = self.scene().dim, n = self.scene().n_robots();
             py::dict d;
             d["s"] = RobotArray(c.s, dim);
             d["xdot_r"] = RobotArray(c.xdot_r, dim);
             d["xddot_r"] = RobotArray(c.xddot_r, dim);
             d["dzeta"] = RobotArray(c.dzeta, dim);
             d["T"] = RobotArray(c.T, dim);
             py::array_t<double> theta({static_cast<py::ssize_t>(n), py::ssize_t{2}});
             py::array_t<double> beta(static_cast<py::ssize_t>(n));
             auto tv = theta.mutable_unchecked<2>();
             auto bv = beta.mutable_unchecked<1>();
             for (int i = 0; i < n; ++i) {
               tv(i, 0) = c.theta_hat[i][0];
               tv(i, 1) = c.theta_hat[i][1];
               bv(i) = c.beta_hat[i];
             }
             d["theta_hat"] = theta;
             d["beta_hat"] = beta;
             return d;
           })
      .def_property_readonly("stop_reason",
                             [](const PySimulation& self) {
                               const BusyGuard busy = self.Use();
                               return self.sim().stop_reason();
                             })
#ifdef REGIONTRACK_HAVE_RENDER
      .def(
          "render_frame",
          [](const PySimulation& self, int64_t width, int64_t height) {
            CheckFrameSize(width, height);  // before anything is allocated
            const BusyGuard busy = self.Use();
            Image image;
            {
              py::gil_scoped_release release;
              image = RenderSnapshot(self.sim(), static_cast<int>(width), static_cast<int>(height));
            }
            py::array_t<uint8_t> out({image.height, image.width, 3});
            auto view = out.mutable_unchecked<3>();
            for (int y = 0; y < image.height; ++y)
              for (int x = 0; x < image.width; ++x) {
                const size_t i = (static_cast<size_t>(y) * image.width + x) * 4;
                for (int c = 0; c < 3; ++c) view(y, x, c) = image.rgba[i + c];
              }
            return out;
          },
          py::arg("width"), py::arg("height"))
#endif
      ;
}

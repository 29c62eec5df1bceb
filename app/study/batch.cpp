#include "app/study/batch.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <new>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "app/common/exit_status.h"
#include "app/common/module_loader.h"
#include "app/common/output_writer.h"
#include "app/common/progress_line.h"
#include "app/common/task_queue.h"
#include "app/output/run_outputs.h"
#include "app/sim/simulation.h"
#include "app/study/cluster.h"
#include "app/study/journal.h"
#include "app/study/statistics.h"
#include "core/environment.h"
#include "scenes/scene_loader.h"
#include "scenes/study_loader.h"
#include "scenes/study_sampler.h"

namespace rt {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

/// The metrics summarised per controller in summary.json.
const std::vector<std::string> kMetrics = {"peak_tau_norm", "time_all_inside", "min_sep_T",
                                           "min_clearance_world", "final_max_violation"};
/// Summary keys that are not in runs.csv: wall-clock timing (timing.csv), and the two that
/// runs.csv has as its leading columns.
const std::set<std::string> kNotInRunsCsv = {"wall_seconds", "realtime_factor", "controller",
                                             "seed", "stage_seconds"};

/// line += separator + field (piecewise: GCC 12 warns falsely, -Wrestrict, on "," + string).
void AppendField(std::string& line, const char* separator, const std::string& field) {
  line += separator;
  line += field;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "?";
  const long s = std::lround(seconds);
  if (s < 60) return fmt::format("{}s", s);
  if (s < 3600) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
}

// ---------------------------------------------------------------------------------------
// one task: (run, controller) -> journal line

TaskRecord ComputeTask(const Study& study, int64_t cell, int64_t run,
                       const std::string& controller) {
  TaskRecord r;
  r.cell = cell;
  r.run = run;
  r.controller = controller;
  r.seed = RunSeed(study, run);
  try {
    const RunDraw draw = DrawRun(study, run, cell);
    r.values = draw.values;
    r.per_robot = draw.per_robot;
    if (draw.error) {
      r.status = "invalid";
      r.error = "invalid sampled scene: " + *draw.error;
      return r;
    }
    Scene scene;
    try {
      scene = CompileRunScene(study, draw, controller);
    } catch (const SceneError& e) {
      r.status = "invalid";
      r.error = std::string("invalid sampled scene: ") + e.what();
      return r;
    }
    // one thread per run: the study's parallelism is across runs
    SimulationOptions options;
    options.threads = 1;
    const RunSummary summary = RunScene(scene, {}, options);
    r.summary_json = SummaryJson(summary);
    r.status = summary.success ? "success" : summary.completed ? "failure" : "stopped";
  } catch (const std::bad_alloc&) {
    throw;  // out of memory: not a result of the run; the study stops with status 1
  } catch (const std::length_error&) {
    throw;
  } catch (const std::exception& e) {
    r.status = "error";
    r.summary_json.clear();
    r.error = *e.what() ? e.what() : "an exception without a message";  // never empty
  }
  return r;
}

/// Task ids: draws outermost, so that an unfinished study has every cell equally far.
struct TaskKey {
  int64_t cell = 0, run = 0;
  size_t controller = 0;
};

int64_t TaskId(const Study& study, int64_t cell, int64_t run, size_t controller) {
  return (run * CellCount(study) + cell) * static_cast<int64_t>(study.controllers.size()) +
         static_cast<int64_t>(controller);
}

TaskKey DecodeTask(const Study& study, int64_t task) {
  const auto n_controllers = static_cast<int64_t>(study.controllers.size());
  const int64_t cells = CellCount(study);
  TaskKey key;
  key.controller = static_cast<size_t>(task % n_controllers);
  key.cell = (task / n_controllers) % cells;
  key.run = task / n_controllers / cells;
  return key;
}

/// "key = value, key = value" of a cell ("" without a sweep).
std::string DescribeCell(const Study& study, int64_t cell) {
  const std::vector<std::string> values = CellValues(study, cell);
  std::string text;
  for (size_t a = 0; a < values.size(); ++a) {
    if (a) text += ", ";
    text += study.sweep[a].key;
    text += " = ";
    text += values[a] == "null" ? "null (absent)" : values[a];
  }
  return text;
}

/// A swept value (one-line YAML) as JSON: a number, a list, null, else its text.
Json CellValueJson(const std::string& text) {
  if (text == "null") return Json(nullptr);
  try {
    return Json::parse(text);
  } catch (const Json::exception&) {
    return Json(text);
  }
}

// ---------------------------------------------------------------------------------------
// progress on a terminal

/// A study's progress line: counts, running success rates, rate and ETA.
class Progress {
 public:
  Progress(const Study& study, size_t total, bool enabled)
      : study_(study),
        total_(total),
        line_(enabled, 0.5),
        per_controller_(study.controllers.size()) {}

  /// Removes the progress line (before other output).
  void Clear() { line_.Clear(); }

  /// A finished task; `resumed`: read from the journal rather than run now.
  void Add(const TaskRecord& r, bool resumed) {
    const auto it = std::find(study_.controllers.begin(), study_.controllers.end(), r.controller);
    if (it == study_.controllers.end()) return;
    Counts& c = per_controller_[static_cast<size_t>(it - study_.controllers.begin())];
    ++c.done;
    c.success += r.status == "success";
    ++done_;
    failed_ += r.status != "success";
    (resumed ? resumed_ : session_) += 1;
  }

  void Show() {
    if (!line_.Due()) return;
    line_.Show(Text(line_.elapsed_seconds()));
  }

  /// The line's text after `wall` seconds.
  std::string Text(double wall) const {
    const double rate = wall > 0.0 ? static_cast<double>(session_) / wall : 0.0;
    const double eta = rate > 0.0 ? static_cast<double>(total_ - done_) / rate
                                  : std::numeric_limits<double>::quiet_NaN();
    std::string line = fmt::format("{}/{} simulations", done_, total_);
    if (resumed_) line += fmt::format(" ({} resumed)", resumed_);
    line += fmt::format(", {} failed | success", failed_);
    for (size_t k = 0; k < per_controller_.size(); ++k) {
      const Counts& c = per_controller_[k];
      line += fmt::format(" {} {}", study_.controllers[k],
                          c.done ? fmt::format("{:.1f}%", 100.0 * c.success / c.done) : "-");
    }
    line += fmt::format(" | {:.2f}/s | ETA {}", rate, session_ ? Duration(eta) : "?");
    return line;
  }

  size_t session() const { return session_; }

 private:
  struct Counts {
    size_t done = 0, success = 0;
  };
  const Study& study_;
  size_t total_;
  ProgressLine line_;
  std::vector<Counts> per_controller_;
  size_t done_ = 0, failed_ = 0, resumed_ = 0, session_ = 0;
};

// ---------------------------------------------------------------------------------------
// outputs, made from the journal's records only

std::string Csv(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

/// A JSON value as a CSV cell: numbers in shortest round-trip form, null (and non-finite)
/// empty, lists joined with "; ".
std::string Cell(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "";
    case Json::value_t::boolean:
      return v.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
      return std::to_string(v.get<int64_t>());
    case Json::value_t::number_unsigned:
      return std::to_string(v.get<uint64_t>());
    case Json::value_t::number_float: {
      const double d = v.get<double>();
      return std::isfinite(d) ? fmt::format("{}", d) : "";
    }
    case Json::value_t::string:
      return Csv(v.get<std::string>());
    case Json::value_t::array: {
      std::string joined;
      for (const Json& item : v) {
        if (!joined.empty()) joined += "; ";
        joined += item.is_string() ? item.get<std::string>() : item.dump();
      }
      return Csv(joined);
    }
    default:
      return Csv(v.dump());
  }
}

Json Number(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

Json StatsJson(const SampleStats& s) {
  Json j;
  j["n"] = s.n;
  j["mean"] = Number(s.mean);
  j["std"] = Number(s.std);
  j["min"] = Number(s.min);
  j["p5"] = Number(s.p5);
  j["p50"] = Number(s.p50);
  j["p95"] = Number(s.p95);
  j["max"] = Number(s.max);
  return j;
}

bool Completed(const TaskRecord& r) { return r.status == "success" || r.status == "failure"; }

/// A finite number of a summary, if it has one.
std::optional<double> Metric(const Json& summary, const std::string& key) {
  if (!summary.is_object() || !summary.contains(key)) return std::nullopt;
  const Json& v = summary.at(key);
  if (!v.is_number()) return std::nullopt;
  const double d = v.get<double>();
  return std::isfinite(d) ? std::optional<double>(d) : std::nullopt;
}

std::string DescribeParameter(const StudyParameter& p) {
  const Distribution& d = p.distribution;
  std::string text;
  switch (d.kind) {
    case DistributionKind::kUniform:
      text = fmt::format("uniform [{}, {}]", d.lo, d.hi);
      break;
    case DistributionKind::kNormal:
      text = fmt::format("normal (mean {}, std {})", d.mean, d.std);
      break;
    case DistributionKind::kLogNormal:
      text = fmt::format("log-normal (mu {}, sigma {})", d.mu, d.sigma);
      break;
    case DistributionKind::kTruncatedNormal:
      text = fmt::format("normal (mean {}, std {}) in [{}, {}]", d.mean, d.std, d.lo, d.hi);
      break;
    case DistributionKind::kChoice: {
      text = "one of";
      for (const std::string& c : d.choices) AppendField(text, " ", c);
      break;
    }
  }
  if (p.relative) text = "base x " + text;
  if (p.shape == ParameterShape::kPerRobot) text += p.per_entry ? " per robot" : " (all robots)";
  if (p.shape == ParameterShape::kList) text += p.per_entry ? " per entry" : " (all entries)";
  return p.key + " ~ " + text;
}

struct Outputs {
  std::string headline;
};

/// The tasks 0..total-1 that are not done, in order; O(1) memory beyond `done`.
class TaskCursor {
 public:
  TaskCursor(int64_t total, const std::set<int64_t>& done)
      : total_(total), done_(done), remaining_(static_cast<size_t>(total) - done.size()) {
    Skip();
  }
  bool empty() const { return next_ >= total_; }
  size_t size() const { return remaining_; }
  int64_t Next() {
    const int64_t task = next_++;
    --remaining_;
    Skip();
    return task;
  }

 private:
  void Skip() {
    while (next_ < total_ && done_.count(next_)) ++next_;
  }
  int64_t total_, next_ = 0;
  const std::set<int64_t>& done_;
  size_t remaining_;
};

using TaskIndex = std::map<std::tuple<int64_t, int64_t, size_t>, const TaskRecord*>;
using SummaryIndex = std::map<std::tuple<int64_t, int64_t, size_t>, Json>;

/// summary.json's per_controller and paired of one cell; its lines go to the headline.
std::pair<Json, Json> SummarizeCell(const Study& study, int64_t cell, const TaskIndex& index,
                                    const SummaryIndex& summaries, std::string& headline) {
  const size_t n_controllers = study.controllers.size();
  Json per_controller;
  std::vector<std::vector<std::optional<double>>> peak(n_controllers);
  for (size_t c = 0; c < n_controllers; ++c) {
    std::map<std::string, size_t> status_counts = {
        {"success", 0}, {"failure", 0}, {"stopped", 0}, {"invalid", 0}, {"error", 0}};
    std::map<std::string, std::vector<double>> metric_values;
    peak[c].assign(static_cast<size_t>(study.runs), std::nullopt);
    for (int64_t run = 0; run < study.runs; ++run) {
      const TaskRecord& r = *index.at({cell, run, c});
      ++status_counts[r.status];
      if (!Completed(r)) continue;
      const Json& s = summaries.at({cell, run, c});
      for (const std::string& m : kMetrics)
        if (const std::optional<double> v = Metric(s, m)) metric_values[m].push_back(*v);
      peak[c][static_cast<size_t>(run)] = Metric(s, "peak_tau_norm");
    }
    Json entry;
    entry["runs"] = study.runs;
    entry["successes"] = status_counts["success"];
    entry["success_rate"] =
        static_cast<double>(status_counts["success"]) / static_cast<double>(study.runs);
    Json statuses;
    for (const char* name : {"success", "failure", "stopped", "invalid", "error"})
      statuses[name] = status_counts[name];
    entry["status"] = statuses;
    Json metrics;
    for (const std::string& m : kMetrics) metrics[m] = StatsJson(Summarize(metric_values[m]));
    entry["metrics"] = metrics;
    per_controller[study.controllers[c]] = entry;

    const SampleStats p = Summarize(metric_values["peak_tau_norm"]);
    const SampleStats t = Summarize(metric_values["time_all_inside"]);
    headline +=
        fmt::format("  {:<14} {:>18}  {:>28}  {:>10}  {:>16}\n", study.controllers[c],
                    fmt::format("{:.1f}% ({}/{})", 100.0 * status_counts["success"] / study.runs,
                                status_counts["success"], study.runs),
                    p.n ? fmt::format("{:.4g} [{:.4g}, {:.4g}] N", p.p50, p.p5, p.p95) : "-",
                    p.n ? fmt::format("{:.4g} N", p.mean) : "-",
                    t.n ? fmt::format("{:.3g} s (n={})", t.p50, t.n) : "-");
  }

  // paired differences of peak input, for every pair of controllers in the listed order
  Json paired = Json::array();
  for (size_t a = 0; a < n_controllers; ++a)
    for (size_t b = a + 1; b < n_controllers; ++b) {
      std::vector<double> va, vb;
      for (size_t k = 0; k < static_cast<size_t>(study.runs); ++k)
        if (peak[a][k] && peak[b][k]) {
          va.push_back(*peak[a][k]);
          vb.push_back(*peak[b][k]);
        }
      const PairedDifference d = PairedT(va, vb);
      Json j;
      j["metric"] = "peak_tau_norm";
      j["difference"] = study.controllers[a] + " - " + study.controllers[b];
      j["n"] = d.n;
      j["mean"] = Number(d.mean);
      j["std"] = Number(d.std);
      j["ci95"] = Json::array({Number(d.ci_low), Number(d.ci_high)});
      j["method"] = "paired t: mean -+ t(0.975, n - 1) std / sqrt(n), over runs both completed";
      j["t_critical"] = Number(d.t_critical);
      j["mean_" + study.controllers[a]] = Number(d.mean_a);
      j["mean_" + study.controllers[b]] = Number(d.mean_b);
      j["fraction_" + study.controllers[a] + "_lower"] = Number(d.fraction_a_lower);
      paired.push_back(j);
      if (d.n >= 2)
        headline += fmt::format(
            "  paired peak |tau| {} - {}: mean {:.4g} N, 95% CI [{:.4g}, {:.4g}] (n = {}); "
            "{} lower in {:.1f}% of the pairs\n",
            study.controllers[a], study.controllers[b], d.mean, d.ci_low, d.ci_high, d.n,
            study.controllers[a], 100.0 * d.fraction_a_lower);
    }
  return {per_controller, paired};
}

/// The first record of every (cell, run, controller) of the journal; throws when the journal
/// lacks any of the study's simulations.
TaskIndex IndexJournal(const Study& study, const JournalContents& journal,
                       const fs::path& journal_path) {
  const int64_t n_cells = CellCount(study);
  TaskIndex index;
  for (const TaskRecord& r : journal.records) {
    const auto it = std::find(study.controllers.begin(), study.controllers.end(), r.controller);
    if (r.run < 0 || r.run >= study.runs || r.cell < 0 || r.cell >= n_cells ||
        it == study.controllers.end())
      continue;
    index.emplace(std::tuple{r.cell, r.run, static_cast<size_t>(it - study.controllers.begin())},
                  &r);
  }
  const size_t expected = static_cast<size_t>(n_cells * study.runs) * study.controllers.size();
  if (index.size() != expected)
    throw std::runtime_error(
        fmt::format("the journal {} holds {} of the study's {} simulations; "
                    "run the study again with --resume",
                    journal_path.string(), index.size(), expected));
  return index;
}

/// Every record's summary, parsed once (null for a run that did not finish).
SummaryIndex ParseSummaries(const TaskIndex& index) {
  SummaryIndex summaries;
  for (const auto& [key, r] : index)
    summaries[key] = r->summary_json.empty() ? Json(nullptr) : Json::parse(r->summary_json);
  return summaries;
}

/// Each cell's swept values as text, by cell.
std::vector<std::vector<std::string>> AllCellValues(const Study& study) {
  std::vector<std::vector<std::string>> cell_values;
  for (int64_t cell = 0; cell < CellCount(study); ++cell)
    cell_values.push_back(CellValues(study, cell));
  return cell_values;
}

struct RunTables {
  std::string runs_csv, timing_csv;
};

/// runs.csv (one row per simulation: a sweep's cell first, the draws, the summary keys of
/// summary.json minus timing) and timing.csv (the wall-time figures left out of runs.csv).
RunTables RunsAndTiming(const Study& study, const TaskIndex& index, SummaryIndex& summaries,
                        const std::vector<std::vector<std::string>>& cell_values) {
  const bool swept = !study.sweep.empty();
  const Json keys_of = Json::parse(SummaryJson(RunSummary{}));
  std::vector<std::string> summary_keys;
  for (const auto& item : keys_of.items())
    if (!kNotInRunsCsv.count(item.key())) summary_keys.push_back(item.key());
  const std::vector<std::string> sample_columns = SampleColumns(study);
  RunTables t;
  std::string& csv = t.runs_csv;
  if (swept) {
    csv = "cell";
    for (const SweepAxis& axis : study.sweep) AppendField(csv, ",", Csv(axis.key));
    csv += ",";
  }
  csv += "run,seed,controller,status";
  for (const std::string& c : sample_columns) AppendField(csv, ",", Csv(c));
  for (const std::string& k : summary_keys) AppendField(csv, ",", k);
  csv += "\n";
  std::string& timing = t.timing_csv;
  timing = swept ? "cell," : "";
  timing += "run,controller,status,rank,wall_seconds,realtime_factor\n";
  for (const auto& [key, r] : index) {
    const Json& s = summaries[key];
    if (swept) {
      csv += std::to_string(r->cell);
      for (const std::string& v : cell_values[static_cast<size_t>(r->cell)])
        AppendField(csv, ",", Csv(v));
      csv += ",";
      timing += std::to_string(r->cell) + ",";
    }
    csv += fmt::format("{},{},{},{}", r->run, r->seed, r->controller, r->status);
    for (size_t c = 0; c < sample_columns.size(); ++c)
      AppendField(csv, ",", c < r->values.size() ? Csv(r->values[c]) : std::string());
    for (const std::string& k : summary_keys) {
      csv += ",";
      if (s.is_object() && s.contains(k))
        csv += Cell(s.at(k));
      else if (k == "completed" || k == "success")
        csv += "false";
      else if (k == "failure_reason")
        csv += Csv(r->error);
    }
    csv += "\n";
    timing += fmt::format("{},{},{},{},{},{}\n", r->run, r->controller, r->status, r->rank,
                          s.is_object() ? Cell(s.value("wall_seconds", Json(nullptr))) : "",
                          s.is_object() ? Cell(s.value("realtime_factor", Json(nullptr))) : "");
  }
  return t;
}

/// robot_samples.csv: the per-robot draws of every run (the same for every controller); empty
/// when the study draws no per-robot parameter.
std::string RobotSamples(const Study& study, const TaskIndex& index,
                         const std::vector<std::string>& robot_keys) {
  if (robot_keys.empty()) return {};
  const bool swept = !study.sweep.empty();
  std::string robots = swept ? "cell,run,robot" : "run,robot";
  for (const std::string& k : robot_keys) AppendField(robots, ",", k);
  robots += "\n";
  for (int64_t cell = 0; cell < CellCount(study); ++cell)
    for (int64_t run = 0; run < study.runs; ++run) {
      const TaskRecord* r = nullptr;
      for (size_t c = 0; c < study.controllers.size() && !r; ++c) {
        const TaskRecord* candidate = index.at({cell, run, c});
        if (candidate->per_robot.size() == robot_keys.size()) r = candidate;
      }
      if (!r) continue;  // the run's scene did not load before the per-robot draws
      const size_t n = r->per_robot.front().size();
      for (size_t i = 0; i < n; ++i) {
        if (swept) robots += fmt::format("{},", cell);
        robots += fmt::format("{},{}", run, i);
        for (const std::vector<double>& values : r->per_robot)
          robots += i < values.size() ? fmt::format(",{}", values[i]) : std::string(",");
        robots += "\n";
      }
    }
  return robots;
}

/// summary.json's description of the study: source, runs, seeds, controllers, parameters.
Json DescribeStudy(const Study& study) {
  Json summary;
  summary["study"] = study.name;
  summary["source"] = study.source;
  summary["fingerprint"] = study.fingerprint;
  summary["base_scene"] = study.base_source;
  summary["runs"] = study.runs;
  summary["seed"] = study.seed;
  summary["controllers"] = study.controllers;
  if (std::any_of(study.variants.begin(), study.variants.end(),
                  [](const ControllerVariant& v) { return v.name != v.type || !v.set.empty(); })) {
    Json variants = Json::array();
    for (const ControllerVariant& v : study.variants)
      variants.push_back(Json{{"name", v.name}, {"controller", v.type}, {"set", v.set}});
    summary["controller_variants"] = variants;
  }
  Json parameters = Json::array();
  for (const StudyParameter& p : study.parameters) parameters.push_back(DescribeParameter(p));
  summary["parameters"] = parameters;
  summary["statistics"] =
      "metrics over the runs that ran to the end (status success or failure; n counts the "
      "finite values); percentiles interpolate linearly; std is the sample standard deviation";
  return summary;
}

/// The statistics into `summary` (per_controller and paired, or the sweep and its cells), their
/// table lines into `headline`.
void AddStatistics(const Study& study, const TaskIndex& index, const SummaryIndex& summaries,
                   const std::vector<std::vector<std::string>>& cell_values, Json& summary,
                   std::string& headline) {
  const std::string table_head =
      fmt::format("  {:<14} {:>18}  {:>28}  {:>10}  {:>16}\n", "controller", "success",
                  "peak |tau| median [p5, p95]", "mean", "t all inside p50");
  if (study.sweep.empty()) {
    headline += table_head;
    const auto [per_controller, paired] = SummarizeCell(study, 0, index, summaries, headline);
    summary["per_controller"] = per_controller;
    summary["paired"] = paired;
    return;
  }
  Json sweep = Json::array();
  for (const SweepAxis& axis : study.sweep) {
    Json values = Json::array();
    for (const std::string& v : axis.values) values.push_back(CellValueJson(v));
    sweep.push_back(Json{{"key", axis.key}, {"values", values}});
  }
  summary["sweep"] = sweep;
  summary["sweep_note"] =
      "full factorial; a null value is the key absent (the scene's default); draw k is the "
      "same in every cell and for every controller";
  Json cells = Json::array();
  for (int64_t cell = 0; cell < CellCount(study); ++cell) {
    headline += fmt::format(" cell {}: {}\n", cell, DescribeCell(study, cell));
    headline += table_head;
    const auto [per_controller, paired] = SummarizeCell(study, cell, index, summaries, headline);
    Json values;
    const std::vector<std::string>& texts = cell_values[static_cast<size_t>(cell)];
    for (size_t a = 0; a < texts.size(); ++a) values[study.sweep[a].key] = CellValueJson(texts[a]);
    cells.push_back(Json{{"cell", cell},
                         {"values", values},
                         {"per_controller", per_controller},
                         {"paired", paired}});
  }
  summary["cells"] = cells;
}

/// Every file on disk before any is renamed (a full disk fails before the first rename), then
/// the manifest, naming the journal too, last.
void WriteStudyFiles(const fs::path& out,
                     const std::vector<std::pair<std::string, std::string>>& texts,
                     const fs::path& journal_path) {
  std::vector<std::unique_ptr<AtomicFile>> files;
  for (const auto& [name, text] : texts) {
    files.push_back(std::make_unique<AtomicFile>(out / name));
    files.back()->Write(text);
  }
  for (const auto& f : files) f->Sync();
  std::vector<FileDigest> digests;
  for (const auto& f : files) digests.push_back(f->Commit());
  digests.push_back(DigestFile(journal_path));
  WriteManifest(out, NewRunId(), digests);
}

/// The study's outputs from its complete journal: runs.csv, robot_samples.csv, summary.json,
/// timing.csv and the manifest; returns the text printed at the end.
Outputs WriteOutputs(const Study& study, const fs::path& out, const fs::path& journal_path) {
  const JournalContents journal = ReadJournal(journal_path);  // the index points into it
  if (!journal.problem.empty())
    throw std::runtime_error(
        fmt::format("{}:{}: {}", journal_path.string(), journal.problem_line, journal.problem));
  const TaskIndex index = IndexJournal(study, journal, journal_path);
  SummaryIndex summaries = ParseSummaries(index);
  const std::vector<std::vector<std::string>> cell_values = AllCellValues(study);
  const RunTables tables = RunsAndTiming(study, index, summaries, cell_values);
  const std::vector<std::string> robot_keys = PerRobotKeys(study);
  const std::string robots = RobotSamples(study, index, robot_keys);

  const bool swept = !study.sweep.empty();
  std::string headline =
      fmt::format("study {}: {} runs x {} controller(s){}, paired draws\n", study.name, study.runs,
                  study.controllers.size(),
                  swept ? fmt::format(" x {} cells", CellCount(study)) : std::string());
  Json summary = DescribeStudy(study);
  AddStatistics(study, index, summaries, cell_values, summary, headline);

  std::vector<std::pair<std::string, std::string>> texts;
  texts.emplace_back("runs.csv", tables.runs_csv);
  if (!robot_keys.empty()) texts.emplace_back("robot_samples.csv", robots);
  texts.emplace_back("summary.json",
                     summary.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
  texts.emplace_back("timing.csv", tables.timing_csv);
  WriteStudyFiles(out, texts, journal_path);
  headline += "  outputs: " + out.string() + "/ (runs.csv, summary.json, " +
              (robot_keys.empty() ? "" : "robot_samples.csv, ") + "timing.csv, journal.jsonl)\n";
  return Outputs{headline};
}

/// The sweep's axes and cells, one line each.
std::string DescribeSweep(const Study& study) {
  std::string text;
  for (const SweepAxis& axis : study.sweep)
    text += fmt::format("  sweep {}: {} ({} values)\n", axis.key, fmt::join(axis.values, ", "),
                        axis.values.size());
  const int64_t cells = CellCount(study);
  text += fmt::format("  {} cell(s):\n", cells);
  for (int64_t cell = 0; cell < cells; ++cell)
    text += fmt::format("    cell {}: {}\n", cell, DescribeCell(study, cell));
  return text;
}

/// --dry-run: what the study would run. Writes nothing.
void PrintDryRun(const Study& study, const BatchOptions& opt) {
  const int64_t cells = CellCount(study);
  const size_t n_controllers = study.controllers.size();
  std::string text = fmt::format(
      "study {} ({}): {} runs x {} controller(s) ({}) on {} ({} robots), master seed {}\n",
      study.name, study.source, study.runs, n_controllers, fmt::join(study.controllers, ", "),
      study.base_source, study.base_robots, study.seed);
  for (const ControllerVariant& v : study.variants)
    if (v.name != v.type || !v.set.empty())
      text += fmt::format("  controller {}: {}{}{}\n", v.name, v.type, v.set.empty() ? "" : ", ",
                          fmt::join(v.set, ", "));
  for (const StudyParameter& param : study.parameters)
    text += "  " + DescribeParameter(param) + "\n";
  if (!study.sweep.empty()) text += DescribeSweep(study);
  // what the plan compiled (CellCheck::kEachValue) and what it did not
  int64_t values = 0;
  for (const SweepAxis& axis : study.sweep) values += static_cast<int64_t>(axis.values.size());
  const int64_t scenes = study.cells_checked * static_cast<int64_t>(n_controllers);
  if (study.sweep.empty()) {
    text += fmt::format(
        "  checked: the base scene with every controller ({} scene(s) compiled), each parameter "
        "at a representative draw\n",
        scenes);
  } else {
    text += fmt::format(
        "  checked: {} of the {} swept values, in {} of the {} cells with every controller ({} "
        "scene(s) compiled, at most {}), and each parameter at a representative draw\n",
        study.values_checked, values, study.cells_checked, cells, scenes,
        PlanSceneLimit(study.base_robots, static_cast<int64_t>(n_controllers)));
    if (!study.every_cell_checked) {
      std::vector<std::string> why;
      if (study.sweep.size() > 1) why.push_back("combinations of values of different keys");
      if (study.values_checked < values)
        why.push_back(fmt::format("{} swept values beyond the first {} scenes",
                                  values - study.values_checked, scenes));
      text += fmt::format(
          "  not checked: the other {} cells ({}); `batch` compiles every cell before it runs\n",
          cells - study.cells_checked, fmt::join(why, "; "));
    }
  }
  text +=
      "  not checked: each run's draws (a draw the scene refuses is a row with status invalid)\n";
  const fs::path out =
      opt.out_dir.empty() ? fs::path("runs") / ("study-" + study.name) : fs::path(opt.out_dir);
  text += fmt::format(
      "{} cell(s) x {} run(s) x {} controller(s) = {} simulations -> {}/ (dry run: nothing run, "
      "nothing written)\n",
      cells, study.runs, n_controllers, static_cast<size_t>(cells * study.runs) * n_controllers,
      out.string());
  std::cout << text;
}

// ---------------------------------------------------------------------------------------
// rank 0: prepare the directory, coordinate, write the outputs

struct Prepared {
  fs::path out, journal_path;
  std::unique_ptr<DirectoryLock> lock;  ///< held while this process writes the directory
  std::optional<Journal> journal;
  std::set<int64_t> done;  ///< task ids already in the journal
  std::vector<TaskRecord> previous;
};

/// Every record of a journal must be one of this study's simulations: its cell one of the
/// sweep's, its controller one of the study's, its seed the run's derived seed, its samples the
/// run's draws (whatever its status), and the only record of its (cell, run, controller): a
/// record spliced from another study, with an edited index, or a second one of a simulation
/// fails. (Each line's own fields and checksum were checked when it was read.) Returns the
/// refusal, naming the journal line.
std::optional<std::string> VerifyRecords(const Study& study, const JournalContents& contents,
                                         const fs::path& journal_path) {
  const int64_t n_cells = CellCount(study);
  std::map<std::tuple<int64_t, int64_t, std::string>, int64_t> first_line;
  for (const TaskRecord& r : contents.records) {
    const std::string where = fmt::format("{}:{}: ", journal_path.string(), r.line);
    if (r.cell >= n_cells)
      return where + fmt::format("cell {}, but this study has {} cell(s): not a record of it",
                                 r.cell, n_cells);
    if (std::find(study.controllers.begin(), study.controllers.end(), r.controller) ==
        study.controllers.end())
      return where + fmt::format("controller '{}' is not one of this study's ({})", r.controller,
                                 fmt::join(study.controllers, ", "));
    const uint64_t seed = RunSeed(study, r.run);
    if (r.seed != seed)
      return where + fmt::format(
                         "run {} has seed {}, but run {} of this study has seed {} (derived from "
                         "the master seed {}): a record of another study or an edited run index",
                         r.run, r.seed, r.run, seed, study.seed);
    const auto [it, first] = first_line.emplace(std::tuple{r.cell, r.run, r.controller}, r.line);
    if (!first)
      return where + fmt::format(
                         "a second record of cell {}, run {}, controller {} (the first is line "
                         "{}): a journal holds one record of each simulation",
                         r.cell, r.run, r.controller, it->second);
    std::optional<RunDraw> draw;
    try {
      draw = DrawRun(study, r.run, r.cell);
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception&) {
      // such a run is an error record without samples
    }
    const bool drawn_as_recorded = draw ? r.values == draw->values && r.per_robot == draw->per_robot
                                        : r.values.empty() && r.per_robot.empty();
    if (!drawn_as_recorded)
      return where + fmt::format("the sampled values of run {} are not this study's draws", r.run);
  }
  return std::nullopt;
}

/// The files whose bytes differ from those the journal's study read (its header's inputs).
std::vector<std::string> ChangedInputs(const Study& study, const JournalHeader& header) {
  std::vector<std::string> changed;
  for (size_t k = 0; k < header.inputs.size(); ++k) {
    const InputDigest& then = header.inputs[k];
    // by path; by position when the study is run from elsewhere (another relative path)
    const StudyInput* now = nullptr;
    for (const StudyInput& f : study.inputs)
      if (f.path == then.path) now = &f;
    if (!now && header.inputs.size() == study.inputs.size()) now = &study.inputs[k];
    if (now && now->digest != then.digest) changed.push_back(now->path);
  }
  return changed;
}

/// Checks the output directory and opens the journal. Returns an exit status and message on
/// refusal (nothing written then).
std::optional<std::pair<int, std::string>> Prepare(const Study& study, const BatchOptions& opt,
                                                   Prepared& p) {
  p.out = opt.out_dir.empty() ? fs::path("runs") / ("study-" + study.name) : fs::path(opt.out_dir);
  p.journal_path = p.out / "journal.jsonl";
  // a second batch (or run) into the directory is refused before it reads the journal
  p.lock = std::make_unique<DirectoryLock>(p.out);
  try {
    RefuseRunDirectory(p.out, "--out");  // a run's directory is not a study's
  } catch (const OutputDirectoryError& e) {
    return std::pair{kExitBadInput, std::string(e.what())};
  }
  std::error_code ec;
  const bool exists = fs::exists(p.journal_path, ec) && fs::file_size(p.journal_path, ec) > 0;
  JournalContents contents;
  if (exists) {
    if (!opt.resume)
      return std::pair{kExitBadInput,
                       p.out.string() +
                           " already holds a study journal: pass --resume to continue it, or "
                           "choose another --out"};
    contents = ReadJournal(p.journal_path);
    if (!contents.header)
      return std::pair{kExitBadInput, p.journal_path.string() +
                                          " is not a regiontrack study journal: refusing to "
                                          "touch it"};
    if (contents.header->format != kJournalFormat)
      return std::pair{kExitBadInput,
                       fmt::format("{}:1: {}: finish the study with the regiontrack that "
                                   "started it, or start it again in another --out",
                                   p.journal_path.string(), contents.problem)};
    if (!contents.problem.empty())
      return std::pair{
          kExitBadInput,
          fmt::format("{}:{}: {}: refusing to continue a journal that is not as "
                      "regiontrack wrote it",
                      p.journal_path.string(), contents.problem_line, contents.problem)};
    if (contents.header->fingerprint != study.fingerprint) {
      const std::vector<std::string> changed = ChangedInputs(study, *contents.header);
      if (!changed.empty())
        return std::pair{
            kExitBadInput,
            fmt::format("{} was started when {} had other contents (fingerprint "
                        "{}; now {}): {} changed since, refusing to mix runs of "
                        "both",
                        p.out.string(), fmt::join(changed, ", "), contents.header->fingerprint,
                        study.fingerprint, changed.size() == 1 ? "it" : "they")};
      return std::pair{kExitBadInput,
                       fmt::format("{} was started from a different study ({}, fingerprint {}; "
                                   "this study's is {}): refusing to mix their runs",
                                   p.out.string(), contents.header->study,
                                   contents.header->fingerprint, study.fingerprint)};
    }
  }
  fs::create_directories(p.out, ec);
  if (ec) throw std::runtime_error("cannot create the output directory " + p.out.string());
  if (exists) {
    p.journal.emplace(Journal::Continue(p.journal_path, contents.valid_bytes));
  } else {
    JournalHeader header;
    header.fingerprint = study.fingerprint;
    header.study = study.source;
    header.version = REGIONTRACK_VERSION;
    for (const StudyInput& f : study.inputs) header.inputs.push_back(InputDigest{f.path, f.digest});
    p.journal.emplace(Journal::Create(p.journal_path, header));
  }
  const size_t n_controllers = study.controllers.size();
  const int64_t n_cells = CellCount(study);
  if (std::optional<std::string> bad = VerifyRecords(study, contents, p.journal_path))
    return std::pair{kExitBadInput, *bad};
  for (const TaskRecord& r : contents.records) {
    const auto it = std::find(study.controllers.begin(), study.controllers.end(), r.controller);
    if (r.run >= study.runs || r.cell >= n_cells || it == study.controllers.end())
      continue;  // a run beyond a lower --runs: kept in the journal, not in the outputs
    const int64_t task =
        TaskId(study, r.cell, r.run, static_cast<size_t>(it - study.controllers.begin()));
    if (p.done.insert(task).second) p.previous.push_back(r);
  }
  if (exists && contents.header->version != REGIONTRACK_VERSION)
    std::cerr << fmt::format(
        "warning: {} was started by regiontrack {}, this is {}: runs of both versions will be "
        "mixed\n",
        p.out.string(), contents.header->version, REGIONTRACK_VERSION);
  if (!opt.quiet && exists) {
    std::cout << fmt::format("resuming {}: {} of {} simulations are in the journal", p.out.string(),
                             p.done.size(),
                             static_cast<size_t>(study.runs * n_cells) * n_controllers);
    if (contents.truncated_tail) std::cout << " (cut off an unfinished last line)";
    std::cout << "\n";
  }
  return std::nullopt;
}

std::function<std::string(int64_t)> TaskWork(const Study& study, int rank) {
  return [&study, rank](int64_t task) {
    const TaskKey key = DecodeTask(study, task);
    TaskRecord r = ComputeTask(study, key.cell, key.run, study.controllers[key.controller]);
    r.rank = rank;
    return RecordLine(r);
  };
}

int RunRoot(const Study& study, const BatchOptions& opt, int jobs, Cluster& cluster) {
  Prepared p;
  std::optional<std::pair<int, std::string>> refusal;
  try {
    refusal = Prepare(study, opt, p);
  } catch (const OutputLockedError& e) {
    refusal = std::pair{kExitBadInput, std::string(e.what())};
  } catch (const std::exception& e) {
    refusal = std::pair{kExitError, std::string(e.what())};
  }
  std::string status =
      refusal ? "exit " + std::to_string(refusal->first) : "ok " + study.fingerprint;
  cluster.Broadcast(status);
  if (refusal) {
    std::cerr << "error: " << refusal->second << "\n";
    return refusal->first;
  }

  const size_t n_controllers = study.controllers.size();
  const size_t total = static_cast<size_t>(study.runs * CellCount(study)) * n_controllers;
  // the tasks still to run, handed out in order without a per-task allocation (a study of
  // 1e9 runs allocates nothing per run before it runs)
  TaskCursor queue(static_cast<int64_t>(total), p.done);
  if (!opt.quiet) {
    std::cout << fmt::format("study {} ({}): {} runs x {} ({}) on {} ({} robots), master seed {}\n",
                             study.name, study.source, study.runs, n_controllers,
                             fmt::join(study.controllers, ", "), study.base_source,
                             study.base_robots, study.seed);
    for (const StudyParameter& param : study.parameters)
      std::cout << "  " << DescribeParameter(param) << "\n";
    if (!study.sweep.empty()) std::cout << DescribeSweep(study);
    std::cout << fmt::format("  {} simulations to run on {} process(es) x {} thread(s) -> {}/\n",
                             queue.size(), cluster.size(), jobs, p.out.string());
    std::cout.flush();
  }

  Progress progress(study, total, !opt.quiet);
  for (const TaskRecord& r : p.previous) progress.Add(r, true);
  // results that arrived together are written and fsynced together (one fsync per batch
  // rather than per line: rank 0 of a large job on a network file system)
  std::string unsaved;
  auto record = [&](const std::string& line) {
    unsaved += line;
    if (const std::optional<TaskRecord> r = ParseRecordLine(line)) progress.Add(*r, false);
  };

  const auto start = Clock::now();
  {
    TaskQueue pool(jobs, TaskWork(study, cluster.rank()));
    size_t outstanding = queue.size();
    int active_workers = cluster.size() - 1;
    const auto idle_wait = std::chrono::milliseconds(cluster.size() > 1 ? 2 : 250);
    while (outstanding > 0 || active_workers > 0) {
      while (pool.in_flight() < jobs && !queue.empty()) {
        pool.Submit(queue.Next());
      }
      bool busy = false;
      while (std::optional<Cluster::Message> m = cluster.Poll()) {
        busy = true;
        if (m->is_request) {
          std::vector<int64_t> tasks;
          while (static_cast<int>(tasks.size()) < m->count && !queue.empty()) {
            tasks.push_back(queue.Next());
          }
          cluster.SendTasks(m->source, tasks);
          if (tasks.empty()) --active_workers;
        } else {
          record(m->line);
          --outstanding;
        }
      }
      for (std::optional<std::string> line =
               pool.Wait(busy ? std::chrono::milliseconds(0) : idle_wait);
           line; line = pool.Wait(std::chrono::milliseconds(0))) {
        record(*line);
        --outstanding;
      }
      if (!unsaved.empty()) {
        p.journal->Append(unsaved);
        unsaved.clear();
      }
      progress.Show();
    }
  }
  progress.Clear();
  const double wall = Seconds(Clock::now() - start);
  const size_t session = progress.session();

  const Outputs outputs = WriteOutputs(study, p.out, p.journal_path);
  if (!opt.quiet) {
    if (session > 0) {
      const double rate = static_cast<double>(session) / wall;
      std::cout << fmt::format(
          "ran {} simulations in {:.1f} s wall on {} process(es) x {} thread(s): {:.3g} "
          "simulations/s, {:.3g} runs/s (a run = {} controller(s) on one draw)\n",
          session, wall, cluster.size(), jobs, rate, rate / static_cast<double>(n_controllers),
          n_controllers);
    }
    std::cout << outputs.headline;
  }
  return kExitOk;
}

int RunWorker(const Study& study, int jobs, Cluster& cluster) {
  std::string status;
  cluster.Broadcast(status);
  if (status.rfind("exit ", 0) == 0) return std::stoi(status.substr(5));
  if (status != "ok " + study.fingerprint) {
    std::cerr << fmt::format(
        "error: rank {} read a different study from {} than rank 0 (fingerprint {} vs {}); "
        "every rank must see the same study and base scene files\n",
        cluster.rank(), study.source, study.fingerprint, status.substr(3));
    cluster.Abort(kExitBadInput);
  }
  TaskQueue pool(jobs, TaskWork(study, cluster.rank()));
  bool exhausted = false;
  while (!exhausted || pool.in_flight() > 0) {
    if (!exhausted && pool.in_flight() < jobs) {
      const std::vector<int64_t> tasks = cluster.RequestTasks(jobs - pool.in_flight());
      if (tasks.empty()) exhausted = true;
      for (int64_t t : tasks) pool.Submit(t);
      continue;
    }
    if (std::optional<std::string> line = pool.Wait(std::chrono::milliseconds(1000)))
      cluster.SendResult(*line);
  }
  return kExitOk;
}

int RunBatch(const BatchOptions& options) {
  const bool talk = LauncherRank() == 0;
  Study study;
  try {
    // a dry run compiles each swept value once, a study every cell (with a progress line)
    ProgressLine line(talk && !options.quiet, 0.5);
    StudyLoadOptions load;
    load.cells = options.dry_run ? CellCheck::kEachValue : CellCheck::kEveryCell;
    load.progress = [&line](int64_t done, int64_t total) {
      if (line.Due())
        line.Show(fmt::format("checking the study: {}/{} cell scenes compiled", done, total));
    };
    study = LoadStudyFile(options.study_path, load);
  } catch (const SceneError& e) {
    if (talk) std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (options.runs) {
    if (*options.runs < 1) {
      if (talk) std::cerr << "error: --runs must be >= 1\n";
      return kExitBadInput;
    }
    study.runs = *options.runs;
  }
  if (options.dry_run) {
    if (talk) PrintDryRun(study, options);
    return kExitOk;
  }

  std::unique_ptr<Cluster> cluster;
  try {
    cluster = StartCluster();
  } catch (const ModuleError& e) {  // regiontrack_mpi.so is missing: an installation problem
    if (talk) std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const EnvironmentError& e) {  // the launcher's rank variables
    if (talk) std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    if (talk) std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  }
  int jobs = options.jobs;
  if (jobs <= 0) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    jobs = std::max(1, cores / std::max(1, cluster->local_size()));
  }
  try {
    if (cluster->rank() == 0) return RunRoot(study, options, jobs, *cluster);
    return RunWorker(study, jobs, *cluster);
  } catch (const std::exception& e) {
    std::cerr << "error: " << ExceptionText(e) << "\n";
    if (cluster->size() > 1) cluster->Abort(kExitError);
    return kExitError;
  }
}

}  // namespace

std::string ExceptionText(const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e))
    return std::string("out of memory (") + e.what() + ")";
  if (dynamic_cast<const std::length_error*>(&e))
    return std::string("a size beyond this machine's limits (std::length_error: ") + e.what() + ")";
  return e.what();
}

int RunBatchCommand(const BatchOptions& options) {
  // the last resort: whatever escapes (an allocation failure while loading, sweeping,
  // compiling the cells or running) is a message and status 1, never an abort
  try {
    return RunBatch(options);
  } catch (const EnvironmentError& e) {  // a bad REGIONTRACK_* value is the user's input
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << ExceptionText(e) << "\n";
  } catch (...) {
    std::cerr << "error: an unknown exception\n";
  }
  return kExitError;
}

}  // namespace rt

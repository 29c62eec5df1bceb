#include "scenes/study_sampler.h"

#include <algorithm>
#include <cmath>

#include "scenes/scene_loader.h"
#include "scenes/yaml_reader.h"

namespace rt {
namespace {

std::string Num(double value) { return yaml::FormatNumber(value); }

std::string ListText(const std::vector<double>& values) {
  std::string text = "[";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) text += ", ";
    text += Num(values[i]);
  }
  return text + "]";
}

/// Draws `n` values of a parameter (per entry, or one shared draw), times `base` if relative.
std::vector<double> DrawEntries(const StudyParameter& p, SplitMix64& rng,
                                const std::vector<double>& base, size_t n) {
  std::vector<double> out(n);
  const double shared = p.per_entry ? 0.0 : DrawNumber(p.distribution, rng);
  for (size_t k = 0; k < n; ++k) {
    const double draw = p.per_entry ? DrawNumber(p.distribution, rng) : shared;
    out[k] = p.relative ? draw * base[k] : draw;
  }
  return out;
}

}  // namespace

uint64_t RunSeed(const Study& study, int64_t run) {
  return DeriveSeed(study.seed, static_cast<uint64_t>(run));
}

size_t DrawChoice(const Distribution& d, SplitMix64& rng) {
  const double u = rng.Uniform();
  double cumulative = 0.0;
  for (size_t i = 0; i + 1 < d.weights.size(); ++i) {
    cumulative += d.weights[i];
    if (u < cumulative) return i;
  }
  // the last value with a non-zero weight takes the rounding remainder
  size_t last = d.weights.size() - 1;
  while (last > 0 && d.weights[last] == 0.0) --last;
  return last;
}

double DrawNumber(const Distribution& d, SplitMix64& rng) {
  switch (d.kind) {
    case DistributionKind::kUniform:
      return rng.Uniform(d.lo, d.hi);
    case DistributionKind::kNormal:
      return d.mean + d.std * rng.Normal();
    case DistributionKind::kLogNormal:
      return std::exp(d.mu + d.sigma * rng.Normal());
    case DistributionKind::kTruncatedNormal: {
      // rejection; the loader guarantees that [lo, hi] holds >= 0.1% of the probability
      for (int attempt = 0; attempt < 1'000'000; ++attempt) {
        const double x = d.mean + d.std * rng.Normal();
        if (x >= d.lo && x <= d.hi) return x;
      }
      return std::clamp(d.mean, d.lo, d.hi);
    }
    case DistributionKind::kChoice:
      return d.numbers.at(DrawChoice(d, rng));
  }
  return 0.0;
}

RunDraw DrawRun(const Study& study, int64_t run, int64_t cell) {
  RunDraw draw;
  draw.run = run;
  draw.cell = cell;
  draw.seed = RunSeed(study, run);
  draw.overrides = study.set;
  draw.overrides.push_back("seed=" + std::to_string(draw.seed));
  for (const std::string& o : CellOverrides(study, cell)) draw.overrides.push_back(o);
  size_t columns = 0;
  for (const StudyParameter& p : study.parameters) columns += p.columns.size();
  draw.values.assign(columns, "");

  // values that do not depend on the robots, in study order
  bool per_robot = false;
  size_t column = 0;
  for (const StudyParameter& p : study.parameters) {
    const size_t first = column;
    column += p.columns.size();
    if (p.shape == ParameterShape::kPerRobot) {
      per_robot = true;
      continue;
    }
    SplitMix64 rng(DeriveSeed(draw.seed, p.stream));
    const Distribution& d = p.distribution;
    std::string text;
    if (d.kind == DistributionKind::kChoice && !p.relative) {
      text = d.choices[DrawChoice(d, rng)];
      draw.values[first] = text;
    } else if (p.shape == ParameterShape::kScalar) {
      text = Num(DrawEntries(p, rng, p.base, 1).front());
      draw.values[first] = text;
    } else {
      const std::vector<double> values = DrawEntries(p, rng, p.base, p.columns.size());
      for (size_t k = 0; k < values.size(); ++k) draw.values[first + k] = Num(values[k]);
      text = ListText(values);
    }
    draw.overrides.push_back(p.key + "=" + text);
  }
  if (!per_robot) return draw;

  // per-robot values: the run's scene without them gives the robot count and base values
  Scene scene;
  try {
    scene = LoadSceneString(study.base_yaml, study.base_source, draw.overrides);
  } catch (const SceneError& e) {
    draw.error = e.what();
    return draw;
  }
  const size_t n = scene.robots.size();
  column = 0;
  for (const StudyParameter& p : study.parameters) {
    const size_t first = column;
    column += p.columns.size();
    if (p.shape != ParameterShape::kPerRobot) continue;
    std::vector<double> base(n);
    for (size_t i = 0; i < n; ++i)
      base[i] = p.key == "robots.mass" ? scene.robots[i].mass : scene.robots[i].damping;
    SplitMix64 rng(DeriveSeed(draw.seed, p.stream));
    const std::vector<double> values = DrawEntries(p, rng, base, n);
    double sum = 0.0;
    for (double v : values) sum += v;
    draw.values[first] = Num(sum / static_cast<double>(n));
    draw.values[first + 1] = Num(*std::min_element(values.begin(), values.end()));
    draw.values[first + 2] = Num(*std::max_element(values.begin(), values.end()));
    draw.overrides.push_back(p.key + "=" + ListText(values));
    draw.per_robot.push_back(values);
  }
  return draw;
}

Scene CompileRunScene(const Study& study, const RunDraw& draw, const std::string& controller) {
  std::vector<std::string> overrides = draw.overrides;
  if (const ControllerVariant* variant = FindVariant(study, controller)) {
    overrides.insert(overrides.end(), variant->set.begin(), variant->set.end());
    overrides.push_back("controller.type=" + variant->type);
  } else {
    overrides.push_back("controller.type=" + controller);
  }
  return LoadSceneString(study.base_yaml, study.base_source, overrides);
}

std::vector<std::string> SampleColumns(const Study& study) {
  std::vector<std::string> columns;
  for (const StudyParameter& p : study.parameters)
    columns.insert(columns.end(), p.columns.begin(), p.columns.end());
  return columns;
}

std::vector<std::string> PerRobotKeys(const Study& study) {
  std::vector<std::string> keys;
  for (const StudyParameter& p : study.parameters)
    if (p.shape == ParameterShape::kPerRobot) keys.push_back(p.key);
  return keys;
}

}  // namespace rt

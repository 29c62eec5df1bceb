// Tests for scenes/study_loader: the schema (defaults, every distribution, shapes and columns),
// the inline base scene, the fingerprint, one test per validation rule (each checking the
// error's line, column and key path), and the shipped studies.
#include "scenes/study_loader.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "scenes/scene_loader.h"

namespace rt {
namespace {

namespace fs = std::filesystem;

const std::string kScenes = std::string(REGIONTRACK_SOURCE_DIR) + "/scenes";

/// Lines 1-2 of most test studies: the smoke scene as base (line 1), runs (line 2).
std::string Head() { return "base: " + kScenes + "/smoke.yaml\nruns: 4\n"; }

Study Load(const std::string& yaml) { return LoadStudyString(yaml, "study.yaml", kScenes); }

SceneError LoadError(const std::string& yaml) {
  try {
    Load(yaml);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError for:\n" << yaml;
  return SceneError("", 0, 0, "", "");
}

void ExpectErrorAt(const SceneError& e, int line, int column, const std::string& key_path,
                   const std::string& rule_part, const std::string& file = "study.yaml") {
  EXPECT_EQ(e.file, file) << e.what();
  EXPECT_EQ(e.line, line) << e.what();
  EXPECT_EQ(e.column, column) << e.what();
  EXPECT_EQ(e.key_path, key_path) << e.what();
  EXPECT_NE(e.rule.find(rule_part), std::string::npos)
      << "rule '" << e.rule << "' does not mention '" << rule_part << "'";
}

TEST(StudyLoader, DefaultsOfAMinimalStudy) {
  const Study s = Load(Head());
  EXPECT_EQ(s.name, "study");  // the source name's stem
  EXPECT_EQ(s.runs, 4);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.controllers, (std::vector<std::string>{"proposed", "conventional"}));
  EXPECT_TRUE(s.parameters.empty());
  EXPECT_TRUE(s.set.empty());
  EXPECT_EQ(s.base_robots, 3);
  EXPECT_EQ(s.base_source, kScenes + "/smoke.yaml");
  EXPECT_EQ(s.fingerprint.size(), 16u);
}

TEST(StudyLoader, ARelativeBaseIsRelativeToTheStudyFile) {
  const Study s = LoadStudyString("base: ../smoke.yaml\nruns: 1\n", "x.yaml", kScenes + "/studies");
  EXPECT_EQ(s.base_source, kScenes + "/smoke.yaml");
}

TEST(StudyLoader, EveryDistributionAndShape) {
  const Study s = Load(Head() + R"(seed: 9
controllers: [conventional]
set:
  duration: 0.5
  disturbance.type: sinusoid
parameters:
  disturbance.bound: {uniform: [0.1, 0.5]}
  disturbance.frequencies_hz: {normal: {mean: 0.5, std: 0.1}}
  controller.k_g: {log_normal: {mu: 1.0, sigma: 0.2}}
  controller.k_s: {truncated_normal: {mean: 10, std: 2, min: 5}}
  robots.mass: {scale_uniform: [0.5, 1.5]}
  robots.damping: {choice: {values: [0.5, 1.0], weights: [1, 3]}, per_entry: false}
  region.rows.0.semi_axes: {scale_uniform: [0.9, 1.1], per_entry: false}
  disturbance.direction: {choice: [random, [1, 0]]}
)");
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.controllers, std::vector<std::string>{"conventional"});
  EXPECT_EQ(s.set, (std::vector<std::string>{"duration=0.5", "disturbance.type=sinusoid"}));
  ASSERT_EQ(s.parameters.size(), 8u);
  const auto& p = s.parameters;
  EXPECT_EQ(p[0].distribution.kind, DistributionKind::kUniform);
  EXPECT_EQ(p[0].shape, ParameterShape::kScalar);
  EXPECT_EQ(p[0].columns, std::vector<std::string>{"disturbance.bound"});
  // frequencies_hz is a list (smoke: [0.5]): one draw per entry
  EXPECT_EQ(p[1].distribution.kind, DistributionKind::kNormal);
  EXPECT_EQ(p[1].shape, ParameterShape::kList);
  EXPECT_EQ(p[1].columns, std::vector<std::string>{"disturbance.frequencies_hz.0"});
  EXPECT_EQ(p[2].distribution.kind, DistributionKind::kLogNormal);
  EXPECT_DOUBLE_EQ(p[2].distribution.mu, 1.0);
  EXPECT_EQ(p[3].distribution.kind, DistributionKind::kTruncatedNormal);
  EXPECT_EQ(p[3].distribution.lo, 5.0);
  EXPECT_EQ(p[3].distribution.hi, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(p[4].relative);
  EXPECT_EQ(p[4].shape, ParameterShape::kPerRobot);
  EXPECT_EQ(p[4].columns,
            (std::vector<std::string>{"robots.mass.mean", "robots.mass.min", "robots.mass.max"}));
  EXPECT_EQ(p[5].distribution.kind, DistributionKind::kChoice);
  EXPECT_FALSE(p[5].per_entry);
  EXPECT_EQ(p[5].distribution.numbers, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(p[5].distribution.weights, (std::vector<double>{0.25, 0.75}));
  // a relative draw on a vector keeps the base's entries
  EXPECT_EQ(p[6].shape, ParameterShape::kList);
  EXPECT_EQ(p[6].base, (std::vector<double>{2.0, 1.5}));
  // a choice of arbitrary values replaces the whole value: one column of YAML text
  EXPECT_EQ(p[7].shape, ParameterShape::kScalar);
  EXPECT_EQ(p[7].distribution.choices, (std::vector<std::string>{"random", "[1, 0]"}));
  EXPECT_TRUE(p[7].distribution.numbers.empty());
}

TEST(StudyLoader, ARelativeScalarTakesItsBaseFromTheScene) {
  const Study s = Load(Head() +
                       "parameters:\n  controller.k_g: {scale_uniform: [0.5, 2]}\n"
                       "  controller.k_beta: {scale_uniform: [0.5, 2]}\n");
  EXPECT_EQ(s.parameters[0].base, std::vector<double>{8.0});  // smoke.yaml
  EXPECT_EQ(s.parameters[1].base, std::vector<double>{0.1});  // the default, resolved
}

TEST(StudyLoader, FingerprintCoversWhatDecidesARunButNotTheRunCount) {
  const std::string params = "parameters:\n  disturbance.bound: {uniform: [0, 1]}\n";
  const Study a = Load(Head() + params);
  const Study more_runs = Load("base: " + kScenes + "/smoke.yaml\nruns: 400\n" + params);
  const Study other_seed = Load(Head() + "seed: 2\n" + params);
  const Study other_range = Load(Head() + "parameters:\n  disturbance.bound: {uniform: [0, 2]}\n");
  EXPECT_EQ(a.fingerprint, more_runs.fingerprint);
  EXPECT_NE(a.fingerprint, other_seed.fingerprint);
  EXPECT_NE(a.fingerprint, other_range.fingerprint);
}

TEST(StudyLoader, AnInlineBaseKeepsTheStudyFileLocations) {
  const std::string yaml = R"(runs: 2
base:
  name: inline
  dim: 2
  duration: 0.2
  robots:
    layout: {type: grid, counts: [2, 1], spacing: 1.0}
  region:
    rows: [{shape: ellipse, semi_axes: [2, 1]}]
seed: 3
)";
  const Study s = Load(yaml);
  EXPECT_EQ(s.base_robots, 2);
  EXPECT_EQ(s.base_source, "study.yaml");
  const Scene scene = LoadSceneString(s.base_yaml, s.base_source);
  EXPECT_EQ(scene.name, "inline");

  std::string bad = yaml;
  bad.replace(bad.find("spacing: 1.0"), 12, "spacing: -1");
  ExpectErrorAt(LoadError(bad), 7, 51, "base.robots.layout.spacing", "must be > 0");
}

// --- validation: one test per rule -------------------------------------------------------

TEST(StudyLoaderErrors, UnknownTopLevelKey) {
  ExpectErrorAt(LoadError(Head() + "sed: 3\n"), 3, 1, "sed", "unknown key (did you mean seed?)");
}

TEST(StudyLoaderErrors, RunsIsRequiredAndPositive) {
  ExpectErrorAt(LoadError("base: " + kScenes + "/smoke.yaml\n"), 1, 1, "runs",
                "required key is missing");
  ExpectErrorAt(LoadError("base: " + kScenes + "/smoke.yaml\nruns: 0\n"), 2, 7, "runs",
                "must be an integer in [1, 1000000000]");
}

TEST(StudyLoaderErrors, BaseMustOpen) {
  ExpectErrorAt(LoadError("base: nosuch.yaml\nruns: 1\n"), 1, 7, "base",
                "cannot open the base scene");
}

TEST(StudyLoaderErrors, AnErrorInTheBaseSceneNamesTheSceneFile) {
  const fs::path dir = fs::temp_directory_path() / ("study_loader_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "bad.yaml") << "name: b\ndim: 2\nduration: -1\n";
  try {
    LoadStudyString("base: bad.yaml\nruns: 1\n", "study.yaml", dir.string());
    ADD_FAILURE() << "expected an error";
  } catch (const SceneError& e) {
    ExpectErrorAt(e, 3, 11, "duration", "must be > 0", (dir / "bad.yaml").string());
  }
  fs::remove_all(dir);
}

TEST(StudyLoaderErrors, ControllersAreKnownAndDistinct) {
  ExpectErrorAt(LoadError(Head() + "controllers: [proposed, proposd]\n"), 3, 25, "controllers.1",
                "did you mean proposed?");
  ExpectErrorAt(LoadError(Head() + "controllers: [proposed, proposed]\n"), 3, 25, "controllers.1",
                "listed twice");
}

TEST(StudyLoaderErrors, SetKeysAreCheckedAgainstTheScene) {
  ExpectErrorAt(LoadError(Head() + "set:\n  controller.kg: 2\n"), 4, 18, "set.controller.kg",
                "unknown key (did you mean k_g?)");
  ExpectErrorAt(LoadError(Head() + "set:\n  seed: 2\n"), 4, 3, "set.seed",
                "derived from the study's seed");
}

TEST(StudyLoaderErrors, ParameterKeysAreCheckedAgainstTheScene) {
  ExpectErrorAt(LoadError(Head() + "parameters:\n  controller.kg: {uniform: [1, 2]}\n"), 4, 3,
                "parameters.controller.kg", "unknown key (did you mean k_g?)");
  ExpectErrorAt(LoadError(Head() + "parameters:\n  controller.type: {choice: [proposed]}\n"), 4, 3,
                "parameters.controller.type", "`controllers` list");
}

TEST(StudyLoaderErrors, ANumericDrawOnAnIntegerKey) {
  ExpectErrorAt(LoadError(Head() + "parameters:\n  output.record_every: {uniform: [1, 3]}\n"), 4, 3,
                "parameters.output.record_every", "expected an integer");
}

TEST(StudyLoaderErrors, OverlappingKeys) {
  ExpectErrorAt(LoadError(Head() + "set:\n  disturbance: {type: none}\nparameters:\n"
                                   "  disturbance.bound: {uniform: [0, 1]}\n"),
                6, 3, "parameters.disturbance.bound", "overlaps with set.disturbance");
  ExpectErrorAt(LoadError(Head() + "parameters:\n  disturbance: {choice: [{type: none}]}\n"
                                   "  disturbance.bound: {uniform: [0, 1]}\n"),
                5, 3, "parameters.disturbance.bound", "overlaps with disturbance");
}

TEST(StudyLoaderErrors, AParameterNeedsADistribution) {
  ExpectErrorAt(LoadError(Head() + "parameters:\n  disturbance.bound: 0.3\n"), 4, 22,
                "parameters.disturbance.bound", "a fixed value goes in `set`");
  ExpectErrorAt(LoadError(Head() + "parameters:\n  disturbance.bound: {unifrm: [0, 1]}\n"), 4, 23,
                "parameters.disturbance.bound.unifrm", "did you mean uniform?");
  ExpectErrorAt(
      LoadError(Head() + "parameters:\n  disturbance.bound: {uniform: [0, 1], normal: {}}\n"), 4,
      40, "parameters.disturbance.bound.normal", "exactly one distribution");
}

TEST(StudyLoaderErrors, DistributionRules) {
  const std::string p = "parameters:\n  disturbance.bound: ";
  ExpectErrorAt(LoadError(Head() + p + "{uniform: [2, 1]}\n"), 4, 32,
                "parameters.disturbance.bound.uniform", "needs lo <= hi");
  ExpectErrorAt(LoadError(Head() + p + "{uniform: [1]}\n"), 4, 32,
                "parameters.disturbance.bound.uniform", "expected [lo, hi]");
  ExpectErrorAt(LoadError(Head() + p + "{normal: {mean: 1, std: -1}}\n"), 4, 46,
                "parameters.disturbance.bound.normal.std", "must be >= 0");
  ExpectErrorAt(LoadError(Head() + p + "{log_normal: {mu: 0}}\n"), 4, 35,
                "parameters.disturbance.bound.log_normal.sigma", "required key is missing");
  ExpectErrorAt(LoadError(Head() + p + "{truncated_normal: {mean: 0, std: 1}}\n"), 4, 41,
                "parameters.disturbance.bound.truncated_normal", "needs min, max or both");
  ExpectErrorAt(LoadError(Head() + p + "{truncated_normal: {mean: 9, std: 1, min: 0, max: 1}}\n"),
                4, 41, "parameters.disturbance.bound.truncated_normal", "holds only");
  ExpectErrorAt(LoadError(Head() + p + "{choice: []}\n"), 4, 31,
                "parameters.disturbance.bound.choice", "needs at least 1 entry");
  ExpectErrorAt(LoadError(Head() + p + "{choice: {values: [1, 2], weights: [1]}}\n"), 4, 57,
                "parameters.disturbance.bound.choice.weights", "has 1 entries");
  ExpectErrorAt(LoadError(Head() + p + "{choice: {values: [1, 2], weights: [0, 0]}}\n"), 4, 57,
                "parameters.disturbance.bound.choice.weights", "must not all be zero");
  ExpectErrorAt(LoadError(Head() + p + "{scale_choice: [a, 2]}\n"), 4, 37,
                "parameters.disturbance.bound.scale_choice", "must be a number");
}

TEST(StudyLoaderErrors, ShapeRules) {
  ExpectErrorAt(LoadError(Head() + "parameters:\n  robots.mass: {choice: [1, [2]]}\n"), 4, 16,
                "parameters.robots.mass", "every choice must be a number");
  ExpectErrorAt(
      LoadError(Head() + "parameters:\n  disturbance.bound: {uniform: [0, 1], per_entry: false}\n"),
      4, 22, "parameters.disturbance.bound", "per_entry applies to");
  ExpectErrorAt(
      LoadError(Head() + "parameters:\n  robots.layout.jitter: {scale_uniform: [0, 1]}\n"), 4, 25,
      "parameters.robots.layout.jitter", "has no number");
}

TEST(StudyLoader, ShippedStudiesLoad) {
  const Study d = LoadStudyFile(kScenes + "/studies/disturbance2d.yaml");
  EXPECT_EQ(d.name, "disturbance2d");
  EXPECT_EQ(d.base_robots, 49);
  EXPECT_LE(d.runs, 200);
  const Study m = LoadStudyFile(kScenes + "/studies/mass3d.yaml");
  EXPECT_EQ(m.name, "mass3d");
  EXPECT_LE(m.runs, 100);
}

// --- hardening: hostile input ------------------------------------------------------------------

TEST(StudyHardening, NamesArePlainFileNames) {
  ExpectErrorAt(LoadError(Head() + "name: ../../escaped\n"), 3, 7, "name", "plain file name");
  ExpectErrorAt(LoadError(Head() + "name: \"a\\nb\"\n"), 3, 7, "name", "control characters");
  ExpectErrorAt(LoadError(Head() + "name: ..\n"), 3, 7, "name", "not '..'");
  EXPECT_EQ(Load(Head() + "name: mass-sweep_2\n").name, "mass-sweep_2");
}

TEST(StudyHardening, RunCountsAreBoundedByMemoryAndOverflow) {
  // allowed by the integer range, refused by the estimate of the results it keeps
  const SceneError e = LoadError("base: " + kScenes + "/smoke.yaml\nruns: 1000000000\n");
  ExpectErrorAt(e, 2, 7, "runs", "GB of results");
  EXPECT_NE(e.rule.find("lower runs"), std::string::npos) << e.rule;
  // the same check for a run count from the command line, overflow included
  const Study study = Load(Head());
  EXPECT_EQ(StudySizeProblem(study, 4), "");
  EXPECT_NE(StudySizeProblem(study, std::numeric_limits<int64_t>::max()).find("overflows"),
            std::string::npos);
  EXPECT_NE(StudySizeProblem(study, 0), "");
}

TEST(StudyHardening, AnEmptyBaseSceneIsNamed) {
  // base: /dev/null plus a set: the error names the base file
  const SceneError e = LoadError("base: /dev/null\nruns: 2\nset: {duration: 2}\n");
  EXPECT_EQ(e.file, "/dev/null") << e.what();
  EXPECT_EQ(std::string(e.what()).rfind("/dev/null", 0), 0u) << e.what();
  const SceneError bare = LoadError("base: /dev/null\nruns: 2\n");
  EXPECT_EQ(bare.file, "/dev/null") << bare.what();
  EXPECT_NE(bare.rule.find("empty"), std::string::npos) << bare.what();
}

// ---------------------------------------------------------------------------------------
// sweeps and controller variants

using Strings = std::vector<std::string>;

TEST(StudyLoaderSweep, CellsAreFullFactorialWithTheLastAxisFastest) {
  const Study s =
      Load(Head() + "sweep:\n  controller.k_g: [2.0, 8.0]\n  inside_tolerance: [0.1, 0.2, null]\n");
  ASSERT_EQ(s.sweep.size(), 2u);
  EXPECT_EQ(s.sweep[0].key, "controller.k_g");
  EXPECT_EQ(s.sweep[0].values, (Strings{"2.0", "8.0"}));
  EXPECT_EQ(s.sweep[1].values, (Strings{"0.1", "0.2", "null"}));
  EXPECT_EQ(CellCount(s), 6);
  EXPECT_EQ(CellValues(s, 0), (Strings{"2.0", "0.1"}));
  EXPECT_EQ(CellValues(s, 1), (Strings{"2.0", "0.2"}));
  EXPECT_EQ(CellValues(s, 3), (Strings{"8.0", "0.1"}));
  EXPECT_EQ(CellValues(s, 5), (Strings{"8.0", "null"}));
  EXPECT_EQ(CellOverrides(s, 3), (Strings{"controller.k_g=8.0", "inside_tolerance=0.1"}));
  EXPECT_EQ(CellOverrides(s, 5), (Strings{"controller.k_g=8.0"}));  // null: the key absent
  const Study none = Load(Head());
  EXPECT_TRUE(none.sweep.empty());
  EXPECT_EQ(CellCount(none), 1);
  EXPECT_TRUE(CellOverrides(none, 0).empty());
}

TEST(StudyLoaderSweep, AnyYamlValueCanBeSwept) {
  const Study s = Load(Head() +
                       "sweep:\n  disturbance.frequencies_hz: [[0.1, 0.2], [1.0]]\n"
                       "  disturbance.type: [sinusoid, constant]\n");
  EXPECT_EQ(CellCount(s), 4);
  EXPECT_EQ(CellOverrides(s, 1),
            (Strings{"disturbance.frequencies_hz=[0.1, 0.2]", "disturbance.type=constant"}));
}

TEST(StudyLoaderSweep, ControllerVariantsAndTheOldForm) {
  const Study s = Load(Head() +
                       "controllers: [proposed, {name: proposed-ks2, controller: proposed, set: "
                       "{controller.k_s: 2.0}}, conventional]\n");
  EXPECT_EQ(s.controllers, (Strings{"proposed", "proposed-ks2", "conventional"}));
  ASSERT_EQ(s.variants.size(), 3u);
  EXPECT_EQ(s.variants[0].type, "proposed");
  EXPECT_TRUE(s.variants[0].set.empty());
  EXPECT_EQ(s.variants[1].name, "proposed-ks2");
  EXPECT_EQ(s.variants[1].type, "proposed");
  EXPECT_EQ(s.variants[1].set, (Strings{"controller.k_s=2.0"}));
  ASSERT_NE(FindVariant(s, "conventional"), nullptr);
  EXPECT_EQ(FindVariant(s, "conventional")->type, "conventional");
  EXPECT_EQ(FindVariant(s, "nope"), nullptr);
  // the default, the list of names and the same names as maps are one study
  const Study plain = Load(Head() + "controllers: [proposed, conventional]\n");
  EXPECT_EQ(plain.variants.size(), 2u);
  EXPECT_EQ(plain.fingerprint, Load(Head()).fingerprint);
  EXPECT_EQ(
      plain.fingerprint,
      Load(Head() +
           "controllers: [{name: proposed}, {name: conventional, controller: conventional}]\n")
          .fingerprint);
  EXPECT_NE(s.fingerprint, plain.fingerprint);
}

TEST(StudyLoaderSweep, FingerprintCoversTheSweep) {
  const std::string a = Load(Head() + "sweep:\n  controller.k_g: [2.0, 8.0]\n").fingerprint;
  EXPECT_NE(a, Load(Head() + "sweep:\n  controller.k_g: [2.0, 4.0]\n").fingerprint);
  EXPECT_NE(a, Load(Head()).fingerprint);
  EXPECT_EQ(a, Load(Head() + "sweep:\n  controller.k_g: [2.0, 8.0]\n").fingerprint);
}

TEST(StudyLoaderSweepErrors, AnUnknownKeyIsLocatedAtTheKey) {
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.kgg: [1.0, 2.0]\n"), 4, 3,
                "sweep.controller.kgg", "unknown key");
}

TEST(StudyLoaderSweepErrors, AnEmptyListOrNoListOrNoKey) {
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.k_s: []\n"), 4, 19, "sweep.controller.k_s",
                "empty list");
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.k_s: 2.0\n"), 4, 19,
                "sweep.controller.k_s", "expected a list");
  ExpectErrorAt(LoadError(Head() + "sweep: {}\n"), 3, 8, "sweep", "names no key");
}

TEST(StudyLoaderSweepErrors, AValueTheKeyRefusesIsLocatedAtTheValue) {
  const SceneError e = LoadError(Head() + "sweep:\n  controller.k_s: [1.0, -2.0]\n");
  ExpectErrorAt(e, 4, 25, "sweep.controller.k_s.1", "must be positive");
  EXPECT_NE(e.rule.find("controller.k_s = -2.0"), std::string::npos) << e.rule;
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.k_g: [2.0]\n  controller.alpha: [2.0, "
                                   "abc]\n"),
                5, 27, "sweep.controller.alpha.1", "expected a number");
}

TEST(StudyLoaderSweepErrors, SweptAndSampledOrFixed) {
  ExpectErrorAt(LoadError(Head() + "parameters:\n  controller.k_s: {uniform: [1, 2]}\n"
                                   "sweep:\n  controller.k_s: [1.0]\n"),
                6, 3, "sweep.controller.k_s", "either swept");
  ExpectErrorAt(LoadError(Head() + "parameters:\n  disturbance: {choice: [{type: none}]}\n"
                                   "sweep:\n  disturbance.bound: [1.0]\n"),
                6, 3, "sweep.disturbance.bound", "either swept");
  ExpectErrorAt(
      LoadError(Head() + "set:\n  controller.k_s: 2.0\nsweep:\n  controller.k_s: [1.0]\n"), 6, 3,
      "sweep.controller.k_s", "fixed and swept");
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller: [{k_s: 1.0}]\n  controller.k_g: [1.0]\n"),
                5, 3, "sweep.controller.k_g", "overlaps with controller");
  ExpectErrorAt(LoadError(Head() + "sweep:\n  seed: [1, 2]\n"), 4, 3, "sweep.seed", "seed");
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.type: [proposed]\n"), 4, 3,
                "sweep.controller.type", "controllers");
}

TEST(StudyLoaderSweepErrors, DuplicatesAndNullOverAValue) {
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.k_s: [1.0, 2.0, 1.0]\n"), 4, 30,
                "sweep.controller.k_s.2", "listed twice");
  // the smoke scene gives disturbance.bound a value: null cannot mean "absent" there
  ExpectErrorAt(LoadError(Head() + "sweep:\n  disturbance.bound: [0.1, null]\n"), 4, 28,
                "sweep.disturbance.bound.1", "null stands for");
}

TEST(StudyLoaderSweepErrors, ControllerVariantRules) {
  ExpectErrorAt(LoadError(Head() + "controllers: [{name: fast}]\n"), 3, 15,
                "controllers.0.controller", "required key is missing");
  ExpectErrorAt(LoadError(Head() + "controllers: [{name: 'a b', controller: proposed}]\n"), 3, 22,
                "controllers.0.name", "letters, digits");
  ExpectErrorAt(LoadError(Head() + "controllers: [{name: x, controller: pid}]\n"), 3, 37,
                "controllers.0.controller", "proposed");
  ExpectErrorAt(LoadError(Head() + "controllers: [proposed, {name: proposed}]\n"), 3, 25,
                "controllers.1", "listed twice");
  ExpectErrorAt(LoadError(Head() + "controllers: [{name: x, controller: proposed, typo: 1}]\n"), 3,
                47, "controllers.0.typo", "unknown key");
  ExpectErrorAt(LoadError(Head() + "controllers: [[proposed]]\n"), 3, 15, "controllers.0",
                "expected proposed, conventional or {name");
  // an override the scene refuses: at its value
  ExpectErrorAt(LoadError(Head() + "controllers:\n  - {name: weak, controller: proposed, set: "
                                   "{controller.k_s: -1.0}}\n"),
                4, 62, "controllers.0.set.controller.k_s", "must be positive");
  // and one that a swept or sampled key would fight with
  ExpectErrorAt(
      LoadError(Head() + "controllers:\n  - {name: a, controller: proposed, set: {controller.k_s: "
                         "1.0}}\nsweep:\n  controller.k_s: [2.0]\n"),
      4, 43, "controllers.0.set.controller.k_s", "overlaps with sweep.controller.k_s");
}

TEST(StudyLoaderSweep, TheHeadlineStudyLoads) {
  const Study s = LoadStudyFile(kScenes + "/studies/saturation2d.yaml");
  EXPECT_EQ(s.base_robots, 49);
  ASSERT_EQ(s.sweep.size(), 1u);
  EXPECT_EQ(s.sweep[0].key, "robots.max_force");
  EXPECT_GE(s.sweep[0].values.size(), 6u);
  EXPECT_EQ(s.sweep[0].values.back(), "null");  // unlimited: the key absent
  EXPECT_GE(s.runs, 50);
  EXPECT_EQ(s.controllers.size(), 3u);
  EXPECT_EQ(s.variants[1].type, "proposed");
  EXPECT_FALSE(s.variants[1].set.empty());
}
// A study without meshes keeps the fingerprint it had before meshes were covered (resumable
// across the change); the value is the one of earlier versions for this study
TEST(StudyLoader, AStudyWithoutMeshesKeepsItsFingerprint) {
  const Study s = Load("base: " + kScenes +
                       "/smoke.yaml\nruns: 1\ncontrollers: [proposed]\nset:\n  duration: 0.01\n");
  EXPECT_EQ(s.fingerprint, "8cf581c616f6e8d9");
  ASSERT_EQ(s.inputs.size(), 1u);
  EXPECT_EQ(s.inputs[0].path, kScenes + "/smoke.yaml");
}

// The fingerprint covers the bytes of every file the scenes read: the base scene's meshes and
// those a cell's scene reads
TEST(StudyLoader, TheFingerprintCoversEveryMeshTheScenesRead) {
  const fs::path dir = fs::temp_directory_path() / ("study_meshes_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "meshes");
  fs::copy_file(kScenes + "/gate3d.yaml", dir / "gate3d.yaml");
  fs::copy_file(kScenes + "/meshes/rock.obj", dir / "meshes" / "rock.obj");
  fs::copy_file(kScenes + "/meshes/rock.obj", dir / "meshes" / "other.obj");
  auto load = [&](const std::string& extra) {
    return LoadStudyString("base: gate3d.yaml\nruns: 1\ncontrollers: [proposed]\n" + extra,
                           "s.yaml", dir.string());
  };
  const Study before = load("");
  ASSERT_EQ(before.inputs.size(), 2u);
  EXPECT_EQ(before.inputs[1].path, (dir / "meshes" / "rock.obj").string());
  const std::string swept = "sweep:\n  obstacles.0.file: [meshes/rock.obj, meshes/other.obj]\n";
  const Study swept_before = load(swept);
  ASSERT_EQ(swept_before.inputs.size(), 3u);  // the second cell's mesh too
  EXPECT_EQ(swept_before.inputs[2].path, (dir / "meshes" / "other.obj").string());

  std::ofstream(dir / "meshes" / "rock.obj", std::ios::app) << "# the same rock, one more byte\n";
  const Study after = load("");
  EXPECT_NE(after.fingerprint, before.fingerprint);
  EXPECT_NE(after.inputs[1].digest, before.inputs[1].digest);
  EXPECT_EQ(after.inputs[0].digest, before.inputs[0].digest);
  std::ofstream(dir / "meshes" / "other.obj", std::ios::app) << "# edited\n";
  EXPECT_NE(load(swept).fingerprint, swept_before.fingerprint);
  EXPECT_EQ(load(swept).inputs[1].digest, after.inputs[1].digest);
  fs::remove_all(dir);
}

// A sweep's list is bounded before its values are read (a list of millions is refused at
// once), and so is a choice's
TEST(StudyLoader, SweepAndChoiceListsAreBounded) {
  std::string values;
  for (int k = 0; k <= 100000; ++k) {
    values += k ? "," : "";
    values += std::to_string(k + 1);
  }
  ExpectErrorAt(LoadError(Head() + "sweep:\n  duration: [" + values + "]\n"), 4, 13,
                "sweep.duration", "has 100001 values, more than the 100000 cells");
  ExpectErrorAt(LoadError(Head() + "parameters:\n  duration: {choice: [" + values + "]}\n"), 4, 22,
                "parameters.duration.choice",
                "has 100001 values, more than the 100000 a choice may have");
}

// Every value that the scenes read as an override (set, a controller's set, a swept value, a
// choice) has at most 10000 entries, refused at the value before any scene is compiled
TEST(StudyLoader, OverrideValuesAreBounded) {
  std::string list = "[";
  for (int k = 0; k <= 10000; ++k) {
    list += k ? "," : "";
    list += "1";
  }
  list += "]";
  const std::string rule = "a value of more than 10000 entries";
  ExpectErrorAt(LoadError(Head() + "set:\n  controller.k_g: " + list + "\n"), 4, 19,
                "set.controller.k_g", rule);
  ExpectErrorAt(LoadError(Head() + "sweep:\n  controller.k_g: [2.0, " + list + "]\n"), 4, 25,
                "sweep.controller.k_g.1", rule);
  ExpectErrorAt(LoadError(Head() + "parameters:\n  controller.k_g: {choice: [" + list + "]}\n"), 4,
                29, "parameters.controller.k_g.choice.0", rule);
  ExpectErrorAt(LoadError(Head() +
                          "controllers:\n  - {name: a, controller: proposed, set: "
                          "{controller.k_g: " +
                          list + "}}\n"),
                4, 59, "controllers.0.set.controller.k_g", rule);
}

// CellCheck::kEachValue compiles each swept value once (cell 0, then each further value of
// each key with the others at their first), at most kMaxPlanScenes scenes; kEveryCell every
// cell; both with every controller, and both report their progress
TEST(StudyLoader, APlanCompilesEachSweptValueOnceAndABoundedNumberOfScenes) {
  const std::string study =
      Head() + "sweep:\n  duration: [1, 2, 3]\n  controller.k_g: [2.0, 4.0, 8.0, 16.0]\n";
  for (const CellCheck check : {CellCheck::kEachValue, CellCheck::kEveryCell}) {
    StudyLoadOptions options;
    options.cells = check;
    int64_t calls = 0, last_total = 0;
    options.progress = [&](int64_t done, int64_t total) {
      EXPECT_EQ(done, ++calls);
      last_total = total;
    };
    const Study s = LoadStudyString(study, "study.yaml", kScenes, options);
    const bool plan = check == CellCheck::kEachValue;
    EXPECT_EQ(s.cells_checked, plan ? 1 + 2 + 3 : 12);
    EXPECT_EQ(s.values_checked, 7);
    EXPECT_EQ(s.every_cell_checked, !plan);
    EXPECT_EQ(calls, 2 * s.cells_checked);
    EXPECT_EQ(last_total, calls);
  }
  // a value that the scene refuses is found by the plan too, at the value
  StudyLoadOptions plan;
  plan.cells = CellCheck::kEachValue;
  try {
    (void)LoadStudyString(Head() + "sweep:\n  duration: [1, 2, 3]\n  controller.k_g: [2.0, -4.0]\n",
                          "study.yaml", kScenes, plan);
    ADD_FAILURE() << "a negative k_g passed the plan";
  } catch (const SceneError& e) {
    ExpectErrorAt(e, 5, 25, "sweep.controller.k_g.1", "k_g");
  }
  // 100,000 cells: at most kMaxPlanScenes scenes
  std::string durations, gains;
  for (int k = 0; k < 400; ++k) {
    durations += k ? ", " : "";
    durations += std::to_string(1 + k);
  }
  for (int k = 0; k < 250; ++k) {
    gains += k ? ", " : "";
    gains += std::to_string(1 + k);
  }
  const Study big = LoadStudyString(
      Head() + "sweep:\n  duration: [" + durations + "]\n  controller.k_g: [" + gains + "]\n",
      "study.yaml", kScenes, plan);
  EXPECT_EQ(CellCount(big), 100000);
  EXPECT_EQ(big.cells_checked * 2, kMaxPlanScenes);
  EXPECT_FALSE(big.every_cell_checked);
  // fewer scenes of a large scene (200,000 robots in all), never less than one per controller
  EXPECT_EQ(PlanSceneLimit(3, 2), 1000);
  EXPECT_EQ(PlanSceneLimit(27, 3), 999);
  EXPECT_EQ(PlanSceneLimit(10000, 2), 20);
  EXPECT_EQ(PlanSceneLimit(10000000, 2), 2);
}

}  // namespace
}  // namespace rt

// Tests for scenes/yaml_tree: bounded parsing. Each hostile
// input is refused with a located SceneError, through the scene loader, through --set and
// through the study loader, and the tree of ordinary YAML is what it was.
#include "scenes/yaml_tree.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "scenes/scene_loader.h"
#include "scenes/study_loader.h"

namespace rt {
namespace {

/// A valid minimal 2D scene (lines 1-7).
constexpr const char* kScene =
    "name: t\ndim: 2\nduration: 1.0\n"
    "robots:\n  layout: {type: list, positions: [[0, 0], [1, 0]]}\n"
    "region:\n  rows: [{shape: ellipse, semi_axes: [2, 1]}]\n";

SceneError ParseError(const std::string& text) {
  try {
    (void)yaml::Parse(text, "t.yaml");
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError for:\n" << text.substr(0, 200);
  return SceneError("", 0, 0, "", "");
}

SceneError SceneLoadError(const std::string& text, const std::vector<std::string>& set = {}) {
  try {
    (void)LoadSceneString(text, "t.yaml", set);
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError";
  return SceneError("", 0, 0, "", "");
}

SceneError StudyLoadError(const std::string& text) {
  try {
    (void)LoadStudyString(text, "s.yaml");
  } catch (const SceneError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a SceneError";
  return SceneError("", 0, 0, "", "");
}

bool Mentions(const SceneError& e, const std::string& part) {
  return e.rule.find(part) != std::string::npos;
}

/// Nine levels of nine aliases: 9^9 strings once expanded (a 400-byte "billion laughs").
std::string AliasBomb(const std::string& indent = "") {
  std::string text = indent + "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n";
  const std::string names = "abcdefghi";
  for (size_t level = 1; level < names.size(); ++level) {
    text += indent + names[level] + ": &" + names[level] + " [";
    for (int k = 0; k < 9; ++k) text += std::string(k ? ", " : "") + "*" + names[level - 1];
    text += "]\n";
  }
  return text;
}

TEST(YamlTree, RecursiveAliasIsRefusedAtTheAlias) {
  const SceneError e = ParseError("a: &a [*a]\n");
  EXPECT_EQ(e.file, "t.yaml");
  EXPECT_EQ(e.line, 1);
  EXPECT_EQ(e.column, 8);
  EXPECT_TRUE(Mentions(e, "recursive alias")) << e.what();
  // a map that contains itself too
  EXPECT_TRUE(Mentions(ParseError("a: &m {b: *m}\n"), "recursive alias"));
}

TEST(YamlTree, DeepNestingIsRefusedNotOverflowed) {
  const std::string deep = std::string(10'000, '[') + std::string(10'000, ']') + "\n";
  const SceneError e = ParseError(deep);
  EXPECT_EQ(e.line, 1);
  EXPECT_EQ(e.column, yaml::kMaxDepth + 1);
  EXPECT_TRUE(Mentions(e, "nesting deeper than")) << e.what();
  // block maps nest too
  std::string block;
  for (int level = 0; level < 200; ++level) block += std::string(level, ' ') + "k:\n";
  EXPECT_TRUE(Mentions(ParseError(block), "nesting deeper than"));
  // the deepest accepted nesting parses
  const std::string ok = std::string(yaml::kMaxDepth, '[') + std::string(yaml::kMaxDepth, ']');
  EXPECT_NO_THROW((void)yaml::Parse(ok, "t.yaml"));
}

TEST(YamlTree, AliasBombIsRefusedWithinTheBudget) {
  const SceneError e = ParseError(AliasBomb());
  EXPECT_GT(e.line, 1);
  EXPECT_TRUE(Mentions(e, std::to_string(yaml::kMaxAliasNodes))) << e.what();
  // under an unknown key of a scene: refused by the parser, before any key is read
  const SceneError in_scene = SceneLoadError(std::string(kScene) + "junk:\n" + AliasBomb("  "));
  EXPECT_EQ(in_scene.file, "t.yaml");
  EXPECT_GT(in_scene.line, 8);
  EXPECT_TRUE(Mentions(in_scene, "nodes")) << in_scene.what();
}

TEST(YamlTree, OrdinaryAliasesStillWork) {
  const yaml::Node root = yaml::Parse("a: &v [1, 2]\nb: *v\nc: &s x\nd: *s\n", "t.yaml");
  ASSERT_EQ(root.entries.size(), 4u);
  ASSERT_EQ(root.entries[1].value.items.size(), 2u);
  EXPECT_EQ(root.entries[1].value.items[1].scalar, "2");
  EXPECT_EQ(root.entries[1].value.where.line, 2);  // the alias's own place
  EXPECT_EQ(root.entries[3].value.scalar, "x");
}

TEST(YamlTree, ASecondDocumentIsAnError) {
  const SceneError e = ParseError("name: a\n---\nname: b\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_TRUE(Mentions(e, "second YAML document")) << e.what();
  // a leading '---' and a closing '...' are one document
  EXPECT_NO_THROW((void)yaml::Parse("---\nname: a\n...\n", "t.yaml"));
  const SceneError scene = SceneLoadError(std::string(kScene) + "---\nname: other\n");
  EXPECT_EQ(scene.line, 8);
}

TEST(YamlTree, InvalidUtf8IsLocated) {
  const SceneError e = ParseError("name: t\nother: \"a\xff\"\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 10);
  EXPECT_TRUE(Mentions(e, "UTF-8")) << e.what();
  EXPECT_TRUE(Mentions(ParseError("a: \xc0\xaf\n"), "UTF-8"));      // overlong '/'
  EXPECT_TRUE(Mentions(ParseError("a: \xed\xa0\x80\n"), "UTF-8"));  // a surrogate
  EXPECT_TRUE(Mentions(ParseError("a: \xe2\x82\n"), "UTF-8"));      // truncated
  EXPECT_NO_THROW((void)yaml::Parse("a: \"\xc3\xa9t\xc3\xa9 \xe2\x82\xac\"\n", "t.yaml"));
}

TEST(YamlTree, OverridesAreBoundedToo) {
  const SceneError e = SceneLoadError(kScene, {"name=&a [*a]"});
  EXPECT_EQ(e.file, "--set name=&a [*a]");
  EXPECT_TRUE(Mentions(e, "recursive alias")) << e.what();
  const std::string deep = "name=" + std::string(1000, '[') + std::string(1000, ']');
  EXPECT_TRUE(Mentions(SceneLoadError(kScene, {deep}), "nesting deeper than"));
  EXPECT_TRUE(Mentions(SceneLoadError(kScene, {"name=a\n---\nb"}), "second YAML document"));
  EXPECT_TRUE(Mentions(SceneLoadError(kScene, {"name=\"\xfe\""}), "UTF-8"));
}

TEST(YamlTree, StudyFilesAreBoundedToo) {
  EXPECT_TRUE(Mentions(StudyLoadError("runs: 2\nbase: &b [*b]\n"), "recursive alias"));
  EXPECT_TRUE(Mentions(StudyLoadError("runs: 2\njunk:\n" + AliasBomb("  ")), "nodes"));
  EXPECT_TRUE(Mentions(StudyLoadError("runs: " + std::string(5000, '[') + std::string(5000, ']')),
                       "nesting deeper than"));
  EXPECT_TRUE(Mentions(StudyLoadError("runs: 2\n---\nruns: 3\n"), "second YAML document"));
  const SceneError utf = StudyLoadError("runs: 2\nname: \"\xff\"\n");
  EXPECT_EQ(utf.file, "s.yaml");
  EXPECT_EQ(utf.line, 2);
  EXPECT_TRUE(Mentions(utf, "UTF-8"));
}

}  // namespace
}  // namespace rt

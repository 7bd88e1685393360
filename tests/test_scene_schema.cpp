// The scene's key table: every key documented in docs/scene.md, stage keys per kind, ranges as messages, and
// every shipped scene valid.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "grainstate/scene.hpp"
#include "scene/schema.hpp"
#include "testing_paths.hpp"
#include "testing_samples.hpp"

namespace fs = std::filesystem;

namespace {

using gs::testing::read_text;

// The text of docs/scene.md under the heading of a section ("## `[sample]`" up to the next "## ").
std::string doc_section(const std::string& doc, const std::string& section) {
  const std::string heading = section.empty() ? "## `name`" : section == "stages" ? "## `[[stages]]`"
                                                                                : "## `[" + section + "]`";
  const auto begin = doc.find(heading);
  if (begin == std::string::npos) return "";
  const auto end = doc.find("\n## ", begin + heading.size());
  return doc.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

TEST(SceneSchema, EveryKeyIsInDocsSceneMd) {
  const std::string doc = read_text(fs::path(GRAINSTATE_SOURCE_DIR) / "docs" / "scene.md");
  ASSERT_FALSE(doc.empty());
  const auto keys = gs::schema::scene_keys();
  EXPECT_GT(keys.size(), 40u);
  for (const auto& k : keys) {
    const std::string text = doc_section(doc, k.section);
    ASSERT_FALSE(text.empty()) << "docs/scene.md has no section for '" << k.section << "'";
    if (k.section.empty()) continue;  // `name` is its own section
    const auto row_at = text.find("\n| `" + k.key + "` |");
    ASSERT_NE(row_at, std::string::npos) << "docs/scene.md, section [" << k.section << "]: no row for `" << k.key << "`";
    // a stage key of some kinds names them in its row
    const std::string row = text.substr(row_at + 1, text.find('\n', row_at + 1) - row_at - 1);
    std::stringstream kinds(k.kinds);
    for (std::string kind; std::getline(kinds, kind, ',');) {
      kind.erase(0, kind.find_first_not_of(' '));
      EXPECT_NE(row.find(kind), std::string::npos) << "the row of stages." << k.key << " does not name " << kind;
    }
  }
}

TEST(SceneSchema, RangesReadAsMessages) {
  using namespace gs::schema;
  EXPECT_EQ(in(0, 0.5, "[)").text(), "must lie in [0, 0.5)");
  EXPECT_EQ(in(0, 0.45, "(]", "random insertion of a gas").text(), "must lie in (0, 0.45] (random insertion of a gas)");
  EXPECT_EQ(positive("Pa").text(), "must be positive (Pa)");
  EXPECT_EQ(non_negative().text(), "must be non-negative");
  EXPECT_EQ(at_least(1).text(), "must be at least 1");
  EXPECT_EQ(above(1).text(), "must exceed 1");
  EXPECT_TRUE(in(0, 0.5, "[)").contains(0));
  EXPECT_FALSE(in(0, 0.5, "[)").contains(0.5));
  EXPECT_FALSE(positive().contains(0));
  EXPECT_TRUE(any().contains(-1e300));
}

std::string error_of(const std::string& text) {
  try {
    gs::parse_scene(text, "kinds.toml");
  } catch (const gs::SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneSchema, EachStageKindOwnsItsKeys) {
  const auto s = gs::parse_scene(R"(
[[stages]]
[[stages]]
type = "dilate"
factor = 1.01
[[stages]]
type = "shake"
velocity = 0.2
[[stages]]
type = "triaxial"
max_ratio = 2
)",
                                 "kinds.toml");
  ASSERT_EQ(s.stages.size(), 4u);
  EXPECT_EQ(s.stages[0].kind(), gs::StageKind::Compress);
  EXPECT_EQ(s.stages[0].name, "compress0");
  EXPECT_DOUBLE_EQ(std::get<gs::DilateParams>(s.stages[1].params).factor, 1.01);
  EXPECT_DOUBLE_EQ(std::get<gs::ShakeParams>(s.stages[2].params).velocity, 0.2);
  EXPECT_DOUBLE_EQ(std::get<gs::TriaxialParams>(s.stages[3].params).max_ratio, 2.0);
  EXPECT_EQ(s.stages[3].name, "triaxial3");

  const std::string e = error_of("[[stages]]\nfactor = 1.01\n");
  EXPECT_NE(e.find("stages.0.factor"), std::string::npos) << e;
  EXPECT_NE(e.find("does not apply to a compress stage"), std::string::npos) << e;
  EXPECT_NE(e.find("dilate"), std::string::npos) << e;
  EXPECT_NE(error_of("[[stages]]\ntype = \"dilate\"\nmax_steps = 10\n").find("stages.0.max_steps"), std::string::npos);
  EXPECT_NE(error_of("[[stages]]\ntype = \"shake\"\npressure = 1e4\n").find("stages.0.pressure"), std::string::npos);
  EXPECT_NE(error_of("[[stages]]\ntype = \"triaxial\"\npressure = [1e4, 2e4]\n").find("only for compress stages"),
            std::string::npos);
  const std::string unknown = error_of("[[stages]]\npresure = 1e4\n");
  EXPECT_NE(unknown.find("unknown key 'stages.0.presure'"), std::string::npos) << unknown;
}

TEST(SceneSchema, ShippedScenesParse) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(GRAINSTATE_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(gs::load_scene(entry.path().string())) << entry.path();
    ++n;
  }
  EXPECT_GE(n, 9);
}

}  // namespace

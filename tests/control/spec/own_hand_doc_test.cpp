// docs/scene-format.md's "Your own hand, from its URDF to a grasp" on the public Allegro
// URDF beside the project (DEXPHASE_SHARED_DIR/hands; skipped, saying why, when absent):
// its first scene loads with the three warnings the text names, and its fingers block,
// given to that scene, names the fingers the text says.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dexphase/control/spec/scene_loader.hpp"
#include "support/shared_hands.hpp"

namespace dexphase::control {
namespace {

// the yaml code blocks of the section, in order
std::vector<std::string> section_yaml_blocks(const std::string& heading) {
  std::ifstream in(std::string(DEXPHASE_SOURCE_DIR) + "/docs/scene-format.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::size_t start = text.find("\n## " + heading);
  EXPECT_NE(start, std::string::npos) << heading;
  const std::size_t end = text.find("\n## ", start + 4);
  const std::string section = text.substr(start, end - start);
  std::vector<std::string> blocks;
  for (std::size_t at = section.find("```yaml\n"); at != std::string::npos; at = section.find("```yaml\n", at)) {
    const std::size_t body = at + 8, close = section.find("```", body);
    blocks.push_back(section.substr(body, close - body));
    at = close + 3;
  }
  return blocks;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(OwnHandDoc, TheFirstSceneLoadsWithTheWarningsTheTextNames) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const std::vector<std::string> blocks = section_yaml_blocks("Your own hand, from its URDF to a grasp");
  ASSERT_GE(blocks.size(), 2u);
  const std::string urdf = test::shared_hand("allegro_simlab/allegro_hand_description_right.urdf");
  const std::string yaml = replace(blocks[0], "/path/to/allegro_hand_description_right.urdf", urdf);
  const LoadedScene s = load_scene_string(yaml, "my_hand.yaml", DEXPHASE_SOURCE_DIR);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  ASSERT_TRUE(s.hand);
  std::vector<std::string> warnings;
  for (const Diagnostic& d : s.diagnostics.items())
    if (d.severity == Severity::kWarning) warnings.push_back(d.path + ": " + d.message);
  ASSERT_EQ(warnings.size(), 3u) << s.diagnostics.str();
  EXPECT_NE(warnings[0].find("20 moving links have no <inertial>"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("16 joints have an effort limit of 0"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[2].find("joint_12.0 [0.263, 1.396] starts at 0.263"), std::string::npos) << warnings[2];
  std::vector<std::string> fingers;
  for (const Finger& f : s.hand->fingers()) fingers.push_back(f.name);
  EXPECT_EQ(fingers, (std::vector<std::string>{"link_3.0", "link_7.0", "link_11.0", "link_15.0"}));

  // step 3's fingers block, into the same scene, with the task's phase on the new names
  std::string fingers_block = blocks[1];
  ASSERT_EQ(fingers_block.rfind("hand:\n  fingers:\n", 0), 0u) << fingers_block;
  fingers_block = fingers_block.substr(std::string("hand:\n").size());
  const std::string with_fingers =
      replace(replace(yaml, "  urdf: " + urdf + "\n", "  urdf: " + urdf + "\n" + fingers_block),
              "fingers: [link_3.0, link_7.0, link_11.0, link_15.0]", "fingers: [index, middle, ring, thumb]");
  const LoadedScene named = load_scene_string(with_fingers, "my_hand.yaml", DEXPHASE_SOURCE_DIR);
  ASSERT_TRUE(named.ok()) << named.diagnostics.str() << with_fingers;
  fingers.clear();
  for (const Finger& f : named.hand->fingers()) fingers.push_back(f.name);
  EXPECT_EQ(fingers, (std::vector<std::string>{"index", "middle", "ring", "thumb"}));
}

}  // namespace
}  // namespace dexphase::control

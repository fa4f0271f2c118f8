#include "algo/bsn.h"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

namespace bsac::algo {
namespace {

// Expects `fn` to throw std::invalid_argument whose message contains every one of `parts`.
template <typename Fn>
void ExpectError(Fn fn, std::initializer_list<const char*> parts) {
  try {
    fn();
    ADD_FAILURE() << "no error thrown";
  } catch (const std::invalid_argument& e) {
    for (const char* p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(BsnPresets, PaperPresetsHaveTheirDepths) {
  const BsnSpec hopper = MakeBsnPreset("hopper-3p", 3);
  EXPECT_EQ(hopper.num_depths(), 3);
  EXPECT_EQ(hopper.parent_action_size(2), 1);
  const BsnSpec walker = MakeBsnPreset("walker2d-5p", 6);
  EXPECT_EQ(walker.num_depths(), 3);
  EXPECT_EQ(walker.order(), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(walker.parent_action_size(1), 2);  // right_knee sees both hips
  const BsnSpec h9 = MakeBsnPreset("humanoid-9p", 17);
  EXPECT_EQ(h9.num_depths(), 3);
  EXPECT_EQ(h9.num_nodes(), 9);
  // Evaluation order: depth 0, then depth 1 in spec order, then depth 2.
  EXPECT_EQ(h9.order(), (std::vector<int>{0, 1, 3, 5, 7, 2, 4, 6, 8}));
  for (const char* name : {"humanoid-3p", "humanoid-5p"}) EXPECT_EQ(MakeBsnPreset(name, 17).num_depths(), 2);
}

TEST(BsnPresets, PaperPresetsKnowTheirActionSize) {
  EXPECT_EQ(BsnPresetActionSize("hopper-3p"), 3);
  EXPECT_EQ(BsnPresetActionSize("walker2d-5p"), 6);
  EXPECT_EQ(BsnPresetActionSize("humanoid-9p"), 17);
  EXPECT_EQ(BsnPresetActionSize("sac"), 0);
  EXPECT_EQ(BsnPresetActionSize("nonsense"), 0);
}

TEST(BsnPresets, SacAndIndependentFitAnyTask) {
  const BsnSpec sac = MakeBsnPreset("sac", 17);
  EXPECT_EQ(sac.num_nodes(), 1);
  EXPECT_EQ(sac.node(0).actions.size(), 17u);
  const BsnSpec ind = MakeBsnPreset("independent-3", 8);
  ASSERT_EQ(ind.num_nodes(), 3);
  EXPECT_EQ(ind.node(0).actions, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(ind.node(1).actions, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(ind.node(2).actions, (std::vector<int>{6, 7}));
  EXPECT_EQ(ind.num_depths(), 1);
}

TEST(BsnPresets, MisfitsAndUnknownNamesAreErrors) {
  ExpectError([] { MakeBsnPreset("hopper-3p", 6); }, {"hopper-3p", "3 actions", "has 6"});
  ExpectError([] { MakeBsnPreset("walker-5p", 6); }, {"unknown BSN preset", "walker2d-5p", "humanoid-9p"});
  ExpectError([] { MakeBsnPreset("independent-0", 6); }, {"1..6"});
  ExpectError([] { MakeBsnPreset("independent-x", 6); }, {"independent-x"});
  ExpectError([] { MakeBsnPreset("independent-7", 6); }, {"1..6"});
}

TEST(BsnValidation, EachRuleNamesTheOffendingNode) {
  ExpectError([] { BsnSpec("s", {{"a", {0, 1}, {}}, {"b", {1, 2}, {}}}, 3); },
              {"action 1", "'a'", "'b'"});
  ExpectError([] { BsnSpec("s", {{"a", {0}, {}}, {"b", {2}, {}}}, 3); }, {"action 1", "no node"});
  ExpectError([] { BsnSpec("s", {{"a", {0, 1}, {}}, {"b", {5}, {}}}, 3); },
              {"'b'", "action 5", "3 actions", "6 or more"});
  ExpectError([] { BsnSpec("s", {{"a", {0}, {"ghost"}}, {"b", {1, 2}, {}}}, 3); },
              {"'a'", "unknown parent 'ghost'"});
  ExpectError([] { BsnSpec("s", {{"a", {0}, {}}, {"a", {1, 2}, {}}}, 3); }, {"'a'", "twice"});
  ExpectError([] { BsnSpec("s", {{"a", {0}, {"c"}}, {"b", {1}, {"a"}}, {"c", {2}, {"b"}}}, 3); },
              {"cycle", "a -> c -> b -> a"});
  ExpectError([] { BsnSpec("s", {{"a", {0}, {"a"}}, {"b", {1, 2}, {}}}, 3); }, {"cycle", "a -> a"});
  ExpectError([] { BsnSpec("s", {{"a", {}, {}}, {"b", {0, 1, 2}, {}}}, 3); }, {"'a'", "no action"});
  ExpectError([] { BsnSpec("s", {{"a", {0, -1}, {}}, {"b", {1, 2}, {}}}, 3); }, {"'a'", "negative"});
  // Names become HDF5 groups, TOML strings and metrics columns (found by fuzz_bsn_spec: a
  // backslash in a name made the run's bsn.toml unreadable).
  const std::vector<std::string> bad_names = {"a/b", "a\\b", "a\"b", "has space", "..",
                                              std::string(65, 'x')};
  for (const std::string& bad : bad_names) {
    ExpectError([&] { BsnSpec("s", {{bad, {0}, {}}, {"b", {1, 2}, {}}}, 3); },
                {"node name", "only letters"});
  }
  ExpectError([] { BsnSpec("my spec", {{"a", {0, 1, 2}, {}}}, 3); }, {"the name", "only letters"});
  EXPECT_NO_THROW(BsnSpec("v1.2_x-y", {{"Node_1.a-b", {0, 1, 2}, {}}}, 3));
}

TEST(BsnToml, ParsesAndRoundTrips) {
  const std::string text = R"(
[[node]]
name = "hip"
actions = [0]

[[node]]
name = "rest"
actions = [1, 2]
parents = ["hip"]
)";
  const BsnSpec spec = ParseBsnToml(text, 3, "mine.toml");
  EXPECT_EQ(spec.name(), "mine");
  ASSERT_EQ(spec.num_nodes(), 2);
  EXPECT_EQ(spec.node(1).parents, (std::vector<std::string>{"hip"}));
  const BsnSpec again = ParseBsnToml(spec.ToToml(), 3, "mine.toml");
  EXPECT_EQ(again.ToText(), spec.ToText());
  // Every preset round-trips too.
  const BsnSpec h9 = MakeBsnPreset("humanoid-9p", 17);
  EXPECT_EQ(ParseBsnToml(h9.ToToml(), 17, "humanoid-9p.toml").ToText(), h9.ToText());
}

TEST(BsnToml, BadFilesAreClearErrors) {
  ExpectError([] { ParseBsnToml("[[node]\nname=", 3, "bad.toml"); }, {"bad.toml", "TOML error", "line"});
  ExpectError([] { ParseBsnToml("title = 1", 3, "empty.toml"); }, {"empty.toml", "[[node]]"});
  ExpectError([] { ParseBsnToml("[[node]]\nname = \"a\"\nactions = [0,1,2]\nparent = []", 3, "k.toml"); },
              {"unknown key 'parent'"});
  ExpectError([] { ParseBsnToml("[[node]]\nname = \"a\"", 3, "k.toml"); }, {"'a'", "needs 'actions'"});
  ExpectError([] { ParseBsnToml("[[node]]\nactions = [0]", 3, "k.toml"); }, {"node 1", "'name'"});
  ExpectError([] { ParseBsnToml("[[node]]\nname = \"a\"\nactions = [\"x\"]", 3, "k.toml"); },
              {"integers"});
  ExpectError([] { ParseBsnToml("[[node]]\nname = \"a\"\nactions = [0, 1]", 3, "k.toml"); },
              {"action 2", "no node"});
  // Found by fuzz_bsn_spec: toml++ converted 1.1e32 to an integer with undefined behaviour.
  ExpectError([] { ParseBsnToml("[[node]]\nname = \"a\"\nactions = [0, 11e31]\n", 3, "f"); },
              {"actions must be integers"});
  ExpectError([] { ParseBsnToml("[[node]]\nname = \"a\"\nactions = [4294967296]\n", 3, "f"); },
              {"action index 4294967296 is out of range"});
}

TEST(BsnLoad, PresetOrFile) {
  EXPECT_EQ(LoadBsn("hopper-3p", 3).num_nodes(), 3);
  const std::string path = ::testing::TempDir() + "/spec_load_test.toml";
  std::ofstream(path) << MakeBsnPreset("walker2d-5p", 6).ToToml();
  EXPECT_EQ(LoadBsn(path, 6).num_nodes(), 5);
  ExpectError([] { LoadBsn("/nonexistent/x.toml", 6); }, {"cannot read", "/nonexistent/x.toml"});
  ExpectError([] { LoadBsn("no-such-folder/x.toml", 6); },
              {"cannot read BSN spec file 'no-such-folder/x.toml'", "from the working directory"});
  ExpectError([] { LoadBsn("hoper-3p", 3); }, {"unknown BSN preset 'hoper-3p'"});
}

TEST(BsnRender, DotHasEveryEdge) {
  const std::string dot = MakeBsnPreset("walker2d-5p", 6).ToDot();
  EXPECT_NE(dot.find("\"hips\" -> \"right_knee\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("\"left_knee\" -> \"left_ankle\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("{0, 3}"), std::string::npos) << dot;
  const std::string text = MakeBsnPreset("hopper-3p", 3).ToText();
  EXPECT_NE(text.find("knee: actions {1} <- hip"), std::string::npos) << text;
}

}  // namespace
}  // namespace bsac::algo

// The one YAML loader (base/io/yaml_input.h): duplicate keys refused at any depth with both
// lines, non-scalar keys and second documents refused, and the text's size, node count (aliases
// expanded) and depth bounded before a tree is built.
#include "base/io/yaml_input.h"

#include <gtest/gtest.h>

#include <string>

namespace armenv {
namespace {

// (text, limits) => the YamlError's what() ("" when it loads)
std::string Refusal(const std::string& text, const YamlLimits& limits = {}) {
  try {
    (void)LoadYaml(text, "f.yaml", limits);
  } catch (const YamlError& e) {
    return e.what();
  }
  return "";
}

TEST(LoadYaml, ReadsWhatYamlCppReads) {
  const YAML::Node root = LoadYaml("a: 1\nb: [x, y]\nc: {d: &k 2, e: *k}\n", "f.yaml");
  EXPECT_EQ(root["a"].as<int>(), 1);
  EXPECT_EQ(root["b"][1].as<std::string>(), "y");
  EXPECT_EQ(root["c"]["e"].as<int>(), 2);
  EXPECT_TRUE(LoadYaml("", "f.yaml").IsNull());
  EXPECT_TRUE(LoadYaml("# only a comment\n", "f.yaml").IsNull());
  // the same key in different maps is fine, and so are equal values
  EXPECT_EQ(Refusal("a: {x: 1}\nb: {x: 1}\nc: [{x: 1}, {x: 2}]\n"), "");
}

TEST(LoadYaml, DuplicateKeysAreRefusedAtAnyDepth) {
  EXPECT_EQ(Refusal("mass: 1\ngravity: 2\nmass: 3\n"),
            "f.yaml:3: duplicate key 'mass' (first at line 1)");
  EXPECT_EQ(Refusal("randomize:\n  mass: {scale: 1}\n  mass: {scale: 2}\n"),
            "f.yaml:3: duplicate key 'mass' in randomize (first at line 2)");
  EXPECT_EQ(Refusal("a:\n  - {x: 1, y: 2}\n  - {x: 1, x: 2}\n"),
            "f.yaml:3: duplicate key 'x' in a[1] (first at line 3)");
  // quoting does not make a key another one
  EXPECT_EQ(Refusal("a: 1\n\"a\": 2\n"), "f.yaml:2: duplicate key 'a' (first at line 1)");
  // the key after a nested value is still checked against the ones before it
  EXPECT_EQ(Refusal("a: {b: {c: 1}}\nd: [1, [2]]\na: 0\n"),
            "f.yaml:3: duplicate key 'a' (first at line 1)");
}

TEST(LoadYaml, NonScalarKeysAndSecondDocumentsAreRefused) {
  EXPECT_EQ(Refusal("? [a, b]\n: 1\n"), "f.yaml:1: a map key must be a scalar");
  EXPECT_EQ(Refusal("a: 1\n---\nb: 2\n"),
            "f.yaml: holds more than one YAML document (---); a config file is one");
  const std::string syntax = Refusal("a: [1, 2\n");
  EXPECT_EQ(syntax.rfind("f.yaml:", 0), 0u) << syntax;
  EXPECT_NE(syntax.find("YAML syntax error"), std::string::npos) << syntax;
}

TEST(LoadYaml, CostIsBoundedBeforeATreeIsBuilt) {
  YamlLimits small;
  small.max_bytes = 100;
  small.max_nodes = 10;
  small.max_depth = 3;
  EXPECT_EQ(Refusal(std::string(101, '#'), small),
            "f.yaml: is 101 bytes, over the 100-byte config-file limit");
  EXPECT_EQ(Refusal(std::string(100, '#'), small), "");
  // a map of 4 keys and values is 9 nodes, 10 with a list of one; two items are too many
  EXPECT_EQ(Refusal("{a: 1, b: 2, c: 3, d: [5]}", small), "");
  EXPECT_NE(
      Refusal("{a: 1, b: 2, c: 3, d: [5, 6]}", small).find("f.yaml:1: more than 10 YAML nodes"),
      std::string::npos);
  // an alias counts as the nodes it repeats: a "billion laughs" (10^9 nodes in 200 bytes) is
  // refused on its events
  std::string laughs = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k < 9; ++k) {
    const std::string a = "*l" + std::to_string(k - 1);
    laughs += "l" + std::to_string(k) + ": &l" + std::to_string(k) + " [" + a;
    for (int i = 1; i < 10; ++i) laughs += ", " + a;
    laughs += "]\n";
  }
  EXPECT_NE(Refusal(laughs).find("more than 100000 YAML nodes"), std::string::npos)
      << Refusal(laughs);
  // three levels: 11 + 111 + 1111 nodes, and the top map with its 3 keys
  const std::string three = laughs.substr(0, laughs.find("l3:"));
  YamlLimits roomy;
  roomy.max_nodes = 1237;
  EXPECT_EQ(Refusal(three, roomy), "");
  roomy.max_nodes = 1236;
  EXPECT_NE(Refusal(three, roomy).find("more than 1236 YAML nodes"), std::string::npos);
  EXPECT_NE(Refusal("a: [[[1]]]", small).find("f.yaml:1: nested deeper than 3 levels"),
            std::string::npos)
      << Refusal("a: [[[1]]]", small);
  EXPECT_EQ(Refusal("a: [[1]]", small), "");
  // the defaults: a million-item list is refused by its node count, quickly
  std::string big = "a: [";
  for (int i = 0; i < kMaxConfigNodes; ++i) big += "0,";
  big += "0]";
  EXPECT_LE(big.size(), kMaxConfigFileBytes);
  EXPECT_NE(Refusal(big).find("more than 100000 YAML nodes"), std::string::npos);
  // and a deep one by its depth, before yaml-cpp's own recursion
  const std::string deep = "a: " + std::string(100000, '[') + std::string(100000, ']');
  EXPECT_NE(Refusal(deep).find("f.yaml:1: nested deeper than 64"), std::string::npos);
}

}  // namespace
}  // namespace armenv

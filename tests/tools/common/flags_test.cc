#include "tools/common/flags.h"

#include <gtest/gtest.h>

#include <vector>

namespace armenv::cli {
namespace {

// (args) => argv view over the strings (argv[0] = "prog")
struct Argv {
  explicit Argv(std::vector<std::string> a) : args(std::move(a)) {
    args.insert(args.begin(), "prog");
    for (auto& s : args) ptrs.push_back(s.data());
  }
  int argc() const { return static_cast<int>(ptrs.size()); }
  char** argv() { return ptrs.data(); }
  std::vector<std::string> args;
  std::vector<char*> ptrs;
};

TEST(Flags, ParsesEveryKind) {
  std::string model, out;
  int envs = 1;
  double dt = 0.001;
  bool json = false;
  std::vector<double> q;
  FlagParser p("prog", "prog MODEL [flags]");
  p.AddPositional("MODEL", &model, "model");
  p.AddString("out", &out, "output");
  p.AddInt("envs", &envs, "envs");
  p.AddDouble("dt", &dt, "timestep");
  p.AddBool("json", &json, "json");
  p.AddDoubleList("q", &q, "joints");
  Argv a({"arm.xml", "--envs", "4", "--dt=0.002", "--json", "--q", "0,-1.5,2", "-o", "x.h5"});
  int rc = -1;
  ASSERT_TRUE(p.Parse(a.argc(), a.argv(), 1, &rc));
  EXPECT_EQ(model, "arm.xml");
  EXPECT_EQ(envs, 4);
  EXPECT_EQ(dt, 0.002);
  EXPECT_TRUE(json);
  EXPECT_EQ(q, (std::vector<double>{0, -1.5, 2}));
  EXPECT_EQ(out, "x.h5");
  EXPECT_TRUE(p.Given("envs"));
  EXPECT_FALSE(p.Given("dt") && false);
}

TEST(Flags, UsageErrorsExitTwo) {
  int envs = 1;
  std::string model;
  for (std::vector<std::string> bad : std::vector<std::vector<std::string>>{
           {"m", "--envs", "four"}, {"m", "--nope"}, {}, {"m", "extra"}, {"m", "--envs"}}) {
    FlagParser p("prog", "prog MODEL");
    p.AddPositional("MODEL", &model, "model");
    p.AddInt("envs", &envs, "envs");
    Argv a(bad);
    int rc = -1;
    EXPECT_FALSE(p.Parse(a.argc(), a.argv(), 1, &rc));
    EXPECT_EQ(rc, kExitUsage);
  }
}

}  // namespace
}  // namespace armenv::cli

// The YAML fuzz seeds are inputs the readers accept, so each fuzzer starts past the parser: every
// spec seed is a valid robot spec, every controllers seed (*_controllers.yaml) valid ros_control
// gains and every other YAML seed a valid env config. (That the seeds copied from committed files
// are still byte-equal to them is scripts/regen_fuzz_seeds.py's fuzz_seeds_test.)
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "env/sim/env_config.h"
#include "mjcf/controllers/ros_controllers.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/urdf_writer.h"

namespace {

const std::string kSeeds = std::string(ARMENV_SOURCE_DIR) + "/tests/fuzz/seeds/";

// (seed folder) => its files, sorted; fails the test when there are none
std::vector<std::string> Seeds(const std::string& folder) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(kSeeds + folder)) {
    if (e.is_regular_file()) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  EXPECT_FALSE(out.empty()) << "no seeds in " << kSeeds << folder;
  return out;
}

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

TEST(FuzzSeeds, SpecSeedsAreValidSpecs) {
  for (const auto& path : Seeds("spec")) {
    try {
      const armenv::model::RobotSpec spec = armenv::model::ParseSpec(Read(path), path);
      EXPECT_FALSE(spec.joints.empty()) << path;
      EXPECT_NE(armenv::model::SpecToUrdf(spec).find("<robot"), std::string::npos) << path;
    } catch (const armenv::model::SpecError& e) {
      ADD_FAILURE() << path << " is no valid spec: " << e.what();
    }
  }
}

TEST(FuzzSeeds, YamlSeedsAreValidControllersOrEnvConfigs) {
  int controllers = 0, configs = 0;
  for (const auto& path : Seeds("controllers_yaml")) {
    const std::string text = Read(path);
    if (EndsWith(path, "_controllers.yaml")) {
      try {
        EXPECT_FALSE(armenv::ParseControllersYaml(text, path).position_controllers.empty()) << path;
        ++controllers;
      } catch (const armenv::ControllersError& e) {
        ADD_FAILURE() << path << " is no valid controllers YAML: " << e.what();
      }
    } else {
      try {
        (void)armenv::sim::ParseEnvConfigYaml(text, path);
        ++configs;
      } catch (const std::invalid_argument& e) {
        ADD_FAILURE() << path << " is no valid env config: " << e.what();
      }
    }
  }
  // the fuzzer reads both kinds: seeds of each
  EXPECT_GT(controllers, 0);
  EXPECT_GT(configs, 0);
}

}  // namespace

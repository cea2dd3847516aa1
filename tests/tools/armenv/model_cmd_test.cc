// `armenv model table` and `armenv model urdf` end to end: output, exit codes and error lines.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace {

const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr
};

// (shell arguments) => exit code and combined output of armenv
Result RunArmenv(const std::string& args, bool merge_stderr = true) {
  Result r;
  const std::string cmd = kArmenv + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string TempPath(const std::string& name) {
  return std::string(ARMENV_BINARY_DIR) + "/tests/model_cmd_test_" + std::to_string(getpid()) +
         "_" + name;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ModelCmdTest, TablePrintsTable5AndInconsistencies) {
  const Result r = RunArmenv("model table '" + kSpec + "' --gravity-samples 200");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* want : {"DH table", "H(3,4)", "H(0,5)", "170.667", "12.679", "0.651", "0.479",
                           "0.204", "57.906", "Inconsistencies", "fits mass 18.096",
                           "no uniform cylinder of density 1024", "link_01_link_02"}) {
    EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
  }
}

TEST(ModelCmdTest, TableJsonAtGivenQ) {
  const Result r = RunArmenv(
      "model table '" + kSpec + "' --json --gravity-samples 0 --q 1.5707963267948966,0,0,0,0",
      /*merge_stderr=*/false);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["robot"], "paper_arm5");
  ASSERT_EQ(j["transforms"].size(), 5u);
  ASSERT_EQ(j["links"].size(), 6u);
  // waist at 90°: the stretched arm's tool point is on +y
  EXPECT_NEAR(j["tool"]["position"][0].get<double>(), 0, 1e-12);
  EXPECT_NEAR(j["tool"]["position"][1].get<double>(), 2.65, 1e-12);
  EXPECT_NEAR(j["tool"]["position"][2].get<double>(), 1.2, 1e-12);
  EXPECT_NEAR(j["links"][2]["inertia_link_frame"][1][1].get<double>(), 12.679, 5e-4);
  bool found_link5 = false;
  for (const auto& c : j["reference_checks"]) {
    if (c["link"] == "link_05") {
      found_link5 = true;
      EXPECT_FALSE(c["mass_matches"].get<bool>());
      EXPECT_TRUE(c["inertia_matches"].get<bool>());
    }
  }
  EXPECT_TRUE(found_link5);
}

TEST(ModelCmdTest, WrongQCountIsAUsageError) {
  const Result r = RunArmenv("model table '" + kSpec + "' --q 1,2");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("expected 5 joint values, got 2"), std::string::npos) << r.out;
}

TEST(ModelCmdTest, UrdfWritesTheCommittedFile) {
  const std::string out = TempPath("arm.urdf");
  const Result r = RunArmenv("model urdf '" + kSpec + "' -o '" + out + "'");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(ReadFile(out),
            ReadFile(std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.urdf"));
  std::remove(out.c_str());
}

TEST(ModelCmdTest, UrdfOutputIsLocaleIndependent) {
  // a decimal-comma locale, when installed, must not change a byte
  const std::string a = TempPath("c.urdf"), b = TempPath("de.urdf");
  ASSERT_EQ(RunArmenv("model urdf '" + kSpec + "' -o '" + a + "'").code, 0);
  ASSERT_EQ(std::system(("LC_ALL=de_DE.UTF-8 LANG=de_DE.UTF-8 " + kArmenv + " model urdf '" +
                         kSpec + "' -o '" + b + "' 2>/dev/null")
                            .c_str()),
            0);
  EXPECT_EQ(ReadFile(a), ReadFile(b));
  std::remove(a.c_str());
  std::remove(b.c_str());
}

TEST(ModelCmdTest, UsageAndInputErrors) {
  // missing -o: usage (2)
  EXPECT_EQ(RunArmenv("model urdf '" + kSpec + "'").code, 2);
  // missing file: invalid input (1), named
  Result r = RunArmenv("model urdf /nonexistent.yaml -o /dev/null");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("/nonexistent.yaml"), std::string::npos) << r.out;
  // a bad spec: one line naming file, line and field
  const std::string bad = TempPath("bad.yaml");
  {
    std::ofstream f(bad);
    f << "name: x\njoints:\n  - name: j\n    type: revolute\n"
         "    dh: {a: 1, alpha: 0, d: 0, theta_offset: 0}\n"
         "    limits: {lower: -1, upper: 1, velocity: 1, effort: -5}\n"
         "links:\n  - name: a\n    shapes: [{sphere: {radius: 1}, density: 1}]\n"
         "  - name: b\n    shapes: [{sphere: {radius: 1}, density: 1}]\n";
  }
  for (const char* sub : {"model urdf", "model table"}) {
    r = RunArmenv(std::string(sub) + " '" + bad + "' -o /dev/null");
    if (std::string(sub) == "model table") r = RunArmenv(std::string(sub) + " '" + bad + "'");
    EXPECT_EQ(r.code, 1) << sub << ": " << r.out;
    EXPECT_NE(r.out.find(bad + ":6:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("joints[0].limits.effort"), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  std::remove(bad.c_str());
}

TEST(ModelCmdTest, HugeValuesArePrintedCorrectlyNeverAsGarbage) {
  // fixed-point text of 1e62 and beyond overflows to_chars' buffer: the table used to print
  // the uninitialised rest of it
  const std::string huge = TempPath("huge.yaml");
  {
    std::ofstream f(huge);
    f << "name: huge\njoints:\n  - name: j\n    type: revolute\n"
         "    dh: {a: 1e62, alpha: 0, d: -3.5e100, theta_offset: 0}\n"
         "    limits: {lower: -1, upper: 1, velocity: 1, effort: 1e300}\n"
         "links:\n  - name: a\n    shapes: [{sphere: {radius: 1}, mass: 1e70}]\n"
         "  - name: b\n    shapes: [{sphere: {radius: 1}, mass: 1e70}]\n";
  }
  const Result r = RunArmenv("model table '" + huge + "' --gravity-samples 10");
  ASSERT_EQ(r.code, 0) << r.out;
  for (unsigned char c : r.out) {
    ASSERT_TRUE(c == '\n' || (c >= 0x20 && c < 0x7f)) << "byte " << int(c) << " in\n" << r.out;
  }
  // the DH row: joint j's a and d read back exactly
  std::istringstream lines(r.out);
  std::string line;
  bool found = false;
  while (std::getline(lines, line)) {
    std::istringstream tokens(line);
    std::string i, name, type, a, alpha, d;
    if (!(tokens >> i >> name >> type >> a >> alpha >> d) || i != "1" || name != "j") continue;
    found = true;
    EXPECT_EQ(std::stod(a), 1e62) << line;
    EXPECT_EQ(std::stod(d), -3.5e100) << line;
  }
  EXPECT_TRUE(found) << r.out;
  EXPECT_NE(r.out.find("1e+300"), std::string::npos) << "the effort limit\n" << r.out;
  std::remove(huge.c_str());
}

TEST(ModelCmdTest, ALongChainIsTabulated) {
  // the gravity search is linear in the joints per pose (it was quadratic): 300 joints and the
  // default 4000 poses finish well inside the test's time (timings: docs/urdf2mjcf.md "Scale")
  constexpr int kJoints = 300;
  const std::string chain = TempPath("chain.yaml");
  {
    std::ofstream f(chain);
    f << "name: chain\njoints:\n";
    for (int i = 0; i < kJoints; ++i) {
      f << "  - name: j" << i << "\n    type: " << (i % 3 == 2 ? "prismatic" : "revolute")
        << "\n    dh: {a: 0.1, alpha: 0.3, d: 0.05, theta_offset: 0}\n"
           "    limits: {lower: -1, upper: 1, velocity: 1, effort: 10}\n";
    }
    f << "links:\n";
    for (int i = 0; i <= kJoints; ++i) {
      f << "  - name: l" << i << "\n    shapes: [{sphere: {radius: 0.01}, mass: 0.1}]\n";
    }
  }
  const Result r = RunArmenv("model table '" + chain + "' --json", /*merge_stderr=*/false);
  ASSERT_EQ(r.code, 0) << r.out.substr(0, 2000);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["gravity"].size(), static_cast<size_t>(kJoints));
  // the last (prismatic) joint holds one link of 0.1 kg, at most 1.1 m from its axis: at most
  // m g 1.2; the second (the first whose axis is not vertical) carries nearly the whole chain
  EXPECT_LE(j["gravity"][kJoints - 1]["worst_torque"].get<double>(), 0.1 * 9.81 * 1.2);
  EXPECT_GT(j["gravity"][1]["worst_torque"].get<double>(),
            j["gravity"][kJoints - 1]["worst_torque"].get<double>());
  std::remove(chain.c_str());
}

TEST(ModelCmdTest, DrawWritesAReproducibleDrawnArm) {
  const std::string draws = TempPath("draws.yaml");
  std::ofstream(draws) << "dh_a: {scale: {uniform: [0.9, 1.1]}}\n"
                          "density: {scale: {log_uniform: [0.8, 1.25]}}\n";
  const std::string a = TempPath("a.urdf"), b = TempPath("b.urdf"), c = TempPath("c.urdf");
  const Result ra = RunArmenv("model draw '" + kSpec + "' --draws " + draws + " --seed 4 -o " + a);
  ASSERT_EQ(ra.code, 0) << ra.out;
  EXPECT_NE(ra.out.find("joints[1].dh.a "), std::string::npos) << ra.out;
  EXPECT_NE(ra.out.find("link_02 mass "), std::string::npos) << ra.out;
  ASSERT_EQ(RunArmenv("model draw '" + kSpec + "' --draws " + draws + " --seed 4 -o " + b).code, 0);
  ASSERT_EQ(RunArmenv("model draw '" + kSpec + "' --draws " + draws + " --seed 5 -o " + c).code, 0);
  EXPECT_EQ(ReadFile(a), ReadFile(b));
  EXPECT_NE(ReadFile(a), ReadFile(c));
  EXPECT_NE(ReadFile(a), RunArmenv("model urdf '" + kSpec + "' -o -", false).out);
  // a bad draws file: one line naming it, exit 1; no --draws: usage, exit 2
  std::ofstream(draws) << "dh_b: {scale: {uniform: [1, 2]}}\n";
  const Result bad = RunArmenv("model draw '" + kSpec + "' --draws " + draws + " -o " + a);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("draws.yaml:1: unknown key 'dh_b'"), std::string::npos) << bad.out;
  EXPECT_EQ(RunArmenv("model draw '" + kSpec + "' -o " + a).code, 2);
  for (const auto& f : {draws, a, b, c}) std::remove(f.c_str());
}

}  // namespace

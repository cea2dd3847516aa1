// URDF -> MJCF conversion speed: the corpus' 50-link PR2 (target < 100 ms) and the paper arm,
// whole pipeline and stage by stage; and scale: stars of 1k..10k links (target: 10k under 2 s
// without the compile check; time per link flat when conversion is linear), a serial chain,
// and `armenv model table`'s gravity search over a 2000-joint spec.
// Run by hand: build/bin/convert_bench (docs/urdf2mjcf.md "Scale" quotes it).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "mjcf/convert/convert.h"
#include "mjcf/convert/mjcf_writer.h"
#include "mjcf/convert/urdf_reader.h"
#include "mjcf/convert/urdf_to_mjcf.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/table.h"

namespace {

namespace fs = std::filesystem;
using namespace armenv::convert;

// () => the corpus' PR2, or "" when the corpus is absent
std::string Pr2Path() {
  std::string corpus;
  if (const char* env = std::getenv("ARMENV_URDF_CORPUS")) corpus = env;
  for (const fs::path& p :
       {fs::path(corpus), fs::path(ARMENV_SOURCE_DIR) / ".." / "shared" / "urdf_corpus",
        fs::path(ARMENV_SOURCE_DIR) / ".." / ".." / "shared" / "urdf_corpus"}) {
    const fs::path pr2 = p / "robot-assets" / "urdfs" / "robots" / "pr2" / "pr2.urdf";
    std::error_code ec;
    if (!p.empty() && fs::exists(pr2, ec)) return pr2.string();
  }
  return "";
}

ConvertOptions Pr2Options() {
  ConvertOptions o;
  o.discard_visuals = true;  // its visuals are DAE, which MuJoCo 2.2 cannot load
  o.use_ros_package_path = false;
  return o;
}

void BM_ConvertPr2(benchmark::State& state) {
  const std::string path = Pr2Path();
  if (path.empty()) {
    state.SkipWithError("URDF corpus not found (ARMENV_URDF_CORPUS or ../shared/urdf_corpus)");
    return;
  }
  const ConvertOptions o = Pr2Options();
  size_t bytes = 0;
  for (auto _ : state) {
    ConvertResult r = ConvertUrdfFile(path, o);
    bytes = r.mjcf.size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["mjcf_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_ConvertPr2)->Unit(benchmark::kMillisecond);

void BM_Pr2ReadOnly(benchmark::State& state) {
  const std::string path = Pr2Path();
  if (path.empty()) {
    state.SkipWithError("URDF corpus not found");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(ReadUrdfFile(path));
}
BENCHMARK(BM_Pr2ReadOnly)->Unit(benchmark::kMillisecond);

void BM_Pr2BuildAndWrite(benchmark::State& state) {
  const std::string path = Pr2Path();
  if (path.empty()) {
    state.SkipWithError("URDF corpus not found");
    return;
  }
  const ParsedUrdf urdf = ReadUrdfFile(path);
  const ConvertOptions o = Pr2Options();
  for (auto _ : state) benchmark::DoNotOptimize(WriteMjcf(BuildMjcfModel(urdf, o)));
}
BENCHMARK(BM_Pr2BuildAndWrite)->Unit(benchmark::kMillisecond);

void BM_ConvertPaperArm5(benchmark::State& state) {
  const std::string path = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.urdf";
  for (auto _ : state) benchmark::DoNotOptimize(ConvertUrdfFile(path, ConvertOptions{}));
}
BENCHMARK(BM_ConvertPaperArm5)->Unit(benchmark::kMillisecond);

// (links, chain?) => URDF text: a base with `links` - 1 children 0.2 m apart (a star), or a
// serial chain of `links` links; every link with an inertial and a collision box, every joint
// revolute
std::string SyntheticUrdf(int links, bool chain) {
  std::string text = "<robot name=\"synthetic\">\n";
  auto link = [&](const std::string& name) {
    text += "<link name=\"" + name +
            "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" "
            "izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><geometry><box "
            "size=\"0.1 0.1 0.1\"/></geometry></collision></link>\n";
  };
  link("l0");
  for (int i = 1; i < links; ++i) {
    const std::string name = "l" + std::to_string(i);
    link(name);
    text += "<joint name=\"j" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"" +
            (chain ? "l" + std::to_string(i - 1) : std::string("l0")) + "\"/><child link=\"" +
            name + "\"/><origin xyz=\"" + (chain ? std::string("0") : std::to_string(0.2 * i)) +
            " 0 0.1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" "
            "upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n";
  }
  return text + "</robot>\n";
}

// the whole conversion (read, build, write; no compile check) of a star; ns/link reported
void BM_ConvertStar(benchmark::State& state) {
  const int links = static_cast<int>(state.range(0));
  const std::string urdf = SyntheticUrdf(links, false);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ConvertUrdfString(urdf, "star.urdf", ".", ConvertOptions{}));
  }
  state.counters["links"] = links;
  state.counters["per_link"] = benchmark::Counter(
      links, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ConvertStar)
    ->Arg(1000)
    ->Arg(2500)
    ->Arg(5000)
    ->Arg(10000)
    ->Unit(benchmark::kMillisecond);

// a serial chain (deeper than MuJoCo loads beyond 96 links: this is the converter alone)
void BM_ConvertChain(benchmark::State& state) {
  const int links = static_cast<int>(state.range(0));
  const std::string urdf = SyntheticUrdf(links, true);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ConvertUrdfString(urdf, "chain.urdf", ".", ConvertOptions{}));
  }
  state.counters["links"] = links;
}
BENCHMARK(BM_ConvertChain)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

// the compile check (MuJoCo's own compiler) on a star, for comparison with the conversion
void BM_CompileCheckStar(benchmark::State& state) {
  const int links = static_cast<int>(state.range(0));
  const std::string mjcf =
      ConvertUrdfString(SyntheticUrdf(links, false), "star.urdf", ".", ConvertOptions{}).mjcf;
  for (auto _ : state) CheckCompiles(mjcf, "star.urdf");
  state.counters["links"] = links;
}
BENCHMARK(BM_CompileCheckStar)->Arg(250)->Arg(1000)->Unit(benchmark::kMillisecond);

// (joints) => a spec of a serial arm with that many joints
std::string SyntheticSpec(int joints) {
  std::string text = "name: chain\njoints:\n";
  for (int i = 0; i < joints; ++i) {
    text += "  - name: j" + std::to_string(i) +
            "\n    type: revolute\n    dh: {a: 0.1, alpha: 0.3, d: 0.05, theta_offset: 0}\n"
            "    limits: {lower: -1, upper: 1, velocity: 1, effort: 10}\n";
  }
  text += "links:\n";
  for (int i = 0; i <= joints; ++i) {
    text +=
        "  - name: l" + std::to_string(i) + "\n    shapes: [{sphere: {radius: 0.01}, mass: 0.1}]\n";
  }
  return text;
}

// `armenv model table`'s gravity search: one pose (q = 0) plus `samples` random ones
void BM_WorstGravityLoads(benchmark::State& state) {
  const int joints = static_cast<int>(state.range(0));
  const armenv::model::RobotSpec spec = armenv::model::ParseSpec(SyntheticSpec(joints));
  for (auto _ : state) benchmark::DoNotOptimize(armenv::model::WorstGravityLoads(spec, 100));
  state.counters["joints"] = joints;
}
BENCHMARK(BM_WorstGravityLoads)->Arg(200)->Arg(2000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

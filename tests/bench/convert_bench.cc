// URDF -> MJCF conversion speed: the corpus' 50-link PR2 (target < 100 ms) and the paper arm,
// whole pipeline and stage by stage. Run by hand: build/bin/convert_bench.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "mjcf/convert/convert.h"
#include "mjcf/convert/mjcf_writer.h"
#include "mjcf/convert/urdf_reader.h"
#include "mjcf/convert/urdf_to_mjcf.h"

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

}  // namespace

BENCHMARK_MAIN();

// armenv_consumer PREFIX/share/armenv/models: the installed libraries at work outside armenv.
//   armenv::model  the paper arm's spec => URDF, byte for byte the installed paper_arm5.urdf
//   armenv::sim    the paper arm's env stepped by the built-in pid-steps policy: finite
//                  observations, the arm moving towards the targets
//   armenv::net    discovery over memq:// with nobody announcing: "" once the wait is over
// Prints one line per check; exit 0 when all hold, 1 with the failed check named otherwise.
#include <armenv/model.h>
#include <armenv/net.h>
#include <armenv/sim.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

// the position targets are followed when, after kSteps (3 s), the summed joint distance to them
// is below this fraction of the initial one (measured: 0.02 on the paper arm)
constexpr double kMinApproach = 0.1;
constexpr int kSteps = 150;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int Fail(const char* what) {
  std::fprintf(stderr, "armenv_consumer: FAILED: %s\n", what);
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: armenv_consumer MODELS_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];

  // armenv::model
  armenv::model::UrdfOptions urdf_options;
  urdf_options.source_name = "paper_arm5.yaml";
  const std::string urdf = armenv::model::SpecToUrdf(
      armenv::model::LoadSpecFile(dir + "/paper_arm5.yaml"), urdf_options);
  if (urdf != ReadFile(dir + "/paper_arm5.urdf")) return Fail("spec => URDF differs from the file");
  std::printf("armenv_consumer: model: spec => URDF of %zu bytes, as installed\n", urdf.size());

  // armenv::sim
  auto arm = armenv::sim::ArmModel::Load(
      dir + "/paper_arm5.xml", dir + "/paper_arm5_controllers.yaml", armenv::sim::EnvConfig());
  armenv::sim::Env env(arm);
  env.Reset(3);
  const armenv::sim::ActionSpec& spec = arm->action_spec(armenv::sim::ActionMode::kPosition);
  armenv::sim::BuiltinActor actor(armenv::sim::BuiltinPolicy::kPidSteps, spec.low.data(),
                                  spec.high.data(), arm->nu());
  std::vector<double> target(arm->nu());
  actor.Act(armenv::sim::kPidStepsPeriod, nullptr, target.data());  // the "up" targets
  auto distance = [&] {
    double d = 0;
    for (int k = 0; k < arm->nu(); ++k) {
      d += std::abs(env.data()->qpos[arm->joints()[k].qpos_adr] - target[k]);
    }
    return d;
  };
  const double before = distance();
  for (int k = 0; k < kSteps; ++k) {
    (void)env.Step(armenv::sim::ActionMode::kPosition, target);
    for (double v : env.Observe()) {
      if (!std::isfinite(v)) return Fail("a non-finite observation");
    }
  }
  const double after = distance();
  std::printf("armenv_consumer: sim: %d pid-steps steps, distance to the targets %.4f -> %.4f\n",
              kSteps, before, after);
  if (!(after < kMinApproach * before)) return Fail("the arm did not follow the position targets");

  // armenv::net
  armenv::net::LcmTransport memq("memq://");
  if (!armenv::net::DiscoverServer(&memq, 100, armenv::net::AuthKey()).empty()) {
    return Fail("a server discovered on an empty bus");
  }
  std::printf("armenv_consumer: net: no server on an empty memq:// bus, as expected\n");
  std::printf("armenv_consumer: all checks passed\n");
  return 0;
}

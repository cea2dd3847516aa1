// `armenv model urdf SPEC -o OUT.urdf` and `armenv model table SPEC [--q ...] [--json]`:
// flag parsing and printing only; the work is in mjcf/model and env/kinematics.
#include <cstdio>
#include <fstream>
#include <string>

#include "mjcf/model/spec.h"
#include "mjcf/model/urdf_writer.h"
#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;

// (path) => the file name after the last '/', so the banner does not depend on the cwd
std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

int RunUrdf(int argc, char** argv, int first) {
  std::string spec_path, out_path;
  armenv::cli::FlagParser flags("armenv model urdf", "armenv model urdf SPEC -o OUT.urdf");
  flags.AddPositional("SPEC", &spec_path, "robot spec YAML");
  flags.AddString("out", &out_path, "(-o) output URDF file ('-' for stdout)");
  int rc = 0;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (out_path.empty()) return flags.UsageError("missing -o OUT.urdf");

  // spec => URDF text
  armenv::model::RobotSpec spec;
  try {
    spec = armenv::model::LoadSpecFile(spec_path);
  } catch (const armenv::model::SpecError& e) {
    std::fprintf(stderr, "armenv model urdf: %s\n", e.what());
    return kExitInvalidInput;
  }
  armenv::model::UrdfOptions options;
  options.source_name = BaseName(spec_path);
  const std::string urdf = armenv::model::SpecToUrdf(spec, options);

  // write
  if (out_path == "-") {
    std::fwrite(urdf.data(), 1, urdf.size(), stdout);
    return kExitOk;
  }
  std::ofstream out(out_path, std::ios::binary);
  out << urdf;
  out.close();
  if (!out) {
    std::fprintf(stderr, "armenv model urdf: %s: cannot write\n", out_path.c_str());
    return kExitInvalidInput;
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("model urdf", "write the URDF of a robot spec", RunUrdf);

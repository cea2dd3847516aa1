// urdf2mjcf IN.urdf [-o OUT.xml] [options]: converts a URDF into a simulation-ready MJCF.
// Never prompts. Errors are one line on stderr naming the file, the element and the line where
// known; exit 1 on invalid input, 2 on a usage error.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "base/mujoco/mujoco_handles.h"
#include "mjcf/controllers/ros_controllers.h"
#include "mjcf/convert/convert.h"
#include "mjcf/convert/mesh_files.h"
#include "tools/common/flags.h"

namespace {

namespace fs = std::filesystem;
using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
using armenv::convert::ConvertError;
using armenv::convert::ConvertOptions;

constexpr const char* kProgram = "urdf2mjcf";

// (error text) => printed as the one error line; returns the exit code for invalid input
int InvalidInput(const std::string& text) {
  std::fprintf(stderr, "%s: error: %s\n", kProgram, text.c_str());
  return kExitInvalidInput;
}

// (path) => true when it names something that exists and is not a regular file (a device such
// as /dev/null, a FIFO, a socket): such a target is written in place, never renamed over
bool IsSpecialFile(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  return !ec && fs::exists(status) && !fs::is_regular_file(status);
}

// (path, text) => the text written into the existing special file `path` as it is
void WriteInPlace(const fs::path& path, const std::string& text) {
  if (fs::is_directory(path)) throw ConvertError(path.string(), 0, "", "is a directory");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw ConvertError(path.string(), 0, "", "cannot open the output file for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.flush();
  if (!out) throw ConvertError(path.string(), 0, "", "cannot write the output file");
}

// (path, text, temporary next to it) => the regular file `path` replaced atomically: the text
// goes into the temporary, which takes the old file's permission bits and is renamed over it
void WriteFileAtomically(const fs::path& path, const std::string& text, const fs::path& temp) {
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw ConvertError(path.string(), 0, "", "cannot open the output file for writing");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(temp, ec);
      throw ConvertError(path.string(), 0, "", "cannot write the output file");
    }
  }
  std::error_code ec;
  const fs::file_status old = fs::status(path, ec);
  if (!ec && fs::is_regular_file(old)) fs::permissions(temp, old.permissions(), ec);
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw ConvertError(path.string(), 0, "", "cannot rename the output file into place");
  }
}

int Run(int argc, char** argv) {
  armenv::cli::FlagParser flags(kProgram, "urdf2mjcf IN.urdf [-o OUT.xml] [options]");
  std::string input, output, actuators = "motor", controllers, integrator = "Euler";
  std::vector<std::string> package_paths;
  std::vector<double> gravity{0, 0, -9.81};
  ConvertOptions options;
  bool no_grip_contacts = false;
  bool no_sensors = false, no_check = false, quiet = false, no_ros_package_path = false;
  flags.AddPositional("IN.urdf", &input, "the URDF to convert");
  flags.AddString("out", &output, "output MJCF file (-o); default: standard output");
  flags.AddBool("fuse-fixed", &options.fuse_fixed,
                "fuse links attached by fixed joints into their parent body (default: keep each "
                "as its own body)");
  flags.AddBool("inertia-from-geometry", &options.inertia_from_geometry,
                "give links without <inertial> one computed from their collision boxes, "
                "cylinders and spheres (default: a moving link without <inertial> is an error)");
  flags.AddDouble("density", &options.geometry_density,
                  "density for --inertia-from-geometry, kg/m^3 (default 1000)");
  flags.AddDouble("bound-mass", &options.bound_mass,
                  "lower bound on every body's mass, kg, as MuJoCo's boundmass (default 0: off); "
                  "with --bound-inertia, a moving link without <inertial> gets these");
  flags.AddDouble("bound-inertia", &options.bound_inertia,
                  "lower bound on every body's principal moments of inertia, kg.m^2, as MuJoCo's "
                  "boundinertia (default 0: off)");
  flags.AddBool("discard-visuals", &options.discard_visuals,
                "drop <visual> geometry (default: keep it, in group 2, colliding with nothing)");
  flags.AddString("actuators", &actuators,
                  "motor (torque, control range +-effort; default), position (MuJoCo's position "
                  "servo, --kp) or none");
  flags.AddDouble("kp", &options.position_kp, "position servo gain for --actuators position (100)");
  flags.AddBool("no-sensors", &no_sensors,
                "write no sensors (default: jointpos and jointvel per joint, actuatorfrc per "
                "actuator)");
  flags.AddString("controllers", &controllers,
                  "ros_control YAML whose PID gains are recorded as custom numerics");
  flags.AddRepeated("package-path", &package_paths,
                    "folder holding ROS packages for package:// meshes (repeatable; ':' lists "
                    "allowed); ROS_PACKAGE_PATH is searched after these");
  flags.AddBool("no-ros-package-path", &no_ros_package_path, "ignore ROS_PACKAGE_PATH");
  flags.AddDouble("timestep", &options.sim.timestep, "physics timestep, s (default 0.001)");
  flags.AddString("integrator", &integrator, "Euler (default), RK4 or implicit");
  flags.AddDoubleList("gravity", &gravity, "gravity vector, m/s^2 (default 0,0,-9.81)");
  flags.AddBool("no-grip-contacts", &no_grip_contacts,
                "leave a gripper's pads (links of a slide joint and its mimic) and the solver at "
                "MuJoCo's contact defaults (default: the grasp settings, docs/env.md \"Grasp "
                "physics\")");
  flags.AddDouble("mimic-timeconst", &options.mimic_timeconst,
                  "time constant of the mimic joints' equality constraints, s (default 0: twice "
                  "the timestep, with solimp 0.98 0.99; < 0: MuJoCo's defaults)");
  flags.AddInt("nconmax", &options.sim.nconmax,
               "contacts MuJoCo preallocates (default: max(100, 10 per collision geom), at most "
               "500)");
  flags.AddInt("njmax", &options.sim.njmax,
               "constraint rows MuJoCo preallocates (default: max(500, 4 per contact + 2 per "
               "joint + 6 per mimic), at most 3000)");
  flags.AddBool("floating-base", &options.floating_base, "put a free joint on the root link");
  flags.AddString("prefix", &options.name_prefix, "prefix for every MJCF name");
  flags.AddBool("exclude-adjacent-contacts", &options.exclude_adjacent_contacts,
                "exclude contacts between the bodies of each joint's parent and child links");
  std::string collision_shapes = "urdf";
  flags.AddString("collision-shapes", &collision_shapes,
                  "urdf (default: as the URDF has them) or capsule (every collision cylinder a "
                  "capsule of the same radius and half-length)");
  flags.AddBool("prune-collisions", &options.prune.enabled,
                "sample configurations within the joint limits and exclude the body pairs that "
                "never touch, always touch, or are adjacent (MoveIt-style self-collision matrix)");
  flags.AddInt("samples", &options.prune.samples,
               "configurations --prune-collisions samples, besides the rest pose (default 10000)");
  flags.AddBool("contact-pairs", &options.prune.explicit_pairs,
                "with --prune-collisions: write the kept pairs as explicit <contact><pair>s and "
                "set collision=\"predefined\" (MuJoCo skips its broadphase; geoms added later "
                "collide with nothing unless paired)");
  long long prune_seed = 1;
  flags.AddInt64("seed", &prune_seed, "seed of the --prune-collisions sampler (default 1)");
  flags.AddString("model-name", &options.model_name, "MJCF model name (default: the robot's)");
  flags.AddBool("no-check", &no_check,
                "skip compiling the result in MuJoCo (default: compile it and report failures)");
  flags.AddBool("quiet", &quiet, "print no warnings");
  int exit_code = kExitOk;
  if (!flags.Parse(argc, argv, 1, &exit_code)) return exit_code;

  // option values
  if (actuators == "motor") {
    options.actuators = armenv::convert::ActuatorPolicy::kMotor;
  } else if (actuators == "position") {
    options.actuators = armenv::convert::ActuatorPolicy::kPosition;
  } else if (actuators == "none") {
    options.actuators = armenv::convert::ActuatorPolicy::kNone;
  } else {
    return flags.UsageError("--actuators: expected motor, position or none, got '" + actuators +
                            "'");
  }
  if (gravity.size() != 3) {
    return flags.UsageError("--gravity: expected 3 numbers, got " + std::to_string(gravity.size()));
  }
  options.sim.gravity = {gravity[0], gravity[1], gravity[2]};
  options.sim.integrator = integrator;
  if (integrator != "Euler" && integrator != "RK4" && integrator != "implicit") {
    return flags.UsageError("--integrator: expected Euler, RK4 or implicit, got '" + integrator +
                            "'");
  }
  if (!(options.sim.timestep > 0)) return flags.UsageError("--timestep: must be positive");
  options.grip.enabled = !no_grip_contacts;
  if (!std::isfinite(options.mimic_timeconst)) {
    return flags.UsageError("--mimic-timeconst: must be a finite number");
  }
  if (flags.Given("nconmax") && options.sim.nconmax <= 0) {
    return flags.UsageError("--nconmax: must be positive");
  }
  if (flags.Given("njmax") && options.sim.njmax <= 0) {
    return flags.UsageError("--njmax: must be positive");
  }
  if (!(options.geometry_density > 0)) return flags.UsageError("--density: must be positive");
  if (!(options.bound_mass >= 0)) return flags.UsageError("--bound-mass: must be >= 0");
  if (!(options.bound_inertia >= 0)) return flags.UsageError("--bound-inertia: must be >= 0");
  if (!(options.position_kp > 0)) return flags.UsageError("--kp: must be positive");
  if (flags.Given("density") && !options.inertia_from_geometry) {
    return flags.UsageError("--density needs --inertia-from-geometry");
  }
  if (flags.Given("kp") && options.actuators != armenv::convert::ActuatorPolicy::kPosition) {
    return flags.UsageError("--kp needs --actuators position");
  }
  if (collision_shapes == "capsule") {
    options.collision_shapes = armenv::convert::CollisionShapes::kCapsule;
  } else if (collision_shapes != "urdf") {
    return flags.UsageError("--collision-shapes: expected urdf or capsule, got '" +
                            collision_shapes + "'");
  }
  if ((flags.Given("samples") || flags.Given("seed") || flags.Given("contact-pairs")) &&
      !options.prune.enabled) {
    return flags.UsageError("--samples, --seed and --contact-pairs need --prune-collisions");
  }
  if (options.prune.samples < 1 || options.prune.samples > armenv::convert::kMaxPruneSamples) {
    return flags.UsageError("--samples: must be 1.." +
                            std::to_string(armenv::convert::kMaxPruneSamples) + ", got " +
                            std::to_string(options.prune.samples));
  }
  if (prune_seed < 0) return flags.UsageError("--seed: must not be negative");
  options.prune.seed = static_cast<uint64_t>(prune_seed);
  if (!controllers.empty()) options.controllers = armenv::LoadControllersFile(controllers);
  for (const std::string& list : package_paths) {
    for (const std::string& p : armenv::convert::SplitPathList(list)) {
      options.package_paths.push_back(p);
    }
  }
  options.use_ros_package_path = !no_ros_package_path;
  options.banner = std::string("generated by urdf2mjcf ") + ARMENV_VERSION + " from " +
                   fs::path(input).filename().string() + ", do not edit";

  // mesh paths are written relative to the output file; a special file (/dev/null, a FIFO)
  // is written in place like standard output, with absolute mesh paths
  fs::path out_path, temp_path;
  const bool in_place = !output.empty() && IsSpecialFile(output);
  if (!output.empty() && !in_place) {
    // a symlink to a regular file: replace the file it points to, keep the link
    std::error_code ec;
    out_path = fs::exists(output, ec) ? fs::canonical(output, ec) : fs::path(output);
    if (ec) out_path = output;
    fs::path dir = fs::absolute(out_path, ec).parent_path();
    options.mesh_base_directory = dir.string();
    temp_path = dir / ("." + out_path.filename().string() + ".urdf2mjcf.tmp");
  }

  armenv::convert::ConvertResult result = armenv::convert::ConvertUrdfFile(input, options);
  if (!quiet) {
    for (const std::string& w : result.warnings) {
      std::fprintf(stderr, "%s: warning: %s\n", kProgram, w.c_str());
    }
  }

  if (output.empty() || in_place) {
    if (!no_check) armenv::convert::CheckCompiles(result.mjcf, input);
    if (in_place) {
      WriteInPlace(output, result.mjcf);
      return kExitOk;
    }
    std::fwrite(result.mjcf.data(), 1, result.mjcf.size(), stdout);
    return std::fflush(stdout) == 0 ? kExitOk : InvalidInput("cannot write to standard output");
  }
  // the temporary file sits next to the output so relative mesh paths resolve when compiling
  {
    std::ofstream tmp(temp_path, std::ios::binary | std::ios::trunc);
    if (!tmp) throw ConvertError(output, 0, "", "cannot open the output folder for writing");
    tmp.write(result.mjcf.data(), static_cast<std::streamsize>(result.mjcf.size()));
  }
  if (!no_check) {
    try {
      armenv::convert::CheckCompiles(result.mjcf, input, temp_path.string());
    } catch (const ConvertError& e) {
      std::error_code ec;
      fs::remove(temp_path, ec);
      // a message naming the temporary, which is gone now, names the output instead
      std::string what = e.what();
      for (size_t at; (at = what.find(temp_path.string())) != std::string::npos;) {
        what.replace(at, temp_path.string().size(), out_path.string());
      }
      throw std::runtime_error(what);
    }
  }
  WriteFileAtomically(out_path, result.mjcf, temp_path);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // every failure is one line and a non-zero exit, never a crash
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    return InvalidInput(e.what());
  }
}

// `armenv model urdf SPEC -o OUT.urdf` and `armenv model table SPEC [--q ...] [--json]`:
// flag parsing and printing only; the work is in mjcf/model and base/kinematics.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/io/text_io.h"
#include "base/kinematics/dh.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/spec_draw.h"
#include "mjcf/model/table.h"
#include "mjcf/model/urdf_writer.h"
#include "tools/common/command.h"
#include "tools/common/eigen_json.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
using armenv::cli::MatrixJson;
using armenv::cli::VectorJson;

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

// armenv model draw: one arm drawn from a spec (spec_draw.h) through the same pipeline
int RunDraw(int argc, char** argv, int first) {
  std::string spec_path, draws_path, out_path;
  long long seed = 0;
  armenv::cli::FlagParser flags("armenv model draw",
                                "armenv model draw SPEC --draws FILE [--seed S] -o OUT.urdf");
  flags.AddPositional("SPEC", &spec_path, "robot spec YAML");
  flags.AddString("draws", &draws_path,
                  "distributions on DH lengths, shape sizes and densities (docs/spec_and_model.md "
                  "\"armenv model draw\")");
  flags.AddInt64("seed", &seed, "seed of the draws (default 0): the same seed, the same arm");
  flags.AddString("out", &out_path, "(-o) output URDF file ('-' for stdout)");
  int rc = 0;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (out_path.empty()) return flags.UsageError("missing -o OUT.urdf");
  if (draws_path.empty()) return flags.UsageError("missing --draws FILE");
  armenv::model::RobotSpec drawn;
  std::vector<armenv::model::DrawnValue> values;
  try {
    const armenv::model::RobotSpec spec = armenv::model::LoadSpecFile(spec_path);
    const armenv::model::SpecDraws draws = armenv::model::LoadSpecDrawsFile(draws_path);
    drawn = armenv::model::DrawSpec(spec, draws, static_cast<uint64_t>(seed), &values);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armenv model draw: %s\n", e.what());
    return kExitInvalidInput;
  }
  armenv::model::UrdfOptions options;
  options.source_name =
      BaseName(spec_path) + " drawn by " + BaseName(draws_path) + " seed " + std::to_string(seed);
  const std::string urdf = armenv::model::SpecToUrdf(drawn, options);
  // the drawn values and the links' resulting masses on stderr, the URDF where asked
  for (const auto& [what, v] : values) {
    std::fprintf(stderr, "%s %s\n", what.c_str(), armenv::FormatDouble(v).c_str());
  }
  for (const auto& link : drawn.links) {
    if (link.shapes.empty()) continue;
    const armenv::model::MassProperties mp = armenv::model::LinkMassProperties(link);
    std::fprintf(stderr, "%s mass %s\n", link.name.c_str(), armenv::FormatDouble(mp.mass).c_str());
  }
  if (out_path == "-") {
    std::fwrite(urdf.data(), 1, urdf.size(), stdout);
    return kExitOk;
  }
  std::ofstream out(out_path, std::ios::binary);
  out << urdf;
  out.close();
  if (!out) {
    std::fprintf(stderr, "armenv model draw: %s: cannot write\n", out_path.c_str());
    return kExitInvalidInput;
  }
  return kExitOk;
}

// gravity torques below this are rounding noise of a joint that carries no load, N·m
constexpr double kNoLoad = 1e-9;

// (value, digits) => fixed-point text, locale-independent, correct at any magnitude;
// "-0.000" printed as "0.000"
std::string Fixed(double v, int digits) { return armenv::FormatFixed(v, digits); }

// (text, width) => right-aligned in `width` columns
std::string Pad(const std::string& text, size_t width) {
  return text.size() >= width ? text : std::string(width - text.size(), ' ') + text;
}

std::string Row3(const Eigen::Vector3d& v, int digits, size_t width) {
  return Pad(Fixed(v(0), digits), width) + Pad(Fixed(v(1), digits), width) +
         Pad(Fixed(v(2), digits), width);
}

// tensor entries in URDF order: xx yy zz xy xz yz
std::string Tensor(const Eigen::Matrix3d& m, int digits, size_t width) {
  return Pad(Fixed(m(0, 0), digits), width) + Pad(Fixed(m(1, 1), digits), width) +
         Pad(Fixed(m(2, 2), digits), width) + Pad(Fixed(m(0, 1), digits), width) +
         Pad(Fixed(m(0, 2), digits), width) + Pad(Fixed(m(1, 2), digits), width);
}

int RunTable(int argc, char** argv, int first) {
  std::string spec_path;
  std::vector<double> q_values;
  bool json = false;
  int samples = 4000;
  armenv::cli::FlagParser flags("armenv model table",
                                "armenv model table SPEC [--q q1,...,qn] [--json]");
  flags.AddPositional("SPEC", &spec_path, "robot spec YAML");
  flags.AddDoubleList("q", &q_values, "joint values for the transforms (default all 0)");
  flags.AddBool("json", &json, "print JSON instead of tables");
  flags.AddInt("gravity-samples", &samples,
               "random poses searched for the worst gravity torque (default 4000)");
  int rc = 0;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (samples < 0) return flags.UsageError("--gravity-samples must be >= 0");

  armenv::model::RobotSpec spec;
  try {
    spec = armenv::model::LoadSpecFile(spec_path);
  } catch (const armenv::model::SpecError& e) {
    std::fprintf(stderr, "armenv model table: %s\n", e.what());
    return kExitInvalidInput;
  }
  const int n = static_cast<int>(spec.joints.size());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  if (flags.Given("q")) {
    if (static_cast<int>(q_values.size()) != n) {
      return flags.UsageError("--q: expected " + std::to_string(n) + " joint values, got " +
                              std::to_string(q_values.size()));
    }
    for (int i = 0; i < n; ++i) q(i) = q_values[i];
  }

  // everything the table shows, computed once
  const armenv::kinematics::DhChain chain = armenv::model::ChainFromSpec(spec);
  const auto frames = armenv::kinematics::LinkFrames(chain, q);
  const auto rows = armenv::model::LinkInertiaTable(spec);
  const auto checks = armenv::model::CheckReferences(spec);
  const auto loads = armenv::model::WorstGravityLoads(spec, samples);
  std::optional<Eigen::Vector3d> tool;
  if (spec.tool) tool = frames[spec.tool->link_index] * spec.tool->xyz;

  if (json) {
    nlohmann::json out;
    out["robot"] = spec.name;
    out["spec"] = spec_path;
    out["q"] = VectorJson(q);
    for (int i = 0; i < n; ++i) {
      const auto& j = spec.joints[i];
      out["dh"].push_back({{"joint", j.name},
                           {"type", armenv::model::JointTypeName(j.type)},
                           {"a", j.dh.a},
                           {"alpha", j.dh.alpha},
                           {"d", j.dh.d},
                           {"theta_offset", j.dh.theta_offset}});
      out["transforms"].push_back(
          {{"joint", j.name},
           {"H", MatrixJson(armenv::kinematics::JointTransform(chain.joints[i], q(i)).matrix())}});
    }
    out["H0n"] = MatrixJson(frames.back().matrix());
    if (tool) out["tool"] = {{"name", spec.tool->name}, {"position", VectorJson(*tool)}};
    for (const auto& r : rows) {
      out["links"].push_back({{"name", r.name},
                              {"mass", r.props.mass},
                              {"com", VectorJson(r.props.com)},
                              {"inertia_com", MatrixJson(r.props.inertia)},
                              {"inertia_link_frame", MatrixJson(r.inertia_origin)}});
    }
    out["reference_checks"] = nlohmann::json::array();
    for (const auto& c : checks) {
      nlohmann::json jc = {
          {"link", c.link},
          {"source", c.row.source},
          {"about",
           c.row.about == armenv::model::ReferenceRow::About::kCom ? "com" : "link_origin"},
          {"mass", c.mass},
          {"moments", VectorJson(c.moments)},
          {"mass_matches", c.mass_matches},
          {"inertia_matches", c.inertia_matches},
          {"findings", c.findings}};
      if (c.row.mass) jc["printed_mass"] = *c.row.mass;
      if (c.row.principal) jc["printed_moments"] = VectorJson(c.printed);
      out["reference_checks"].push_back(jc);
    }
    for (const auto& l : loads) {
      out["gravity"].push_back({{"joint", l.joint},
                                {"worst_torque", l.worst},
                                {"effort_limit", l.effort_limit},
                                {"at_q", VectorJson(l.worst_q)}});
    }
    std::printf("%s\n", out.dump(2).c_str());
    return kExitOk;
  }

  // DH table
  std::printf("robot %s (%s): %d joints, %d links\n\n", spec.name.c_str(), spec_path.c_str(), n,
              n + 1);
  std::printf(
      "DH table (standard: H(i-1,i) = Rz(theta) Tz(d) Tx(a) Rx(alpha), "
      "theta = theta_offset + q; m, rad)\n");
  std::printf("  %-2s %-20s %-11s%10s%10s%10s%14s\n", "i", "joint", "type", "a", "alpha", "d",
              "theta_offset");
  for (int i = 0; i < n; ++i) {
    const auto& j = spec.joints[i];
    std::printf("  %-2d %-20s %-11s%s%s%s%s\n", i + 1, j.name.c_str(),
                armenv::model::JointTypeName(j.type), Pad(Fixed(j.dh.a, 4), 10).c_str(),
                Pad(Fixed(j.dh.alpha, 4), 10).c_str(), Pad(Fixed(j.dh.d, 4), 10).c_str(),
                Pad(Fixed(j.dh.theta_offset, 4), 14).c_str());
  }

  // transforms
  std::printf("\nTransforms at q = [%s]\n", armenv::FormatDoubles(q.data(), n, ", ").c_str());
  for (int i = 0; i <= n; ++i) {
    const bool total = i == n;
    const Eigen::Matrix4d h =
        total ? frames.back().matrix()
              : armenv::kinematics::JointTransform(chain.joints[i], q(i)).matrix();
    if (total) {
      std::printf("  H(0,%d) = H(0,1) ... H(%d,%d)\n", n, n - 1, n);
    } else {
      std::printf("  H(%d,%d)  %s\n", i, i + 1, spec.joints[i].name.c_str());
    }
    for (int r = 0; r < 4; ++r) {
      std::printf("    [");
      for (int c = 0; c < 4; ++c) std::printf("%s", Pad(Fixed(h(r, c), 6), 11).c_str());
      std::printf(" ]\n");
    }
  }
  if (tool) {
    std::printf("  tool point '%s' in the base frame: %s\n", spec.tool->name.c_str(),
                Row3(*tool, 6, 11).c_str());
  }

  // link inertias in both conventions
  std::printf("\nLinks (DH link frames; kg, m, kg.m^2; tensors as xx yy zz xy xz yz)\n");
  std::printf("  %-10s%11s  %-30s\n", "link", "mass", "centre of mass");
  for (const auto& r : rows) {
    std::printf("  %-10s%s  %s\n", r.name.c_str(), Pad(Fixed(r.props.mass, 3), 11).c_str(),
                Row3(r.props.com, 4, 10).c_str());
    std::printf("  %-10s%11s  about com:        %s\n", "", "",
                Tensor(r.props.inertia, 3, 9).c_str());
    std::printf("  %-10s%11s  about link frame: %s\n", "", "",
                Tensor(r.inertia_origin, 3, 9).c_str());
  }

  // reference rows
  if (!checks.empty()) {
    std::printf(
        "\nAgainst the reference rows (principal moments, ascending; agreement = "
        "within half a unit of the last printed decimal)\n");
    std::printf("  %-10s %-9s %-12s%10s%10s  %-27s %-27s %s\n", "link", "source", "about", "mass",
                "printed", "moments", "printed", "match");
    for (const auto& c : checks) {
      const int dp = c.row.decimals;
      std::string match = std::string(c.mass_matches ? "mass" : "MASS DIFFERS") + ", " +
                          (c.inertia_matches ? "inertia" : "INERTIA DIFFERS");
      std::printf("  %-10s %-9s %-12s%s%s  %-27s %-27s %s\n", c.link.c_str(), c.row.source.c_str(),
                  c.row.about == armenv::model::ReferenceRow::About::kCom ? "com" : "link frame",
                  Pad(Fixed(c.mass, dp), 10).c_str(),
                  Pad(c.row.mass ? Fixed(*c.row.mass, dp) : "-", 10).c_str(),
                  Row3(c.moments, dp, 9).c_str(), Row3(c.printed, dp, 9).c_str(), match.c_str());
    }
    bool any = false;
    for (const auto& c : checks) {
      for (const auto& f : c.findings) {
        if (!any) std::printf("\nInconsistencies\n");
        any = true;
        std::printf("  %s (%s): %s\n", c.link.c_str(), c.row.source.c_str(), f.c_str());
      }
    }
  }

  // gravity against effort limits
  std::printf("\nStatic gravity torque, worst over q = 0 and %d random poses within the limits\n",
              samples);
  std::printf("  %-20s%12s%12s%8s\n", "joint", "worst", "effort", "ratio");
  for (const auto& l : loads) {
    std::printf("  %-20s%s%s%s\n", l.joint.c_str(), Pad(Fixed(l.worst, 1), 12).c_str(),
                Pad(Fixed(l.effort_limit, 1), 12).c_str(),
                Pad(l.worst > kNoLoad ? Fixed(l.effort_limit / l.worst, 2) + "x" : "-", 8).c_str());
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("model urdf", "write the URDF of a robot spec", RunUrdf);
ARMENV_COMMAND("model draw", "write the URDF of an arm drawn from a spec's distributions", RunDraw);
ARMENV_COMMAND("model table", "print a spec's DH table, transforms, link inertias and checks",
               RunTable);

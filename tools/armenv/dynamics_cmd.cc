// armenv model dynamics MODEL --q Q --qd QD --qdd QDD [--tau TAU] [--json]
// Prints the Lagrange-Euler terms, both inverse dynamics and the direct dynamics of a model at
// one state. Flag parsing and printing only; the work is in env/dynamics.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/io/text_io.h"
#include "env/dynamics/dynamics.h"
#include "env/dynamics/load.h"
#include "tools/common/command.h"
#include "tools/common/eigen_json.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
using armenv::cli::MatrixJson;
using armenv::cli::VectorJson;

// (flag name, text, expected count) => values; false with one error line on stderr otherwise
bool ParseVector(const std::string& flag, const std::string& text, int expected,
                 Eigen::VectorXd* out) {
  std::vector<double> values;
  std::string error;
  if (!armenv::ParseDoubleList(text, &values, &error)) {
    std::fprintf(stderr, "armenv model dynamics: --%s: not a number: '%s'\n", flag.c_str(),
                 error.c_str());
    return false;
  }
  if (static_cast<int>(values.size()) != expected) {
    std::fprintf(stderr,
                 "armenv model dynamics: --%s: expected %d values (one per joint), got %d\n",
                 flag.c_str(), expected, static_cast<int>(values.size()));
    return false;
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::fprintf(stderr, "armenv model dynamics: --%s: value %d is not finite\n", flag.c_str(),
                   static_cast<int>(i) + 1);
      return false;
    }
  }
  *out = Eigen::Map<const Eigen::VectorXd>(values.data(), expected);
  return true;
}

void PrintText(const nlohmann::json& j) {
  for (const auto& [key, value] : j.items()) {
    if (value.is_array() && !value.empty() && value[0].is_array()) {
      std::printf("%s:\n", key.c_str());
      for (const auto& row : value) {
        std::printf(" ");
        for (const auto& x : row)
          std::printf(" %14s", armenv::FormatDouble(x.get<double>()).c_str());
        std::printf("\n");
      }
    } else if (value.is_array()) {
      std::printf("%s:", key.c_str());
      for (const auto& x : value) {
        std::printf(" %s", x.is_string() ? x.get<std::string>().c_str()
                                         : armenv::FormatDouble(x.get<double>()).c_str());
      }
      std::printf("\n");
    } else {
      std::printf("%s: %s\n", key.c_str(), armenv::FormatDouble(value.get<double>()).c_str());
    }
  }
}

int RunDynamics(int argc, char** argv, int first) {
  namespace dyn = armenv::dynamics;
  std::string model_path, q_text, qd_text, qdd_text, tau_text;
  bool json = false;
  armenv::cli::FlagParser flags(
      "armenv model dynamics",
      "armenv model dynamics MODEL --q Q --qd QD --qdd QDD [--tau TAU] [--json]");
  flags.AddPositional("MODEL", &model_path, "robot spec (.yaml) or URDF (.urdf)");
  flags.AddString("q", &q_text, "joint positions, comma-separated, in the model's joint order");
  flags.AddString("qd", &qd_text, "joint velocities");
  flags.AddString("qdd", &qdd_text, "joint accelerations (for tau_rnea and tau_lagrange)");
  flags.AddString("tau", &tau_text, "joint torques for the direct dynamics (default: tau_rnea)");
  flags.AddBool("json", &json, "print one JSON object (otherwise readable text)");
  int rc;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  for (const char* name : {"q", "qd", "qdd"}) {
    if (!flags.Given(name)) return flags.UsageError(std::string("--") + name + " is required");
  }

  // model, then the state in its joint order
  const dyn::Model model = dyn::LoadModel(model_path);
  const int nv = model.nv();
  Eigen::VectorXd q, qd, qdd, tau;
  if (!ParseVector("q", q_text, nv, &q) || !ParseVector("qd", qd_text, nv, &qd) ||
      !ParseVector("qdd", qdd_text, nv, &qdd)) {
    return kExitInvalidInput;
  }
  const bool have_tau = flags.Given("tau");
  if (have_tau && !ParseVector("tau", tau_text, nv, &tau)) return kExitInvalidInput;

  // both inverse dynamics, the Lagrange-Euler terms, energies, direct dynamics
  dyn::Data data(model);
  dyn::Rnea(model, data, q, qd, qdd);
  const Eigen::VectorXd tau_rnea = data.tau;
  dyn::InverseDynamicsLagrange(model, data, q, qd, qdd);
  const Eigen::VectorXd tau_lagrange = data.tau;
  const Eigen::MatrixXd mass = data.M, coriolis = data.C;
  const Eigen::VectorXd gravity = data.g;
  const Eigen::VectorXd c = coriolis * qd;
  const double kinetic = dyn::KineticEnergy(model, data, q, qd);
  const double potential = dyn::PotentialEnergy(model, data, q);
  if (!dyn::ForwardDynamics(model, data, q, qd, have_tau ? tau : tau_rnea)) {
    std::fprintf(stderr, "armenv model dynamics: %s: mass matrix is singular at this q\n",
                 model_path.c_str());
    return kExitInvalidInput;
  }

  nlohmann::json out;
  out["joint_names"] = model.JointNames();
  out["M"] = MatrixJson(mass);
  out["C"] = MatrixJson(coriolis);
  out["g"] = VectorJson(gravity);
  out["c"] = VectorJson(c);
  out["tau_rnea"] = VectorJson(tau_rnea);
  out["tau_lagrange"] = VectorJson(tau_lagrange);
  out["qdd"] = VectorJson(data.qdd);
  out["kinetic_energy"] = kinetic;
  out["potential_energy"] = potential;
  if (json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    PrintText(out);
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("model dynamics",
               "D(q), C(q,qd), g(q), inverse (RNEA, Lagrange) and direct dynamics", RunDynamics);

// Identification from recorded motion (see fit.h).
#include "env/sysid/fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

namespace armenv::sysid {

namespace {

// (value) => 6 significant digits
std::string Short(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", v);
  return text;
}

// noise-equivalent bandwidth of the zero-phase filter, in cutoffs
constexpr double kNoiseBandwidth = 3 * M_PI / (8 * M_SQRT2);
// fewest steps a record must have
constexpr int kMinSteps = 10;
// a step this much longer or shorter than the median is a gap or a duplicate
constexpr double kGapRatio = 1.5;
constexpr double kShortRatio = 0.5;
// Levenberg-Marquardt: iterations, start damping, stop on a relative cost decrease below this
constexpr int kLmIterations = 2000;
constexpr double kLmStartDamping = 1e-3;
constexpr double kLmTolerance = 1e-14;
// the smallest residual standard deviation used to weigh the data, relative to the torque RMS
// (noise-free simulated data would otherwise make the data term numerically infinite)
constexpr double kSigmaFloor = 1e-7;
// the consistent refit's data term: its largest singular value against the prior's scale
constexpr double kDataGain = 1e4;
// ... and the prior's weight on the null space: small where a parameter enters a base
// parameter, so that consistency is sought by moving what the data cannot see before what they
// can; 1 on parameters that move no joint at all (they keep the prior's values)
constexpr double kNullPriorWeight = 1e-4;
// a refit body whose pseudo-inertia's eigenvalue ratio is below kInteriorRatio is blended
// kInteriorBlend towards the prior's
constexpr double kInteriorRatio = 1e-6;
constexpr double kInteriorBlend = 1e-3;
// a fitted body lighter than this fraction of the prior's means the data are not of this arm
constexpr double kVanishingMass = 1e-6;
// the refit's second start clips each pseudo-inertia's eigenvalues to this ratio of its largest
constexpr double kClipRatio = 1e-4;

// the 2nd-order Butterworth low-pass (bilinear transform, prewarped)
struct Biquad {
  double b0, b1, b2, a1, a2;
};

Biquad Butterworth(double cutoff, double rate) {
  const double k = std::tan(M_PI * cutoff / rate), k2 = k * k, r2 = std::sqrt(2.0);
  const double norm = 1 / (1 + r2 * k + k2);
  Biquad f;
  f.b0 = k2 * norm;
  f.b1 = 2 * f.b0;
  f.b2 = f.b0;
  f.a1 = 2 * (k2 - 1) * norm;
  f.a2 = (1 - r2 * k + k2) * norm;
  return f;
}

// (filter, series) => filtered in place, one pass, its state started at the first value
void FilterPass(const Biquad& f, std::vector<double>* x) {
  if (x->empty()) return;
  const double x0 = (*x)[0];
  double z1 = (1 - f.b0) * x0, z2 = (f.b2 - f.a2) * x0;
  for (double& v : *x) {
    const double in = v, out = f.b0 * in + z1;
    z1 = f.b1 * in - f.a1 * out + z2;
    z2 = f.b2 * in - f.a2 * out;
    v = out;
  }
}

// (filter, column, padding) => the column filtered forward and backward with odd-reflection
// padding at both ends
void FiltFilt(const Biquad& f, Eigen::Ref<Eigen::VectorXd> col, int pad) {
  const int n = static_cast<int>(col.size());
  pad = std::min(pad, n - 1);
  std::vector<double> x(n + 2 * pad);
  for (int i = 0; i < pad; ++i) {
    x[i] = 2 * col[0] - col[pad - i];
    x[n + pad + i] = 2 * col[n - 1] - col[n - 2 - i];
  }
  for (int i = 0; i < n; ++i) x[pad + i] = col[i];
  FilterPass(f, &x);
  std::reverse(x.begin(), x.end());
  FilterPass(f, &x);
  std::reverse(x.begin(), x.end());
  for (int i = 0; i < n; ++i) col[i] = x[pad + i];
}

// (log-Cholesky coordinates (10)) => the ten standard parameters (m, mc, I about the origin)
void PiFromTheta(const double* t, double* p) {
  Eigen::Matrix4d u = Eigen::Matrix4d::Zero();
  u(0, 0) = std::exp(t[1]);
  u(1, 1) = std::exp(t[2]);
  u(2, 2) = std::exp(t[3]);
  u(0, 1) = t[4];
  u(1, 2) = t[5];
  u(0, 2) = t[6];
  u(0, 3) = t[7];
  u(1, 3) = t[8];
  u(2, 3) = t[9];
  u(3, 3) = 1;
  u *= std::exp(t[0]);
  const Eigen::Matrix4d j = u * u.transpose();
  const Eigen::Matrix3d sigma = j.topLeftCorner<3, 3>();
  const Eigen::Matrix3d io = sigma.trace() * Eigen::Matrix3d::Identity() - sigma;
  dynamics::PackInertialParameters(j(3, 3), j.block<3, 1>(0, 3), io, p);
}

// (ten standard parameters) => the pseudo-inertia J (4 x 4)
Eigen::Matrix4d PseudoInertia(const double* p) {
  Eigen::Matrix3d io;
  io << p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9];
  Eigen::Matrix4d j;
  j.topLeftCorner<3, 3>() = 0.5 * io.trace() * Eigen::Matrix3d::Identity() - io;
  j.block<3, 1>(0, 3) = Eigen::Vector3d(p[1], p[2], p[3]);
  j.block<1, 3>(3, 0) = Eigen::Vector3d(p[1], p[2], p[3]).transpose();
  j(3, 3) = p[0];
  return j;
}

// (ten standard parameters, physically consistent) => log-Cholesky coordinates; false when J is
// not positive definite
bool ThetaFromPi(const double* p, double* t) {
  const Eigen::Matrix4d j = PseudoInertia(p);
  // J = U U^T, U upper: reverse the order, factor L L^T, reverse back
  Eigen::Matrix4d r = j.reverse();
  Eigen::LLT<Eigen::Matrix4d> llt(r);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix4d l = llt.matrixL();
  const Eigen::Matrix4d u = l.reverse();
  if (!(u(3, 3) > 0 && u(0, 0) > 0 && u(1, 1) > 0 && u(2, 2) > 0)) return false;
  const double e = u(3, 3);
  t[0] = std::log(e);
  t[1] = std::log(u(0, 0) / e);
  t[2] = std::log(u(1, 1) / e);
  t[3] = std::log(u(2, 2) / e);
  t[4] = u(0, 1) / e;
  t[5] = u(1, 2) / e;
  t[6] = u(0, 2) / e;
  t[7] = u(0, 3) / e;
  t[8] = u(1, 3) / e;
  t[9] = u(2, 3) / e;
  return true;
}

// the consistent refit's problem: residual of coordinates theta (per body the ten log-Cholesky
// coordinates, per joint term its square root)
struct Refit {
  int nv = 0;
  const dynamics::BaseParameters* base = nullptr;
  Eigen::MatrixXd data_factor;  // (r x r) |factor (beta - beta_ls)|^2 = the data term
  Eigen::MatrixXd null_prior;   // (13 nv x 13 nv) D^-1 P_null: the prior, on map's null space
  Eigen::VectorXd beta_ls, pi_prior;

  Eigen::VectorXd Pi(const Eigen::VectorXd& theta) const {
    Eigen::VectorXd pi(theta.size());
    for (int i = 0; i < nv; ++i) {
      PiFromTheta(theta.data() + dynamics::kInertialParams * i,
                  pi.data() + dynamics::kInertialParams * i);
    }
    const int joints = dynamics::kInertialParams * nv;
    pi.tail(theta.size() - joints) = theta.tail(theta.size() - joints).array().square().matrix();
    return pi;
  }
  Eigen::VectorXd Residual(const Eigen::VectorXd& theta) const {
    const Eigen::VectorXd pi = Pi(theta);
    Eigen::VectorXd r(base->rank + pi.size());
    r.head(base->rank) = data_factor * (base->map * pi - beta_ls);
    r.tail(pi.size()) = null_prior * (pi - pi_prior);
    return r;
  }
};

// (problem, coordinates) => d pi / d theta (13 nv x 13 nv): block diagonal, each body's 10 x 10
// block by central differences of PiFromTheta (well scaled, so accurate to ~1e-10), the joint
// terms 2 s
Eigen::MatrixXd PiJacobian(const Refit& p, const Eigen::VectorXd& theta) {
  const int n = static_cast<int>(theta.size());
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
  constexpr int k = dynamics::kInertialParams;
  for (int c = k * p.nv; c < n; ++c) d(c, c) = 2 * theta[c];
  for (int i = 0; i < p.nv; ++i) {
    for (int c = 0; c < k; ++c) {
      double up[k], down[k], t[k];
      for (int j = 0; j < k; ++j) t[j] = theta[k * i + j];
      const double h = 1e-6 * std::max(1.0, std::abs(t[c]));
      t[c] += h;
      PiFromTheta(t, up);
      t[c] -= 2 * h;
      PiFromTheta(t, down);
      for (int j = 0; j < k; ++j) d(k * i + j, k * i + c) = (up[j] - down[j]) / (2 * h);
    }
  }
  return d;
}

// (problem, start) => the coordinates minimising |residual|^2: Levenberg-Marquardt, each step
// the damped linear least-squares problem [J; sqrt(mu) D] step = [-r; 0] solved by QR (not the
// normal equations: the data and prior terms differ by many orders of magnitude)
Eigen::VectorXd Minimise(const Refit& p, Eigen::VectorXd theta) {
  Eigen::VectorXd r = p.Residual(theta);
  double cost = r.squaredNorm(), damping = kLmStartDamping;
  const int n = static_cast<int>(theta.size()), m = static_cast<int>(r.size());
  for (int it = 0; it < kLmIterations; ++it) {
    const Eigen::MatrixXd dpi = PiJacobian(p, theta);
    Eigen::MatrixXd jac(m, n);
    jac.topRows(p.base->rank) = p.data_factor * p.base->map * dpi;
    jac.bottomRows(n) = p.null_prior * dpi;
    const Eigen::VectorXd col = jac.colwise().norm().transpose().cwiseMax(1e-300);
    bool improved = false;
    for (int tries = 0; tries < 40 && !improved; ++tries) {
      Eigen::MatrixXd a(m + n, n);
      a.topRows(m) = jac;
      a.bottomRows(n) = std::sqrt(damping) * col.asDiagonal().toDenseMatrix();
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m + n);
      rhs.head(m) = -r;
      const Eigen::VectorXd step = a.colPivHouseholderQr().solve(rhs);
      const Eigen::VectorXd next = theta + step;
      const Eigen::VectorXd rn = p.Residual(next);
      const double cn = rn.squaredNorm();
      if (std::isfinite(cn) && cn < cost) {
        const double decrease = (cost - cn) / std::max(cost, 1e-300);
        theta = next;
        r = rn;
        cost = cn;
        damping = std::max(damping / 5, 1e-15);
        improved = true;
        if (decrease < kLmTolerance) return theta;
      } else {
        damping *= 4;
      }
    }
    if (!improved) break;
  }
  return theta;
}

}  // namespace

bool FitResult::well_identified(int j) const {
  return std::abs(beta_se[j]) <= kIdentifiedRelativeSe * std::abs(beta_ls[j]) &&
         contribution[j] >= kIdentifiedContribution;
}

Samples FirstSeconds(const Samples& samples, double seconds) {
  if (!(seconds > 0) || !std::isfinite(seconds)) {
    throw std::invalid_argument("a prefix of data must be > 0 s");
  }
  const double rows = std::floor(seconds / samples.dt + 1e-9);
  if (rows >= samples.rows()) return samples;
  Samples out = samples;
  const Eigen::Index n = static_cast<Eigen::Index>(rows);
  for (Eigen::MatrixXd* m : {&out.q, &out.qd, &out.qdd, &out.tau}) *m = m->topRows(n).eval();
  return out;
}

void AddSensorNoise(sim::RecordedEpisode* e, int nv, double qpos_noise, double qvel_noise,
                    double effort_fraction, const Eigen::VectorXd& effort_limit, uint64_t seed) {
  for (double level : {qpos_noise, qvel_noise, effort_fraction}) {
    if (!(level >= 0) || !std::isfinite(level)) {
      throw std::invalid_argument("sensor noise levels must be finite and >= 0");
    }
  }
  int offset = 0, qpos_at = -1, qvel_at = -1, effort_at = -1;
  for (const auto& [name, size] : e->fields) {
    int* at = name == "qpos"     ? &qpos_at
              : name == "qvel"   ? &qvel_at
              : name == "effort" ? &effort_at
                                 : nullptr;
    if (at) {
      if (size != nv) {
        throw std::invalid_argument("observation field " + name + " has " + std::to_string(size) +
                                    " values, the model has " + std::to_string(nv) + " joints");
      }
      *at = offset;
    }
    offset += size;
  }
  if (qpos_at < 0 || qvel_at < 0 || effort_at < 0) {
    throw std::invalid_argument("noise needs the qpos, qvel and effort fields");
  }
  if (effort_limit.size() != nv) throw std::invalid_argument("one effort limit per joint");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  for (size_t t = 0; (t + 1) * e->obs_size <= e->observations.size(); ++t) {
    double* row = e->observations.data() + t * e->obs_size;
    for (int k = 0; k < nv; ++k) {
      row[qpos_at + k] += qpos_noise * n(rng);
      row[qvel_at + k] += qvel_noise * n(rng);
      row[effort_at + k] += effort_fraction * effort_limit[k] * n(rng);
    }
  }
}

Samples SamplesFromEpisode(const sim::RecordedEpisode& e, int nv, const std::string& source) {
  // the fields' columns
  int offset = 0, time_at = -1, qpos_at = -1, qvel_at = -1, effort_at = -1;
  for (const auto& [name, size] : e.fields) {
    auto take = [&](const char* want, int n, int* at) {
      if (name != want) return;
      if (size != n) {
        throw std::invalid_argument(source + ": observation field " + name + " has " +
                                    std::to_string(size) + " values, the model has " +
                                    std::to_string(n) + " joints");
      }
      *at = offset;
    };
    take("time", 1, &time_at);
    take("qpos", nv, &qpos_at);
    take("qvel", nv, &qvel_at);
    take("effort", nv, &effort_at);
    offset += size;
  }
  for (auto [name, at] : {std::pair<const char*, int>{"time", time_at},
                          {"qpos", qpos_at},
                          {"qvel", qvel_at},
                          {"effort", effort_at}}) {
    if (at < 0) throw std::invalid_argument(source + ": no observation field " + name);
  }
  const int obs = e.obs_size;
  const int rows = obs > 0 ? static_cast<int>(e.observations.size() / obs) : 0;
  if (rows - 1 < kMinSteps) {
    throw std::invalid_argument(source + ": " + std::to_string(std::max(rows - 1, 0)) +
                                " steps recorded, at least " + std::to_string(kMinSteps) +
                                " are needed");
  }
  auto at = [&](int row, int col) { return e.observations[static_cast<size_t>(row) * obs + col]; };
  // every value finite
  for (int t = 0; t < rows; ++t) {
    for (auto [name, col, n] : {std::tuple<const char*, int, int>{"time", time_at, 1},
                                {"qpos", qpos_at, nv},
                                {"qvel", qvel_at, nv},
                                {"effort", effort_at, nv}}) {
      for (int k = 0; k < n; ++k) {
        if (!std::isfinite(at(t, col + k))) {
          throw std::invalid_argument(source + ": step " + std::to_string(t) + ": " + name + "[" +
                                      std::to_string(k) + "] is not finite");
        }
      }
    }
  }
  // time strictly increasing, evenly spaced
  std::vector<double> steps(rows - 1);
  for (int t = 1; t < rows; ++t) {
    steps[t - 1] = at(t, time_at) - at(t - 1, time_at);
    if (!(steps[t - 1] > 0)) {
      throw std::invalid_argument(source + ": step " + std::to_string(t) + ": time " +
                                  std::to_string(at(t, time_at)) + " s does not follow " +
                                  std::to_string(at(t - 1, time_at)) +
                                  " s (a duplicated or out-of-order sample)");
    }
  }
  std::vector<double> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double dt = sorted[sorted.size() / 2];
  for (int t = 1; t < rows; ++t) {
    if (steps[t - 1] > kGapRatio * dt || steps[t - 1] < kShortRatio * dt) {
      throw std::invalid_argument(source + ": step " + std::to_string(t) + ": a time step of " +
                                  std::to_string(steps[t - 1]) + " s where the record's is " +
                                  std::to_string(dt) + " s (a gap in the data)");
    }
  }
  // row t's effort acted on row t-1's state
  Samples s;
  s.dt = dt;
  const int n = rows - 1;
  s.q.resize(n, nv);
  s.qd.resize(n, nv);
  s.qdd.resize(n, nv);
  s.tau.resize(n, nv);
  for (int t = 1; t < rows; ++t) {
    for (int k = 0; k < nv; ++k) {
      s.q(t - 1, k) = at(t - 1, qpos_at + k);
      s.qd(t - 1, k) = at(t - 1, qvel_at + k);
      s.qdd(t - 1, k) = (at(t, qvel_at + k) - at(t - 1, qvel_at + k)) / steps[t - 1];
      s.tau(t - 1, k) = at(t, effort_at + k);
    }
  }
  return s;
}

std::string CheckJointNames(const sim::RecordedEpisode& episode, const dynamics::Model& model,
                            const std::string& source) {
  if (!episode.has_joint_names) {
    return "warning: " + source +
           " carries no joint names (written before datasets had the joint_names attribute): "
           "only the joint count is checked against the spec";
  }
  const int nv = model.nv();
  const int n = static_cast<int>(episode.joint_names.size());
  for (int k = 0; k < std::min(n, nv); ++k) {
    if (episode.joint_names[k] != model.bodies[k].joint_name) {
      throw std::invalid_argument(source + ": joint " + std::to_string(k) + " is '" +
                                  episode.joint_names[k] + "', the spec's is '" +
                                  model.bodies[k].joint_name + "'");
    }
  }
  if (n != nv) {
    throw std::invalid_argument(source + ": " + std::to_string(n) + " joints (" +
                                (n > nv ? "'" + episode.joint_names[nv] + "' is not the spec's"
                                        : "no '" + model.bodies[n].joint_name + "'") +
                                "), the spec has " + std::to_string(nv));
  }
  return "";
}

Samples FilterSamples(const Samples& raw, double cutoff_hz) {
  const double rate = 1 / raw.dt;
  if (cutoff_hz < 0 || cutoff_hz >= 0.5 * rate) {
    throw std::invalid_argument("filter cutoff must be in (0, " + std::to_string(0.5 * rate) +
                                ") Hz (below the Nyquist frequency) or 0 for none, got " +
                                std::to_string(cutoff_hz));
  }
  if (cutoff_hz == 0) return raw;
  Samples s = raw;
  const Biquad f = Butterworth(cutoff_hz, rate);
  const int pad = static_cast<int>(std::ceil(3 * rate / cutoff_hz));
  for (Eigen::MatrixXd* m : {&s.q, &s.qd, &s.qdd, &s.tau}) {
    for (int k = 0; k < m->cols(); ++k) FiltFilt(f, m->col(k), pad);
  }
  const int trim = static_cast<int>(std::ceil(kEdgeTrim / raw.dt));
  const int keep = raw.rows() - 2 * trim;
  if (keep < kMinSteps) {
    throw std::invalid_argument("too few samples remain after trimming the filter's " +
                                std::to_string(kEdgeTrim) + " s at each end");
  }
  Samples out;
  out.dt = s.dt;
  // the forward-backward 2nd-order Butterworth's |H|^2 = 1 / (1 + (f/fc)^4)^2 has a
  // noise-equivalent bandwidth of 3 pi / (8 sqrt 2) fc ~ 0.833 fc
  out.independent = std::min(1.0, 2 * kNoiseBandwidth * cutoff_hz * raw.dt);
  out.q = s.q.middleRows(trim, keep);
  out.qd = s.qd.middleRows(trim, keep);
  out.qdd = s.qdd.middleRows(trim, keep);
  out.tau = s.tau.middleRows(trim, keep);
  return out;
}

std::vector<std::string> ConsistencyProblems(const dynamics::Model& model,
                                             const Eigen::VectorXd& pi) {
  std::vector<std::string> out;
  for (int i = 0; i < model.nv(); ++i) {
    const double* p = pi.data() + dynamics::InertialColumn(i, 0);
    const std::string& link = model.bodies[i].link_name;
    if (!(p[0] > 0)) {
      out.push_back(link + ": mass " + std::to_string(p[0]) + " is not > 0");
      continue;
    }
    Eigen::LLT<Eigen::Matrix4d> llt(PseudoInertia(p));
    if (llt.info() != Eigen::Success) {
      out.push_back(link +
                    ": the pseudo-inertia is not positive definite (no density realises it: "
                    "the inertia is not positive definite or breaks the triangle inequality)");
    }
  }
  return out;
}

FitResult FitParameters(const dynamics::Model& prior, const Eigen::VectorXd& prior_armature,
                        const Samples& samples, const FitOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int nv = prior.nv(), np = dynamics::StandardParameterCount(prior);
  if (samples.q.cols() != nv) {
    throw std::invalid_argument("samples have " + std::to_string(samples.q.cols()) +
                                " joints, the model " + std::to_string(nv));
  }
  FitResult fit;
  fit.base = dynamics::ComputeBaseParameters(prior);
  const dynamics::BaseParameters& base = fit.base;
  const int r = base.rank, n = samples.rows();
  fit.pi_prior = dynamics::StandardParameters(prior, prior_armature);
  fit.beta_prior = base.map * fit.pi_prior;

  // the base regressor of every sample, rows of slow joints dropped
  dynamics::Data data(prior);
  Eigen::MatrixXd Y(nv, np);
  Eigen::MatrixXd A(static_cast<Eigen::Index>(n) * nv, r);
  Eigen::VectorXd b(static_cast<Eigen::Index>(n) * nv);
  std::vector<int> joint_of;
  int rows = 0;
  for (int s = 0; s < n; ++s) {
    const Eigen::VectorXd q = samples.q.row(s).transpose(), qd = samples.qd.row(s).transpose(),
                          qdd = samples.qdd.row(s).transpose();
    dynamics::ComputeRegressor(prior, data, q, qd, qdd, Y);
    // damping on the velocity at the end of the step (MuJoCo's Euler integrates it implicitly)
    for (int k = 0; k < nv; ++k) {
      Y(k, dynamics::JointColumn(prior, k, 0)) = qd[k] + samples.dt * qdd[k];
    }
    for (int k = 0; k < nv; ++k) {
      if (std::abs(qd[k]) < options.min_speed) continue;
      A.row(rows) = dynamics::BaseRegressor(base, Y.row(k));
      b[rows] = samples.tau(s, k);
      joint_of.push_back(k);
      ++rows;
    }
  }
  A.conservativeResize(rows, r);
  b.conservativeResize(rows);
  fit.rows = rows;
  if (rows <= r) {
    throw std::invalid_argument(
        "too little data: " + std::to_string(rows) + " equations (joints moving faster than " +
        std::to_string(options.min_speed) + ") for " + std::to_string(r) + " base parameters");
  }
  // per-joint RMS of (tau - A beta)
  auto joint_rms = [&](const Eigen::VectorXd& beta) {
    const Eigen::VectorXd e = b - A * beta;
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(nv), count = Eigen::VectorXd::Zero(nv);
    for (int i = 0; i < rows; ++i) {
      sum[joint_of[i]] += e[i] * e[i];
      count[joint_of[i]] += 1;
    }
    Eigen::VectorXd out(nv);
    for (int k = 0; k < nv; ++k) out[k] = count[k] > 0 ? std::sqrt(sum[k] / count[k]) : 0;
    return out;
  };
  Eigen::VectorXd tau_rms = Eigen::VectorXd::Zero(nv);
  {
    Eigen::VectorXd count = Eigen::VectorXd::Zero(nv);
    for (int i = 0; i < rows; ++i) {
      tau_rms[joint_of[i]] += b[i] * b[i];
      count[joint_of[i]] += 1;
    }
    for (int k = 0; k < nv; ++k) tau_rms[k] = count[k] > 0 ? std::sqrt(tau_rms[k] / count[k]) : 1;
  }
  // two weighted passes: 1 / effort limit, then 1 / the residual RMS per joint
  Eigen::VectorXd weight(nv);
  for (int k = 0; k < nv; ++k) {
    const double e = prior.bodies[k].effort;
    weight[k] = 1 / (e > 0 ? e : std::max(tau_rms[k], 1e-12));
  }
  Eigen::VectorXd beta;
  Eigen::MatrixXd Aw(rows, r);
  Eigen::VectorXd bw(rows);
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < rows; ++i) {
      Aw.row(i) = weight[joint_of[i]] * A.row(i);
      bw[i] = weight[joint_of[i]] * b[i];
    }
    // column scaling for the rank decision and a well-conditioned solve
    Eigen::VectorXd norms = Aw.colwise().norm().transpose();
    for (int c = 0; c < r; ++c) norms[c] = norms[c] > 0 ? norms[c] : 1;
    const Eigen::MatrixXd As = Aw * norms.cwiseInverse().asDiagonal();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(As);
    qr.setThreshold(1e-10);
    if (qr.rank() < r) {
      std::string which;
      const auto& perm = qr.colsPermutation().indices();
      for (int j = static_cast<int>(qr.rank()); j < r; ++j) {
        which += (which.empty() ? "" : "; ") + base.names[perm[j]];
      }
      throw std::invalid_argument("too little excitation: the data regressor has rank " +
                                  std::to_string(qr.rank()) + " of " + std::to_string(r) +
                                  "; these base parameters cannot be identified: " + which);
    }
    beta = norms.cwiseInverse().asDiagonal() * qr.solve(bw);
    const Eigen::VectorXd rms = joint_rms(beta);
    if (pass == 0) {
      for (int k = 0; k < nv; ++k) {
        weight[k] = 1 / std::max(rms[k], kSigmaFloor * std::max(tau_rms[k], 1e-12));
      }
    }
  }
  fit.joint_weight = weight;
  fit.beta_ls = beta;
  fit.residual_rms = joint_rms(beta);
  // standard errors: sigma^2 (Aw^T Aw)^-1
  const Eigen::VectorXd res = bw - Aw * beta;
  double sigma2 = res.squaredNorm() / (rows - r);
  sigma2 = std::max(sigma2, kSigmaFloor * kSigmaFloor);
  const Eigen::MatrixXd info = Aw.transpose() * Aw;
  const Eigen::MatrixXd cov = sigma2 / std::min(std::max(samples.independent, 1e-6), 1.0) *
                              info.ldlt().solve(Eigen::MatrixXd::Identity(r, r));
  fit.beta_se = cov.diagonal().cwiseMax(0).cwiseSqrt();
  // each base parameter's share of the torque: RMS of its term over the RMS of all torques
  fit.contribution.resize(r);
  const double b_norm = std::max(b.norm(), 1e-300);
  for (int a = 0; a < r; ++a) fit.contribution[a] = A.col(a).norm() * std::abs(beta[a]) / b_norm;

  // the consistent refit. The prior's scale D: per body its mass, mass x radius of gyration
  // (about the frame origin), mass x its square; per joint term 1e-3 of the effort limit or the
  // prior's value
  Eigen::VectorXd scale(np);
  for (int i = 0; i < nv; ++i) {
    const double m = std::max(fit.pi_prior[dynamics::InertialColumn(i, 0)], 1e-9);
    const double* pp = fit.pi_prior.data() + dynamics::InertialColumn(i, 0);
    const double len = std::sqrt(std::max(pp[4] + pp[7] + pp[9], 1e-12) / (2 * m));
    for (int j = 0; j < dynamics::kInertialParams; ++j) {
      scale[dynamics::InertialColumn(i, j)] = j == 0 ? m : j <= 3 ? m * len : m * len * len;
    }
    const double effort = prior.bodies[i].effort > 0 ? prior.bodies[i].effort : 1;
    for (int k = 0; k < dynamics::kJointParams; ++k) {
      const int c = dynamics::JointColumn(prior, i, k);
      scale[c] = std::max(fit.pi_prior[c], 1e-3 * effort);
    }
  }
  // the prior moved the least (in D) to reproduce beta_ls exactly: the answer when consistent
  const Eigen::MatrixXd d2 = scale.array().square().matrix().asDiagonal();
  const Eigen::MatrixXd gram = base.map * d2 * base.map.transpose();
  const Eigen::MatrixXd lift =
      d2 * base.map.transpose() * gram.ldlt().solve(Eigen::MatrixXd::Identity(r, r));
  const Eigen::VectorXd pi_min = fit.pi_prior + lift * (beta - fit.beta_prior);
  bool joints_ok = true;
  for (int c = dynamics::kInertialParams * nv; c < np; ++c) joints_ok &= pi_min[c] >= 0;
  if (joints_ok && ConsistencyProblems(prior, pi_min).empty()) {
    fit.pi_fit = pi_min;
  } else {
    // else Levenberg-Marquardt from the prior: the data term in the information metric (scaled
    // so that its largest singular value over D is kDataGain), the prior only on map's null
    // space (D^-1 (1 - lift map)), so the two never trade against each other
    Refit p;
    p.nv = nv;
    p.base = &base;
    Eigen::LLT<Eigen::MatrixXd> llt(info / sigma2);
    const Eigen::MatrixXd factor = llt.matrixU();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(factor * base.map * scale.asDiagonal());
    p.data_factor = factor * (kDataGain / std::max(svd.singularValues()[0], 1e-300));
    Eigen::VectorXd weight(np);
    for (int c = 0; c < np; ++c) {
      weight[c] = (base.unidentifiable[c] ? 1.0 : kNullPriorWeight) / scale[c];
    }
    p.null_prior = weight.asDiagonal() * (Eigen::MatrixXd::Identity(np, np) - lift * base.map);
    p.beta_ls = beta;
    p.pi_prior = fit.pi_prior;
    // two starts, the better end kept: the prior, and the least move with each body's
    // pseudo-inertia clipped to positive eigenvalues (close to beta_ls when little is wrong)
    Eigen::VectorXd from_prior(np), from_min(np);
    for (int i = 0; i < nv; ++i) {
      const int c = dynamics::InertialColumn(i, 0);
      if (!ThetaFromPi(fit.pi_prior.data() + c, from_prior.data() + c)) {
        throw std::invalid_argument("the prior model's " + prior.bodies[i].link_name +
                                    " is not physically consistent");
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(PseudoInertia(pi_min.data() + c));
      const Eigen::Vector4d ev =
          eig.eigenvalues().cwiseMax(kClipRatio * std::max(eig.eigenvalues()[3], 1e-300));
      const Eigen::Matrix4d j =
          eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
      // J back to the ten parameters: m, m c, I = tr(S) 1 - S with S the top-left block
      double clipped[dynamics::kInertialParams];
      const Eigen::Matrix3d sigma = j.topLeftCorner<3, 3>();
      const Eigen::Matrix3d io = sigma.trace() * Eigen::Matrix3d::Identity() - sigma;
      const double values[dynamics::kInertialParams] = {j(3, 3),  j(0, 3),  j(1, 3),  j(2, 3),
                                                        io(0, 0), io(0, 1), io(0, 2), io(1, 1),
                                                        io(1, 2), io(2, 2)};
      std::copy(values, values + dynamics::kInertialParams, clipped);
      if (!ThetaFromPi(clipped, from_min.data() + c)) {
        from_min.segment(c, dynamics::kInertialParams) =
            from_prior.segment(c, dynamics::kInertialParams);
      }
    }
    for (int c = dynamics::kInertialParams * nv; c < np; ++c) {
      from_prior[c] = std::sqrt(std::max(fit.pi_prior[c], 1e-3 * scale[c]));
      from_min[c] = std::sqrt(std::max(pi_min[c], 1e-3 * scale[c]));
    }
    const Eigen::VectorXd a = Minimise(p, from_prior), b2 = Minimise(p, from_min);
    const bool first = p.Residual(a).squaredNorm() <= p.Residual(b2).squaredNorm();
    fit.pi_fit = p.Pi(first ? a : b2);
    fit.refit = true;
    // a refit on the boundary of consistency (a body whose density would lie in a plane) is
    // moved kInteriorBlend of the way to the prior's pseudo-inertia: still consistent (the set
    // is convex), and strictly, as URDF's and MuJoCo's inequality checks want
    for (int i = 0; i < nv; ++i) {
      const int c = dynamics::InertialColumn(i, 0);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(
          PseudoInertia(fit.pi_fit.data() + c));
      const Eigen::Vector4d ev = eig.eigenvalues();
      if (ev[0] < kInteriorRatio * ev[3]) {
        fit.pi_fit.segment(c, dynamics::kInertialParams) =
            (1 - kInteriorBlend) * fit.pi_fit.segment(c, dynamics::kInertialParams) +
            kInteriorBlend * fit.pi_prior.segment(c, dynamics::kInertialParams);
      }
    }
  }
  // a consistent fit that needs a body to vanish is no fit of this arm
  for (int i = 0; i < nv; ++i) {
    const double m = fit.pi_fit[dynamics::InertialColumn(i, 0)];
    const double m0 = fit.pi_prior[dynamics::InertialColumn(i, 0)];
    if (!(m > kVanishingMass * m0)) {
      throw std::invalid_argument(
          "the data do not fit this spec: a physically consistent fit needs " +
          prior.bodies[i].link_name + "'s mass to vanish (" + Short(m) + " kg of " + Short(m0) +
          "); are they of this arm, and did it move freely?");
    }
  }
  const std::vector<std::string> names = dynamics::StandardParameterNames(prior);
  for (int c = dynamics::kInertialParams * nv; c < np; ++c) {
    if (fit.pi_fit[c] < 0) {
      fit.clamped.push_back(names[c]);
      fit.pi_fit[c] = 0;
    }
  }
  fit.beta_fit = base.map * fit.pi_fit;
  fit.residual_rms_fit = joint_rms(fit.beta_fit);
  fit.residual_rms_prior = joint_rms(fit.beta_prior);
  fit.duration = samples.rows() * samples.dt;
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fit;
}

}  // namespace armenv::sysid

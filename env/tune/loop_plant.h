// The experiments the tuner runs, behind one small interface so that the same search code runs
// on a linear test plant (linear_plant.h) and on one joint of a MuJoCo arm (arm_plant.h).
//
// A LoopPlant is one single-input single-output loop: the input is an effort (a joint torque),
// the output a position. Every experiment starts from rest at the operating point, with the input
// that holds it there (gravity compensation for an arm joint), and records the response.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace armenv::tune {

// gains of one closed-loop experiment, with control_toolbox's meaning (p·e + clamp(i·∫e) + d·ė);
// the integral term is bounded to [-i_clamp, i_clamp] (effort units)
struct LoopGains {
  double p = 0;
  double i = 0;
  double d = 0;
  double i_clamp = 0;
  bool antiwindup = true;
};

// one recorded experiment (n samples at the plant's sample time, t = 0 is the step)
struct Response {
  std::vector<double> time;     // s (n)
  std::vector<double> command;  // reference position (n)
  std::vector<double> output;   // position (n)
  std::vector<double> control;  // effort applied over the sample (n)
  bool diverged = false;        // the experiment blew up; the record stops there
  std::string note;             // why it stopped early, when it did
};

class LoopPlant {
 public:
  virtual ~LoopPlant() = default;
  // what the messages call this loop ("joint link_01_link_02")
  virtual std::string Name() const = 0;
  // sample period of the records, s
  virtual double SampleTime() const = 0;
  // output at rest at the operating point
  virtual double OperatingPoint() const = 0;
  // the effort limit (+inf when unlimited) and the input that holds the operating point
  virtual double EffortLimit() const { return std::numeric_limits<double>::infinity(); }
  virtual double HoldEffort() const { return 0; }
  // (effort step du added to the hold effort at t = 0, duration s) => open-loop record.
  // Implementations may stop early (note set) when the output leaves a safe range.
  virtual Response OpenLoopStep(double du, double duration) = 0;
  // (gains, reference step amplitude from the operating point at t = 0, duration s) =>
  // closed-loop record
  virtual Response ClosedLoopStep(const LoopGains& gains, double amplitude, double duration) = 0;
};

}  // namespace armenv::tune

// The force model: aerodynamics (full-envelope strip theory with elevons),
// propulsion (thrust curve, advance ratio, H-force, reaction and gyroscopic
// torques) and propwash (momentum theory). A pure function of plain structs,
// no Bullet: the simulator, the wind tunnel and the effectiveness
// identification all call the same code.
#pragma once

#include <array>
#include <vector>

#include "tiltsitter/model/airframe.h"
#include "tiltsitter/model/state.h"

namespace tiltsitter {

// Section coefficients of one strip.
struct SectionCoefficients {
  double cl = 0, cd = 0, cm = 0;  // lift, drag, pitching moment about the local quarter chord
  // The attached branches' weights, the reversed one times its slope ratio: w_f + reversed_lift_factor w_r
  // (1 in attached flow, 0 fully separated). The circulatory lift slope at this angle is about a x this.
  double circulation = 0;
};

// Full-envelope NACA0012 section at angle of attack alpha (rad, any value,
// wrapped to (-pi, pi]); flap_shift (rad) is the effective angle change of a
// deflected elevon (positive = more lift) before flow-direction weighting:
// -tau(E) * flap_efficiency * deflection * f on a strip whose span fraction f
// the elevon covers (elevon_fraction; 1: a section with the elevon). In the
// attached branches the elevon turns the section's flow angle by that shift
// (thin-airfoil theory) and moves the stall by flap_stall_shift of it; past
// the stall the section is two flat plates, the fixed part at the flow angle
// and, on the fraction f, the elevon (chord ratio E) turned by
// flap_shift / (tau(E) f), each with its own normal force, the elevon's at
// its own mid-chord.
SectionCoefficients Section(const AeroParams& p, double lift_slope, double aspect_ratio,
                            double alpha, double flap_shift, double flap_moment_ratio,
                            double elevon_chord_ratio, double elevon_fraction = 1.0);

// Per-airframe constants of the section model, precomputed once.
struct SectionConstants {
  SectionConstants() = default;
  SectionConstants(const AeroParams& p, double lift_slope, double aspect_ratio, double flap_moment_ratio,
                   double elevon_chord_ratio);
  double a = 0, k_ind = 0, cd0 = 0, cd_max = 0, rev_lift = 0, rev_flap = 0, flap_moment_ratio = 0;
  double inv_stall_t2 = 0, inv_rev_stall_t2 = 0;
  double stall_shift = 1;   // -, flap_stall_shift
  double elevon_chord = 0;  // -, E
  double inv_tau = 0;       // 1 / tau(E): the separated elevon plate's angle per unit shift
  int half_exponent = 4;
};
// Same as Section() from the cosine and sine of the angle of attack (no trigonometry inside but the flap's).
SectionCoefficients SectionFast(const SectionConstants& k, double cos_alpha, double sin_alpha, double flap_shift,
                                double elevon_fraction = 1.0);

// 1 / f for an elevon span fraction f, 0 for f below the smallest normal double (no plate;
// a subnormal f would give 0 x inf).
double ElevonFractionInverse(double elevon_fraction);

// Thin-airfoil flap effectiveness tau (dalpha/ddelta) for a flap chord ratio E.
double FlapTau(double chord_ratio);
// Thin-airfoil ratio -dCm_c/4 / dCl of a flap deflection (lift increment's centre of pressure aft of c/4, in chords).
double FlapMomentRatio(double chord_ratio);

// Momentum-theory induced velocity (m/s) at the disk for thrust T (N), axial
// inflow v_axial (m/s, positive into the disk from the front, i.e. climb) and
// edgewise speed v_edge (m/s); includes the empirical vortex-ring correction in
// descent, weighted exp(-(v_edge/vh)^2) against Glauert and, with edgewise flow, lowered near
// v_axial = 0 by the edgewise reduction of the hover value (fading out over kVortexRingFade vh
// of descent) so that it meets the climb branch there.
inline constexpr double kVortexRingFade = 0.25;  // -, descent (in vh) over which that shift fades out
double InducedVelocity(double thrust, double rho, double disk_area, double v_axial, double v_edge);

// Switches for tests and experiments.
struct ForceOptions {
  bool wing = true;        // strip-theory aerodynamics of the wing and elevons
  bool propwash = true;    // slipstream over the wing
  bool rotor_aero = true;  // advance-ratio thrust loss and H-force
  bool rotor_torques = true;  // reaction and gyroscopic torques
};

struct RotorDiagnostics {
  double thrust = 0;           // N, actual thrust along the rotor axis
  double speed = 0;            // rad/s
  double induced_velocity = 0; // m/s at the disk
  double wash_radius = 0;      // m, slipstream radius at the wing
  Vector3d axis_B = Vector3d::Zero();  // thrust direction
  Vector3d hub_B = Vector3d::Zero();   // disk centre from CG
  Vector3d wash_axis_B = Vector3d::Zero();  // unit slipstream axis from the hub (-axis_B, swept by the free stream)
  double wash_y = 0;           // m, spanwise centre of the slipstream at the wing
  double wash_immersion = 0;   // -, 1 - (distance of the mid-chord from the slipstream axis / radius)^2, >= 0
};

struct StripDiagnostics {
  double y = 0;                // m, spanwise centre
  double alpha = 0;            // rad, free-stream angle of attack
  double alpha_washed = 0;     // rad, in the slipstream
  double washed_fraction = 0;  // -, span fraction inside a slipstream
  double dynamic_pressure = 0; // Pa, effective
  Vector3d force_B = Vector3d::Zero();  // N
};

struct AeroDiagnostics {
  std::array<RotorDiagnostics, 2> rotors;  // left, right
  std::vector<StripDiagnostics> strips;    // (2 * strips_per_half), left tip -> right tip
  Wrench wing, rotors_total;
};

// Precomputed strip geometry of one airframe. Compute() is const and thread-safe.
class AeroModel {
 public:
  explicit AeroModel(const Airframe& airframe);

  // Body wrench about the CG for the rigid-body state, actuator state `act`
  // (order of state.h), actuator rates `act_rate` (for the gyroscopic torque of
  // tilting rotors; rad/s, N/s) and wind velocity wind_W (m/s, NED).
  Wrench Compute(const BodyState& body, const ActuatorVector& act, const ActuatorVector& act_rate,
                 const Vector3d& wind_W, const ForceOptions& options = {},
                 AeroDiagnostics* diag = nullptr) const;

  // Actual rotor thrust (N) after the advance-ratio loss, for static thrust t_static.
  double RotorThrust(double t_static, double v_axial) const;
  // Rotor speed (rad/s) for static thrust t_static (N).
  double RotorSpeed(double t_static) const;

  const Airframe& airframe() const { return a_; }
  double lift_slope() const { return lift_slope_; }

 private:
  struct Strip {
    double y, width, chord, z_qc, z_mid, elevon_fraction;
    double inv_elevon_fraction;  // ElevonFractionInverse(elevon_fraction), precomputed for the batch
  };
  Airframe a_;
  std::vector<Strip> strips_;
  double lift_slope_;   // 1/rad, finite-aspect-ratio slope (Helmbold)
  double ar_;
  double flap_tau_, flap_moment_ratio_;
  SectionConstants section_;
  double rotor_mid_chord_z_;  // m, z_B of the mid-chord behind the rotors (where the slipstream is evaluated)
};

}  // namespace tiltsitter

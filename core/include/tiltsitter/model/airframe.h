// Airframe parameters of the TRE-tailsitter. Every field defaults to the
// paper's vehicle (the embedded default: the program needs no file); the
// unit and source of each field are declared once in Visit(), which drives
// TOML loading, writing, validation and the docs.
// Body frame B: x_B normal to the wing (belly side), y_B along the right
// wing, z_B along the chord towards the trailing edge (thrust along -z_B).
// Positions below are measured from the CG unless the name says otherwise.
#pragma once

#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/params.h"

namespace tiltsitter {

struct MassParams {
  double mass = 0.489;   // kg (paper; airframe file 0.4561)
  // Physically consistent inertia of the plant from the component breakdown
  // (docs/model.md, InertiaFromComponents); the flight-tuned controller values
  // (0.0072, 0.0031, 0.011) are not a consistent rigid body.
  double ixx = 0.00952;  // kg m^2, about x_B (normal to the wing)
  double iyy = 0.00206;  // kg m^2, about y_B (span axis, pitch)
  double izz = 0.00748;  // kg m^2, about z_B (chord axis, yaw)
  double cg_from_le = 0.030;  // m, CG behind the leading edge
  void Visit(ParamVisitor& v);
};

inline constexpr double kPaperAerodynamicCentre = 0.0357;  // m behind the leading edge (paper)

struct WingParams {
  double span = 0.50;           // m, tip to tip
  double center_width = 0.06;   // m, constant-chord centre section
  double root_chord = 0.16;     // m
  double tip_chord = 0.12;      // m, straight leading edge
  double ac_from_le = kPaperAerodynamicCentre;  // m, aerodynamic centre behind the leading edge (checked, see below)
  double thickness_ratio = 0.12;  // -, NACA0012
  int strips_per_half = 8;      // -, strip-theory resolution per half wing
  double elevon_chord_ratio = 0.25;  // -, flap chord / local chord
  double elevon_y_inner = 0.05;  // m, spanwise start of each elevon
  double elevon_y_outer = 0.25;  // m, spanwise end of each elevon
  double tail_from_cg = 0.16;   // m, CG -> tail contact along z_B (airframe L2)
  double tail_skid_y = 0.20;    // m, lateral position of the two tail contact points
  double collision_margin = 0.002;  // m, Bullet collision margin
  void Visit(ParamVisitor& v);
  double area() const;          // m^2, planform area
  double aspect_ratio() const;  // -
  // Quarter of the mean aerodynamic chord behind the straight leading edge (m): where the
  // strips' quarter-chords put the aerodynamic centre; ac_from_le, when set to other than the
  // paper's 0.0357, must be within 0.5 mm of it.
  double PlanformAerodynamicCentre() const;
  double ChordAt(double y_abs) const;  // m, local chord at |y|
};

struct RotorParams {
  double arm_y = 0.16;          // m, b: CG -> tilt axis along y_B (airframe Y_DIST)
  double arm_z = 0.075;         // m, l: tilt axis ahead of the CG along -z_B (airframe Z_DIST)
  double tilt_to_tail = 0.23;   // m, l1: tilt axis -> tail along z_B (airframe L1)
  double disk_offset = 0.02;    // m, tilt axis -> propeller disk along the thrust axis
  double diameter = 0.127;      // m, 5 inch propeller
  double k1 = 5e-8;             // N/PPRZ^2, static thrust curve T = k1 x^2 + k2 x + k3
  double k2 = 3e-4;             // N/PPRZ
  double k3 = 0.1486;           // N
  double pprz_max = 9600;       // PPRZ, full throttle
  double max_speed = 2900.0;    // rad/s, rotor speed at full thrust
  double torque_ratio = 0.012;  // m, reaction torque / thrust
  double rotor_inertia = 1.2e-5;  // kg m^2, propeller + motor bell about its axis
  double zero_thrust_advance = 0.85;  // -, advance ratio J at which thrust vanishes
  double h_force_coeff = 0.15;  // -, H-force / (thrust * edgewise advance ratio mu)
  double thrust_gain = 1.0;     // -, delivered thrust / the curve's at the same motor state (rotor speed)
  int spin_left = 1;            // +1: left rotor spins positive about its thrust axis (-z_B)
  void Visit(ParamVisitor& v);
  double max_thrust() const;    // N, static thrust at pprz_max
  double disk_area() const;     // m^2
};

struct ActuatorParams {
  double servo_tau = 0.00325;   // s, first-order servo time constant (paper)
  double servo_rate = 12.54;    // rad/s, servo rate limit (paper)
  double max_tilt = 63.0 * kDegToRad;    // rad, tilt saturation (paper)
  double max_elevon = 63.0 * kDegToRad;  // rad, elevon saturation (paper)
  double motor_tau = 0.00707;   // s, first-order motor time constant (paper)
  void Visit(ParamVisitor& v);
};

struct AeroParams {
  double air_density = 1.225;   // kg/m^3
  double cd0 = 0.02;            // -, zero-lift section drag, low Reynolds number
  double cd_max = 1.17;         // -, flat-plate drag at 90 deg for this aspect ratio
  double stall_angle = 12.0 * kDegToRad;   // rad, blend point attached -> flat plate
  int stall_exponent = 8;                 // -, even; sharpness of the attached/flat-plate blend
  double reversed_stall_angle = 6.0 * kDegToRad;  // rad, stall in reversed flow (sharp edge first)
  double reversed_lift_factor = 0.6;  // -, lift slope in reversed flow / forward slope
  double oswald = 0.85;         // -, span efficiency for induced drag
  double flap_efficiency = 0.5; // -, fraction of the thin-airfoil flap effectiveness realised
  double reversed_flap_factor = 0.15;  // -, flap effectiveness left in reversed flow
  double flap_stall_shift = 0.6;  // -, fraction of the elevon's equivalent angle that moves the section's stall
  double wash_span_factor = 1.2;  // -, scales the slipstream width that washes the wing
  double jet_turning = 0.95;    // -, fraction of the slipstream momentum the wing can turn to its chord
  void Visit(ParamVisitor& v);
};

struct Airframe {
  MassParams mass;
  WingParams wing;
  RotorParams rotor;
  ActuatorParams actuators;
  AeroParams aero;
  void Visit(ParamVisitor& v);
};

// Static thrust (N) of the thrust curve at throttle x in PPRZ units [0, pprz_max].
double ThrustFromPprz(const RotorParams& r, double x);
// Inverse of ThrustFromPprz, clamped to [0, pprz_max].
double PprzFromThrust(const RotorParams& r, double thrust);

// Static thrust (N) per rotor that carries the weight, within the rotor's range (an airframe too
// heavy for its rotors gets their maximum).
double TrimThrustPerRotor(const Airframe& a);

// Inertia of a component breakdown (point masses + a planform lamina), about the CG.
struct InertiaBreakdown {
  double mass = 0;             // kg, total
  Eigen::Vector3d cg_B;        // m, from the reference CG of the airframe (should be ~0)
  Eigen::Vector3d diag;        // kg m^2, (Ixx, Iyy, Izz) about the computed CG
};
InertiaBreakdown InertiaFromComponents(const Airframe& a);

}  // namespace tiltsitter

#include "tiltsitter/model/airframe.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace tiltsitter {

void MassParams::Visit(ParamVisitor& v) {
  v.BeginSection("mass", "Mass properties about the CG");
  v.Real(Spec("mass", "kg", "paper", "take-off mass incl. 650 mAh battery", Range::Positive()), mass);
  v.Real(Spec("ixx", "kg m^2", "estimate", "inertia about x_B (wing normal), component breakdown",
              Range::Positive()), ixx);
  v.Real(Spec("iyy", "kg m^2", "estimate", "inertia about y_B (span, pitch), component breakdown",
              Range::Positive()), iyy);
  v.Real(Spec("izz", "kg m^2", "estimate", "inertia about z_B (chord, yaw), component breakdown",
              Range::Positive()), izz);
  v.Real(Spec("cg_from_le", "m", "paper", "CG behind the leading edge", Range::Positive()),
         cg_from_le);
  if (!std::isfinite(mass * kGravity)) {
    char rule[96];
    std::snprintf(rule, sizeof rule, "%g kg: the weight m g must be finite (mass <= 1.8e307 kg)", mass);
    v.Rule(false, "mass.mass", rule);
  }
  v.Rule(ixx <= iyy + izz && iyy <= ixx + izz && izz <= ixx + iyy, "mass.ixx, mass.iyy, mass.izz",
         "principal moments violate the triangle inequality (each must be <= the sum of the other "
         "two): not a physical rigid body" + RuleValues({{"ixx", ixx}, {"iyy", iyy}, {"izz", izz}}));
  v.EndSection();
}

void WingParams::Visit(ParamVisitor& v) {
  v.BeginSection("wing", "Planform (NACA0012, no fuselage) and contact geometry");
  v.Real(Spec("span", "m", "paper", "tip to tip", Range::Positive()), span);
  v.Real(Spec("center_width", "m", "paper", "constant-chord centre section", Range::NonNegative()),
         center_width);
  v.Real(Spec("root_chord", "m", "paper", "chord of the centre section", Range::Positive()), root_chord);
  v.Real(Spec("tip_chord", "m", "paper", "tip chord, straight leading edge", Range::Positive()), tip_chord);
  v.Real(Spec("ac_from_le", "m", "paper",
              "aerodynamic centre behind the leading edge (a check of the planform: the force model "
              "takes the centre from the chords)",
              Range::NonNegative()), ac_from_le);
  v.Real(Spec("thickness_ratio", "-", "paper", "NACA0012", Range::Closed(0.01, 0.3)), thickness_ratio);
  v.Integer(Spec("strips_per_half", "-", "convention", "strip-theory resolution per half wing",
                 Range::Closed(2, 64)), strips_per_half);
  v.Real(Spec("elevon_chord_ratio", "-", "estimate", "elevon chord / local chord",
              Range::Closed(0.05, 0.6)), elevon_chord_ratio);
  v.Real(Spec("elevon_y_inner", "m", "estimate", "spanwise start of each elevon", Range::NonNegative()),
         elevon_y_inner);
  v.Real(Spec("elevon_y_outer", "m", "estimate", "spanwise end of each elevon", Range::Positive()),
         elevon_y_outer);
  v.Real(Spec("tail_from_cg", "m", "airframe", "CG -> tail contact along z_B (L2)", Range::Positive()),
         tail_from_cg);
  v.Real(Spec("tail_skid_y", "m", "estimate", "lateral position of the two tail contact points",
              Range::Positive()), tail_skid_y);
  v.Real(Spec("collision_margin", "m", "convention", "Bullet collision margin (default 4 cm is too thick)",
              Range::Closed(0.0, 0.01)), collision_margin);
  v.Rule(tip_chord <= root_chord, "wing.tip_chord, wing.root_chord",
         "tip chord must be <= root chord" + RuleValues({{"tip_chord", tip_chord}, {"root_chord", root_chord}}));
  v.Rule(center_width < span, "wing.center_width, wing.span",
         "centre section must be narrower than the span" + RuleValues({{"center_width", center_width}, {"span", span}}));
  v.Rule(elevon_y_inner < elevon_y_outer && elevon_y_outer <= 0.5 * span + 1e-12,
         "wing.elevon_y_inner, wing.elevon_y_outer, wing.span",
         "need inner < outer <= span/2" +
             RuleValues({{"elevon_y_inner", elevon_y_inner}, {"elevon_y_outer", elevon_y_outer}, {"span", span}}));
  v.Rule(ac_from_le < root_chord, "wing.ac_from_le, wing.root_chord",
         "aerodynamic centre must lie on the chord" + RuleValues({{"ac_from_le", ac_from_le}, {"root_chord", root_chord}}));
  {
    // The strips' quarter-chords put the centre a quarter of the mean aerodynamic chord behind
    // the (straight) leading edge. A value set other than the paper's must be the planform's
    // (it would be ignored); the paper's figure stands while the chords change (a planform
    // edit or a sweep over a chord needs no edit of it).
    const double ac = PlanformAerodynamicCentre();
    if (std::isfinite(ac) && ac_from_le != kPaperAerodynamicCentre && std::abs(ac_from_le - ac) > 5e-4)
      v.Rule(false, "wing.ac_from_le, wing.span, wing.center_width, wing.root_chord, wing.tip_chord",
             "is " + ShortestDecimal(ac_from_le) + " m; must be the planform's aerodynamic centre, " +
                 ShortestDecimal(ac) + " m behind the leading edge (a quarter of the mean aerodynamic chord of span, "
                 "center_width, root_chord and tip_chord), within 0.5 mm: the force model takes the centre "
                 "from the planform, so move it with the chords");
  }
  v.Rule(tail_skid_y <= 0.5 * span, "wing.tail_skid_y, wing.span",
         "tail contacts must lie within the span" + RuleValues({{"tail_skid_y", tail_skid_y}, {"span", span}}));
  v.EndSection();
}

double WingParams::area() const {
  const double outer = 0.5 * (span - center_width);
  return center_width * root_chord + outer * (root_chord + tip_chord);
}
double WingParams::aspect_ratio() const { return span * span / area(); }
double WingParams::PlanformAerodynamicCentre() const {
  const double h = 0.5 * center_width, L = 0.5 * span - h;
  const double c2 = root_chord * root_chord * h + L * (root_chord * root_chord + root_chord * tip_chord + tip_chord * tip_chord) / 3;
  const double c1 = root_chord * h + L * (root_chord + tip_chord) / 2;
  return 0.25 * c2 / c1;
}

double WingParams::ChordAt(double y_abs) const {
  const double half_c = 0.5 * center_width;
  if (y_abs <= half_c) return root_chord;
  const double f = std::clamp((y_abs - half_c) / (0.5 * span - half_c), 0.0, 1.0);
  return root_chord + f * (tip_chord - root_chord);
}

void RotorParams::Visit(ParamVisitor& v) {
  v.BeginSection("rotor", "Tilt rotors and propellers");
  v.Real(Spec("arm_y", "m", "airframe", "b: CG -> tilt axis along y_B (Y_DIST)", Range::Positive()), arm_y);
  v.Real(Spec("arm_z", "m", "airframe", "l: tilt axis ahead of the CG along -z_B (Z_DIST)", Range::Any()),
         arm_z);
  v.Real(Spec("tilt_to_tail", "m", "airframe", "l1: tilt axis -> tail (L1)", Range::Positive()), tilt_to_tail);
  v.Real(Spec("disk_offset", "m", "estimate", "tilt axis -> propeller disk along the thrust axis",
              Range::NonNegative()), disk_offset);
  v.Real(Spec("diameter", "m", "estimate", "propeller diameter (5 inch fits mass and thrust)",
              Range::Positive()), diameter);
  v.Real(Spec("k1", "N/PPRZ^2", "airframe", "thrust curve T = k1 x^2 + k2 x + k3", Range::NonNegative()), k1);
  v.Real(Spec("k2", "N/PPRZ", "airframe", "thrust curve linear term", Range::NonNegative()), k2);
  v.Real(Spec("k3", "N", "airframe", "thrust curve constant term", Range::NonNegative()), k3);
  v.Real(Spec("pprz_max", "PPRZ", "airframe", "full-throttle command", Range::Positive()), pprz_max);
  v.Real(Spec("max_speed", "rad/s", "estimate", "rotor speed at full static thrust", Range::Positive()),
         max_speed);
  v.Real(Spec("torque_ratio", "m", "estimate", "reaction torque / thrust", Range::NonNegative()), torque_ratio);
  v.Real(Spec("rotor_inertia", "kg m^2", "estimate", "propeller + bell about the rotor axis",
              Range::NonNegative()), rotor_inertia);
  v.Real(Spec("zero_thrust_advance", "-", "estimate", "advance ratio J = V/(n D) at zero thrust",
              Range::Positive()), zero_thrust_advance);
  v.Real(Spec("h_force_coeff", "-", "estimate", "H-force / (thrust * mu), mu = edgewise advance ratio",
              Range::NonNegative()), h_force_coeff);
  v.Real(Spec("thrust_gain", "-", "convention",
              "delivered thrust / the thrust curve's at the same motor state (a propeller spread; the controller assumes 1)",
              Range::Positive()), thrust_gain);
  v.Integer(Spec("spin_left", "-", "estimate", "+1: left rotor spins positive about its thrust axis",
                 Range::Closed(-1, 1)), spin_left);
  v.Rule(spin_left != 0, "rotor.spin_left", "must be +1 or -1" + RuleValues({{"spin_left", spin_left}}));
  v.Rule(max_thrust() > 0, "rotor.k1, rotor.k2, rotor.k3, rotor.pprz_max",
         "full-throttle thrust must be > 0" + RuleValues({{"thrust at pprz_max", max_thrust()}}));
  v.EndSection();
}

double RotorParams::max_thrust() const { return k1 * pprz_max * pprz_max + k2 * pprz_max + k3; }
double RotorParams::disk_area() const { return kPi * 0.25 * diameter * diameter; }

void ActuatorParams::Visit(ParamVisitor& v) {
  v.BeginSection("actuators", "Servo and motor dynamics");
  v.Real(Spec("servo_tau", "s", "paper", "first-order servo time constant", Range::Positive()), servo_tau);
  v.Real(Spec("servo_rate", "rad/s", "paper", "servo rate limit", Range::Positive()), servo_rate);
  v.Real(DegSpec("max_tilt_deg", "paper", "tilt saturation", Range{0, 90, true, false}), max_tilt);
  v.Real(DegSpec("max_elevon_deg", "paper", "elevon saturation", Range{0, 90, true, false}), max_elevon);
  v.Real(Spec("motor_tau", "s", "paper", "first-order motor time constant", Range::Positive()), motor_tau);
  v.EndSection();
}

void AeroParams::Visit(ParamVisitor& v) {
  v.BeginSection("aero", "Strip theory and propwash; 'fit' values come from tiltsitter calibrate");
  v.Real(Spec("air_density", "kg/m^3", "convention", "ISA sea level", Range::Positive()), air_density);
  v.Real(Spec("cd0", "-", "estimate", "zero-lift section drag at low Reynolds number", Range::NonNegative()), cd0);
  v.Real(Spec("cd_max", "-", "paper", "flat-plate drag at 90 deg for this aspect ratio", Range::Positive()), cd_max);
  v.Real(DegSpec("stall_angle_deg", "estimate", "attached -> flat-plate blend point", Range::Closed(2, 40)),
         stall_angle);
  v.Integer(Spec("stall_exponent", "-", "estimate", "even exponent n of the attached-flow weight 1/(1+(a/a_stall)^n)",
                 Range::Closed(2, 32)), stall_exponent);
  v.Rule(stall_exponent % 2 == 0, "aero.stall_exponent", "must be even (the blend is symmetric in alpha)");
  v.Real(DegSpec("reversed_stall_angle_deg", "estimate", "stall in reversed (trailing-edge-first) flow",
                 Range::Closed(1, 40)), reversed_stall_angle);
  v.Real(Spec("reversed_lift_factor", "-", "estimate", "reversed-flow lift slope / forward slope",
              Range::Closed(0, 1)), reversed_lift_factor);
  v.Real(Spec("oswald", "-", "estimate", "span efficiency for induced drag", Range{0, 1, true, false}), oswald);
  v.Real(Spec("flap_efficiency", "-", "fit", "realised fraction of thin-airfoil flap effectiveness",
              Range::Closed(0, 1.5)), flap_efficiency);
  v.Real(Spec("reversed_flap_factor", "-", "estimate", "flap effectiveness left in reversed flow",
              Range::Closed(0, 1)), reversed_flap_factor);
  v.Real(Spec("flap_stall_shift", "-", "estimate",
              "fraction of the elevon's angle shift that moves the stall (1: no gain in maximum lift)",
              Range::Closed(0, 1)), flap_stall_shift);
  v.Real(Spec("wash_span_factor", "-", "fit", "scales the slipstream width that washes the wing",
              Range::Closed(0.1, 3)), wash_span_factor);
  v.Real(Spec("jet_turning", "-", "fit", "fraction of the slipstream momentum the wing turns to its chord",
              Range::Closed(0, 1)), jet_turning);
  v.EndSection();
}

void Airframe::Visit(ParamVisitor& v) {
  mass.Visit(v);
  wing.Visit(v);
  rotor.Visit(v);
  actuators.Visit(v);
  aero.Visit(v);
  v.Rule(rotor.arm_y + 0.5 * rotor.diameter <= 0.5 * wing.span + 0.05, "rotor.arm_y, rotor.diameter, wing.span",
         "rotor disk must not extend more than 5 cm beyond the wing tip" +
             RuleValues({{"arm_y", rotor.arm_y}, {"diameter", rotor.diameter}, {"span", wing.span}}));
  v.Rule(mass.cg_from_le < wing.root_chord, "mass.cg_from_le, wing.root_chord",
         "CG must lie on the root chord" + RuleValues({{"cg_from_le", mass.cg_from_le}, {"root_chord", wing.root_chord}}));
}

double TrimThrustPerRotor(const Airframe& a) {
  return std::min(0.5 * a.mass.mass * kGravity, a.rotor.max_thrust());
}

double ThrustFromPprz(const RotorParams& r, double x) {
  x = std::clamp(x, 0.0, r.pprz_max);
  return r.k1 * x * x + r.k2 * x + r.k3;
}

double PprzFromThrust(const RotorParams& r, double thrust) {
  const double c = r.k3 - thrust;
  if (c >= 0) return 0.0;
  double x;
  if (r.k1 > 0) {
    x = (-r.k2 + std::sqrt(r.k2 * r.k2 - 4 * r.k1 * c)) / (2 * r.k1);
  } else {
    x = -c / r.k2;
  }
  return std::clamp(x, 0.0, r.pprz_max);
}

InertiaBreakdown InertiaFromComponents(const Airframe& a) {
  // Component masses (kg) and positions (m from the reference CG, body frame),
  // estimates for this class of aircraft; the wing takes the remaining mass as
  // a uniform planform lamina. The battery slides along the chord to put the
  // CG where the paper has it.
  struct Point { double m; Eigen::Vector3d p; };
  const double b = a.rotor.arm_y;
  const double zr = -a.rotor.arm_z;
  std::vector<Point> pts = {
      {0.030, {0, -b, zr - a.rotor.disk_offset}}, {0.030, {0, b, zr - a.rotor.disk_offset}},  // motor+prop
      {0.018, {0, -b, zr + 0.015}}, {0.018, {0, b, zr + 0.015}},  // tilt servo + printed mechanism
      {0.008, {0, -0.10, -0.02}}, {0.008, {0, 0.10, -0.02}},      // ESCs
      {0.009, {0, -0.12, 0.04}}, {0.009, {0, 0.12, 0.04}},        // elevon servos
      {0.012, {0, 0, 0.09}},                                      // GPS (aft)
      {0.006, {0, 0, 0.13}},                                      // LiDAR at the tail
      {0.006, {0, 0, -0.08}},                                     // pitot at the nose
      {0.040, {0, 0, 0.0}},                                       // autopilot, receiver, wiring
  };
  const double battery = 0.056;
  double m_pts = battery;
  for (const auto& p : pts) m_pts += p.m;
  const double m_wing = a.mass.mass - m_pts;

  // Wing lamina by numerical integration over a fine grid.
  const int ny = 200, nz = 60;
  const double half = 0.5 * a.wing.span;
  const double z_le = -a.mass.cg_from_le;
  double area = 0, Sz = 0, Syy = 0, Szz = 0;  // first/second moments
  for (int i = 0; i < ny; ++i) {
    const double y = -half + (i + 0.5) * (2 * half / ny);
    const double c = a.wing.ChordAt(std::abs(y));
    for (int k = 0; k < nz; ++k) {
      const double z = z_le + (k + 0.5) * c / nz;
      const double dA = (2 * half / ny) * (c / nz);
      area += dA;
      Sz += z * dA;
      Syy += y * y * dA;
      Szz += z * z * dA;
    }
  }
  const double sigma = m_wing / area;
  // Battery position that puts the total CG at z = 0.
  double mz = sigma * Sz;
  for (const auto& p : pts) mz += p.m * p.p.z();
  pts.push_back({battery, {0, 0, -mz / battery}});

  InertiaBreakdown out;
  out.mass = m_wing;
  Eigen::Vector3d first = Eigen::Vector3d(0, 0, sigma * Sz);
  for (const auto& p : pts) {
    out.mass += p.m;
    first += p.m * p.p;
  }
  out.cg_B = first / out.mass;
  // Second moments about the reference origin, then shift to the CG.
  const double t = a.wing.thickness_ratio * a.wing.root_chord;
  double Ixx = sigma * (Syy + Szz), Iyy = sigma * Szz + m_wing * t * t / 12.0,
         Izz = sigma * Syy + m_wing * t * t / 12.0;
  for (const auto& p : pts) {
    Ixx += p.m * (p.p.y() * p.p.y() + p.p.z() * p.p.z());
    Iyy += p.m * (p.p.x() * p.p.x() + p.p.z() * p.p.z());
    Izz += p.m * (p.p.x() * p.p.x() + p.p.y() * p.p.y());
  }
  const Eigen::Vector3d c = out.cg_B;
  Ixx -= out.mass * (c.y() * c.y() + c.z() * c.z());
  Iyy -= out.mass * (c.x() * c.x() + c.z() * c.z());
  Izz -= out.mass * (c.x() * c.x() + c.y() * c.y());
  out.diag = Eigen::Vector3d(Ixx, Iyy, Izz);
  return out;
}

}  // namespace tiltsitter

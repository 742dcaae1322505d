#include "tiltsitter/model/aero.h"

#include <algorithm>
#include <cmath>

namespace tiltsitter {

namespace {

double WrapPi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

}  // namespace

double FlapTau(double E) {
  const double th = std::acos(2 * E - 1);
  return 1.0 - (th - std::sin(th)) / kPi;
}

double FlapMomentRatio(double E) {
  const double th = std::acos(2 * E - 1);
  const double dcm = 0.5 * std::sin(th) * (1 - std::cos(th));  // -dCm_c/4 / ddelta
  return dcm / (2 * kPi * FlapTau(E));
}

SectionCoefficients Section(const AeroParams& p, double a, double ar, double alpha, double flap_shift,
                            double flap_moment_ratio) {
  alpha = WrapPi(alpha);
  return SectionFast(SectionConstants(p, a, ar, flap_moment_ratio), std::cos(alpha), std::sin(alpha), flap_shift);
}

SectionConstants::SectionConstants(const AeroParams& p, double lift_slope, double aspect_ratio,
                                   double flap_moment)
    : a(lift_slope),
      k_ind(1.0 / (kPi * p.oswald * aspect_ratio)),
      cd0(p.cd0),
      cd_max(p.cd_max),
      rev_lift(p.reversed_lift_factor),
      rev_flap(p.reversed_flap_factor),
      flap_moment_ratio(flap_moment),
      half_exponent(p.stall_exponent / 2) {
  const double ts = std::tan(0.5 * p.stall_angle), tr = std::tan(0.5 * p.reversed_stall_angle);
  inv_stall_t2 = 1.0 / (ts * ts);
  inv_rev_stall_t2 = 1.0 / (tr * tr);
}

namespace {
// 1 / (1 + x^n) for x = t2 * inv_ref (a squared half-angle tangent ratio), n = 2 * half_exponent.
double BlendWeight(double t2, double inv_ref, int half_exponent) {
  const double r = t2 * inv_ref;
  double p = 1.0, b = r;
  for (int e = half_exponent; e > 0; e >>= 1) {
    if (e & 1) p *= b;
    b *= b;
  }
  return 1.0 / (1.0 + p);
}
}  // namespace

// Angles enter through their half-angle tangent, tan(alpha/2) = sin / (1 + cos):
// smooth over the whole circle, ~alpha near 0, infinite at 180 deg, so the
// forward attached branch vanishes in reversed flow (and vice versa) without
// any atan2 in the inner loop. The linear lift a * alpha becomes a * 2 tan(alpha/2)
// (0.4 % more than linear at the 12 deg stall angle).
SectionCoefficients SectionFast(const SectionConstants& k, double ca, double sa, double flap_shift) {
  // Elevon: full effect with flow from the leading edge, mostly lost in reversed flow.
  const double fwd = 0.5 * (1 + ca);
  const double shift = flap_shift * (fwd + (1 - fwd) * k.rev_flap);
  double cae = ca, sae = sa;
  if (shift != 0.0) {
    const double cs = std::cos(shift), ss = std::sin(shift);
    cae = ca * cs - sa * ss;
    sae = sa * cs + ca * ss;
  }
  constexpr double kTiny = 1e-12;
  const double one_p = 1 + cae, one_m = 1 - cae;
  const double inv_p = one_p < kTiny ? 0.0 : 1.0 / one_p;
  const double inv_m = one_m < kTiny ? 0.0 : 1.0 / one_m;
  // Forward attached branch.
  const double wf = one_p < kTiny ? 0.0 : BlendWeight(one_m * inv_p, k.inv_stall_t2, k.half_exponent);
  const double cl_f = k.a * 2 * sae * inv_p;
  // Reversed attached branch (trailing edge first), angle from the reversed chord.
  const double wr = one_m < kTiny ? 0.0 : (1 - wf) * BlendWeight(one_p * inv_m, k.inv_rev_stall_t2, k.half_exponent);
  const double cl_r = -k.rev_lift * k.a * 2 * sae * inv_m;
  // Flat-plate branch.
  const double wp = 1 - wf - wr;
  const double cl_p = k.cd_max * sae * cae;
  const double cd_p = k.cd0 + k.cd_max * sae * sae;

  SectionCoefficients c;
  c.cl = wf * cl_f + wr * cl_r + wp * cl_p;
  c.cd = wf * (k.cd0 + k.k_ind * cl_f * cl_f) + wr * (k.cd0 + k.k_ind * cl_r * cl_r) + wp * cd_p;
  // Centre of pressure moves from c/4 (attached) to c/2 (90 deg) to 3c/4 (reversed).
  const double cn = c.cl * cae + c.cd * sae;
  c.cm = -cn * (0.25 - 0.25 * cae);
  // Attached-flow flap lift increment acts aft of c/4.
  c.cm -= wf * k.flap_moment_ratio * k.a * shift;
  return c;
}

double InducedVelocity(double T, double rho, double A, double v_ax, double v_edge) {
  if (T <= 0) return 0.0;
  const double vh = std::sqrt(T / (2 * rho * A));
  // Glauert's momentum relation v = vh^2 / sqrt(v_edge^2 + (v_ax + v)^2), Newton iterations.
  auto glauert = [&](double v0) {
    double v = v0;
    for (int i = 0; i < 3; ++i) {
      const double s = std::sqrt(v_edge * v_edge + (v_ax + v) * (v_ax + v));
      const double f = v * s - vh * vh;
      const double df = s + v * (v_ax + v) / std::max(s, 1e-9);
      v -= f / std::max(df, 1e-9);
      v = std::max(v, 0.0);
    }
    return v;
  };
  if (v_ax >= 0) {
    // Axial closed form; Newton refines it only when there is edgewise flow.
    const double v0 = -0.5 * v_ax + std::sqrt(0.25 * v_ax * v_ax + vh * vh);
    return v_edge < 1e-9 ? v0 : glauert(v0);
  }
  // Descent: empirical vortex-ring / windmill-brake fit (axial), blended with
  // Glauert as edgewise flow sweeps the wake away.
  const double x = v_ax / vh;
  double vi_axial;
  if (x >= -2.0) {
    vi_axial = vh * (1.0 - 1.125 * x - 1.372 * x * x - 1.718 * x * x * x - 0.655 * x * x * x * x);
  } else {
    vi_axial = vh * (-x / 2 - std::sqrt(x * x / 4 - 1));
  }
  const double e = v_edge / vh;
  const double w = std::exp(-e * e);
  return w * vi_axial + (1 - w) * glauert(vh);
}

AeroModel::AeroModel(const Airframe& a) : a_(a) {
  ar_ = a.wing.aspect_ratio();
  lift_slope_ = 2 * kPi * ar_ / (2 + std::sqrt(ar_ * ar_ + 4));
  flap_tau_ = FlapTau(a.wing.elevon_chord_ratio);
  flap_moment_ratio_ = FlapMomentRatio(a.wing.elevon_chord_ratio);
  section_ = SectionConstants(a.aero, lift_slope_, ar_, flap_moment_ratio_);
  rotor_mid_chord_z_ = -a.mass.cg_from_le + 0.5 * a.wing.ChordAt(a.rotor.arm_y);
  const int n = a.wing.strips_per_half;
  const double half = 0.5 * a.wing.span;
  const double z_le = -a.mass.cg_from_le;
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k < n; ++k) {
      const int i = side == 0 ? n - 1 - k : k;  // left tip -> root, then root -> right tip
      const double y0 = half * i / n, y1 = half * (i + 1) / n;
      const double yc = 0.5 * (y0 + y1);
      Strip s;
      s.y = side == 0 ? -yc : yc;
      s.width = y1 - y0;
      s.chord = a.wing.ChordAt(yc);
      s.z_qc = z_le + 0.25 * s.chord;
      s.z_mid = z_le + 0.5 * s.chord;
      const double ov = std::max(0.0, std::min(y1, a.wing.elevon_y_outer) - std::max(y0, a.wing.elevon_y_inner));
      s.elevon_fraction = ov / s.width;
      strips_.push_back(s);
    }
  }
}

double AeroModel::RotorSpeed(double t_static) const {
  return a_.rotor.max_speed * std::sqrt(std::max(t_static, 0.0) / a_.rotor.max_thrust());
}

double AeroModel::RotorThrust(double t_static, double v_axial) const {
  if (t_static <= 0) return 0.0;
  const double n = RotorSpeed(t_static) / (2 * kPi);
  const double J = std::max(v_axial, 0.0) / std::max(n * a_.rotor.diameter, 1e-6);
  return t_static * std::max(0.0, 1.0 - J / a_.rotor.zero_thrust_advance);
}

Wrench AeroModel::Compute(const BodyState& body, const ActuatorVector& act, const ActuatorVector& act_rate,
                          const Vector3d& wind_W, const ForceOptions& opt, AeroDiagnostics* diag) const {
  const auto& rp = a_.rotor;
  const double rho = a_.aero.air_density;
  const double R = 0.5 * rp.diameter;
  const double A = rp.disk_area();
  const Eigen::Matrix3d R_BW = body.q_WB.conjugate().toRotationMatrix();
  const Vector3d v_air_B = R_BW * (body.v_W - wind_W);  // aircraft velocity relative to the air
  const Vector3d& w = body.w_B;

  Wrench rotors, wing;
  struct Wash {
    double y = 0, radius = 0, speed = 0, speed_at_wing = 0, immersion = 0, perp2 = 0;
    Vector3d dir_B = Vector3d::Zero(), hub_B = Vector3d::Zero();  // wash direction (-axis), disk centre
  };
  std::array<Wash, 2> wash{};

  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? -1.0 : 1.0;
    const double delta = act[kTiltL + k];
    const double sd = std::sin(delta), cd = std::cos(delta);
    const Vector3d n(-sd, 0, -cd);           // thrust axis
    const Vector3d dn(-cd, 0, sd);           // d n / d delta
    const Vector3d hub = Vector3d(0, side * rp.arm_y, -rp.arm_z) + rp.disk_offset * n;
    const Vector3d v_hub = v_air_B + w.cross(hub);
    const double v_ax = v_hub.dot(n);
    const Vector3d v_edge_vec = v_hub - v_ax * n;
    const double v_edge = v_edge_vec.norm();
    const double t_static = act[kThrustL + k];
    const double omega = RotorSpeed(t_static);
    const double T = opt.rotor_aero ? RotorThrust(t_static, v_ax) : std::max(t_static, 0.0);

    Vector3d f = T * n;
    if (opt.rotor_aero && v_edge > 1e-9 && omega > 1e-6) {
      const double mu = v_edge / (omega * R);
      f -= rp.h_force_coeff * T * mu * v_edge_vec / v_edge;
    }
    Vector3d tq = hub.cross(f);
    if (opt.rotor_torques) {
      const double spin = (k == 0 ? 1.0 : -1.0) * rp.spin_left;
      const Vector3d h = rp.rotor_inertia * omega * spin * n;  // rotor angular momentum
      tq -= spin * rp.torque_ratio * T * n;                    // reaction torque
      tq -= w.cross(h) + rp.rotor_inertia * omega * spin * act_rate[kTiltL + k] * dn;  // gyroscopic
    }
    rotors.force_B += f;
    rotors.torque_B += tq;

    const double vi = InducedVelocity(T, rho, A, v_ax, v_edge);
    // Slipstream at the wing, evaluated once per rotor at the mid-chord behind
    // the rotor: development (induced velocity grows from v_i at the disk
    // towards 2 v_i), contraction (mass conservation) and where the slipstream
    // passes the wing. The induced velocity stays along the rotor axis (-n,
    // momentum theory), but the jet is convected by the free stream: the air
    // leaving the disk centre moves along -n at v_ax + v(s) (s: distance along
    // -n) and with the free stream across the axis. It reaches the wing's
    // station s = d after the transit time t_d = int_0^d ds / (v_ax + v(s)),
    // so the straight slipstream axis from the hub to that point is the
    // resultant of the free stream and the jet at v_bar = d / t_d - v_ax, the
    // transit-time mean of the developing jet (between v_i at the disk, the
    // classical wake skew, and v_s at the wing). Only the free stream's
    // components in the wing plane (chordwise z_B, spanwise y_B) move the
    // slipstream here; its component normal to the wing is left out (over the
    // chord the wing stops it; ahead of the leading edge it is not modelled).
    // In hover the axis is -n. Flow reversed through the disk (v_ax + v_i <= 0,
    // windmill state: the wake is blown forward) or a wing upstream of the
    // swept axis leaves the wing unwashed.
    Wash& wk = wash[k];
    wk.y = side * rp.arm_y;
    wk.dir_B = -n;
    wk.hub_B = hub;
    wk.speed = vi;
    Vector3d axis = wk.dir_B;
    double immersion_scale = 1.0;
    if (vi > 0) {
      const Vector3d p_mid(0, wk.y, rotor_mid_chord_z_);
      const Vector3d rel = p_mid - hub;
      const double d = std::max(0.0, rel.dot(wk.dir_B));
      const double v_s = vi * (1 + d / std::sqrt(d * d + R * R));
      const double v_in = std::max(0.0, v_ax);
      wk.radius = R * std::sqrt((v_in + vi) / (v_in + v_s)) * a_.aero.wash_span_factor;
      wk.speed_at_wing = v_s;
      if (v_ax + vi <= 0) {
        immersion_scale = 0.0;  // the wake is blown forward, away from the wing
      } else if (v_edge > 1e-9) {
        // Transit time from the disk to the station s_end along -n, 4-point
        // Gauss-Legendre (smooth integrand, the jet speed grows over ~R).
        auto transit = [&](double s_end) {
          static constexpr double kX[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                           0.8611363115940526};
          static constexpr double kW[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                           0.3478548451374538};
          double sum = 0;
          for (int q = 0; q < 4; ++q) {
            const double sq = 0.5 * s_end * (1 + kX[q]);
            sum += kW[q] / (v_ax + vi * (1 + sq / std::sqrt(sq * sq + R * R)));
          }
          return 0.5 * s_end * sum;
        };
        Vector3d v_free = -v_hub;  // free stream at the hub, relative to the aircraft
        v_free.x() = 0.0;          // in the wing plane
        const double v_bar = d > 1e-9 ? d / transit(d) - v_ax : vi;  // limit d -> 0: v_i
        const Vector3d resultant = v_free + v_bar * wk.dir_B;
        const double norm = resultant.norm();
        if (norm > 1e-9) {
          axis = resultant / norm;
        } else {
          immersion_scale = 0.0;
        }
      }
      // Closest approach of the axis ray (from the hub) to the spanwise line
      // through the mid-chords: the spanwise offset moves the slipstream's
      // centre along the span, the rest is its distance off the chord line.
      // With the axis in the x-z plane this is the point-to-axis distance.
      const Vector3d axis_xz(axis.x(), 0.0, axis.z());
      const double xz2 = 1.0 - axis.y() * axis.y();
      if (xz2 < 1e-12) immersion_scale = 0.0;  // the wake runs along the span, off the chord line
      const double t = xz2 < 1e-12 ? 0.0 : std::max(0.0, rel.dot(axis_xz) / xz2);
      wk.y += t * axis.y();
      const double dist = (rel - t * axis_xz).norm();
      wk.perp2 = dist * dist;
      wk.immersion = immersion_scale * std::max(0.0, 1.0 - wk.perp2 / (wk.radius * wk.radius));
    }
    if (diag) {
      diag->rotors[k] = {T, omega, vi, 0.0, n, hub, axis, wk.y, wk.immersion};
    }
  }

  if (opt.wing) {
    const auto& ap = a_.aero;
    if (diag) diag->strips.resize(strips_.size());
    for (size_t j = 0; j < strips_.size(); ++j) {
      const Strip& s = strips_[j];
      const Vector3d r(0, s.y, s.z_qc);
      const Vector3d u = -(v_air_B + w.cross(r));  // flow relative to the strip
      const double elevon = s.y < 0 ? act[kElevonL] : act[kElevonR];
      // Upward deflection reduces lift: negative angle shift.
      const double shift = -flap_tau_ * ap.flap_efficiency * elevon * s.elevon_fraction;

      auto strip_force = [&](const Vector3d& uf, double& alpha_out, double& q_out) {
        const double ux = uf.x(), uz = uf.z();
        const double V2 = ux * ux + uz * uz;
        alpha_out = diag ? std::atan2(-ux, uz) : 0.0;
        if (V2 < 1e-12) {
          q_out = 0;
          return std::pair<Vector3d, double>(Vector3d::Zero(), 0.0);
        }
        const double inv_v = 1.0 / std::sqrt(V2);
        const double ca = uz * inv_v, sa = -ux * inv_v;  // angle of attack of the flow
        const SectionCoefficients c = SectionFast(section_, ca, sa, shift);
        const double q = 0.5 * rho * V2;
        q_out = q;
        const Vector3d eD(-sa, 0, ca);  // drag along the flow, lift normal to it
        const Vector3d eL(-ca, 0, -sa);
        return std::pair<Vector3d, double>(q * s.chord * (c.cl * eL + c.cd * eD), q * s.chord * s.chord * c.cm);
      };

      double alpha0, q0;
      const auto [f_free, m_free] = strip_force(u, alpha0, q0);  // per metre of span
      Vector3d f_span = f_free;
      double m_span = m_free;
      double washed_total = 0, alpha_w = alpha0;
      if (opt.propwash) {
        for (const Wash& wk : wash) {
          if (wk.speed <= 0 || wk.immersion <= 0) continue;
          // Span overlap of the slipstream with this strip.
          const double y0 = s.y - 0.5 * s.width, y1 = s.y + 0.5 * s.width;
          const double ov = std::max(0.0, std::min(y1, wk.y + wk.radius) - std::max(y0, wk.y - wk.radius));
          if (ov <= 0) continue;
          const double f_span_frac = ov / s.width;
          // Round slipstream: the wash fades towards its edge, spanwise and off the chord plane.
          const double dy = s.y - wk.y;
          const double g = std::max(0.0, 1.0 - (wk.perp2 + dy * dy) / (wk.radius * wk.radius));
          if (g <= 0) continue;
          const double v_s = wk.speed_at_wing, Rs = wk.radius;
          const Vector3d uw = u + g * v_s * wk.dir_B;
          double aw, qw;
          auto [fw, mw] = strip_force(uw, aw, qw);
          // A wing can turn at most the momentum of a slipstream narrower than its chord.
          const double kappa_jet = std::min(1.0, ap.jet_turning * kPi * Rs / (s.chord * lift_slope_));
          const double u2 = u.x() * u.x() + u.z() * u.z();
          const double vw2 = g * g * v_s * v_s;
          const double kappa = kappa_jet + (1 - kappa_jet) * u2 / (u2 + vw2);
          f_span += f_span_frac * kappa * (fw - f_free);
          m_span += f_span_frac * kappa * (mw - m_free);
          washed_total += f_span_frac;
          alpha_w = aw;
          if (diag) diag->rotors[&wk - wash.data()].wash_radius = Rs;
        }
      }
      const Vector3d f = f_span * s.width;
      wing.force_B += f;
      wing.torque_B += r.cross(f) + Vector3d(0, m_span * s.width, 0);
      if (diag) diag->strips[j] = {s.y, alpha0, alpha_w, washed_total, q0, f};
    }
  }
  if (diag) {
    diag->wing = wing;
    diag->rotors_total = rotors;
  }
  Wrench total = rotors;
  total += wing;
  return total;
}

}  // namespace tiltsitter

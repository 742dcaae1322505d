// Force model checks against independent computations.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "tiltsitter/math/rotation.h"
#include "tiltsitter/model/aero.h"
#include "tiltsitter/model/airframe.h"

namespace tiltsitter {
namespace {

constexpr double kHoverThrust = 2.4;  // N per rotor, about m g / 2

Wrench Mirror(const Wrench& w) {
  // Reflection y -> -y: forces (polar) flip y; torques (axial) flip x and z.
  Wrench m;
  m.force_B = Vector3d(w.force_B.x(), -w.force_B.y(), w.force_B.z());
  m.torque_B = Vector3d(-w.torque_B.x(), w.torque_B.y(), -w.torque_B.z());
  return m;
}

TEST(Aero, MirrorSymmetry) {
  Airframe a;
  AeroModel m(a);
  BodyState s;
  s.q_WB = QuatFromEulerZXY({0.3, -0.7, 0.4});
  s.v_W = Vector3d(5.0, -2.0, 1.0);
  s.w_B = Vector3d(0.4, -0.3, 0.2);
  const Vector3d wind_W(1.0, 2.0, -0.5);
  const ActuatorVector u{0.3, -0.5, 2.0, 3.1, 0.4, -0.2};
  const ActuatorVector ur{0.5, -0.3, 0.1, -0.4, 0, 0};
  const Wrench w = m.Compute(s, u, ur, wind_W);
  // Mirrored state: reflect the world in the plane y_B: conjugate the attitude by the reflection.
  BodyState sm;
  const Eigen::Matrix3d S = Eigen::Vector3d(1, -1, 1).asDiagonal();
  const Eigen::Matrix3d R = S * s.q_WB.toRotationMatrix() * S;
  sm.q_WB = Quaterniond(R);
  sm.v_W = S * s.v_W;
  sm.w_B = -(S * s.w_B);
  const ActuatorVector um{u[1], u[0], u[3], u[2], u[5], u[4]};
  const ActuatorVector urm{ur[1], ur[0], ur[3], ur[2], ur[5], ur[4]};
  const Wrench wm = m.Compute(sm, um, urm, S * wind_W);
  const Wrench expect = Mirror(w);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(wm.force_B[i], expect.force_B[i], 1e-12);
    EXPECT_NEAR(wm.torque_B[i], expect.torque_B[i], 1e-12);
  }
}

TEST(Aero, SymmetricHoverHasNoMomentAndNoSideForce) {
  Airframe a;
  AeroModel m(a);
  const Wrench w = m.Compute(BodyState{}, {0, 0, kHoverThrust, kHoverThrust, 0, 0}, {}, Vector3d::Zero());
  EXPECT_NEAR(w.torque_B.norm(), 0.0, 1e-12);
  EXPECT_NEAR(w.force_B.x(), 0.0, 1e-12);
  EXPECT_NEAR(w.force_B.y(), 0.0, 1e-12);
  EXPECT_LT(w.force_B.z(), -2 * kHoverThrust * 0.95);  // wash drag on the wing is small
}

// Paper, rotor-moment equation: M = [b TL cos dL - b TR cos dR, l TL sin dL + l TR sin dR, -b TL sin dL + b TR sin dR].
Vector3d PaperRotorMoment(const Airframe& a, const ActuatorVector& u) {
  const double b = a.rotor.arm_y, l = a.rotor.arm_z;
  return Vector3d(b * u[2] * std::cos(u[0]) - b * u[3] * std::cos(u[1]),
                  l * u[2] * std::sin(u[0]) + l * u[3] * std::sin(u[1]),
                  -b * u[2] * std::sin(u[0]) + b * u[3] * std::sin(u[1]));
}

TEST(Aero, RotorEffectivenessEqualsPaperDerivative) {
  Airframe a;
  AeroModel m(a);
  ForceOptions rotor_only{false, false, false, false};
  const ActuatorVector u{0.2, -0.35, 2.3, 2.6, 0, 0};
  constexpr double kH = 1e-6;  // central differences: truncation ~h^2, far below 1 %
  for (int i = 0; i < 4; ++i) {
    ActuatorVector up = u, um = u;
    up[i] += kH;
    um[i] -= kH;
    const Vector3d fd = (m.Compute(BodyState{}, up, {}, Vector3d::Zero(), rotor_only).torque_B -
                         m.Compute(BodyState{}, um, {}, Vector3d::Zero(), rotor_only).torque_B) / (2 * kH);
    // Analytic derivative of the paper's equation.
    Vector3d an;
    const int k = i % 2;
    const double T = u[2 + k], d = u[k], sgn = k == 0 ? 1.0 : -1.0;
    const double b = a.rotor.arm_y, l = a.rotor.arm_z;
    if (i < 2) {
      an = Vector3d(-sgn * b * T * std::sin(d), l * T * std::cos(d), -sgn * b * T * std::cos(d));
    } else {
      an = Vector3d(sgn * b * std::cos(d), l * std::sin(d), -sgn * b * std::sin(d));
    }
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(fd[r], an[r], 0.01 * an.norm()) << "actuator " << i << " row " << r;
    }
  }
  // And the moment itself equals the paper's equation.
  const Vector3d M = m.Compute(BodyState{}, u, {}, Vector3d::Zero(), rotor_only).torque_B;
  EXPECT_NEAR((M - PaperRotorMoment(a, u)).norm(), 0.0, 1e-12);
}

TEST(Aero, InducedVelocityMomentumTheory) {
  const double rho = 1.225, A = 0.0127, T = 2.4;
  const double vh = std::sqrt(T / (2 * rho * A));
  EXPECT_NEAR(InducedVelocity(T, rho, A, 0, 0), vh, 1e-9);
  // Axial climb: v = -V/2 + sqrt(V^2/4 + vh^2).
  const double V = 3.0;
  EXPECT_NEAR(InducedVelocity(T, rho, A, V, 0), -V / 2 + std::sqrt(V * V / 4 + vh * vh), 1e-9);
  // Fast edgewise flight: v -> vh^2 / V.
  EXPECT_NEAR(InducedVelocity(T, rho, A, 0, 40.0), vh * vh / 40.0, 0.01 * vh * vh / 40.0);
  // Vortex ring state: induced velocity rises above hover in slow descent.
  EXPECT_GT(InducedVelocity(T, rho, A, -0.5 * vh, 0), vh);
}

// In descent (v_ax < 0) with a little edgewise flow the induced velocity blends the axial
// vortex-ring fit with Glauert's relation v sqrt(v_edge^2 + (v_ax + v)^2) = vh^2, whose left side
// is not monotone there and can have three roots; the model takes the smallest (the branch that
// continues the hover solution). Here it is found independently: the first sign change on a fine
// grid over [0, vh + |v_ax|], then bisection in that cell; the blend rebuilt from it agrees with
// the model, which stays bounded. Before, a Newton step at f' <= 0 could throw v to ~1e8 m/s
// (found by a pivot take-off lying flat in the ground boundary layer: thrust 0.01 N, 0.9 m/s of
// wind along the rotor axis, 3e10 N on the wing).
TEST(Aero, InducedVelocityInDescentIsTheSmallestGlauertRoot) {
  const double rho = 1.225, A = 0.0127;
  for (double T : {0.010042, 0.5, 2.4}) {
    const double vh = std::sqrt(T / (2 * rho * A));
    for (double xa : {-0.05, -0.5, -1.0, -1.5, -1.99, -2.5, -6.0}) {
      for (double xe : {1e-6, 0.01, 0.05, 0.3, 1.0, 3.0}) {
        const double v_ax = xa * vh, v_edge = xe * vh;
        auto f = [&](double v) { return v * std::sqrt(v_edge * v_edge + (v_ax + v) * (v_ax + v)) - vh * vh; };
        const double top = vh + std::max(0.0, -v_ax);
        const int cells = 20000;
        double lo = 0, hi = top;
        for (int i = 1; i <= cells; ++i) {
          if (f(top * i / cells) >= 0) {
            lo = top * (i - 1) / cells;
            hi = top * i / cells;
            break;
          }
        }
        for (int i = 0; i < 200; ++i) {
          const double m = 0.5 * (lo + hi);
          (f(m) < 0 ? lo : hi) = m;
        }
        const double root = 0.5 * (lo + hi);
        const double axial = xa >= -2.0
                                 ? vh * (1.0 - 1.125 * xa - 1.372 * xa * xa - 1.718 * xa * xa * xa - 0.655 * xa * xa * xa * xa)
                                 : vh * (-xa / 2 - std::sqrt(xa * xa / 4 - 1));
        // With edgewise flow the fit is lowered near v_ax = 0 by vh - (Glauert's root at v_ax = 0),
        // fading out over kVortexRingFade vh (that root found the same way, independently).
        auto f0 = [&](double v) { return v * std::sqrt(v_edge * v_edge + v * v) - vh * vh; };
        double lo0 = 0, hi0 = vh;
        for (int i = 0; i < 200; ++i) {
          const double m = 0.5 * (lo0 + hi0);
          (f0(m) < 0 ? lo0 : hi0) = m;
        }
        const double shift = (vh - 0.5 * (lo0 + hi0)) * std::max(0.0, 1.0 + xa / kVortexRingFade);
        const double w = std::exp(-xe * xe);
        const double vi = InducedVelocity(T, rho, A, v_ax, v_edge);
        ASSERT_TRUE(std::isfinite(vi));
        EXPECT_NEAR(vi, w * (axial - shift) + (1 - w) * root, 1e-9 * vh)
            << "T " << T << " v_ax/vh " << xa << " v_edge/vh " << xe;
        EXPECT_LE(vi, std::max(axial, vh + std::abs(v_ax)) + 1e-12);
      }
    }
  }
}

// Continuity at v_ax = 0: with edgewise flow the climb branch is Glauert's root, and the
// descent branch must meet it there (the vortex-ring fit is lowered near v_ax = 0 by the
// edgewise reduction of the hover value). Before it jumped by up to 10 % of v_i (9.1 % at
// 3 N with 8 m/s edgewise), which hovering in wind crosses all the time. No step inside the
// fade band either, and axial descent (no edgewise flow) is exactly the fit.
TEST(Aero, InducedVelocityIsContinuousAtZeroAxialInflow) {
  const double rho = 1.225, A = 0.0127;
  for (double T : {0.5, 2.4, 6.0}) {
    const double vh = std::sqrt(T / (2 * rho * A));
    for (double xe : {0.0, 0.1, 0.5, 0.9, 1.5, 3.0}) {
      const double v_edge = xe * vh, eps = 1e-9 * vh;
      const double up = InducedVelocity(T, rho, A, eps, v_edge);
      const double down = InducedVelocity(T, rho, A, -eps, v_edge);
      EXPECT_NEAR(up, down, 1e-6 * vh) << "T " << T << " v_edge/vh " << xe;
      // Monotone-free but bounded variation across the band: sample it finely.
      double prev = InducedVelocity(T, rho, A, 0.0, v_edge), max_step = 0;
      for (int i = 1; i <= 1000; ++i) {
        const double v = InducedVelocity(T, rho, A, -kVortexRingFade * vh * i / 1000.0, v_edge);
        max_step = std::max(max_step, std::abs(v - prev));
        prev = v;
      }
      EXPECT_LT(max_step, 2e-3 * vh) << "T " << T << " v_edge/vh " << xe;
    }
    const double x = -0.1;
    EXPECT_EQ(InducedVelocity(T, rho, A, x * vh, 0.0),
              vh * (1.0 - 1.125 * x - 1.372 * x * x - 1.718 * x * x * x - 0.655 * x * x * x * x));
  }
}

// Bounded forces over the whole input box (a property test, seeded): random attitude-free
// air-relative velocities 1e-4..30 m/s in any direction, body rates up to 5 rad/s, tilts and
// elevons over their range, thrusts from 0 through tiny (1e-6 N) to full, tilt rates up to the
// servo limit. Every wrench is finite and below what momentum theory and a flat plate allow:
// |F| <= 4 T_max + 0.5 rho S 3 (V + 2 v_h,max + 2 |w| b)^2, |M| <= 0.5 m x that + 1 N m. The
// unbracketed descent solver broke this by ten orders of magnitude at 0.01 N of thrust.
TEST(Aero, WrenchIsBoundedOverTheInputBox) {
  const Airframe a;
  const AeroModel model(a);
  const double t_max = a.rotor.max_thrust(), rho = a.aero.air_density;
  const double area = a.rotor.disk_area();
  const double vh_max = std::sqrt(t_max / (2 * rho * area));
  const double max_def = std::max(a.actuators.max_tilt, a.actuators.max_elevon);
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto logu = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
  double worst = 0;
  for (int k = 0; k < 200000; ++k) {
    Vector3d dir(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    if (dir.norm() < 1e-3) dir = Vector3d::UnitX();
    const double V = k % 2 ? logu(1e-4, 2.0) : 30.0 * u(rng);
    BodyState b;
    b.v_W = V * dir.normalized();  // q_WB identity: the body sees -v_W as its air
    if (k % 3) b.w_B = Vector3d(10 * u(rng) - 5, 10 * u(rng) - 5, 10 * u(rng) - 5);
    ActuatorVector act{}, rate{};
    for (int i : {kTiltL, kTiltR, kElevonL, kElevonR}) act[i] = (2 * u(rng) - 1) * max_def;
    for (int i : {kThrustL, kThrustR}) {
      const int mode = static_cast<int>(3 * u(rng));
      act[i] = mode == 0 ? 0.0 : mode == 1 ? logu(1e-6, 0.1) : t_max * u(rng);
    }
    rate[kTiltL] = (2 * u(rng) - 1) * a.actuators.servo_rate;
    rate[kTiltR] = (2 * u(rng) - 1) * a.actuators.servo_rate;
    const Wrench w = model.Compute(b, act, rate, Vector3d::Zero());
    ASSERT_TRUE(w.force_B.allFinite() && w.torque_B.allFinite()) << k;
    const double vmax = V + 2 * vh_max + 2 * b.w_B.norm() * 0.5 * a.wing.span;
    const double f_bound = 4 * t_max + 0.5 * rho * a.wing.area() * 3.0 * vmax * vmax;
    worst = std::max(worst, w.force_B.norm() / f_bound);
    ASSERT_LE(w.force_B.norm(), f_bound) << "k " << k << " V " << V << " thrust " << act[kThrustL] << ", "
                                         << act[kThrustR];
    ASSERT_LE(w.torque_B.norm(), 0.5 * f_bound + 1.0) << "k " << k;
  }
  EXPECT_GT(worst, 0.01);  // the bound is not vacuous: some inputs come within a factor 100 of it
}

TEST(Aero, SectionFullEnvelope) {
  AeroParams p;
  const double a = 3.66, ar = 3.5;
  // Attached flow: linear lift; flat plate at 90 deg: no lift, drag cd_max; 180 deg: no lift.
  EXPECT_NEAR(Section(p, a, ar, 0.02, 0, 0.17, 0.25).cl, a * 0.02, 0.02 * a * 0.02);
  // The attached branch keeps a weight of ~1e-7 at 90 deg (rational blend), hence 1e-5.
  EXPECT_NEAR(Section(p, a, ar, kPi / 2, 0, 0.17, 0.25).cl, 0.0, 1e-5);
  EXPECT_NEAR(Section(p, a, ar, kPi / 2, 0, 0.17, 0.25).cd, p.cd0 + p.cd_max, 1e-6);
  EXPECT_NEAR(Section(p, a, ar, kPi, 0, 0.17, 0.25).cl, 0.0, 1e-5);
  // Symmetric airfoil: cl odd, cd even in alpha over the whole range.
  for (double al = -3.1; al < 3.1; al += 0.05) {
    const auto c1 = Section(p, a, ar, al, 0, 0.17, 0.25), c2 = Section(p, a, ar, -al, 0, 0.17, 0.25);
    EXPECT_NEAR(c1.cl, -c2.cl, 1e-12);
    EXPECT_NEAR(c1.cd, c2.cd, 1e-12);
    EXPECT_GT(c1.cd, 0.0);
  }
  // Stall: lift beyond the stall angle drops below the linear value.
  EXPECT_LT(Section(p, a, ar, 0.5, 0, 0.17, 0.25).cl, 0.6 * a * 0.5);
  // The flap works in forward flow and loses most of its effect in reversed flow.
  const double fwd = Section(p, a, ar, 0, 0.1, 0.17, 0.25).cl - Section(p, a, ar, 0, 0, 0.17, 0.25).cl;
  const double rev = Section(p, a, ar, kPi, 0.1, 0.17, 0.25).cl - Section(p, a, ar, kPi, 0, 0.17, 0.25).cl;
  EXPECT_GT(std::abs(fwd), 3 * std::abs(rev));
}

// Attached flow: the elevon turns the section's flow angle by its effective
// shift (thin-airfoil theory: the lift slope per unit shift is the lift
// slope), and moves the stall by flap_stall_shift of it, so the lift peak's
// angle moves by about that share while the peak itself rises (a plain flap
// raises the maximum lift). With flap_stall_shift = 1 the attached part turns
// whole and the peak keeps its height; the separated branch, taken at the flow
// angle rather than the turned one, moves the peak by up to ~0.012 rad and
// 0.012 in c_l more (measured; the tolerances below).
TEST(Aero, ElevonTurnsTheAttachedFlowAndMovesTheStallByItsShare) {
  const double a = 3.66, ar = 3.5, E = 0.25;
  for (double kappa : {0.6, 1.0, 0.3}) {
    AeroParams p;
    p.flap_stall_shift = kappa;
    const SectionConstants k(p, a, ar, FlapMomentRatio(E), E);
    // d cl / d shift at zero angle and deflection: the lift slope (2 a tan(x/2) ~ a x).
    const double h = 1e-6;
    const double slope = (SectionFast(k, 1.0, 0.0, h).cl - SectionFast(k, 1.0, 0.0, -h).cl) / (2 * h);
    EXPECT_NEAR(slope, a, 1e-6 * a) << kappa;
    // The lift peak over alpha for shifts 0 and 0.1 rad (flow from the leading edge).
    auto peak = [&](double shift, double& at) {
      double best = -1e9;
      for (double al = 0.0; al < 0.5; al += 1e-5) {
        const double cl = SectionFast(k, std::cos(al), std::sin(al), shift).cl;
        if (cl > best) {
          best = cl;
          at = al;
        }
      }
      return best;
    };
    double at0 = 0, at1 = 0;
    const double cl0 = peak(0.0, at0), cl1 = peak(0.1, at1);
    EXPECT_NEAR(at0 - at1, kappa * 0.1, 0.015) << kappa;
    if (kappa < 1) {
      EXPECT_GT(cl1 - cl0, 0.5 * (1 - kappa) * a * 0.1) << kappa;
    } else {
      EXPECT_NEAR(cl1, cl0, 0.02) << kappa;
    }
  }
}

// Past the stall the section is two flat plates: the fixed part at the flow
// angle and the elevon (chord ratio E) turned by d = flap_shift / tau(E),
// each with the normal force cd_max sin(its angle to the flow) along its own
// normal, the elevon's at its own mid-chord (on the deflected elevon). Reference: the elevon
// plate's force from vectors (flow direction, plate direction) and its moment
// about c/4 as r x F with r from the hinge along the plate, less those of the
// undeflected plate, projected on the lift and drag directions. At 70-150 deg and -150 to -70 deg (flow on either face, from
// the leading edge or, past 90 deg, from the trailing edge, where the elevon
// is the plate's leading part) the attached weights are below 1e-5.
TEST(Aero, SeparatedElevonIsASecondPlate) {
  AeroParams p;
  const double a = 3.66, ar = 3.5, E = 0.25, tau = FlapTau(E);
  const SectionConstants k(p, a, ar, FlapMomentRatio(E), E);
  std::vector<double> angles;
  for (double al = 70 * kDegToRad; al <= 150 * kDegToRad; al += 0.05) {
    angles.push_back(al);
    angles.push_back(-al);
  }
  for (double al : angles) {
    for (double shift : {-0.34, -0.1, 0.05, 0.2, 0.34}) {
      const double ca = std::cos(al), sa = std::sin(al);
      const SectionCoefficients c = SectionFast(k, ca, sa, shift), c0 = SectionFast(k, ca, sa, 0.0);
      // x_B, z_B components: the flow (from the leading edge at alpha) moves along u; a plate
      // with direction t (leading to trailing edge) and normal n = (-t_z, t_x) is pushed along
      // n by cd_max (u . n), the flow's normal component (sin of its angle to the plate).
      const double ux = -sa, uz = ca;
      // Its moment about the quarter chord (x, z) = (0, c/4), per q c^2: the force at the plate's
      // mid-chord r = hinge (0, 1 - E) + (E / 2) t, M_y = (r - c/4) x F.
      auto plate = [&](double d, double& fx, double& fz, double& my) {
        const double tx = std::sin(d), tz = std::cos(d);  // the elevon turned by d (more lift for d > 0)
        const double nx = -tz, nz = tx;
        const double un = ux * nx + uz * nz;
        fx = E * p.cd_max * un * nx;
        fz = E * p.cd_max * un * nz;
        const double rx = 0.5 * E * tx, rz = 1 - E + 0.5 * E * tz - 0.25;
        my = rz * fx - rx * fz;
      };
      double fx1, fz1, m1, fx0, fz0, m0;
      plate(shift / tau, fx1, fz1, m1);
      plate(0.0, fx0, fz0, m0);
      const double dfx = fx1 - fx0, dfz = fz1 - fz0;
      // lift along (-ca, -sa), drag along (-sa, ca) in (x_B, z_B)
      const double dcl = -ca * dfx - sa * dfz, dcd = -sa * dfx + ca * dfz;
      const double dcm = m1 - m0;
      EXPECT_NEAR(c.cl - c0.cl, dcl, 1e-5) << al << " " << shift;
      EXPECT_NEAR(c.cd - c0.cd, dcd, 1e-5) << al << " " << shift;
      EXPECT_NEAR(c.cm - c0.cm, dcm, 1e-5) << al << " " << shift;
      // A strip the elevon covers on the span fraction f (its shift the span average f x shift):
      // f of the covered section plus 1 - f of the bare one, the plate turned by the whole angle.
      for (double f : {0.3, 0.7}) {
        const SectionCoefficients cf = SectionFast(k, ca, sa, f * shift, f);
        EXPECT_NEAR(cf.cl, f * c.cl + (1 - f) * c0.cl, 1e-5) << al << " " << shift << " " << f;
        EXPECT_NEAR(cf.cd, f * c.cd + (1 - f) * c0.cd, 1e-5) << al << " " << shift << " " << f;
        EXPECT_NEAR(cf.cm, f * c.cm + (1 - f) * c0.cm, 1e-5) << al << " " << shift << " " << f;
      }
    }
  }
  // A vanishing covered fraction leaves the bare section (a subnormal one gave 0 x inf = NaN).
  for (double f : {0.0, 1e-309, 1e-320}) {
    const SectionCoefficients c = SectionFast(k, std::cos(1.2), std::sin(1.2), 0.0, f);
    const SectionCoefficients bare = SectionFast(k, std::cos(1.2), std::sin(1.2), 0.0);
    EXPECT_EQ(c.cl, bare.cl) << f;
    EXPECT_EQ(c.cd, bare.cd) << f;
    EXPECT_EQ(c.cm, bare.cm) << f;
  }
  // Continuous over the whole circle for any elevon (no jump between the branches).
  for (double shift : {-0.34, 0.0, 0.21}) {
    double prev = SectionFast(k, std::cos(-kPi), std::sin(-kPi), shift).cl;
    for (double al = -kPi + 1e-4; al <= kPi; al += 1e-4) {
      const SectionCoefficients c = SectionFast(k, std::cos(al), std::sin(al), shift);
      ASSERT_LT(std::abs(c.cl - prev), 2e-3) << al << " " << shift;
      prev = c.cl;
    }
  }
}

// Each attached branch's lift, a half-angle tangent of the flap-turned angle,
// has a pole (180 deg forward, 0 reversed) that its stall weight, taken at an
// angle the elevon turns by only flap_stall_shift of its shift, does not
// reach: without a bound there, a small flap_stall_shift gave drag spikes of
// up to 1e11 at the turned poles. Over the allowed flap_stall_shift and
// reversed_flap_factor (0..1), stall angles 2-40 deg, and shifts up to what
// the largest flap efficiency and travel give (1.5 x 90 deg x tau), the flow
// placed at 1e-9..0.1 rad on either side of a turned pole: the section's drag
// stays within the flat plate's and its lift within the attached peak's
// bound. (The angle placing the turned angle there solves a + shift(a) = pole
// with the elevon's loss of effect in reversed flow restated here.)
// The flow angle whose flap-turned angle is `turned`: alpha + shift (fwd + (1 - fwd) rev) =
// turned with fwd = (1 + cos alpha) / 2 (the elevon's loss of effect in reversed flow), by
// fixed-point iteration (a contraction: |d shift / d alpha| <= |shift| (1 - rev) / 2 < 1).
double AlphaTurnedTo(double turned, double shift, double rev) {
  double al = turned;
  for (int it = 0; it < 60; ++it) {
    const double fwd = 0.5 * (1 + std::cos(al));
    al = turned - shift * (fwd + (1 - fwd) * rev);
  }
  return al;
}

TEST(Aero, AttachedBranchesStayBoundedAtTheirPoles) {
  const double a = 3.66, ar = 3.5, E = 0.25;
  const double max_shift = FlapTau(E) * 1.5 * 0.5 * kPi;
  double worst_cd = -1e9, worst_cl = 0;
  for (double stall_deg : {2.0, 12.0, 40.0}) {
    for (double kappa = 0.0; kappa <= 1.0001; kappa += 0.1) {
      for (double rev : {0.0, 0.5, 1.0}) {
        AeroParams p;
        p.flap_stall_shift = kappa;
        p.reversed_flap_factor = rev;
        p.stall_angle = stall_deg * kDegToRad;
        const SectionConstants k(p, a, ar, FlapMomentRatio(E), E);
        for (double shift = -max_shift; shift <= max_shift + 1e-9; shift += max_shift / 8) {
          for (double pole : {kPi, -kPi, 0.0}) {
            for (double eps = 0.1; eps > 1e-9; eps /= 3) {
              for (int side : {-1, 1}) {
                const double al = AlphaTurnedTo(pole + side * eps, shift, rev);
                const SectionCoefficients c = SectionFast(k, std::cos(al), std::sin(al), shift);
                ASSERT_TRUE(std::isfinite(c.cl) && std::isfinite(c.cd) && std::isfinite(c.cm));
                // Bounds: the attached lift at the stall angle turned by the largest shift, and
                // the flat plate (with its elevon plate) plus that lift's induced drag.
                const double cl_bound = 2 * a * std::tan(0.5 * (p.stall_angle + max_shift)) + p.cd_max;
                const double cd_bound = p.cd0 + p.cd_max * (1 + E) + cl_bound * cl_bound / (kPi * p.oswald * ar);
                worst_cd = std::max(worst_cd, c.cd - cd_bound);
                worst_cl = std::max(worst_cl, std::abs(c.cl) - cl_bound);
                EXPECT_LE(c.cd, cd_bound) << stall_deg << " " << kappa << " " << rev << " " << shift << " " << al;
                EXPECT_LE(std::abs(c.cl), cl_bound) << stall_deg << " " << kappa << " " << rev << " " << shift;
              }
            }
          }
        }
      }
    }
  }
  // Continuous through the turned poles, also with soft blends that leave a branch a weight
  // there: the difference across a pole vanishes with the distance from it (the tangent
  // folded back to T^2 / u beyond T; a cap at T changed sign there, a jump of 2 T x 2a x the
  // weight: up to 77 in c_l at exponent 2).
  for (int ex : {2, 4, 8}) {
    for (double stall_deg : {12.0, 40.0}) {
      for (double kappa : {0.0, 0.5}) {
        for (double rev : {0.5, 1.0}) {
          AeroParams p;
          p.stall_exponent = ex;
          p.stall_angle = stall_deg * kDegToRad;
          p.flap_stall_shift = kappa;
          p.reversed_flap_factor = rev;
          const SectionConstants k(p, a, ar, FlapMomentRatio(E), E);
          for (double shift : {-max_shift, -0.335, 0.335, max_shift}) {
            for (double pole : {kPi, 0.0}) {
              auto at = [&](double offset) {
                const double al = AlphaTurnedTo(pole + offset, shift, rev);
                return SectionFast(k, std::cos(al), std::sin(al), shift);
              };
              auto jump = [&](double eps) {
                const SectionCoefficients lo = at(-eps), hi = at(eps);
                return std::array<double, 3>{std::abs(hi.cl - lo.cl), std::abs(hi.cd - lo.cd),
                                             std::abs(hi.cm - lo.cm)};
              };
              const auto j4 = jump(1e-4), j5 = jump(1e-5);
              for (int q = 0; q < 3; ++q) {
                EXPECT_LE(j5[q], 0.2 * j4[q] + 1e-9)
                    << "exponent " << ex << " stall " << stall_deg << " kappa " << kappa << " rev " << rev
                    << " shift " << shift << " pole " << pole << " coefficient " << q;
              }
            }
          }
        }
      }
    }
  }
  // The default stall exponent leaves no trace of a branch near its turned pole at the
  // default stall angle: drag there is the flat plate's (the poles lie at 0 and 180 deg
  // of the turned angle, where the plate's normal force is small).
  for (double kappa : {0.0, 0.3, 0.6}) {
    AeroParams p;
    p.flap_stall_shift = kappa;
    p.reversed_flap_factor = 1.0;
    const SectionConstants k(p, a, ar, FlapMomentRatio(E), E);
    for (double shift : {-0.55, -0.335, 0.335, 0.55}) {
      for (double eps = 0.03; eps > 1e-9; eps /= 3) {
        const double al = kPi - eps - shift;  // the turned angle kPi - eps (rev = 1: the full shift)
        const SectionCoefficients c = SectionFast(k, std::cos(al), std::sin(al), shift);
        EXPECT_LT(c.cd, p.cd0 + p.cd_max * (1 + E) * std::abs(std::sin(al)) + 1e-3) << kappa << " " << shift << " " << eps;
      }
    }
  }
}

// At zero angle of attack an elevon keeps most of its lift over its travel
// (63 deg, shift tau * flap_efficiency * 63 deg): it passes its peak where its
// share of the shift reaches the stall and loses less than a fifth of it by
// the limit, smoothly. With flap_stall_shift = 1 the deflection turned the
// whole section into its stall and the lift at the limit fell to a fraction
// of its peak at mid-travel.
TEST(Aero, ElevonLiftDoesNotCollapseAtItsLimit) {
  const double a = 3.66, ar = 3.5, E = 0.25;
  AeroParams p;
  const double limit = FlapTau(E) * p.flap_efficiency * 63 * kDegToRad;
  auto lift_at_limit_over_peak = [&](double kappa) {
    AeroParams q = p;
    q.flap_stall_shift = kappa;
    const SectionConstants k(q, a, ar, FlapMomentRatio(E), E);
    double best = 0, prev = 0, drop = 0;
    for (int i = 0; i <= 630; ++i) {
      const double cl = SectionFast(k, 1.0, 0.0, limit * i / 630.0).cl;
      best = std::max(best, cl);
      drop = std::max(drop, prev - cl);
      prev = cl;
    }
    return std::make_pair(prev / best, drop);
  };
  const auto [now, drop] = lift_at_limit_over_peak(p.flap_stall_shift);
  EXPECT_GT(now, 0.8);
  EXPECT_LT(drop, 0.01);
  const double whole = lift_at_limit_over_peak(1.0).first;
  EXPECT_LT(whole, 0.6) << whole;
}

// The wing's wrench (evaluated as one vectorised batch of sections) equals the
// sum over the strips, recomputed here from the airframe's geometry, of the
// scalar Section() at each strip's angle of attack: flow from the rigid-body
// motion, elevon shifts up to beyond the series range of the flap's sincos
// (1 rad), a strip at rest in the air, and reversed flow.
// The wing's strips only: no slipstream, no rotor forces or torques.
ForceOptions WingAlone() {
  ForceOptions o;
  o.propwash = false;
  o.rotor_aero = false;
  o.rotor_torques = false;
  return o;
}

// Pitch damping of the bare wing in cruise (zero angle of attack, 15 m/s) by
// finite differences in the pitch rate, against quasi-steady thin-airfoil
// theory of a steady pull-up applied strip by strip: per unit span a couple
// -pi rho b^3 U q / 2 (b the half chord; C_m,q = -pi/4 per q c / 2U, the
// rotation's upwash along the chord as a camber) and the circulatory normal
// force of the angle of attack the rotation gives the three-quarter chord,
// q z_3/4 / U, at the quarter chord's arm from the CG (along -x_B): the
// section's at the mid-chord's angle q z_mid / U (its normal force turns
// with the drag) plus the slope a times q (c/4) / U.
TEST(Aero, PitchDampingInCruiseIsQuasiSteadyThinAirfoilTheory) {
  const Airframe a;
  const AeroModel m(a);
  const ForceOptions wing_only = WingAlone();
  const double U = 15.0, rho = a.aero.air_density, h = 1e-3;
  auto wrench = [&](double q) {
    BodyState s;
    s.v_W = Vector3d(0, 0, -U);  // identity attitude: flying nose (-z_B) first
    s.w_B = Vector3d(0, q, 0);
    return m.Compute(s, ActuatorVector{}, {}, Vector3d::Zero(), wing_only);
  };
  const Wrench wp = wrench(h), wm = wrench(-h);
  const double dM_dq = (wp.torque_B.y() - wm.torque_B.y()) / (2 * h);
  const double dFx_dq = (wp.force_B.x() - wm.force_B.x()) / (2 * h);
  // Section lift slope at zero angle of attack, by differences of the section model.
  const double d = 1e-6, ar = a.wing.aspect_ratio(), E = a.wing.elevon_chord_ratio;
  const double cl_a = (Section(a.aero, m.lift_slope(), ar, d, 0, FlapMomentRatio(E), E).cl -
                       Section(a.aero, m.lift_slope(), ar, -d, 0, FlapMomentRatio(E), E).cl) / (2 * d);
  // The normal force of a small angle alpha is q c (cl + cd) alpha to first order (the drag turns with the flow).
  const double cd_0 = Section(a.aero, m.lift_slope(), ar, 0, 0, FlapMomentRatio(E), E).cd;
  double want_M = 0, want_Fx = 0;
  const int n = a.wing.strips_per_half;
  const double half = 0.5 * a.wing.span;
  for (int i = 0; i < n; ++i) {
    const double y0 = half * i / n, y1 = half * (i + 1) / n, width = y1 - y0;
    const double c = a.wing.ChordAt(0.5 * (y0 + y1)), b = 0.5 * c;
    const double z_le = -a.mass.cg_from_le, z_qc = z_le + 0.25 * c, z_mid = z_le + 0.5 * c;
    const double dL_dq = 0.5 * rho * U * U * c * ((cl_a + cd_0) * z_mid + m.lift_slope() * 0.25 * c) / U;
    want_Fx += 2 * width * -dL_dq;
    want_M += 2 * width * (-0.5 * kPi * rho * b * b * b * U + z_qc * -dL_dq);
  }
  EXPECT_NEAR(dM_dq, want_M, 1e-3 * std::abs(want_M));
  EXPECT_NEAR(dFx_dq, want_Fx, 1e-3 * std::abs(want_Fx));
  // Most of it is the couple: -pi rho U / 16 * int c^3 dy = -5.3e-3 N m s here.
  EXPECT_LT(dM_dq, -0.005);
  EXPECT_GT(dM_dq, -0.01);
}

// A steady pull-up in attached flow (constant body-frame flow, wing alone) must
// not draw energy from the pitch rate: the part of the aero power
// P = F.v + M.w that is even in q, (P(q) + P(-q)) / 2 - P(0), is <= 0 (thin-
// airfoil theory: the rotation's circulatory lift is normal to the plate and
// the leading-edge suction is the mid-chord angle's, so ideal flow does no
// net work; the camber couple and the induced drag take energy out). Tilting
// the lift with the three-quarter chord's flow made it positive:
// +2.4e-3 W at 15 m/s, 1 rad/s.
TEST(Aero, SteadyPullUpDrawsNoEnergyFromThePitchRate) {
  const Airframe a;
  const AeroModel m(a);
  const ForceOptions wing_only = WingAlone();
  for (double U : {5.0, 15.0}) {
    for (double alpha : {-0.1, -0.05, 0.0, 0.05, 0.1}) {
      for (double q : {0.5, 1.0, 3.0}) {
        auto power = [&](double rate) {
          BodyState s;
          // identity attitude; the air meets the wing at alpha = atan2(-ux, uz), flow = -v
          s.v_W = Vector3d(-U * std::sin(alpha), 0, -U * std::cos(alpha));
          s.w_B = Vector3d(0, rate, 0);
          const Wrench wr = m.Compute(s, ActuatorVector{}, {}, Vector3d::Zero(), wing_only);
          return wr.force_B.dot(s.v_W) + wr.torque_B.dot(s.w_B);
        };
        const double even = 0.5 * (power(q) + power(-q)) - power(0.0);
        EXPECT_LE(even, 0.0) << "U " << U << " alpha " << alpha << " q " << q;
      }
    }
  }
}

TEST(Aero, WingWrenchIsTheSumOfItsSections) {
  Airframe a;
  a.aero.flap_efficiency = 1.5;  // shifts up to 0.91 x the deflection: some beyond 1 rad
  const AeroModel m(a);
  const double ar = a.wing.aspect_ratio();
  const double E = a.wing.elevon_chord_ratio;
  const int n = a.wing.strips_per_half;
  const double half = 0.5 * a.wing.span;
  ForceOptions wing_only;
  wing_only.propwash = false;
  wing_only.rotor_aero = false;
  wing_only.rotor_torques = false;
  struct Case {
    Vector3d v_W, w_B;
    EulerZXY euler;
    double elevon_L, elevon_R;
  };
  const Case cases[] = {
      {{0, 0, -16}, {0, 0, 0}, {0, -1.4, 0}, 0.2, -0.3},            // cruise
      {{3, -1, 2}, {0.5, -2, 1}, {0.3, -0.7, 0.4}, 1.1, -0.9},      // tumbling, large deflections
      {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 1.5, -1.5},                 // at rest: no force at all
      {{0, 0, 0}, {0, 0, 4}, {0, 0, 0}, 0.4, 0.4},                  // yaw rate: tips move, root at rest
      {{0, 0, 12}, {0.2, 0.1, 0}, {0, -1.5, 0}, -0.6, 0.7},         // flying backwards (reversed flow)
  };
  for (const Case& c : cases) {
    BodyState s;
    s.q_WB = QuatFromEulerZXY(c.euler);
    s.v_W = c.v_W;
    s.w_B = c.w_B;
    const ActuatorVector u{0, 0, 0, 0, c.elevon_L, c.elevon_R};
    AeroDiagnostics diag;
    const Wrench got = m.Compute(s, u, {}, Vector3d::Zero(), wing_only, &diag);
    const Vector3d v_air_B = s.q_WB.conjugate() * s.v_W;
    Vector3d force = Vector3d::Zero(), torque = Vector3d::Zero();
    for (int side = 0; side < 2; ++side) {
      for (int i = 0; i < n; ++i) {
        const double y0 = half * i / n, y1 = half * (i + 1) / n, yc = 0.5 * (y0 + y1), width = y1 - y0;
        const double y = side == 0 ? -yc : yc;
        const double chord = a.wing.ChordAt(yc);
        const Vector3d r(0, y, -a.mass.cg_from_le + 0.25 * chord);
        // The section in the flow at its mid-chord.
        const Vector3d r_mid(0, y, -a.mass.cg_from_le + 0.5 * chord);
        const Vector3d flow = -(v_air_B + s.w_B.cross(r_mid));
        const double in_elevon =
            std::max(0.0, std::min(y1, a.wing.elevon_y_outer) - std::max(y0, a.wing.elevon_y_inner)) / width;
        const double shift = -FlapTau(E) * a.aero.flap_efficiency * (side == 0 ? c.elevon_L : c.elevon_R) * in_elevon;
        const double alpha = std::atan2(-flow.x(), flow.z());
        const SectionCoefficients sc =
            Section(a.aero, m.lift_slope(), ar, alpha, shift, FlapMomentRatio(E), E, in_elevon);
        const double q = 0.5 * a.aero.air_density * (flow.x() * flow.x() + flow.z() * flow.z());
        const Vector3d lift_dir(-std::cos(alpha), 0, -std::sin(alpha)), drag_dir(-std::sin(alpha), 0, std::cos(alpha));
        const Vector3d f = q * chord * width * (sc.cl * lift_dir + sc.cd * drag_dir);
        force += f;
        torque += r.cross(f) + Vector3d(0, q * chord * chord * width * sc.cm, 0);
        // The pitch rate (half chord b, chordwise stream U): the circulation of the normal flow
        // at the three-quarter chord in the flow's sense, a normal force at the section's centre
        // of pressure (c/4 -> 3c/4 with the flow angle's cosine), and the camber couple
        // -pi rho b^3 |U| q / 2.
        const double b = 0.5 * chord, U = flow.z(), rho = a.aero.air_density;
        const double d_normal_flow = 0.25 * chord * s.w_B.y() * U / std::max(std::hypot(flow.x(), flow.z()), 1e-300);
        const double df = -0.5 * rho * chord * m.lift_slope() * sc.circulation * std::hypot(flow.x(), flow.z()) *
                          d_normal_flow * width;
        force.x() += df;
        torque += r.cross(Vector3d(df, 0, 0));
        torque.y() += chord * df * (0.25 - 0.25 * std::cos(alpha)) -
                      0.5 * kPi * rho * b * b * b * std::abs(U) * s.w_B.y() * width;
      }
    }
    const double scale = 1e-12 * (1 + force.norm());
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(got.force_B[k], force[k], scale) << "force " << k << " case " << (&c - cases);
      EXPECT_NEAR(diag.wing.force_B[k], force[k], scale);
      EXPECT_NEAR(got.torque_B[k], torque[k], scale) << "torque " << k << " case " << (&c - cases);
    }
    if (c.v_W.isZero() && c.w_B.isZero()) {
      EXPECT_EQ(got.force_B.norm(), 0.0);
    }
  }
}

TEST(Aero, FlapThinAirfoil) {
  // 25 % flap: tau = 1 - (theta - sin theta)/pi with cos theta = -0.5.
  EXPECT_NEAR(FlapTau(0.25), 1 - (2 * kPi / 3 - std::sqrt(3) / 2) / kPi, 1e-12);
  EXPECT_NEAR(FlapTau(0.25), 0.609, 1e-3);
}

TEST(Aero, AdvanceRatioReducesThrust) {
  Airframe a;
  AeroModel m(a);
  EXPECT_DOUBLE_EQ(m.RotorThrust(3.0, 0.0), 3.0);
  EXPECT_LT(m.RotorThrust(3.0, 10.0), 3.0);
  EXPECT_GT(m.RotorThrust(3.0, 10.0), 0.0);
  EXPECT_LT(m.RotorThrust(3.0, 20.0), m.RotorThrust(3.0, 10.0));
}


// Slipstream geometry by hand, independent of AeroModel: hub, mid-chord point
// behind the rotor, development and contraction of the jet at the wing.
struct HandWake {
  Vector3d n, hub, rel;  // thrust axis, disk centre, mid-chord point - hub
  double R, d, v_s, radius;
};
HandWake WakeByHand(const Airframe& a, int k, double tilt, double vi, double v_ax) {
  HandWake h;
  const double side = k == 0 ? -1.0 : 1.0;
  h.n = Vector3d(-std::sin(tilt), 0, -std::cos(tilt));
  h.hub = Vector3d(0, side * a.rotor.arm_y, -a.rotor.arm_z) + a.rotor.disk_offset * h.n;
  const Vector3d mid(0, side * a.rotor.arm_y, -a.mass.cg_from_le + 0.5 * a.wing.ChordAt(a.rotor.arm_y));
  h.rel = mid - h.hub;
  h.R = 0.5 * a.rotor.diameter;
  h.d = std::max(0.0, -h.rel.dot(h.n));
  h.v_s = vi * (1 + h.d / std::hypot(h.d, h.R));
  const double v_in = std::max(0.0, v_ax);
  h.radius = h.R * std::sqrt((v_in + vi) / (v_in + h.v_s)) * a.aero.wash_span_factor;
  return h;
}

// Transit time of the air from the disk to the distance s_end behind it along
// the rotor axis, at v_ax + v(s), v(s) = v_i (1 + s / sqrt(s^2 + R^2)): Simpson, 20000 steps.
double TransitByHand(double s_end, double v_ax, double vi, double R) {
  constexpr int kN = 20000;
  double t = 0;
  for (int i = 0; i <= kN; ++i) {
    const double x = s_end * i / kN, wgt = (i == 0 || i == kN) ? 1 : (i % 2 ? 4 : 2);
    t += wgt / (v_ax + vi * (1 + x / std::hypot(x, R)));
  }
  return t * s_end / (3.0 * kN);
}

// Distance of p from the infinite line through o along the unit vector e.
double LineDistance(const Vector3d& p, const Vector3d& o, const Vector3d& e) {
  const Vector3d r = p - o;
  return (r - r.dot(e) * e).norm();
}

// Without a free stream the slipstream runs along the rotor axis: the wash
// axis is exactly -n and the immersion is that of the mid-chord point's
// distance from the rotor axis, for any tilt.
TEST(Aero, WakeInHoverFollowsTheRotorAxis) {
  Airframe a;
  AeroModel m(a);
  for (double tilt : {-1.1, -0.4, 0.0, 0.2, 0.7, 63.0 * kDegToRad}) {
    for (double t : {0.4, kHoverThrust, 4.0}) {
      AeroDiagnostics diag;
      m.Compute(BodyState{}, {tilt, -0.5 * tilt, t, 0.8 * t, 0.1, -0.2}, {}, Vector3d::Zero(), {}, &diag);
      for (int k = 0; k < 2; ++k) {
        const RotorDiagnostics& r = diag.rotors[k];
        const HandWake h = WakeByHand(a, k, k == 0 ? tilt : -0.5 * tilt, r.induced_velocity, 0.0);
        for (int i = 0; i < 3; ++i) EXPECT_EQ(r.wash_axis_B[i], -r.axis_B[i]);
        EXPECT_EQ(r.wash_y, (k == 0 ? -1 : 1) * a.rotor.arm_y);
        const double dist = LineDistance(h.rel + h.hub, h.hub, -h.n);
        EXPECT_NEAR(r.wash_immersion, std::max(0.0, 1 - dist * dist / (h.radius * h.radius)), 1e-12)
            << "tilt " << tilt << " thrust " << t;
      }
    }
  }
}

// Flow exactly along a tilted rotor's axis and the same flow with 1e-7 m/s of edgewise
// flow give the same wrench and wash axis: the wake-deflection model has no special case at
// zero edgewise flow any more (it used to take the rotor axis there: immersion 0 vs 0.49, a
// 0.39 N jump in the normal force at 5 m/s, 0.6 rad tilt, 3 N per rotor). Without a free
// stream the axis is still the rotor axis.
TEST(Aero, WakeAxisIsContinuousAsTheEdgewiseFlowVanishes) {
  Airframe a;
  AeroModel m(a);
  const double tilt = 0.6;
  const Vector3d n(-std::sin(tilt), 0, -std::cos(tilt));
  const Vector3d perp(std::cos(tilt), 0, -std::sin(tilt));  // normal to n in the x-z plane
  ForceOptions opt;
  for (const double v_ax : {2.0, 5.0, 10.0}) {
    BodyState s0, s1;
    s0.v_W = -v_ax * n;  // the air arrives along the axis from the front (climb-like)
    s1.v_W = s0.v_W + 1e-7 * perp;
    AeroDiagnostics d0, d1;
    const Wrench w0 = m.Compute(s0, {tilt, tilt, 3.0, 3.0, 0, 0}, {}, Vector3d::Zero(), opt, &d0);
    const Wrench w1 = m.Compute(s1, {tilt, tilt, 3.0, 3.0, 0, 0}, {}, Vector3d::Zero(), opt, &d1);
    EXPECT_NEAR((w0.force_B - w1.force_B).norm(), 0.0, 1e-5) << "v_ax " << v_ax;
    EXPECT_NEAR((w0.torque_B - w1.torque_B).norm(), 0.0, 1e-5) << "v_ax " << v_ax;
    EXPECT_NEAR((d0.rotors[0].wash_axis_B - d1.rotors[0].wash_axis_B).norm(), 0.0, 1e-6);
    EXPECT_NEAR(d0.rotors[0].wash_immersion, d1.rotors[0].wash_immersion, 1e-6);
  }
  BodyState still;
  AeroDiagnostics d;
  m.Compute(still, {tilt, tilt, 3.0, 3.0, 0, 0}, {}, Vector3d::Zero(), opt, &d);
  EXPECT_NEAR((d.rotors[0].wash_axis_B + n).norm(), 0.0, 1e-12);
}

// Forward flight along the chord at 15 m/s with the rotors tilted 63 deg (the
// wind tunnel): the free stream sweeps the slipstream back along the chord.
// The air leaving the disk centre moves along -n at v_ax + v(s) and edgewise
// with the free stream, so the axis from the hub to where the jet reaches the
// wing station d turns from -n by atan(|v_edge| / (v_ax + v_bar)), v_bar =
// d / t_d - v_ax, t_d the transit time (here a 20000-step Simpson sum).
TEST(Aero, WakeSweptBackByTheFreeStream) {
  Airframe a;
  AeroModel m(a);
  const double tilt = 63.0 * kDegToRad;
  BodyState s;
  s.v_W = Vector3d(0, 0, -15.0);  // nose first: the flow runs along +z_B, leading edge to trailing edge
  AeroDiagnostics diag;
  m.Compute(s, {tilt, tilt, 1.5, 1.5, 0, 0}, {}, Vector3d::Zero(), {}, &diag);
  for (int k = 0; k < 2; ++k) {
    const RotorDiagnostics& r = diag.rotors[k];
    const double vi = r.induced_velocity;
    ASSERT_GT(vi, 0.5);
    const Vector3d n(-std::sin(tilt), 0, -std::cos(tilt));
    const double v_ax = s.v_W.dot(n);  // air arriving at the disk from the front
    const double v_edge = (s.v_W - v_ax * n).norm();
    const HandWake h = WakeByHand(a, k, tilt, vi, v_ax);
    const double t_d = TransitByHand(h.d, v_ax, vi, h.R);
    const double v_bar = h.d / t_d - v_ax;
    EXPECT_GT(v_bar, vi);     // the jet accelerates between the disk and the wing
    EXPECT_LT(v_bar, h.v_s);
    const double expected = std::atan(v_edge / (v_ax + v_bar));
    const Vector3d e = r.wash_axis_B;
    EXPECT_NEAR(e.norm(), 1.0, 1e-12);
    EXPECT_NEAR(e.y(), 0.0, 1e-12);
    EXPECT_NEAR(std::acos(std::min(1.0, e.dot(-n))), expected, 1e-5);
    EXPECT_GT(e.z(), -n.z());  // turned towards the trailing edge, the free stream's direction
    EXPECT_GT(expected, 40 * kDegToRad);
    // The undeflected axis misses the mid-chord by more than the slipstream
    // radius; the swept axis passes it within the radius, as computed by hand.
    const Vector3d mid = h.hub + h.rel;
    EXPECT_GT(LineDistance(mid, h.hub, -n), h.radius);
    const double dist = LineDistance(mid, h.hub, e);
    ASSERT_LT(dist, h.radius);
    EXPECT_NEAR(r.wash_immersion, 1 - dist * dist / (h.radius * h.radius), 1e-12);
    // The strip the swept axis crosses is washed: its flow gets the jet along -n.
    const double side = k == 0 ? -1.0 : 1.0;
    bool washed = false;
    for (const StripDiagnostics& st : diag.strips) {
      if (std::abs(st.y - side * a.rotor.arm_y) < 0.5 * h.radius) {
        EXPECT_GT(st.washed_fraction, 0.0) << "strip at y = " << st.y;
        EXPECT_NE(st.alpha_washed, st.alpha);
        washed = true;
      }
    }
    EXPECT_TRUE(washed);
  }
}

// Upright in a crossflow: along the span it moves the slipstream along the
// span by the whole transit, V t_d; normal to the wing (x_B) it does not move
// it (only the components in the wing plane sweep the slipstream).
TEST(Aero, WakeInCrossflow) {
  Airframe a;
  AeroModel m(a);
  for (double v : {-6.7, 4.0}) {
    for (int across = 0; across < 2; ++across) {  // 0: normal to the wing, 1: along the span
      BodyState s;
      s.v_W = across == 0 ? Vector3d(-v, 0, 0) : Vector3d(0, -v, 0);  // free stream +v along x_B or y_B
      AeroDiagnostics diag;
      m.Compute(s, {0, 0, kHoverThrust, kHoverThrust, 0, 0}, {}, Vector3d::Zero(), {}, &diag);
      for (int k = 0; k < 2; ++k) {
        const RotorDiagnostics& r = diag.rotors[k];
        const double vi = r.induced_velocity;
        const HandWake h = WakeByHand(a, k, 0.0, vi, 0.0);
        const double side = k == 0 ? -1.0 : 1.0;
        if (across == 0) {
          EXPECT_NEAR((r.wash_axis_B + h.n).norm(), 0.0, 1e-12) << v;
          EXPECT_EQ(r.wash_y, side * a.rotor.arm_y);
        } else {
          const double t_d = TransitByHand(h.d, 0.0, vi, h.R);
          // The model's 4-point transit quadrature is within 1e-4 of the Simpson sum here.
          EXPECT_NEAR(r.wash_y, side * a.rotor.arm_y + v * t_d, 1e-4 * std::abs(v * t_d)) << v;
        }
        EXPECT_NEAR(r.wash_immersion, 1.0, 1e-12);  // centred on the chord line
      }
    }
  }
}

// Steep descent: the free stream blows the wake forward through the disk
// (v_ax + v_i < 0, windmill state), away from the wing. No strip is washed,
// with or without edgewise flow, although the mid-chord point lies on the
// infinite rotor axis.
TEST(Aero, WakeBlownForwardDoesNotWashTheWing) {
  Airframe a;
  AeroModel m(a);
  for (double v_edge : {0.0, 3.0}) {
    BodyState s;
    s.v_W = Vector3d(v_edge, 0, 20.0);  // tail first, along the thrust axis
    const ActuatorVector u{0, 0, kHoverThrust, kHoverThrust, 0.3, -0.3};
    AeroDiagnostics diag;
    const Wrench w = m.Compute(s, u, {}, Vector3d::Zero(), {}, &diag);
    ForceOptions dry;
    dry.propwash = false;
    const Wrench w_dry = m.Compute(s, u, {}, Vector3d::Zero(), dry);
    for (int k = 0; k < 2; ++k) {
      const RotorDiagnostics& r = diag.rotors[k];
      ASSERT_GT(r.induced_velocity, 0.0);
      ASSERT_LT(-20.0 + r.induced_velocity, 0.0);  // v_ax = -20 m/s along n = -z_B
      const HandWake h = WakeByHand(a, k, 0.0, r.induced_velocity, -20.0);
      EXPECT_LT(LineDistance(h.hub + h.rel, h.hub, -h.n), 1e-12);
      EXPECT_EQ(r.wash_immersion, 0.0);
    }
    for (const StripDiagnostics& st : diag.strips) EXPECT_EQ(st.washed_fraction, 0.0);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(w.force_B[i], w_dry.force_B[i]) << "edge " << v_edge;
      EXPECT_EQ(w.torque_B[i], w_dry.torque_B[i]) << "edge " << v_edge;
    }
  }
}

}  // namespace
}  // namespace tiltsitter

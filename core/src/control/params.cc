#include "tiltsitter/control/params.h"

#include <string>

namespace tiltsitter {

void ControlModelParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.model", "The autopilot's own vehicle model (CONTROL_EFFECTIVENESS)");
  v.Real(Spec("mass", "kg", "airframe", "MASS", Range::Positive()), mass);
  v.Real(Spec("ixx", "kg m^2", "airframe", "I_XX", Range::Positive()), ixx);
  v.Real(Spec("iyy", "kg m^2", "airframe", "I_YY", Range::Positive()), iyy);
  v.Real(Spec("izz", "kg m^2", "airframe", "I_ZZ", Range::Positive()), izz);
  v.Real(Spec("arm_y", "m", "airframe", "b: CG -> tilt axis along y_B (Y_DIST)", Range::Positive()), arm_y);
  v.Real(Spec("arm_z", "m", "airframe", "l: CG -> tilt axis along -z_B (Z_DIST)", Range::Positive()), arm_z);
  v.Real(Spec("max_thrust", "N", "airframe", "per-rotor thrust command limit (K1..K3 at 9600)",
              Range::Positive()), max_thrust);
  v.Real(Spec("min_thrust", "N", "estimate", "per-rotor lower thrust limit in flight",
              Range::NonNegative()), min_thrust);
  v.Rule(min_thrust < max_thrust, "min_thrust, max_thrust",
         "min_thrust < max_thrust" + RuleValues({{"min_thrust", min_thrust}, {"max_thrust", max_thrust}}));
  v.Real(DegSpec("max_tilt_deg", "paper", "tilt command limit", Range{0, 90, true, false}), max_tilt);
  v.Real(DegSpec("max_elevon_deg", "paper", "elevon command limit", Range{0, 90, true, false}), max_elevon);
  v.Real(Spec("servo_tau", "s", "paper", "modelled servo time constant", Range::Positive()), servo_tau);
  v.Real(Spec("servo_rate", "rad/s", "paper", "modelled servo rate limit", Range::Positive()), servo_rate);
  v.Real(Spec("motor_tau", "s", "paper", "modelled motor time constant", Range::Positive()), motor_tau);
  v.EndSection();
}

void ElevonEffParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.elevon_eff", "Elevon effectiveness schedule of the paper (G_E25, G_E35)");
  v.Real(Spec("pitch_hover", "1/s^2", "paper", "G_E25 at r_theta = 0", Range::NonNegative()), pitch_hover);
  v.Real(Spec("pitch_fwd", "1/s^2", "paper", "G_E25 at r_theta = 1 below v_switch", Range::NonNegative()), pitch_fwd);
  v.Real(Spec("pitch_v2", "1/m^2", "paper", "G_E25 slope in V^2 above v_switch", Range::NonNegative()), pitch_v2);
  v.Real(Spec("yaw_hover", "1/s^2", "paper", "G_E35 at r_theta = 0", Range::NonNegative()), yaw_hover);
  v.Real(Spec("yaw_fwd", "1/s^2", "paper", "G_E35 at r_theta = 1 below v_switch", Range::NonNegative()), yaw_fwd);
  v.Real(Spec("yaw_v2", "1/m^2", "paper", "G_E35 slope in V^2 above v_switch", Range::NonNegative()), yaw_v2);
  v.Real(Spec("v_switch", "m/s", "paper", "airspeed where the V^2 law takes over", Range::NonNegative()), v_switch);
  v.Real(DegSpec("r_theta_start_deg", "paper", "pitch where r_theta leaves 0", Range::Closed(-180, 180)),
         r_theta_start);
  v.Real(DegSpec("r_theta_end_deg", "paper", "pitch where r_theta reaches 1", Range::Closed(-180, 180)),
         r_theta_end);
  v.Rule(r_theta_end < r_theta_start, "r_theta_end_deg, r_theta_start_deg",
         "r_theta_end_deg < r_theta_start_deg" +
             RuleValues({{"r_theta_end_deg", r_theta_end}, {"r_theta_start_deg", r_theta_start}}));
  v.EndSection();
}

void IndiParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.indi", "INDI attitude loop (STABILIZATION_INDI_)");
  v.Real(Spec("ref_err_p", "1/s^2", "airframe", "REF_ERR_P", Range::NonNegative()), ref_err_p);
  v.Real(Spec("ref_err_q", "1/s^2", "airframe", "REF_ERR_Q", Range::NonNegative()), ref_err_q);
  v.Real(Spec("ref_err_r", "1/s^2", "airframe", "REF_ERR_R", Range::NonNegative()), ref_err_r);
  v.Real(Spec("ref_rate_p", "1/s", "airframe", "REF_RATE_P", Range::Positive()), ref_rate_p);
  v.Real(Spec("ref_rate_q", "1/s", "airframe", "REF_RATE_Q", Range::Positive()), ref_rate_q);
  v.Real(Spec("ref_rate_r", "1/s", "airframe", "REF_RATE_R", Range::Positive()), ref_rate_r);
  v.Real(DegSpec("max_rate_p_deg", "airframe", "roll-rate setpoint limit (MAX_P), deg/s", Range::Positive()), max_rate_p);
  v.Real(DegSpec("max_rate_q_deg", "airframe", "pitch-rate setpoint limit (MAX_Q), deg/s", Range::Positive()), max_rate_q);
  v.Real(DegSpec("max_rate_r_deg", "airframe", "yaw-rate setpoint limit (MAX_R), deg/s", Range::Positive()), max_rate_r);
  v.Real(Spec("filt_cutoff", "Hz", "estimate",
              "gyro/actuator Butterworth cutoff (the firmware's FILT_CUTOFF role; not exported)",
              Range::Positive()), filt_cutoff);
  v.Real(Spec("rate", "Hz", "airframe", "control loop rate (PERIODIC_FREQUENCY)", Range{1, 10000}), rate);
  v.Rule(filt_cutoff < 0.5 * rate, "filt_cutoff, rate",
         "filt_cutoff < rate / 2 (Nyquist)" + RuleValues({{"filt_cutoff", filt_cutoff}, {"rate", rate}}));
  v.Real(Spec("gamma", "-", "paper", "WLS objective scale", Range::Positive()), gamma);
  v.Real(Spec("wv_p", "-", "paper", "WLS priority of roll", Range::Positive()), wv[0]);
  v.Real(Spec("wv_q", "-", "paper", "WLS priority of pitch", Range::Positive()), wv[1]);
  v.Real(Spec("wv_r", "-", "paper", "WLS priority of yaw", Range::Positive()), wv[2]);
  v.Real(Spec("wv_thrust", "-", "paper", "WLS priority of thrust", Range::Positive()), wv[3]);
  v.Real(Spec("wu_thrust", "-", "paper", "thrust input weight", Range::Positive()), wu_thrust);
  v.Integer(Spec("wls_max_iter", "-", "estimate", "active-set iteration cap (the tailsitter firmware's call: 10)",
                 Range{1, 1000}), wls_max_iter);
  v.EndSection();
}

void GuidanceParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.guidance", "INDI guidance (GUIDANCE_INDI_)");
  v.Real(Spec("pos_gain", "1/s", "airframe", "POS_GAIN", Range::NonNegative()), pos_gain);
  v.Real(Spec("speed_gain", "1/s", "airframe", "SPEED_GAIN", Range::NonNegative()), speed_gain);
  v.Real(Spec("pos_gainz", "1/s", "airframe", "POS_GAINZ", Range::NonNegative()), pos_gainz);
  v.Real(Spec("speed_gainz", "1/s", "airframe", "SPEED_GAINZ", Range::NonNegative()), speed_gainz);
  v.Real(Spec("heading_bank_gain", "deg/s", "estimate",
              "hover yaw-rate limit (not the firmware's HEADING_BANK_GAIN, a forward-flight gain; not exported)",
              Range::NonNegative()), heading_bank_gain);
  v.Real(Spec("fwd_sideslip_gain", "s/m", "airframe", "FWD_SIDESLIP_GAIN: yaw rate per lateral specific force",
              Range::NonNegative()), fwd_sideslip_gain);
  v.Real(Spec("max_airspeed", "m/s", "airframe", "cruise airspeed (MAX_AIRSPEED)", Range::Positive()), max_airspeed);
  v.Real(Spec("max_speed_hover", "m/s", "estimate", "speed setpoint limit in position holds", Range::Positive()),
         max_speed_hover);
  v.Real(Spec("max_vz", "m/s", "estimate", "vertical speed setpoint limit", Range::Positive()), max_vz);
  v.Real(Spec("pitch_lift_eff", "1/m", "airframe",
              "lift accel per rad pitch per (m/s)^2 (the reference airframe's PITCH_LIFT_EFF number in the "
              "simulator's form eff V^2, not the firmware's; not exported, docs/paparazzi.md)",
              Range::NonNegative()), pitch_lift_eff);
  v.Real(Spec("accel_cutoff", "Hz", "airframe", "accelerometer Butterworth cutoff (FILTER_CUTOFF)",
              Range::Positive()), accel_cutoff);
  v.Real(DegSpec("max_roll_deg", "estimate", "roll setpoint limit", Range{0, 90, true, false}), max_roll);
  v.Real(DegSpec("max_pitch_up_deg", "estimate", "most positive pitch setpoint", Range::Closed(-90, 90)), max_pitch_up);
  v.Real(DegSpec("max_pitch_down_deg", "estimate", "most negative pitch setpoint", Range::Closed(-180, 0)),
         max_pitch_down);
  v.Rule(max_pitch_down < max_pitch_up, "max_pitch_down_deg, max_pitch_up_deg",
         "max_pitch_down_deg < max_pitch_up_deg" +
             RuleValues({{"max_pitch_down_deg", max_pitch_down}, {"max_pitch_up_deg", max_pitch_up}}));
  v.Real(Spec("min_spec_thrust", "m/s^2", "estimate", "lowest specific thrust setpoint", Range::NonNegative()),
         min_spec_thrust);
  v.Real(Spec("max_spec_thrust", "m/s^2", "estimate", "highest specific thrust setpoint", Range::Positive()),
         max_spec_thrust);
  v.Rule(min_spec_thrust < max_spec_thrust, "min_spec_thrust, max_spec_thrust",
         "min_spec_thrust < max_spec_thrust" +
             RuleValues({{"min_spec_thrust", min_spec_thrust}, {"max_spec_thrust", max_spec_thrust}}));
  v.Real(Spec("fwd_airspeed", "m/s", "estimate", "airspeed above which turns are coordinated", Range::Positive()),
         fwd_airspeed);
  v.Real(Spec("max_accel_h", "m/s^2", "estimate", "horizontal acceleration reference limit", Range::Positive()),
         max_accel_h);
  v.Real(Spec("max_accel_v", "m/s^2", "estimate", "vertical acceleration reference limit", Range::Positive()),
         max_accel_v);
  v.Real(Spec("heading_gain", "1/s", "estimate", "hover heading error -> heading rate", Range::NonNegative()),
         heading_gain);
  v.Real(Spec("heading_min_speed", "m/s", "estimate", "hover: heading follows the course above this speed",
              Range::NonNegative()), heading_min_speed);
  v.Real(Spec("airspeed_gain", "1/s", "estimate", "forward flight: airspeed error -> path acceleration",
              Range::NonNegative()), airspeed_gain);
  v.Real(Spec("airspeed_cutoff", "Hz", "estimate", "airspeed Butterworth cutoff for that loop", Range::Positive()),
         airspeed_cutoff);
  v.Real(Spec("max_accel_long", "m/s^2", "estimate", "forward flight: path acceleration limit", Range::Positive()),
         max_accel_long);
  // Bounded above so that the covariance (squares, sums of squares) stays finite.
  v.Real(Spec("wind_process_noise", "m/s/sqrt(s)", "estimate",
              "wind estimator: random walk of the wind it follows", Range::Closed(0, 100)), wind_process_noise);
  v.Real(Spec("wind_meas_noise", "m/s", "estimate",
              "wind estimator: std of one pitot-axis reading's error (noise, turbulence)",
              Range{1e-3, 100, false, false}), wind_meas_noise);
  v.Real(Spec("wind_prior_sigma", "m/s", "estimate", "wind estimator: std of the wind before the first reading",
              Range{1e-3, 100, false, false}), wind_prior_sigma);
  v.Real(Spec("wu_roll", "-", "paper", "WLS input weight of roll", Range::Positive()), wu[0]);
  v.Real(Spec("wu_pitch", "-", "paper", "WLS input weight of pitch", Range::Positive()), wu[1]);
  v.Real(Spec("wu_thrust", "-", "paper", "WLS input weight of thrust", Range::Positive()), wu[2]);
  v.Real(Spec("wv_north", "-", "paper", "WLS priority of north acceleration", Range::Positive()), wv[0]);
  v.Real(Spec("wv_east", "-", "paper", "WLS priority of east acceleration", Range::Positive()), wv[1]);
  v.Real(Spec("wv_down", "-", "paper", "WLS priority of down acceleration", Range::Positive()), wv[2]);
  v.EndSection();
}

void PivotParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.pivot",
                 "Pivot take-off and landing (the paper's Lyapunov law; gains in the paper's or the firmware's form)");
  v.Choice(Spec("gains", "-", "airframe", "paper: k1, k2 of the Lyapunov law; firmware: gain_theta, gain_q, gain_i"),
           gains, {"paper", "firmware"});
  v.Real(Spec("k1", "1/s", "estimate", "paper form: pitch-error decay rate", Range::Positive()), k1);
  v.Real(Spec("k2", "1/s", "estimate", "paper form: auxiliary-state decay rate", Range::Positive()), k2);
  v.Real(Spec("gain_theta", "N m/rad", "airframe", "firmware form: pitch-error torque gain (PIVOT_GAIN_THETA)",
              Range::Closed(0, kMaxPivotTorqueGain)), gain_theta);
  v.Real(Spec("gain_q", "N m s/rad", "airframe", "firmware form: pitch-rate torque gain (PIVOT_GAIN_Q)",
              Range::Closed(0, kMaxPivotTorqueGain)), gain_q);
  v.Real(Spec("gain_i", "N m/rad", "airframe", "firmware form: PIVOT_GAIN_I, acts as a pitch-error gain",
              Range::Closed(0, kMaxPivotTorqueGain)), gain_i);
  const bool stiff = gains != "firmware" || gain_theta + gain_i > 0;
  v.Rule(stiff, "controller.pivot.gains, controller.pivot.gain_theta, controller.pivot.gain_i",
         stiff ? std::string()
               : "gain_theta + gain_i = " + ShortestDecimal(gain_theta) + " + " + ShortestDecimal(gain_i) +
                     ": must be > 0 with gains = \"firmware\" (no pitch stiffness otherwise)");
  v.Real(Spec("rate_cutoff", "Hz", "airframe", "first-order low pass on q in the pivot law (TAKEOFF_CUTOFF_Q); 0: none",
              Range::NonNegative()), rate_cutoff);
  v.Real(Spec("l1", "m", "airframe", "tilt axis -> tail (L1)", Range::Positive()), l1);
  v.Real(Spec("l2", "m", "airframe", "CG -> tail (L2)", Range::Positive()), l2);
  v.Real(Spec("weight_t", "N", "paper", "thrust scale of W (WEIGHT_T)", Range::Positive()), weight_t);
  v.Real(DegSpec("weight_tilt_deg", "paper", "tilt scale of W", Range{0, 180, true, false}), weight_tilt);
  v.Real(DegSpec("theta_ref_takeoff_deg", "airframe", "take-off target pitch (TAKEOFF_THETA_REF)",
                 Range::Closed(-30, 30)), theta_ref_takeoff);
  v.Real(DegSpec("theta_ref_landing_deg", "paper", "landing target pitch", Range::Closed(-120, -45)),
         theta_ref_landing);
  v.Real(DegSpec("ramp_rate_deg", "airframe",
                 "theta_d ramp rate in deg/s (0: step; the firmware's take-off module: 1.0888 rad/s)",
                 Range::NonNegative()),
         ramp_rate);
  v.Real(DegSpec("handover_pitch_deg", "paper", "|pitch| for the hand-over to INDI", Range::Positive()),
         handover_pitch);
  v.Real(Spec("handover_rate", "rad/s", "paper", "|q| for the hand-over to INDI", Range::Positive()), handover_rate);
  v.Real(Spec("landing_height", "m", "paper", "LiDAR range that triggers the landing pivot", Range::Positive()),
         landing_height);
  v.Real(DegSpec("rest_pitch_deg", "estimate", "pitch below which the landing is at rest", Range::Closed(-90, 0)),
         rest_pitch);
  v.Real(Spec("spool_time", "s", "estimate", "tilt-up and spool-up time before pivoting", Range::NonNegative()),
         spool_time);
  v.EndSection();
}

void NavParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller.nav", "Waypoint navigation (velocity vector field along segments)");
  v.Real(Spec("arrival_radius", "m", "estimate", "waypoint reached within this horizontal distance",
              Range::Positive()), arrival_radius);
  v.Real(Spec("hover_radius", "m", "estimate", "hover point reached within this distance", Range::Positive()),
         hover_radius);
  v.Real(Spec("cross_gain", "1/s", "estimate", "cross-track error -> lateral speed", Range::NonNegative()),
         cross_gain);
  v.Real(Spec("max_cross_speed", "m/s", "estimate", "lateral speed limit of the vector field", Range::Positive()),
         max_cross_speed);
  v.Real(Spec("climb_speed", "m/s", "airframe", "NAV_CLIMB_VSPEED", Range::Positive()), climb_speed);
  v.Real(Spec("descend_speed", "m/s", "airframe", "NAV_DESCEND_VSPEED (magnitude)", Range::Positive()),
         descend_speed);
  v.EndSection();
}

void ControllerParams::Visit(ParamVisitor& v) {
  v.BeginSection("controller", "Baseline cascaded controller");
  v.Choice(Spec("variant", "-", "paper", "tre: tilt + elevons, e: elevons only, tr: tilt only"), variant,
           {"tre", "e", "tr"});
  v.EndSection();
  model.Visit(v);
  elevon_eff.Visit(v);
  schedule.Visit(v);
  indi.Visit(v);
  guidance.Visit(v);
  pivot.Visit(v);
  const bool nyquist = pivot.rate_cutoff < 0.5 * indi.rate;
  v.Rule(nyquist, "controller.pivot.rate_cutoff, controller.indi.rate",
         nyquist ? std::string()
                 : "rate_cutoff = " + ShortestDecimal(pivot.rate_cutoff) + " Hz, rate = " + ShortestDecimal(indi.rate) +
                       " Hz: must be rate_cutoff < rate / 2 (Nyquist)");
  nav.Visit(v);
}

}  // namespace tiltsitter

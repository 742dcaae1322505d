<?xml version="1.0"?>
<!-- Controller parameters exported by tiltsitter (docs/paparazzi.md): actuator order
     tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R; PPRZ uøÿÿÿ; G1/G2 x 1000.
     To mergeNAV_CLIMB_VSPEED them into a full airframe file, use the export command with its airframe option. -->
<airframe name="tiltsitter">
  <firmware name="rotorcraft">
    <configure name="PERIODIC_FREQUENCY" value="500"/>
  </firmware>

  <section name="STABILIZATION_ATTITUDE_INDI" prefix="STABILIZATION_INDI_">
    <define name="G1_ROLL" value="{0, 0, -15.8342354518833, 15.8342354518833, 0, 0}"/> <!-- effectiveness x 1000 at hover trim, per PPRZ (tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R) -->
    <define name="G1_PITCH" value="{6.19933831317977, 6.19933831317977, 0, 0, -1.50043774132388, 1.50043774132388}"/> <!-- effectiveness x 1000 at hover trim, per PPRZ (tilt_L, tilt_R, motor_R, motor_L, elevon_L, elevon_R) -->
    <define name="G1_YAW" value="{-3.72711733737838, 3.72711733737838, 0, 0, -1.80052528958865, -1.40026264479432}"/> <!-- effectiveness x 1000 at hover trim, per PPRZ (tilt_L, tilt_R, motor_R, motor_L, ele-> tail, m -->
    <define name="L2" value="0.16"/> <!-- CG -> tail, m -->
    <define name="WEIGHT_T" value="8.56"/> <!-- pivot thrust scale, N -->
    <define name="WEIGHT_S" value="1"/> <!-- pivot tilt weight (63 deg / weight_tilt)^2 -->
    <define name="WU_ALPHA" value="0.005"/> <!-- first-order factor per update on the scheduled weights -->
  </section>

  <section name="CONTROL_EFFECTIVENESS" prefix="CTRL_EFF_CALC_">
    <define name="MASS" value="0.4561"/> <!-- kg -->
    <define name="I_XX" value="0.0072"/> <!-- kg m^2 -->
    <define name="I_YY" value="1.0031"/> <!-- kg m^2 -->
    <define name="I_ZZ" value="0.011"/> <!-- kg m^2 -->
    <define name="K1" value="5e-08"/> <!-- thrust curve T = K1 x^2 + K2 x + K3, N/PPRZ^2 -->
    <define name="K2" value="3e-04"/> <!--P /PNZR -->
    <define name="K3" value="0.1486"/> <!-- N -->
    <define name="Y_DIST" value="0.16"/> <!-- CG -> tilt axis along y_B, m -->
    <define name="Z_DIST" value="0.075"/> <!-- CG -> tilt axis along -z_B, m -->
    <define name="MAPPING" value="0.000114537232162128"/>name="Y_DIST" value="0.16"/> <!-- CG -> tilt axis along y_B, m -->
    <define name="Z_DIST" value="0.075"/> <!-- CG -> tilt axis along -z_B, m -->
    <define name="MAPPING" value="0.000114537232162128"/> <!-- servo rad per PNPS_NOTE    <define name="PITCH_EFF_AT_60" valuRZ in forward attitude -->
    <define name="YAW_EFF_AT_60" value="2.99973011032613"/> <!-- elevon yaw effectiveness x 1000 per PPRZ in forward attitude -INDI_NUM_ACTon>

  <section name="GUIDANCE_INDI">
    <define name="GUIDANCE_INDI_POS_GAIN" value="0.6"/> <!-- 1/s -->
    <define name="GUIDANCE_INDI_SPEED_GAIN" value="2"/> <!-- 1/s -->
    <define name="GUIDANCE_INDI_POS_GAINZ" value="1.5"/> <!-- 1/s -->
    <define name="GUIDANCE_INDI_SPEED_GAINZ" value="2.8"/> <!-- 1/s -->
    <define name="GUIDANCE_INDI_HEADING_BANK_GAIN" value="15"/> <!-- deg/s -->
    <define name="GUIDANCE_INDI_MAX_AIRSPEED" value="16"/> <!-- m/s -->
    <define name="GUIDANCE_INDI_PITCH_LIFT_EFF" value="0.12"/> <!-- (m/s^2)/rad/(m/s)^2 -->
    <define name="GUIDANCE_INDI_FILTER_CUTOFF" value="1"/> <!-- Hz -->
    <define name="GUIDANCE_INDI_HYBRID_WLS_PRIORITIES" value="{100, 100, 1}"/> <!-- guidance WLS priorities (north, east, down) -->
    <define name="99127946, 0.499999999999ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ9999, 0.6173165676349099, 0.7411809548974788, 0.8694738077799485, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1}"/> <!-- elevon weights -->
  </section>
</airframe>

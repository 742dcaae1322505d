<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written airframe skeleton: firmware, modules, servos and a few sections, no tuned values. -->
<airframe name="skeleton">
  <firmware name="rotorcraft">
    <target name="nps" board="pc"/>
    <configure name="INDI_NUM_ACT" value="6"/>
    <module name="stabilization" type="indi"/>
    <module name="guidance" type="indi_hybrid">
      <define name="GUIDANCE_INDI_POS_GAIN" value="0.5"/>
    </module>
  </firmware>

  <servos driver="Pwm">
    <servo name="TILT_L" no="0" min="1000" neutral="1500" max="2000"/>
    <servo name="TILT_R" no="1" min="1000" neutral="1500" max="2000"/>
  </servos>

  <commands>
    <axis name="ROLL" failsafe_value="0"/>
    <axis name="PITCH" failsafe_value="0"/>
  </commands>

  <section name="STABILIZATION_ATTITUDE_INDI" prefix="STABILIZATION_INDI_">
    <define name="REF_ERR_P" value="50"/>
    <define name="MAX_P" value="1.5" unit="rad/s"/>
    <define name="ACT_IS_SERVO" value="{1, 1, 0, 0, 1, 1}"/>
  </section>

  <section name="CONTROL_EFFECTIVENESS" prefix="CTRL_EFF_CALC_"/>

  <section name="SIMULATOR" prefix="NPS_">
    <define name="ACTUATOR_NAMES" value="tilt_left, tilt_right, mot_right, mot_left, ele_left, ele_right" type="string[]"/>
    <define name="NOTE" value="&lt;kept&gt; &amp; untouched"/>
    <![CDATA[ raw <text> kept ]]>
  </section>
</airframe>

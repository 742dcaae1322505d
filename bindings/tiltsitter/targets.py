"""Calibration targets of the force model (docs/model.md, MODELING.md).

Hover targets are the INDI effectiveness the real aircraft flies with
(airframe file G1 values through MAPPING and the thrust-curve slope); the
forward-flight elevon targets are the paper's schedule. Values are signed for
the LEFT actuator in the body axes of the paper (p: x_B, q: y_B, r: z_B).
"""

# (actuator column, row, target, description) at hover, pitch 0, still air.
HOVER = [
    ("tilt_L", "q", 63.6, "pitch accel per rad of one tilt servo (G1_PITCH 7.3)"),
    ("tilt_L", "r", -25.3, "yaw accel per rad of one tilt servo (G1_YAW 2.9)"),
    ("elevon_L", "q", 13.1, "pitch accel per rad of one elevon (paper G_E25)"),
    ("elevon_L", "r", 15.7, "yaw accel per rad of one elevon (paper G_E35)"),
    ("thrust_L", "p", 17.8, "roll accel per N of one motor (G1_ROLL 12.7)"),
]


def r_theta(pitch):
    """The paper's pitch ratio between vertical (0) and forward (1) flight."""
    import math
    if pitch >= -math.pi / 6:
        return 0.0
    if pitch <= -math.pi / 3:
        return 1.0
    return (pitch + math.pi / 6) / (-math.pi / 6)


def elevon_schedule(pitch, airspeed):
    """Paper's elevon effectiveness (G_E25 pitch, G_E35 yaw) in (rad/s^2)/rad."""
    if airspeed >= 12.0:
        return 13.10 + 0.1746 * airspeed ** 2, 15.72 + 0.0873 * airspeed ** 2
    r = r_theta(pitch)
    return 13.10 * (1 - r) + 21.83 * r, 15.72 * (1 - r) + 26.19 * r


def targets_at(airspeed, pitch):
    """List of (actuator, row, target, description) applicable at this condition."""
    if airspeed < 1.0 and abs(pitch) < 1e-9:
        return list(HOVER)
    g25, g35 = elevon_schedule(pitch, airspeed)
    return [("elevon_L", "q", g25, "paper schedule G_E25"), ("elevon_L", "r", g35, "paper schedule G_E35")]

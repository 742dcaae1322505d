"""`tiltsitter reproduce`: the paper's evaluation (Secs. II-B, V, VI) in one command.

Every experiment declares the flights it needs (scenario x controller x wind x
seed, all fixed), the flights run in C++ (optionally in a process pool, which
cannot change the results: each flight is a pure function of its inputs), and
the analysis turns them into rows of one table

    experiment | metric | paper | ours | verdict

with the verdict computed from the numbers: the qualitative claim of the paper
(who wins, which saturates, which succeeds) and, where the paper gives a
number, whether ours lies within a factor of two (FACTOR_BAND) of it. Every
row whose verdict is not "agrees" carries a sentence saying what differs and
why the model differs. See docs/reproduce.md for the definitions.
"""
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FACTOR_BAND = 2.0          # numbers "agree" within this factor of the paper's
PHASE_FLIGHT = 3           # Phase::kFlight in the log's phase column
GRAVITY = 9.81             # m/s^2, kGravity of the C++ engine
PIVOT_PITCH_TOL_DEG = 5.4  # paper Sec. V-A: allowable pitch error at the end of the pivot
PIVOT_RATE_TOL_DEG = 5.73  # paper Sec. V-A: pitch rate below this
PAPER = {  # numbers quoted in the paper's text
    "cruise_airspeed": 16.0,
    "peak_gust": 10.28,
    "climb_E": 0.291, "descent_E": 2.708, "climb_TRE": 0.256, "descent_TRE": 0.348,
    "h2f_tilt_TRE": 126.6, "h2f_elevon_E": 27.1,
    "f2h_elevon_TRE": 37.9, "f2h_tilt_TRE": 98.6, "f2h_elevon_E": 22.7,
}

AGREES, QUALITATIVE, DIFFERS, INFO = "agrees", "qualitative only", "differs", "info"
# A claim whose truth hangs on a condition the paper does not report: the row gives each case.
UNDETERMINED = "undetermined"
VERDICTS = (AGREES, QUALITATIVE, DIFFERS, UNDETERMINED, INFO)


# ------------------------------------------------------------------ flights
@dataclass(frozen=True)
class Flight:
    """One closed-loop flight: a pure function of these fields."""
    scenario: str
    variant: str     # tre | e | tr
    wind: str        # wind preset
    seed: int

    @property
    def key(self):
        return f"{self.scenario}/{self.variant}/{self.wind}/{self.seed}"


def _fly(params, flight, keep_log=True):
    """Worker: builds its own configuration and flies (picklable inputs and outputs). Without
    keep_log the flight records no log (the same flight and summary; the log is {})."""
    from . import load_config
    from ._core import run_flight
    cfg = load_config(params, flight.wind)
    cfg.load_string(f'[controller]\nvariant = "{flight.variant}"\n', "reproduce")
    res = run_flight(cfg, flight.scenario, flight.seed, log_rate=100.0 if keep_log else 0.0,
                     plant_effectiveness=True)
    return {"summary": res["summary"], "log": {k: np.asarray(v) for k, v in res["log"].items()}}


# ------------------------------------------------------------------ verdicts
@dataclass
class Row:
    experiment: str
    metric: str
    paper: str
    ours: str
    verdict: str
    note: str = ""
    paper_value: float = None
    ours_value: float = None


def within_band(ours, paper, band=FACTOR_BAND):
    """True when ours lies within a factor `band` of paper (same sign)."""
    if paper == 0 or not math.isfinite(ours) or ours == 0 or (ours > 0) != (paper > 0):
        return False
    r = ours / paper
    return 1.0 / band <= r <= band


def number_row(exp, metric, paper, ours, unit, why="", fmt="{:.3f}"):
    """A row for a number the paper quotes: the band decides between agrees and qualitative only."""
    if ours is None or not math.isfinite(ours):
        # No number to compare (e.g. no flight reached the phase it is measured in): undetermined,
        # not "qualitative only", which says the number was measured and is off.
        return Row(exp, metric, f"{fmt.format(paper)} {unit}".strip(), "none", UNDETERMINED,
                   "no value was measured (no flight reached the phase it is measured in).", paper, None)
    ok = within_band(ours, paper)
    verdict = AGREES if ok else QUALITATIVE
    note = ""
    if verdict != AGREES:
        ratio = ours / paper if paper else float("nan")
        note = (f"ours is {ratio:.2f} x the paper's"
                + ("" if ok else f", outside the factor-{FACTOR_BAND:g} band") + (f": {why}" if why else "."))
    return Row(exp, metric, f"{fmt.format(paper)} {unit}".strip(), f"{fmt.format(ours)} {unit}".strip(),
               verdict, note, paper, ours)


def claim_row(exp, metric, paper_text, ours_text, holds, why="", ours_value=None):
    """A row for a qualitative claim: agrees when `holds`."""
    return Row(exp, metric, paper_text, ours_text, AGREES if holds else DIFFERS,
               "" if holds else why, None, ours_value)


# ------------------------------------------------------------------ helpers
def _hover_elevon_effectiveness(params):
    """Pitch acceleration per rad of one elevon in hover (still air), the force model's and the
    flight-test target's ((rad/s^2)/rad)."""
    from . import load_config
    from . import targets
    from ._core import ACTUATOR_NAMES, EFFECTIVENESS_ROWS, effectiveness
    G, _ = effectiveness(load_config(params), 0.0, 0.0)
    model = float(G[EFFECTIVENESS_ROWS.index("q"), ACTUATOR_NAMES.index("elevon_L")])
    target = next(t for act, row, t, _ in targets.targets_at(0.0, 0.0) if act == "elevon_L" and row == "q")
    return model, target


def _angle_of_attack(log):
    """Angle of attack of the wing (deg) at every log sample, from the true attitude (ZXY Euler:
    R_WB = Rz(yaw) Rx(roll) Ry(pitch)) and the air-relative velocity v_W - wind_W: the angle of the
    flow in the x_B-z_B plane from the chord (nose along -z_B), positive when it meets the belly
    (x_B side, the forward-flight lift side); 0 in level forward flight at pitch -90 deg."""
    r, p, y = log["roll"], log["pitch"], log["yaw"]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    va = np.stack([log["v_N"] - log["wind_N"], log["v_E"] - log["wind_E"], log["v_D"] - log["wind_D"]], axis=1)
    x_B = np.stack([cy * cp - sy * sr * sp, sy * cp + cy * sr * sp, -cr * sp], axis=1)
    z_B = np.stack([cy * sp + sy * sr * cp, sy * sp - cy * sr * cp, cr * cp], axis=1)
    return np.degrees(np.arctan2((va * x_B).sum(axis=1), -(va * z_B).sum(axis=1)))


def _turn_lift(params, speed):
    """The model's section lift against a level turn at the bank limit: the attached-flow peak
    (largest c_l below 30 deg), the flat-plate branch's largest c_l beyond it (up to 60 deg), and
    the lift coefficient m g / (q S cos(bank)) that a level turn at `speed` (m/s) needs."""
    from . import load_config
    from ._core import section_coefficients, wing_area
    cfg = load_config(params)
    v = _values(cfg)
    alpha = np.radians(np.arange(0.0, 60.0001, 0.05))
    cl = section_coefficients(cfg, alpha)[0]
    att = alpha <= np.radians(30.0)
    i = int(np.argmax(np.where(att, cl, -np.inf)))
    # The branch beyond the attached peak: past the lowest point after it.
    j_low = i + 1 + int(np.argmin(cl[i + 1:])) if i + 1 < alpha.size else i
    j = j_low + int(np.argmax(cl[j_low:]))
    bank = v["controller.guidance.max_roll_deg"]
    q = 0.5 * v["aero.air_density"] * speed ** 2
    need = v["mass.mass"] * GRAVITY / (q * wing_area(cfg) * math.cos(math.radians(bank)))
    # One elevon's roll (about z_B, the bank axis in forward flight) and pitch effectiveness at
    # `speed`, attached (5 deg angle of attack) and at the stall angle, where a deflection moves
    # the section's stall by aero.flap_stall_shift of its angle shift.
    from ._core import ACTUATOR_NAMES, EFFECTIVENESS_ROWS, effectiveness
    col, stall = ACTUATOR_NAMES.index("elevon_L"), v["aero.stall_angle_deg"]
    elevon = {}
    for name, aoa in (("attached", 5.0), ("stall", stall)):
        G, _ = effectiveness(cfg, speed, math.radians(aoa - 90.0))
        elevon[name] = {r: float(G[EFFECTIVENESS_ROWS.index(r), col]) for r in ("q", "r")}
    return {"cl_max": float(cl[i]), "alpha_max": float(np.degrees(alpha[i])), "cl_plate": float(cl[j]),
            "alpha_plate": float(np.degrees(alpha[j])), "cl_turn": float(need), "bank": float(bank),
            "speed": float(speed), "elevon": elevon}


def _elevon_moment_limit(params, throttle=0.5):
    """One elevon's pitch moment in the slipstream (still air, both motors at `throttle`) at its
    deflection limit, as a fraction of the largest over the travel, and where that largest is (deg)."""
    from . import load_config, wind_tunnel_moments
    cfg = load_config(params)
    limit = _values(cfg)["actuators.max_elevon_deg"]
    d = np.linspace(0.0, limit, 64)
    m = np.array([abs(wind_tunnel_moments(cfg, 0.0, throttle, "elevon", math.radians(x))[0]) for x in d])
    k = int(np.argmax(m))
    return float(m[-1] / m[k]) if m[k] > 0 else float("nan"), float(d[k]), float(limit)


def _e_trim_in_wind(params, wind, yaw, height, v_down, n_elevon=127):
    """Steady flight of the E-tailsitter (rotors untilted, both elevons alike) upright at heading
    `yaw` (rad; 0: belly to the north) in the mean wind of preset `wind` at `height` (m), moving
    down at `v_down` (m/s): at each elevon deflection the pitch and rotor thrust that balance the
    force model's force with the weight (Newton), and the pitch moment left there. Returns a dict:
    'trim_deg', the deflection that balances the moment too (nearest to zero; None if none in
    the travel), 'pitch_deg' and 'thrust_share' (of the weight) at it, 'wind_moment' (N m, at zero
    deflection, or at 'wind_moment_at_deg', the nearest deflection whose force balances) and
    'cancelled', the largest share of it a deflection in the travel cancels (1 when it trims);
    'unbalanced' counts the deflections of the grid whose force no thrust within the rotors' range
    balances (left out). None when that is every deflection."""
    from . import aero_wrench, load_config
    from ._core import wind_mean_profile
    cfg = load_config(params, wind)
    factor, mean_W = wind_mean_profile(cfg, np.array([float(height)]))
    wind_W = factor[0] * np.asarray(mean_W)
    weight = cfg.mass * GRAVITY
    t_max = cfg.max_thrust
    limit = cfg.max_deflection
    v_W = np.array([0.0, 0.0, float(v_down)])
    zero = np.zeros(3)

    def wrench(theta, thrust, elevon):
        act = np.array([0.0, 0.0, thrust, thrust, elevon, elevon])
        f_B, t_B = aero_wrench(cfg, np.array([0.0, theta, yaw]), v_W, zero, act, wind_W)
        cy, sy, ct, st = math.cos(yaw), math.sin(yaw), math.cos(theta), math.sin(theta)
        # R_WB = Rz(yaw) Ry(theta) at zero roll.
        R = np.array([[cy * ct, -sy, cy * st], [sy * ct, cy, sy * st], [-st, 0.0, ct]])
        f_W = R @ f_B
        return np.array([cy * f_W[0] + sy * f_W[1], f_W[2] + weight]), t_B[1]

    def balance(elevon, x):
        for _ in range(40):
            r, _ = wrench(x[0], x[1], elevon)
            if np.max(np.abs(r)) < 1e-10:
                return x
            J = np.empty((2, 2))
            # Finite differences, backwards in thrust on the rotors' limit.
            for j, h in enumerate((1e-7, -1e-7 if x[1] + 1e-7 > t_max else 1e-7)):
                dx = x.copy()
                dx[j] += h
                J[:, j] = (wrench(dx[0], dx[1], elevon)[0] - r) / h
            x = x - np.linalg.solve(J, r)
            if not (0.0 <= x[1] <= t_max) or abs(x[0]) > 1.2:
                return None
        return None

    deflections = np.linspace(-limit, limit, n_elevon)
    order = np.argsort(np.abs(deflections), kind="stable")  # from zero outwards, warm-starting the Newton
    x0 = np.array([0.0, min(0.5 * weight, t_max)])
    # A deflection whose force balance needs a thrust beyond the rotors' range (or does not
    # converge) is left out (NaN moment); the warm start continues from the last solved one.
    solved = [None] * n_elevon
    moments = np.full(n_elevon, np.nan)
    for side in (1, -1):
        x = x0.copy()
        for i in order:
            d = deflections[i]
            if d * side < 0 or solved[i] is not None:
                continue
            xs = balance(d, x)
            if xs is None:
                continue
            solved[i] = xs
            moments[i] = wrench(xs[0], xs[1], d)[1]
            x = xs
    ok = np.flatnonzero(np.isfinite(moments))
    if ok.size == 0:
        return None
    i0 = int(ok[np.argmin(np.abs(deflections[ok]))])  # zero deflection, or the solved one nearest it
    wind_moment = float(moments[i0])
    out = {"wind_moment": wind_moment, "wind_speed": float(np.linalg.norm(wind_W)),
           "wind_moment_at_deg": math.degrees(deflections[i0]), "unbalanced": int(n_elevon - ok.size)}
    # Sign changes between solved neighbours only.
    crossings = [i for i in range(n_elevon - 1) if solved[i] is not None and solved[i + 1] is not None
                 and (moments[i] == 0.0 or moments[i] * moments[i + 1] < 0.0)]
    if crossings:
        i = min(crossings, key=lambda k: abs(deflections[k]))
        w = moments[i] / (moments[i] - moments[i + 1]) if moments[i] != moments[i + 1] else 0.0
        x = solved[i] + w * (solved[i + 1] - solved[i])
        out.update(trim_deg=math.degrees(deflections[i] + w * (deflections[i + 1] - deflections[i])),
                   pitch_deg=math.degrees(x[0]), thrust_share=2.0 * x[1] / weight, cancelled=1.0)
    else:
        k = int(ok[np.argmin(np.abs(moments[ok]))])
        x = solved[k]
        out.update(trim_deg=None, pitch_deg=math.degrees(x[0]), thrust_share=2.0 * x[1] / weight,
                   best_deg=math.degrees(deflections[k]),
                   cancelled=1.0 - abs(moments[k]) / abs(wind_moment) if wind_moment else 1.0)
    return out


def _values(cfg):
    """Every parameter's value of a configuration (SimConfig, or the params file it loads), by
    its TOML path (SI, or the unit its key names)."""
    if not hasattr(cfg, "fields"):
        from . import load_config
        cfg = load_config(cfg)
    return {f["path"]: f["value"] for f in cfg.fields()}


def _spans(mask, t):
    out, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if not m and start is not None:
            out.append((t[start], t[i - 1]))
            start = None
    if start is not None:
        out.append((t[start], t[-1]))
    return out


def _mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _mean(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return float(np.mean(xs)) if xs else float("nan")


def _sat_elevon(log):
    return (log["sat_elevon_L"] > 0) | (log["sat_elevon_R"] > 0)


def _sat_tilt(log):
    return (log["sat_tilt_L"] > 0) | (log["sat_tilt_R"] > 0)


# ================================================================ experiments
class Experiment:
    name = ""
    title = ""
    paper_ref = ""
    figures = ()  # the files analyse() writes into the output directory

    def __init__(self, quick):
        self.quick = quick

    def flights(self):
        return []

    def summary_only(self):
        """Those of flights() whose analysis reads only the summary (flown without a log unless
        another experiment needs the log)."""
        return []

    def analyse(self, results, out, params):
        """-> (rows, figures [(file, caption)], data dict)."""
        raise NotImplementedError


# ---------------------------------------------------------------- 1 windtunnel
class WindTunnel(Experiment):
    name = "windtunnel"
    title = "Wind tunnel: pitch and roll moments vs elevon deflection and rotor tilt"
    paper_ref = "Sec. II-B, Fig. 5"
    figures = ("windtunnel.png",)
    description = ("Force model at 15 m/s, zero angle of attack, both motors at throttle 0/30/50/70 %, "
                   "one actuator deflected by 0, +-18.9, +-37.8, +-63 deg (the paper's sweep).")

    def analyse(self, results, out, params):
        from . import load_config
        from .cli import WT_THROTTLES, windtunnel_table
        cfg = load_config(params)
        rows_wt = windtunnel_table(cfg, 15.0)

        def mag(act, thr, key, ang=None):
            sel = [r for r in rows_wt if r["actuator"] == act and r["throttle"] == thr
                   and (ang is None or abs(abs(r["deflection_deg"]) - ang) < 1e-6)]
            return max(abs(r[key]) for r in sel)

        rows = []
        for thr in WT_THROTTLES:
            pt, pe = mag("tilt", thr, "pitch_moment_Nm"), mag("elevon", thr, "pitch_moment_Nm")
            ours = f"tilt {pt:.3f}, elevon {pe:.3f} N m"
            if thr >= 0.5:
                rows.append(claim_row(self.name, f"pitch, throttle {thr:.0%}: tilt more effective than elevon",
                                      "tilt > elevon", ours, pt > pe,
                                      "the model's tilt moment is below the elevon's at this throttle."))
            else:
                # "comparable" = within the factor band of the tilt's, or more.
                rows.append(claim_row(
                    self.name, f"pitch, throttle {thr:.0%}: elevon comparable to tilt or more",
                    "elevon >= tilt / 2", ours, pe >= pt / FACTOR_BAND,
                    f"the model's elevon pitch moment is {pe / pt if pt > 0 else float('inf'):.2f} x the tilt's: "
                    "one flap efficiency "
                    "serves slipstream and free stream, and the thin-airfoil flap pitch arm is about a third "
                    "of what the paper's cruise schedule implies (docs/model.md)."))
        for thr in WT_THROTTLES:
            angles = (18.9, 37.8, 63.0)
            wins = [mag("elevon", thr, "roll_moment_Nm", a) > mag("tilt", thr, "roll_moment_Nm", a) for a in angles]
            lost = [f"{a:g}" for a, w in zip(angles, wins) if not w]
            ours = (f"elevon > tilt at {sum(wins)}/3 deflections"
                    + (f" (not at {', '.join(lost)} deg)" if lost else "")
                    + f"; max tilt {mag('tilt', thr, 'roll_moment_Nm'):.3f}, "
                      f"elevon {mag('elevon', thr, 'roll_moment_Nm'):.3f} N m")
            rows.append(claim_row(
                self.name, f"roll, throttle {thr:.0%}: elevon more effective than tilt",
                "elevon > tilt at every deflection", ours, all(wins),
                f"at {', '.join(lost)} deg the tilt's roll moment exceeds the elevon's: the wing in the "
                "slipstream (swept back over it by the 15 m/s stream) cancels less of the tilted thrust's side "
                "force than in the paper's tunnel."))
        plt = _mpl()
        fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
        colors = {0.0: "tab:blue", 0.3: "tab:orange", 0.5: "tab:green", 0.7: "tab:red"}
        for ax, key, label in ((axes[0], "pitch_moment_Nm", "pitch moment [N m]"),
                               (axes[1], "roll_moment_Nm", "roll moment about the flow axis [N m]")):
            for act, style in (("elevon", "-o"), ("tilt", "--s")):
                for thr in WT_THROTTLES:
                    sel = [r for r in rows_wt if r["actuator"] == act and r["throttle"] == thr]
                    ax.plot([r["deflection_deg"] for r in sel], [r[key] for r in sel], style, color=colors[thr],
                            ms=4, label=f"{act}, throttle {thr:.0%}")
            ax.set_xlabel("deflection of one actuator [deg]")
            ax.set_ylabel(label)
            ax.set_title(label.split(" [")[0] + ", 15 m/s, AoA 0")
            ax.grid(True, alpha=0.3)
        h, lab = axes[0].get_legend_handles_labels()
        fig.legend(h, lab, loc="lower center", ncol=4, fontsize=8, frameon=False)
        fig.tight_layout(rect=(0, 0.12, 1, 1))
        fig.savefig(out / "windtunnel.png", dpi=110)
        plt.close(fig)
        return rows, [("windtunnel.png", "Model wind tunnel at 15 m/s (paper Fig. 5): solid elevon, dashed tilt.")], \
            {"sweep": rows_wt}


# ---------------------------------------------------------------- 2 pivot
class Pivot(Experiment):
    name = "pivot"
    title = "Pivot robustness in gusts, and the E-tailsitter on the same gusts"
    paper_ref = "Sec. V-A, Fig. 9"
    figures = ("pivot.png",)
    description = (
        "Eight pivot take-offs (full run: 24), one per wind seed, in the paper_outdoor wind (mean 6.7 m/s "
        "from the west at 10 m, less near the ground (log-law boundary layer), Dryden sigma_u 1.2 m/s, "
        "discrete gusts). Two headings: pivot_takeoff (the wind along the span) and pivot_gusts (leading "
        "edge into the wind). Success, as the paper judged its logged take-offs: the aircraft's estimated "
        "pitch reaches +-5.4 deg of upright with |q| < 5.73 deg/s (its hand-over to INDI) and the hover after "
        "it completes; the report also counts the take-offs whose true state met both bounds. The fan test "
        "(the paper's E-tailsitter next to a fan) uses the fan preset: the same mean, turbulence and gusts "
        "at every height (a fan's jet at ground level; the fan's speed is not given). In it the TRE takes off facing the jet (pivot_gusts) "
        "and the E-tailsitter, on the same seeds, stands upright on its tail (no landing gear: the tail "
        "edge is its only base), motors off for 0.5 s, spool-up over 0.5 s as the TRE's, then elevons-only "
        "flight (e_takeoff: belly into the jet; e_takeoff_crosswind: the jet along the span); tipped over = "
        "more than 60 deg from upright while touching the ground.")
    SETS = (("pivot_takeoff", "tre", "paper_outdoor"), ("pivot_gusts", "tre", "paper_outdoor"),
            ("pivot_gusts", "tre", "fan"), ("e_takeoff", "e", "fan"), ("e_takeoff_crosswind", "e", "fan"))

    def seeds(self):
        return list(range(1, 9 if self.quick else 25))

    def flights(self):
        return [Flight(sc, v, w, s) for sc, v, w in self.SETS for s in self.seeds()]

    @staticmethod
    def upright_time(log):
        """First time (s) the true pitch is within the tolerance of upright and |q| below the rate bound."""
        ok = (np.abs(np.degrees(log["pitch"])) <= PIVOT_PITCH_TOL_DEG) & \
             (np.abs(np.degrees(log["q"])) < PIVOT_RATE_TOL_DEG) & (log["phase"] >= 2)
        idx = np.flatnonzero(ok)
        return float(log["t"][idx[0]]) if idx.size else None

    def _tre(self, rs, params, wind_preset):
        from . import load_config
        from ._core import wind_mean_profile
        cfg = load_config(params, wind_preset)
        per = []
        for s, r in zip(self.seeds(), rs):
            log = r["log"]
            t_up = self.upright_time(log)
            piv = np.flatnonzero(log["phase"] == 2)
            start = float(log["t"][piv[0]]) if piv.size else None
            # The wind at the vehicle (logged) and at the reference height of the preset's mean (what
            # an anemometer of the test session reports): add back the mean the boundary layer removed.
            wind = np.sqrt(log["wind_N"] ** 2 + log["wind_E"] ** 2 + log["wind_D"] ** 2)
            factor, mean_ref = wind_mean_profile(cfg, -log["p_D"])
            lost = 1.0 - factor
            wind_ref = np.sqrt((log["wind_N"] + lost * mean_ref[0]) ** 2 + (log["wind_E"] + lost * mean_ref[1]) ** 2
                               + log["wind_D"] ** 2)
            after = log["phase"] >= 2
            # The hand-over sample: the true pitch there (the controller judged its estimate).
            hand = np.flatnonzero(log["phase"] >= 3)
            pitch_at_hand = float(np.degrees(log["pitch"][hand[0]])) if (hand.size and piv.size) else None
            # Success as the paper judged its take-offs: on the aircraft's own (estimated) pitch and rate,
            # i.e. the flight handed over to INDI and then flew its hover.
            per.append({"seed": s, "success": bool(r["summary"]["success"]),
                        "failure": r["summary"]["failure"],
                        "true_state_met_bounds": t_up is not None,
                        "true_pitch_at_handover_deg": pitch_at_hand,
                        "pivot_start_s": start,
                        "time_to_upright_s": (t_up - start) if (t_up is not None and start is not None) else None,
                        "handover_time_s": r["summary"]["pivot"]["handover_time_s"]
                        if r["summary"]["pivot"]["handover_time_s"] >= 0 else None,
                        "pitched_up": bool(after.any() and np.degrees(log["pitch"][after]).max() > -20.0),
                        "final_pitch_deg": float(np.degrees(log["pitch"][-1])),
                        "overshoot_deg": r["summary"]["pivot"]["overshoot_deg"],
                        "peak_wind_mps": float(wind_ref.max()),
                        "peak_wind_at_vehicle_mps": float(wind.max()),
                        "mean_wind_at_vehicle_in_pivot_mps": float(wind[log["phase"] == 2].mean())
                        if (log["phase"] == 2).any() else None})
        return per

    def _e(self, rs):
        return [{"seed": s, "success": bool(r["summary"]["success"]), "failure": r["summary"]["failure"],
                 "tipped_over": bool(r["summary"]["upright_start"]["tipped_over"]),
                 "liftoff_time_s": r["summary"]["upright_start"]["liftoff_time_s"]}
                for s, r in zip(self.seeds(), rs)]

    def analyse(self, results, out, params):
        seeds = self.seeds()
        rs = {(sc, w): [results[Flight(sc, v, w, s).key] for s in seeds] for sc, v, w in self.SETS}
        side = self._tre(rs["pivot_takeoff", "paper_outdoor"], params, "paper_outdoor")
        head = self._tre(rs["pivot_gusts", "paper_outdoor"], params, "paper_outdoor")
        fan = self._tre(rs["pivot_gusts", "fan"], params, "fan")
        e_head, e_side = self._e(rs["e_takeoff", "fan"]), self._e(rs["e_takeoff_crosswind", "fan"])
        n = len(seeds)
        ok_side, ok_head = sum(p["success"] for p in side), sum(p["success"] for p in head)
        true_side = sum(p["true_state_met_bounds"] for p in side)
        true_head = sum(p["true_state_met_bounds"] for p in head)
        up_fan = sum(p["pitched_up"] for p in fan)
        tip_head, tip_side = sum(p["tipped_over"] for p in e_head), sum(p["tipped_over"] for p in e_side)
        fail_side = sum(not p["success"] for p in e_side)
        peak = float(np.median([p["peak_wind_mps"] for p in side]))
        med_up = [p["handover_time_s"] for p in side if p["handover_time_s"] is not None]
        stuck = [p["final_pitch_deg"] for p in head if not p["success"]]
        lean = float(np.median(stuck)) if stuck else float("nan")
        at_vehicle = _mean([p["mean_wind_at_vehicle_in_pivot_mps"] for p in head])
        ok_fan = sum(p["success"] for p in fan)

        def failed(per):
            return ", ".join(f"seed {p['seed']} ({p['failure']})" for p in per if not p["success"])
        rows = [
            claim_row(self.name, "TRE pivot take-offs upright within +-5.4 deg, below 5.73 deg/s (wind along the span)",
                      "8/8", f"{ok_side}/{n} (true state within both bounds: {true_side}/{n})", ok_side == n,
                      f"failed: {failed(side)}.", ok_side / n),
            claim_row(self.name, "TRE pivot take-offs upright within tolerance (leading edge into the wind)",
                      "8/8 (heading not stated)", f"{ok_head}/{n} (true state within both bounds: {true_head}/{n})",
                      ok_head == n,
                      f"failed: {failed(head)}; the wind at the vehicle during the pivot is {at_vehicle:.1f} m/s "
                      f"on average (mean wind at 10 m 6.7 m/s, reduced by the boundary layer; turbulence "
                      f"sigma_u 1.2 m/s kept), the failed ones' median final pitch {lean:+.0f} deg. The pivot "
                      "law (the paper's PD on pitch, with the reference airframe's torque gains) has no wind "
                      "feed-forward or integral term: where the wind's moment on "
                      "the upright wing is not small against its stiffness it settles leaning outside the "
                      "+-5.4 deg hand-over (the fan jet, which has no boundary layer: "
                      f"{ok_fan}/{n} hand over). The paper does not say how its eight take-offs faced the wind.",
                      ok_head / n),
            number_row(self.name, "peak wind during a take-off (median over take-offs)", PAPER["peak_gust"], peak,
                       "m/s", "each take-off lasts a few seconds, the paper's 10.28 m/s is the peak of a whole "
                       "test session, which the preset reaches over minutes (wind.h).", fmt="{:.2f}"),
            Row(self.name, "TRE time from pivot start to hand-over (median, wind along the span)", "- (Fig. 9 only)",
                f"{np.median(med_up) if med_up else float('nan'):.2f} s", INFO),
            claim_row(self.name, "fan test: facing the jet, E tips over while TRE pitches up off the ground "
                                 "(hand-over not required)",
                      "E tips over, TRE pitches up",
                      f"E tipped over {tip_head}/{n}; TRE pitched up {up_fan}/{n} ({ok_fan}/{n} handed over)",
                      tip_head * 2 > n and up_fan == n,
                      "the E-tailsitter stayed upright or the TRE did not pitch up on some seeds.", tip_head / n),
            claim_row(self.name, "E upright take-off with the fan jet along the span", "- (not tested in the paper)",
                      f"{n - fail_side}/{n} flew, {tip_side} tipped over", True, "", (n - fail_side) / n),
        ]
        rows[-1].verdict = INFO
        figs = [self._plot(rs, side, head, out)]
        return rows, figs, {"tre_wind_along_span": side, "tre_into_wind": head, "tre_fan_jet": fan,
                            "e_into_fan_jet": e_head, "e_fan_jet_along_span": e_side}

    def _plot(self, rs, side, head, out):
        plt = _mpl()
        fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
        cmap = plt.get_cmap("viridis")
        for per, res, ls, tag in ((side, rs["pivot_takeoff", "paper_outdoor"], "-", "wind along span"),
                                  (head, rs["pivot_gusts", "paper_outdoor"], ":", "into the wind")):
            for i, (r, p) in enumerate(zip(res, per)):
                log = r["log"]
                t0 = p["pivot_start_s"] or 0.0
                sel = (log["t"] >= t0) & (log["t"] <= t0 + 4.0)
                c = cmap(i / max(1, len(res) - 1))
                axes[0].plot(log["t"][sel] - t0, np.degrees(log["pitch"][sel]), ls, color=c, lw=1,
                             label=tag if i == 0 else None)
                if ls == "-":
                    axes[1].plot(log["t"][sel] - t0, np.degrees(log["q"][sel]), color=c, lw=1)
        for ax, tol, lab in ((axes[0], PIVOT_PITCH_TOL_DEG, "pitch [deg]"),
                             (axes[1], PIVOT_RATE_TOL_DEG, "pitch rate [deg/s]")):
            ax.axhspan(-tol, tol, color="tab:green", alpha=0.2, lw=0, label=f"+-{tol:g} tolerance")
            ax.set_xlabel("time since pivot start [s]")
            ax.set_ylabel(lab)
            ax.grid(True, alpha=0.3)
        axes[0].set_title(f"TRE pivot take-offs in gusts ({len(side)} seeds per heading)")
        axes[1].set_title("TRE pitch rate (wind along the span)")
        axes[1].set_ylim(-60, 200)
        axes[0].legend(fontsize=8, loc="lower right")
        axes[1].legend(fontsize=8, loc="upper right")
        for res, ls, tag in ((rs["e_takeoff", "fan"], "-", "belly into the fan jet"),
                             (rs["e_takeoff_crosswind", "fan"], ":", "jet along the span")):
            for i, r in enumerate(res):
                log = r["log"]
                sel = log["t"] <= 4.0
                ang = np.degrees(np.arccos(np.clip(np.cos(log["roll"]) * np.cos(log["pitch"]), -1, 1)))
                axes[2].plot(log["t"][sel], ang[sel], ls, color=cmap(i / max(1, len(res) - 1)), lw=1,
                             label=tag if i == 0 else None)
        axes[2].axhline(60, color="tab:red", ls="--", lw=1, label="tip-over threshold 60 deg")
        axes[2].axvspan(0.5, 1.0, color="0.85", lw=0, label="spool-up")
        axes[2].set_xlabel("time [s]")
        axes[2].set_ylabel("tilt from upright [deg]")
        axes[2].set_title("Fan test: E-tailsitter upright take-off (fan preset)")
        axes[2].grid(True, alpha=0.3)
        axes[2].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "pivot.png", dpi=110)
        plt.close(fig)
        return ("pivot.png", "Left/middle: TRE pitch and pitch rate from the pivot start, tolerance band shaded "
                             "(paper Fig. 9); solid: wind along the span, dotted: leading edge into the wind. "
                             "Right: fan test, E-tailsitter tilt from upright on the same seeds in the fan jet.")


# ---------------------------------------------------------------- 3 mission
class Mission(Experiment):
    name = "mission"
    title = "Full-envelope autonomous flight"
    paper_ref = "Sec. V-B, Figs. 10-11"
    figures = ("mission_track.png", "mission_attitude.png", "mission_actuators.png")
    description = ("Scenario mission in the paper_outdoor wind: pivot take-off, climb to 15 m, transition, "
                   "four waypoints at 16 m/s, back-transition, descent, pivot landing (TRE). The full run also "
                   "flies seeds 0-19 for the saturation statistics row; the figures show seed 1.")

    def seeds(self):
        return [1] if self.quick else [1, 2, 3]

    def stat_seeds(self):
        """Seeds of the saturation statistics (full run): the paper flew once; one seed's short
        saturations come and go with the gusts, so the report also gives their distribution."""
        return [] if self.quick else list(range(20))

    def flights(self):
        return [self._flight(s) for s in dict.fromkeys(self.seeds() + self.stat_seeds())]

    def summary_only(self):
        return [self._flight(s) for s in self.stat_seeds() if s not in self.seeds()]

    @staticmethod
    def _flight(seed):
        return Flight("mission", "tre", "paper_outdoor", seed)

    def _statistics(self, results):
        """-> (rows, per-seed data) of the saturation statistics over stat_seeds() (none in quick mode)."""
        st_seeds = self.stat_seeds()
        stat = [results[self._flight(s).key]["summary"] for s in st_seeds]
        if not stat:
            return [], []
        assert st_seeds == list(range(st_seeds[0], st_seeds[-1] + 1))  # the metric names a range
        st_sat = [x["saturation_fraction"]["any"] for x in stat]
        st_ok = sum(x["success"] for x in stat)
        # A flight that failed counts as not clean: its fraction covers only the steps it flew.
        clean = sum(v == 0.0 and x["success"] for v, x in zip(st_sat, stat))
        worst = st_seeds[int(np.argmax(st_sat))]
        st_fails = [f"seed {sd}: {x['failure']}" for sd, x in zip(st_seeds, stat) if not x["success"]]
        row = Row(self.name, f"actuator saturation over seeds {st_seeds[0]}-{st_seeds[-1]} (flights without any)",
                  "- (one flight: none)",
                  f"none on {clean}/{len(stat)}; {100 * _mean(st_sat):.3f} % of the in-flight control steps (mean "
                  f"over flights), at most {100 * max(st_sat):.3f} % (seed {worst}); completed {st_ok}/{len(stat)}",
                  INFO, ("Failed, counted as not clean: " + "; ".join(st_fails) + ".") if st_fails else "")
        data = [{"seed": sd, "success": x["success"], "failure": x["failure"],
                 "saturation_fraction": x["saturation_fraction"]["any"]} for sd, x in zip(st_seeds, stat)]
        return [row], data

    def analyse(self, results, out, params):
        from . import plots
        rs = [results[self._flight(s).key] for s in self.seeds()]
        n = len(rs)
        n_ok = sum(r["summary"]["success"] for r in rs)
        values = _values(params)
        stall = values["aero.stall_angle_deg"]
        cruise = _mean([r["summary"]["cruise_airspeed"]["mean"] for r in rs if r["summary"]["cruise_airspeed"]["samples"]])
        sat = [r["summary"]["saturation_fraction"]["any"] for r in rs]
        episodes, longest, where, delays, in_turn = 0, 0.0, [], [], []
        pre_aoa, fwd_n, fwd_stalled = [], 0, 0  # the wing's angle of attack before each episode
        for s, r in zip(self.seeds(), rs):
            log = r["log"]
            m = np.zeros_like(log["t"], dtype=bool)
            for a in ("tilt_L", "tilt_R", "thrust_L", "thrust_R", "elevon_L", "elevon_R"):
                m |= log["sat_" + a] > 0
            sp = _spans(m, log["t"])
            episodes += len(sp)
            longest = max([longest] + [b - a + 0.01 for a, b in sp])
            aoa = _angle_of_attack(log)
            for a, _ in sp:
                i = int(np.searchsorted(log["t"], a))
                pre_aoa.append(float(np.max(np.abs(aoa[(log["t"] >= a - 0.3) & (log["t"] <= log["t"][i])]))))
            fwd = (log["phase"] == 3) & (log["airspeed"] > 12.0)
            fwd_n += int(fwd.sum())
            fwd_stalled += int((fwd & (np.abs(aoa) > stall)).sum())
            for a, b in sp[:2]:
                i = int(np.searchsorted(log["t"], a))
                which = [n for n in ("tilt", "elevon", "thrust") if
                         ((log["t"] >= a) & (log["t"] <= b) & ((log[f"sat_{n}_L"] > 0) | (log[f"sat_{n}_R"] > 0))).any()]
                # The plan's last leg switch before the episode, and how far the attitude
                # reference moved between it and the episode's start.
                switch = np.flatnonzero(np.diff(log["leg"][:i + 1]) != 0)
                after = ""
                if switch.size:
                    j = int(switch[-1]) + 1
                    seg = slice(j - 1, i + 1)  # from the last sample of the previous leg
                    swing = lambda k: np.degrees(np.ptp(log[k][seg]))
                    delays.append(float(log["t"][i] - log["t"][j]))
                    after = (f", {delays[-1]:.2f} s after the plan switched to leg {int(log['leg'][j])} "
                             f"(attitude reference range {swing('ref_pitch'):.0f} deg in pitch, "
                             f"{swing('ref_roll'):.0f} deg in roll since)")
                in_turn.append(bool(abs(np.degrees(log["ref_roll"][i])) >= 40.0))
                where.append(f"seed {s} t = {a:.1f}-{b:.1f} s: {'/'.join(which)} at pitch "
                             f"{np.degrees(log['pitch'][i]):.0f} deg, roll reference "
                             f"{np.degrees(log['ref_roll'][i]):.0f} deg, {log['airspeed'][i]:.1f} m/s, "
                             f"wind {np.hypot(log['wind_N'][i], log['wind_E'][i]):.1f} m/s{after}")
        past = sum(a > stall for a in pre_aoa)
        stall_txt = ""
        if pre_aoa:
            lift = _turn_lift(params, PAPER["cruise_airspeed"])
            el = lift["elevon"]
            stall_txt = (
                ((" The episode" if past == 1 else " Both episodes" if past == 2 else f" All {past} episodes")
                 if past == len(pre_aoa)
                 else f" {past} of the {len(pre_aoa)} episodes")
                + (" starts" if past == len(pre_aoa) == 1 else " start") + " with the wing past "
                f"its stall angle ({stall:.0f} deg; the largest angle of attack in the 0.3 s before each: "
                + (f"{min(pre_aoa):.0f}" if f"{min(pre_aoa):.0f}" == f"{max(pre_aoa):.0f}"
                   else f"{min(pre_aoa):.0f}-{max(pre_aoa):.0f}")
                + " deg). The model's section lift peaks at a lift coefficient "
                f"of {lift['cl_max']:.2f} ({lift['alpha_max']:.0f} deg), "
                f"{'below' if lift['cl_max'] < lift['cl_turn'] else 'above'} the {lift['cl_turn']:.2f} that a "
                f"{lift['bank']:.0f} deg bank needs at {lift['speed']:.0f} m/s, and past the stall the flat-plate "
                f"branch's lift rises again ({lift['cl_plate']:.2f} at {lift['alpha_plate']:.0f} deg), so the turns "
                "and the back-transition's pitch-up fly there (above 12 m/s the wing is past the stall "
                f"{100 * fwd_stalled / max(fwd_n, 1):.0f} % of the time, mostly without saturating). There the "
                f"elevons lose effect: one elevon's roll effectiveness at {lift['speed']:.0f} m/s is "
                f"{el['attached']['r']:.0f} (rad/s^2)/rad at 5 deg and {el['stall']['r']:.0f} at the stall angle"
                + (" (reversed: the deflection moves its section's stall by "
                   f"{100 * values['aero.flap_stall_shift']:.0f} % of its angle)" if el["stall"]["r"] < 0
                   else "")
                + f", pitch {el['attached']['q']:.0f} and {el['stall']['q']:.0f}, while the controller's schedule, "
                "a function of the airspeed alone, keeps its full value (docs/model.md, \"Lift limit and "
                "turns\").")
        fails = [f"seed {s}: {r['summary']['failure']}" for s, r in zip(self.seeds(), rs) if not r["summary"]["success"]]
        rows = [
            claim_row(self.name, "mission completed (4 waypoints, pivot landing at rest)", "yes",
                      f"{n_ok}/{n} seeds", n_ok == n, "; ".join(fails) + ".", n_ok / n),
            number_row(self.name, "cruise airspeed (straight legs)", PAPER["cruise_airspeed"], cruise, "m/s",
                       fmt="{:.1f}"),
            claim_row(self.name, "actuator saturation in flight", "none",
                      f"{100 * _mean(sat):.2f} % of control steps ({episodes} episodes, longest {longest:.2f} s)",
                      max(sat) == 0.0,
                      "short saturations, the paper's flight had none (first two per seed: " + "; ".join(where)
                      + ")." + (f" Each of these starts within {max(delays):.1f} s of a leg switch, where the plan "
                                "changes the course at once (a 90 deg turn at a waypoint, the stop after the last "
                                "one, the start of the transition) and the guidance's references step (no rate "
                                "limit on them). The paper does not give its plan at this detail."
                                if delays and len(delays) == len(where) and max(delays) <= 2.0 else
                                f" {sum(in_turn)} of the {len(in_turn)} listed start in a banked turn (roll "
                                "reference at 40 deg or more; the bank limit is 45 deg)"
                                + (f", the other {len(in_turn) - sum(in_turn)} after a leg switch"
                                   if sum(in_turn) < len(in_turn) else "")
                                + ". The paper does not give its turns or plan at this detail.") + stall_txt,
                      _mean(sat)),
        ]
        stat_rows, stat_data = self._statistics(results)
        rows += stat_rows
        r0 = rs[0]
        plots.track(r0["log"], out / "mission_track.png")
        plots.attitude(r0["log"], out / "mission_attitude.png")
        plots.actuators(r0["log"], out / "mission_actuators.png")
        figs = [("mission_track.png", "3D and top view coloured by airspeed (paper Fig. 10), seed 1."),
                ("mission_attitude.png", "Attitude vs reference with take-off / flight / landing shaded and "
                                         "transitions in orange (paper Fig. 11a)."),
                ("mission_actuators.png", "Actuator states, phases shaded, saturation in red (paper Fig. 11b).")]
        data = {"seeds": [{"seed": s, **{k: r["summary"][k] for k in ("success", "failure", "duration_s",
                                                                       "cruise_airspeed", "saturation_fraction",
                                                                       "waypoints", "landing")}}
                          for s, r in zip(self.seeds(), rs)],
                "saturation_episodes": episodes, "longest_saturation_s": longest,
                "angle_of_attack_before_saturation_deg": pre_aoa,
                "past_stall_fraction_above_12_mps": fwd_stalled / max(fwd_n, 1),
                "statistics_seeds": stat_data}
        return rows, figs, data


# ---------------------------------------------------------------- 4 climb / descent
class ClimbDescent(Experiment):
    name = "climb_descent"
    title = "Climb and descent, TRE vs E"
    paper_ref = "Sec. VI, Fig. 12"
    figures = ("climb_descent_faces.png", "climb_descent.png")
    description = ("Scenario climb_descent: 8 m climb and descent at 1 m/s in the north_4 wind (4 m/s from the "
                   "north, light turbulence). Error = mean horizontal distance of the autopilot's position estimate "
                   "from the vertical path while the climb / descent leg is active (the paper's 'distance MAE', "
                   "which its flight log gives on the same estimate: GPS, no external tracking; metrics.json "
                   "has the true position's too), averaged over seeds; a flight that crashes contributes its "
                   "descent until the crash.")

    def seeds(self):
        return [1, 2] if self.quick else [1, 2, 3, 4, 5]

    # The face of the upright wing the north_4 wind meets (the paper does not give its heading):
    # the headline rows fly the belly into the wind; the other two are flown for the heading rows.
    HEADINGS = (("belly", "climb_descent"), ("back", "climb_descent_back"), ("span", "climb_descent_span"))

    def flights(self):
        return [Flight(sc, v, "north_4", s) for _, sc in self.HEADINGS for v in ("tre", "e") for s in self.seeds()]

    # Heading of each face into the north_4 wind (the scenarios' start_yaw; the span has no pitch trim).
    FACE_YAW = {"belly": 0.0, "back": math.pi}
    DESCENT_SPEED = 1.0  # m/s, the scenario's climb and descent speed (the paper's)

    @classmethod
    def steady_trims(cls, params, yaw, top, bottom):
        """The E-tailsitter's steady trims in the north_4 mean wind (no turbulence): hovering and
        descending at the top of the climb, and the highest height in [bottom, top] at which the
        descent trims (bisection to 1 cm; None when it trims at the top, or nowhere above bottom)."""
        hover = _e_trim_in_wind(params, "north_4", yaw, top, 0.0)
        descent = _e_trim_in_wind(params, "north_4", yaw, top, cls.DESCENT_SPEED)
        below, wind_below = None, None
        if descent is not None and descent["trim_deg"] is None:
            def trim(h):  # the descent's trim at height h, or None
                t = _e_trim_in_wind(params, "north_4", yaw, h, cls.DESCENT_SPEED)
                return t if t is not None and t["trim_deg"] is not None else None
            found = trim(bottom)
            if found is not None:
                lo, hi = bottom, top
                while hi - lo > 0.01:
                    mid = 0.5 * (lo + hi)
                    t = trim(mid)
                    if t is not None:
                        lo, found = mid, t
                    else:
                        hi = mid
                below, wind_below = lo, found["wind_speed"]
            else:
                below = float("nan")  # no trim anywhere on the descent
        return {"top_m": top, "hover_at_top": hover, "descent_at_top": descent,
                "descent_trims_below_m": below, "wind_there_m_s": wind_below}

    @classmethod
    def steady_text(cls, st, top, limit_deg):
        """One clause on the steady trims of steady_trims(), or '' when they could not be solved."""
        hover, descent = st["hover_at_top"], st["descent_at_top"]
        if hover is None or descent is None:
            return ""
        txt = (f"in steady flight in the mean wind (force model, no turbulence) it "
               + (f"trims hovering at the top ({top:.0f} m, {hover['wind_speed']:.1f} m/s of wind) with "
                  f"{hover['trim_deg']:+.0f} deg of elevon ({100 * abs(hover['trim_deg']) / limit_deg:.0f} % of "
                  "the travel)" if hover["trim_deg"] is not None else
                  f"cannot trim hovering at the top ({top:.0f} m): on the limit the elevons cancel "
                  f"{100 * hover['cancelled']:.0f} % of the wing's moment"))
        if descent["trim_deg"] is not None:
            return txt + (f", and the {cls.DESCENT_SPEED:.0f} m/s descent there with {descent['trim_deg']:+.0f} deg")
        below = st["descent_trims_below_m"]
        txt += (f", but no deflection trims the {cls.DESCENT_SPEED:.0f} m/s descent there (the flow meets the "
                "upright wing from below the chord line, which moves the wing's centre of pressure aft: on "
                f"the limit the elevons cancel {100 * descent['cancelled']:.0f} % of its moment)")
        if below is not None and math.isfinite(below):
            txt += (f"; the descent trims only below {below:.1f} m, where the wind's boundary layer "
                    f"leaves {st['wind_there_m_s']:.1f} m/s")
        elif below is not None:
            txt += "; nor anywhere lower on the descent"
        return txt

    @staticmethod
    def descent_saturation(rs):
        """Mean share of the descent-leg steps (leg 3, in flight) with an elevon on its limit, and the
        share of the saturated elevon-steps on the downward limit (None when none saturated)."""
        fr, down, n_sat = [], 0, 0
        for r in rs:
            log = r["log"]
            m = (log["leg"] == 3) & (log["phase"] == PHASE_FLIGHT)
            fr.append(float(_sat_elevon(log)[m].mean()) if m.any() else 0.0)
            for side in ("L", "R"):
                at = m & (log[f"sat_elevon_{side}"] > 0)
                n_sat += int(at.sum())
                down += int((at & (log[f"act_elevon_{side}"] < 0)).sum())
        return _mean(fr), (down / n_sat if n_sat else None)

    def analyse(self, results, out, params):
        by_face = {face: {v: [results[Flight(sc, v, "north_4", s).key] for s in self.seeds()] for v in ("tre", "e")}
                   for face, sc in self.HEADINGS}
        rs = by_face["belly"]
        # The paper's errors come from its flight logs: an outdoor flight with an M9N GPS and no
        # external tracking records only the autopilot's position estimate, so the rows take the
        # error on that estimate; the true position's is kept beside it.
        def errors(key):
            return {v: {k: _mean([r["summary"]["position_error_m"][f"{k}_mean{key}"] for r in rs[v]
                                  if r["summary"]["position_error_m"][f"{k}_mean{key}"] > 0])
                        for k in ("climb", "descent")} for v in rs}
        err, err_true = errors("_est"), errors("")
        # Elevon saturation during the descent leg (leg 3 of climb_descent), in flight, and which
        # limit: the share of the saturated steps with the saturated elevons' mean deflection
        # below zero (downward; positive is trailing edge up, as in the paper).
        # Descent saturation (share, downward share) per face of the wing the wind meets and variant;
        # the headline rows are the belly's.
        sat = {face: {v: self.descent_saturation(per[v]) for v in per} for face, per in by_face.items()}
        desc_sat = {v: sat["belly"][v][0] for v in rs}
        desc_down = {v: sat["belly"][v][1] for v in rs}
        faces = {}
        for face, per in by_face.items():
            faces[face] = {
                "e_completed": sum(r["summary"]["success"] for r in per["e"]),
                "tre_completed": sum(r["summary"]["success"] for r in per["tre"]),
                "e_descent_saturation": sat[face]["e"][0], "e_descent_saturation_downward_share": sat[face]["e"][1],
                "tre_descent_saturation": sat[face]["tre"][0],
                "e_descent_error_m": _mean([r["summary"]["position_error_m"]["descent_mean_est"] for r in per["e"]
                                            if r["summary"]["position_error_m"]["descent_mean_est"] > 0]),
            }
        done = {v: sum(r["summary"]["success"] for r in rs[v]) for v in rs}
        # Seeds whose flight reached the descent leg (a crash in the climb or the hover leaves none).
        reached = {v: sum(bool(((r["log"]["leg"] == 3) & (r["log"]["phase"] == PHASE_FLIGHT)).any()) for r in rs[v])
                   for v in rs}
        n = len(self.seeds())
        # How much elevon travel the E-tailsitter uses on each leg (mean |deflection| / limit, in
        # flight) and its thrust on the descent leg relative to the hover before it: the margin it had.
        max_elevon = math.radians(_values(params)["actuators.max_elevon_deg"])
        travel, thrust_drop = {1: [], 2: []}, []
        mean_elevon = {1: [], 2: [], 3: []}  # deg, signed (positive up), per leg in flight
        for r in rs["e"]:
            log = r["log"]
            fly = log["phase"] == PHASE_FLIGHT
            use = 0.5 * (np.abs(log["act_elevon_L"]) + np.abs(log["act_elevon_R"])) / max_elevon
            signed = np.degrees(0.5 * (log["act_elevon_L"] + log["act_elevon_R"]))
            thr = log["act_thrust_L"] + log["act_thrust_R"]
            for leg in travel:
                if (fly & (log["leg"] == leg)).any():
                    travel[leg].append(float(use[fly & (log["leg"] == leg)].mean()))
            for leg in mean_elevon:
                if (fly & (log["leg"] == leg)).any():
                    mean_elevon[leg].append(float(signed[fly & (log["leg"] == leg)].mean()))
            if (fly & (log["leg"] == 2)).any() and (fly & (log["leg"] == 3)).any():
                thrust_drop.append(float(thr[fly & (log["leg"] == 3)].mean() / thr[fly & (log["leg"] == 2)].mean()))
        drop = _mean(thrust_drop) if thrust_drop else None
        # How the E flights that did not complete ended: on the ground, or flown off the path
        # (a hover point not held), and how far from the vertical path they went.
        lost = [r for r in rs["e"] if not r["summary"]["success"]]
        crashed = sum(r["summary"]["failure"].startswith("crash") for r in lost)
        away = [float(np.max(np.hypot(r["log"]["p_N"], r["log"]["p_E"]))) for r in lost]
        if not lost:
            ending = " and it recovers"
        else:
            ending = (f" and it pitches over: {len(lost) - crashed} of the {len(lost)} flights that do not "
                      f"complete fly off into the wind and {crashed} hit the ground (up to {max(away):.0f} m from "
                      "the vertical path)")
        elevon_hover, elevon_target = _hover_elevon_effectiveness(params)
        at_limit, peak_deg, limit_deg = _elevon_moment_limit(params)
        # The path's top and bottom, from every flight's reference (a flight that failed in the climb
        # never reached the top).
        top = max(float(np.max(-r["log"]["ref_D"])) for v in rs for r in rs[v])
        bottom = min(float(np.min(-r["log"]["ref_D"])) for v in rs for r in rs[v])
        steady = {face: self.steady_trims(params, yaw, top, bottom) for face, yaw in self.FACE_YAW.items()}
        steady_txt = self.steady_text(steady["belly"], top, limit_deg)
        e_margin = (f"the model's E-tailsitter uses {100 * _mean(travel[1]):.0f} % of its elevon travel in the climb "
                    f"and {100 * _mean(travel[2]):.0f} % hovering at the top (the 4 m/s wind on the upright wing); "
                    + (steady_txt + ": descending, the elevons saturate" if steady_txt else
                       f"descending (rotors at {100 * drop:.0f} % of the hover thrust) the elevons saturate")
                    + ending + ", where the paper's drifted 2.7 m and recovered. Its hover elevon "
                    f"effectiveness is {elevon_hover / elevon_target:.2f} x the flight-test value "
                    f"({elevon_hover:.1f} vs {elevon_target:.1f} (rad/s^2)/rad per elevon)"
                    + (f"; on its {limit_deg:.0f} deg limit an elevon gives {100 * at_limit:.0f} % of the largest "
                       f"moment it reaches ({peak_deg:.0f} deg; in the slipstream, still air, 50 % throttle), the "
                       "deflection moving its section into the stall (docs/model.md, \"Lift limit and turns\")"
                       if at_limit < 0.8 else "")
                    + "; and its "
                    "hover margin in wind is the difference of two opposing moments, the wing's and the rotors' "
                    "H-force, whose coefficient is an estimate (docs/model.md, seeds 1-5: with "
                    "rotor.h_force_coeff 0.5 the E completes 4/5, two of them after saturating and straying "
                    "18-24 m, with 1.0 every seed within 0.2 m, with 1.5 every seed, saturating 60-81 % of the "
                    "flight and within 2.4 m of the path; on the elevon model before d5da7fd the slipstream's "
                    "momentum-turning factor x1.43 made it complete every seed and the washed flap x2 saturate, "
                    "drift 6.5-8.9 m and recover on 2 of 5, but both break the tilt's hover yaw or the cruise "
                    "elevons; on the current model a measured small-propeller H-force (c_H 0.74, the Crazyflie "
                    "2.0's identified rotor drag) or a washed elevon that turns a narrow slipstream by its "
                    "trailing-edge angle (the hover elevon effectiveness then 29 % below the flight test's, not 50 %) makes it "
                    "complete every seed, but then it tracks the descent as well as the TRE (E / TRE 0.75-1.15 "
                    "per seed against the paper's 7.8) and completes the stop and go on 3-7 of 10 seeds: the "
                    "model's E goes from losing control to holding the path with no range between in which it "
                    "saturates, drifts and recovers, as the paper's did)"
                    if travel[1] and travel[2] and thrust_drop else None)
        down_txt = {v: ("" if desc_down[v] is None else
                        f" ({100 * desc_down[v]:.0f} % of it downward)") for v in rs}
        e_elev = ", ".join(f"{_mean(mean_elevon[k]):+.0f}" for k in (1, 2, 3)) if all(mean_elevon.values()) else None
        sat_dir_why = ("the model's E-tailsitter saturates its elevons upward (trailing edge up), the paper's "
                       "downward: its mean elevon on the climb, hover and descent legs is "
                       f"{e_elev} deg (positive up), so the model's descent asks for more up-elevon than its "
                       "hover; raising rotor.h_force_coeff moves the climb and the hover downward but not the "
                       "descent (docs/model.md)." if e_elev else "no E-tailsitter flight reached the descent.")
        in_descent = [r for r in lost if ((r["log"]["leg"] == 3) & (r["log"]["phase"] == PHASE_FLIGHT)).any()]
        if in_descent:
            crashed_d = sum(r["summary"]["failure"].startswith("crash") for r in in_descent)
            e_descent_why = (f"the model's E-tailsitter loses control in the descent on {len(in_descent)}/{n} seeds "
                            f"({len(in_descent) - crashed_d} fly off into the wind, {crashed_d} hit the ground"
                            + (f"; {len(lost) - len(in_descent)} more fail before it" if len(lost) > len(in_descent)
                               else "")
                            + "), so its error covers the divergence rather than a recovered path"
                            + (f"; {steady_txt}" if steady_txt else "") + ".")
        else:
            e_descent_why = ("the model's E-tailsitter completes every descent it reaches but strays further than "
                            "the flight test's" + (f"; {steady_txt}" if steady_txt else "") + ".")
        better = ("the simulated aircraft tracks the vertical path better than the flight test (on the true "
                  "position: TRE " + " / ".join(f"{err_true['tre'][k]:.3f}" for k in ("climb", "descent"))
                  + " m, E " + " / ".join(f"{err_true['e'][k]:.3f}" for k in ("climb", "descent"))
                  + " m in the climb / descent).")
        e_weak = "its hover elevon effectiveness is half the flight-test value (docs/model.md)."
        e_lost = (f"the model's E-tailsitter crashes before the descent on {n - reached['e']}/{n} seeds: "
                  + e_weak)
        e_climb_why = (better if not err["e"]["climb"] > PAPER["climb_E"] else
                       e_lost if reached["e"] < n else
                       "the model's E-tailsitter tracks the climb worse than the flight test: " + e_weak)
        sat_faces = [f for f, v in faces.items() if v["e_descent_saturation"] > 0]
        faces_why = ("" if not sat_faces else
                     " By the face of the wing the wind meets (the paper does not give its heading): "
                     + ", ".join(f"{f} {faces[f]['e_completed']}/{n} completed"
                                 + ("" if faces[f]["e_descent_saturation"] > 0 else " (no elevon saturation)")
                                 for f in faces)
                     + "; where the model's E-tailsitter saturates its elevons in the descent it loses control "
                     + ("on every seed" if all(faces[f]["e_completed"] == 0 for f in sat_faces) else
                        "on " + ", ".join(f"{n - faces[f]['e_completed']}/{n} ({f})" for f in sat_faces))
                     + ", where the paper's drifted and recovered.")
        rows = [
            number_row(self.name, "TRE mean position error, climb", PAPER["climb_TRE"], err["tre"]["climb"], "m",
                       better),
            number_row(self.name, "TRE mean position error, descent", PAPER["descent_TRE"], err["tre"]["descent"], "m",
                       better),
            number_row(self.name, "E mean position error, climb", PAPER["climb_E"], err["e"]["climb"], "m",
                       e_climb_why),
            number_row(self.name, "E mean position error, descent", PAPER["descent_E"], err["e"]["descent"], "m",
                       e_descent_why if reached["e"] else e_lost),
            claim_row(self.name, "descent: TRE tracks better than E",
                      f"E / TRE = {PAPER['descent_E'] / PAPER['descent_TRE']:.1f}",
                      f"E / TRE = {err['e']['descent'] / err['tre']['descent']:.1f}",
                      err["tre"]["descent"] < err["e"]["descent"],
                      "the E-tailsitter tracks the descent better." if reached["e"]
                      else "no E-tailsitter flight reached the descent: " + e_lost),
            claim_row(self.name, "elevon saturation in descent: E saturates, TRE does not",
                      "E yes, TRE none",
                      f"E {100 * desc_sat['e']:.1f} %{down_txt['e']}, TRE {100 * desc_sat['tre']:.1f} % of descent "
                      "steps",
                      desc_sat["e"] > 0 and desc_sat["tre"] == 0.0,
                      "the TRE also saturates an elevon in descent." if desc_sat["tre"] > 0
                      else ("the E-tailsitter does not saturate its elevons in descent." if reached["e"]
                            else "no E-tailsitter flight reached the descent: " + e_lost)),
            self._direction_row(faces, sat_dir_why),
            claim_row(self.name, "E completes the climb and descent", "yes (2.7 m off the path)",
                      f"{done['e']}/{n} seeds", done["e"] == n,
                      (e_lost if reached["e"] < n or e_margin is None else e_margin + ".") + faces_why,
                      done["e"] / n),
            claim_row(self.name, "TRE completes the climb and descent", "yes", f"{done['tre']}/{n} seeds",
                      done["tre"] == n, "the TRE failed on some seeds.", done["tre"] / n),
            Row(self.name, "E by the face the wind meets: completed, descent saturation, descent error",
                "face not given",
                "; ".join(f"{face} {f['e_completed']}/{n}, {100 * f['e_descent_saturation']:.0f} %, "
                          f"{f['e_descent_error_m']:.2f} m" for face, f in faces.items()),
                INFO),
        ]
        figs = [self._plot(rs, out), self._plot_faces(by_face, out)]
        data = {"error_m": err, "error_m_true_position": err_true, "descent_elevon_saturation": desc_sat,
                "completed": done, "seeds": self.seeds(),
                "e_elevon_travel_used": {"climb": _mean(travel[1]), "hover_at_top": _mean(travel[2])},
                "e_mean_elevon_deg": {"climb": _mean(mean_elevon[1]), "hover_at_top": _mean(mean_elevon[2]),
                                      "descent": _mean(mean_elevon[3])},
                "descent_elevon_saturation_downward_share": desc_down,
                "by_face": faces,
                "e_descent_thrust_over_hover": _mean(thrust_drop),
                "e_steady_trim_in_mean_wind": steady}
        return rows, figs, data

    def _plot_faces(self, by_face, out):
        plt = _mpl()
        fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
        colors = {"belly": "tab:red", "back": "tab:blue", "span": "tab:green"}
        for face, per in by_face.items():
            log = per["e"][0]["log"]
            fly = log["phase"] == PHASE_FLIGHT
            t = np.where(fly, log["t"], np.nan)
            label = f"{face} into the wind" if face != "span" else "wind along the span"
            if not per["e"][0]["summary"]["success"]:
                label += f" ({per['e'][0]['summary']['failure']})"
            axes[0].plot(t, np.hypot(log["p_N"], log["p_E"]), color=colors[face], label=label)
            axes[1].plot(t, np.degrees(0.5 * (log["act_elevon_L"] + log["act_elevon_R"])), color=colors[face],
                         label=label)
        log = by_face["belly"]["e"][0]["log"]
        for ax in axes:
            for a, b in _spans(log["leg"] == 3, log["t"]):
                ax.axvspan(a, b, color="#fff3e0", lw=0)
            ax.grid(True, alpha=0.3)
        for lim in (-63, 63):
            axes[1].axhline(lim, color="k", ls=":", lw=0.8)
        axes[0].set_ylabel("horizontal distance\nfrom the path [m]\n(true position)")
        axes[0].set_title(f"E-tailsitter, climb and descent in the north_4 wind by the face it meets "
                          f"(seed {self.seeds()[0]})")
        axes[0].legend(fontsize=8, loc="upper left")
        axes[1].set_ylabel("mean elevon [deg]\n(+ trailing edge up; limits dotted)")
        axes[1].set_ylim(-70, 70)
        axes[1].set_xlabel("time [s]  (orange: the descent leg of the belly flight)")
        fig.tight_layout()
        fig.savefig(out / "climb_descent_faces.png", dpi=110)
        plt.close(fig)
        return ("climb_descent_faces.png", "E-tailsitter climb and descent by the face of the upright wing the "
                                           "wind meets (the paper does not give its heading): distance from the "
                                           "vertical path and mean elevon; the elevon trim changes sign with the "
                                           "face.")

    def _direction_row(self, faces, why):
        """The paper's E saturated its elevons downward in the descent. The direction is set by the face
        of the upright wing the wind meets (the wing has no camber: the wind's moment changes sign with
        the face), which the paper does not give: agrees when the headline flight (belly into the wind)
        saturates downward, undetermined when only the back-into-the-wind flight does, differs when
        neither does."""
        metric, paper = "E's elevon saturation in descent is downward", "downward"
        share = {f: faces[f]["e_descent_saturation_downward_share"] for f in ("belly", "back")}
        txt = {f: ("no saturation" if share[f] is None else f"{100 * share[f]:.0f} % downward") for f in share}
        ours = f"belly into the wind: {txt['belly']}; back into the wind: {txt['back']}"
        down = {f: share[f] is not None and share[f] > 0.5 for f in share}
        value = share["belly"] if share["belly"] is not None else 0.0
        if down["belly"]:
            return Row(self.name, metric, paper, ours, AGREES, "", None, value)
        if down["back"]:
            return Row(self.name, metric, paper, ours, UNDETERMINED,
                       "the direction follows the face of the upright wing the wind meets, which the paper does "
                       "not give: with the belly into the north_4 wind the model's E-tailsitter saturates its "
                       "elevons upward (trailing edge up), with the back into it downward, as the paper's; the "
                       "paper's observation is what the model gives with the back into the wind.", None, value)
        return Row(self.name, metric, paper, ours, DIFFERS, why, None, value)

    def _plot(self, rs, out):
        plt = _mpl()
        fig, axes = plt.subplots(3, 2, figsize=(13, 8.5), sharex="col")
        for col, (v, title) in enumerate((("e", "E-tailsitter"), ("tre", "TRE-tailsitter"))):
            log = rs[v][0]["log"]
            t = log["t"]
            dev = np.hypot(log["p_N"], log["p_E"])
            sat = _sat_elevon(log) & (log["phase"] == PHASE_FLIGHT)
            legs = {1: ("#e3f2fd", "climb"), 3: ("#fff3e0", "descent")}
            for ax in axes[:, col]:
                for code, (c, _) in legs.items():
                    for a, b in _spans(log["leg"] == code, t):
                        ax.axvspan(a, b, color=c, lw=0)
                for a, b in _spans(sat, t):
                    ax.axvspan(a, b, color="red", alpha=0.3, lw=0)
                ax.grid(True, alpha=0.3)
            axes[0, col].plot(t, -log["p_D"], label="height")
            axes[0, col].plot(t, -log["ref_D"], "--", label="reference")
            axes[0, col].set_ylabel("height [m]")
            axes[0, col].set_title(f"{title} (seed {self.seeds()[0]}"
                                   + ("" if rs[v][0]["summary"]["success"] else
                                      f", {rs[v][0]['summary']['failure']}") + ")")
            axes[0, col].legend(fontsize=8, loc="upper left")
            axes[1, col].plot(t, dev, color="tab:purple", label="true position")
            axes[1, col].plot(t, np.hypot(log["ins_N"], log["ins_E"]), color="tab:gray", lw=0.8,
                              label="autopilot's estimate (the rows' error)")
            axes[1, col].set_ylabel("horizontal distance\nfrom the path [m]")
            axes[1, col].legend(fontsize=8, loc="upper left")
            axes[2, col].plot(t, np.degrees(log["act_elevon_L"]), label="elevon L")
            axes[2, col].plot(t, np.degrees(log["act_elevon_R"]), label="elevon R")
            axes[2, col].plot(t, np.degrees(log["act_tilt_L"]), lw=0.8, label="tilt L")
            axes[2, col].plot(t, np.degrees(log["act_tilt_R"]), lw=0.8, label="tilt R")
            for lim in (-63, 63):
                axes[2, col].axhline(lim, color="k", ls=":", lw=0.8)
            axes[2, col].set_ylim(-70, 70)
            axes[2, col].set_ylabel("elevon / tilt [deg]\n(limits +-63 dotted)")
            axes[2, col].set_xlabel("time [s]  (blue climb, orange descent, red elevon saturation)")
            axes[2, col].legend(fontsize=8, loc="lower left", ncol=4)
        fig.tight_layout()
        fig.savefig(out / "climb_descent.png", dpi=110)
        plt.close(fig)
        return ("climb_descent.png", "Climb and descent in a 4 m/s north wind (paper Fig. 12): height, distance "
                                     "from the vertical path, elevons; elevon saturation shaded red.")


# ---------------------------------------------------------------- 5 sharp turn
class SharpTurn(Experiment):
    name = "sharp_turn"
    title = "Sharp 'stop and go' turn, TRE vs E"
    paper_ref = "Sec. VI, Fig. 13"
    figures = ("sharp_turn.png",)
    description = ("Scenario sharp_turn in the paper_outdoor wind (6.7 m/s from the west): 120 m out at "
                   "cruise, stop, hover 1 s, back along a line 12.3 deg off the outbound one.")

    def seeds(self):
        return [1] if self.quick else [1, 2, 3]

    def flights(self):
        return [Flight("sharp_turn", v, "paper_outdoor", s) for v in ("tre", "e") for s in self.seeds()]

    def analyse(self, results, out, params):
        rs = {v: [results[Flight("sharp_turn", v, "paper_outdoor", s).key] for s in self.seeds()] for v in ("tre", "e")}
        n = len(self.seeds())
        ok = {v: sum(r["summary"]["success"] for r in rs[v]) for v in rs}
        sat = {v: _mean([r["summary"]["saturation_fraction"]["elevon"] for r in rs[v]]) for v in rs}
        rows = [
            claim_row(self.name, "TRE completes the turn", "yes", f"{ok['tre']}/{n} seeds", ok["tre"] == n,
                      "the TRE failed on some seeds.", ok["tre"] / n),
            claim_row(self.name, "E fails (elevon saturation)", "fails",
                      f"{n - ok['e']}/{n} seeds failed", ok["e"] == 0,
                      "the E-tailsitter completed the turn on some seeds.", (n - ok["e"]) / n),
            claim_row(self.name, "elevon saturation: E more than TRE", "E saturates",
                      f"E {100 * sat['e']:.1f} %, TRE {100 * sat['tre']:.1f} % of flight steps",
                      sat["e"] > sat["tre"], "the TRE saturates its elevons more than the E.", sat["e"]),
        ]
        plt = _mpl()
        fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
        for v, c in (("tre", "tab:blue"), ("e", "tab:red")):
            log = rs[v][0]["log"]
            fl = log["phase"] == PHASE_FLIGHT
            s = rs[v][0]["summary"]
            lab = f"{v.upper()} ({'completed' if s['success'] else s['failure']})"
            axes[0].plot(log["p_E"][fl], log["p_N"][fl], color=c, lw=1.2, label=lab)
            axes[1].plot(log["t"], np.degrees(log["pitch"]), color=c, lw=1, label=f"{v.upper()} pitch")
            sm = _sat_elevon(log) & fl
            axes[1].plot(log["t"][sm], np.degrees(log["pitch"][sm]), "x", color=c, ms=3,
                         label=f"{v.upper()} elevon saturated")
        ref = rs["tre"][0]["log"]
        axes[0].plot(ref["ref_E"], ref["ref_N"], "k--", lw=0.7, label="reference")
        axes[0].set_xlabel("east [m]")
        axes[0].set_ylabel("north [m]")
        axes[0].set_title("top view, 6.7 m/s west wind")
        axes[0].legend(fontsize=8)
        axes[0].grid(True, alpha=0.3)
        axes[1].set_xlabel("time [s]")
        axes[1].set_ylabel("pitch [deg]")
        axes[1].set_title("pitch (0 hover, -90 forward), elevon saturation marked")
        axes[1].legend(fontsize=8)
        axes[1].grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "sharp_turn.png", dpi=110)
        plt.close(fig)
        return rows, [("sharp_turn.png", "Stop-and-go turn with a 12.3 deg apex (paper Fig. 13), seed 1.")], \
            {"completed": ok, "elevon_saturation": sat, "seeds": self.seeds()}


# ---------------------------------------------------------------- 6 transition effectiveness
class Transition(Experiment):
    name = "transition"
    title = "Pitch control effectiveness during the transitions"
    paper_ref = "Sec. VI (text), Fig. 13"
    figures = ("transition.png",)
    description = (
        "The paper quotes these numbers from its stop-and-go flights (Fig. 13: the transition and sharp turn "
        "process of the TRE and the E), so the rows use the sharp_turn flights in paper_outdoor, TRE and E "
        "(the same flights as the sharp-turn experiment: hover -> forward, stop at the apex, forward again, "
        "stop). A transition is the in-flight window in which the true pitch crosses from above -20 deg to below "
        "-70 deg (hover -> forward) or back (one that reaches the other side less than 1 s before the flight fails "
        "is an attempt, not a completed transition). The pitch effectiveness of a pair is |dq_dot/du_L + dq_dot/du_R|, "
        "the pitch acceleration per rad of a symmetric deflection of both tilts (or both elevons), "
        "(rad/s^2)/rad, averaged over the window's 500 Hz control steps. 'plant' is identified by central "
        "differences of the force model at the instantaneous air-relative state and actuator state with the "
        "plant inertia; 'model' is the controller's own G (what the WLS allocator used). The share of a pair "
        "is sum_t |G_qL u_L + G_qR u_R| over the window divided by the same sum over both pairs (plant G, "
        "actuator state): the part of the pitch acceleration each pair carries. A cross-check row gives the "
        "same numbers from the transitions scenario (hover -> 250 m straight line at cruise -> stop -> hover, "
        "calm air).")

    SOURCE = ("sharp_turn", "paper_outdoor")   # the paper's flights
    CHECK = ("transitions", "calm")            # cross-check

    def seeds(self):
        return [1] if self.quick else [1, 2, 3]

    def flights(self):
        return [Flight(sc, v, w, s) for sc, w in (self.SOURCE, self.CHECK) for v in ("tre", "e")
                for s in self.seeds()]

    @staticmethod
    def collect(rs, direction, key):
        """Mean over the completed windows of `direction`; over the attempts when none completed.
        -> (mean, number of windows used, True when they are attempts only)."""
        ws = [t for r in rs for t in r["summary"]["transitions"] if t["direction"] == direction]
        done = [t for t in ws if t["completed"]]
        firsts = []  # attempts: only the first of each flight (later ones are the tumble of a crash)
        for r in rs:
            a = [t for t in r["summary"]["transitions"] if t["direction"] == direction]
            firsts += a[:1]
        use = done or firsts
        return _mean([t[key] for t in use]), len(use), bool(use) and not done

    def analyse(self, results, out, params):
        def flown(sc, w):
            return {v: [results[Flight(sc, v, w, s).key] for s in self.seeds()] for v in ("tre", "e")}
        rows, figs, data, _ = self._rows(flown(*self.SOURCE), out, params)
        check_rows, _, check_data, g = self._rows(flown(*self.CHECK), None, params)
        H, F = "hover_to_forward", "forward_to_hover"
        by = {r.metric: r for r in check_rows}

        def ours(metric):
            return by[metric].ours if metric in by else "-"

        def eff(v, d, key):  # "-" where no transition gave a value (as the other rows print it)
            x = g[(v, d, key)]
            return f"{x:.1f}" if x is not None and math.isfinite(x) else "-"
        rows.append(Row(self.name, "cross-check: the transitions scenario (calm, straight line)", "-",
                        f"TRE tilt h->f {eff('tre', H, 'plant_tilt_eff')}, f->h {eff('tre', F, 'plant_tilt_eff')}; "
                        f"E elevon h->f {eff('e', H, 'plant_elevon_eff')}, f->h {eff('e', F, 'plant_elevon_eff')}; "
                        f"f->h TRE tilt / E elevon {ours('forward to hover: TRE tilt more effective than E elevons')}; "
                        f"h->f tilt share {ours('hover -> forward: TRE relies predominantly on tilt')}; "
                        f"E f->h {ours('E completes forward -> hover')}", INFO))
        data["cross_check_transitions_calm"] = check_data
        return rows, figs, data

    def _rows(self, rs, out, params):
        H, F = "hover_to_forward", "forward_to_hover"
        val = {}
        for v in rs:
            for d in (H, F):
                for k in ("plant_tilt_eff", "plant_elevon_eff", "model_tilt_eff", "model_elevon_eff",
                          "tilt_share", "elevon_share", "airspeed_mean"):
                    val[(v, d, k)] = self.collect(rs[v], d, k)
        cnt = {(v, d): val[(v, d, "plant_tilt_eff")][1] for v in rs for d in (H, F)}
        cut = {(v, d): val[(v, d, "plant_tilt_eff")][2] for v in rs for d in (H, F)}
        g = {k: x[0] for k, x in val.items()}
        unit = "(rad/s^2)/rad"
        # Thrust (both rotors, over the weight) and airspeed in the windows used: the tilt's pitch
        # effectiveness is about l T / Iyy, the elevon's grows with the airspeed over the wing.
        cfgp = _values(params)
        weight = cfgp["mass.mass"] * GRAVITY
        thrust = {}
        for v in rs:
            for d in (H, F):
                ratios = []
                for r in rs[v]:
                    ws = [t for t in r["summary"]["transitions"] if t["direction"] == d]
                    ws = [t for t in ws if t["completed"]] or ws
                    log = r["log"]
                    for w in ws:
                        m = (log["t"] >= w["t_start_s"]) & (log["t"] <= w["t_end_s"])
                        if m.any():
                            ratios.append(float(np.mean(log["act_thrust_L"][m] + log["act_thrust_R"][m]) / weight))
                thrust[(v, d)] = _mean(ratios)

        def tilt_why(v, d, src):
            iyy = cfgp["mass.iyy"] if src == "plant" else cfgp["controller.model.iyy"]
            return (f"the tilt's pitch effectiveness scales as l T / Iyy: in our window the rotors give "
                    f"{thrust[(v, d)]:.2f} x the weight at {g[(v, d, 'airspeed_mean')]:.1f} m/s mean airspeed, "
                    f"and the {src} Iyy is {iyy:g} kg m^2 (the paper's hover value 126.6 is twice the flight "
                    f"controller's per-servo 63.6 at hover thrust with Iyy 0.0031).")

        def elev_why(v, d, src):
            return (f"the elevon's effectiveness grows with the airspeed over it; our window has "
                    f"{g[(v, d, 'airspeed_mean')]:.1f} m/s mean airspeed and "
                    + ("the model's elevons have about half the flight-test authority at low airspeed and "
                       "more in cruise (docs/model.md)." if src == "plant" else
                       "the controller's G follows the paper's airspeed schedule for the elevons."))
        rows = []
        for v in rs:
            n_ok = sum(r["summary"]["success"] for r in rs[v])
            bad = [f"{d.replace('_', ' ')} {'not completed' if cut[(v, d)] else 'not attempted'}"
                   for d in (H, F) if cnt[(v, d)] == 0 or cut[(v, d)]]
            if v == "tre":  # the paper: the TRE "completes a sharp stop and go ... with smooth transitions"
                rows.append(claim_row(self.name, "TRE completes both transitions", "yes",
                                      f"{n_ok}/{len(rs[v])} flights" + (f" ({'; '.join(bad)})" if bad else ""),
                                      not bad and n_ok == len(rs[v]), "the TRE failed a transition."))
                continue
            # The E: the paper's transition numbers come from its stop-and-go flight (Fig. 13: "transition
            # and sharp turn process for the TRE-tailsitter and the E-tailsitter"), which the E "fails due
            # to elevon saturation". It flew the hover -> forward transition of that flight; whether its
            # forward -> hover transition completed before the failure the paper does not say.
            h_done = cnt[("e", H)] > 0 and not cut[("e", H)]
            rows.append(claim_row(self.name, "E completes hover -> forward", "yes (its stop-and-go flight)",
                                  "completed" if h_done else
                                  ("not completed" if cnt[("e", H)] else "not attempted"),
                                  h_done, "the model's E-tailsitter does not complete the transition to "
                                          "forward flight."))
            f_sat = _mean([t["saturation_elevon"] for r in rs[v] for t in r["summary"]["transitions"]
                           if t["direction"] == F])
            # Per E flight: did its first forward -> hover window complete, the highest pitch inside it,
            # and how did the flight end.
            done_f, tried_f, later_f, crashed_tried = 0, 0, 0, 0
            peak, peak_tried = [], []
            for r in rs[v]:
                ws = [t for t in r["summary"]["transitions"] if t["direction"] == F]
                if not ws:
                    continue
                log = r["log"]
                m = (log["t"] >= ws[0]["t_start_s"]) & (log["t"] <= ws[0]["t_end_s"])
                pk = [float(np.degrees(log["pitch"][m].max()))] if m.any() else []
                peak += pk
                if ws[0]["completed"]:
                    done_f += 1
                else:
                    tried_f += 1
                    later_f += any(t["completed"] for t in ws[1:])
                    peak_tried += pk
                    crashed_tried += r["summary"]["failure"].startswith("crash")
            n_e = len(rs[v])
            f_txt = ("not attempted" if cnt[("e", F)] == 0 else
                     f"completed on {done_f}/{n_e} seeds" if done_f else
                     f"not completed (first attempt, {tried_f}/{n_e} seeds), elevons on the limit {100 * f_sat:.0f} % "
                     f"of the attempt, pitch up to {_mean(peak):.0f} deg")
            endings = []
            if crashed_tried:
                endings.append(f"{crashed_tried} {'hits' if crashed_tried == 1 else 'hit'} the ground")
            if tried_f - crashed_tried:
                k = tried_f - crashed_tried
                endings.append(f"{k} {'flies' if k == 1 else 'fly'} on without holding the stop")
            failed_stop = (f"holds its elevons on the limit in the stop but pitches up only to "
                           f"{_mean(peak_tried):.0f} deg (mean over those seeds), then loses control ("
                           + ", ".join(endings)
                           + (f"; {later_f} of them {'completes' if later_f == 1 else 'complete'} a later "
                              "forward -> hover transition after losing control" if later_f else "") + ")"
                           if tried_f else "")
            f_why = ("the paper does not say whether the E-tailsitter's forward -> hover transition completed: "
                     "it quotes the E's effectiveness in that transition from its stop-and-go flight, which "
                     "the E fails due to elevon saturation. "
                     + (f"The model's E-tailsitter {failed_stop} (its forward -> hover rows come from that "
                        "attempt)" if tried_f and not done_f else
                        f"The model's E-tailsitter completes it on {done_f} of {n_e} seeds"
                        + (f" and on the other {tried_f} {failed_stop}" if tried_f else "")
                        + f", and {n_e - n_ok} of its {n_e} stop-and-go flights fail")
                     + ": that is the paper's outcome if the paper's E failed in the stop, and differs from it "
                     "if it failed later.")
            rows.append(Row(self.name, "E completes forward -> hover",
                            "not stated (fails the stop and go with elevon saturation)", f_txt,
                            UNDETERMINED, f_why, None, done_f / n_e if n_e else 0.0))
        for src in ("plant", "model"):
            tag = "" if src == "plant" else " [controller model]"
            for (v, d, act, pk) in (("tre", H, "tilt", "h2f_tilt_TRE"), ("e", H, "elevon", "h2f_elevon_E"),
                                    ("tre", F, "tilt", "f2h_tilt_TRE"), ("tre", F, "elevon", "f2h_elevon_TRE"),
                                    ("e", F, "elevon", "f2h_elevon_E")):
                x = g[(v, d, f"{src}_{act}_eff")]
                if not math.isfinite(x):
                    continue
                why = (tilt_why if act == "tilt" else elev_why)(v, d, src)
                cut_tag = " (attempt, not completed)" if cut[(v, d)] else ""
                rows.append(number_row(self.name, f"{v.upper()} {act} pitch effectiveness, "
                                                  f"{d.replace('_', ' ')}{tag}{cut_tag}", PAPER[pk], x, unit, why,
                                       "{:.1f}"))
        for d in (H, F):
            a, b = g[("tre", d, "plant_tilt_eff")], g[("e", d, "plant_elevon_eff")]
            if math.isfinite(a) and math.isfinite(b):
                pa = PAPER["h2f_tilt_TRE"] / PAPER["h2f_elevon_E"] if d == H else PAPER["f2h_tilt_TRE"] / PAPER["f2h_elevon_E"]
                rows.append(claim_row(self.name, f"{d.replace('_', ' ')}: TRE tilt more effective than E elevons",
                                      f"ratio {pa:.1f}", f"ratio {a / b:.1f}", a > b,
                                      f"the E's elevons are more effective than the TRE's tilt here: the E's window is "
                                      f"flown at {g[('e', d, 'airspeed_mean')]:.1f} m/s (strong elevons), the TRE's "
                                      f"tilt works with {thrust[('tre', d)]:.2f} x the weight of thrust."))
        s = g[("tre", H, "tilt_share")]
        if math.isfinite(s):
            rows.append(claim_row(self.name, "hover -> forward: TRE relies predominantly on tilt",
                                  "tilt predominant", f"tilt carries {100 * s:.0f} % of the pitch acceleration",
                                  s > 0.5,
                                  f"the allocator puts most of the pitch moment on the elevons: the window is flown "
                                  f"at {g[('tre', H, 'airspeed_mean')]:.1f} m/s mean airspeed (the guidance's "
                                  "acceleration reference is limited to guidance.max_accel_h, so the aircraft gains "
                                  "airspeed while it pitches down) and the pitch schedule shifts the weights to the "
                                  "elevons as the pitch falls.", s))
        a, b = g[("tre", F, "plant_tilt_eff")], g[("tre", F, "plant_elevon_eff")]
        if math.isfinite(a) and math.isfinite(b):
            rows.append(claim_row(self.name, "forward -> hover: TRE tilt more effective than its elevons",
                                  "98.6 > 37.9", f"{a:.1f} vs {b:.1f}", a > b,
                                  f"our back-transition starts from {g[('tre', F, 'airspeed_mean')]:.1f} m/s mean "
                                  f"airspeed with {thrust[('tre', F)]:.2f} x the weight of thrust (low thrust: little "
                                  "tilt moment, fast flow: strong elevons); the paper does not give the flight "
                                  "condition of its back-transition."))
        figs = [self._plot(rs, g, out)] if out is not None else []
        data = {f"{v}/{d}/{k}": x for (v, d, k), x in g.items()}
        data.update({f"{v}/{d}/thrust_over_weight": x for (v, d), x in thrust.items()})
        data["transitions"] = {v: [r["summary"]["transitions"] for r in rs[v]] for v in rs}
        return rows, figs, data, g

    def _plot(self, rs, g, out):
        plt = _mpl()
        fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
        labels = ["TRE tilt\nh->f", "E elevon\nh->f", "TRE tilt\nf->h", "TRE elevon\nf->h", "E elevon\nf->h"]
        keys = [("tre", "hover_to_forward", "tilt", "h2f_tilt_TRE"), ("e", "hover_to_forward", "elevon", "h2f_elevon_E"),
                ("tre", "forward_to_hover", "tilt", "f2h_tilt_TRE"), ("tre", "forward_to_hover", "elevon", "f2h_elevon_TRE"),
                ("e", "forward_to_hover", "elevon", "f2h_elevon_E")]
        x = np.arange(len(keys))
        axes[0].bar(x - 0.27, [PAPER[k[3]] for k in keys], 0.27, label="paper", color="0.6")
        axes[0].bar(x, [g[(k[0], k[1], f"plant_{k[2]}_eff")] for k in keys], 0.27, label="ours: plant", color="tab:blue")
        axes[0].bar(x + 0.27, [g[(k[0], k[1], f"model_{k[2]}_eff")] for k in keys], 0.27, label="ours: controller model",
                    color="tab:orange")
        axes[0].set_xticks(x, labels, fontsize=8)
        axes[0].set_ylabel("pitch effectiveness [(rad/s^2)/rad]")
        axes[0].set_title("pair pitch effectiveness in the transitions")
        axes[0].legend(fontsize=8)
        axes[0].grid(True, axis="y", alpha=0.3)
        for ax, v in ((axes[1], "tre"), (axes[2], "e")):
            log = rs[v][0]["log"]
            t = log["t"]
            pitch = np.degrees(log["pitch"])
            for a, b in _spans((log["phase"] == PHASE_FLIGHT) & (pitch < -20) & (pitch > -70), t):
                ax.axvspan(a, b, color="#ffcc80", alpha=0.6, lw=0)
            ax.plot(t, pitch, "k", lw=1, label="pitch [deg]")
            ax.plot(t, np.degrees(0.5 * (log["act_tilt_L"] + log["act_tilt_R"])), label="mean tilt [deg]")
            ax.plot(t, np.degrees(0.5 * (log["act_elevon_L"] + log["act_elevon_R"])), label="mean elevon [deg]")
            s = rs[v][0]["summary"]
            ax.set_title(f"{v.upper()} transitions (orange){'' if s['success'] else ', ' + s['failure']}")
            ax.set_xlabel("time [s]")
            ax.set_ylabel("[deg]")
            ax.legend(fontsize=8, loc="lower right")
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "transition.png", dpi=110)
        plt.close(fig)
        return ("transition.png", "Left: paper vs ours (plant and controller model). Middle/right: pitch and the "
                                  "symmetric tilt / elevon deflections with the transition windows in orange.")


# ---------------------------------------------------------------- 7 roll authority
class Roll(Experiment):
    name = "roll"
    title = "Roll authority in forward flight, TRE vs TR"
    paper_ref = "Sec. II-B and Conclusion (claim, no number)"
    figures = ("roll.png",)
    description = ("Scenario roll_zigzag: a 150 m run-in at 16 m/s and four zig-zag legs (bank reversals at "
                   "each waypoint) at 15 m, TRE vs TR (tilt only), in calm air (in the paper_outdoor gusts both variants miss the last zig-zag waypoint, which says nothing about roll). Roll = the ZXY "
                   "roll angle, which in forward flight is the bank about the flight direction; error "
                   "|roll - roll_ref| over the in-flight steps with pitch below -70 deg; saturation = fraction "
                   "of those steps with a tilt / elevon command on its limit.")

    WIND = "calm"

    def seeds(self):
        return [1] if self.quick else [1, 2, 3]

    def flights(self):
        return [Flight("roll_zigzag", v, self.WIND, s) for v in ("tre", "tr") for s in self.seeds()]

    def analyse(self, results, out, params):
        rs = {v: [results[Flight("roll_zigzag", v, self.WIND, s).key] for s in self.seeds()] for v in ("tre", "tr")}
        n = len(self.seeds())
        ff = {v: {k: _mean([r["summary"]["forward_flight"][k] for r in rs[v]])
                  for k in ("roll_error_mean_deg", "roll_error_max_deg", "saturation_tilt", "saturation_elevon")}
              for v in rs}
        ok = {v: sum(r["summary"]["success"] for r in rs[v]) for v in rs}
        sat = {v: ff[v]["saturation_tilt"] + (ff[v]["saturation_elevon"] if v == "tre" else 0.0) for v in rs}
        # No forward flight (e.g. a --params file whose plant never reaches cruise): no error to compare.
        den = ff["tre"]["roll_error_mean_deg"]
        ratio = ff["tr"]["roll_error_mean_deg"] / den if den > 0 else float("nan")
        why = ("in this model tilt alone banks the aircraft nearly as well as tilt + elevons: the TR reaches its "
               "tilt limit more often (next row) but its error stays close to the TRE's. The wing in the swept-back "
               "slipstream cancels only part of the tilted thrust's roll moment (the windtunnel roll rows), which "
               "leaves tilt more roll authority than the paper's TR has.")
        rows = [
            claim_row(self.name, "roll tracking error in forward flight: TR worse than TRE",
                      "TR lacks roll authority",
                      f"mean TRE {ff['tre']['roll_error_mean_deg']:.2f} deg, TR {ff['tr']['roll_error_mean_deg']:.2f} deg "
                      f"(x{ratio:.2f}); max {ff['tre']['roll_error_max_deg']:.1f} / {ff['tr']['roll_error_max_deg']:.1f} deg",
                      ratio > 1.25, why + " A TR error within 25 % of the TRE's is not counted as worse.", ratio),
            claim_row(self.name, "roll-actuator saturation in forward flight: TR more than TRE",
                      "TR saturates", f"TR tilt {100 * sat['tr']:.2f} %, TRE tilt+elevon {100 * sat['tre']:.2f} %",
                      sat["tr"] > sat["tre"], "the TRE saturates as often as the TR.", sat["tr"]),
            claim_row(self.name, "TR completes the zig-zag", "- (not flown in the paper)", f"{ok['tr']}/{n} seeds",
                      True, "", ok["tr"] / n),
            claim_row(self.name, "TRE completes the zig-zag", "yes (implied)", f"{ok['tre']}/{n} seeds",
                      ok["tre"] == n, "the TRE failed on some seeds.", ok["tre"] / n),
        ]
        rows[2].verdict = INFO
        plt = _mpl()
        fig, axes = plt.subplots(3, 1, figsize=(12, 8.5), sharex=True)
        for v, c in (("tre", "tab:blue"), ("tr", "tab:red")):
            log = rs[v][0]["log"]
            t = log["t"]
            fwd = (log["phase"] == PHASE_FLIGHT) & (log["pitch"] < np.radians(-70))
            roll = np.where(fwd, np.degrees(log["roll"]), np.nan)
            axes[0].plot(t, roll, color=c, lw=1, label=f"{v.upper()} bank")
            axes[0].plot(t, np.where(fwd, np.degrees(log["ref_roll"]), np.nan), "--", color=c, lw=0.8,
                         label=f"{v.upper()} reference")
            axes[1].plot(t, np.where(fwd, np.degrees(np.abs(log["roll"] - log["ref_roll"])), np.nan), color=c, lw=1,
                         label=v.upper())
            axes[2].plot(t, np.degrees(log["act_tilt_L"] - log["act_tilt_R"]), color=c, lw=1,
                         label=f"{v.upper()} tilt L - R")
            if v == "tre":
                axes[2].plot(t, np.degrees(log["act_elevon_L"] - log["act_elevon_R"]), color="tab:green", lw=1,
                             label="TRE elevon L - R")
            ax_sat = _sat_tilt(log) | (_sat_elevon(log) if v == "tre" else False)
            for a, b in _spans(ax_sat & fwd, t):
                axes[1].axvspan(a, b, color=c, alpha=0.2, lw=0)
        axes[0].set_ylabel("bank (ZXY roll) [deg]")
        axes[0].set_title("forward-flight zig-zag, seed 1 (forward flight only)")
        axes[1].set_ylabel("|bank error| [deg]")
        axes[1].set_title("bank error; shaded: roll actuator saturated (blue TRE, red TR)")
        axes[2].set_ylabel("differential [deg]")
        axes[2].set_xlabel("time [s]")
        for ax in axes:
            ax.legend(fontsize=8, loc="upper right", ncol=2)
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "roll.png", dpi=110)
        plt.close(fig)
        return rows, [("roll.png", "Bank tracking in the forward-flight zig-zag, TRE vs TR.")], \
            {"forward_flight": ff, "completed": ok, "seeds": self.seeds()}


EXPERIMENTS = {c.name: c for c in (WindTunnel, Pivot, Mission, ClimbDescent, SharpTurn, Transition, Roll)}


# ================================================================ the command
REPORT_FILES = ("report.md", "metrics.json")  # with the experiments' figures, what run() writes
MAX_JOBS = 256  # worker processes (as tune --threads)


def _run_flights(flights, params, jobs, log, summary_only=()):
    """Runs every distinct flight; results by key. Order of completion does not matter. The
    flights in summary_only are flown without a log (their result's log is {})."""
    todo = list(dict.fromkeys(flights))
    bare = set(summary_only)
    results = {}
    t0 = time.monotonic()
    if not todo:
        return results

    def done(i, f, r):
        s = r["summary"]
        results[f.key] = r
        log(f"  [{i}/{len(todo)}] {f.scenario:<14} {f.variant.upper():<3} {f.wind:<13} seed {f.seed:<3} "
            f"{'ok    ' if s['success'] else 'FAILED'} {s['duration_s']:6.1f} s sim  "
            f"({time.monotonic() - t0:5.1f} s elapsed)")

    if jobs <= 1:
        for i, f in enumerate(todo, 1):
            done(i, f, _fly(params, f, f not in bare))
    else:
        import multiprocessing as mp
        from concurrent.futures import as_completed
        import signal
        import threading
        workers = min(jobs, len(todo))
        ex = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"))
        try:
            # The submits that start the workers (one each) run with Ctrl-C ignored, which the
            # workers inherit and python keeps: a Ctrl-C to the terminal's process group is the
            # parent's alone, which drops the queued flights and exits, instead of every worker
            # printing its own KeyboardInterrupt traceback. A Ctrl-C in that window (a fork and
            # exec per worker) is not taken.
            on_main = threading.current_thread() is threading.main_thread()
            handler = signal.signal(signal.SIGINT, signal.SIG_IGN) if on_main else None
            try:
                futs = {ex.submit(_fly, params, f, f not in bare): f for f in todo[:workers]}
            finally:
                if on_main:
                    signal.signal(signal.SIGINT, handler)
            futs.update({ex.submit(_fly, params, f, f not in bare): f for f in todo[workers:]})
            for i, fut in enumerate(as_completed(futs), 1):
                done(i, futs[fut], fut.result())
        finally:
            # On an error or a signal the queued flights are dropped, not flown first.
            ex.shutdown(wait=True, cancel_futures=True)
    return results


def _fmt_table(rows):
    lines = ["| experiment | metric | paper | ours | verdict |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r.experiment} | {r.metric} | {r.paper} | {r.ours} | {r.verdict} |")
    return "\n".join(lines)


def run(names, out, quick=False, params=None, jobs=1, log=print):
    """Runs the experiments `names` and writes report.md, metrics.json and the PNGs into `out` (a Path)."""
    t_start = time.monotonic()
    exps = [EXPERIMENTS[n](quick) for n in names]
    flights = [f for e in exps for f in e.flights()]
    # Processes that fly (this one when jobs is 1): at most one per distinct flight.
    workers = min(max(jobs, 1), len(set(flights)))
    log(f"reproduce: {len(exps)} experiment(s), {len(set(flights))} flight(s), "
        f"{'quick' if quick else 'full'} mode, {workers} worker(s)"
        + (f" (--jobs {jobs})" if workers != jobs else ""))
    # A flight needs its log if any experiment analyses more than its summary.
    logged = {f for e in exps for f in e.flights() if f not in set(e.summary_only())}
    bare = {f for e in exps for f in e.summary_only()} - logged
    results = _run_flights(flights, str(params) if params else None, jobs, log, bare)
    all_rows, sections, metrics = [], [], {}
    for e in exps:
        t0 = time.monotonic()
        rows, figs, data = e.analyse(results, out, str(params) if params else None)
        log(f"  analysed {e.name}: {sum(r.verdict == AGREES for r in rows)}/{len(rows)} rows agree")
        all_rows += rows
        sections.append((e, rows, figs))
        metrics[e.name] = {"title": e.title, "paper_ref": e.paper_ref, "description": e.description,
                           "rows": [r.__dict__ for r in rows], "figures": [f for f, _ in figs],
                           "data": data, "analysis_time_s": time.monotonic() - t0}
    counts = {v: sum(r.verdict == v for r in all_rows) for v in VERDICTS}
    meta = {"quick": quick, "experiments": names, "flights": len(set(flights)), "jobs": jobs, "workers": workers,
            "params": str(params) if params else None, "factor_band": FACTOR_BAND, "verdict_counts": counts,
            "wall_time_s": time.monotonic() - t_start}
    (out / "metrics.json").write_text(json.dumps(_finite({"meta": meta, "experiments": metrics}), indent=2,
                                                 default=_json, allow_nan=False))
    (out / "report.md").write_text(_report(sections, all_rows, meta))
    return all_rows, meta


def _finite(x):
    """The same structure with NaN / inf (floats or numpy) replaced by None: metrics.json is strict JSON."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, np.ndarray):
        return _finite(x.tolist())
    if isinstance(x, (float, np.floating)) and not math.isfinite(float(x)):
        return None
    return x


def _json(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x)}")


def _report(sections, rows, meta):
    c = meta["verdict_counts"]
    out = ["# tiltsitter reproduce: the paper's experiments, side by side", "",
           f"Mode: {'quick' if meta['quick'] else 'full'}; {meta['flights']} flights. "
           f"Verdicts are computed from the numbers: a claim row agrees when the "
           f"paper's qualitative statement holds in our runs; a number row agrees when ours is within a factor "
           f"of {meta['factor_band']:g} of the paper's ('qualitative only' outside it). "
           f"A claim row is 'undetermined' when its truth hangs on a condition the paper does not report "
           f"(the row gives each case). "
           f"Totals: {c[AGREES]} agree, {c[QUALITATIVE]} qualitative only, {c[DIFFERS]} differ, "
           f"{c[UNDETERMINED]} undetermined, {c[INFO]} info.",
           "", "## Summary table", "", _fmt_table(rows), ""]
    mism = [r for r in rows if r.verdict in (QUALITATIVE, DIFFERS, UNDETERMINED)]
    if mism:
        out += ["## Rows that do not agree, and why", ""]
        for r in mism:
            out.append(f"- **{r.experiment} / {r.metric}** ({r.verdict}): paper {r.paper}, ours {r.ours}; {r.note}")
        out.append("")
    for e, rs, figs in sections:
        out += [f"## {e.title} ({e.paper_ref})", "", e.description, "", _fmt_table(rs), ""]
        for f, cap in figs:
            out += [f"![{cap}]({f})", "", f"*{cap}*", ""]
    return "\n".join(out)


def add_parser(sub):
    """Registers `tiltsitter reproduce` on the CLI's subparsers."""
    from .cli import Once
    r = sub.add_parser("reproduce", help="run the paper's experiments and write a report with paper vs ours")
    r.add_argument("experiments", nargs="*", metavar="EXPERIMENT",
                   help=f"experiments to run (default: all): {', '.join(EXPERIMENTS)}")
    r.add_argument("--out", action=Once, default="runs/reproduce", help="output directory")
    r.add_argument("--quick", action="store_true", help="fewer seeds (under 5 minutes on 2 cores)")
    r.add_argument("--jobs", action=Once, default=None,
                   help="worker processes for the flights (default 2, 1 on one core; results do not depend on it)")
    r.add_argument("--params", action=Once, help="TOML file overriding the embedded parameters")
    r.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args):
    from .cli import UserError, _OutputDir
    names = args.experiments or list(EXPERIMENTS)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise UserError(f"unknown experiment(s) {', '.join(map(repr, unknown))} (choices: {', '.join(EXPERIMENTS)})")
    names = list(dict.fromkeys(names))
    if args.jobs is None:
        args.jobs = min(2, os.cpu_count() or 1)
    else:
        from .cli import INT_RULE, decimal_int
        jobs = decimal_int(args.jobs)
        if jobs is None:
            raise UserError(f"--jobs = {args.jobs!r}: {INT_RULE}")
        if not 1 <= jobs <= MAX_JOBS:
            raise UserError(f"--jobs = {args.jobs}: must be in [1, {MAX_JOBS}] (worker processes)")
        args.jobs = jobs
    if args.params is not None:
        from .cli import not_a_file
        why = not_a_file(args.params)
        if why:
            raise UserError(f"--params = {args.params!r}: {why}")
    if args.params is not None:  # fail before any flight or output on a bad file
        from . import ConfigError, load_config
        try:
            load_config(args.params)
        except ConfigError as e:
            raise UserError(str(e))
    files = REPORT_FILES + tuple(f for n in names for f in EXPERIMENTS[n].figures)
    with _OutputDir(args.out, files) as out:  # a name taken by a directory: refused before the flights
        rows, meta = run(names, out, args.quick, args.params, args.jobs, log=lambda s: print(s, flush=True))
    c = meta["verdict_counts"]
    print(f"{len(rows)} rows: {c[AGREES]} agree, {c[QUALITATIVE]} qualitative only, {c[DIFFERS]} differ, "
          f"{c[UNDETERMINED]} undetermined, {c[INFO]} info ({meta['wall_time_s']:.0f} s)")
    print(f"report: {args.out}/report.md, metrics: {args.out}/metrics.json")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from .cli import main
    sys.exit(main(["reproduce"] + sys.argv[1:]))

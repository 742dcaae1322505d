"""`tiltsitter reproduce`: structure of the report, computed verdicts, qualitative outcomes."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tiltsitter import reproduce as rp

QUICK = ("pivot", "climb_descent", "sharp_turn", "transition")


def run(*args):
    return subprocess.run([sys.executable, "-m", "tiltsitter", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "quick"
    r = run("reproduce", *QUICK, "--quick", "--jobs", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out, r.stdout, json.loads((out / "metrics.json").read_text())


def rows_of(metrics, exp):
    return {r["metric"]: r for r in metrics["experiments"][exp]["rows"]}


def test_report_structure(quick):
    out, stdout, m = quick
    assert "reproduce:" in stdout and "[1/" in stdout  # progress
    assert set(m["experiments"]) == set(QUICK)
    assert m["meta"]["quick"] is True and m["meta"]["factor_band"] == rp.FACTOR_BAND
    report = (out / "report.md").read_text()
    assert "| experiment | metric | paper | ours | verdict |" in report
    n_rows = sum(len(e["rows"]) for e in m["experiments"].values())
    assert sum(m["meta"]["verdict_counts"].values()) == n_rows
    for exp in m["experiments"].values():
        for f in exp["figures"]:
            assert (out / f).stat().st_size > 20000, f
            assert f"]({f})" in report  # embedded
        for r in exp["rows"]:
            assert r["verdict"] in rp.VERDICTS
            assert f"| {r['metric']} | {r['paper']} | {r['ours']} | {r['verdict']} |" in report
            if r["verdict"] in (rp.QUALITATIVE, rp.DIFFERS, rp.UNDETERMINED):
                assert r["note"] and r["note"] in report  # a sentence on each mismatch


def test_number_verdicts_follow_the_numbers(quick):
    _, _, m = quick
    n = 0
    for exp in m["experiments"].values():
        for r in exp["rows"]:
            if r["paper_value"] is not None and r["ours_value"] is not None:
                expect = rp.AGREES if rp.within_band(r["ours_value"], r["paper_value"]) else rp.QUALITATIVE
                assert r["verdict"] == expect, r
                n += 1
    assert n >= 4


def test_verdict_rules():
    assert rp.within_band(0.5, 1.0) and rp.within_band(2.0, 1.0) and not rp.within_band(2.01, 1.0)
    assert not rp.within_band(-1.0, 1.0) and not rp.within_band(0.0, 1.0)
    assert rp.number_row("x", "m", 1.0, 1.5, "m").verdict == rp.AGREES
    far = rp.number_row("x", "m", 1.0, 3.0, "m", "because")
    assert far.verdict == rp.QUALITATIVE and "3.00 x" in far.note and "because" in far.note
    # No measured value (NaN, e.g. no flight reached the phase): undetermined, not "qualitative only".
    none = rp.number_row("x", "m", 1.0, float("nan"), "m", "a reason why a measured value differs")
    assert none.verdict == rp.UNDETERMINED and none.ours == "none" and "no value was measured" in none.note
    assert "differs" not in none.note  # the mismatch explanation does not apply to a missing value
    assert rp.claim_row("x", "m", "a", "b", True, "why").verdict == rp.AGREES
    bad = rp.claim_row("x", "m", "a", "b", False, "why")
    assert bad.verdict == rp.DIFFERS and bad.note == "why"


@pytest.mark.parametrize("belly, back, verdict", [
    (0.9, 0.1, rp.AGREES),          # the headline flight saturates downward
    (0.1, 0.9, rp.UNDETERMINED),    # only the other face does: hangs on the unreported heading
    (0.1, 0.2, rp.DIFFERS),         # neither face gives the paper's direction
    (None, None, rp.DIFFERS),       # no saturation at all
])
def test_descent_saturation_direction_verdict(belly, back, verdict):
    faces = {f: {"e_descent_saturation_downward_share": v} for f, v in (("belly", belly), ("back", back))}
    row = rp.ClimbDescent(quick=True)._direction_row(faces, "why")
    assert row.verdict == verdict
    assert bool(row.note) == (verdict != rp.AGREES)


def test_climb_descent_qualitative(quick):
    _, _, m = quick
    d = m["experiments"]["climb_descent"]["data"]
    assert d["error_m"]["tre"]["descent"] < d["error_m"]["e"]["descent"]  # TRE wins the descent
    assert d["error_m_true_position"]["tre"]["descent"] < d["error_m_true_position"]["e"]["descent"]
    assert d["descent_elevon_saturation"]["e"] > 0.0                    # E saturates its elevons
    assert d["descent_elevon_saturation"]["tre"] == 0.0                  # TRE does not
    rows = rows_of(m, "climb_descent")
    assert rows["descent: TRE tracks better than E"]["verdict"] == rp.AGREES
    # The wing has no camber: the E's descent saturation changes direction with the face of the wing
    # the wind meets (upward with the belly into it, downward with the back), and the wind along the
    # span does not saturate it; the TRE does not saturate an elevon with any face.
    f = d["by_face"]
    assert f["belly"]["e_descent_saturation_downward_share"] < 0.5
    assert f["back"]["e_descent_saturation_downward_share"] > 0.5
    assert f["span"]["e_descent_saturation"] < f["belly"]["e_descent_saturation"]
    assert all(v["tre_descent_saturation"] == 0.0 for v in f.values())


def test_vertical_leg_errors_are_the_logs_distances_of_the_true_and_the_estimated_position():
    # The summary's climb / descent errors, recomputed from a log of every control step: the
    # horizontal distance from the leg's vertical line (x = y = 0 here) of the true position
    # (climb_mean, descent_mean) and of the autopilot's estimate (the *_est keys, which the report's
    # paper rows use: a flight test's log has no other position). The two must differ: the estimate
    # carries the GPS's error.
    import math
    import tomllib
    from tiltsitter import load_config
    from tiltsitter._core import run_flight
    cfg = load_config(None, "north_4")
    values = tomllib.loads(cfg.to_toml())
    dt = values["sim"]["physics_dt"]
    every = round(1.0 / (values["controller"]["indi"]["rate"] * dt))
    res = run_flight(cfg, "climb_descent", 1, log_rate=1.0 / dt)
    log = {k: np.asarray(v) for k, v in res["log"].items()}
    pe = res["summary"]["position_error_m"]
    control = (np.arange(len(log["t"])) % every == 0) & (log["phase"] == rp.PHASE_FLIGHT)
    for leg, key in ((1, "climb"), (3, "descent")):
        m = control & (log["leg"] == leg)
        assert m.sum() > 1000
        true = math.fsum(np.hypot(log["p_N"][m], log["p_E"][m])) / m.sum()
        est = math.fsum(np.hypot(log["ins_N"][m], log["ins_E"][m])) / m.sum()
        assert pe[f"{key}_mean"] == pytest.approx(true, rel=1e-12)
        assert pe[f"{key}_mean_est"] == pytest.approx(est, rel=1e-12)
        assert abs(est - true) > 0.01


def test_hover_elevon_effectiveness_is_the_models(tmp_path):
    # The E row's note quotes the force model's hover elevon effectiveness against the flight test's;
    # it is computed from the parameters in use, not written in: doubling the flap efficiency of the
    # default (0.5) about doubles it (thin-airfoil flap lift, linear at small deflection).
    base, target = rp._hover_elevon_effectiveness(None)
    assert target == pytest.approx(13.1)
    assert 0.3 * target < base < 0.7 * target  # the model's known shortfall in hover (docs/model.md)
    p = tmp_path / "flap.toml"
    p.write_text("[aero]\nflap_efficiency = 1.0\n")
    doubled, _ = rp._hover_elevon_effectiveness(str(p))
    assert doubled == pytest.approx(2 * base, rel=0.05)


def test_transition_rows_say_what_the_paper_says(quick):
    _, _, m = quick
    rows = rows_of(m, "transition")
    assert rows["TRE completes both transitions"]["verdict"] == rp.AGREES
    assert rows["E completes hover -> forward"]["verdict"] == rp.AGREES
    # the paper quotes the E's back-transition from the stop-and-go flight it fails: whether that
    # transition completed it does not say, so the row cannot agree or differ
    back = rows["E completes forward -> hover"]
    assert back["verdict"] == rp.UNDETERMINED and "does not say" in back["note"]
    assert "E completes both transitions" not in rows


def test_sharp_turn_qualitative(quick):
    _, _, m = quick
    d = m["experiments"]["sharp_turn"]["data"]
    n = len(d["seeds"])
    assert d["completed"]["tre"] == n and d["completed"]["e"] == 0
    assert d["elevon_saturation"]["e"] > d["elevon_saturation"]["tre"]


def test_pivot_qualitative(quick):
    _, _, m = quick
    d = m["experiments"]["pivot"]["data"]
    assert all(p["success"] for p in d["tre_wind_along_span"])
    assert all(p["success"] for p in d["tre_into_wind"])
    # success is judged on the aircraft's own estimate (as the paper's logs): the true pitch at the
    # hand-over stays within the estimate's error (a few tenths of a degree) of the 5.4 deg bound
    for p in d["tre_wind_along_span"] + d["tre_into_wind"]:
        assert abs(p["true_pitch_at_handover_deg"]) < 5.4 + 1.0, p
    # the fan test: the TRE pitches up facing the jet, the E-tailsitter tips over on most seeds
    assert all(p["pitched_up"] for p in d["tre_fan_jet"])
    assert sum(p["tipped_over"] for p in d["e_into_fan_jet"]) * 2 > len(d["e_into_fan_jet"])
    # the boundary layer: on every seed the pivot near the ground meets less wind than in the fan
    # jet of the same mean, turbulence and gusts (the log law gives 23 % of the mean at 0.16 m)
    bl = [p["mean_wind_at_vehicle_in_pivot_mps"] for p in d["tre_into_wind"]]
    jet = [p["mean_wind_at_vehicle_in_pivot_mps"] for p in d["tre_fan_jet"]]
    assert all(a < b for a, b in zip(bl, jet))
    assert np.median(bl) < 0.5 * np.median(jet)


def test_same_result_in_process_and_serial(quick, tmp_path):
    """The pool cannot change the numbers: a serial in-process run gives the same rows."""
    _, _, m = quick
    rows, _ = rp.run(["sharp_turn"], tmp_path, quick=True, jobs=1, log=lambda s: None)
    assert [r.__dict__ for r in rows] == m["experiments"]["sharp_turn"]["rows"]


def test_report_and_figures_are_the_same_for_any_jobs(tmp_path):
    """report.md and the PNGs byte for byte, metrics.json but for its times and worker counts."""
    outs = {}
    for jobs in (1, 2, 3):
        outs[jobs] = tmp_path / f"jobs{jobs}"
        outs[jobs].mkdir()
        rp.run(["roll"], outs[jobs], quick=True, jobs=jobs, log=lambda s: None)
    files = sorted(p.name for p in outs[1].iterdir())
    assert "report.md" in files and any(f.endswith(".png") for f in files)
    assert "wall time" not in (outs[1] / "report.md").read_text()  # a time differs from run to run
    metrics = {}
    for jobs, out in outs.items():
        assert sorted(p.name for p in out.iterdir()) == files
        for f in files:
            if f != "metrics.json":
                assert (out / f).read_bytes() == (outs[1] / f).read_bytes(), (jobs, f)
        m = json.loads((out / "metrics.json").read_text())
        n = m["meta"]["flights"]
        assert n >= 2 and m["meta"]["jobs"] == jobs and m["meta"]["workers"] == min(jobs, n)
        for k in ("jobs", "workers", "wall_time_s"):
            m["meta"].pop(k)
        for e in m["experiments"].values():
            assert e.pop("analysis_time_s") >= 0
        metrics[jobs] = m
    assert metrics[1] == metrics[2] == metrics[3]


def test_bad_input_leaves_no_output(tmp_path):
    out = tmp_path / "never"
    r = run("reproduce", "nonsense", "--quick", "--out", str(out))
    assert r.returncode == 1 and "unknown experiment" in r.stderr and "choices" in r.stderr
    assert not out.exists() and not list(tmp_path.iterdir())
    r = run("reproduce", "pivot", "--jobs", "0", "--out", str(out))
    assert r.returncode == 1 and "--jobs" in r.stderr and not out.exists()
    r = run("reproduce", "pivot", "--params", str(tmp_path / "missing.toml"), "--out", str(out))
    assert r.returncode == 1 and "no such file" in r.stderr and not out.exists()


def _rot(axis, angle):
    """Rotation matrix about a unit axis (Rodrigues), written independently of reproduce.py."""
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_angle_of_attack_of_the_log():
    # A known air-relative flow in the body frame (angle of attack a, sideslip b), carried to the
    # world with R_WB = Rz(yaw) Rx(roll) Ry(pitch) built from axis rotations, plus a wind: the
    # helper must give a back, for any attitude.
    rng = np.random.default_rng(3)
    n = 200
    roll, pitch, yaw = rng.uniform(-1.5, 1.5, n), rng.uniform(-3.0, 3.0, n), rng.uniform(-3.1, 3.1, n)
    a, b, V = rng.uniform(-3.0, 3.0, n), rng.uniform(-0.5, 0.5, n), rng.uniform(1.0, 20.0, n)
    wind = rng.normal(0.0, 5.0, (n, 3))
    v = np.zeros((n, 3))
    for i in range(n):
        R = _rot([0, 0, 1], yaw[i]) @ _rot([1, 0, 0], roll[i]) @ _rot([0, 1, 0], pitch[i])
        # velocity of the body through the air: nose along -z_B, belly (x_B) side for positive a
        v_B = V[i] * np.array([np.sin(a[i]) * np.cos(b[i]), np.sin(b[i]), -np.cos(a[i]) * np.cos(b[i])])
        v[i] = R @ v_B + wind[i]
    log = {"roll": roll, "pitch": pitch, "yaw": yaw, "v_N": v[:, 0], "v_E": v[:, 1], "v_D": v[:, 2],
           "wind_N": wind[:, 0], "wind_E": wind[:, 1], "wind_D": wind[:, 2]}
    got = np.radians(rp._angle_of_attack(log))
    assert np.allclose(np.angle(np.exp(1j * (got - a))), 0.0, atol=1e-9)
    # level forward flight at pitch -90 deg: zero; at -80 deg: 10 deg
    lvl = {k: np.array([0.0, 0.0]) for k in log}
    lvl["pitch"] = np.radians([-90.0, -80.0])
    lvl["v_N"] = np.array([16.0, 16.0])
    assert np.allclose(rp._angle_of_attack(lvl), [0.0, 10.0], atol=1e-9)


def test_section_polar_and_turn_lift(tmp_path):
    from tiltsitter import load_config, section_coefficients
    cfg = load_config(None)
    # small angles: the finite-aspect-ratio (Helmbold) slope of the planform, computed here
    S = 0.06 * 0.16 + 2 * 0.22 * (0.16 + 0.12) / 2
    ar = 0.5 ** 2 / S
    slope = 2 * np.pi * ar / (2 + np.sqrt(ar ** 2 + 4))
    cl, cd, cm = section_coefficients(cfg, np.radians([1.0, 2.0]))
    assert np.allclose(cl / np.radians([1.0, 2.0]), slope, rtol=2e-3)
    assert np.all(cd > 0)
    cl_sym = section_coefficients(cfg, np.radians([-5.0, 5.0]))[0]
    assert cl_sym[0] == pytest.approx(-cl_sym[1])
    with pytest.raises(ValueError):
        section_coefficients(cfg, np.array([np.nan]))
    t = rp._turn_lift(None, 16.0)
    # the lift a level 45 deg bank needs at 16 m/s, from the mass and the planform
    assert t["bank"] == 45.0
    assert t["cl_turn"] == pytest.approx(0.489 * 9.81 / (0.5 * 1.225 * 16 ** 2 * S * np.cos(np.pi / 4)), rel=1e-9)
    grid = np.radians(np.arange(0.0, 30.0, 0.05))
    assert t["cl_max"] == pytest.approx(section_coefficients(cfg, grid)[0].max(), rel=1e-4)
    assert 5.0 < t["alpha_max"] < 12.0 < t["alpha_plate"]
    # a later stall raises the attached peak; past the stall the elevon's roll effect collapses
    p = tmp_path / "stall.toml"
    p.write_text("[aero]\nstall_angle_deg = 17.0\n")
    later = rp._turn_lift(str(p), 16.0)
    assert later["cl_max"] > t["cl_max"] + 0.1 and later["alpha_max"] > t["alpha_max"]
    assert t["elevon"]["stall"]["r"] < 0.5 * t["elevon"]["attached"]["r"]
    assert t["elevon"]["stall"]["q"] < t["elevon"]["attached"]["q"]


def test_elevon_moment_at_its_limit(tmp_path):
    # The E row's note quotes the elevon's moment on its limit against its largest (in the
    # slipstream, still air) when it has fallen: with the elevon moving the stall by 60 % of its
    # angle (the default) it keeps over 90 % of it; moving the stall by all of it (no gain in
    # maximum lift) the peak comes inside the travel and the limit loses more; with the stall
    # out of reach the moment grows to the limit.
    frac, peak, limit = rp._elevon_moment_limit(None)
    assert limit == pytest.approx(63.0) and frac > 0.9
    p = tmp_path / "whole.toml"
    p.write_text("[aero]\nflap_stall_shift = 1.0\n")
    frac_whole, peak_whole, _ = rp._elevon_moment_limit(str(p))
    assert frac_whole < frac - 0.1 and peak_whole < 0.7 * limit
    p.write_text("[aero]\nstall_angle_deg = 40.0\n")
    frac_late, peak_late, _ = rp._elevon_moment_limit(str(p))
    assert frac_late > 0.95 and peak_late == pytest.approx(limit)


def test_mission_statistics_over_twenty_seeds(tmp_path):
    """The full run also flies the mission on seeds 0-19 and reports how many saturate at all."""
    assert [f.seed for f in rp.Mission(True).flights()] == [1]
    seeds = [f.seed for f in rp.Mission(False).flights()]
    assert sorted(seeds) == list(range(20)) and len(set(seeds)) == len(seeds)  # report seeds 1-3 among them
    out = tmp_path / "mission"
    r = run("reproduce", "mission", "--jobs", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    exp = m["experiments"]["mission"]
    stats = exp["data"]["statistics_seeds"]
    assert [s["seed"] for s in stats] == list(range(20))
    row = rows_of(m, "mission")["actuator saturation over seeds 0-19 (flights without any)"]
    assert row["verdict"] == rp.INFO
    sat = [s["saturation_fraction"] for s in stats]
    clean = sum(v == 0.0 and s["success"] for v, s in zip(sat, stats))
    worst = int(np.argmax(sat))
    assert row["ours"].startswith(f"none on {clean}/20; {100 * np.mean(sat):.3f} % ")
    assert f"at most {100 * max(sat):.3f} % (seed {worst})" in row["ours"]
    assert f"completed {sum(s['success'] for s in stats)}/20" in row["ours"]
    # The report's seeds are flown once: their summaries are the statistics' own.
    by_seed = {s["seed"]: s for s in exp["data"]["seeds"]}
    for s in stats:
        if s["seed"] in by_seed:
            assert by_seed[s["seed"]]["saturation_fraction"]["any"] == s["saturation_fraction"]
    # Each entry is its own seed's flight: the worst one flown alone gives the same fraction.
    alone = rp._fly(None, rp.Flight("mission", "tre", "paper_outdoor", worst))["summary"]
    assert alone["saturation_fraction"]["any"] == sat[worst]
    # A model regression check, not one of the report's logic: the mission completes on every
    # seed (docs/control.md, "Scenarios and results").
    assert all(s["success"] for s in stats), [s for s in stats if not s["success"]]


def test_statistics_only_flights_record_no_log():
    """The seeds 0-19 flights are read only for their summaries: they are flown without a log
    (the full run used to keep 17 of them, about 92 MB), with the same flight and summary."""
    m = rp.Mission(False)
    bare = m.summary_only()
    assert sorted(f.seed for f in bare) == [0] + list(range(4, 20))
    assert not set(bare) & {m._flight(s) for s in m.seeds()}  # the report's seeds keep theirs
    assert rp.Mission(True).summary_only() == []
    drop = ("wall_time_s", "real_time_factor")
    same = lambda s: json.dumps({k: v for k, v in s.items() if k not in drop}, sort_keys=True)
    with_log, without = rp._fly(None, m._flight(4)), rp._fly(None, m._flight(4), keep_log=False)
    assert len(with_log["log"]["t"]) > 1000 and without["log"] == {}
    assert same(without["summary"]) == same(with_log["summary"])
    # The runner drops the log only of the flights it is told to.
    a, b = rp.Flight("pivot_takeoff", "tre", "calm", 1), rp.Flight("pivot_takeoff", "tre", "calm", 2)
    res = rp._run_flights([a, b], None, 1, lambda *_: None, summary_only={b})
    assert len(res[a.key]["log"]["t"]) > 100 and res[b.key]["log"] == {}


def test_mission_statistics_count_a_failed_flight_as_not_clean():
    """A flight that fails before or during its take-off flies no in-flight step and reports 0 %:
    the row must not count it among the flights without saturation, and says why it failed."""
    m = rp.Mission(False)
    summary = lambda ok, sat, why="": {"success": ok, "failure": why, "saturation_fraction": {"any": sat}}
    results = {rp.Flight("mission", "tre", "paper_outdoor", s).key:
               {"summary": summary(s != 7, 0.0 if s % 2 else 0.002, "" if s != 7 else "tipped over in the pivot")}
               for s in m.stat_seeds()}
    rows, data = m._statistics(results)
    assert len(rows) == 1 and [d["seed"] for d in data] == list(range(20))
    assert data[7] == {"seed": 7, "success": False, "failure": "tipped over in the pivot", "saturation_fraction": 0.0}
    assert rows[0].ours.startswith("none on 9/20;")  # odd seeds minus seed 7
    assert "completed 19/20" in rows[0].ours and "seed 7: tipped over in the pivot" in rows[0].note


def test_aero_wrench_is_the_force_model_in_any_frame():
    # aero_wrench evaluates the same force model as the wind-tunnel sweep: upright with the air
    # along +z_B it is that sweep's state exactly.
    import math
    from tiltsitter import SimConfig, aero_wrench, wind_tunnel_moments
    cfg = SimConfig()
    zero = np.zeros(3)
    for d in (-1.0, 0.0, 0.4):
        m = wind_tunnel_moments(cfg, 15.0, 0.0, "elevon", d)
        _, t_B = aero_wrench(cfg, zero, np.array([0.0, 0.0, -15.0]), zero, np.array([0, 0, 0, 0, d, 0.0]), zero)
        assert (t_B[1], t_B[2]) == (m[0], m[1])
    # The body-frame wrench depends on the flow relative to the body only: turning the attitude,
    # the velocity and the wind together leaves it (to rounding).
    act = np.array([0.2, -0.1, 2.0, 2.5, 0.3, -0.2])
    v_B, wind_B, w_B = np.array([1.0, -0.5, -6.0]), np.array([-3.0, 1.0, 0.5]), np.array([0.3, -0.2, 0.1])
    f0, t0 = aero_wrench(cfg, zero, v_B, w_B, act, wind_B)
    roll, pitch, yaw = 0.3, -1.1, 2.0
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    R = Rz @ Rx @ Ry
    f1, t1 = aero_wrench(cfg, np.array([roll, pitch, yaw]), R @ v_B, w_B, act, R @ wind_B)
    np.testing.assert_allclose(f1, f0, rtol=0, atol=1e-12 * np.abs(f0).max())
    np.testing.assert_allclose(t1, t0, rtol=0, atol=1e-12 * np.abs(t0).max())


@pytest.mark.parametrize("args, message", [
    ((np.zeros(2), np.zeros(3), np.zeros(3), np.zeros(6), np.zeros(3)), "euler_zxy must have shape (3,)"),
    ((np.zeros(3), np.array([0, np.nan, 0]), np.zeros(3), np.zeros(6), np.zeros(3)), "v_W[1] = nan: must be finite"),
    ((np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(5), np.zeros(3)), "actuator command must have shape (6,)"),
    ((np.zeros(3), np.zeros(3), np.zeros(3), np.array([0, 0, 9.0, 0, 0, 0]), np.zeros(3)),
     "actuator state thrust_L = 9: must be in [0, "),
    ((np.zeros(3), np.zeros(3), np.zeros(3), np.array([0, 0, 0, 0, 0, -1.2]), np.zeros(3)),
     "actuator state elevon_R = -1.2: must be in [-1.0995574287564276, 1.0995574287564276]"),
])
def test_aero_wrench_refuses_bad_input(args, message):
    from tiltsitter import SimConfig, aero_wrench
    with pytest.raises(ValueError) as e:
        aero_wrench(SimConfig(), *args)
    assert message in str(e.value)


def test_e_steady_trim_in_wind():
    import math
    from tiltsitter import aero_wrench, load_config
    # Calm air: the symmetric aircraft hovers upright with its elevons neutral, the rotors carrying
    # the weight and the slipstream's drag on the wing.
    calm = rp._e_trim_in_wind(None, "calm", 0.0, 11.0, 0.0)
    assert abs(calm["trim_deg"]) < 1e-6 and abs(calm["pitch_deg"]) < 1e-6
    assert 1.0 <= calm["thrust_share"] < 1.05
    # In the north_4 wind the trim is a real balance: re-evaluated by the force model it leaves no
    # force and no pitch moment (to the solver's tolerance, the elevon interpolated on its grid).
    belly = rp._e_trim_in_wind(None, "north_4", 0.0, 11.0, 0.0)
    cfg = load_config(None, "north_4")
    weight = cfg.mass * 9.81
    T = 0.5 * belly["thrust_share"] * weight
    d, th = math.radians(belly["trim_deg"]), math.radians(belly["pitch_deg"])
    wind = np.array([-belly["wind_speed"], 0.0, 0.0])
    f_B, t_B = aero_wrench(cfg, np.array([0.0, th, 0.0]), np.zeros(3), np.zeros(3),
                           np.array([0, 0, T, T, d, d]), wind)
    f_W = np.array([[math.cos(th), 0, math.sin(th)], [0, 1, 0], [-math.sin(th), 0, math.cos(th)]]) @ f_B
    assert abs(f_W[0]) < 1e-3 * weight and abs(f_W[2] + weight) < 1e-3 * weight
    assert abs(t_B[1]) < 2e-3 * abs(belly["wind_moment"])
    assert belly["pitch_deg"] < 0  # leaning into the wind (thrust tilted north)
    # The wing has no camber: with the back into the wind the trim is the mirror image.
    back = rp._e_trim_in_wind(None, "north_4", math.pi, 11.0, 0.0)
    for k in ("trim_deg", "pitch_deg", "wind_moment"):
        assert back[k] == pytest.approx(-belly[k], rel=1e-9)
    assert back["thrust_share"] == pytest.approx(belly["thrust_share"], rel=1e-9)
    # Descending asks for more elevon than hovering, climbing for less (the flow's angle on the
    # upright wing moves its centre of pressure); the 1 m/s descent at the top has none left.
    climb = rp._e_trim_in_wind(None, "north_4", 0.0, 11.0, -1.0)
    slow = rp._e_trim_in_wind(None, "north_4", 0.0, 11.0, 0.5)
    fast = rp._e_trim_in_wind(None, "north_4", 0.0, 11.0, 1.0)
    assert 0 < climb["trim_deg"] < belly["trim_deg"] < slow["trim_deg"]
    assert fast["trim_deg"] is None and 0.5 < fast["cancelled"] < 1.0 and fast["best_deg"] == pytest.approx(63.0)
    # Less wind, less moment: the log-law boundary layer leaves 3.1 m/s at 3 m.
    low = rp._e_trim_in_wind(None, "north_4", 0.0, 3.0, 0.0)
    assert low["wind_speed"] < belly["wind_speed"] and 0 < low["trim_deg"] < belly["trim_deg"]


def test_e_steady_trim_leaves_out_deflections_the_rotors_cannot_balance(tmp_path):
    # A heavy aircraft: near the ends of the elevon travel the force balance needs more than the
    # rotors' full thrust (those deflections are left out), but a trim exists in between and is found.
    p = tmp_path / "heavy.toml"
    p.write_text("[mass]\nmass = 1.53\n")
    t = rp._e_trim_in_wind(str(p), "north_4", 0.0, 11.0, 0.0)
    assert t is not None and t["unbalanced"] > 0
    assert 0 < t["trim_deg"] < 45 and 0.99 < t["thrust_share"] < 1.01
    # Too heavy for the rotors at any deflection: nothing to report.
    p.write_text("[mass]\nmass = 1.7\n")
    assert rp._e_trim_in_wind(str(p), "north_4", 0.0, 11.0, 0.0) is None


def test_climb_descent_trims_at_the_paths_top_when_the_e_fails_in_the_climb(tmp_path):
    # With 30 deg of elevon travel the E fails in the climb; the steady trims are still solved at
    # the top of the scenario's path (from every flight's reference), not where the E stopped.
    p = tmp_path / "e30.toml"
    p.write_text("[actuators]\nmax_elevon_deg = 30.0\n")
    out = tmp_path / "r"
    r = run("reproduce", "climb_descent", "--quick", "--params", str(p), "--out", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads((out / "metrics.json").read_text())["experiments"]["climb_descent"]["data"]
    assert d["e_steady_trim_in_mean_wind"]["belly"]["top_m"] == pytest.approx(11.0)


def test_ctrl_c_to_the_process_group_stops_without_worker_tracebacks(tmp_path):
    """A terminal's Ctrl-C goes to every process of the group: each worker used to print its own
    KeyboardInterrupt traceback. Now the workers ignore it and the command alone stops (exit 130,
    nothing left), or has already finished."""
    import os
    import signal
    import time
    out = tmp_path / "out"
    for delay in (0.0, 0.5, 1.0):
        p = subprocess.Popen([sys.executable, "-m", "tiltsitter", "reproduce", "pivot", "--quick", "--jobs", "2",
                              "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        # From the first progress line on (the command runs: its handlers are in place; a signal
        # before that meets a bare interpreter, which is not what this tests).
        assert p.stdout.readline().startswith("reproduce:")
        time.sleep(delay)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=120)
        assert "Traceback" not in err, err
        assert p.returncode in (0, 130), err
        if p.returncode == 130:
            assert err.strip().endswith("interrupted") and not out.exists()
        else:
            shutil.rmtree(out)

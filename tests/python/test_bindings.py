"""The low-level bindings' boundary: shapes, dtypes, ranges and lengths refused with a python
exception naming the argument (they read past arrays, crashed or passed garbage on), one thread
per Simulator, Ctrl-C during a long step."""
import math
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import tiltsitter
from tiltsitter import _core

REPO = Path(__file__).resolve().parents[2]
REPO_SWEEP = "experiments/sweeps/pivot_gains.toml"


def sim():
    s = _core.Simulator(tiltsitter.SimConfig())
    s.reset_hover(0, [0.0, 0.0, -10.0], 0.0, 2.4)
    return s


def test_reset_and_step_refuse_wrong_shapes_dtypes_and_ranges():
    s = sim()
    for p in ([], [1.0, 2.0], [1, 2, 3, 4, 5], [[0, 0, -10]]):
        with pytest.raises(ValueError, match=r"p_W must have shape \(3,\)"):
            s.reset_hover(0, p)
    with pytest.raises(ValueError, match=r"p_W\[2\] = nan"):
        s.reset_hover(0, [0, 0, float("nan")])
    with pytest.raises(ValueError, match=r"thrust = -5: must be in \[0, "):
        s.reset_hover(0, [0, 0, -10], 0.0, -5.0)
    with pytest.raises(ValueError, match=r"thrust = 100: must be in \[0, "):
        s.reset_hover(0, [0, 0, -10], 0.0, 100.0)
    with pytest.raises(ValueError, match=r"tilt = 2: must be in \["):
        s.reset_on_ground(0, 2.0)
    with pytest.raises(ValueError, match="yaw = inf"):
        s.reset_on_ground(0, 0.0, float("inf"))
    for bad in (np.array(["3"] * 6), np.zeros(6, complex), np.zeros(6, bool), [None] * 6):
        with pytest.raises(TypeError, match="must hold real numbers"):
            s.step(bad)
    s.step(np.zeros(6, np.int64))  # integers are numbers
    s.step([0, 0, 2.4, 2.4, 0, 0], 3)
    with pytest.raises(TypeError, match="v_W must hold real numbers"):
        _core.aero_wrench(tiltsitter.SimConfig(), [0, 0, 0], ["1", "2", "3"], [0, 0, 0], [0] * 6, [0, 0, 0])
    c = tiltsitter.SimConfig()
    for v, w, wind, what in (([1e200, 0, 0], [0, 0, 0], [0, 0, 0], r"\|v_W\| = 1e\+200 m/s"),
                             ([0, 0, 0], [0, 0, 300.0], [0, 0, 0], r"\|w_B\| = 300 rad/s"),
                             ([0, 0, 0], [0, 0, 0], [0, 150.0, 0], r"\|wind_W\| = 150 m/s")):
        with pytest.raises(ValueError, match=what):
            _core.aero_wrench(c, [0, 0, 0], v, w, [0] * 6, wind)
    f, t = _core.aero_wrench(c, [0, 0, 0], [0, 99.0, 0], [0, 0, 199.0], [0] * 6, [0, 0, 0])
    assert np.isfinite(f).all() and np.isfinite(t).all()


def test_one_simulator_serves_one_thread_at_a_time():
    """A second thread entering a Simulator that is stepping (its step lets other threads run)
    gets a RuntimeError; it used to crash the interpreter."""
    s = sim()
    u = np.array([0, 0, 2.4, 2.4, 0, 0], float)
    t = threading.Thread(target=s.step, args=(u, 400_000))
    t.start()
    errors = []
    while t.is_alive():
        try:
            s.p_W
        except RuntimeError as e:
            errors.append(str(e))
        time.sleep(0.005)
    t.join()
    assert errors and all("Simulator is in use by another thread" in e for e in errors)
    assert s.time == pytest.approx(400_000 * tiltsitter.SimConfig().physics_dt)  # the stepping thread went on
    s.step(u)  # free again


def test_a_signal_handler_may_read_the_simulator_it_interrupts():
    """Python's handlers run between the chunks of a long step, on the stepping thread itself."""
    s = sim()
    seen = []

    def handler(signum, frame):
        seen.append(s.time)
    old = signal.signal(signal.SIGALRM, handler)
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.02, 0.02)
        s.step(np.array([0, 0, 2.4, 2.4, 0, 0], float), 200_000)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0, 0)
        signal.signal(signal.SIGALRM, old)
    assert seen and all(0 < t <= 200.0 for t in seen)
    assert s.time == pytest.approx(200_000 * tiltsitter.SimConfig().physics_dt)


def test_ctrl_c_stops_a_long_step():
    script = textwrap.dedent("""
        import signal, sys, numpy as np, tiltsitter
        from tiltsitter import _core
        # A job started in the background inherits SIGINT ignored, and python then installs no
        # handler: the one a terminal's python has.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        s = _core.Simulator(tiltsitter.SimConfig())
        s.reset_hover(0, [0.0, 0.0, -10.0], 0.0, 2.4)
        print("stepping", flush=True)
        try:
            s.step(np.array([0, 0, 2.4, 2.4, 0, 0], float), 20_000_000)
        except KeyboardInterrupt:
            print("interrupted at", s.time, flush=True)
            sys.exit(7)
        print("not interrupted", flush=True)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "stepping"
    time.sleep(0.5)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 7, out
    assert time.monotonic() - sent < 10  # the 20 M steps take about a minute
    assert float(out.split()[-1]) < 19_000  # s of simulated time: stopped well before the end


def test_trim_effectiveness_and_tunnel_refuse_points_outside_the_envelope():
    c = tiltsitter.SimConfig()
    for a, p in ((float("nan"), 0.0), (-1.0, 0.0), (1e300, 0.0), (0.0, float("inf")), (0.0, 100.0)):
        with pytest.raises(ValueError, match="airspeed|pitch"):
            _core.trim(c, a, p)
        with pytest.raises(ValueError, match="airspeed|pitch"):
            _core.effectiveness(c, a, p)
    assert _core.trim(c, 16.0, -1.45)["balanced"]
    for args, what in (((float("nan"), 0.5, "elevon", 0.1), "airspeed"), ((15.0, 5.0, "elevon", 0.1), "throttle"),
                       ((15.0, -1.0, "tilt", 0.1), "throttle"), ((15.0, 0.5, "elevon", 100.0), "deflection"),
                       ((15.0, 0.5, "tilt", float("nan")), "deflection"),
                       ((-3.0, 0.5, "tilt", 0.1), "airspeed")):
        with pytest.raises(ValueError, match=what):
            _core.wind_tunnel_moments(c, *args)
    assert np.isfinite(_core.wind_tunnel_moments(c, 15.0, 0.5, "elevon", 1.0)).all()
    # The paper's 63 deg on an airframe with less travel (the windtunnel command's fixed sweep).
    small = tiltsitter.SimConfig()
    small.load_string("[actuators]\nmax_tilt_deg = 45\n", "x")
    assert np.isfinite(_core.wind_tunnel_moments(small, 15.0, 0.5, "tilt", math.radians(63))).all()


def test_parameter_vectors_of_another_length_or_not_finite_are_refused():
    sw = _core.load_sweep(str(REPO / REPO_SWEEP))
    n = len(sw.params)
    for bad in ([], [0.5] * (n - 1), [0.5] * (n + 1)):
        with pytest.raises(ValueError, match=rf"x has {len(bad)} value\(s\), the parameter space {n}"):
            sw.tuned_toml(bad)
    with pytest.raises(ValueError, match=r"x\[0\] .* = nan: must be finite"):
        sw.tuned_toml([float("nan")] + [0.5] * (n - 1))
    cal = _core.load_calibration(str(REPO / "experiments/calibration/modeling_targets.toml"))
    x0 = [p["initial"] for p in cal.params]
    assert np.isfinite(cal.cost_at(x0))
    for bad in ([], x0[:1], x0 + [1.0]):
        with pytest.raises(ValueError, match="x has"):
            cal.cost_at(bad)
        with pytest.raises(ValueError, match="x has"):
            cal.fitted_toml(bad)


def test_tuner_boundary():
    sw = _core.load_sweep(str(REPO / REPO_SWEEP))
    for threads in (0, -1, 10**6):
        with pytest.raises(ValueError, match=rf"threads = {threads}: must be in \[1, 1024\]"):
            _core.Tuner(sw, threads)
    t = _core.Tuner(sw, 1)
    with pytest.raises(RuntimeError, match="Baseline"):
        t.evaluate(t.start_point(0))
    for s in (-1, sw.starts):
        with pytest.raises(ValueError, match=rf"start {s}: the sweep has starts 0 to {sw.starts - 1}"):
            t.start_point(s)
    t.set_runner(lambda jobs: [[float("nan")] * len(_core.METRIC_NAMES) for _ in jobs])
    with pytest.raises(ValueError, match="runner result: metric success = nan: must be finite"):
        t.baseline()
    ok = [1.0] * len(_core.METRIC_NAMES)
    ok[_core.METRIC_NAMES.index("pos_error_rms")] = float("inf")
    t.set_runner(lambda jobs: [ok for _ in jobs])
    with pytest.raises(ValueError, match=r"metric pos_error_rms = inf: must be finite \(a successful flight\)"):
        t.baseline()


def test_a_recorded_evaluation_whose_flights_all_failed_replays():
    """Its scenario means are NaN (no successful flight to average): the history keeps them and a
    resume replays them (the runner's finite-metric check is not the records')."""
    import math
    sw = _core.load_sweep(str(REPO / REPO_SWEEP))
    t = _core.Tuner(sw, 2)
    t.baseline()
    failed = [0.0] * len(_core.METRIC_NAMES)
    failed[_core.METRIC_NAMES.index("pos_error_rms")] = float("nan")  # not read for a failed flight
    t.set_runner(lambda jobs: [failed for _ in jobs])
    rec = t.evaluate(t.start_point(0))
    assert any(math.isnan(v) for m in rec["scenario_means"] for v in m)
    rec.update(start=0, eval=0, wall_time=0.1, where="history.csv:2")
    replayed = []
    result = t.run([rec], replayed.append)
    assert result["evaluations"] >= 1


def test_flight_metrics_raises_for_the_callers_mistakes():
    """A typo used to come back as the metrics of a failed flight (optimising against nothing)."""
    sw = _core.load_sweep(str(REPO / REPO_SWEEP))
    sc = {"name": "pivot_takeoff", "wind": "", "max_time": 0.0, "metrics": [], "weight": 1.0}
    with pytest.raises(ValueError, match="override path 'controller.pivot.kk1'"):
        _core.flight_metrics(sw.base_toml, sc, [("controller.pivot.kk1", 5.0)], 1)
    with pytest.raises(ValueError, match="unknown scenario 'pivot_takeof'"):
        _core.flight_metrics(sw.base_toml, dict(sc, name="pivot_takeof"), [], 1)
    with pytest.raises(ValueError, match="wind preset 'calmm'"):
        _core.flight_metrics(sw.base_toml, dict(sc, wind="calmm"), [], 1)


def test_run_flight_arguments():
    c = tiltsitter.SimConfig()
    for rate in (1e-12, -1.0, float("nan")):
        with pytest.raises(ValueError, match="log_rate"):
            _core.run_flight(c, "hover", 0, rate, 0.5)
    every = _core.run_flight(c, "hover", 0, 1e6, 0.2)  # above the physics rate: every physics step
    assert len(every["log"]["t"]) == len(_core.run_flight(c, "hover", 0, 1.0 / c.physics_dt, 0.2)["log"]["t"])
    for t in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="max_time"):
            _core.run_flight(c, "hover", 0, 100.0, t)
    r = _core.run_flight(c, "hover", 0, 0.0, 0.5)  # no log
    assert r["summary"]["duration_s"] > 0


def test_write_file_atomic_refuses_a_nul_in_the_path(tmp_path):
    with pytest.raises(ValueError, match="NUL"):
        _core.write_file_atomic(str(tmp_path / "results\x00.csv"), "data")
    assert list(tmp_path.iterdir()) == []


def test_to_toml_comments_its_header():
    """A header that is not comment text used to make a document that does not load back."""
    c = tiltsitter.SimConfig()
    c.load_string("[aero]\nflap_efficiency = 0.7\n", "x")
    text = c.to_toml("tuned by hand\n\n  # already a comment\nx\ry\n\n")
    assert text.startswith("# tuned by hand\n\n  # already a comment\n# x y\n\n")
    assert c.to_toml("# a\r\n# b\n").startswith("# a\r\n# b\n")  # comment lines as they were
    back = tiltsitter.SimConfig()
    back.load_string(text, "back")
    assert back.to_toml() == c.to_toml()


def test_profile_helpers_take_numbers_and_1d_arrays_only():
    c = tiltsitter.SimConfig()
    c.set_wind_preset("north_4")
    f, mean = _core.wind_mean_profile(c, np.array([1.0, 10.0, 20.0]))
    assert f[1] == pytest.approx(1.0) and f[0] < 1.0 < f[2] and np.linalg.norm(mean) == pytest.approx(4.0)
    assert _core.wind_mean_profile(c, 10.0)[0].shape == (1,)
    with pytest.raises(ValueError, match=r"height\[1\] = nan: must be finite"):
        _core.wind_mean_profile(c, [1.0, float("nan")])
    with pytest.raises(ValueError, match=r"1-D array; got shape \(2, 2\)"):
        _core.wind_mean_profile(c, np.ones((2, 2)))
    cl, cd, cm = _core.section_coefficients(c, np.radians([0.0, 5.0]))
    assert cl[0] == pytest.approx(0.0, abs=1e-12) and cl[1] > 0
    with pytest.raises(ValueError, match=r"1-D array; got shape \(2, 2\)"):
        _core.section_coefficients(c, np.zeros((2, 2)))

"""`tiltsitter tune`: history, best.toml, resume after SIGKILL, Dask, thread counts, bad input."""
import csv
import io
import json
import os
import signal
import subprocess
import sys
import time

import pytest

import tiltsitter
from tiltsitter import _core
from tiltsitter.tune import read_history

# A small sweep: two pivot gains on the pivot take-off, 2 tuning seeds (about 0.3 s per flight).
SWEEP = """
[sweep]
name = "small"
algorithm = "{alg}"
maxeval = {maxeval}
starts = {starts}
tuning_seeds = [1, 2]
heldout_seeds = [11, 12]

[params.theta]
path = "controller.pivot.gain_theta"
lower = 0.3
upper = 3.0
scale = "log"

[params.q]
path = "controller.pivot.gain_q"
lower = 0.05
upper = 0.5

[scenarios.pivot_takeoff]
metrics = {{ overshoot_deg = 1.0, handover_time = 1.0 }}
"""


def sweep_file(tmp_path, alg="LN_BOBYQA", maxeval=4, starts=1, name="sweep.toml"):
    p = tmp_path / name
    p.write_text(SWEEP.format(alg=alg, maxeval=maxeval, starts=starts))
    return p


def run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "tiltsitter", "tune", *map(str, args)],
                          capture_output=True, text=True, **kw)


def history(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def without_wall_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_tune_writes_history_best_and_report(tmp_path):
    sweep = sweep_file(tmp_path)
    out = tmp_path / "out"
    r = run(sweep, "--out", out, "--threads", "2")
    assert r.returncode == 0, r.stderr
    rows = history(out / "history.csv")
    assert len(rows) == 4
    assert [int(x["eval"]) for x in rows] == [0, 1, 2, 3]
    assert float(rows[0]["cost"]) == 1.0  # the initial point is the baseline
    for x in rows:
        assert 0.3 <= float(x["theta"]) <= 3.0 and 0.05 <= float(x["q"]) <= 0.5
        assert float(x["wall_time_s"]) > 0
        assert x["pivot_takeoff.success"] in ("0.0", "0.5", "1.0")
    best = min(rows, key=lambda x: float(x["cost"]))
    # best.toml flies the best parameters: loadable by `fly --params`, values exact.
    cfg = tiltsitter.load_config(out / "best.toml")
    fields = {f["path"]: f["value"] for f in cfg.fields()}
    assert fields["controller.pivot.gain_theta"] == float(best["theta"])
    assert fields["controller.pivot.gain_q"] == float(best["q"])
    report = (out / "report.md").read_text()
    assert "held-out seeds" in report and "overshoot_deg" in report
    assert (out / "convergence.png").stat().st_size > 0
    assert "[tune] eval 4/4" in r.stderr
    fly = subprocess.run([sys.executable, "-m", "tiltsitter", "fly", "pivot_takeoff", "--params",
                          str(out / "best.toml"), "--out", str(tmp_path / "fly")], capture_output=True, text=True)
    assert fly.returncode == 0, fly.stderr


def test_history_is_identical_for_one_and_two_threads(tmp_path):
    sweep = sweep_file(tmp_path, alg="LN_SBPLX", maxeval=3)
    for n in (1, 2):
        r = run(sweep, "--out", tmp_path / f"t{n}", "--threads", n)
        assert r.returncode == 0, r.stderr
    a, b = history(tmp_path / "t1" / "history.csv"), history(tmp_path / "t2" / "history.csv")
    assert without_wall_time(a) == without_wall_time(b)
    assert (tmp_path / "t1" / "best.toml").read_text() == (tmp_path / "t2" / "best.toml").read_text()


def test_sigkill_and_resume_finish_with_no_evaluation_lost_or_repeated(tmp_path):
    sweep = sweep_file(tmp_path, alg="LN_SBPLX", maxeval=4, starts=2)
    full = tmp_path / "full"
    assert run(sweep, "--out", full, "--threads", "2").returncode == 0
    out = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-m", "tiltsitter", "tune", str(sweep), "--out", str(out),
                          "--threads", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    hist = out / "history.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if hist.is_file() and len(history(hist)) >= 3:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    n_before = len(history(hist))
    assert 3 <= n_before < 8, "the run was not interrupted mid-way"
    assert not (out / "best.toml").exists()
    # Without --resume the recorded history is not overwritten.
    again = run(sweep, "--out", out)
    assert again.returncode == 1 and "--resume" in again.stderr
    r = run(sweep, "--out", out, "--resume", "--threads", "1")
    assert r.returncode == 0, r.stderr
    assert f"resuming: {n_before} evaluation(s)" in r.stdout
    rows = history(hist)
    keys = [(x["start"], x["eval"]) for x in rows]
    assert len(keys) == len(set(keys)) == 8
    assert without_wall_time(rows) == without_wall_time(history(full / "history.csv"))
    assert (out / "best.toml").read_text() == (full / "best.toml").read_text()


def test_dask_local_cluster_gives_the_same_result(tmp_path):
    pytest.importorskip("distributed")
    sweep = sweep_file(tmp_path, maxeval=3)
    assert run(sweep, "--out", tmp_path / "local").returncode == 0
    r = run(sweep, "--out", tmp_path / "dask", "--dask", "local:2", timeout=300)
    assert r.returncode == 0, r.stderr
    assert "dask local:2" in r.stdout
    a, b = history(tmp_path / "local" / "history.csv"), history(tmp_path / "dask" / "history.csv")
    assert without_wall_time(a) == without_wall_time(b)
    assert (tmp_path / "local" / "best.toml").read_text() == (tmp_path / "dask" / "best.toml").read_text()


def test_flight_job_is_pure_plain_data():
    from tiltsitter.dask_eval import flight_job
    sweep = _core.load_sweep_string(SWEEP.format(alg="LN_BOBYQA", maxeval=3, starts=1), "s.toml")
    sc = sweep.scenarios[0]
    a = flight_job("", sc, [("controller.pivot.gain_theta", 0.5)], 3)
    b = flight_job("", sc, [["controller.pivot.gain_theta", 0.5]], 3)
    c = flight_job("", sc, [("controller.pivot.gain_theta", 0.9)], 3)
    assert a == b and len(a) == len(_core.METRIC_NAMES)
    assert a != c
    assert a[_core.METRIC_NAMES.index("success")] == 1.0
    # Invalid parameters: a failure at t = 0, not an exception (the optimiser gets a penalty).
    bad = flight_job("", sc, [("controller.pivot.gain_theta", -1.0)], 3)
    assert bad[0] == 0.0 and bad[1] == 0.0


@pytest.mark.parametrize("edit, words", [
    (("controller.pivot.gain_theta", "controller.pivot.nope"), ["params.theta.path", "controller.pivot.nope"]),
    (("controller.pivot.gain_theta", "controller.pivot.k1"), ["params.theta.path", "has no effect"]),
    (("lower = 0.05", "lower = 5.0"), ["params.q.lower", "5", "must be < upper"]),
    (("LN_BOBYQA", "LN_NOPE"), ["sweep.algorithm", "LN_NOPE", "unknown"]),
    (("tuning_seeds = [1, 2]", "tuning_seeds = []"), ["sweep.tuning_seeds", "non-empty"]),
    (("[scenarios.pivot_takeoff]", "[scenarios.pivot_takeoff]\nmax_time = 1e300"),
     ["scenarios.pivot_takeoff.max_time", "1e+300", "(0, 86400] s"]),
])
def test_bad_sweep_files_fail_before_any_flight(tmp_path, edit, words):
    text = SWEEP.format(alg="LN_BOBYQA", maxeval=3, starts=1).replace(*edit)
    p = tmp_path / "bad.toml"
    p.write_text(text)
    out = tmp_path / "out"
    r = run(p, "--out", out)
    assert r.returncode == 1
    assert str(p) in r.stderr
    for w in words:
        assert w in r.stderr
    assert not out.exists()  # no partial output


@pytest.mark.parametrize("flags, words", [
    (["--threads", "0"], ["--threads", "'0'", "[1, 256]"]),
    (["--threads", "two"], ["--threads", "'two'", "integer"]),
    (["--dask", "local:0"], ["--dask", "local:0", "1 <= N"]),
    (["--dask", "not an address"], ["--dask", "not an address"]),
])
def test_bad_flags_fail_cleanly(tmp_path, flags, words):
    out = tmp_path / "out"
    r = run(sweep_file(tmp_path), "--out", out, *flags)
    assert r.returncode == 1
    for w in words:
        assert w in r.stderr
    assert not out.exists()


def test_resume_rejects_a_changed_sweep(tmp_path):
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    text = sweep.read_text()
    changed = text.replace("upper = 0.5", "upper = 0.6")
    assert changed != text
    sweep.write_text(changed)
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "sweep changed" in r.stderr


def test_resume_rejects_a_changed_base_file(tmp_path):
    """The recorded evaluations and the baseline were flown with the base file as it was: a resume
    after the base changed would mix two parameter sets, so it is refused."""
    base = tmp_path / "base.toml"
    base.write_text("[mass]\nmass = 0.489\n")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP.format(alg="LN_SBPLX", maxeval=2, starts=1).replace(
        'name = "small"', 'name = "small"\nbase = "base.toml"'))
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    assert (out / "sweep_base.toml").read_text() == base.read_text()
    base.write_text("[mass]\nmass = 0.55\n")
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "sweep_base.toml differs from its base" in r.stderr and "base changed" in r.stderr
    # A state written without the copy of the base cannot be checked: refused too.
    base.write_text("[mass]\nmass = 0.489\n")
    (out / "sweep_base.toml").unlink()
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "sweep_base.toml is missing" in r.stderr, r.stderr


def test_resume_rejects_a_baseline_the_code_no_longer_flies(tmp_path):
    """A resume re-flies the baseline and requires the recorded one: the replayed evaluations follow
    their recorded costs whatever the code does, so a rebuilt model (here: a recorded baseline whose
    overshoot is 5 % off, as another model would have written it) would mix two models' flights under
    one normalisation. It used to resume with status 0."""
    import json
    sweep = sweep_file(tmp_path, maxeval=3, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    rows = history(out / "history.csv")
    (out / "history.csv").write_text("".join((out / "history.csv").read_text().splitlines(True)[:2]))
    ok = run(sweep, "--out", out, "--resume")  # the same code: accepted, and it finishes as before
    assert ok.returncode == 0, ok.stderr
    assert without_wall_time(history(out / "history.csv")) == without_wall_time(rows)
    b = json.loads((out / "baseline.json").read_text())
    # A state costed by another cost model (here: one written before the version was recorded).
    (out / "baseline.json").write_text(json.dumps({"flights": b["flights"]}))
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "cost model before versions were recorded" in r.stderr, r.stderr
    i = tiltsitter._core.METRIC_NAMES.index("overshoot_deg")
    b["flights"][1][i] *= 1.05
    (out / "baseline.json").write_text(json.dumps(b))
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1
    assert "the baseline flown now differs from" in r.stderr and "overshoot_deg" in r.stderr, r.stderr
    assert "seed" in r.stderr and "use another --out" in r.stderr
    # Without the recorded baseline there is nothing to check the history against: refused too.
    (out / "baseline.json").unlink()
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "baseline.json is missing" in r.stderr, r.stderr


def test_resume_names_the_history_line_whose_point_differs(tmp_path):
    """A recorded point that the replay does not reach again (an edited history.csv here) is
    refused naming the file, its line, the parameter and both values."""
    sweep = sweep_file(tmp_path, maxeval=3, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    lines = (out / "history.csv").read_text().splitlines(True)
    header = next(csv.reader([lines[0]]))
    cells = next(csv.reader([lines[3]]))  # start 0, evaluation 2
    col = header.index("theta")
    was = float(cells[col])
    cells[col] = repr(was * (1 + 1e-12))
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    lines[3] = buf.getvalue()
    (out / "history.csv").write_text("".join(lines[:4]))
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1
    assert f"{out / 'history.csv'}:4: start 0, evaluation 2 was recorded at a different point: theta " \
           "(controller.pivot.gain_theta) recorded " in r.stderr, r.stderr
    assert f"recorded {float(cells[col])!r}, now {was!r}" in r.stderr, r.stderr
    # A duplicated row is named at the copy, a start the sweep does not have at its row.
    (out / "history.csv").write_text("".join(lines[:3] + [lines[2]]))
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and f"{out / 'history.csv'}:4: start 0, evaluation 1 is recorded twice" in r.stderr, r.stderr
    cells = next(csv.reader([lines[2]]))
    cells[0] = "5"
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    (out / "history.csv").write_text("".join(lines[:2]) + buf.getvalue())
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and f"{out / 'history.csv'}:3: start = 5: not a start of this sweep (starts = 1): " \
        "must be an integer in [0, 0]" in r.stderr, r.stderr


def test_a_failed_run_leaves_no_output_and_resume_of_nothing_says_so(tmp_path):
    sweep = tmp_path / "sweep.toml"
    # Every baseline flight times out before the take-off is over: the sweep cannot start.
    sweep.write_text(SWEEP.format(alg="LN_SBPLX", maxeval=2, starts=1).replace(
        "[scenarios.pivot_takeoff]", "[scenarios.pivot_takeoff]\nmax_time = 0.5"))
    out = tmp_path / "new" / "out"
    r = run(sweep, "--out", out)
    assert r.returncode == 1 and "every baseline flight fails" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert f"{sweep}: scenario pivot_takeoff: every baseline flight fails" in r.stderr, r.stderr  # names the file
    assert not out.exists() and not out.parent.exists()  # nor the parent it made
    # --resume on an --out with nothing recorded starts afresh, and says so.
    ok = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX", name="ok.toml")
    r = run(ok, "--out", tmp_path / "fresh", "--resume")
    assert r.returncode == 0, r.stderr
    assert "nothing recorded" in r.stdout


def test_sweep_name_must_be_a_plain_name(tmp_path):
    """The name picks runs/tune/<name>: a path in it would write outside runs/tune."""
    p = tmp_path / "esc.toml"
    p.write_text(SWEEP.format(alg="LN_BOBYQA", maxeval=2, starts=1).replace('name = "small"',
                                                                           'name = "../../escape"'))
    r = run(p, cwd=tmp_path)
    assert r.returncode == 1 and "plain name" in r.stderr and str(p) in r.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["esc.toml"]


def test_resume_with_a_corrupt_baseline_names_the_file(tmp_path):
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    for text in ('{"nope": 1}', "not json", '{"flights": 3}'):
        (out / "baseline.json").write_text(text)
        r = run(sweep, "--out", out, "--resume")
        assert r.returncode == 1 and "baseline.json" in r.stderr and "Traceback" not in r.stderr, r.stderr
    (out / "history.csv").write_bytes(b"\xff\xfe garbage")
    (out / "baseline.json").unlink()
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "history.csv" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_held_out_baseline_that_fails_is_reported_and_the_run_kept(tmp_path):
    """Every baseline flight fails on the held-out seeds (too much pitch damping in their gusts):
    the comparison normalises by the tuning baseline and says so; best.toml, report.md and
    heldout.json are written (the run used to end in an error after all its evaluations, and a
    --resume failed the same way)."""
    (tmp_path / "gq3.toml").write_text("[controller.pivot]\ngain_q = 3.0\n")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('[sweep]\nbase = "gq3.toml"\nalgorithm = "LN_SBPLX"\nmaxeval = 2\n'
                     "tuning_seeds = [14, 28]\nheldout_seeds = [0, 3]\n"
                     '[params.theta]\npath = "controller.pivot.gain_theta"\nlower = 0.3\nupper = 3.0\nscale = "log"\n'
                     "[scenarios.pivot_takeoff]\nmetrics = { overshoot_deg = 1.0, handover_time = 1.0 }\n")
    out = tmp_path / "out"
    r = run(sweep, "--out", out, "--threads", "2")
    assert r.returncode == 0, r.stderr
    note = "every baseline flight on the held-out seeds [0, 3] fails"
    assert note in r.stdout and "tuning seeds [14, 28]" in r.stdout
    for f in ("best.toml", "report.md", "heldout.json", "convergence.png"):
        assert (out / f).is_file(), f
    held = json.loads((out / "heldout.json").read_text())["heldout"]
    assert held["normalised_by_tuning_baseline"] == ["pivot_takeoff"]
    assert held["baseline_failures"] == 2 and held["baseline_successes"] == [0]
    assert held["baseline_cost"] == 1.0
    # No successful baseline flight: no mean to show (null), not a mean of failed flights.
    assert held["baseline_means"][0][_core.METRIC_NAMES.index("handover_time")] is None
    assert note in (out / "report.md").read_text()
    assert note in (out / "best.toml").read_text()
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 0, r.stderr


def test_an_infeasible_best_is_marked_and_the_report_shows_base_and_initial(tmp_path):
    """No evaluation meets handover_time <= 0.01 s: stdout and best.toml say "(no feasible
    evaluation)"; the report's base column is the base value, next to the initial point."""
    text = SWEEP.format(alg="LN_COBYLA", maxeval=2, starts=1).replace(
        'scale = "log"', 'scale = "log"\ninitial = 1.0') + \
        '[constraints.fast]\nmetric = "handover_time"\nmax = 0.01\n'
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(text)
    out = tmp_path / "out"
    r = run(sweep, "--out", out)
    assert r.returncode == 0, r.stderr
    assert all(x["feasible"] == "0" for x in history(out / "history.csv"))
    assert "(no feasible evaluation)" in r.stdout
    header = [ln for ln in (out / "best.toml").read_text().splitlines() if ln.startswith("#")]
    assert any("(no feasible evaluation)" in ln for ln in header), header
    base_theta = _core.load_sweep(str(sweep)).params[1]["base"]
    assert base_theta != 1.0
    report = (out / "report.md").read_text()
    assert "| parameter | path | base | initial | tuned | bounds |" in report
    assert f"| theta | `controller.pivot.gain_theta` | {base_theta:.6g} | 1 |" in report


@pytest.mark.parametrize("stop, status", [(KeyboardInterrupt, 130), (SystemExit(143), None)])
def test_a_run_stopped_before_its_first_evaluation_leaves_nothing(tmp_path, monkeypatch, capsys, stop, status):
    """Ctrl-C (or SIGTERM, which exits through SystemExit) during the baseline flights: sweep.toml,
    sweep_base.toml and the directory the run made are removed, as after an error (they were kept:
    the cleanup caught Exception only); an existing --out keeps what it held."""
    from tiltsitter import cli, tune
    out = None

    class StoppedTuner:
        def __init__(self, sweep, threads):
            pass

        def baseline(self):
            assert (out / "sweep.toml").is_file() and (out / "sweep_base.toml").is_file()
            raise stop

    monkeypatch.setattr(tune, "Tuner", StoppedTuner)
    monkeypatch.setattr(cli, "_exit_on_sigterm", lambda: None)
    sweep = sweep_file(tmp_path)

    def tune_into(path):
        nonlocal out
        out = path
        argv = ["tune", str(sweep), "--out", str(path)]
        if status is None:
            with pytest.raises(SystemExit):
                cli.main(argv)
        else:
            assert cli.main(argv) == status
            assert "tiltsitter tune: interrupted" in capsys.readouterr().err

    tune_into(tmp_path / "new" / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.toml"]
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("x")
    tune_into(mine)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def edit_history(path, edits, keep=None):
    """Rewrites history.csv with edits {(data row index, column): text}; keeps the first `keep` data rows."""
    rows = list(csv.reader(io.StringIO(path.read_text())))
    for (i, col), text in edits.items():
        rows[1 + i][rows[0].index(col)] = text
    if keep is not None:
        rows = rows[:1 + keep]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    path.write_text(buf.getvalue())
    return rows


def test_resume_refuses_an_edited_cost_or_metric_at_its_own_line(tmp_path):
    """The replayed evaluations used to follow their recorded costs: an edited last cost (0.01) was
    accepted and reported as the best, an edited metric was accepted and written back, and an
    edited middle cost was refused at the NEXT line, blaming the sweep or the code. Every row's cost,
    means, constraints, failures and feasibility are now recomputed from its recorded flights."""
    sweep = sweep_file(tmp_path, maxeval=4, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    hist = out / "history.csv"
    full = hist.read_text()
    rows = history(hist)
    # Every flight is recorded: 1 scenario x 2 tuning seeds, all digits (they round-trip).
    for seed in (1, 2):
        assert f"pivot_takeoff.seed{seed}.overshoot_deg" in rows[0]
    recs = read_history(_core.load_sweep(str(sweep)), hist)
    assert [len(r["flights"]) for r in recs] == [2] * 4
    cases = [
        ({(3, "cost"): "0.01"}, f"{hist}:5: cost = 0.01, but the recorded flights"),
        ({(1, "cost"): "0.5"}, f"{hist}:3: cost = 0.5, but the recorded flights"),
        ({(3, "pivot_takeoff.success"): "0.25"}, f"{hist}:5: pivot_takeoff.success = 0.25, but the recorded flights"),
        ({(2, "pivot_takeoff.handover_time"): "0.1"}, f"{hist}:4: pivot_takeoff.handover_time = 0.1, but"),
        ({(2, "failures"): "1"}, f"{hist}:4: failures = 1, but the recorded flights"),
        # A flight edited alone: its row's cost no longer follows.
        ({(2, "pivot_takeoff.seed2.overshoot_deg"): "0.001"}, f"{hist}:4: cost = {rows[2]['cost']}, but"),
        # Values no flight gives are refused by their rule.
        ({(3, "pivot_takeoff.seed1.success"): "0.5"}, f"{hist}:5: pivot_takeoff.seed1.success = 0.5: must be 0 or 1"),
        ({(3, "pivot_takeoff.seed2.progress"): "1.5"}, f"{hist}:5: pivot_takeoff.seed2.progress = 1.5: must be in [0, 1]"),
        ({(1, "pivot_takeoff.seed1.saturation_any"): "-0.1"}, "pivot_takeoff.seed1.saturation_any = -0.1: must be in [0, 1]"),
        ({(1, "pivot_takeoff.seed1.pos_error_rms"): "-1.0"}, f"{hist}:3: pivot_takeoff.seed1.pos_error_rms = -1.0: must be >= 0"),
        ({(1, "pivot_takeoff.seed1.energy"): "nan"}, f"{hist}:3: pivot_takeoff.seed1.energy = nan: must be finite"),
    ]
    for edits, words in cases:
        hist.write_text(full)
        edit_history(hist, edits)
        edited = hist.read_text()
        r = run(sweep, "--out", out, "--resume")
        assert r.returncode == 1 and words in r.stderr and "Traceback" not in r.stderr, (edits, r.stderr)
        assert hist.read_text() == edited  # refused before anything is rewritten
    # A consistent state (the last rows removed) still resumes and ends as the uninterrupted run.
    hist.write_text(full)
    edit_history(hist, {}, keep=2)
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert without_wall_time(history(hist)) == without_wall_time(rows)


def test_resume_refuses_the_history_of_a_sweep_with_other_weights(tmp_path):
    """Same parameters, scenario and seeds, other metric weights: the header and the baseline are the
    same, and the foreign history used to be replayed (another result than an uninterrupted run)."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    sa = sweep_file(a, maxeval=3, alg="LN_SBPLX")
    sb = b / "sweep.toml"
    sb.write_text(sa.read_text().replace("overshoot_deg = 1.0", "overshoot_deg = 5.0"))
    assert sb.read_text() != sa.read_text()
    assert run(sa, "--out", a / "out").returncode == 0
    assert run(sb, "--out", b / "out").returncode == 0
    hist = b / "out" / "history.csv"
    hist.write_text((a / "out" / "history.csv").read_text())
    r = run(sb, "--out", b / "out", "--resume")
    assert r.returncode == 1, r.stderr
    # The first point is the baseline (cost 1 under any weights); the second is refused.
    assert f"{hist}:3: cost = " in r.stderr and "under this sweep's weights" in r.stderr, r.stderr
    assert "comes from another sweep" in r.stderr


def test_resume_refuses_rows_the_sweep_does_not_make(tmp_path):
    """A row with evaluation 999 or -5 (or feasible = 2) used to be kept in the rewritten history.csv
    and plotted in convergence.png, with a cost the run never made."""
    sweep = sweep_file(tmp_path, maxeval=3, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    hist = out / "history.csv"
    full = hist.read_text()
    lines = full.splitlines(True)
    cols = lines[0].rstrip("\n").split(",")
    for ev in ("999", "-5", "3"):  # maxeval = 3: evaluations 0, 1, 2
        cells = lines[-1].rstrip("\n").split(",")
        cells[cols.index("eval")] = ev
        hist.write_text(full + ",".join(cells) + "\n")
        edited = hist.read_text()
        r = run(sweep, "--out", out, "--resume")
        assert r.returncode == 1, r.stderr
        assert f"{hist}:5: eval = {ev}: not an evaluation of this sweep" in r.stderr, r.stderr
        assert hist.read_text() == edited and not [p for p in out.iterdir() if p.name.startswith(".")]
    hist.write_text(full)
    edit_history(hist, {(2, "feasible"): "2"})
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and f"{hist}:4: feasible = '2': must be 0 or 1" in r.stderr, r.stderr
    # A deleted row is flown again, and the history ends as the uninterrupted run's (in order).
    hist.write_text(lines[0] + lines[1] + lines[3])
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert without_wall_time(history(hist)) == without_wall_time(list(csv.DictReader(io.StringIO(full))))


def test_resume_refuses_a_history_without_the_flights(tmp_path):
    """A history.csv written before the flights were recorded cannot be checked: refused, saying why."""
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    rows = list(csv.reader(io.StringIO((out / "history.csv").read_text())))
    keep = [i for i, c in enumerate(rows[0]) if ".seed" not in c]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([[r[i] for i in keep] for r in rows])
    (out / "history.csv").write_text(buf.getvalue())
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "did not record the flights" in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["flights"].__setitem__(0, 5), "flights[0] = 5: must be a list of 13 numbers"),
    (lambda d: d["flights"][1].pop(), "flights[1] = [1.0"),
    (lambda d: d["flights"][1].__setitem__(2, "0.3"), 'flights[1][2] (pos_error_rms) = "0.3": must be a number'),
    (lambda d: d["flights"][0].__setitem__(0, None), "flights[0][0] (success) = null: must be a number"),
    (lambda d: d.clear() or d.update({"x": [1]}), "KeyError"),
])
def test_resume_refuses_a_baseline_json_of_another_shape(tmp_path, edit, words):
    """flights[0] = 5 in baseline.json used to crash --resume with a TypeError traceback."""
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    doc = json.loads((out / "baseline.json").read_text())
    edit(doc)
    (out / "baseline.json").write_text(json.dumps(doc))
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"{out / 'baseline.json'}: not a baseline written by tune" in r.stderr and words in r.stderr, r.stderr
    (out / "baseline.json").write_text("[1, 2]")
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "a JSON list, not an object" in r.stderr, r.stderr


def _fifo(path):
    os.mkfifo(path)


def _link_to_directory(path):
    (path.parent.parent / "elsewhere").mkdir()
    path.symlink_to(path.parent.parent / "elsewhere")


@pytest.mark.parametrize("taken, make, what", [
    ("convergence.png", os.mkdir, "is a directory"),
    ("best.toml", os.mkdir, "is a directory"),
    ("report.md", os.mkdir, "is a directory"),
    ("heldout.json", os.mkdir, "is a directory"),
    ("history.csv", os.mkdir, "is a directory"),
    ("baseline.json", os.mkdir, "is a directory"),
    ("sweep.toml", os.mkdir, "is a directory"),
    ("best.toml", _fifo, "is a named pipe (FIFO)"),
    ("report.md", _link_to_directory, "is a symbolic link to a directory"),
])
def test_an_output_name_that_is_no_file_is_refused_before_any_flight(tmp_path, taken, make, what):
    """`DIR/convergence.png/` (or best.toml/, report.md/, heldout.json/ ...) used to be found after every
    evaluation and the held-out flights, leaving .convergence.png.tmp.png (or history.csv and part of
    the results) behind; a pipe there blocked the run at its end."""
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    out.mkdir()
    make(out / taken)
    r = run(sweep, "--out", out, timeout=60)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"--out {str(out)!r}: {str(out / taken)!r} {what}, where the output file {taken} goes" in r.stderr, r.stderr
    assert "tuning" not in r.stdout and "[tune] eval" not in r.stderr  # before any flight
    assert sorted(p.name for p in out.iterdir()) == [taken]
    # A resume checks the same names before it reads or flies anything.
    r = run(sweep, "--out", out, "--resume", timeout=60)
    assert r.returncode == 1 and f"{str(out / taken)!r} {what}" in r.stderr, r.stderr
    assert sorted(p.name for p in out.iterdir()) == [taken]


def test_a_link_to_a_file_and_a_dangling_link_are_written_through(tmp_path):
    """Only names the run cannot write are refused: best.toml as a link to a file is replaced through
    the link, a dangling report.md link creates the file it names."""
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "kept.toml").write_text("old")
    (out / "best.toml").symlink_to(tmp_path / "kept.toml")
    (out / "report.md").symlink_to(tmp_path / "made.md")
    r = run(sweep, "--out", out)
    assert r.returncode == 0, r.stderr
    assert (out / "best.toml").is_symlink() and "[controller" in (tmp_path / "kept.toml").read_text()
    assert (tmp_path / "made.md").read_text().startswith("# Tuning report")


def _records(n):
    return [{"cost": 1.0 / (i + 1), "feasible": True} for i in range(n)]


@pytest.mark.parametrize("stop", [OSError(28, "No space left on device"), KeyboardInterrupt(), SystemExit(143)])
def test_a_convergence_plot_that_fails_leaves_no_temporary_file(tmp_path, monkeypatch, stop):
    """A save that fails part-way (a full disk) or is stopped (Ctrl-C; SIGTERM exits through SystemExit)
    used to leave .convergence.png.tmp.png; an existing convergence.png is kept as it was."""
    from matplotlib.figure import Figure
    from tiltsitter import tune

    def failing_savefig(self, fname, **kw):
        with open(fname, "wb") as f:
            f.write(b"\x89PNG half")
        raise stop

    monkeypatch.setattr(Figure, "savefig", failing_savefig)
    (tmp_path / "convergence.png").write_bytes(b"earlier plot")
    with pytest.raises(type(stop)):
        tune._plot_convergence(_records(3), tmp_path / "convergence.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["convergence.png"]
    assert (tmp_path / "convergence.png").read_bytes() == b"earlier plot"


def test_a_convergence_plot_whose_name_is_taken_meanwhile_leaves_no_temporary_file(tmp_path):
    """A directory made at convergence.png during the run: the rename fails, and the temporary file
    it would have replaced it with is removed."""
    from tiltsitter import tune
    (tmp_path / "convergence.png").mkdir()
    with pytest.raises(OSError):
        tune._plot_convergence(_records(3), tmp_path / "convergence.png")
    assert [p.name for p in tmp_path.iterdir()] == ["convergence.png"]
    tune._plot_convergence(_records(3), tmp_path / "plot.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["convergence.png", "plot.png"]


@pytest.mark.parametrize("column, text, words", [
    ("eval", "99999999999999999999", "eval = 99999999999999999999: not an evaluation of this sweep"),
    ("start", "99999999999999999999", "start = 99999999999999999999: not a start of this sweep (starts = 1)"),
    ("failures", "99999999999999999999", "failures = 99999999999999999999: the count of failed flights"),
    ("eval", "1.0", "eval = '1.0': not an evaluation of this sweep"),
    ("start", "", "start = '': not a start of this sweep"),
    ("failures", "1.0", "failures = '1.0': the count of failed flights"),
    ("failures", "-1", "failures = -1: the count of failed flights"),
    ("failures", "3", "failures = 3: the count of failed flights (of 2 per evaluation"),
    ("q", "abc", "q = 'abc': must be a number as tune writes it"),
    ("cost", "1_0", "cost = '1_0': must be a number as tune writes it"),
])
def test_resume_refuses_a_history_cell_that_is_no_number_of_its_column_before_any_flight(tmp_path, column,
                                                                                      text, words):
    """eval, start or failures = 99999999999999999999 used to end in a RuntimeError traceback ('Unable to
    cast Python instance') after the baseline had been flown again, and 1.0 in 'invalid literal for
    int()' naming no column."""
    sweep = sweep_file(tmp_path, maxeval=2, alg="LN_SBPLX")
    out = tmp_path / "out"
    assert run(sweep, "--out", out).returncode == 0
    hist = out / "history.csv"
    edit_history(hist, {(1, column): text})
    edited = hist.read_text()
    r = run(sweep, "--out", out, "--resume")
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"{hist}:3: {words}" in r.stderr, r.stderr
    if column in ("eval", "start", "failures"):
        rule = {"eval": "[0, 1]", "start": "[0, 0]", "failures": "[0, 2]"}[column]
        assert f"must be an integer in {rule}" in r.stderr, r.stderr
    assert "tuning" not in r.stdout  # refused before the baseline is flown
    assert hist.read_text() == edited


def test_a_directory_name_too_long_is_refused_before_anything_is_made(tmp_path):
    """A [sweep] name too long for a file name (no --out: runs/tune/<name>): runs/ and runs/tune/ were
    made and left behind, the error coming when the directory itself was made."""
    p = tmp_path / "long.toml"
    p.write_text(SWEEP.format(alg="LN_BOBYQA", maxeval=2, starts=1).replace('name = "small"',
                                                                           f'name = "{"a" * 300}"'))
    for existing in ([], ["runs"], ["runs", "runs/tune"]):
        for d in existing:
            (tmp_path / d).mkdir(exist_ok=True)
        r = run(p, cwd=tmp_path)
        assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
        assert f"the directory name '{'a' * 37}...' is 300 bytes long; a file name there is at most" in r.stderr
        assert "tuning" not in r.stdout
        assert sorted(str(x.relative_to(tmp_path)) for x in tmp_path.rglob("*")) == sorted(["long.toml"] + existing)


def test_a_failed_mkdir_removes_the_directories_the_run_made(tmp_path, monkeypatch, capsys):
    """--out new/deeper/out where out cannot be made once its parents are (a full disk): new/ and
    deeper/ were left behind (the removal started at out, which was never made, and stopped there);
    a directory that was there before is kept."""
    import errno
    from tiltsitter import cli
    monkeypatch.setattr(cli, "_exit_on_sigterm", lambda: None)
    sweep = sweep_file(tmp_path)
    real_mkdir = os.mkdir

    def mkdir(path, *a, **kw):
        if os.path.basename(path) == "out" and os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real_mkdir(path, *a, **kw)

    monkeypatch.setattr(os, "mkdir", mkdir)
    for existing in ([], ["new"]):
        for d in existing:
            real_mkdir(tmp_path / d)
        assert cli.main(["tune", str(sweep), "--out", str(tmp_path / "new" / "deeper" / "out")]) == 1
        assert "No space left on device" in capsys.readouterr().err
        assert sorted(str(x.relative_to(tmp_path)) for x in tmp_path.rglob("*")) == sorted(["sweep.toml"] + existing)

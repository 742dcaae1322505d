"""The command line: real runs, outputs and errors."""
import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import tiltsitter
from tiltsitter import cli
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run(*args):
    return subprocess.run([sys.executable, "-m", "tiltsitter", *args], capture_output=True, text=True)


def test_fly_writes_log_summary_and_plots(tmp_path):
    out = tmp_path / "fly"
    r = run("fly", "pivot_takeoff", "--out", str(out), "--seed", "3", "--wind", "paper_outdoor")
    assert r.returncode == 0, r.stderr
    assert "pivot take-off" in r.stdout and "success" in r.stdout
    rows = list(csv.DictReader(open(out / "log.csv")))
    assert len(rows) > 300
    assert all(math.isfinite(float(rows[-1][k])) for k in ("p_N", "p_D", "pitch", "act_thrust_L", "ref_pitch"))
    phases = {int(float(r["phase"])) for r in rows}
    assert {0, 1, 2, 3} <= phases  # ground, spool, pivot take-off, flight
    s = json.loads((out / "summary.json").read_text())
    assert s["seed"] == 3 and s["wind"] == "paper_outdoor" and s["scenario"] == "pivot_takeoff"
    assert s["success"] and s["pivot"]["handover_time_s"] > 0
    for png in ("track.png", "attitude.png", "actuators.png"):
        assert (out / png).stat().st_size > 10000


def test_fly_reports_sideslip_and_logs_the_wind_estimate(tmp_path):
    """Forward flight in the gusty crosswind: the summary names the sideslip, the log has the guidance's
    wind estimate, which after the zig-zag's heading changes is near the wind the aircraft met."""
    out = tmp_path / "zz"
    r = run("fly", "roll_zigzag", "--out", str(out), "--seed", "2", "--wind", "paper_outdoor")
    assert r.returncode == 0, r.stderr
    assert "sideslip" in r.stdout
    s = json.loads((out / "summary.json").read_text())
    ff = s["forward_flight"]
    assert ff["samples"] > 1000 and 0 < ff["sideslip_mean_deg"] < 8.0 and ff["sideslip_mean_deg"] <= ff["sideslip_max_deg"]
    rows = list(csv.DictReader(open(out / "log.csv")))
    t = [float(x["t"]) for x in rows]
    last = [x for x, ti in zip(rows, t) if ti > t[-1] - 10.0]
    for k in ("N", "E"):
        true_mean = sum(float(x["wind_" + k]) for x in last) / len(last)
        assert abs(float(rows[-1]["wind_est_" + k]) - true_mean) < 2.0, k


def test_fly_keeps_the_wind_of_the_params_file(tmp_path):
    # hover's default wind is paper_outdoor; a [wind] table in --params replaces it, --wind both.
    w = tmp_path / "w.toml"
    w.write_text('[wind]\npreset = "custom"\nmean_speed = 3.0\nfrom_direction_deg = 270.0\n')
    for extra, east in (([], 3.0), (["--wind", "calm"], 0.0)):
        out = tmp_path / f"fly{len(extra)}"
        r = run("fly", "hover", "--params", str(w), "--out", str(out), *extra)
        assert r.returncode == 0, r.stderr
        rows = list(csv.DictReader(open(out / "log.csv")))
        assert all(float(row["wind_E"]) == pytest.approx(east, abs=1e-9) for row in rows)
        s = json.loads((out / "summary.json").read_text())
        assert s["wind"] == ("calm" if extra else f"[wind] of {w}")
    # a file without a wind table keeps the scenario's default
    p = tmp_path / "p.toml"
    p.write_text("[mass]\nmass = 0.5\n")
    out = tmp_path / "fly_p"
    r = run("fly", "climb_descent", "--params", str(p), "--out", str(out))
    assert r.returncode == 0, r.stderr
    row = next(csv.DictReader(open(out / "log.csv")))
    assert float(row["wind_N"]) < -2.0  # north_4: from the north, blowing south
    assert json.loads((out / "summary.json").read_text())["wind"] == "scenario default (north_4)"  # which one
    assert "(wind scenario default (north_4), seed 0)" in r.stdout


def test_scenarios_lists_the_builtins():
    r = run("scenarios")
    assert r.returncode == 0
    for name in ("mission", "pivot_takeoff", "hover", "climb_descent", "sharp_turn"):
        assert name in r.stdout
    # one line per scenario, the descriptions in one column whatever the name's length
    lines = r.stdout.splitlines()
    starts = {len(line) - len(line.lstrip()[len(line.split()[0]):].lstrip()) for line in lines}
    assert len(lines) >= 10 and len(starts) == 1, lines


@pytest.mark.parametrize("args, needle", [
    (["fly", "--seed", "-1"], "--seed"),
    (["fly", "loop_the_loop"], "loop_the_loop"),
    (["fly", "--controller", "x"], "--controller"),
    (["fly", "--wind", "tornado"], "--wind"),
    (["fly", "--params", "/nonexistent.toml"], "no such file"),
    (["effectiveness", "--pitch-deg", "500"], "--pitch-deg"),
    (["effectiveness", "--airspeed", "nan"], "--airspeed"),
    (["effectiveness", "--airspeed", "1e308"], "[0, 100] m/s"),
    (["windtunnel", "--airspeed", "1e308"], "[0, 100] m/s"),
    # no abbreviations: a prefix of an option is an unknown option, not that option
    (["fly", "--see", "1"], "unrecognized arguments: --see"),
    (["effectiveness", "--air", "3"], "unrecognized arguments: --air"),
    (["reproduce", "--qu"], "unrecognized arguments: --qu"),
])
def test_bad_flags_exit_nonzero(args, needle, tmp_path):
    r = run(*args, *(["--out", str(tmp_path / "o")] if args[0] == "fly" else []))
    assert r.returncode != 0
    assert needle in r.stderr
    assert not (tmp_path / "o").exists()


def test_bad_params_file_names_file_key_value_rule(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[mass]\nmass = -0.2\n")
    out = tmp_path / "o"
    r = run("fly", "--params", str(bad), "--out", str(out))
    assert r.returncode == 1
    assert "bad.toml" in r.stderr and "mass.mass" in r.stderr and "-0.2" in r.stderr and "> 0" in r.stderr
    assert not out.exists()
    bad.write_text("[rotor]\nbogus = 1\n")
    r = run("effectiveness", "--params", str(bad))
    assert r.returncode == 1 and "rotor.bogus: unknown key" in r.stderr


def test_partial_params_override_changes_flight(tmp_path):
    heavy = tmp_path / "heavy.toml"
    heavy.write_text("[mass]\nmass = 0.6\n")
    cfg = tiltsitter.load_config(heavy)
    G, thrust = tiltsitter.effectiveness(cfg)
    G0, thrust0 = tiltsitter.effectiveness(tiltsitter.SimConfig())
    assert thrust > thrust0 * 1.15


def test_effectiveness_prints_targets():
    r = run("effectiveness")
    assert r.returncode == 0, r.stderr
    assert "target" in r.stdout and "tilt_L -> q" in r.stdout
    r = run("effectiveness", "--airspeed", "16", "--pitch-deg", "-80")
    assert r.returncode == 0 and "G_E25" in r.stdout
    # Upright at 16 m/s no thrust balances the drag: no trim point, so no effectiveness is printed.
    r = run("effectiveness", "--airspeed", "16", "--pitch-deg", "0")
    assert r.returncode == 1 and "no trim" in r.stderr and r.stdout == "", (r.stdout, r.stderr)


def test_windtunnel_outputs(tmp_path):
    out = tmp_path / "wt"
    r = run("windtunnel", "--out", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out / "windtunnel.csv")))
    assert len(rows) == 2 * 4 * 7
    assert (out / "windtunnel.png").stat().st_size > 10000


def test_output_directory_is_all_or_nothing_and_never_empty(tmp_path):
    """An output file whose name is taken by a directory is refused before the work (it used to be
    found after it, leaving the results in a hidden directory); --out '' is refused."""
    out = tmp_path / "wt"
    (out / "windtunnel.png").mkdir(parents=True)
    r = run("windtunnel", "--out", str(out))
    assert r.returncode == 1 and "is a directory, where the output file windtunnel.png goes" in r.stderr, r.stderr
    assert "written to" not in r.stdout
    assert sorted(p.name for p in out.iterdir()) == ["windtunnel.png"] and (out / "windtunnel.png").is_dir()
    for cmd in (["windtunnel"], ["fly", "hover"]):
        r = run(*cmd, "--out", "")
        assert r.returncode == 1 and "--out '': must name a directory" in r.stderr, r.stderr
    r = run("reproduce", "pivot", "--quick", "--jobs", "300", "--out", str(tmp_path / "r"))
    assert r.returncode == 1 and "--jobs = 300: must be in [1, 256]" in r.stderr and not (tmp_path / "r").exists()


@pytest.mark.parametrize("cmd, taken", [
    (["fly", "hover"], "log.csv"),
    (["fly", "hover"], "actuators.png"),
    (["reproduce", "windtunnel", "--quick"], "report.md"),
    (["reproduce", "windtunnel", "--quick"], "windtunnel.png"),
    (["reproduce", "pivot", "--quick"], "pivot.png"),
    (["calibrate", str(ROOT / "experiments/calibration/modeling_targets.toml")], "fitted.toml"),
])
def test_an_output_name_taken_by_a_directory_is_refused_before_the_work(cmd, taken, tmp_path):
    """It used to be found after the whole run, which then exited 1 leaving .tiltsitter-partial-*."""
    out = tmp_path / "o"
    (out / taken).mkdir(parents=True)
    r = run(*cmd, "--out", str(out))
    assert r.returncode == 1, r.stderr
    assert f"--out {str(out)!r}: {str(out / taken)!r} is a directory, where the output file {taken} goes" in r.stderr
    assert "flying" not in r.stdout and "reproduce:" not in r.stdout and "Traceback" not in r.stderr
    assert [p.name for p in out.iterdir()] == [taken]


@pytest.mark.parametrize("cmd", [["fly", "hover"], ["windtunnel"]])
def test_an_output_directory_name_too_long_is_refused_before_the_work(cmd, tmp_path):
    """--out runs/x/<300 characters>: the flight ran first and the error came when the directory was
    made after it (the directories made on the way were removed)."""
    out = tmp_path / "runs" / "x" / ("a" * 300)
    r = run(*cmd, "--out", str(out))
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"the directory name '{'a' * 37}...' is 300 bytes long; a file name there is at most" in r.stderr
    assert "flying" not in r.stdout and "written to" not in r.stdout
    assert list(tmp_path.iterdir()) == []


def test_reproduce_names_every_figure_it_writes():
    """The names refused up front are the figures the experiments write."""
    import inspect
    import re
    from tiltsitter import reproduce as rp
    for cls in rp.EXPERIMENTS.values():
        written = set(re.findall(r'"([A-Za-z0-9_]+\.png)"', inspect.getsource(cls)))
        assert written == set(cls.figures), cls.name


def test_a_clash_found_when_the_results_are_moved_leaves_nothing(tmp_path, monkeypatch):
    """A name taken while the command ran: nothing is moved and the results are removed (they used to
    stay in the hidden directory)."""
    out = tmp_path / "o"
    with pytest.raises(cli.UserError, match="nothing was written"):
        with cli._OutputDir(out, ["a.csv"]) as tmp:
            (tmp / "a.csv").write_text("1")
            (tmp / "b.csv").write_text("2")
            (out / "b.csv").mkdir()
    assert [p.name for p in out.iterdir()] == ["b.csv"]
    # A rename that fails (a full disk, an immutable earlier file): every step is undone, so the
    # directory keeps the earlier run's files and no new one (a failure half-way used to leave the
    # results moved so far beside the earlier files they did not replace).
    (out / "a.csv").write_text("old")
    (out / "c.csv").write_text("old c")
    real_replace = cli.os.replace
    for fail_at in range(1, 5):  # 1, 2: moving the earlier a.csv, c.csv aside; 3, 4: the results in
        calls = []

        def replace(src, dst):
            calls.append(src)
            if len(calls) == fail_at:
                raise OSError(28, "No space left on device")
            real_replace(src, dst)

        monkeypatch.setattr(cli.os, "replace", replace)
        with pytest.raises(cli.UserError, match=r"cannot move the results into place \(No space left on device\): "
                                                r"nothing was changed"):
            with cli._OutputDir(out, ["a.csv"]) as tmp:
                (tmp / "a.csv").write_text("1")
                (tmp / "c.csv").write_text("2")
        assert sorted(p.name for p in out.iterdir()) == ["a.csv", "b.csv", "c.csv"], fail_at
        assert (out / "a.csv").read_text() == "old" and (out / "c.csv").read_text() == "old c"
    monkeypatch.setattr(cli.os, "replace", real_replace)
    (out / "b.csv").rmdir()
    with cli._OutputDir(out, ["a.csv"]) as tmp:  # and without a failure the results replace them
        (tmp / "a.csv").write_text("1")
        (tmp / "c.csv").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["a.csv", "c.csv"]
    assert (out / "a.csv").read_text() == "1" and (out / "c.csv").read_text() == "2"


def test_airframe_roundtrip(tmp_path):
    p = tmp_path / "af.toml"
    assert run("airframe", "--write", str(p)).returncode == 0
    cfg = tiltsitter.load_config(p)
    assert cfg.mass == tiltsitter.SimConfig().mass


def test_step_rejects_bad_actions():
    sim = tiltsitter.Simulator(tiltsitter.SimConfig())
    with pytest.raises(ValueError, match="shape"):
        sim.step(np.zeros(5))
    with pytest.raises(ValueError, match="thrust_L"):
        sim.step(np.array([0, 0, np.nan, 0, 0, 0.0]))


def test_out_writes_into_an_existing_directory_and_keeps_other_files(tmp_path):
    """--out is a directory the results go into: files of other names stay (it used to be replaced
    whole, deleting what it held), same-named outputs are replaced, no temporary directory is left."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("keep me")
    (out / "windtunnel.csv").write_text("old")
    r = run("windtunnel", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "thesis.tex").read_text() == "keep me"
    assert (out / "windtunnel.csv").read_text() != "old" and (out / "windtunnel.png").is_file()
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex", "windtunnel.csv", "windtunnel.png"]
    # "." from inside a directory: the current directory, nothing else touched
    sub = tmp_path / "cwd"
    sub.mkdir()
    (sub / "notes.txt").write_text("x")
    r = subprocess.run([sys.executable, "-m", "tiltsitter", "windtunnel", "--out", "."], cwd=sub,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in sub.iterdir()) == ["notes.txt", "windtunnel.csv", "windtunnel.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cwd", "mine"]


def test_out_that_cannot_be_a_directory_fails_before_the_work(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    r = run("fly", "hover", "--out", str(f))
    assert r.returncode == 1 and "exists and is not a directory" in r.stderr and "Traceback" not in r.stderr
    assert "flying" not in r.stdout  # refused before the flight
    assert f.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    r = run("windtunnel", "--out", str(f / "sub"))
    assert r.returncode == 1 and "not a directory" in r.stderr and "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_a_directory_is_not_a_params_file(tmp_path):
    d = tmp_path / "adir"
    d.mkdir()
    r = run("fly", "hover", "--params", str(d), "--out", str(tmp_path / "o"))
    assert r.returncode != 0 and "is a directory" in r.stderr
    r = run("calibrate", str(ROOT / "experiments/calibration/modeling_targets.toml"), "--params", str(d),
            "--out", str(tmp_path / "c"))
    assert r.returncode == 1 and "is a directory" in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]


def test_fly_takes_the_controller_of_the_params_file_and_accepts_a_bom(tmp_path):
    p = tmp_path / "e.toml"
    p.write_bytes(b"\xef\xbb\xbf" + b'[controller]\nvariant = "e"\n')
    out = tmp_path / "o"
    r = run("fly", "hover", "--params", str(p), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["controller"] == "e"
    assert "with the E controller" in r.stdout
    r = run("fly", "hover", "--params", str(p), "--controller", "tr", "--out", str(out))  # the flag wins
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["controller"] == "tr"


def test_a_diverging_estimate_does_not_hang_the_flight(tmp_path):
    """An absurd accelerometer noise makes the attitude estimate diverge to huge angles; wrapping
    them used to loop ~angle / 2 pi times (the flight never ended and ignored Ctrl-C)."""
    p = tmp_path / "noisy.toml"
    p.write_text("[sensors.accel]\nnoise_sigma = 1e15\n")
    r = subprocess.run([sys.executable, "-m", "tiltsitter", "fly", "hover", "--params", str(p), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr


def test_sigterm_during_a_flight_leaves_no_partial_output(tmp_path):
    import signal
    import time
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "tiltsitter", "fly", "mission", "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in p.stdout:  # wait until the flight runs
        if "t =" in line:
            break
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=120)
    assert p.returncode == 128 + signal.SIGTERM
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_misleading_messages_name_the_real_cause(tmp_path):
    """A section given as a value, a directory for a file, a file for a directory, an empty --name:
    each message says what is wrong with that input (they used to say "unknown key", "no such
    file", "does not exist" or blame the parameter file)."""
    p = tmp_path / "p.toml"
    p.write_text("mass = 1\n")
    r = run("fly", "hover", "--params", str(p), "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "mass: is a section: must be a table ([mass])" in r.stderr, r.stderr
    r = run("reproduce", "pivot", "--quick", "--params", str(tmp_path), "--out", str(tmp_path / "r"))
    assert r.returncode == 1 and "is a directory, not a file" in r.stderr, r.stderr
    r = run("export", str(tmp_path), "-o", str(tmp_path / "x.xml"))
    assert r.returncode == 1 and "PARAMS" in r.stderr and "is a directory, not a file" in r.stderr, r.stderr
    (tmp_path / "afile").write_text("")
    r = run("export", "-o", str(tmp_path / "afile" / "x.xml"))
    assert r.returncode == 1 and "is a file, not a directory" in r.stderr, r.stderr
    r = run("export", "--name", "", "-o", str(tmp_path / "x.xml"))
    assert r.returncode == 1 and "--name = ''" in r.stderr and "defaults" not in r.stderr, r.stderr
    assert not (tmp_path / "x.xml").exists() and not (tmp_path / "o").exists() and not (tmp_path / "r").exists()


def test_ctrl_c_says_interrupted_and_leaves_nothing(tmp_path):
    """SIGINT during a run: exit 130, one line on stderr (it used to print a traceback), no output."""
    import signal
    import time
    out = tmp_path / "r"
    p = subprocess.Popen([sys.executable, "-m", "tiltsitter", "reproduce", "--quick", "--jobs", "1", "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for _ in range(200):  # until the first flight has been reported
        time.sleep(0.05)
        if (out.exists() and any(out.iterdir())) or p.poll() is not None:
            break
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert err.strip().endswith("tiltsitter reproduce: interrupted") and "Traceback" not in err, err
    assert not out.exists()



def _subcommand_options():
    import argparse
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sp in sub.choices.items():
        for a in sp._actions:
            if a.option_strings and a.nargs is None and not isinstance(a, argparse._HelpAction):
                yield name, a


def test_every_option_that_takes_a_value_may_be_given_once():
    options = list(_subcommand_options())
    assert len(options) > 25
    assert [(n, a.option_strings) for n, a in options if not isinstance(a, cli.Once)] == []


@pytest.mark.parametrize("args, needle", [
    (["export", "--params", "a.toml", "--params", "b.toml", "-o", "o.xml"], "--params given twice: 'a.toml', then 'b.toml'"),
    (["export", "-o", "a.xml", "--output", "b.xml"], "-o/--output given twice (as -o, then as --output): 'a.xml', then 'b.xml'"),
    (["import-airframe", "x.xml", "-o", "a.toml", "-o", "b.toml"], "-o/--output given twice: 'a.toml', then 'b.toml'"),
    (["fly", "--seed", "1", "--seed", "2"], "--seed given twice: '1', then '2'"),
    (["fly", "--params", "a.toml", "--params", "b.toml"], "--params given twice: 'a.toml', then 'b.toml'"),
    (["fly", "--out", "o1", "--out", "o2"], "--out given twice: 'o1', then 'o2'"),
    (["effectiveness", "--pitch-deg=-8", "--pitch-deg=3"], "--pitch-deg given twice: '-8', then '3'"),
    (["windtunnel", "--airspeed", "10", "--airspeed", "12"], "--airspeed given twice: '10', then '12'"),
    (["airframe", "--write", "a.toml", "--write", "b.toml"], "--write given twice"),
    (["tune", "s.toml", "--threads", "1", "--threads", "2"], "--threads given twice: '1', then '2'"),
    (["calibrate", "t.toml", "--maxeval", "5", "--maxeval", "6"], "--maxeval given twice: '5', then '6'"),
    (["reproduce", "--jobs", "1", "--jobs", "2"], "--jobs given twice: '1', then '2'"),
])
def test_an_option_given_twice_is_refused(args, needle, tmp_path, monkeypatch, capsys):
    """The last one used to win silently (docs/paparazzi.md: status 1)."""
    monkeypatch.chdir(tmp_path)
    for name in ("a.toml", "b.toml"):
        (tmp_path / name).write_text("")
    assert cli.main(args) == 1
    err = capsys.readouterr().err
    assert f"tiltsitter {args[0]}: error: {needle}" in err and "give it once" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.toml", "b.toml"]


@pytest.mark.parametrize("args, flag, value", [
    (["fly", "--seed", "1_0"], "--seed", "1_0"),
    (["fly", "--seed", "\u0663"], "--seed", "\u0663"),  # ARABIC-INDIC DIGIT THREE
    (["fly", "--seed", " 1"], "--seed", " 1"),
    (["fly", "--seed", "1\n"], "--seed", "1\n"),
    (["fly", "--seed", "1.0"], "--seed", "1.0"),
    (["effectiveness", "--airspeed", "\uff11\uff16"], "--airspeed", "\uff11\uff16"),  # full-width 16
    (["effectiveness", "--pitch-deg=-8_3"], "--pitch-deg", "-8_3"),
    (["effectiveness", "--pitch-deg", " -8"], "--pitch-deg", " -8"),
    (["effectiveness", "--airspeed", "infinity"], "--airspeed", "infinity"),
    (["windtunnel", "--airspeed", "1_5"], "--airspeed", "1_5"),
    (["calibrate", "t.toml", "--maxeval", "1_0"], "--maxeval", "1_0"),
    (["calibrate", "t.toml", "--maxeval", "\u0663"], "--maxeval", "\u0663"),
    (["tune", "s.toml", "--threads", "1_0"], "--threads", "1_0"),
    (["tune", "s.toml", "--threads", "\uff12"], "--threads", "\uff12"),
    (["tune", "s.toml", "--dask", "local:\u0663"], "--dask", "local:\u0663"),
    (["reproduce", "windtunnel", "--jobs", "1_0"], "--jobs", "1_0"),
    (["reproduce", "windtunnel", "--jobs", "\u0662"], "--jobs", "\u0662"),
])
def test_numbers_on_the_command_line_are_plain_ascii_decimals(args, flag, value, tmp_path, monkeypatch, capsys):
    """int() and float() took "1_0" as 10, other scripts' digits and surrounding blanks."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / args[1]).write_text("") if args[1].endswith(".toml") else None
    before = sorted(tmp_path.iterdir())
    try:
        status = cli.main(args + (["--out", "o"] if args[0] in ("fly", "windtunnel", "reproduce") else []))
    except SystemExit as e:  # found by the argument parser
        status = e.code
    assert status in (1, 2)
    err = capsys.readouterr().err
    assert f"{flag} = {value!r}:" in err, err
    assert sorted(tmp_path.iterdir()) == before


def test_plain_decimals_are_taken():
    assert [cli._seed(t) for t in ("0", "007", "+3", "18446744073709551615")] == [0, 7, 3, 2 ** 64 - 1]
    airspeed = cli._nonneg_float("--airspeed", cli.MAX_AIRSPEED)
    assert [airspeed(t) for t in ("16", "16.", ".5", "1e1", "2.5E-1", "+0")] == [16, 16, 0.5, 10, 0.25, 0]
    assert [cli._pitch_deg(t) for t in ("-90", "-8.5", "45e0")] == [-90, -8.5, 45]
    from tiltsitter.calibrate import _maxeval
    from tiltsitter.dask_eval import parse_address
    from tiltsitter.tune import _positive_int
    assert _maxeval("500") == 500 and _positive_int("--threads", 256)("2") == 2
    assert parse_address("local:2") == ("local", 2) and parse_address("tcp://10.0.0.1:8786")[0] == "remote"


def test_paths_that_are_empty_or_not_regular_files_are_named_as_such(tmp_path, monkeypatch, capsys):
    """airframe --write '' said ".: is a directory"; --params /dev/stdin "no such file"; an empty
    --params, --dask or --algorithm was taken as not given."""
    import os
    monkeypatch.chdir(tmp_path)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    (tmp_path / "s.toml").write_text("")
    cases = [
        (["airframe", "--write", ""], "--write = '': is empty: must name a file"),
        (["airframe", "--write", str(tmp_path)], f"--write = {str(tmp_path)!r}: is a directory"),
        (["fly", "--params", "/dev/null", "--out", "o"], "--params = '/dev/null': is a character device, not a regular file"),
        (["fly", "--params", str(fifo), "--out", "o"], "is a named pipe (FIFO), not a regular file"),
        (["fly", "--params", "", "--out", "o"], "--params = '': is empty: must name a file"),
        (["effectiveness", "--params", "missing.toml"], "--params = 'missing.toml': no such file"),
        (["calibrate", "/dev/null"], "TARGETS = '/dev/null': is a character device"),
        (["calibrate", "s.toml", "--params", ""], "--params = '': is empty"),
        (["calibrate", "s.toml", "--algorithm", ""], "--algorithm = '': is empty"),
        (["tune", "/dev/null"], "SWEEP = '/dev/null': is a character device"),
        (["tune", "s.toml", "--dask", ""], "--dask = '': must be local:N"),
        (["reproduce", "windtunnel", "--params", "/dev/null", "--out", "o"], "--params = '/dev/null': is a character device"),
        (["reproduce", "windtunnel", "--params", "", "--out", "o"], "--params = '': is empty"),
    ]
    for args, needle in cases:
        try:
            status = cli.main(args)
        except SystemExit as e:  # found by the argument parser
            status = e.code
        err = capsys.readouterr().err
        assert status in (1, 2) and needle in err, (args, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe", "s.toml"]
    link = tmp_path / "dangling.toml"
    link.symlink_to(tmp_path / "nowhere.toml")
    assert cli.not_a_file(link) == "is a broken symbolic link"


@pytest.mark.parametrize("args, option", [
    ([b"airframe", b"--params", b"p\xff.toml"], "--params"),
    ([b"airframe", b"--write", b"w\xff.toml"], "--write"),
    ([b"export", b"-o", b"e\xff.xml"], "-o"),
    ([b"import-airframe", b"x\xff.xml", b"-o", b"i.toml"], "AIRFRAME"),
    ([b"calibrate", b"m\xff.toml"], "TARGETS"),
    ([b"tune", b"s\xff.toml"], "SWEEP"),
    ([b"fly", b"hover", b"--out", b"o\xff"], "--out"),
])
def test_a_file_name_that_is_not_utf8_is_refused_naming_the_option(tmp_path, args, option):
    """Such a name reached the bindings as surrogates, and every command ended in a TypeError
    traceback (which printed the whole text it was writing)."""
    (tmp_path / "p\udcff.toml").write_text("[wind]\n")  # the --params file exists
    r = subprocess.run([sys.executable, "-m", "tiltsitter", *args], cwd=tmp_path, capture_output=True)
    err = r.stderr.decode("utf-8", "replace")
    assert r.returncode == 1, err
    assert "Traceback" not in err
    assert option in err and "\\udcff" in err and "is not valid UTF-8" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p\udcff.toml"]


@pytest.mark.parametrize("signum, raised, status, word", [
    (15, RuntimeError("Error calling __set_name__ on '_lazy' instance"), 143, "terminated"),
    (2, AttributeError("'Forward' object has no attribute 'expr'"), 130, "interrupted"),
    (2, ValueError("half-imported module"), 130, "interrupted"),
])
def test_a_signal_that_surfaces_as_another_exception_is_reported_as_the_interruption(monkeypatch, capsys, signum,
                                                                                     raised, status, word):
    """SIGTERM or Ctrl-C arriving while a module is imported (the plots' lazy imports) can surface
    as another exception: it printed a traceback (exit 1) instead of the interruption's message and
    status."""
    def interrupted_command(args):
        cli._SIGNALLED.append(signum)  # what the installed handler records
        raise raised

    parser = cli.build_parser()
    for action in parser._actions:
        if isinstance(action, cli.argparse._SubParsersAction):
            action.choices["airframe"].set_defaults(func=interrupted_command)
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    monkeypatch.setattr(cli, "_exit_on_sigterm", lambda: None)
    assert cli.main(["airframe"]) == status
    err = capsys.readouterr().err
    assert err.strip() == f"tiltsitter airframe: {word}" and "Traceback" not in err


def test_a_move_whose_undo_fails_keeps_the_earlier_files_and_says_where(tmp_path, monkeypatch):
    """A rename that fails and an undo that fails too: the earlier file is kept in the hidden
    directory the message names (the undo used to stop at its first failure and the earlier file
    was then removed with the results)."""
    out = tmp_path / "o"
    out.mkdir()
    (out / "a.csv").write_text("old")
    real_replace = cli.os.replace
    calls = []

    def replace(src, dst):
        calls.append((Path(src).name, Path(dst).parent.name))
        if len(calls) in (2, 3):  # the result's move in fails, and so does putting a.csv back
            raise OSError(28, "No space left on device")
        real_replace(src, dst)

    monkeypatch.setattr(cli.os, "replace", replace)
    with pytest.raises(cli.UserError) as e:
        with cli._OutputDir(out, ["a.csv"]) as tmp:
            (tmp / "a.csv").write_text("new")
    monkeypatch.setattr(cli.os, "replace", real_replace)
    hidden = [p for p in out.iterdir() if p.name.startswith(".tiltsitter-previous-")]
    assert len(hidden) == 1 and (hidden[0] / "a.csv").read_text() == "old"
    assert f"nor put back the earlier a.csv: the earlier files are in {str(hidden[0])!r}" in str(e.value)
    assert sorted(p.name for p in out.iterdir()) == [hidden[0].name]


def test_ctrl_c_during_the_move_is_taken_after_it(tmp_path, monkeypatch):
    """Ctrl-C while the results replace the earlier files is held back until every name has changed
    hands: the directory then holds all the new files and no hidden directory (an interrupt between
    a rename and its bookkeeping used to leave an earlier file in a hidden directory and none in
    its place)."""
    import signal
    out = tmp_path / "o"
    out.mkdir()
    for name in ("a.csv", "b.csv"):
        (out / name).write_text("old")
    real_replace = cli.os.replace

    def replace(src, dst):
        real_replace(src, dst)
        os.kill(os.getpid(), signal.SIGINT)

    import os
    import threading
    import time
    # Another thread, as the engine's pools make: a process-directed signal may reach it rather
    # than the main thread, so blocking the main thread's signal mask would not hold it back.
    threading.Thread(target=time.sleep, args=(3,), daemon=True).start()
    monkeypatch.setattr(cli.os, "replace", replace)
    with pytest.raises(KeyboardInterrupt):
        with cli._OutputDir(out, ["a.csv"]) as tmp:
            (tmp / "a.csv").write_text("new")
            (tmp / "b.csv").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == ["a.csv", "b.csv"]
    assert all((out / n).read_text() == "new" for n in ("a.csv", "b.csv"))

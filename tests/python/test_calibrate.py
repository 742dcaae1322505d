"""`tiltsitter calibrate`: end to end on a tiny targets file, determinism, `fly --params` of the fit, bad input."""
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

import tiltsitter
from tiltsitter import targets

REPO = Path(__file__).resolve().parents[2]
ROWS = {"p": 0, "q": 1, "r": 2, "thrust": 3}

# Two free parameters, three hover targets, a short budget.
TINY = """\
[fit]
algorithm = "LN_BOBYQA"
maxeval = 60

[params.flap_efficiency]
path = "aero.flap_efficiency"
lower = 0.1
upper = 1.2

[params.jet_turning]
path = "aero.jet_turning"
lower = 0.1
upper = 1.0

[[targets]]
airspeed = 0.0
pitch_deg = 0.0
actuator = "elevon_L"
row = "q"
value = 13.1

[[targets]]
description = "hover elevon yaw"
airspeed = 0.0
pitch_deg = 0.0
actuator = "elevon_L"
row = "r"
value = 15.7
weight = 2.0

[[targets]]
airspeed = 0.0
pitch_deg = 0.0
actuator = "tilt_L"
row = "q"
value = 63.6
"""


def run(*args):
    return subprocess.run([sys.executable, "-m", "tiltsitter", *map(str, args)], capture_output=True, text=True)


def tiny(tmp_path, text=TINY, name="tiny.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def fitted_values(toml_text):
    """name -> value from the `# name (path) = value` header lines of fitted.toml."""
    return {m[1]: float(m[2]) for m in re.finditer(r"^# (\w+) \([\w.]+\) = (\S+)$", toml_text, re.M)}


def test_calibrate_writes_the_report_and_a_loadable_fitted_file(tmp_path):
    out = tmp_path / "cal"
    r = run("calibrate", tiny(tmp_path), "--out", out)
    assert r.returncode == 0, r.stderr
    report = (out / "calibration.md").read_text()
    assert report in r.stdout  # printed too
    fitted_text = (out / "fitted.toml").read_text()
    x = fitted_values(fitted_text)
    assert set(x) == {"flap_efficiency", "jet_turning"}
    assert 0.1 <= x["flap_efficiency"] <= 1.2 and 0.1 <= x["jet_turning"] <= 1.0
    # The fitted file loads to exactly the reported values ...
    cfg = tiltsitter.load_config(out / "fitted.toml")
    G, _ = tiltsitter.effectiveness(cfg, 0.0, 0.0)
    want = tiltsitter.SimConfig()
    want.load_string(f"[aero]\nflap_efficiency = {x['flap_efficiency']!r}\njet_turning = {x['jet_turning']!r}\n", "x")
    assert (tiltsitter.effectiveness(want, 0.0, 0.0)[0] == G).all()
    # ... and the report's "model after" column is the effectiveness of the fitted config,
    # computed here through the python effectiveness binding.
    rows = [line.split("|")[1:-1] for line in report.splitlines() if line.startswith("| ") and " -> " in line
            and "m/s" not in line]
    assert len(rows) == 3
    costs = []
    for cells, (act, row, value, weight) in zip(rows, [("elevon_L", "q", 13.1, 1), ("elevon_L", "r", 15.7, 2),
                                                        ("tilt_L", "q", 63.6, 1)]):
        model = G[ROWS[row], tiltsitter.ACTUATOR_NAMES.index(act)]
        assert float(cells[5]) == value
        assert math.isclose(float(cells[8]), model, rel_tol=5e-4), (cells, model)
        assert float(cells[9].rstrip(" %")) == pytest.approx(100 * (model / value - 1), abs=0.05 + 1e-9)  # printed .1f
        costs.append(weight * math.log(model / value) ** 2)
    after = float(re.search(r"before, (\S+) after", report)[1])
    before = float(re.search(r"log\(model / target\)\^2: (\S+) before", report)[1])
    assert after == pytest.approx(sum(costs), rel=1e-5)
    assert after < before
    assert "hover elevon yaw" in report


def test_fly_loads_the_fitted_file(tmp_path):
    out = tmp_path / "cal"
    assert run("calibrate", tiny(tmp_path), "--out", out, "--maxeval", "10").returncode == 0
    r = run("fly", "hover", "--params", out / "fitted.toml", "--out", tmp_path / "fly")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fly" / "summary.json").is_file()


def test_same_input_gives_the_same_files(tmp_path):
    p = tiny(tmp_path)
    a, b = tmp_path / "a", tmp_path / "b"
    assert run("calibrate", p, "--out", a, "--algorithm", "GN_CRS2_LM", "--maxeval", "40").returncode == 0
    assert run("calibrate", p, "--out", b, "--algorithm", "GN_CRS2_LM", "--maxeval", "40").returncode == 0
    for f in ("calibration.md", "fitted.toml"):
        assert (a / f).read_bytes() == (b / f).read_bytes()
    assert "GN_CRS2_LM, 40 evaluations" in (a / "calibration.md").read_text()


def test_params_base_file_is_kept_in_the_fit(tmp_path):
    base = tmp_path / "base.toml"
    base.write_text('[controller]\nvariant = "e"\n\n[aero]\nwash_span_factor = 1.7\n')
    out = tmp_path / "cal"
    r = run("calibrate", tiny(tmp_path), "--out", out, "--params", base, "--maxeval", "10")
    assert r.returncode == 0, r.stderr
    cfg = tiltsitter.load_config(out / "fitted.toml")
    text = cfg.to_toml("")
    assert re.search(r'^variant = "e"', text, re.M) and re.search(r"^wash_span_factor = 1\.7\b", text, re.M)


def test_a_replaced_base_is_not_read(tmp_path):
    """--params replaces [fit] base: the file it named need not exist."""
    p = tiny(tmp_path, TINY.replace("[fit]\n", '[fit]\nbase = "moved_away.toml"\n'))
    base = tmp_path / "base.toml"
    base.write_text("[aero]\nwash_span_factor = 1.7\n")
    r = run("calibrate", p, "--out", tmp_path / "nobase")
    assert r.returncode == 1 and "fit.base" in r.stderr and "moved_away.toml" in r.stderr
    r = run("calibrate", p, "--out", tmp_path / "cal", "--params", base, "--maxeval", "5")
    assert r.returncode == 0, r.stderr
    assert "wash_span_factor = 1.7" in (tmp_path / "cal" / "fitted.toml").read_text()


def test_a_fit_that_finds_nothing_better_keeps_the_start_and_says_so(tmp_path):
    """Targets at the start's own values: every evaluation costs more, so the fit is the start."""
    G, _ = tiltsitter.effectiveness(tiltsitter.SimConfig(), 0.0, 0.0)
    text = TINY
    for act, row, old in (("elevon_L", "q", "13.1"), ("elevon_L", "r", "15.7"), ("tilt_L", "q", "63.6")):
        text = text.replace(f"value = {old}\n", f"value = {float(G[ROWS[row], tiltsitter.ACTUATOR_NAMES.index(act)])!r}\n")
    out = tmp_path / "cal"
    r = run("calibrate", tiny(tmp_path, text), "--out", out, "--maxeval", "3")
    assert r.returncode == 0, r.stderr
    report = (out / "calibration.md").read_text()
    assert "3 evaluations" in report and "0 before, 0 after" in report
    assert "the fitted values are the start's" in report
    defaults = {f["path"]: f["value"] for f in tiltsitter.SimConfig().fields()}
    x = fitted_values((out / "fitted.toml").read_text())
    assert x == {"flap_efficiency": defaults["aero.flap_efficiency"], "jet_turning": defaults["aero.jet_turning"]}


def test_report_cells_keep_the_table(tmp_path):
    """A description with a `|` or a line break stays in its cell."""
    text = TINY.replace('description = "hover elevon yaw"', 'description = """hover | elevon\nyaw"""')
    out = tmp_path / "cal"
    r = run("calibrate", tiny(tmp_path, text), "--out", out, "--maxeval", "3")
    assert r.returncode == 0, r.stderr
    rows = [line for line in (out / "calibration.md").read_text().splitlines() if " -> " in line and "m/s" not in line]
    assert len(rows) == 3
    assert all(len(re.split(r"(?<!\\)\|", line)) == 12 for line in rows), rows  # 10 cells
    assert "hover \\| elevon yaw" in rows[1]


def _replace(old, new, count=1):
    assert old in TINY, old
    return TINY.replace(old, new, count)


BAD = [
    (_replace('"aero.jet_turning"', '"aero.jet_turnin"'),
     ["params.jet_turning.path", "aero.jet_turnin", "not a real-valued config path"]),
    (_replace("lower = 0.1\nupper = 1.0", "lower = 1.0\nupper = 0.5"),
     ["params.jet_turning.lower", "= 1", "must be < upper = 0.5"]),
    (_replace('actuator = "tilt_L"', 'actuator = "tilt_X"'), ["targets[2].actuator", "tilt_X", "unknown actuator"]),
    (_replace('row = "r"', 'row = "yaw"'), ["targets[1].row", "yaw", "unknown row"]),
    (_replace("value = 13.1", "value = nan"), ["targets[0].value", "nan", "must be finite"]),
    (_replace("value = 13.1", "value = 0.0"), ["targets[0].value", "= 0.0", "|value| must be in [1e-06, 1e+06]"]),
    (TINY[:TINY.index("[[targets]]")] + "targets = []\n", ["[[targets]]", "missing or empty"]),
    (TINY[:TINY.index("[[targets]]")], ["[[targets]]", "missing or empty"]),
    (_replace('"LN_BOBYQA"', '"LN_FOO"'), ["fit.algorithm", "LN_FOO", "unknown (choices:"]),
]


@pytest.mark.parametrize("text,needles", BAD, ids=["path", "bounds", "actuator", "row", "nan", "zero", "empty",
                                                    "missing", "algorithm"])
def test_bad_targets_file_exits_1_names_the_problem_and_writes_nothing(tmp_path, text, needles):
    p = tiny(tmp_path, text, "bad.toml")
    out = tmp_path / "cal"
    r = run("calibrate", p, "--out", out)
    assert r.returncode == 1, r.stdout + r.stderr
    msg = r.stderr
    assert "Traceback" not in msg
    assert re.search(r"bad\.toml:\d+: ", msg) or "bad.toml: " in msg, msg
    for n in needles:
        assert n in msg, (n, msg)
    assert not out.exists()
    assert [f.name for f in tmp_path.iterdir()] == ["bad.toml"]  # no temporary directory left either


@pytest.mark.parametrize("args,needles", [
    (["--algorithm", "GD_STOGO"], ["--algorithm", "GD_STOGO", "unknown"]),
    (["--maxeval", "0"], ["--maxeval = 0", "[1, 1000000]"]),
    (["--maxeval", "many"], ["--maxeval = 'many'", "integer"]),
    (["--maxeval", "2147483648"], ["--maxeval = 2147483648", "[1, 1000000]"]),
    (["--params", "no_such_base.toml"], ["--params = 'no_such_base.toml': no such file"]),
    (["--params", "/dev/null"], ["--params = '/dev/null': is a character device, not a regular file"]),
])
def test_bad_options_exit_1_and_write_nothing(tmp_path, args, needles):
    out = tmp_path / "cal"
    r = run("calibrate", tiny(tmp_path), "--out", out, *args)
    assert r.returncode == 1, r.stdout + r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)
    assert not out.exists()


def test_missing_targets_file(tmp_path):
    r = run("calibrate", tmp_path / "nope.toml", "--out", tmp_path / "cal")
    assert r.returncode == 1 and "nope.toml" in r.stderr and "no such file" in r.stderr
    assert not (tmp_path / "cal").exists()


def test_shipped_modeling_targets_are_generated_from_the_targets_module():
    shipped = REPO / "experiments" / "calibration" / "modeling_targets.toml"
    assert shipped.read_text() == targets.calibration_toml()
    spec = tiltsitter._core.load_calibration(str(shipped))
    assert [p["path"] for p in spec.params] == [p for _, p, _, _ in targets.FREE_PARAMETERS]
    hover = [(t["actuator"], t["row"], t["value"]) for t in spec.targets if t["airspeed"] == 0]
    assert hover == [(a, r, v) for a, r, v, _ in targets.HOVER]
    g25, g35 = targets.elevon_schedule(math.radians(targets.FORWARD_PITCH_DEG), targets.FORWARD_AIRSPEED)
    assert [t["value"] for t in spec.targets if t["airspeed"] > 0] == [g25, g35]


@pytest.mark.parametrize("kind", ["fifo", "/dev/null", "/proc/self/mem"])
def test_a_base_that_is_not_a_readable_regular_file_is_refused(tmp_path, kind):
    """[fit] base naming a FIFO hung the command (the read waited for a writer), /dev/null was
    read as a file of defaults, and a read error (/proc/self/mem) as an empty file."""
    import os
    if kind == "fifo":
        base = tmp_path / "pipe"
        os.mkfifo(base)
        why = "is a named pipe (FIFO), not a regular file"
    else:
        base = Path(kind)
        why = "is a character device, not a regular file" if kind == "/dev/null" else "cannot read file"
    p = tiny(tmp_path, TINY.replace('[fit]\n', f'[fit]\nbase = "{base}"\n', 1))
    out = tmp_path / "cal"
    r = subprocess.run([sys.executable, "-m", "tiltsitter", "calibrate", str(p), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr
    assert str(base) in r.stderr and why in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()

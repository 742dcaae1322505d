"""`tiltsitter export` / `import-airframe`: real files, the reference airframe, errors."""
import difflib
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import tiltsitter

REF = Path("/work/shared/reference/paparazzi")
REF_XML = REF / "example_airframe.xml"
DTD = REF / "airframe.dtd"
needs_ref = pytest.mark.skipif(not REF_XML.is_file(), reason=f"reference airframe absent: {REF_XML}")


def run(*args):
    return subprocess.run([sys.executable, "-m", "tiltsitter", *args], capture_output=True, text=True)


def fields(path=None):
    return {f["path"]: f["value"] for f in tiltsitter.load_config(path).fields()}


def dtd_valid(path):
    if not DTD.is_file():
        pytest.skip(f"airframe.dtd absent: {DTD}")
    if shutil.which("xmllint") is None:
        pytest.skip("xmllint not installed (apt-get install libxml2-utils)")
    r = subprocess.run(["xmllint", "--noout", "--dtdvalid", str(DTD), str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


TUNED = """
[controller.indi]
ref_err_q = 110.0
ref_rate_r = 9.5
[controller.pivot]
gains = "paper"
k1 = 2.5
k2 = 4.0
[controller.schedule.tilt]
shape = "smoothstep"
center_deg = -58.0
log10_hover = -2.5
"""


def test_export_default_and_tuned_validate(tmp_path):
    out = tmp_path / "default.xml"
    r = run("export", "-o", str(out))
    assert r.returncode == 0, r.stderr
    dtd_valid(out)
    p = tmp_path / "tuned.toml"
    p.write_text(TUNED)
    out2 = tmp_path / "tuned.xml"
    r = run("export", str(p), "--format", "paparazzi", "-o", str(out2))
    assert r.returncode == 0, r.stderr
    text = out2.read_text()
    assert '<define name="REF_ERR_Q" value="110"/>' in text
    assert 'name="TILT_SHAPE" value="smoothstep"' in text
    dtd_valid(out2)


FIRMWARE_PIVOT = """
[controller.pivot]
gains = "firmware"
gain_theta = 0.63
gain_q = 0.11
gain_i = 0.09
rate_cutoff = 7.5
"""


def test_round_trip_through_files(tmp_path):
    p = tmp_path / "tuned.toml"
    p.write_text(TUNED)
    xml, back = tmp_path / "t.xml", tmp_path / "back.toml"
    assert run("export", "--params", str(p), "-o", str(xml)).returncode == 0
    r = run("import-airframe", str(xml), "-o", str(back))
    assert r.returncode == 0, r.stderr
    a, b = fields(p), fields(back)
    for key in ("controller.indi.ref_err_q", "controller.indi.ref_rate_r", "controller.pivot.k1",
                "controller.pivot.k2", "controller.schedule.tilt.center_deg", "controller.schedule.tilt.log10_hover",
                "controller.model.mass", "controller.indi.max_rate_q_deg", "controller.model.servo_tau"):
        assert b[key] == pytest.approx(a[key], rel=1e-12, abs=1e-15), key
    assert b["controller.schedule.tilt.shape"] == "smoothstep"
    assert b["controller.pivot.gains"] == "paper"


def test_round_trip_of_firmware_pivot_gains_is_exact(tmp_path):
    p = tmp_path / "fw.toml"
    p.write_text(FIRMWARE_PIVOT)
    xml, back = tmp_path / "fw.xml", tmp_path / "back.toml"
    assert run("export", str(p), "-o", str(xml)).returncode == 0
    text = xml.read_text()
    for line in ('<define name="PIVOT_GAIN_THETA" value="0.63"/>', '<define name="PIVOT_GAIN_Q" value="0.11"/>',
                 '<define name="PIVOT_GAIN_I" value="0.09"/>', '<define name="TAKEOFF_CUTOFF_Q" value="7.5"/>'):
        assert line in text, line
    dtd_valid(xml)
    r = run("import-airframe", str(xml), "-o", str(back))
    assert r.returncode == 0, r.stderr
    b = fields(back)
    assert b["controller.pivot.gains"] == "firmware"
    assert (b["controller.pivot.gain_theta"], b["controller.pivot.gain_q"], b["controller.pivot.gain_i"],
            b["controller.pivot.rate_cutoff"]) == (0.63, 0.11, 0.09, 7.5)


@needs_ref
def test_import_reference_gives_si_values(tmp_path):
    out = tmp_path / "ref.toml"
    r = run("import-airframe", str(REF_XML), "-o", str(out))
    assert r.returncode == 0, r.stderr
    f = fields(out)  # loadable by --params
    # The reference pivot gains (underdamped, with PIVOT_GAIN_I) are kept exactly in the firmware form.
    assert f["controller.pivot.gains"] == "firmware"
    assert (f["controller.pivot.gain_theta"], f["controller.pivot.gain_q"], f["controller.pivot.gain_i"],
            f["controller.pivot.rate_cutoff"]) == (0.77, 0.16, 0.14, 5.0)
    assert "underdamped" not in r.stdout and "ignored" not in r.stdout
    assert f["controller.model.mass"] == 0.4561
    assert f["controller.indi.ref_err_q"] == 90
    assert f["controller.pivot.l1"] == 0.23
    assert f["controller.indi.max_rate_p_deg"] == pytest.approx(100.0, rel=1e-12)
    assert f["controller.model.max_tilt_deg"] == pytest.approx(0.0001148 * 9600 * 180 / 3.141592653589793, rel=1e-12)
    assert f["controller.elevon_eff.pitch_hover"] == pytest.approx(1.5 / 1000 / 0.0001148, rel=1e-12)
    assert f["rotor.k1"] == 5e-8


@needs_ref
def test_export_of_imported_reference_reproduces_pivot_defines(tmp_path):
    params, xml = tmp_path / "ref.toml", tmp_path / "ref_export.xml"
    assert run("import-airframe", str(REF_XML), "-o", str(params)).returncode == 0
    r = run("export", str(params), "-o", str(xml))
    assert r.returncode == 0, r.stderr
    text = xml.read_text()
    for line in ('<define name="PIVOT_GAIN_THETA" value="0.77"/>', '<define name="PIVOT_GAIN_Q" value="0.16"/>',
                 '<define name="PIVOT_GAIN_I" value="0.14"/>', '<define name="TAKEOFF_CUTOFF_Q" value="5"/>'):
        assert line in text, line
    dtd_valid(xml)
    # Merged back unchanged, the pivot lines of the reference stay byte for byte.
    merged = tmp_path / "merged.xml"
    r = run("export", str(params), "--airframe", str(REF_XML), "-o", str(merged))
    assert r.returncode == 0, r.stderr
    assert "PIVOT_GAIN" not in r.stdout and "TAKEOFF_CUTOFF" not in r.stdout
    ref_lines = [l for l in REF_XML.read_text().splitlines() if "PIVOT_GAIN" in l or "TAKEOFF_CUTOFF_Q" in l]
    assert len(ref_lines) >= 4
    merged_text = merged.read_text()
    for l in ref_lines:
        assert l in merged_text, l
    dtd_valid(merged)


@needs_ref
def test_merge_into_reference_changes_only_values(tmp_path):
    params = tmp_path / "ref.toml"
    assert run("import-airframe", str(REF_XML), "-o", str(params)).returncode == 0
    text = params.read_text().replace("ref_err_q = 90.0", "ref_err_q = 95.0")
    assert "ref_err_q = 95.0" in text
    params.write_text(text)
    out = tmp_path / "merged.xml"
    r = run("export", str(params), "--airframe", str(REF_XML), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "STABILIZATION_INDI_REF_ERR_Q: 90 -> 95" in r.stdout
    assert "note:" not in r.stderr  # the reference imports: nothing to warn of
    dtd_valid(out)
    old, new = REF_XML.read_text().splitlines(), out.read_text().splitlines()
    strip = lambda line: re.sub(r'value="[^"]*"', 'value=""', line)
    sm = difflib.SequenceMatcher(a=old, b=new, autojunk=False)
    for tag, i1, i2, j1, j2 in sm.get_opcodes():
        if tag == "equal":
            continue
        if tag == "replace" and i2 - i1 == j2 - j1:
            for a, b in zip(old[i1:i2], new[j1:j2]):
                assert "<define" in a and strip(a) == strip(b), (a, b)  # only the value attribute changed
        else:
            assert tag in ("insert", "replace"), (tag, old[i1:i2])
            assert i2 - i1 == 0 or all(strip(a) in map(strip, new[j1:j2]) for a in old[i1:i2])
            for b in new[j1:j2]:
                assert b.strip() == "" or "<define" in b or "section" in b, b


@needs_ref
def test_merge_into_a_file_that_does_not_import_says_so(tmp_path):
    """This aircraft's file with a value the import cannot read: every value is written,
    the flight-tuned G1 rows included, and the command says so on standard error."""
    bad = tmp_path / "suffix.xml"
    bad.write_text(REF_XML.read_text().replace('<define name="K3" value="0.1486"/>',
                                               '<define name="K3" value="0.1486f"/>'))
    out = tmp_path / "merged.xml"
    r = run("export", "--airframe", str(bad), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert f"note: {bad}: does not import as this aircraft's airframe ({bad}:" in r.stderr
    assert "CTRL_EFF_CALC_K3" in r.stderr and "STABILIZATION_INDI_G1_ROLL" in r.stdout


def test_c_header_has_firmware_names(tmp_path):
    out = tmp_path / "params.h"
    r = run("export", "--format", "c-header", "-o", str(out))
    assert r.returncode == 0, r.stderr
    h = out.read_text()
    assert "#define STABILIZATION_INDI_REF_ERR_Q 90" in h
    assert "#define CTRL_EFF_CALC_MASS 0.4561" in h
    assert "static inline double tiltsitter_tilt_weight(double pitch)" in h
    if shutil.which("gcc"):
        c = tmp_path / "m.c"
        c.write_text('#include "params.h"\nint main(void) { return tiltsitter_tilt_weight(0.0) > 0.5; }\n')
        assert subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-o", str(tmp_path / "m"), str(c)]).returncode == 0
        assert subprocess.run([str(tmp_path / "m")]).returncode == 0  # hover: tilt weight w_min


@pytest.mark.parametrize("args, needle", [
    (["export", "--format", "yaml", "-o", "{o}"], "--format"),
    (["export", "/nonexistent.toml", "-o", "{o}"], "no such file"),
    (["export", "-o", "/nonexistent_dir/x.xml"], "does not exist"),
    (["export", "--format", "c-header", "--airframe", str(REF_XML), "-o", "{o}"], "--airframe"),
    (["import-airframe", "/nonexistent.xml", "-o", "{o}"], "no such file"),
])
def test_bad_arguments_exit_nonzero_and_write_nothing(args, needle, tmp_path):
    o = tmp_path / "out"
    r = run(*[a.replace("{o}", str(o)) for a in args])
    assert r.returncode != 0
    assert needle in r.stderr
    assert not o.exists()
    assert list(tmp_path.iterdir()) == []


def test_bad_airframe_names_file_line_define(tmp_path):
    good = tmp_path / "good.xml"
    assert run("export", "-o", str(good)).returncode == 0
    text = good.read_text()
    cases = {
        "malformed XML": text.replace("</airframe>", ""),
        "NaN": text.replace('name="REF_ERR_P" value="80"', 'name="REF_ERR_P" value="NaN"'),
        "array of 4 numbers": text.replace('name="WLS_PRIORITIES" value="{10, 10, 0.1, 1}"',
                                          'name="WLS_PRIORITIES" value="{10, 10, 0.1}"'),
        "missing section": text.replace('name="CONTROL_EFFECTIVENESS"', 'name="CONTROL"'),
    }
    for needle, bad_text in cases.items():
        bad = tmp_path / "bad.xml"
        bad.write_text(bad_text)
        out = tmp_path / "p.toml"
        r = run("import-airframe", str(bad), "-o", str(out))
        assert r.returncode == 1, needle
        assert needle in r.stderr and "bad.xml" in r.stderr, (needle, r.stderr)
        assert not out.exists()
    bad.write_text(cases["NaN"])
    r = run("import-airframe", str(bad), "-o", str(out))
    line = next(i + 1 for i, l in enumerate(cases["NaN"].splitlines()) if 'name="REF_ERR_P"' in l)
    assert f"bad.xml:{line}:" in r.stderr and "STABILIZATION_INDI_REF_ERR_P" in r.stderr


@pytest.mark.parametrize("toml, needle", [
    # (63 deg / weight_tilt)^2 leaves the range of a double
    ("[controller.pivot]\nweight_tilt_deg = 1e-160\n",
     ": cannot export: STABILIZATION_INDI_WEIGHT_S = inf: must be finite (computed from "
     "controller.pivot.weight_tilt_deg"),
    ("[controller.model]\nmax_tilt_deg = 60.0\n",
     ": cannot export: controller.model: max_tilt_deg = 60, max_elevon_deg = 63: must be equal"),
])
@pytest.mark.parametrize("fmt", ["paparazzi", "c-header"])
def test_parameters_the_firmware_cannot_take_name_the_file(toml, needle, fmt, tmp_path):
    params = tmp_path / "p.toml"
    params.write_text(toml)
    out = tmp_path / "out"
    r = run("export", str(params), "--format", fmt, "-o", str(out))
    assert r.returncode == 1
    assert f"{params}{needle}" in r.stderr, r.stderr
    assert not out.exists()


def test_export_refuses_a_name_that_is_not_plain(tmp_path):
    o = tmp_path / "n.xml"
    r = run("export", "--name", '"><evil/>', "-o", str(o))
    assert r.returncode != 0 and "airframe name" in r.stderr and "letters, digits" in r.stderr
    assert not o.exists()
    r = run("export", "--name", "tre_tailsitter-2.v1", "-o", str(o))
    assert r.returncode == 0, r.stderr
    assert '<airframe name="tre_tailsitter-2.v1">' in o.read_text()


def test_export_writes_into_a_fifo_instead_of_replacing_it(tmp_path):
    """An existing special file (a pipe, /dev/stdout) is written to; renaming a temporary file over
    it used to turn it into a regular file."""
    import os
    import stat
    import threading
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()), daemon=True)
    reader.start()
    r = run("export", "-o", str(fifo))
    reader.join(timeout=60)
    assert r.returncode == 0, r.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert got and got[0].startswith(b"<?xml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


@pytest.mark.parametrize("name", ["/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"])
def test_export_to_stdout_writes_the_open_descriptor(tmp_path, name):
    """-o /dev/stdout (and the links behind it) writes to the descriptor the shell set up: into a
    pipe (the link reads 'pipe:[N]', which was taken as a relative path: exit 1, nothing written),
    and appended to a file opened for appending (a temporary file was renamed over it: what the
    file held was lost). The status line goes to stderr, not into the output."""
    expected_file = tmp_path / "ref.xml"
    assert run("export", "-o", str(expected_file)).returncode == 0
    expected = expected_file.read_text()
    r = run("export", "-o", name)  # stdout is a pipe
    assert r.returncode == 0, r.stderr
    assert r.stdout == expected
    assert f"wrote {name}" in r.stderr
    log = tmp_path / "log.txt"
    log.write_text("kept\n")
    with open(log, "a") as f:
        r = subprocess.run([sys.executable, "-m", "tiltsitter", "export", "-o", name], stdout=f,
                           stderr=subprocess.PIPE, text=True)
    assert r.returncode == 0, r.stderr
    assert log.read_text() == "kept\n" + expected
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.txt", "ref.xml"]


def test_export_onto_a_symbolic_link_writes_the_file_it_names(tmp_path):
    """-o through a symbolic link replaces the file the link names and keeps the link (the rename
    used to replace the link itself with a regular file, leaving its target stale)."""
    real = tmp_path / "airframes" / "tre.xml"
    real.parent.mkdir()
    real.write_text("old\n")
    real.chmod(0o600)
    link = tmp_path / "current.xml"
    link.symlink_to(Path("airframes") / "tre.xml")
    r = run("export", "-o", str(link))
    assert r.returncode == 0, r.stderr
    assert link.is_symlink()
    assert real.read_text().startswith("<?xml")
    assert real.stat().st_mode & 0o777 == 0o600  # the replaced file keeps its permissions
    dangling = tmp_path / "new.h"
    dangling.symlink_to(tmp_path / "airframes" / "tre.h")  # names a file that does not exist yet
    r = run("export", "--format", "c-header", "-o", str(dangling))
    assert r.returncode == 0, r.stderr
    assert dangling.is_symlink() and (tmp_path / "airframes" / "tre.h").read_text().startswith("/*")
    assert sorted(p.name for p in real.parent.iterdir()) == ["tre.h", "tre.xml"]  # no temporary left
    nowhere = tmp_path / "nowhere.xml"
    nowhere.symlink_to(tmp_path / "missing_dir" / "x.xml")
    r = run("export", "-o", str(nowhere))
    assert r.returncode != 0 and "symbolic link points" in r.stderr and "missing_dir" in r.stderr, r.stderr


def test_an_output_that_is_an_input_is_refused(tmp_path):
    """-o naming an input file (by its name, through a symbolic link or a hard link) is refused and the
    input is left as it was; the merge's airframe may be its own output (edited in place)."""
    import os
    params = tmp_path / "a.toml"
    params.write_text(TUNED)
    link = tmp_path / "link.toml"
    link.symlink_to(params.name)
    hard = tmp_path / "hard.toml"
    os.link(params, hard)
    xml = tmp_path / "y.xml"
    assert run("export", "-o", str(xml)).returncode == 0
    xml_text = xml.read_text()
    cases = [
        (["export", str(params), "-o", str(params)], f"-o = {str(params)!r}: is the input PARAMS"),
        (["export", "--params", str(params), "-o", str(link)], "is the input --params"),
        (["export", str(params), "--format", "c-header", "-o", str(hard)], "is the input PARAMS"),
        (["export", str(params), "--airframe", str(xml), "-o", str(params)], "is the input PARAMS"),
        (["import-airframe", str(xml), "-o", str(xml)], f"-o = {str(xml)!r}: is the input AIRFRAME"),
        (["import-airframe", str(xml), "--params", str(params), "-o", str(link)], "is the input --params"),
    ]
    for args, needle in cases:
        r = run(*args)
        assert r.returncode == 1, (args, r.stderr)
        assert needle in r.stderr and "write to another file" in r.stderr, (args, r.stderr)
        assert params.read_text() == TUNED and xml.read_text() == xml_text, args
    assert link.is_symlink() and hard.read_text() == TUNED
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.toml", "hard.toml", "link.toml", "y.xml"]
    # the in-place merge
    r = run("export", str(params), "--airframe", str(xml), "-o", str(xml))
    assert r.returncode == 0, r.stderr
    assert "STABILIZATION_INDI_REF_ERR_Q: 90 -> 110" in r.stdout, r.stdout
    assert 'name="REF_ERR_Q" value="110"' in xml.read_text()


def test_messages_say_what_is_wrong_with_a_path(tmp_path, monkeypatch, capsys):
    """-o '' said "is a directory" (of "."); a device or a pipe given as input said "no such file"."""
    import os
    from tiltsitter import cli
    monkeypatch.chdir(tmp_path)
    xml = tmp_path / "y.xml"
    assert cli.main(["export", "-o", str(xml)]) == 0
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    capsys.readouterr()
    cases = [
        (["export", "-o", ""], "-o = '': is empty: must name a file"),
        (["import-airframe", str(xml), "-o", ""], "-o = '': is empty: must name a file"),
        (["export", "/dev/null", "-o", "o.xml"], "PARAMS = '/dev/null': is a character device, not a regular file"),
        (["export", "--params", str(fifo), "-o", "o.xml"], f"--params = {str(fifo)!r}: is a named pipe (FIFO), not a regular file"),
        (["export", "--params", "", "-o", "o.xml"], "--params = '': is empty: must name a file"),  # was the defaults
        (["export", "--airframe", "/dev/null", "-o", "o.xml"], "--airframe = '/dev/null': is a character device"),
        (["import-airframe", "/dev/null", "-o", "o.toml"], "AIRFRAME = '/dev/null': is a character device"),
        (["import-airframe", str(xml), "--params", "/dev/null", "-o", "o.toml"], "--params = '/dev/null': is a character device"),
        (["import-airframe", str(xml), "--params", "", "-o", "o.toml"], "--params = '': is empty"),
    ]
    for args, needle in cases:
        assert cli.main(args) == 1, args
        err = capsys.readouterr().err
        assert needle in err, (args, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe", "y.xml"]


def test_name_is_refused_where_it_would_be_ignored(tmp_path, monkeypatch, capsys):
    """--name names a new airframe file; with --format c-header or a merge (which keeps the existing
    file's name) it was silently ignored."""
    from tiltsitter import cli
    monkeypatch.chdir(tmp_path)
    xml = tmp_path / "y.xml"
    assert cli.main(["export", "--name", "mine", "-o", str(xml)]) == 0
    assert '<airframe name="mine">' in xml.read_text()
    text = xml.read_text()
    capsys.readouterr()
    for args, needle in ((["--format", "c-header", "-o", "o.h"], "--name = 'other': names a new airframe file: "
                                                                 "not with --format c-header"),
                         (["--airframe", str(xml), "-o", str(xml)], "not with --airframe (the merge keeps the name")):
        assert cli.main(["export", "--name", "other", *args]) == 1
        assert needle in capsys.readouterr().err
    assert xml.read_text() == text and sorted(p.name for p in tmp_path.iterdir()) == ["y.xml"]
    assert cli.main(["export", "--airframe", str(xml), "-o", str(xml)]) == 0  # without --name: fine
    assert cli.main(["export", "--name", "", "-o", "o.xml"]) == 1
    assert "--name = '': the airframe name must be 1 to 64" in capsys.readouterr().err


@pytest.fixture(scope="module")
def comma_locale(tmp_path_factory):
    """LOCPATH and name of a locale whose decimal separator is ',' (de_DE, compiled from the
    `locales` package's source into a temporary directory; scripts/setup.sh --tests installs it)."""
    if shutil.which("localedef") is None or not Path("/usr/share/i18n/locales/de_DE").is_file():
        pytest.skip("no localedef / de_DE locale source (Debian package 'locales')")
    where = tmp_path_factory.mktemp("locale")
    r = subprocess.run(["localedef", "-i", "de_DE", "-f", "UTF-8", str(where / "de_DE.UTF-8")],
                       capture_output=True, text=True)
    if not (where / "de_DE.UTF-8").exists():
        pytest.skip(f"localedef failed: {r.stderr.strip()}")
    return str(where), "de_DE.UTF-8"


def test_import_and_export_do_not_depend_on_the_process_locale(tmp_path, comma_locale):
    """A program that sets a locale with a decimal comma (python's locale.setlocale, a C++ host
    of tiltsitter::optim) used to read every '0.5' of an airframe as not a number (strtod follows
    the process's locale); the import and the export are the same bytes as in the C locale."""
    import os
    locpath, name = comma_locale
    src = tmp_path / "default.xml"
    assert run("export", "-o", str(src)).returncode == 0
    script = ("import locale, sys\n"
              "locale.setlocale(locale.LC_ALL, '')\n"
              "assert locale.localeconv()['decimal_point'] == sys.argv[1], locale.localeconv()\n"
              "from tiltsitter.cli import main\n"
              "sys.exit(main(sys.argv[2:]))\n")
    env = dict(os.environ, LOCPATH=locpath, LC_ALL=name)
    outs = {}
    for tag, sep, e in (("c", ".", dict(os.environ, LC_ALL="C")), ("comma", ",", env)):
        toml, xml = tmp_path / f"{tag}.toml", tmp_path / f"{tag}.xml"
        for args in (["import-airframe", str(src), "-o", str(toml)], ["export", str(toml), "-o", str(xml)]):
            r = subprocess.run([sys.executable, "-c", script, sep, *args], capture_output=True, text=True, env=e)
            assert r.returncode == 0, r.stderr
        outs[tag] = (toml.read_text().replace(str(toml), "T"), xml.read_text())
    assert outs["comma"] == outs["c"]


@needs_ref
def test_pitch_lift_eff_is_neither_read_nor_written(tmp_path):
    """GUIDANCE_INDI_PITCH_LIFT_EFF of the reference airframe's firmware is used as (V - 8.5) eff
    180/pi, the simulator's pitch_lift_eff as eff V^2: the import does not set the parameter from
    it and a merge leaves the file's define as it is (both were 1:1)."""
    xml = tmp_path / "ref.xml"
    text = REF_XML.read_text()
    assert text.count('name="GUIDANCE_INDI_PITCH_LIFT_EFF" value="0.12"') == 1
    xml.write_text(text.replace('name="GUIDANCE_INDI_PITCH_LIFT_EFF" value="0.12"',
                                'name="GUIDANCE_INDI_PITCH_LIFT_EFF" value="0.5"'))
    out = tmp_path / "imp.toml"
    r = run("import-airframe", str(xml), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert fields(str(out))["controller.guidance.pitch_lift_eff"] == fields()["controller.guidance.pitch_lift_eff"]
    p = tmp_path / "p.toml"
    p.write_text("[controller.guidance]\npitch_lift_eff = 0.2\n")
    merged = tmp_path / "merged.xml"
    r = run("export", str(p), "--airframe", str(xml), "-o", str(merged))
    assert r.returncode == 0, r.stderr
    assert 'name="GUIDANCE_INDI_PITCH_LIFT_EFF" value="0.5"' in merged.read_text()


def test_an_empty_airframe_is_refused_not_ignored(tmp_path):
    """`--airframe ''` was taken as no merge (exit 0, a new file written), with --format c-header
    too; the docs say an empty path is refused."""
    out = tmp_path / "o.xml"
    r = run("export", "--airframe", "", "-o", str(out))
    assert r.returncode == 1 and "--airframe = '': is empty" in r.stderr, r.stderr
    r = run("export", "--airframe", "", "--format", "c-header", "-o", str(out))
    assert r.returncode == 1 and "--airframe: only with --format paparazzi" in r.stderr, r.stderr
    assert not out.exists()


def test_airframe_write_refuses_to_replace_its_own_params_file(tmp_path):
    """`airframe --params X --write X` replaced the override file with the full dump."""
    p = tmp_path / "own.toml"
    p.write_text("[wind]\nmean_speed = 1.0\n")
    for target in (p, tmp_path / "hard.toml"):
        if target != p:
            target.hardlink_to(p)
        r = run("airframe", "--params", str(p), "--write", str(target))
        assert r.returncode == 1 and "is the input --params" in r.stderr, r.stderr
    assert p.read_text() == "[wind]\nmean_speed = 1.0\n"
    r = run("airframe", "--params", str(p), "--write", str(tmp_path / "full.toml"))
    assert r.returncode == 0, r.stderr


@needs_ref
def test_the_imported_elevon_effectiveness_exports_the_files_g1_entries_exactly(tmp_path):
    """The hover elevon effectiveness imported from G1_PITCH / G1_YAW is a decimal whose export
    writes the file's elevon entries again (G1_YAW came back as -1.80000000000001: the 15-digit
    quotient by MAPPING was kept, not a preimage)."""
    toml, xml = tmp_path / "ref.toml", tmp_path / "ref.xml"
    assert run("import-airframe", str(REF_XML), "-o", str(toml)).returncode == 0
    assert run("export", str(toml), "-o", str(xml)).returncode == 0
    text = REF_XML.read_text()
    for row in ("G1_PITCH", "G1_YAW"):
        ref = re.search(rf'name="{row}" value="\{{([^}}]*)\}}"', text).group(1).split(",")
        out = re.search(rf'name="{row}" value="\{{([^}}]*)\}}"', xml.read_text()).group(1).split(",")
        assert [float(v) for v in out[4:]] == [float(v) for v in ref[4:]], row


def test_export_notes_a_mapping_that_is_not_the_servos_travel(tmp_path):
    """MAPPING is written from controller.model.max_tilt_deg; a model range other than the simulated
    servos' travel (a lowered command limit) rescaled the firmware's servo effectiveness silently."""
    p = tmp_path / "m45.toml"
    p.write_text("[controller.model]\nmax_tilt_deg = 45\nmax_elevon_deg = 45\n")
    r = run("export", str(p), "-o", str(tmp_path / "m45.xml"))
    assert r.returncode == 0, r.stderr
    assert "note: CTRL_EFF_CALC_MAPPING is written from controller.model.max_tilt_deg = 45 deg" in r.stderr
    assert "actuators.max_tilt_deg = 63" in r.stderr
    r = run("export", "-o", str(tmp_path / "d.xml"))
    assert r.returncode == 0 and "note:" not in r.stderr, r.stderr


def test_a_descriptor_on_a_longer_file_holds_only_the_text_after_the_write(tmp_path):
    """`--write /dev/fd/3 3<>f` (open for reading and writing, not truncated): the file used to
    keep its old bytes after the text; and a descriptor that is not open is named as such (it
    was 'No such file or directory' of a temporary file next to /dev/fd/9)."""
    import os
    f = tmp_path / "f"
    f.write_bytes(b"Z" * 100000)
    fd = os.open(f, os.O_RDWR)
    try:
        r = subprocess.run([sys.executable, "-m", "tiltsitter", "airframe", "--write", f"/dev/fd/{fd}"],
                           pass_fds=(fd,), capture_output=True, text=True)
    finally:
        os.close(fd)
    assert r.returncode == 0, r.stderr
    assert f.read_text() == tiltsitter.load_config(None).to_toml(
        "# TRE-tailsitter airframe (tiltsitter); units and sources on every line.")
    r = run("airframe", "--write", "/dev/fd/97")
    assert r.returncode == 1 and "/dev/fd/97: file descriptor 97 is not open" in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]

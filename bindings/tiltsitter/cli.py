"""The `tiltsitter` command line: a thin layer over the C++ engine."""
import argparse
import contextlib
import csv
import functools
import json
import math
import os
import re
import shutil
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from . import ACTUATOR_NAMES, ConfigError, Simulator, effectiveness, load_config, wind_tunnel_moments
from . import targets as tg

WIND_PRESETS = ("calm", "paper_outdoor", "north_4", "fan")
ROWS = {"p": 0, "q": 1, "r": 2, "thrust": 3}


class UserError(Exception):
    """Bad input from the user: printed without a traceback, exit status 1."""


class RepeatedOption(UserError):
    """An option that takes one value given more than once (exit status 1)."""

    def __init__(self, prog, message):
        super().__init__(message)
        self.prog = prog


class Once(argparse.Action):
    """An option that takes one value and may be given once: a second occurrence is refused,
    naming the option and both values as given, instead of the last one silently winning. The
    `type` conversion is done here, after that check, so the message shows the text given."""

    def __init__(self, option_strings, dest, type=None, **kwargs):
        super().__init__(option_strings, dest, **kwargs)
        self.convert = type

    def __call__(self, parser, namespace, values, option_string=None):
        seen = namespace.__dict__.setdefault(_GIVEN, {})
        if self.dest in seen:
            first_option, first = seen[self.dest]
            names = "/".join(self.option_strings)
            how = "" if first_option == option_string else f" (as {first_option}, then as {option_string})"
            raise RepeatedOption(parser.prog, f"{names} given twice{how}: {first!r}, then {values!r}; "
                                              "the option takes one value: give it once")
        seen[self.dest] = (option_string, values)
        if self.convert is not None:
            try:
                values = self.convert(values)
            except argparse.ArgumentTypeError as e:
                raise argparse.ArgumentError(self, str(e))
            except (TypeError, ValueError):
                name = getattr(self.convert, "__name__", repr(self.convert))
                raise argparse.ArgumentError(self, f"invalid {name} value: {values!r}")
        setattr(namespace, self.dest, values)


_GIVEN = "_options_given"  # the Once options given so far, in the namespace being parsed


# Numbers on the command line are plain ASCII decimals: python's int() and float() also take
# "1_0" (10), other scripts' digits ("٣", full-width "１６") and surrounding blanks, which a
# script's typo or an encoding accident would then pass as a number.
_DECIMAL_INT = re.compile(r"[+-]?[0-9]+")
_DECIMAL_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
INT_RULE = "must be an integer (ASCII decimal digits, e.g. 42)"
FLOAT_RULE = "must be a decimal number (ASCII digits, e.g. 16, -8.5 or 1e-3)"


def decimal_int(text):
    """The int of an ASCII decimal integer ("42", "-3"), else None."""
    return int(text) if isinstance(text, str) and _DECIMAL_INT.fullmatch(text) else None


def decimal_float(text):
    """The float of an ASCII decimal number ("16", "-8.5", "1e-3"), else None (also "nan", "inf")."""
    return float(text) if isinstance(text, str) and _DECIMAL_FLOAT.fullmatch(text) else None


def _nonneg_float(name, hi=math.inf, unit=""):
    def parse(text):
        v = decimal_float(text)
        if v is None:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: {FLOAT_RULE}")
        if not math.isfinite(v) or v < 0:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a finite number >= 0")
        if v > hi:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be in [0, {hi:g}]{unit}")
        return v
    return parse


MAX_AIRSPEED = 100.0  # m/s, the simulator's speed bound ([sim] max_speed): beyond it the force model is not used


def _pitch_deg(text):
    v = decimal_float(text)
    if v is None:
        raise argparse.ArgumentTypeError(f"--pitch-deg = {text!r}: {FLOAT_RULE}")
    if not math.isfinite(v) or not -180.0 <= v <= 180.0:
        raise argparse.ArgumentTypeError(f"--pitch-deg = {text!r}: must be in [-180, 180]")
    return v


def _seed(text):
    v = decimal_int(text)
    if v is None:
        raise argparse.ArgumentTypeError(f"--seed = {text!r}: {INT_RULE}")
    if v < 0 or v >= 2 ** 64:
        raise argparse.ArgumentTypeError(f"--seed = {text!r}: must be in [0, 2^64)")
    return v


def not_a_file(path):
    """Why `path` cannot be read as an input file ("no such file", "is a directory, not a file",
    "is a character device, not a regular file", ...), or None for a regular file."""
    if not str(path):
        return "is empty: must name a file"
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "is a broken symbolic link" if os.path.islink(path) else "no such file"
    except OSError as e:  # e.g. a directory on the way that cannot be searched
        return f"cannot be read ({e.strerror or e})"
    what = _file_kind(mode)
    if what is None:
        return None
    if what == "a directory":
        return "is a directory, not a file"
    return f"is {what}, not a regular file"


def _file_kind(mode):
    """What a file of st_mode `mode` is ("a directory", "a named pipe (FIFO)", ...), None for a
    regular file."""
    import stat
    if stat.S_ISREG(mode):
        return None
    kinds = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
             (stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISSOCK, "a socket"))
    return next((name for is_kind, name in kinds if is_kind(mode)), "a special file")


def _params_file(text):
    why = not_a_file(text)
    if why:
        raise argparse.ArgumentTypeError(f"--params = {text!r}: {why}")
    return Path(text)


def check_output_dir(raw, files=(), in_place=False):
    """Raises UserError when `raw` (the --out text) cannot be an output directory, or the name of an
    output file in it (`files`) is taken by something the file cannot be written as (call before
    long work). By default the files are moved over their names (only a directory, not a symbolic
    link to one, is in the way); with `in_place` they are written in the directory itself by
    write_file_atomic, which writes through a symbolic link and into a device or a pipe, so the
    name must be free or a regular file (a link to one included)."""
    if not raw:
        raise UserError("--out '': must name a directory")
    p = Path(raw)
    too_long = _name_too_long(p)
    if too_long:
        name, limit = too_long
        shown = name if len(name) <= 40 else name[:37] + "..."
        raise UserError(f"--out {raw!r}: the directory name {shown!r} is {len(os.fsencode(name))} bytes long; a file "
                        f"name there is at most {limit} bytes")
    if p.exists() and not p.is_dir():
        raise UserError(f"--out {str(p)!r}: exists and is not a directory")
    if p.is_symlink() and not p.exists():
        raise UserError(f"--out {str(p)!r}: is a broken symbolic link")
    q = p.absolute()
    while not q.exists():  # the nearest existing ancestor must be a writable directory
        q = q.parent
    if not q.is_dir():
        raise UserError(f"--out {str(p)!r}: {str(q)!r} is not a directory")
    if not os.access(q, os.W_OK | os.X_OK):
        raise UserError(f"--out {str(p)!r}: {str(q)!r} is not writable")
    for name in files:
        dest = p / name
        if not in_place:
            what = "a directory" if dest.is_dir() and not dest.is_symlink() else None
        else:
            try:
                what = _file_kind(os.stat(dest).st_mode)  # through a symbolic link
            except (FileNotFoundError, NotADirectoryError):  # not taken, or a link that the file is made at
                what = None
            if what and dest.is_symlink():
                what = f"a symbolic link to {what}"
        if what:
            raise UserError(f"--out {str(p)!r}: {str(dest)!r} is {what}, where the output file {name} "
                            f"goes (remove or rename {str(dest)!r})")


def _name_too_long(p):
    """(name, limit) for the first directory of `p` still to be made whose name is longer than the file
    system takes (found before the work, not when the directory is made after it), else None."""
    missing = []
    q = Path(p).absolute()
    while True:
        try:
            if q.exists():
                break
        except OSError:  # ENAMETOOLONG: a name on the way is too long
            pass
        missing.append(q.name)
        q = q.parent
    try:
        limit = os.pathconf(q, "PC_NAME_MAX")
    except (OSError, ValueError):
        return None
    return next(((n, limit) for n in reversed(missing) if len(os.fsencode(n)) > limit), None)


def make_output_dir(path):
    """Creates the directory `path` with its missing parents; returns the directories it created,
    outermost first. When one cannot be created, those created before it are removed and
    UserError is raised."""
    missing = []
    q = Path(path).absolute()
    while not q.exists():
        missing.append(q)
        q = q.parent
    created = []
    try:
        for d in reversed(missing):
            d.mkdir()
            created.append(d)
    except BaseException as e:  # an error, Ctrl-C or SIGTERM: nothing made here is left
        remove_created_dirs(created)
        if isinstance(e, OSError):
            raise UserError(f"--out {str(path)!r}: cannot create it ({e.strerror or e})") from None
        raise
    return created


def remove_created_dirs(created):
    """Removes the directories make_output_dir created, innermost first, each only if it is empty
    (a directory that is not empty keeps its parents too)."""
    for d in reversed(created):
        try:
            d.rmdir()
        except OSError:
            break


@contextlib.contextmanager
def _signals_held():
    """Holds SIGINT and SIGTERM back until the block ends, then acts on the first that came, as its
    handler would have (python runs signal handlers on the main thread whichever thread the
    signal reached, so the handlers are swapped, not the thread's signal mask)."""
    import signal
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []
    before = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
        if pending:
            handler = before[pending[0]]
            if callable(handler):
                handler(pending[0], None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(pending[0])


class _OutputDir:
    """An output directory written all or nothing: the outputs go to a hidden temporary
    directory inside it and are moved into it only when the command succeeded, replacing
    files of the same names; other files in it are left alone. On failure (or
    interruption) nothing is left: not the temporary directory, nor the output directory
    when this call created it. `files`: the names of the output files, when known: check()
    refuses a name taken by a directory before any work. A name taken by the other kind
    found only when the results are moved (a directory where a file goes, or the other way
    round) stops the move before anything is moved, and the results are removed too."""

    def __init__(self, path, files=()):
        self.raw = str(path)
        self.path = Path(path)
        self.files = tuple(files)

    def check(self):
        """Raises UserError when the path cannot be an output directory, or an output file's
        name in it is taken by a directory (call before long work)."""
        check_output_dir(self.raw, self.files)

    def __enter__(self):
        self.check()
        self.created = make_output_dir(self.path)
        try:
            self.tmp = Path(tempfile.mkdtemp(prefix=".tiltsitter-partial-", dir=self.path))
        except OSError as e:
            remove_created_dirs(self.created)
            raise UserError(f"--out {str(self.path)!r}: cannot create it ({e.strerror or e})")
        return self.tmp

    def _fail(self):
        shutil.rmtree(self.tmp, ignore_errors=True)
        remove_created_dirs(self.created)

    def _move_in(self, items):
        previous = Path(tempfile.mkdtemp(prefix=".tiltsitter-previous-", dir=self.path))
        aside, moved = [], []
        try:
            for item in items:
                dest = self.path / item.name
                if dest.exists() or dest.is_symlink():
                    aside.append(item.name)
                    os.replace(dest, previous / item.name)
            for item in items:
                moved.append(item.name)
                os.replace(item, self.path / item.name)
        except OSError as e:
            # Undo what was done (a name whose rename failed is still where it was); a step of the
            # undo that fails leaves the earlier files where they are and says so.
            stuck = []
            for name in reversed(moved):
                if (self.path / name).exists() and not (self.tmp / name).exists():
                    try:
                        os.replace(self.path / name, self.tmp / name)
                    except OSError:
                        stuck.append(name)
            for name in reversed(aside):
                if (previous / name).exists() or (previous / name).is_symlink():
                    try:
                        os.replace(previous / name, self.path / name)
                    except OSError:
                        stuck.append(name)
            why = f"cannot move the results into place ({e.strerror or e})"
            if stuck:
                raise UserError(f"--out {str(self.path)!r}: {why}, nor put back the earlier "
                                f"{', '.join(sorted(set(stuck)))}: the earlier files are in {str(previous)!r}") from None
            previous.rmdir()
            raise UserError(f"--out {str(self.path)!r}: {why}: nothing was changed") from None
        shutil.rmtree(previous, ignore_errors=True)  # the earlier run's files that were replaced

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self._fail()
            return False
        try:
            items = sorted(self.tmp.iterdir())
            # All or nothing: a name taken by the other kind (a directory where an output file goes,
            # or a file or a symbolic link where an output directory goes) stops the move before
            # anything is moved.
            for item in items:
                dest = self.path / item.name
                item_dir = item.is_dir() and not item.is_symlink()
                if not (dest.exists() or dest.is_symlink()):
                    continue
                dest_dir = dest.is_dir() and not dest.is_symlink()
                if dest_dir != item_dir:
                    what = ("a directory" if dest_dir else "a symbolic link" if dest.is_symlink() else "a file")
                    raise UserError(f"--out {str(self.path)!r}: {str(dest)!r} is {what}, where the output "
                                    f"{'directory' if item_dir else 'file'} {item.name} goes; nothing was written "
                                    f"(remove or rename {str(dest)!r})")
            # The earlier run's files of the same names are first moved aside, then the results in;
            # if a rename fails every step is undone, so the directory holds the old files or the
            # new ones, never a mix. Ctrl-C and SIGTERM are held back while the names change hands
            # (delivered after it), so no step is cut in two.
            with _signals_held():
                self._move_in(items)
            self.tmp.rmdir()
        except BaseException:  # the results are removed: nothing partial is left
            self._fail()
            raise
        return False


def _toml_tables(path):
    """Top-level keys of a TOML file that load_config has already accepted."""
    try:
        import tomllib  # python >= 3.11
    except ImportError:  # pragma: no cover - older pythons: the backport, if installed
        try:
            import tomli as tomllib
        except ImportError:
            import re
            text = Path(path).read_text(encoding="utf-8")
            return set(re.findall(r"^\s*\[+\s*([A-Za-z0-9_-]+)", text, re.M)) | \
                set(re.findall(r"^\s*([A-Za-z0-9_-]+)\s*[.=]", text, re.M))
    text = Path(path).read_bytes().decode("utf-8-sig")  # a BOM, as the C++ loader accepts
    return set(tomllib.loads(text))


def _config(args):
    try:
        return load_config(getattr(args, "params", None), getattr(args, "wind", None))
    except ConfigError as e:
        raise UserError(str(e))


# ---------------------------------------------------------------- effectiveness
def cmd_effectiveness(args):
    cfg = _config(args)
    pitch = math.radians(args.pitch_deg)
    from ._core import trim
    t = trim(cfg, args.airspeed, pitch)
    if not t["balanced"]:
        what = "the weight" if args.airspeed < 1.0 else "the force along the flight path"
        raise UserError(f"--airspeed {args.airspeed:g} --pitch-deg {args.pitch_deg:g}: no trim: no thrust in "
                        f"[0, {t['max_thrust']:.3f}] N per rotor balances {what} there (the effectiveness is "
                        "taken at a trim point; below 1 m/s the weight is balanced, above it the force along "
                        "the flight path)")
    G, thrust = effectiveness(cfg, args.airspeed, pitch)
    print(f"Control effectiveness at airspeed {args.airspeed:g} m/s, pitch {args.pitch_deg:g} deg "
          f"(trim thrust {thrust:.3f} N per rotor)")
    print("rows: p, q, r in (rad/s^2)/unit; thrust in (m/s^2)/unit; units rad, rad, N, N, rad, rad")
    print(f"{'':>8}" + "".join(f"{n:>11}" for n in ACTUATOR_NAMES))
    for name, r in ROWS.items():
        print(f"{name:>8}" + "".join(f"{G[r, c]:11.3f}" for c in range(6)))
    rows = tg.targets_at(args.airspeed, pitch)
    if rows:
        print()
        print(f"{'derivative':<44}{'target':>9}{'model':>9}{'error':>9}")
        for act, row, target, desc in rows:
            model = G[ROWS[row], ACTUATOR_NAMES.index(act)]
            err = tg.error_pct(model, target)
            print(f"{act + ' -> ' + row + ': ' + desc:<44.44}{target:9.2f}{model:9.2f}{err:8.1f}%")
    else:
        print("\n(no calibration targets at this condition)")
    return 0


# ------------------------------------------------------------------- windtunnel
WT_ANGLES_DEG = (-63.0, -37.8, -18.9, 0.0, 18.9, 37.8, 63.0)
WT_THROTTLES = (0.0, 0.3, 0.5, 0.7)
WINDTUNNEL_FILES = ("windtunnel.csv", "windtunnel.png")


def windtunnel_table(cfg, airspeed=15.0):
    rows = []
    for actuator in ("tilt", "elevon"):
        for thr in WT_THROTTLES:
            for ang in WT_ANGLES_DEG:
                m = wind_tunnel_moments(cfg, airspeed, thr, actuator, math.radians(ang))
                rows.append({"actuator": actuator, "throttle": thr, "deflection_deg": ang,
                             "pitch_moment_Nm": float(m[0]), "roll_moment_Nm": float(m[1])})
    return rows


def cmd_windtunnel(args):
    _OutputDir(args.out, WINDTUNNEL_FILES).check()  # before the sweep, not after it
    cfg = _config(args)
    rows = windtunnel_table(cfg, args.airspeed)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    with _OutputDir(args.out, WINDTUNNEL_FILES) as out:
        with open(out / "windtunnel.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
        colors = {0.0: "tab:blue", 0.3: "tab:orange", 0.5: "tab:green", 0.7: "tab:red"}
        for ax, key, title in ((axes[0], "pitch_moment_Nm", "Pitch moment"),
                               (axes[1], "roll_moment_Nm", "Roll moment (about the flow axis)")):
            for actuator, style in (("elevon", "-o"), ("tilt", "--s")):
                for thr in WT_THROTTLES:
                    sel = [r for r in rows if r["actuator"] == actuator and r["throttle"] == thr]
                    ax.plot([r["deflection_deg"] for r in sel], [r[key] for r in sel], style,
                            color=colors[thr], ms=4,
                            label=f"{actuator}, throttle {int(thr * 100)} %")
            ax.set_xlabel("deflection of one actuator [deg]")
            ax.set_ylabel(f"{title.split(' (')[0]} [N m]")
            ax.set_title(f"{title}, {args.airspeed:g} m/s, AoA 0")
            ax.grid(True, alpha=0.3)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
        fig.tight_layout(rect=(0, 0.12, 1, 1))
        fig.savefig(out / "windtunnel.png", dpi=120)
        plt.close(fig)
    # Orderings the paper reports (MODELING.md), checked on the sweep's 63 deg points.
    def mag(actuator, thr, key):
        return max(abs(r[key]) for r in rows if r["actuator"] == actuator and r["throttle"] == thr)
    print(f"wind tunnel at {args.airspeed:g} m/s written to {args.out}/windtunnel.csv and windtunnel.png")
    print(f"{'throttle':>9}{'pitch tilt':>12}{'pitch elev':>12}{'roll tilt':>12}{'roll elev':>12}   (max |M| N m)")
    for thr in WT_THROTTLES:
        print(f"{int(thr * 100):>8}%{mag('tilt', thr, 'pitch_moment_Nm'):12.3f}{mag('elevon', thr, 'pitch_moment_Nm'):12.3f}"
              f"{mag('tilt', thr, 'roll_moment_Nm'):12.3f}{mag('elevon', thr, 'roll_moment_Nm'):12.3f}")
    return 0


# ------------------------------------------------------------------------- fly
FLY_FILES = ("log.csv", "summary.json", "track.png", "attitude.png", "actuators.png")


def cmd_fly(args):
    from ._core import run_flight, scenarios
    names = [n for n, _ in scenarios()]
    if args.scenario not in names:
        raise UserError(f"scenario {args.scenario!r} is unknown (choices: {', '.join(names)})")
    _OutputDir(args.out, FLY_FILES).check()  # before the flight, not after it
    cfg = _config(args)
    if args.controller is None:  # the params file's controller.variant if it sets one, else the default
        args.controller = {f["path"]: f["value"] for f in cfg.fields()}["controller.variant"]
    try:
        cfg.load_string(f'[controller]\nvariant = "{args.controller}"\n', "--controller")
    except ConfigError as e:
        raise UserError(str(e))
    # The wind: --wind if given, else the params file's [wind] table if it has one, else the
    # scenario's default preset.
    file_wind = args.params is not None and "wind" in _toml_tables(args.params)
    if args.wind is not None:
        wind = args.wind
    elif file_wind:
        wind = f"[wind] of {args.params}"
    else:
        from ._core import scenario_default_wind
        preset = scenario_default_wind(args.scenario)
        cfg.set_wind_preset(preset)
        wind = f"scenario default ({preset})"  # the preset that flew, as summary.json's "wind"
    print(f"flying {args.scenario!r} with the {args.controller.upper()} controller (wind {wind}, seed {args.seed})")
    last = [-1.0, ""]

    def progress(t, phase):
        if t - last[0] >= 10.0 or phase != last[1]:
            print(f"  t = {t:6.1f} s  {phase}", flush=True)
            last[0], last[1] = t, phase

    res = run_flight(cfg, args.scenario, args.seed, progress=progress)
    log, summ = res["log"], res["summary"]
    summ = {"scenario": args.scenario, "controller": args.controller, "seed": args.seed,
            "wind": wind, **summ}
    with _OutputDir(args.out, FLY_FILES) as out:
        cols = res["columns"]
        data = np.column_stack([log[c] for c in cols])
        np.savetxt(out / "log.csv", data, delimiter=",", header=",".join(cols), comments="", fmt="%.9g")
        (out / "summary.json").write_text(json.dumps(summ, indent=2))
        from . import plots
        plots.track(log, out / "track.png")
        plots.attitude(log, out / "attitude.png")
        plots.actuators(log, out / "actuators.png")
    _print_summary(summ)
    print(f"log, summary and plots in {args.out}/")
    return 0


def _print_summary(s):
    rows = [("result", "success" if s["success"] else f"FAILED: {s['failure']}"),
            ("flight time", f"{s['duration_s']:.1f} s ({s['real_time_factor']:.0f}x real time)")]
    for ph, t in s["phase_time_s"].items():
        rows.append((f"  {ph}", f"{t:.1f} s"))
    for w in s["waypoints"]:
        rows.append((f"waypoint {w['name']}", f"{'reached' if w['reached'] else 'MISSED'} (closest {w['closest_m']:.1f} m)"))
    ca = s["cruise_airspeed"]
    if ca["samples"]:
        rows.append(("cruise airspeed", f"{ca['mean']:.2f} m/s (5-95 %: {ca['p05']:.2f}-{ca['p95']:.2f})"))
    ff = s["forward_flight"]
    if ff["samples"]:
        rows.append(("forward flight", f"bank error mean {ff['roll_error_mean_deg']:.1f} deg, |sideslip| mean "
                                       f"{ff['sideslip_mean_deg']:.1f} deg (max {ff['sideslip_max_deg']:.1f})"))
    sat = s["saturation_fraction"]
    rows.append(("saturation", f"any {100 * sat['any']:.2f} %, tilt {100 * sat['tilt']:.2f} %, "
                               f"elevon {100 * sat['elevon']:.2f} %"))
    pe = s["position_error_m"]
    rows.append(("position error", f"mean {pe['mean']:.2f} m, rms {pe['rms']:.2f} m"))
    legs = [k for k in ("climb", "descent") if pe[f"{k}_mean"]]  # the vertical legs the flight flew
    if legs:
        rows.append(("vertical legs", ", ".join(f"{k} {pe[f'{k}_mean']:.3f} m" for k in legs) + " from the path "
                                      "(autopilot's estimate: " + " / ".join(f"{pe[f'{k}_mean_est']:.3f}" for k in legs)
                                      + " m)"))
    if s["pivot"]["handover_time_s"] >= 0:
        rows.append(("pivot take-off", f"hand-over after {s['pivot']['handover_time_s']:.2f} s, "
                                       f"overshoot {s['pivot']['overshoot_deg']:.1f} deg"))
    if s["landing"]["at_rest"]:
        rows.append(("landing", f"at rest, pitch {s['landing']['final_pitch_deg']:.1f} deg"))
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"  {k:<{w}}  {v}")


def cmd_scenarios(args):
    from ._core import scenarios
    rows = scenarios()
    width = max(len(name) for name, _ in rows)
    for name, desc in rows:
        print(f"  {name:<{width}}  {desc}")
    return 0


# --------------------------------------------------------------------- airframe
def cmd_airframe(args):
    cfg = _config(args)
    text = cfg.to_toml("# TRE-tailsitter airframe (tiltsitter); units and sources on every line.")
    if args.write is not None:
        from ._core import write_file_atomic
        from .export import _check_output, _refuse_overwriting_an_input, _status_stream
        out = _check_output(args.write, "--write")
        _refuse_overwriting_an_input(out, [("--params", args.params)], "--write")
        write_file_atomic(str(out), text)
        print(f"wrote {args.write}", file=_status_stream(out))
    else:
        sys.stdout.write(text)
    return 0


def build_parser():
    # No option abbreviations (`--param` for `--params`, `--res` for `--resume`): a script written
    # against today's options must not change meaning when an option is added.
    p = argparse.ArgumentParser(prog="tiltsitter", description="TRE-tailsitter simulation framework",
                                allow_abbrev=False)
    sub = p.add_subparsers(dest="command", required=True,
                           parser_class=functools.partial(argparse.ArgumentParser, allow_abbrev=False))

    def common(sp, wind=True):
        sp.add_argument("--params", action=Once, type=_params_file, help="TOML file overriding the embedded airframe")
        if wind:
            sp.add_argument("--wind", action=Once, choices=WIND_PRESETS, default="calm", help="wind preset")

    f = sub.add_parser("fly", help="fly a scenario with the baseline controller (default: the full mission)")
    f.add_argument("scenario", nargs="?", default="mission", help="scenario name (see `tiltsitter scenarios`)")
    f.add_argument("--controller", action=Once, choices=("tre", "e", "tr"), default=None,
                   help="tre: tilt + elevons, e: elevons only, tr: tilt only (default: the --params file's "
                        "controller.variant if it sets one, else tre)")
    f.add_argument("--params", action=Once, type=_params_file, help="TOML file overriding the embedded parameters")
    f.add_argument("--wind", action=Once, choices=WIND_PRESETS, default=None, help="wind preset (default: the scenario's)")
    f.add_argument("--seed", action=Once, type=_seed, default=0)
    f.add_argument("--out", action=Once, default="runs/fly", help="output directory")
    f.set_defaults(func=cmd_fly)

    sc = sub.add_parser("scenarios", help="list the built-in scenarios")
    sc.set_defaults(func=cmd_scenarios)

    e = sub.add_parser("effectiveness", help="control effectiveness of the force model vs the targets")
    common(e, wind=False)
    e.add_argument("--airspeed", action=Once, type=_nonneg_float("--airspeed", MAX_AIRSPEED, " m/s"), default=0.0, help="m/s")
    e.add_argument("--pitch-deg", action=Once, type=_pitch_deg, default=0.0, help="deg (0 hover, -90 forward flight)")
    e.set_defaults(func=cmd_effectiveness)

    w = sub.add_parser("windtunnel", help="the paper's wind-tunnel sweep: moments to CSV and PNG")
    common(w, wind=False)
    w.add_argument("--airspeed", action=Once, type=_nonneg_float("--airspeed", MAX_AIRSPEED, " m/s"), default=15.0, help="m/s")
    w.add_argument("--out", action=Once, default="runs/windtunnel", help="output directory")
    w.set_defaults(func=cmd_windtunnel)

    a = sub.add_parser("airframe", help="print (or write) the airframe parameters as TOML")
    common(a, wind=False)
    a.add_argument("--write", action=Once, help="write to this file (atomically)")
    a.set_defaults(func=cmd_airframe)

    from .export import add_parsers as add_export_parsers  # export, import-airframe
    add_export_parsers(sub)
    from .tune import add_parser as add_tune_parser  # tune
    add_tune_parser(sub)
    from .calibrate import add_parser as add_calibrate_parser  # calibrate
    add_calibrate_parser(sub)
    from .reproduce import add_parser as add_reproduce_parser  # reproduce
    add_reproduce_parser(sub)
    return p


def _refuse_undecodable(parser, args):
    """A command-line value (a file or directory name) that is not valid UTF-8 is refused, naming
    the option: the engine takes names as UTF-8 text (such bytes reach python as surrogates,
    which the bindings cannot pass on)."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[args.command]
    names = {a.dest: a.option_strings[0] if a.option_strings else (a.metavar or a.dest.upper())
             for a in sub._actions}
    for dest, value in vars(args).items():
        for v in value if isinstance(value, (list, tuple)) else (value,):
            text = os.fspath(v) if isinstance(v, (str, os.PathLike)) else None
            if isinstance(text, str):
                try:
                    text.encode("utf-8")
                except UnicodeEncodeError:
                    raise UserError(f"{names.get(dest, dest)} = {text!r}: is not valid UTF-8; the names of "
                                    "files and directories given to tiltsitter must be (rename it)") from None


_SIGNALLED = []  # the signals the command received (SIGINT, SIGTERM), in order


def _exit_on_sigterm():
    """SIGTERM (a job scheduler, `kill`) unwinds like Ctrl-C, so no partial output is left. Both
    are recorded: one that arrives while a module is being imported (the plots' lazy imports) can
    surface as another exception (RuntimeError from __set_name__, AttributeError of a half-made
    module), which main() then still reports as the interruption it was."""
    import signal
    if threading.current_thread() is threading.main_thread():
        def terminate(signum, frame):
            _SIGNALLED.append(signum)
            sys.exit(128 + signum)

        def interrupt(signum, frame):
            _SIGNALLED.append(signum)
            raise KeyboardInterrupt

        signal.signal(signal.SIGTERM, terminate)
        signal.signal(signal.SIGINT, interrupt)


def main(argv=None):
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except RepeatedOption as e:
        print(f"{e.prog}: error: {e}", file=sys.stderr)
        return 1
    args.__dict__.pop(_GIVEN, None)
    _SIGNALLED.clear()
    _exit_on_sigterm()
    try:
        return _run_command(parser, args)
    except BaseException:
        if not _SIGNALLED:
            raise
        # Whatever the exception the signal surfaced as: the cleanup has run, nothing partial is left.
        import signal
        sig = _SIGNALLED[0]
        print(f"tiltsitter {args.command}: {'interrupted' if sig == signal.SIGINT else 'terminated'}",
              file=sys.stderr)
        return 128 + sig


def _run_command(parser, args):
    """The command, with its errors reported (exit 1) and Ctrl-C's exit status."""
    try:
        _refuse_undecodable(parser, args)
        return args.func(args)
    except (UserError, ConfigError, ValueError, OSError) as e:
        if _SIGNALLED:  # what a signal surfaced as (reported as the interruption by main())
            raise
        if not isinstance(e, OSError):
            print(f"tiltsitter {args.command}: error: {e}", file=sys.stderr)
            return 1
        # a file the command reads or writes: named by the error
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        print(f"tiltsitter {args.command}: error: {where}{e.strerror or e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C: the command's own cleanup has run (nothing partial is left)
        print(f"tiltsitter {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

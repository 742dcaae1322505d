"""`tiltsitter export` and `tiltsitter import-airframe`: parameters <-> Paparazzi airframe files.

The conversions (actuator order, PPRZ units, G1 scaling, pivot gains, the
weight-schedule table) are in C++ (optim/src/paparazzi.cc); see docs/paparazzi.md.
"""
import os
import re
import sys
from pathlib import Path

from . import ConfigError, load_config
from ._core import (export_airframe_xml, export_c_header, import_airframe, merge_airframe,
                    write_file_atomic)

FORMATS = ("paparazzi", "c-header")
DEFAULT_NAME = "tiltsitter"  # the airframe name of a new XML file


def _read_text(path, what):
    from .cli import not_a_file
    p = Path(path)
    why = not_a_file(path)
    if why:
        raise ValueError(f"{what} = {str(path)!r}: {why}")
    try:
        return p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not UTF-8 text (byte {e.start})")
    except OSError as e:  # a read error names no file by itself
        raise ValueError(f"{what} = {str(path)!r}: cannot read ({e.strerror or e})") from None


def _mapping_note(cfg):
    """A note when CTRL_EFF_CALC_MAPPING (the firmware's rad per PPRZ of the servos, written from
    the controller model's servo range) is not the plant's servo travel: the firmware would then
    scale every servo effectiveness by the ratio, or None."""
    f = {x["path"]: x["value"] for x in cfg.fields()}
    model, plant = f["controller.model.max_tilt_deg"], f["actuators.max_tilt_deg"]
    # Within 1 %: the reference airframe's MAPPING (0.0001148, 63.14 deg) against the paper's 63.
    if all(abs(model / f[p] - 1.0) <= 0.01 for p in ("actuators.max_tilt_deg", "actuators.max_elevon_deg")):
        return None
    return (f"CTRL_EFF_CALC_MAPPING is written from controller.model.max_tilt_deg = {model:g} deg at 9600 "
            f"PPRZ, but the simulated servos travel actuators.max_tilt_deg = {plant:g} / max_elevon_deg = "
            f"{f['actuators.max_elevon_deg']:g} deg: the firmware takes MAPPING as the servos' rad per PPRZ, so "
            "unless the airframe's <servos> travel is that range too its servo effectiveness and rate limit are "
            "off by their ratio")


def _status_stream(out):
    """Where a command's status lines go: stdout, unless the output written is stdout's own file
    (`-o /dev/stdout`, into a pipe, a terminal or `>> log`): then stderr, so that they do not end
    up in the output."""
    try:
        if os.path.samestat(os.stat(out), os.fstat(sys.stdout.fileno())):
            return sys.stderr
    except (OSError, ValueError, AttributeError):  # no stdout file (closed, replaced by a test)
        pass
    return sys.stdout


def _check_output(path, flag="-o"):
    if not str(path):
        raise ValueError(f"{flag} = '': is empty: must name a file")
    out = Path(path)
    if out.is_dir():
        raise ValueError(f"{flag} = {str(path)!r}: is a directory")
    parent = out.resolve().parent
    via = f" (where the symbolic link points: {str(out.resolve())!r})" if out.is_symlink() else ""
    shown = str(parent) if via else str(out.parent)
    if parent.exists() and not parent.is_dir():
        raise ValueError(f"{flag} = {str(path)!r}: {shown!r} is a file, not a directory{via}")
    if not parent.is_dir():
        raise ValueError(f"{flag} = {str(path)!r}: directory {shown!r} does not exist{via}")
    return out


def _refuse_overwriting_an_input(out, inputs, flag="-o"):
    """Raises ValueError when the output file `out` is one of the input files (the same file
    after symbolic links, or a hard link to it): writing it would replace what is read.
    `inputs`: (what, path) pairs, path None for an input not given."""
    for what, path in inputs:
        if path is None or not Path(path).is_file():
            continue
        try:
            same = os.path.samefile(out, path)
        except OSError:  # the output does not exist (yet): it is no input
            same = False
        if same:
            via = "" if str(out) == str(path) else " (the same file)"
            raise ValueError(f"{flag} = {str(out)!r}: is the input {what} {str(path)!r}{via}; writing it would "
                             "replace the input: write to another file")


def _exported(params, export, *args):
    """`export(*args)`; an error about the parameters names their file (the
    exporter's own checks speak of "<export>")."""
    try:
        return export(*args)
    except ConfigError as e:
        if not str(e).startswith("<export>"):
            raise  # an error in the airframe file of a merge, naming that file
        origin = str(params) if params is not None else "<embedded defaults>"
        lines = [line.removeprefix("<export>: ") for line in str(e).splitlines()]
        raise ConfigError("\n".join(f"{origin}: cannot export: {line}" for line in lines)) from None


def cmd_export(args):
    if args.params_pos is not None and args.params is not None:
        raise ValueError("give the parameter file either as PARAMS or as --params, not both")
    params = args.params_pos if args.params_pos is not None else args.params
    if params is not None:  # clear message for a missing file before the TOML loader runs
        _read_text(params, "PARAMS" if args.params_pos is not None else "--params")
    merge = args.airframe is not None  # an empty --airframe is refused by _read_text, not ignored
    if merge and args.format != "paparazzi":
        raise ValueError(f"--airframe: only with --format paparazzi (got --format {args.format})")
    if args.name is not None and (args.format != "paparazzi" or merge):
        # A C header has no airframe name; a merge keeps the existing file's (it edits values only).
        raise ValueError(f"--name = {args.name!r}: names a new airframe file: not with "
                         + (f"--format {args.format}" if args.format != "paparazzi" else
                            f"--airframe (the merge keeps the name in {args.airframe})"))
    out = _check_output(args.output)
    # The merge's airframe may be its own output (`--airframe X -o X` edits X in place); the
    # parameter file may not.
    _refuse_overwriting_an_input(out, [("PARAMS" if args.params_pos else "--params", params)])
    cfg = load_config(params)
    if args.format == "c-header":
        text = _exported(params, export_c_header, cfg)
        changes = None
    elif merge:
        airframe = _read_text(args.airframe, "--airframe")
        text, changes, notes = _exported(params, merge_airframe, airframe, str(args.airframe), cfg)
    else:
        name = DEFAULT_NAME if args.name is None else args.name
        if not re.fullmatch(r"[A-Za-z0-9_.\-]{1,64}", name):
            raise ValueError(f"--name = {name!r}: the airframe name must be 1 to 64 letters, digits, '_', '-' or '.'")
        text = _exported(params, export_airframe_xml, cfg, name)
        changes = None
    write_file_atomic(str(out), text)
    source = params or "the embedded default parameters"
    status = _status_stream(out)
    if args.format == "paparazzi":
        note = _mapping_note(cfg)
        if note:
            print(f"note: {note}", file=sys.stderr)
    if changes is None:
        print(f"wrote {out} ({args.format}) from {source}", file=status)
    else:
        print(f"merged {source} into {args.airframe} -> {out}: {len(changes)} change(s)", file=status)
        for c in changes:
            print(f"  {c}", file=status)
        for n in notes:
            print(f"note: {n}", file=sys.stderr)
    return 0


def cmd_import_airframe(args):
    xml = _read_text(args.airframe, "AIRFRAME")
    if args.params is not None:
        _read_text(args.params, "--params")
    out = _check_output(args.output)
    _refuse_overwriting_an_input(out, [("AIRFRAME", args.airframe), ("--params", args.params)])
    base = load_config(args.params)
    cfg, notes, imported = import_airframe(xml, str(args.airframe), base)
    header = [f"# Parameters imported from the Paparazzi airframe {args.airframe} by tiltsitter import-airframe.",
              f"# {len(imported)} values come from the file (docs/paparazzi.md); the others are "
              + (f"those of {args.params}." if args.params else "the embedded defaults.")]
    header += [f"# note: {n}" for n in notes]
    write_file_atomic(str(out), cfg.to_toml("\n".join(header)))
    status = _status_stream(out)
    print(f"wrote {out}: {len(imported)} values imported from {args.airframe}", file=status)
    for n in notes:
        print(f"  note: {n}", file=status)
    return 0


def add_parsers(sub):
    """Registers `export` and `import-airframe` on the CLI's subparsers."""
    from .cli import Once
    e = sub.add_parser("export", help="export controller parameters to a Paparazzi airframe file or C header")
    e.add_argument("params_pos", nargs="?", metavar="PARAMS", help="TOML parameter file (default: embedded)")
    e.add_argument("--params", action=Once, help="TOML parameter file (same as PARAMS)")
    e.add_argument("--format", action=Once, choices=FORMATS, default="paparazzi", help="output format")
    e.add_argument("-o", "--output", action=Once, required=True, help="output file (written atomically)")
    e.add_argument("--airframe", action=Once, help="existing airframe XML to merge into (only changed values are edited)")
    e.add_argument("--name", action=Once, help=f"airframe name of a new XML file (default {DEFAULT_NAME}; "
                                                "not with --airframe or --format c-header)")
    e.set_defaults(func=cmd_export)

    i = sub.add_parser("import-airframe", help="read a Paparazzi airframe file into a parameter TOML")
    i.add_argument("airframe", metavar="AIRFRAME", help="airframe XML file")
    i.add_argument("-o", "--output", action=Once, required=True, help="TOML file to write (loadable by --params)")
    i.add_argument("--params", action=Once, help="base TOML parameter file (default: embedded)")
    i.set_defaults(func=cmd_import_airframe)


__all__ = ["add_parsers", "cmd_export", "cmd_import_airframe", "ConfigError"]

"""`tiltsitter calibrate TARGETS.toml`: fit the force model's free parameters to effectiveness targets.

The targets file declares the free parameters (config paths with bounds, as
a sweep's [params]), the targets (entries of the effectiveness matrix G at
trim points) and the NLopt settings; the fit is C++ (optim/src/calibration.cc).
Files in --out (written together, only on success):
  calibration.md  fitted values and the per-target table (target, model before and after, error)
  fitted.toml     base file + fitted values (loadable by `fly --params`)
The report is also printed. See docs/tuning.md.
"""
import sys
import time
from pathlib import Path

from ._core import calibrate, load_calibration
from .targets import error_pct


FILES = ("calibration.md", "fitted.toml")


def _maxeval(text):
    from .cli import INT_RULE, decimal_int
    v = decimal_int(text)
    if v is None:
        raise ValueError(f"--maxeval = {text!r}: {INT_RULE}, in [1, 1000000]")
    if not 1 <= v <= 1000000:
        raise ValueError(f"--maxeval = {text}: must be an integer in [1, 1000000]")
    return v


def _cell(text):
    """Text for a markdown table cell: a `|` would start another column and a line break end the row."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _target_name(t):
    return _cell(t["description"]) or f"{t['actuator']} -> {t['row']}"


def _pct(model, target):
    """The error column: one decimal, or 4 significant digits beyond +-1e5 % (a far-off model printed
    every digit of its error)."""
    e = error_pct(model, target)
    return f"{e:+.1f} %" if abs(e) < 1e5 else f"{e:+.4g} %"


def report_text(spec, result, source):
    """calibration.md: the fit and the per-target table (deterministic: no timings, no absolute paths)."""
    base = f"`{spec.base_path}`" if spec.base_path else "the embedded defaults"
    lines = [f"# Calibration: {Path(source).stem}", "",
             f"targets `{source}`, base {base}; {spec.algorithm}, {result['evaluations']} evaluations "
             f"(maxeval {spec.maxeval}, xtol {spec.xtol:g}; stop: {result['stop_reason']})",
             "",
             "cost = sum of weight * log(model / target)^2: "
             f"{result['initial_cost']:.6g} before, {result['cost']:.6g} after"]
    if result["kept_start"]:
        lines.append("(no evaluated point the model accepts cost less than the start: the fitted values are the "
                     "start's)")
    lines += ["", "## Parameters", "",
             "| parameter | path | before | fitted | bounds |", "|---|---|---|---|---|"]
    for p, x0, x in zip(spec.params, result["initial_x"], result["x"]):
        lines.append(f"| {_cell(p['name'])} | `{p['path']}` | {x0:.6g} | {x:.6g} | "
                     f"[{p['lower']:g}, {p['upper']:g}] {p['scale']} |")
    lines += ["", "## Targets", "",
              "G entries: p, q, r in (rad/s^2)/unit, thrust in (m/s^2)/unit; units rad (tilt, elevon), N (thrust)",
              "",
              "| target | airspeed m/s | pitch deg | G entry | weight | target | model before | error before "
              "| model after | error after |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for t, m0, m in zip(spec.targets, result["initial_model"], result["model"]):
        lines.append(f"| {_target_name(t)} | {t['airspeed']:g} | {t['pitch_deg']:g} | {t['actuator']} -> {t['row']} "
                     f"| {t['weight']:g} | {t['value']:.4g} | {m0:.4g} | {_pct(m0, t['value'])} "
                     f"| {m:.4g} | {_pct(m, t['value'])} |")
    return "\n".join(lines) + "\n"


def fitted_header(spec, result, source):
    return (f"tiltsitter calibrate {Path(source).name}: {spec.algorithm}, {result['evaluations']} evaluations, "
            f"cost {result['initial_cost']:.6g} -> {result['cost']:.6g}\n"
            + "".join(f"{p['name']} ({p['path']}) = {x!r}\n" for p, x in zip(spec.params, result["x"])))


def cmd_calibrate(args):
    from .cli import _OutputDir, not_a_file
    source = args.targets
    for what, path in (("TARGETS", source), ("--params", args.params)):
        why = None if path is None else not_a_file(path)
        if why:
            raise ValueError(f"{what} = {path!r}: {why}")
    maxeval = _maxeval(args.maxeval) if args.maxeval is not None else None
    if args.algorithm == "":
        raise ValueError("--algorithm = '': is empty: must name an NLopt algorithm (e.g. LN_BOBYQA)")
    if args.out is not None and not args.out:
        raise ValueError("--out '': must name a directory")
    out = Path(args.out) if args.out else Path("runs/calibrate") / Path(source).stem
    _OutputDir(out, FILES).check()  # before the fit, not after it
    # Validated (file, --params, --algorithm, --maxeval) before anything is computed or written.
    spec = load_calibration(source, args.algorithm or "", maxeval, args.params or "")
    t0 = time.perf_counter()
    result = calibrate(spec)
    elapsed = time.perf_counter() - t0
    report = report_text(spec, result, source)
    fitted = spec.fitted_toml(result["x"], fitted_header(spec, result, source))
    with _OutputDir(out, FILES) as tmp:
        (tmp / "calibration.md").write_text(report)
        (tmp / "fitted.toml").write_text(fitted)
    sys.stdout.write(report)
    print(f"\ncalibration.md and fitted.toml in {out}/")
    print(f"fit: {result['evaluations']} evaluations in {elapsed:.2f} s", file=sys.stderr)
    return 0


def add_parser(sub):
    """Registers `calibrate` on the CLI's subparsers."""
    from .cli import Once
    c = sub.add_parser("calibrate", help="fit the force model's free aero parameters to effectiveness targets (NLopt)")
    c.add_argument("targets", metavar="TARGETS.toml",
                   help="targets file (see docs/tuning.md, experiments/calibration/modeling_targets.toml)")
    c.add_argument("--out", action=Once, help="output directory (default runs/calibrate/<targets file name>)")
    c.add_argument("--params", action=Once, metavar="BASE.toml", help="base parameter file (replaces the file's [fit] base, which is then not read)")
    c.add_argument("--algorithm", action=Once, help="NLopt algorithm (replaces [fit] algorithm; default LN_BOBYQA)")
    c.add_argument("--maxeval", action=Once, help="cost evaluations (replaces [fit] maxeval; default 500)")
    c.set_defaults(func=cmd_calibrate)


__all__ = ["add_parser", "cmd_calibrate", "report_text"]

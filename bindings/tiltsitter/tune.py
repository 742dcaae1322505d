"""`tiltsitter tune SWEEP.toml`: NLopt over controller gains and weight schedules.

The optimiser, the objective and the flights are in C++ (optim/src/tuner.cc);
this layer writes the history, resumes from it, and reports. Files in --out:
  sweep.toml     copy of the sweep (a resume must use the same one)
  sweep_base.toml copy of the sweep's base parameter file (empty: the embedded
                 defaults; a resume must use the same one)
  baseline.json  the baseline flights on the tuning seeds (normalisation; a resume
                 flies them again and requires them bit for bit)
  history.csv    every evaluation: parameters, cost, constraints, metric means, every flight's
                 metrics (a resume recomputes the rest from them and requires it bit for bit),
                 wall time
  best.toml      base file + best parameters (loadable by `fly --params`, `export`)
  heldout.json, report.md, convergence.png   baseline vs tuned on the held-out seeds
Every file is written atomically (temporary file + rename); history.csv after
each evaluation, so a killed run resumed with --resume loses and repeats nothing.
See docs/tuning.md.
"""
import csv
import io
import json
import math
import os
import sys
import time
from pathlib import Path

from ._core import METRIC_NAMES, Tuner, load_sweep, write_file_atomic

# Version of the objective's cost (failure cost, means, constraints; optim/src/objective.cc),
# recorded in baseline.json: a resume refuses evaluations costed by another one. 2: failures
# cost P (2 - progress / 2), means over successful flights, the baseline a candidate for best.
COST_MODEL = 2
HISTORY = "history.csv"
# Every file a run writes in --out (a resume rewrites them too).
OUTPUT_FILES = ("sweep.toml", "sweep_base.toml", "baseline.json", HISTORY, "best.toml", "heldout.json",
                "report.md", "convergence.png")
FIXED = ("start", "eval")


def _positive_int(name, hi):
    def parse(text):
        from .cli import INT_RULE, decimal_int
        v = decimal_int(text)
        if v is None:
            raise ValueError(f"{name} = {text!r}: {INT_RULE}")
        if not 1 <= v <= hi:
            raise ValueError(f"{name} = {text!r}: must be in [1, {hi}]")
        return v
    return parse


def history_columns(sweep, flights=True):
    """The header of history.csv; without `flights`, the one written before the flights were recorded."""
    cols = list(FIXED) + [p["name"] for p in sweep.params] + ["cost", "feasible", "failures"]
    cols += [f"g_{c['name']}" for c in sweep.constraints]
    for s in sweep.scenarios:
        cols += [f"{s['name']}.{m}" for m in METRIC_NAMES]
    if flights:  # every flight of the evaluation (Jobs order: scenario-major, then seed)
        for s in sweep.scenarios:
            for seed in sweep.tuning_seeds:
                cols += [f"{s['name']}.seed{seed}.{m}" for m in METRIC_NAMES]
    return cols + ["wall_time_s"]


def record_row(sweep, r):
    row = [r["start"], r["eval"]] + [repr(float(v)) for v in r["x"]]
    row += [repr(float(r["cost"])), int(bool(r["feasible"])), int(r["failures"])]
    row += [repr(float(g)) for g in r["constraints"]]
    for m in r["scenario_means"]:
        row += [repr(float(v)) for v in m]
    for m in r["flights"]:
        row += [repr(float(v)) for v in m]
    return row + [f"{r['wall_time']:.4f}"]


def _flight_metric_rule(metric, v, success):
    """Why the value `v` of `metric` in one flight is no value a flight gives ("" if it could be)."""
    if not math.isfinite(v):
        return "must be finite"
    if metric == "success":
        return "" if v in (0.0, 1.0) else "must be 0 or 1"
    if metric == "progress":
        if not 0.0 <= v <= 1.0:
            return "must be in [0, 1]"
        return "must be 1 in a successful flight" if success == 1.0 and v != 1.0 else ""
    if metric == "handover_time":
        return "" if v == -1.0 or v >= 0 else "must be -1 (no hand-over) or >= 0"
    if metric.startswith("saturation_"):
        return "" if 0.0 <= v <= 1.0 else "must be in [0, 1] (a fraction of the control steps)"
    return "" if v >= 0 else "must be >= 0"


def _csv_line(cells):
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def history_text(sweep, records):
    # A record's line is formatted once (kept in the record): the file is rewritten after every
    # evaluation, and a row holds every flight of its evaluation.
    lines = [_csv_line(history_columns(sweep))]
    for r in records:
        if "_csv" not in r:
            r["_csv"] = _csv_line(record_row(sweep, r))
        lines.append(r["_csv"])
    return "".join(lines)


def read_history(sweep, path):
    """Records of history.csv (as Tuner.run takes them); errors name the file, the line and the column."""
    from .cli import decimal_float, decimal_int
    cols = history_columns(sweep)
    n_par, n_con, n_scn = len(sweep.params), len(sweep.constraints), len(sweep.scenarios)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a history written by tune (not UTF-8 text: {e.reason} at byte {e.start})")
    if rows and rows[0] == history_columns(sweep, flights=False):
        raise ValueError(f"{path}: written by a tune that did not record the flights of each evaluation, so its "
                         "costs cannot be checked against them (docs/tuning.md); use another --out")
    if not rows or rows[0] != cols:
        raise ValueError(f"{path}: header does not match the sweep (parameters, constraints, scenarios or tuning "
                         "seeds changed); use another --out")
    n_seeds = len(sweep.tuning_seeds)
    i_feasible = len(FIXED) + n_par + 1  # after the parameters and the cost
    first_flight = cols.index("wall_time_s") - n_scn * n_seeds * len(METRIC_NAMES)
    out = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(cols):
            raise ValueError(f"{path}:{line}: {len(row)} columns, expected {len(cols)}")
        at = f"{path}:{line}"
        if row[i_feasible] not in ("0", "1"):
            raise ValueError(f"{at}: feasible = {row[i_feasible]!r}: must be 0 or 1")
        cells = iter(enumerate(row))

        def number():
            i, text = next(cells)
            # As repr writes it: python's float() also takes "1_0", blanks and other scripts' digits.
            v = float(text) if text in ("nan", "inf", "-inf") else decimal_float(text)
            if v is None:
                raise ValueError(f"{at}: {cols[i]} = {text!r}: must be a number as tune writes it (ASCII "
                                 "decimal, e.g. 0.25 or 1e-3, or nan, inf, -inf)")
            return v

        def integer(lo, hi, why=""):
            i, text = next(cells)
            v = decimal_int(text)
            if v is None or not lo <= v <= hi:
                shown = text if v is not None else repr(text)
                raise ValueError(f"{at}: {cols[i]} = {shown}: {why}must be an integer in [{lo}, {hi}]")
            return v

        # Refused here, before any flight, when they are no start, evaluation or failure count of
        # this sweep (Tuner.run takes them as C++ ints).
        r = {"start": integer(0, sweep.starts - 1, f"not a start of this sweep (starts = {sweep.starts}): "),
             "eval": integer(0, sweep.maxeval - 1, "not an evaluation of this sweep (a start makes evaluations "
                                                   "0 to maxeval - 1): "),
             "where": at}
        r["x"] = [number() for _ in range(n_par)]
        r["cost"] = number()
        r["feasible"] = next(cells)[1] == "1"
        r["failures"] = integer(0, n_scn * n_seeds, f"the count of failed flights (of {n_scn * n_seeds} per "
                                                    "evaluation: scenarios x tuning seeds): ")
        r["constraints"] = [number() for _ in range(n_con)]
        r["scenario_means"] = [[number() for _ in METRIC_NAMES] for _ in range(n_scn)]
        r["flights"] = [[number() for _ in METRIC_NAMES] for _ in range(n_scn * n_seeds)]
        r["wall_time"] = number()
        if not math.isfinite(r["cost"]):
            raise ValueError(f"{at}: cost = {r['cost']}: must be finite")
        if not (math.isfinite(r["wall_time"]) and r["wall_time"] >= 0):
            raise ValueError(f"{at}: wall_time_s = {row[-1]!r}: must be finite and >= 0")
        # What a flight can give (the rest of the row is recomputed from the flights by Tuner.run).
        for k, m in enumerate(r["flights"]):
            for i, name in enumerate(METRIC_NAMES):
                why = _flight_metric_rule(name, m[i], m[0])
                if why:
                    col = first_flight + k * len(METRIC_NAMES) + i
                    raise ValueError(f"{at}: {cols[col]} = {row[col]}: {why}")
        out.append(r)
    return out


def _fmt_time(s):
    if not math.isfinite(s) or s < 0:
        return "--"
    s = int(round(s))
    return f"{s // 3600}h{s // 60 % 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


NO_FEASIBLE = "(no feasible evaluation)"


class Progress:
    """One line: evaluations, best cost, last cost, ETA (rewritten in place on a terminal).

    The best is the lowest feasible cost; until an evaluation is feasible, the lowest cost,
    marked "(no feasible evaluation)"."""

    def __init__(self, total, stream=sys.stderr):
        self.total, self.stream = total, stream
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.n = self.new = 0
        self.best = math.inf
        self.best_feasible = False
        self.t_new = 0.0

    def consider(self, r):
        if r["feasible"] and not self.best_feasible:
            self.best, self.best_feasible = r["cost"], True
        elif r["feasible"] == self.best_feasible:
            self.best = min(self.best, r["cost"])

    def update(self, r):
        self.n += 1
        self.consider(r)
        if not r.get("replayed"):
            self.new += 1
            self.t_new += r["wall_time"]
        eta = (self.total - self.n) * self.t_new / self.new if self.new else math.nan
        line = (f"[tune] eval {self.n}/{self.total}  start {r['start']}  cost {r['cost']:.4f}  "
                f"best {self.best:.4f}{'' if self.best_feasible else ' ' + NO_FEASIBLE}  ETA {_fmt_time(eta)}")
        if self.tty:
            self.stream.write("\r" + line + "\033[K")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def done(self):
        if self.tty:
            self.stream.write("\n")


def _plot_convergence(records, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    costs = [r["cost"] for r in records]
    best, b = [], math.inf
    for r in records:
        if r["feasible"]:
            b = min(b, r["cost"])
        best.append(b if math.isfinite(b) else float("nan"))
    ax.plot(range(1, len(costs) + 1), costs, ".", color="0.6", label="evaluation")
    ax.plot(range(1, len(best) + 1), best, "-", color="tab:blue", label="best feasible")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="baseline")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("cost (baseline = 1)")
    ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    # Written to a temporary file and renamed into place. The name is set before the file exists,
    # so a failed save, Ctrl-C or SIGTERM (SystemExit) at any point removes what was written.
    tmp = path.with_name(f".{path.name}.tmp.{os.getpid()}")
    try:
        fig.savefig(tmp, dpi=110, format="png")
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:  # not created (or already renamed)
            pass
        raise
    finally:
        plt.close(fig)


def _best_where(result):
    """Which point is best: an evaluation, or the baseline; with the feasibility marker."""
    where = ("the baseline (the base values; no evaluation was better)" if result["best_is_baseline"]
             else f"start {result['best_start']}, evaluation {result['best_eval']}")
    return where + ("" if result["best_feasible"] else " " + NO_FEASIBLE)


def _finite_or_none(v):
    """NaN (a mean over no successful flight) as JSON null."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite_or_none(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite_or_none(x) for x in v]
    return v


def best_header(sweep_path, sweep, result, best_x, held=None):
    """best.toml's comment header: the run, the best point, what a reader should know."""
    text = (f"tiltsitter tune {sweep_path.name}: {sweep.algorithm}, {result['evaluations']} evaluations\n"
            f"best: {_best_where(result)}\n"
            f"cost {result['best_cost']:.6g} on the tuning seeds (baseline 1)")
    if held is None:
        text += "; held-out comparison not done\n"
    else:
        text += f"; held-out {held['tuned_cost']:.6g} vs baseline {held['baseline_cost']:.6g}\n"
    text += "".join(f"{p['name']} ({p['path']}) = {x!r}\n" for p, x in zip(sweep.params, best_x))
    notes = list(sweep.notes) + (list(held["notes"]) if held else [])
    return text + "".join(f"note: {n}\n" for n in notes)


def report_text(sweep, result, held, best_x):
    lines = [f"# Tuning report: {sweep.name or Path(sweep.origin).stem}", "",
             f"sweep `{sweep.origin}`, algorithm {sweep.algorithm}"
             + (f" + {sweep.local_algorithm}" if sweep.local_algorithm else "")
             + f", {result['evaluations']} evaluations ({sweep.starts} start(s), stop: "
             + ", ".join(result["stop_reasons"]) + ")",
             f"tuning seeds {list(sweep.tuning_seeds)}, held-out seeds {list(sweep.heldout_seeds)}", "",
             f"best: {_best_where(result)}", "",
             "## Parameters", "", "| parameter | path | base | initial | tuned | bounds |",
             "|---|---|---|---|---|---|"]
    for p, x in zip(sweep.params, best_x):
        lines.append(f"| {p['name']} | `{p['path']}` | {p['base']:.6g} | {p['initial']:.6g} | {x:.6g} | "
                     f"[{p['lower']:g}, {p['upper']:g}] {p['scale']} |")
    change = 100.0 * (held["tuned_cost"] - held["baseline_cost"]) / held["baseline_cost"]
    n = len(sweep.heldout_seeds)
    lines += ["", "## Held-out seeds", "",
              f"cost on the tuning seeds: {result['best_cost']:.4f} (baseline 1)"
              + ("" if result["best_feasible"] else f" {NO_FEASIBLE}: no evaluation met the constraints"),
              f"cost on the held-out seeds: baseline {held['baseline_cost']:.4f}, tuned {held['tuned_cost']:.4f} "
              f"({change:+.1f} %); failed flights: baseline {held['baseline_failures']}, "
              f"tuned {held['tuned_failures']}", ""]
    notes = list(sweep.notes) + list(held["notes"])
    if notes:
        lines += [f"Note: {x}" for x in notes] + [""]
    lines += ["Metric means: success and progress over every flight, the others over the successful flights "
              "only (— where none succeeded).", ""]
    for i, s in enumerate(sweep.scenarios):
        weights = dict(s["metrics"])
        lines += [f"### {s['name']} (weight {s['weight']:g})", "",
                  f"successful flights: baseline {held['baseline_successes'][i]} of {n}, "
                  f"tuned {held['tuned_successes'][i]} of {n}", "",
                  "| metric | weight | baseline | tuned | change |", "|---|---|---|---|---|"]
        for k, m in enumerate(METRIC_NAMES):
            b, t = held["baseline_means"][i][k], held["tuned_means"][i][k]
            ok = math.isfinite(b) and math.isfinite(t)
            ch = f"{100 * (t - b) / abs(b):+.1f} %" if ok and b else "—"
            show = lambda v: f"{v:.4g}" if math.isfinite(v) else "—"  # noqa: E731
            lines.append(f"| {m} | {weights.get(m, '')} | {show(b)} | {show(t)} | {ch} |")
        lines.append("")
    return "\n".join(lines)


def _same_number(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _baseline_flights_rule(flights):
    """Why baseline.json's "flights" is not one tune writes ("" if it is): a list of flights, each a
    list of len(METRIC_NAMES) numbers."""
    for k, f in enumerate(flights):
        if not isinstance(f, list) or len(f) != len(METRIC_NAMES):
            shown = json.dumps(f)
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            return (f"flights[{k}] = {shown}: must be a list of {len(METRIC_NAMES)} numbers (one flight's "
                    "metrics in METRIC_NAMES order)")
        for i, v in enumerate(f):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return f"flights[{k}][{i}] ({METRIC_NAMES[i]}) = {json.dumps(v)}: must be a number"
    return ""


def _check_recorded_baseline(sweep, recorded, flown, path):
    """Raises ValueError naming the first flight and metric where the baseline flown now differs from
    the one recorded in `path`."""
    seeds = list(sweep.tuning_seeds)
    if len(recorded) != len(flown):
        raise ValueError(f"--resume: {path} holds {len(recorded)} baseline flights, the sweep flies {len(flown)}: "
                         "not this sweep's baseline (use another --out)")
    for k, (a, b) in enumerate(zip(recorded, flown)):
        if len(a) != len(b) or not all(_same_number(x, y) for x, y in zip(a, b)):
            i = next((j for j, (x, y) in enumerate(zip(a, b)) if not _same_number(x, y)), min(len(a), len(b)))
            scenario = sweep.scenarios[k // len(seeds)]["name"] if seeds else "?"
            metric = METRIC_NAMES[i] if i < len(METRIC_NAMES) else f"#{i}"
            was = a[i] if i < len(a) else "absent"
            now = b[i] if i < len(b) else "absent"
            raise ValueError(f"--resume: the baseline flown now differs from {path} (scenario {scenario}, seed "
                             f"{seeds[k % len(seeds)]}, {metric}: recorded {was!r}, now {now!r}): the code, the "
                             "model or the embedded defaults changed since the recorded flights, so the resumed "
                             "evaluations would not be comparable (use another --out)")


def cmd_tune(args):
    from .cli import check_output_dir, make_output_dir, not_a_file, remove_created_dirs
    sweep_path = Path(args.sweep)
    why = not_a_file(args.sweep)
    if why:
        raise ValueError(f"SWEEP = {args.sweep!r}: {why}")
    threads = _positive_int("--threads", 256)(args.threads)
    if args.dask is not None:  # '' too: it is no address
        from .dask_eval import parse_address
        parse_address(args.dask)
    sweep = load_sweep(str(sweep_path))  # validated before anything is written or flown
    runner = None
    if not args.out and sweep.name and (sweep.name in (".", "..") or any(c in sweep.name for c in "/\\")):
        raise ValueError(f"{sweep_path}: [sweep] name = {sweep.name!r}: must be a plain name (no '/', '\\', "
                         "'.' or '..'): it names the output directory runs/tune/<name>")
    out = Path(args.out) if args.out else Path("runs/tune") / (sweep.name or sweep_path.stem)
    # Before anything is flown or written: a name an output file goes to that is taken by a
    # directory (or a pipe, a device, a link to one) would stop the run after its flights.
    check_output_dir(str(out) if args.out is None else args.out, OUTPUT_FILES, in_place=True)
    hist_path = out / HISTORY
    sweep_text = sweep_path.read_text(encoding="utf-8")
    base_text = sweep.base_toml  # "" for the embedded defaults
    history, baseline = [], None
    if args.resume:
        state = [f for f in (hist_path, out / "baseline.json") if f.is_file()]
        # What the recorded flights were flown with: the sweep and its base file, byte for byte.
        for saved, text, what, kind in (
                (out / "sweep.toml", sweep_text, f"the sweep {sweep_path}", "sweep"),
                (out / "sweep_base.toml", base_text,
                 f"its base {sweep.base_path}" if sweep.base_path else "the embedded defaults", "base")):
            if saved.is_file():
                if saved.read_bytes() != text.encode("utf-8"):
                    raise ValueError(f"--resume: {saved} differs from {what}: the {kind} changed since the "
                                     "recorded flights (use another --out)")
            elif state:
                raise ValueError(f"--resume: {saved} is missing, so {state[0]} cannot be checked against {what} "
                                 "(use another --out)")
        if not state:
            print(f"--resume: nothing recorded in {out}/ yet; starting the sweep from its first evaluation")
        if hist_path.is_file():
            history = read_history(sweep, hist_path)
        if (out / "baseline.json").is_file():
            bpath = out / "baseline.json"
            try:
                doc = json.loads(bpath.read_text(encoding="utf-8"))
                if not isinstance(doc, dict):
                    raise TypeError(f"a JSON {type(doc).__name__}, not an object with \"cost_model\" and \"flights\"")
                baseline = doc["flights"]
                if not isinstance(baseline, list):
                    raise TypeError("'flights' is not a list")
            except (ValueError, KeyError, TypeError) as e:
                raise ValueError(f"--resume: {bpath}: not a baseline written by tune ({type(e).__name__}: {e}); "
                                 "the recorded evaluations cannot be checked against it (use another --out)")
            why = _baseline_flights_rule(baseline)
            if why:
                raise ValueError(f"--resume: {bpath}: not a baseline written by tune ({why}); the recorded "
                                 "evaluations cannot be checked against it (use another --out)")
            # The recorded costs were computed by the cost model of their time: flights alone do
            # not show a change of the failure cost or of how the means are taken.
            if doc.get("cost_model") != COST_MODEL:
                raise ValueError(f"--resume: {bpath}: the recorded evaluations were costed by cost model "
                                 f"{doc.get('cost_model', 'before versions were recorded')}, this tune uses "
                                 f"{COST_MODEL} (docs/tuning.md); their costs cannot be mixed (use another --out)")
        elif history:
            raise ValueError(f"--resume: {out / 'baseline.json'} is missing, so the {len(history)} evaluation(s) "
                             f"recorded in {hist_path} cannot be checked against the baseline the code flies now "
                             "(use another --out)")
    elif hist_path.exists():
        raise ValueError(f"--out = {str(out)!r}: {HISTORY} exists; pass --resume to continue it or choose another --out")

    tuner = Tuner(sweep, threads)
    if args.dask:
        from .dask_eval import DaskRunner
        runner = DaskRunner(args.dask, sweep)
        tuner.set_runner(runner)
    created = []  # directories this run made, outermost first
    written = []  # files this run wrote before its first evaluation was recorded
    records = []
    try:
        created = make_output_dir(out)  # removes what it made if it fails
        for name, text in (("sweep.toml", sweep_text), ("sweep_base.toml", base_text)):
            if not (out / name).is_file():
                written.append(out / name)
            write_file_atomic(str(out / name), text)
        names = [p["name"] for p in sweep.params]
        where = f"dask {args.dask}" if args.dask else f"{threads} thread(s)"
        print(f"tuning {', '.join(names)} with {sweep.algorithm}: {len(sweep.scenarios)} scenario(s) x "
              f"{len(sweep.tuning_seeds)} seed(s) per evaluation on {where}; output in {out}/")
        for note in sweep.notes:
            print(f"note: {note}")
        t0 = time.time()
        # A resume flies the baseline again and requires the recorded one bit for bit: the replayed
        # evaluations follow their recorded flights whatever the code flies now, so a rebuilt model or
        # changed defaults would otherwise mix two models' flights under one normalisation.
        flights = tuner.baseline()
        if baseline is not None:
            _check_recorded_baseline(sweep, baseline, flights, out / "baseline.json")
        if baseline is None:
            written.append(out / "baseline.json")
            write_file_atomic(str(out / "baseline.json"), json.dumps({"cost_model": COST_MODEL, "flights": flights}))
        records = sorted(history, key=lambda r: (r["start"], r["eval"]))
        if history:
            print(f"resuming: {len(history)} evaluation(s) recorded in {hist_path}")
        progress = Progress(sweep.maxeval * sweep.starts)
        progress.n = len(history)
        for r in history:
            progress.consider(r)

        def on_eval(r):
            records.append(r)
            # In (start, eval) order, as an uninterrupted run writes it (a resume re-flies a deleted row).
            records.sort(key=lambda q: (q["start"], q["eval"]))
            write_file_atomic(str(hist_path), history_text(sweep, records))
            progress.update(r)

        # A recorded row the run refuses (numbers its flights do not give, a point that differs, a
        # duplicate, a start or evaluation the sweep does not make) is named by its file and line
        # ("where", from read_history).
        result = tuner.run(history, on_eval)
        progress.done()
        best_x = result["best_x"]
        # The tuning result first: a held-out comparison that fails loses nothing of it.
        write_file_atomic(str(out / "best.toml"),
                          sweep.tuned_toml(best_x, best_header(sweep_path, sweep, result, best_x)))
        held = tuner.held_out(best_x)
        write_file_atomic(str(out / "best.toml"),
                          sweep.tuned_toml(best_x, best_header(sweep_path, sweep, result, best_x, held)))
        write_file_atomic(str(out / "heldout.json"), json.dumps(_finite_or_none(
            {"best_x": dict(zip(names, best_x)), "result": result, "heldout": held,
             "metrics": list(METRIC_NAMES), "scenarios": [s["name"] for s in sweep.scenarios],
             "notes": list(sweep.notes) + list(held["notes"]),
             "means": "success, progress: over every flight; the others: over the successful flights only "
                      "(null where none succeeded)"}), indent=2, allow_nan=False))
        write_file_atomic(str(out / "report.md"), report_text(sweep, result, held, best_x))
        _plot_convergence(sorted(records, key=lambda r: (r["start"], r["eval"])), out / "convergence.png")
    except BaseException:
        # A run that fails or is stopped (Ctrl-C, SIGTERM) before recording an evaluation leaves
        # nothing of its own: there is nothing to resume (a run stopped later keeps what a resume
        # needs; a resumed run's state is not touched).
        if not records:
            for f in written:
                f.unlink(missing_ok=True)
            remove_created_dirs(created)  # innermost first, each only if it is empty
        raise
    finally:
        if runner is not None:
            runner.close()
    where = _best_where(result).replace(" " + NO_FEASIBLE, "")
    print(f"best ({where}){'' if result['best_feasible'] else ' ' + NO_FEASIBLE}: "
          + ", ".join(f"{n} = {x:.6g}" for n, x in zip(names, best_x)))
    print(f"cost on the tuning seeds {result['best_cost']:.4f} (baseline 1); held-out seeds: "
          f"tuned {held['tuned_cost']:.4f} vs baseline {held['baseline_cost']:.4f}; "
          f"{time.time() - t0:.1f} s")
    for note in held["notes"]:
        print(f"note: {note}")
    print(f"history, best.toml, report.md and convergence.png in {out}/")
    return 0


def add_parser(sub):
    """Registers `tune` on the CLI's subparsers."""
    from .cli import Once
    t = sub.add_parser("tune", help="tune controller gains / weight schedules with NLopt over a sweep file")
    t.add_argument("sweep", metavar="SWEEP.toml", help="sweep file (see docs/tuning.md, experiments/sweeps/)")
    t.add_argument("--out", action=Once, help="output directory (default runs/tune/<sweep name>)")
    t.add_argument("--resume", action="store_true", help="continue from --out's history.csv (only the baseline is re-flown, as a check)")
    t.add_argument("--threads", action=Once, default="1", help="flights of one evaluation in parallel (C++ thread pool)")
    t.add_argument("--dask", action=Once, metavar="ADDR", help="run the flights on Dask: local:N or tcp://HOST:PORT")
    t.set_defaults(func=cmd_tune)


__all__ = ["add_parser", "cmd_tune", "read_history", "history_columns"]

// The tuner: a sweep file (parameter space, scenarios, seeds, algorithm) ->
// NLopt minimising the objective of objective.h on the unit cube of the
// space. Every evaluation is reported to the caller (history); a run given
// the history of an interrupted run replays those evaluations without flying
// them, so it ends exactly where an uninterrupted run ends.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tiltsitter/optim/objective.h"
#include "tiltsitter/optim/space.h"
#include "tiltsitter/optim/thread_pool.h"

namespace tiltsitter::optim {

// Algorithms accepted by name (NLopt's names), and which take constraints.
std::vector<std::string> TunerAlgorithms();
bool AlgorithmTakesConstraints(const std::string& name);

struct SweepSpec {
  std::string origin;               // file name used in messages
  std::string name;                 // sweep name
  std::string description;
  std::string base_path;            // base parameter file ("" = embedded defaults)
  std::string base_toml;            // its text
  SimConfig base;                   // defaults overridden by the base file
  ParameterSpace space;
  std::vector<ScenarioSpec> scenarios;
  std::vector<ConstraintSpec> constraints;
  std::vector<std::uint64_t> tuning_seeds;   // common random numbers of every evaluation
  std::vector<std::uint64_t> heldout_seeds;  // final comparison only (disjoint)
  std::string algorithm = "LN_BOBYQA";
  std::string local_algorithm;      // G_MLSL_LDS only (default LN_BOBYQA)
  int maxeval = 100;                // evaluations per start (> 0)
  double maxtime = 0.0;             // s per start (0: no limit; a time limit makes runs irreproducible)
  int local_maxeval = 0;            // G_MLSL_LDS: evaluations per local search (0: no limit)
  int starts = 1;                   // multi-start count (start 0 at the initial point; 1 for GN_DIRECT_L)
  std::uint64_t start_seed = 0;     // other start points and NLopt's RNG
  double xtol_rel = 1e-4;           // on the unit cube
  double ftol_rel = 0.0;
  int population = 0;               // GN_CRS2_LM / GN_ISRES / G_MLSL_LDS (0: NLopt's default)
  double failure_penalty = 10.0;    // P of objective.h (> 1)
  std::vector<std::string> notes;   // what a reader of the results should know (e.g. a base [wind] no scenario flies)
};

// Parses and validates a sweep. `origin` names the file in messages and
// locates the base file. Throws ConfigError listing every problem (key, value,
// rule) before anything flies.
SweepSpec LoadSweep(const std::string& text, const std::string& origin);
SweepSpec LoadSweepFile(const std::string& path);

// One evaluation as recorded in the history.
struct EvalRecord {
  int start = 0;                 // multi-start index
  int eval = 0;                  // evaluation index within the start
  std::vector<double> x;         // file units (space order)
  Evaluation result;
  bool feasible = true;          // every constraint <= 0
  double wall_time = 0.0;        // s
  bool replayed = false;         // taken from the history, not flown
  std::string where;             // where a recorded one was read (file:line) for its errors; "" when new
};

struct TuneResult {
  std::vector<double> best_x;    // file units
  double best_cost = 0.0;
  bool best_feasible = true;
  int best_start = 0, best_eval = 0;  // -1, -1: the baseline
  // No evaluation beat the baseline (cost 1 on the tuning seeds, a candidate
  // like any evaluation, which wins ties): best_x is the base values.
  bool best_is_baseline = false;
  bool baseline_feasible = true;  // the baseline meets every constraint
  int evaluations = 0;           // recorded + new
  std::vector<std::string> stop_reasons;  // per start (NLopt result)
};

inline constexpr int kMaxTunerThreads = 1024;

class Tuner {
 public:
  // `threads`: flights of one evaluation in parallel, in [1, kMaxTunerThreads] (else
  // std::invalid_argument).
  Tuner(SweepSpec spec, int threads);

  const SweepSpec& spec() const { return spec_; }
  const Objective& objective() const { return objective_; }
  // Replaces the thread-pool runner (e.g. by one that ships jobs to a cluster).
  void SetRunner(FlightRunner runner) { runner_ = std::move(runner); }
  const FlightRunner& runner() const { return runner_; }
  // Runs jobs on the built-in thread pool.
  std::vector<Metrics> RunLocal(const std::vector<FlightJob>& jobs);

  // Baseline flights (base config, tuning seeds) -> SetBaseline; returns them (a resume
  // compares them with its recorded ones).
  std::vector<Metrics> Baseline();
  // The baseline's evaluation (cost 1; its metric means and constraint values). Needs Baseline().
  const Evaluation& baseline_evaluation() const { return baseline_eval_; }
  // Cost of x (file units) on the tuning seeds.
  Evaluation Evaluate(const std::vector<double>& x);
  // First point of start s (file units): start 0 the initial point, the
  // others deterministic pseudo-random points of the cube from start_seed.
  std::vector<double> StartPoint(int s) const;

  // Minimises from every start. `history`: records of an earlier run of the
  // same sweep (any order); they are replayed, and a mismatch (the sweep
  // changed) throws ConfigError. Before anything flies every record is
  // checked: its start and evaluation must be ones the sweep makes, and its
  // cost, metric means, constraint values, failures and feasibility must be
  // what its recorded flights give (Objective::Reduce, bit for bit); after a
  // start, a record of it that the run did not reach is refused. Errors
  // begin with the record's `where`. `on_eval` is called for each new evaluation
  // in order, before the optimiser continues. Needs Baseline() first.
  TuneResult Run(const std::vector<EvalRecord>& history, const std::function<void(const EvalRecord&)>& on_eval);

  // Held-out comparison: flights of the baseline and of x on the held-out seeds.
  // A scenario whose held-out baseline flights all fail has nothing of its own
  // to normalise by: its metrics are normalised by the tuning baseline's means
  // instead, and `notes` says so (the costs stay comparable: the baseline's
  // is 1 all the same). Without Baseline() first there is no fallback: such a
  // scenario throws ConfigError naming the held-out seeds.
  struct Comparison {
    std::vector<Metrics> baseline_means, tuned_means;  // per scenario (Evaluation::scenario_means)
    std::vector<int> baseline_successes, tuned_successes;  // per scenario: successful flights
    double baseline_cost = 1.0, tuned_cost = 0.0;      // normalised by the held-out baseline
    int baseline_failures = 0, tuned_failures = 0;
    std::vector<int> normalised_by_tuning_baseline;    // scenario indices
    std::vector<std::string> notes;
  };
  Comparison HeldOut(const std::vector<double>& x);

 private:
  // Throws ConfigError unless r's numbers are what its flights give; sets r.result to them.
  void CheckRecorded(EvalRecord& r) const;
  SweepSpec spec_;
  Objective objective_;
  std::unique_ptr<ThreadPool> pool_;
  FlightRunner runner_;
  Evaluation baseline_eval_;
};

}  // namespace tiltsitter::optim

namespace tiltsitter::optim {

// A parameter file with the sweep's base file and the tuned values of x
// (file units), loadable by `tiltsitter fly --params` and the exporter;
// `header` is written as comment lines at the top.
std::string TunedToml(const SweepSpec& spec, const std::vector<double>& x, const std::string& header);

}  // namespace tiltsitter::optim

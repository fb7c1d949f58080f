// The millsim command line: run, resume, check and describe cases; sweep a case over values of
// some keys; compare runs.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "app/compare_run.hpp"
#include "app/dem_run.hpp"
#include "app/sweep_run.hpp"
#include "core/case.hpp"

int main(int argc, char** argv) {
  // The heap (docs/performance.md, "Memory and the heap"): one malloc arena for all threads
  // (they allocate only while setting up; a second arena held about 1 MB of the seed case's
  // 27 MB), and the particle and list arrays in the heap, not each in its own mapping. glibc
  // maps blocks above 128 kB apart, page-aligned: the twenty arrays the kick streams then
  // started at the same offset within a page, and the kick ran five times slower (4 kB
  // aliasing of its loads and stores); in the heap they lie end to end, staggered.
  // (With the threshold set, glibc's trim threshold stays at 128 kB: the fluid models raise it,
  // keep_freed_heap_with_fluid in app/run_support.hpp.)
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);  // glibc's largest
  CLI::App app{
      "millsim: simulator of tumbling (ball) mills - the DEM charge, the VOF slurry and their "
      "coupling"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "millsim 0.1.0");

  millsim::RunOptions run;
  double stop_at = -1.0;
  auto* run_cmd = app.add_subcommand("run", "run a case");
  run_cmd->add_option("case", run.case_path, "case file (TOML)")->required();
  run_cmd->add_option("--out", run.out_dir, "output directory (refused if not empty)")->required();
  run_cmd->add_option("--set", run.overrides, "override a key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  run_cmd->add_option("--threads", run.threads, "OpenMP threads (default: all cores)");
  run_cmd->add_flag("--force", run.force, "replace earlier results in a non-empty --out");
  run_cmd->add_option("--stop-at", stop_at,
                      "write a checkpoint and stop at this simulated time (s), as on SIGTERM");
  run_cmd->add_flag("--quiet", run.quiet, "no progress lines");

  std::string resume_dir;
  int resume_threads = 0;
  bool resume_quiet = false;
  auto* resume_cmd = app.add_subcommand("resume", "continue a stopped run from its checkpoint");
  resume_cmd->add_option("dir", resume_dir, "output directory of the run")->required();
  resume_cmd->add_option("--threads", resume_threads, "OpenMP threads");
  resume_cmd->add_option("--stop-at", stop_at, "stop again at this simulated time (s)");
  resume_cmd->add_flag("--quiet", resume_quiet, "no progress lines");

  std::string check_path;
  std::vector<std::string> check_overrides;
  auto* check_cmd = app.add_subcommand("check", "validate a case without running it");
  check_cmd->add_option("case", check_path, "case file (TOML)")->required();
  check_cmd->add_option("--set", check_overrides, "override a key: key.path=value (repeatable)")
      ->allow_extra_args(false);

  auto* describe_cmd = app.add_subcommand("describe", "list every case key with unit and default");

  millsim::CompareOptions compare;
  auto* compare_cmd =
      app.add_subcommand("compare", "tables and figures 4-6 comparing runs (docs/compare.md)");
  compare_cmd->add_option("dirs", compare.run_dirs, "run output directories")->required();
  compare_cmd
      ->add_option("--reference", compare.references,
                   "NAME=FILE.csv in the format of a run's fields/transverse.csv or "
                   "profiles/tangential_velocity.csv (repeatable)")
      ->allow_extra_args(false);
  compare_cmd->add_option("--out", compare.out_dir, "output directory (refused if not empty)")
      ->required();
  compare_cmd->add_flag("--force", compare.force, "replace an earlier comparison in --out");
  compare_cmd->add_flag("--quiet", compare.quiet, "no lines about the files written");

  millsim::SweepOptions sweep;
  double sweep_stop_at = -1.0;
  auto* sweep_cmd = app.add_subcommand(
      "sweep", "run a case once per value (or combination of values) of some keys (README)");
  sweep_cmd->add_option("case", sweep.case_path, "case file (TOML)")->required();
  sweep_cmd
      ->add_option("--vary", sweep.varies,
                   "key.path=V1,V2,... : one member per value (repeatable: every combination)")
      ->required()
      ->allow_extra_args(false);
  sweep_cmd->add_option("--set", sweep.overrides, "override a key of every member: key.path=value")
      ->allow_extra_args(false);
  sweep_cmd
      ->add_option("--out", sweep.out_dir,
                   "output directory: one folder per member, sweep.csv, plots/ (the same command "
                   "again continues the sweep)")
      ->required();
  sweep_cmd->add_option("--threads", sweep.threads,
                        "OpenMP threads per member (default: the cores / --jobs)");
  sweep_cmd->add_option("--jobs", sweep.jobs, "members run at once (default 1)");
  sweep_cmd->add_option("--stop-at", sweep_stop_at,
                        "stop each member at this simulated time (s) with a checkpoint");
  sweep_cmd->add_flag("--quiet", sweep.quiet, "no lines about the members");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const std::optional<double> stop = stop_at >= 0.0 ? std::optional<double>(stop_at) : std::nullopt;
  if (*run_cmd) {
    run.stop_at = stop;
    return millsim::run_case(run);
  }
  if (*resume_cmd) return millsim::resume_case(resume_dir, resume_threads, stop, resume_quiet);
  if (*check_cmd) return millsim::check_case(check_path, check_overrides);
  if (*compare_cmd) return millsim::compare_runs(compare);
  if (*sweep_cmd) {
    if (sweep_stop_at >= 0.0) sweep.stop_at = sweep_stop_at;
    return millsim::run_sweep(sweep);
  }
  if (*describe_cmd) {
    std::cout << millsim::case_schema().describe();
    return 0;
  }
  return 2;
}

// Running a case from the command line: set-up from the case file, the DEM and coupled models'
// step and schedule (settling, averaging window, samples, VTK frames, checkpoints) in the time
// loop that all models share (time_loop.hpp), and the result files. Exit codes: 0 done, 1 failed
// run, 2 bad input, 130/143 stopped by a signal (a checkpoint was written; `millsim resume DIR`
// goes on).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "dem/particles.hpp"
#include "geometry/liner.hpp"

namespace millsim {

struct RunOptions {
  std::string case_path;
  std::string out_dir;
  std::vector<std::string> overrides;
  int threads = 0;  // 0 = OpenMP default
  bool force = false;
  std::optional<double> stop_at;  // simulated time: checkpoint and stop there (as on SIGTERM)
  bool quiet = false;
};

int run_case(const RunOptions& options);
int resume_case(const std::string& out_dir, int threads, std::optional<double> stop_at, bool quiet);
int check_case(const std::string& case_path, const std::vector<std::string>& overrides);

// Everything a run checks before it writes anything: the case file with its overrides and, for
// the models with particles, the insertion of the charge (random sequential addition can fail
// below the case's 0.35 guard, e.g. in a fill region a few diameters thick). Throws ConfigError
// with the one-line message `check` prints. The inserted charge is kept in `charge` if given.
// The [[mill.liner]] meshes are read and checked too (load_liners), and kept in `liners`.
Case validate_case(const std::string& case_path, const std::vector<std::string>& overrides,
                   Particles* charge = nullptr, std::vector<Liner>* liners = nullptr);

}  // namespace millsim

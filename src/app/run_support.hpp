// Pieces shared by the model drivers (dem_run.cpp, fluid_run.cpp, time_loop.cpp): stop signals,
// hashes for checkpoints and digests, durations for the progress line, the output folder's
// entries, the mill's turning schedule.
#pragma once

#include <malloc.h>

#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/binary_io.hpp"
#include "core/case.hpp"
#include "geometry/turning_schedule.hpp"

namespace millsim {

inline volatile std::sig_atomic_t stop_signal = 0;
inline void on_signal(int signal) {
  stop_signal = signal;
}

// FNV-1a over bytes, continuing from `h` (the offset basis to start).
inline std::uint64_t fnv1a(const void* data, std::size_t bytes,
                           std::uint64_t h = 1469598103934665603ull) {
  const auto* c = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 1099511628211ull;
  return h;
}
inline std::uint64_t fnv1a(const std::string& text) {
  return fnv1a(text.data(), text.size());
}

// The hash a checkpoint carries of the case it belongs to: the resolved case (DIR/case.toml)
// and, continued over their bytes, the files of its [[mill.liner]] tables, so that a changed
// STL refuses to resume. Without liners it is fnv1a(resolved_toml), as before liners existed.
inline std::uint64_t case_hash(const Case& c) {
  std::uint64_t h = fnv1a(c.resolved_toml);
  for (const LinerSpec& liner : c.mill.liners) {
    std::ifstream in(liner.file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) throw std::runtime_error(liner.file + ": cannot read the liner");
    h = fnv1a(bytes.data(), bytes.size(), h);
  }
  return h;
}

inline std::string hex_digest(std::uint64_t h) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

inline std::string duration_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  return buf;
}

// The mill is at rest until time.settle, then turns at mill.speed: the DEM's, the fluid's and
// the coupled fluid's mill alike. The coupled models with the fluid in the mill frame start
// the mill at the first fluid step's start from time.settle, so that the fluid's frame turns
// exactly with the DEM's walls (docs/coupling.md section 9); the start is then a whole number
// of DEM steps, the same double as the DEM's time there.
inline TurningSchedule turning_schedule(const Case& c) {
  double start = c.time.settle;
  if (model_is_coupled(c.model) && c.fluid.frame == "mill" && c.time.dem_step > 0.0) {
    const double interval = c.time.coupling_interval * c.time.dem_step;
    const auto intervals = static_cast<std::uint64_t>(std::ceil(start / interval - 1e-9));
    start = static_cast<double>(intervals * static_cast<std::uint64_t>(c.time.coupling_interval)) *
            c.time.dem_step;
  }
  return {start, c.mill.angular_velocity};
}

inline nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// Everything millsim writes in an output folder (removed by --force, nothing else is).
inline constexpr const char* result_entries[] = {"summary.json", "case.toml",  "fields",
                                                 "profiles",     "spectra",    "vtk",
                                                 "plots",        "checkpoint", "wear"};

// VTK frames written so far: (simulated time, file name), for the .pvd series.
using FrameList = std::vector<std::pair<double, std::string>>;

inline void write_frames(std::ostream& out, const FrameList& frames) {
  write_value<std::uint64_t>(out, frames.size());
  for (const auto& [t, name] : frames) {
    write_value(out, t);
    write_value<std::uint64_t>(out, name.size());
    out.write(name.data(), static_cast<std::streamsize>(name.size()));
  }
}

inline void read_frames(std::istream& in, FrameList& frames) {
  const auto n = read_value<std::uint64_t>(in);
  frames.clear();
  for (std::uint64_t k = 0; k < n; ++k) {
    const double t = read_value<double>(in);
    const auto len = read_value<std::uint64_t>(in);
    std::string name(len, '\0');
    in.read(name.data(), static_cast<std::streamsize>(len));
    frames.emplace_back(t, name);
  }
}

// With a fluid, freed blocks stay in the heap: glibc's trim threshold (128 kB while the mmap
// threshold is set, app/main.cpp) gave the pages of each free at the heap's top back, to be
// faulted in again by the next fluid step's work arrays (1,200-1,400 page faults per fluid step
// of the seed two-way case). The pure DEM keeps it: the held blocks raised its one-thread peak
// on the seed case from 0.49 to 0.51 kB per ball, above the 0.5 of issue 12.
inline void keep_freed_heap_with_fluid(const Case& c) {
  if (model_has_fluid(c.model)) mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

// PNG figures of a finished run by tools/plot_run.py (Debian's /usr/bin/python3); a missing
// script or interpreter, or a failed plot, is a warning, never a failed run.
inline void make_plots(const std::filesystem::path& dir, bool quiet) {
  const std::filesystem::path script =
      std::filesystem::path(MILLSIM_SOURCE_DIR) / "tools" / "plot_run.py";
  if (!std::filesystem::exists(script) || !std::filesystem::exists("/usr/bin/python3")) {
    std::cerr << "millsim: warning: no plots (" << script.string()
              << " or /usr/bin/python3 missing)\n";
    return;
  }
  const std::string command = "/usr/bin/python3 '" + script.string() + "' '" + dir.string() + "'" +
                              (quiet ? " > /dev/null" : "");
  if (std::system(command.c_str()) != 0)
    std::cerr << "millsim: warning: plotting failed (" << command << ")\n";
}

}  // namespace millsim

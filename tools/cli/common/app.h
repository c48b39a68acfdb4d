// Shared command-line plumbing for higs_infer, higs_train and the benchmarks:
// common flags, config resolution, thread count, logging, and turning
// exceptions into one clear line and a non-zero exit code.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "core/base/config.h"

namespace higs::cli {

// Number checks for options with a plain message ("must be a number > 0,
// got '0'"), where CLI11's own quote a range up to the largest double.
extern const CLI::Validator kPositive;
extern const CLI::Validator kNonNegative;

struct CommonOptions {
  int threads = 0;  // 0 = all cores
  double memory_budget_gb = 0;  // 0 = HIGS_MEMORY_BUDGET_GB, else 75 % of RAM (core/base/memory_budget.h)
  std::string config_file;
  std::vector<std::string> overrides;  // --set key.path=value
  bool quiet = false;
  bool verbose = false;
};

// Adds --threads, --config, --set, --quiet, --verbose and --version to `app`.
void add_common_options(CLI::App& app, CommonOptions& opts);

// Logger on stderr; level info, else SPDLOG_LEVEL, else the flags (quiet =
// warnings only and no progress bars, verbose = debug).
void configure_logging(bool quiet, bool verbose);

// Applies allocator, thread count and logging. Call once after parsing.
void apply_runtime(const CommonOptions& opts);

// Loads --config (or an empty document), applies every --set and rejects
// top-level sections outside `known_sections`.
Json resolve_config(const CommonOptions& opts, const std::set<std::string>& known_sections);

// State shared by the subcommands of one executable. A subcommand's parse
// callback stores its work in `action`; run_app runs it after apply_runtime.
struct AppState {
  CommonOptions opts;
  std::function<void()> action;
};

// Creates the top-level app with the common options.
void init_app(CLI::App& app, AppState& state);

// Parses argv, applies the runtime settings and runs the chosen action;
// prints any error as one line and returns the exit code.
int run_app(CLI::App& app, AppState& state, int argc, char** argv);

// Runs body() and turns an exception into one line "NAME: error: ..." on
// stderr and exit code 1 (the executables' and benchmarks' error handling).
int run_guarded(const std::string& name, const std::function<int()>& body);

std::string version_string();

}  // namespace higs::cli

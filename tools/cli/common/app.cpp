#include "cli/common/app.h"

#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <torch/version.h>

#include <c10/util/Exception.h>

#include <cmath>
#include <cstdlib>
#include <thread>

#include "core/base/error.h"
#include "core/base/memory_budget.h"
#include "core/base/progress.h"
#include "core/base/runtime.h"
#include "core/base/version.h"

namespace higs::cli {

namespace {

CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& in) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(in.c_str(), &end);
        const bool number = end != in.c_str() && *end == '\0' && std::isfinite(v);
        if (number && (allow_zero ? v >= 0 : v > 0)) return "";
        return std::string("must be a number ") + (allow_zero ? ">= 0" : "> 0") + ", got '" + in + "'";
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}

}  // namespace

const CLI::Validator kPositive = number_check(false);
const CLI::Validator kNonNegative = number_check(true);

std::string version_string() {
  return std::string("higs ") + higs::version() + " (" + higs::git_hash() + ", libtorch " +
         TORCH_VERSION + ")";
}

void add_common_options(CLI::App& app, CommonOptions& opts) {
  app.set_version_flag("--version", version_string());
  app.add_option("--threads", opts.threads, "Torch intra-op threads (default: all cores)")
      ->check(kNonNegative);
  app.add_option("--config", opts.config_file, "JSON config file (defaults: configs/)")
      ->check(CLI::ExistingFile);
  app.add_option("--memory-budget", opts.memory_budget_gb,
                 "Refuse work estimated to need more memory than this, in GB (default: "
                 "HIGS_MEMORY_BUDGET_GB, else 75 % of RAM)")
      ->check(kNonNegative);
  app.add_option("--set", opts.overrides, "Override a config value: key.path=value (repeatable)");
  auto* quiet = app.add_flag("--quiet", opts.quiet, "Only warnings and errors; no progress bars");
  app.add_flag("--verbose", opts.verbose, "Debug messages too (SPDLOG_LEVEL also sets the level)")
      ->excludes(quiet);
}

void configure_logging(bool quiet, bool verbose) {
  // Logs and progress go to stderr, results (tables, JSON, help) to stdout,
  // so `higs_infer ... > result.txt` keeps only the results.
  static const auto logger = spdlog::stderr_color_mt("higs");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::info);
  spdlog::cfg::load_env_levels();  // SPDLOG_LEVEL=debug|info|warn|... when set
  if (quiet) spdlog::set_level(spdlog::level::warn);  // flags win over the variable
  if (verbose) spdlog::set_level(spdlog::level::debug);
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  set_progress_enabled(!quiet);
}

void apply_runtime(const CommonOptions& opts) {
  configure_allocator();
  const int threads = configure_threads(opts.threads);
  if (opts.memory_budget_gb > 0) set_memory_budget_bytes(int64_t(opts.memory_budget_gb * 1024.0 * 1024.0 * 1024.0));
  configure_logging(opts.quiet, opts.verbose);
  spdlog::debug("runtime: {} threads, {} allocator", threads, allocator_name());
}

Json resolve_config(const CommonOptions& opts, const std::set<std::string>& known_sections) {
  Json doc = opts.config_file.empty() ? Json::object() : load_json_file(opts.config_file);
  for (const auto& o : opts.overrides) apply_override(doc, o);
  check_sections(doc, known_sections);
  return doc;
}

void init_app(CLI::App& app, AppState& state) {
  add_common_options(app, state.opts);
  app.fallthrough();  // common options may also follow the subcommand
}

namespace {

// The error contract: one line "NAME: error: ..." on stderr (messages that
// span lines, such as LibTorch's, are joined with "; ").
void print_error_line(const std::string& name, const std::string& message) {
  std::string line;
  bool gap = false;
  for (char c : message) {
    if (c == '\n' || c == '\r') {
      gap = !line.empty();
      continue;
    }
    if (gap) line += "; ";
    gap = false;
    line += c;
  }
  while (!line.empty() && (line.back() == ' ' || line.back() == ';')) line.pop_back();
  std::fprintf(stderr, "%s: error: %s\n", name.c_str(), line.c_str());
}

}  // namespace

int run_guarded(const std::string& name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const c10::Error& e) {
    print_error_line(name, e.what_without_backtrace());
  } catch (const std::bad_alloc&) {
    print_error_line(name, "out of memory (the allocator refused a request); reduce the sizes or the frame "
                           "count, or lower --memory-budget so that such work is refused before it starts");
  } catch (const std::exception& e) {
    print_error_line(name, e.what());
  }
  return 1;
}

int run_app(CLI::App& app, AppState& state, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --help-all, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Argument errors follow the same contract as every other failure.
    print_error_line(app.get_name(), std::string(e.what()) + " (see " + app.get_name() + " --help)");
    return 1;
  }
  return run_guarded(app.get_name(), [&] {
    apply_runtime(state.opts);
    if (!state.action) {
      std::printf("%s", app.help().c_str());
      return app.get_subcommands({}).empty() ? 0 : 2;
    }
    state.action();
    return 0;
  });
}

}  // namespace higs::cli

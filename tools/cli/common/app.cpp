#include "cli/common/app.h"

#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <torch/version.h>

#include <c10/util/Exception.h>

#include <thread>

#include "core/base/error.h"
#include "core/base/progress.h"
#include "core/base/runtime.h"
#include "core/base/version.h"

namespace higs::cli {

std::string version_string() {
  return std::string("higs ") + higs::version() + " (" + higs::git_hash() + ", libtorch " +
         TORCH_VERSION + ")";
}

void add_common_options(CLI::App& app, CommonOptions& opts) {
  app.set_version_flag("--version", version_string());
  app.add_option("--threads", opts.threads, "Torch intra-op threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--config", opts.config_file, "JSON config file (defaults: configs/)")
      ->check(CLI::ExistingFile);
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
  configure_threads(opts.threads);
  configure_logging(opts.quiet, opts.verbose);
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

int run_guarded(const std::string& name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const c10::Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what_without_backtrace());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
  }
  return 1;
}

int run_app(CLI::App& app, AppState& state, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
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

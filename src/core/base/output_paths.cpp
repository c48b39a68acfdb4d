#include "core/base/output_paths.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/base/error.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

// A zombie (killed, not yet reaped by its parent) counts as gone: it will
// never finish writing.
bool process_alive(long pid) {
  if (pid <= 0) return false;
  if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;  // no /proc: trust kill()
  const auto close = line.rfind(')');        // "pid (comm) S ..."
  return close == std::string::npos || close + 2 >= line.size() ||
         (line[close + 2] != 'Z' && line[close + 2] != 'X');
}

// The pid in "<prefix><pid>[-...]" or -1 when `name` does not have that form.
long pid_after(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  const char* s = name.c_str() + prefix.size();
  char* end = nullptr;
  const long pid = std::strtol(s, &end, 10);
  if (end == s || (*end != '\0' && *end != '-')) return -1;
  return pid;
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

fs::path normalised(const std::string& p) {
  std::error_code ec;
  fs::path n = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::path(p).lexically_normal() : n;
}

bool replaceable_folder(const fs::path& p) {
  std::error_code ec;
  if (fs::is_empty(p, ec)) return true;
  return fs::exists(p / kOutputMarker, ec) || fs::exists(p / "config.json", ec);
}

// Swaps two paths atomically (Linux renameat2 RENAME_EXCHANGE); false when
// the file system does not support it.
bool exchange_paths(const fs::path& a, const fs::path& b) {
#ifdef RENAME_EXCHANGE
  return ::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0;
#else
  (void)a;
  (void)b;
  return false;
#endif
}

}  // namespace

void require_output_not_input(const std::string& out_flag, const std::string& out,
                              const std::vector<std::pair<std::string, std::string>>& inputs) {
  if (out.empty()) return;
  for (const auto& [flag, in] : inputs) {
    if (in.empty()) continue;
    std::error_code ec;
    const bool same = (fs::exists(out, ec) && fs::exists(in, ec)) ? fs::equivalent(out, in, ec)
                                                                   : normalised(out) == normalised(in);
    if (same) {
      throw Error(out_flag + " '" + out + "' is the input " + flag + "; write the output to another path");
    }
  }
}

void require_writable_file(const std::string& flag, const std::string& path) {
  if (path.empty()) throw Error(flag + " is empty");
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw Error(flag + " '" + path + "' is a folder; give a file name");
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw Error(flag + " '" + path + "': cannot create folder '" + parent.string() + "': " + ec.message());
  remove_stale_temporaries(path);
  const fs::path probe = parent / ("." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-probe");
  {
    std::ofstream f(probe, std::ios::binary | std::ios::trunc);
    if (!f) throw Error(flag + " '" + path + "': folder '" + parent.string() + "' is not writable");
  }
  fs::remove(probe, ec);
}

void require_output_file(const std::string& flag, const std::string& path,
                         const std::vector<std::pair<std::string, std::string>>& inputs) {
  require_output_not_input(flag, path, inputs);
  require_writable_file(flag, path);
}

void remove_stale_temporaries(const std::string& path) {
  const fs::path p(path);
  const std::string name = p.filename().string();
  if (name.empty()) return;
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  fs::directory_iterator it(parent, ec), end;
  if (ec) return;
  const auto now = fs::file_time_type::clock::now();
  for (; it != end; it.increment(ec)) {
    if (ec) return;
    const std::string entry = it->path().filename().string();
    bool stale = false;
    for (const std::string& prefix : {name + ".tmp-", "." + name + ".partial-", "." + name + ".old-",
                                      "." + name + ".tmp-"}) {
      const long pid = pid_after(entry, prefix);
      if (pid > 0 && !process_alive(pid)) stale = true;
    }
    if (!stale && entry.size() > name.size() + 4 && entry.compare(0, name.size() + 4, name + ".tmp") == 0 &&
        all_digits(entry.substr(name.size() + 4))) {
      std::error_code tec;
      const auto t = fs::last_write_time(it->path(), tec);
      stale = !tec && now - t > std::chrono::hours(1);
    }
    if (stale) {
      std::error_code rec;
      fs::remove_all(it->path(), rec);
    }
  }
}

StagedFolder::StagedFolder(std::string flag, std::string target,
                           const std::vector<std::pair<std::string, std::string>>& inputs)
    : flag_(std::move(flag)) {
  if (target.empty()) throw Error(flag_ + " is empty");
  fs::path t = fs::path(target).lexically_normal();
  if (t.filename().empty()) t = t.parent_path();  // "out/" -> "out"
  target_ = t.string();
  const std::string inside = normalised(target_).string() + "/";
  for (const auto& [in_flag, in] : inputs) {
    if (in.empty()) continue;
    const std::string n = normalised(in).string() + "/";
    if (n.compare(0, inside.size(), inside) == 0) {
      throw Error(in_flag + " '" + in + "' lies inside " + flag_ + " '" + target_ +
                  "', which is replaced as a whole; write the outputs to another folder");
    }
  }
  std::error_code ec;
  if (fs::exists(t, ec)) {
    if (!fs::is_directory(t, ec)) throw Error(flag_ + " '" + target_ + "' exists and is not a folder");
    if (!replaceable_folder(t)) {
      throw Error(flag_ + " '" + target_ +
                  "' is a non-empty folder that no higs command wrote; choose a new or an empty folder");
    }
  }
  const fs::path parent = t.has_parent_path() ? t.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw Error(flag_ + " '" + target_ + "': cannot create folder '" + parent.string() + "': " + ec.message());
  remove_stale_temporaries(target_);
  staging_ = (parent / ("." + t.filename().string() + ".partial-" + std::to_string(::getpid()))).string();
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec) {
    throw Error(flag_ + " '" + target_ + "': folder '" + parent.string() + "' is not writable" +
                (ec ? ": " + ec.message() : std::string()));
  }
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::string StagedFolder::staged(const std::string& name) const { return (fs::path(staging_) / name).string(); }
std::string StagedFolder::final(const std::string& name) const { return (fs::path(target_) / name).string(); }

void StagedFolder::commit() {
  if (committed_) throw Error("StagedFolder::commit called twice for '" + target_ + "'");
  {
    std::ofstream marker(fs::path(staging_) / kOutputMarker, std::ios::trunc);
    marker << "written by higs; this folder may be replaced by the next run with the same output\n";
    if (!marker) throw Error(flag_ + " '" + target_ + "': cannot write into '" + staging_ + "'");
  }
  std::error_code ec;
  const fs::path t(target_);
  if (!fs::exists(t, ec)) {
    fs::rename(staging_, t, ec);
    if (ec) throw Error(flag_ + ": cannot move '" + staging_ + "' to '" + target_ + "': " + ec.message());
  } else if (exchange_paths(staging_, t)) {
    fs::remove_all(staging_, ec);  // now the old outputs
  } else {
    const fs::path old = t.parent_path() / ("." + t.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::remove_all(old, ec);
    fs::rename(t, old, ec);
    if (ec) throw Error(flag_ + ": cannot move the old '" + target_ + "' aside: " + ec.message());
    fs::rename(staging_, t, ec);
    if (ec) {
      std::error_code back;
      fs::rename(old, t, back);
      throw Error(flag_ + ": cannot move '" + staging_ + "' to '" + target_ + "': " + ec.message());
    }
    fs::remove_all(old, ec);
  }
  committed_ = true;
}

}  // namespace higs

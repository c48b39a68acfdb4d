// Progress bar for long work, on stderr. Quiet mode (set_progress_enabled(false))
// or a non-terminal stderr reduces it to a log line every 10%.
#pragma once
#include <chrono>
#include <cstdint>
#include <string>

namespace higs {

void set_progress_enabled(bool enabled);
bool progress_enabled();

class Progress {
 public:
  Progress(std::string label, int64_t total);
  ~Progress();
  void advance(int64_t n = 1);
  void finish();
  // Short text shown after the bar (e.g. the current loss); kept until replaced.
  void set_note(std::string note) { note_ = std::move(note); }

 private:
  void draw(bool force);
  std::string label_;
  std::string note_;
  int64_t total_;
  int64_t done_ = 0;
  int last_decile_ = -1;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace higs

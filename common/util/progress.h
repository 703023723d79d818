// ProgressBar: "label [#####.....] 120/200  3.4/s  ETA 0:23" on stderr.
// On a terminal it redraws one line (at most 10 times a second); otherwise it
// prints a line every 10 % so logs stay readable.
#pragma once

#include <chrono>
#include <string>

namespace prism {

class ProgressBar {
 public:
  ProgressBar(std::string label, long total, bool enabled = true);
  ~ProgressBar();  // finishes the line
  void Update(long done, const std::string& note = "");
  void Finish(const std::string& note = "");

 private:
  std::string label_;
  long total_;
  bool enabled_, tty_, finished_ = false;
  long last_decile_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace prism

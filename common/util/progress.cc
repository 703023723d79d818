#include "common/util/progress.h"

#include <unistd.h>

#include <cstdio>

namespace prism {

ProgressBar::ProgressBar(std::string label, long total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()), last_draw_(start_ - std::chrono::seconds(1)) {}

ProgressBar::~ProgressBar() {
  if (!finished_) Finish();
}

void ProgressBar::Update(long done, const std::string& note) {
  if (!enabled_ || total_ <= 0) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const long decile = done * 10 / total_;
  if (tty_) {
    if (done < total_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  } else if (decile == last_decile_ && done < total_) {
    return;
  }
  last_draw_ = now;
  last_decile_ = decile;
  const double rate = elapsed > 0 ? done / elapsed : 0;
  const long eta = rate > 0 ? static_cast<long>((total_ - done) / rate) : 0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(kWidth * done / total_);
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%s [%s] %ld/%ld  %.2f/s  ETA %ld:%02ld  %s%s", tty_ ? "\r" : "", label_.c_str(), bar.c_str(),
               done, total_, rate, eta / 60, eta % 60, note.c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

void ProgressBar::Finish(const std::string& note) {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s done in %.1f s %s\n", tty_ ? "\r\033[K" : "", label_.c_str(), elapsed, note.c_str());
}

}  // namespace prism

#include "shearlab/core/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace shearlab::core {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", s / 60, s % 60);
  return buf;
}

Progress::Progress(std::string label, double total, std::string unit, bool enabled)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() { finish(); }

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(double amount) {
  double cur = done_.load();
  while (!done_.compare_exchange_weak(cur, cur + amount)) {
  }
  maybe_print(false);
}

void Progress::set(double done) {
  done_.store(done);
  maybe_print(false);
}

void Progress::maybe_print(bool force) {
  if (!enabled_) return;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() && !force) return;
  if (!lock.owns_lock()) lock.lock();
  auto now = std::chrono::steady_clock::now();
  double since = std::chrono::duration<double>(now - last_print_).count();
  if (!force && since < (tty_ ? 0.25 : 5.0)) return;
  last_print_ = now;
  double t = elapsed_s();
  double d = done_.load();
  double rate = t > 0 ? d / t : 0.0;
  char buf[256];
  if (total_ > 0) {
    double eta = rate > 0 ? (total_ - d) / rate : NAN;
    std::snprintf(buf, sizeof buf, "[%s] %.6g/%.6g %s  %.3g %s/s  elapsed %s  ETA %s", label_.c_str(), d,
                  total_, unit_.c_str(), rate, unit_.c_str(), format_duration(t).c_str(),
                  format_duration(eta).c_str());
  } else {
    std::snprintf(buf, sizeof buf, "[%s] %.6g %s  %.3g %s/s  elapsed %s", label_.c_str(), d, unit_.c_str(),
                  rate, unit_.c_str(), format_duration(t).c_str());
  }
  if (tty_)
    std::fprintf(stderr, "\r%s\033[K", buf);
  else
    std::fprintf(stderr, "%s\n", buf);
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  maybe_print(true);
  if (tty_) std::fprintf(stderr, "\n");
}

}  // namespace shearlab::core

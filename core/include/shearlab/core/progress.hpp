// Progress on stderr for long work: done/total, rate and ETA.
//
// On a terminal the line is redrawn in place at most 4 times a second; into a
// file or pipe one line is printed every 5 s, so batch logs stay readable.
// advance() is thread-safe (called from OpenMP workers).
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace shearlab::core {

class Progress {
 public:
  /// label: what is running ("piv"); unit: what is counted ("pairs").
  /// total 0 means unknown (no ETA). enabled=false prints nothing.
  Progress(std::string label, double total, std::string unit, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(double amount = 1.0);
  /// Sets the absolute amount done (e.g. simulated time).
  void set(double done);
  /// Prints the final line (total time) once.
  void finish();

  double done() const { return done_.load(); }
  double elapsed_s() const;

 private:
  void maybe_print(bool force);

  std::string label_, unit_;
  double total_;
  bool enabled_, tty_, finished_ = false;
  std::atomic<double> done_{0.0};
  std::chrono::steady_clock::time_point start_, last_print_;
  std::mutex mutex_;
};

/// "1:02:03" or "02:03" for a duration in seconds.
std::string format_duration(double seconds);

}  // namespace shearlab::core

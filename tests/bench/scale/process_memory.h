// The benchmark process's own memory, from /proc/self/status: resident now
// (VmRSS) and at its peak (VmHWM), and a reset of the peak so that a phase's
// own peak can be read.
#pragma once

#include <cstddef>

namespace placerec::bench::scale {

std::size_t RssBytes();
std::size_t RssAnonBytes();  // anonymous memory resident
std::size_t RssFileBytes();  // file-backed pages mapped and resident
long MajorFaults();          // page faults that read from disk so far (getrusage)
std::size_t PeakRssBytes();
// The process's peak over every ResetPeakRss.
std::size_t OverallPeakRssBytes();
// Resets VmHWM to the current RSS (Linux >= 4.0); false if not allowed.
bool ResetPeakRss();

inline double Gb(std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0); }
inline double Kb(double bytes) { return bytes / 1024.0; }

}  // namespace placerec::bench::scale

// SPDX-License-Identifier: MIT
// The two halves of quatctl calibrate: the fit's output (file, JSON, summary; shared by the
// offline and the live command) and the live, guided session against a running quatd.
#pragma once

#include <string>

#include "daemon_client.hpp"
#include "quatd/calibration/calibrate.hpp"

namespace quatd::quatctl {

/// The live session stops once each requested sphere fit covers this much of the sphere
/// (docs/calibration.md); six still orientations are enough for the accelerometer alone.
inline constexpr double kGoodCoverage_pct = 60.0;

struct LiveOptions {
  DaemonAddress address;
  std::string output;
  calibration::SensorSet sensors;
  double timeout_s = 300.0;
  bool json = false;
  bool quiet = false;
};

/// Prints the result (JSON on stdout with `json`, a summary on stderr unless `quiet`); throws
/// std::runtime_error listing the problems (exit 1) or writes the file atomically.
void finish_calibration(const calibration::CalibrationResult& result, const std::string& output,
                        const std::string& source, bool json, bool quiet);
/// Whether a live session may stop: no problems and enough coverage.
bool good_enough(const calibration::CalibrationResult& result,
                 const calibration::SensorSet& wanted);
void run_live_calibration(const LiveOptions& options);

}  // namespace quatd::quatctl

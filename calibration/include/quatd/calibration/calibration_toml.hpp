// SPDX-License-Identifier: MIT
// The calibration file: a [calibration] table with the keys quatd reads (docs/configuration.md)
// for the sensors that were fitted, and [calibration.quality] with the figures behind them.
#pragma once

#include <string>

#include "quatd/calibration/calibrate.hpp"

namespace quatd::calibration {

/// `source` names the data (a log path, "live: SOCKET"); `date` is an ISO 8601 UTC time.
std::string calibration_toml(const CalibrationResult& result, const std::string& source,
                             const std::string& date);

/// `text` as a TOML basic string, quotes included.
std::string toml_string(const std::string& text);

}  // namespace quatd::calibration

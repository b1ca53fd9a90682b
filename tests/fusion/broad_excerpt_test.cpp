// SPDX-License-Identifier: MIT
// Regression bounds on real data: the filter over the bundled 30 s BROAD excerpt
// (data/broad_21_fast_combined_30-60s.csv, CC BY 4.0, see data/README.md), scored with the
// benchmark's own metrics over its movement rows.
#include <gtest/gtest.h>

#include <string>

#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::fusion {
namespace {

ErrorRms score_excerpt(bool use_mag) {
  recording::Reader r(std::string(QUATD_SOURCE_DIR) + "/data/broad_21_fast_combined_30-60s.csv");
  const recording::ImuColumns cols(r.header(), r.path());
  Params p;
  p.use_mag = use_mag;
  Filter f(p);
  ErrorRms rms;
  while (const auto* row = r.next()) {
    const auto rec = cols.record(*row);
    f.update({recording::seconds_to_ns(rec.t_s), rec.gyro, rec.accel, rec.mag});
    if (rec.truth && rec.movement.value_or(false))
      rms.add(orientation_error(f.orientation(), *rec.truth));
  }
  EXPECT_EQ(f.diagnostics().rejected_samples, 0u);
  return rms;
}

// Bounds sit ~15 % above what the default parameters measure (6D inclination 1.68°;
// 9D total 2.41°, inclination 1.68°), so a regression fails while noise-level changes pass.
// A plain complementary filter (no low-pass in the inertial frame, no bias) had ~12° here.
TEST(BroadExcerpt, SixDInclinationStaysUnderItsRegressionBound) {
  const ErrorRms e = score_excerpt(false);
  ASSERT_GT(e.count(), 5000u);
  RecordProperty("inclination_deg", std::to_string(e.inclination_deg()));
  EXPECT_LT(e.inclination_deg(), 1.95);
}

TEST(BroadExcerpt, NineDTotalStaysUnderItsRegressionBound) {
  const ErrorRms e = score_excerpt(true);
  ASSERT_GT(e.count(), 5000u);
  RecordProperty("total_deg", std::to_string(e.total_deg()));
  EXPECT_LT(e.total_deg(), 2.8);
  EXPECT_LT(e.inclination_deg(), 1.95);
}

}  // namespace
}  // namespace quatd::fusion

// SPDX-License-Identifier: MIT
// The table of filter parameters: each row names one member of Params of its own, its default
// lies in its range, and setting a key by text changes that member and no other.
#include "quatd/fusion/param_table.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

namespace quatd::fusion {
namespace {

using ::testing::HasSubstr;

/// Every parameter's value in `p`, by key (flags as 0 or 1).
std::vector<double> values_of(const Params& p) {
  std::vector<double> v;
  for (const auto& s : param_specs())
    v.push_back(s.number ? p.*s.number : (p.*s.flag ? 1.0 : 0.0));
  return v;
}

TEST(ParamTable, EveryRowIsItsOwnMemberWithItsDefaultInRange) {
  std::set<std::string_view> keys;
  std::set<const void*> members;
  Params p;
  for (const auto& s : param_specs()) {
    EXPECT_TRUE(keys.insert(s.key).second) << s.key << " twice";
    ASSERT_NE(s.number == nullptr, s.flag == nullptr) << s.key << ": a number or a flag";
    const void* m = s.number ? static_cast<const void*>(&(p.*s.number))
                             : static_cast<const void*>(&(p.*s.flag));
    EXPECT_TRUE(members.insert(m).second) << s.key << " shares its member with another key";
    if (s.number) {
      EXPECT_LE(s.min, p.*s.number) << s.key;
      EXPECT_GE(s.max, p.*s.number) << s.key;
    }
    EXPECT_EQ(find_param(s.key), &s);
  }
  EXPECT_EQ(find_param("no_such_key"), nullptr);
}

TEST(ParamTable, SettingAKeyChangesItsMemberAndNoOther) {
  const Params defaults;
  const auto before = values_of(defaults);
  std::size_t i = 0;
  for (const auto& s : param_specs()) {
    Params p;
    // A value in range that differs from the default: the other end of the range, or the
    // flag flipped.
    std::string text;
    if (s.flag) {
      text = defaults.*s.flag ? "false" : "true";
    } else {
      text = std::to_string(defaults.*s.number == s.max ? s.min : s.max);
    }
    ASSERT_EQ(set_param(p, s.key, text), std::nullopt) << s.key << "=" << text;
    const auto after = values_of(p);
    for (std::size_t j = 0; j < after.size(); ++j) {
      if (j == i) {
        EXPECT_NE(after[j], before[j]) << s.key << " did not change";
      } else {
        EXPECT_EQ(after[j], before[j]) << s.key << " changed " << param_specs()[j].key;
      }
    }
    ++i;
  }
}

TEST(ParamTable, BadKeysAndValuesAreNamed) {
  Params p;
  EXPECT_THAT(set_param(p, "tau_ac_s", "1").value_or(""), HasSubstr("tau_ac_s: no such"));
  EXPECT_THAT(set_param(p, "tau_acc_s", "-3").value_or(""),
              HasSubstr("tau_acc_s: -3 is out of range [0.001, 1000000]"));
  EXPECT_THAT(set_param(p, "tau_acc_s", "2s").value_or(""), HasSubstr("'2s' is not a number"));
  EXPECT_THAT(set_param(p, "tau_acc_s", "nan").value_or(""), HasSubstr("not a number"));
  EXPECT_THAT(set_param(p, "use_mag", "yes").value_or(""), HasSubstr("not true or false"));
  EXPECT_EQ(p.tau_acc_s, Params{}.tau_acc_s);
  EXPECT_EQ(set_param(p, "tau_acc_s", "3.5"), std::nullopt);
  EXPECT_EQ(p.tau_acc_s, 3.5);
}

}  // namespace
}  // namespace quatd::fusion

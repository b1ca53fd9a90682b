# SPDX-License-Identifier: MIT
# quatctl eval through the real binary: scores, JSON, and the errors it must name.
set(data ${CMAKE_SOURCE_DIR}/tests/data)
add_test(NAME QuatctlEval.ScoresMovementRowsWithTruthOnly
         COMMAND quatctl eval ${data}/eval_out_heading10.csv ${data}/eval_truth.csv --json)
# Three movement rows with truth, each 10 deg off about the vertical: the 90 deg rest row and
# the row without truth must not count.
set_tests_properties(QuatctlEval.ScoresMovementRowsWithTruthOnly PROPERTIES
  PASS_REGULAR_EXPRESSION
  "\"heading_deg\":(10\\.0|9\\.9999)[0-9]*,\"inclination_deg\":[0-9.e-]+,\"movement_only\":true,\"rows\":5,\"scored\":3,\"skipped_no_truth\":1,\"total_deg\":(10\\.0|9\\.9999)")
add_test(NAME QuatctlEval.PrintsATable
         COMMAND quatctl eval ${data}/eval_out_heading10.csv ${data}/eval_truth.csv)
set_tests_properties(QuatctlEval.PrintsATable PROPERTIES
  PASS_REGULAR_EXPRESSION "heading +10\\.000.*inclination +0\\.000")
add_test(NAME QuatctlEval.NamesTheLineWhereTimesDisagree
         COMMAND sh -c "\"$0\" eval \"$1\" \"$2\"; echo rc=$?" $<TARGET_FILE:quatctl>
                 ${data}/eval_out_bad_time.csv ${data}/eval_truth.csv)
set_tests_properties(QuatctlEval.NamesTheLineWhereTimesDisagree PROPERTIES
  PASS_REGULAR_EXPRESSION "eval_out_bad_time\\.csv.*6.*t = 0\\.031 does not match t = 0\\.03 on line 6.*rc=2")
add_test(NAME QuatctlEval.RejectsOutputsOfDifferentLength
         COMMAND sh -c "\"$0\" eval \"$1\" \"$2\"; echo rc=$?" $<TARGET_FILE:quatctl>
                 ${data}/eval_truth.csv ${data}/eval_out_heading10.csv)
set_tests_properties(QuatctlEval.RejectsOutputsOfDifferentLength PROPERTIES
  PASS_REGULAR_EXPRESSION "rc=2")

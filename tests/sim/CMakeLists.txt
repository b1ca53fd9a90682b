# SPDX-License-Identifier: MIT
quatd_test(sim_test
  SOURCES replay_source_test.cpp generator_test.cpp sim_source_test.cpp sim_fusion_test.cpp
  LIBS quatd::sim)

# quatctl simulate: bad values exit 2, and what it writes is a log `quatctl fuse` reads.
foreach(bad "--rate;abc" "--motion;wobble" "--duration;-1" "--noise;loud" "--set;colour=red")
  string(REPLACE ";" "_" name "${bad}")
  string(REGEX REPLACE "[^A-Za-z0-9_]" "" name "${name}")
  add_test(NAME QuatctlSimulate.ExitsTwoFor${name}
           COMMAND sh -c "\"$0\" simulate \"$1\" \"$2\" -o /dev/null -q; test $? -eq 2"
                   $<TARGET_FILE:quatctl> ${bad})
endforeach()
add_test(NAME QuatctlSimulate.WritesALogThatFuseReads
         COMMAND sh -c "d=$(mktemp -d) && \"$0\" simulate --duration 5 -q -o \"$d/s.csv\" && \"$0\" fuse -q \"$d/s.csv\" -o \"$d/f.csv\" && test $(grep -vc '^#' \"$d/f.csv\") -eq 501; rc=$?; rm -rf \"$d\"; exit $rc"
                 $<TARGET_FILE:quatctl>)

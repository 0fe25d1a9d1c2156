# tests/reliability: issue 7's load and fault tests (flood, soak, fault injection, the log at a
# SIGTERM, valgrind). Every LCM exchange over UDP runs inside a private network namespace
# (tools/netns.sh; exit 77 = skipped when none can be made) with ttl=0 in the URL.
# Labels: reliability (all of them), soak (the 60 s soak; make soak runs it for 10 min).
# the load and check programs (rb_flood.c, rb_soak.c, rb_faults.c say what each one judges)
foreach(p rb_flood rb_soak rb_faults)
  add_executable(${p} ${p}.c)
  target_link_libraries(${p} PRIVATE rtbush_msgs rtbush_io PkgConfig::JANSSON m)
  target_include_directories(${p} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(${p} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()

set(RB_REL ${CMAKE_CURRENT_SOURCE_DIR})
# name | script | timeout (s)
foreach(t flood:test_flood_netns.sh:120 soak:test_soak_netns.sh:180 faults:test_faults_netns.sh:120
          logger_sigterm:test_logger_sigterm_netns.sh:90 valgrind:test_valgrind_server.sh:300)
  string(REPLACE ":" ";" parts ${t})
  list(GET parts 0 name)
  list(GET parts 1 script)
  list(GET parts 2 timeout)
  # valgrind cannot run a program built with AddressSanitizer (make test-sanitize): there ASan
  # itself checks every access and LeakSanitizer the leaks, so the memcheck run is the plain
  # build's alone
  if(RB_SANITIZE AND name STREQUAL "valgrind")
    continue()
  endif()
  if(EXISTS ${RB_REL}/${script})
    add_test(NAME test_reliability_${name} COMMAND bash ${RB_REL}/${script} ${CMAKE_BINARY_DIR})
    set_tests_properties(test_reliability_${name} PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                         SKIP_RETURN_CODE 77 TIMEOUT ${timeout} LABELS reliability)
  endif()
endforeach()
# The flood loads the whole machine (up to 60000 datagrams a second and the threads that read
# them), the valgrind session keeps a core busy for its whole length: each runs alone, so that
# it neither disturbs nor is disturbed by the other timing- and log-based tests.
foreach(t test_reliability_flood test_reliability_valgrind)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES RUN_SERIAL ON)
  endif()
endforeach()
# the soak is `slow` for the sanitizer pass (make test-sanitize: ctest -LE slow): a 60 s session
# whose memory the Release pass checks under valgrind (test_reliability_valgrind)
if(TEST test_reliability_soak)
  set_tests_properties(test_reliability_soak PROPERTIES LABELS "reliability;soak;slow"
                       ENVIRONMENT "RB_SOAK_SECONDS=60")
endif()
# Under AddressSanitizer the allocator keeps freed blocks in a quarantine (up to 256 MB) to catch
# uses after free, so the server's VmRSS follows the bytes the flood's rejected decodes free, not
# a leak (LeakSanitizer checks leaks at exit there): the flood's resident-memory bound is the
# plain build's 512 kB, 64 MB under ASan. Its timing is judged at 2 x only there
# (RB_FLOOD_TIMING_ADVISORY): the instrumented tick takes half the period (compute p50 ~500 us),
# so the flood's threads and the tick saturate both cores and the ratios measure the scheduler
# (CI, 2026-12-13: x10 compute p50 1.24 against a quiet-to-quiet spread of 1.16, load 2.3).
# Everything else it judges is the same.
if(RB_SANITIZE AND TEST test_reliability_flood)
  set_tests_properties(test_reliability_flood PROPERTIES
                       ENVIRONMENT "RB_FLOOD_RSS_KB=65536;RB_FLOOD_TIMING_ADVISORY=1")
endif()

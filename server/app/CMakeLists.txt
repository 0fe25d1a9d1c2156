# server/app: rtbush-server (LCM I/O and the state machine around server/rt).
# Included from the top level after the tests block (it links test_server).
add_library(rtbush_server_core STATIC rb_server.c server_control.c server_publish.c server_motion.c server_receive.c
            server_prepare.c server_hooks.c server_config.c rx.c)
# public: include/ (rb_server.h, rb_rx.h); private to server/app: server_int.h and
# rb_server_test.h beside the sources (the tests get them through rtbush_whitebox)
target_include_directories(rtbush_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(rtbush_server_core PUBLIC rtbush_rt rtbush_car rtbush_msgs rtbush_auth PkgConfig::JANSSON
                      PkgConfig::YAML Threads::Threads)

add_executable(rtbush-server rtbush_server.c)
# rtbush-server is server/app itself: it points the hooks at its own (rb_server_test.h)
target_include_directories(rtbush-server PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rtbush-server PRIVATE rtbush_server_core)

foreach(t test_server test_server_alloc test_auth test_server_config)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE rtbush_server_core)
  endif()
endforeach()
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/server_netns_test.sh)
  add_test(NAME test_server_netns
           COMMAND sh ${CMAKE_SOURCE_DIR}/tests/server_netns_test.sh $<TARGET_FILE:rtbush-server>
                   $<TARGET_FILE:server_netns_client>)
  set_tests_properties(test_server_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()
add_executable(server_netns_client ${CMAKE_SOURCE_DIR}/tests/server_netns_client.c)
target_link_libraries(server_netns_client PRIVATE rtbush_server_core)

# The server's benchmark (make bench: tools/bench.sh runs every $BUILD/bench_*, so it lands in
# the top of the build tree like bench/*.c).
add_executable(bench_server bench_server.c)
target_link_libraries(bench_server PRIVATE rtbush_server_core PkgConfig::JANSSON)
set_target_properties(bench_server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# rtbush-closedloop: the closed-loop test driver (clients/driver/model) on in-process servers,
# a fresh one per run in lockstep over memq:// through rb_server.h (issue 19: the driver's
# in-process search as a program of this layer, so that rtbush-driver is a plain LCM client).
add_executable(rtbush-closedloop rtbush_closedloop.c closedloop.c)
target_link_libraries(rtbush-closedloop PRIVATE rtbush_server_core rtbush_driver_model)
# tests/test_closedloop.c (a white-box test of the top level's tests/test_*.c) runs its core
target_sources(test_closedloop PRIVATE closedloop.c)
target_link_libraries(test_closedloop PRIVATE rtbush_server_core rtbush_driver_model)
# tests/test_lane_follow.c: the same core following a lane of an OpenDRIVE road (docs/roads.md)
target_sources(test_lane_follow PRIVATE closedloop.c)
target_link_libraries(test_lane_follow PRIVATE rtbush_server_core rtbush_driver_model)
add_test(NAME test_closedloop_cli
         COMMAND sh ${CMAKE_SOURCE_DIR}/tests/test_closedloop_cli.sh
                 $<TARGET_FILE:rtbush-closedloop> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_closedloop_cli PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     TIMEOUT 120)

# rtbush-csvpub (CSV input history onto DRIVER_INPUT) and rtbush-logsum (summary of an LCM log):
# the demo (tools/demo_server.sh) and the logger / 10 s real-time tests use them.
add_executable(rtbush-csvpub rtbush_csvpub.c)
target_link_libraries(rtbush-csvpub PRIVATE rtbush_server_core m)
add_executable(rtbush-logsum rtbush_logsum.c)
target_link_libraries(rtbush-logsum PRIVATE rtbush_msgs rtbush_io rtbush_base PkgConfig::JANSSON m)
foreach(t logger_netns server_rt10 motion_netns road_netns)
  if(EXISTS ${CMAKE_SOURCE_DIR}/tests/test_${t}.sh)
    add_test(NAME test_${t}
             COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_${t}.sh ${CMAKE_BINARY_DIR})
    set_tests_properties(test_${t} PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                         SKIP_RETURN_CODE 77 TIMEOUT 120)
  endif()
endforeach()
# Tests that time the real-time loop (tick rates, real-time factor, 10 s percentiles) run alone:
# a neighbouring test on the same 2 cores would make their figures measure the neighbour.
foreach(t test_server_netns test_server_rt10)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES RUN_SERIAL ON)
  endif()
endforeach()
# issue 14: SET_SCENARIO off the tick thread, no file content on the bus, the SIM_CONTROL
# sequence per sender and a forged-control flood, over udpm in a private namespace
add_executable(control_netns_client ${CMAKE_SOURCE_DIR}/tests/control_netns_client.c)
target_link_libraries(control_netns_client PRIVATE rtbush_server_core)
set_target_properties(control_netns_client PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_test(NAME test_control_netns
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_control_netns.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_control_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL ON)

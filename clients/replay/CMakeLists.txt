# clients/replay: rtbush-replay (driver-input history onto DRIVER_INPUT: CSV or LCM log, real
# time, speed factor or lockstep; --record) and rtbush-log2csv (an rtbush LCM log as one CSV per
# channel). The replay logic is a library (rtbush_replay) so that the in-process tests drive an
# rb_server over memq:// with it.
add_library(rtbush_replay STATIC rb_replay.c)
target_include_directories(rtbush_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# the player needs only the input CSV reader and the checked files (rtbush_io: rb_inputs.h,
# rb_lcmlog.h), the messages and their signing (rtbush_auth, rtbush_msgs): no car, no server
target_link_libraries(rtbush_replay PUBLIC rtbush_io rtbush_auth rtbush_msgs m)

add_executable(rtbush-replay rtbush_replay.c)
target_link_libraries(rtbush-replay PRIVATE rtbush_replay)
target_link_libraries(rtbush-replay PRIVATE rtbush_cli) # rb_opt, rb_client.h
# --scenario: max_drive_torque through the scenario reader (rb_scenario_load, server/scenario)
target_link_libraries(rtbush-replay PRIVATE rtbush_scenario)
add_executable(rtbush-log2csv rtbush_log2csv.c)
target_link_libraries(rtbush-log2csv PRIVATE rtbush_msgfields rtbush_io)

# (1) the issue's test: lockstep replay of the 90 km/h lane change against an in-process
# lockstep server (memq://), recorded trajectory vs the same integrator, bitwise; the bushing
# variant's integrator is mrkc2 (paper_car.yaml, issue 18), on both sides
add_executable(test_replay_lockstep test_replay_lockstep.c)
target_link_libraries(test_replay_lockstep PRIVATE rtbush_replay rtbush_server_core
                      rtbush_whitebox) # a test: rb_integrator.h
add_test(NAME test_replay_lockstep COMMAND test_replay_lockstep
         --record ${CMAKE_CURRENT_BINARY_DIR}/test_replay_lockstep.lcmlog --want-table mrkc2)
set_tests_properties(test_replay_lockstep PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     TIMEOUT 300)
# (1b) issue 13: the same at 10 km/h coasting, where the running stable-step estimate raises the
# bushing car's RKC stages during the run: server and batch raise them at the same tick
add_test(NAME test_replay_lockstep_stages COMMAND test_replay_lockstep
         --record ${CMAKE_CURRENT_BINARY_DIR}/test_replay_lockstep_stages.lcmlog
         --scenario tests/data/car/coast_5.yaml --csv config/inputs/none.csv --variant bushing
         --want-raises 1 --want-table mrkc2)
set_tests_properties(test_replay_lockstep_stages PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     TIMEOUT 300)
# (1b') issue 18: the same with the bushing variant on rkc2 (a copy of the vehicle file without
# its per-variant integrator: (1) runs it on mrkc2, the file's)
add_test(NAME test_replay_lockstep_rkc2
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_replay_lockstep_rkc2.sh
                 $<TARGET_FILE:test_replay_lockstep>)
set_tests_properties(test_replay_lockstep_rkc2 PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     TIMEOUT 300)
# (1c) issue 15: the powertrain (engine, clutch, the 1-2 shift at 3.8 s) stepped by the server and
# by the batch loop through rb_run_set_inputs agrees bitwise; gear sent: GEAR_AUTO
add_test(NAME test_replay_lockstep_powertrain COMMAND test_replay_lockstep
         --record ${CMAKE_CURRENT_BINARY_DIR}/test_replay_lockstep_powertrain.lcmlog
         --scenario config/scenarios/acceleration_full_throttle.yaml
         --csv config/inputs/full_throttle.csv --variant bushing --want-raises 0 --duration 5)
set_tests_properties(test_replay_lockstep_powertrain PROPERTIES
                     WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 300)

# (2) options and a malformed CSV (file:line and field, nothing published); (3) log2csv on a
# recorded log (row counts, column names)
add_test(NAME test_replay_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_cli.sh $<TARGET_FILE:rtbush-replay>
                 $<TARGET_FILE:rtbush-log2csv> $<TARGET_FILE:test_replay_lockstep>)
set_tests_properties(test_replay_cli PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     TIMEOUT 120)

# the programs over udpm in a private network namespace (tools/netns.sh, ttl=0): rtbush-server
# in lockstep, rtbush-replay --lockstep --record, lcm-logger seeing nothing from a bad CSV
add_test(NAME test_replay_netns
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_replay_netns.sh $<TARGET_FILE:rtbush-replay>
                 $<TARGET_FILE:rtbush-log2csv> $<TARGET_FILE:rtbush-server>
                 $<TARGET_FILE:test_replay_lockstep> $<TARGET_FILE:rtbush-batch>)
set_tests_properties(test_replay_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 180)

# rtbush-log2csv's command line (rb_opt), in each program built from rtbush_log2csv.c
target_link_libraries(rtbush-log2csv PRIVATE rtbush_base)

# (4) every field of every type reaches rtbush-log2csv's CSV, with its value (tests/
# test_msgfields.py, messages made by lcm-gen's Python from the .lcm files): rtbush-log2csv on
# msgs/rtbush; test_mf_log2csv, the same program on the scratch types of tests/data/msgfields
# (every LCM construct the table knows); and the negative control rtbush-log2csv-omit, the same
# program on a table without sim_status_t.server_version, which the test must find missing.
file(GLOB _rb_defs CONFIGURE_DEPENDS ${RB_MSGS_SOURCE_DIR}/rtbush/*.lcm)
rb_msgfields_gen(rtbush_msgfields_omit DEFS ${_rb_defs} MSGS rtbush_msgs
                 MSGCHECK ${RB_MSGS_SOURCE_DIR}/rb_msgcheck.h OMIT sim_status_t.server_version)
add_executable(rtbush-log2csv-omit rtbush_log2csv.c)
target_link_libraries(rtbush-log2csv-omit PRIVATE rtbush_msgfields_omit rtbush_io)

set(_mf_data ${PROJECT_SOURCE_DIR}/tests/data/msgfields)
set(_mf_c ${CMAKE_CURRENT_BINARY_DIR}/mf_c)
file(MAKE_DIRECTORY ${_mf_c})
set(_mf_defs ${_mf_data}/mf_all_t.lcm ${_mf_data}/mf_inner_t.lcm)
set(_mf_files "")
foreach(def ${_mf_defs})
  get_filename_component(type ${def} NAME_WE)
  add_custom_command(OUTPUT ${_mf_c}/mf_${type}.c ${_mf_c}/mf_${type}.h
                     COMMAND ${LCM_GEN} -c --c-cpath ${_mf_c} --c-hpath ${_mf_c} ${def}
                     DEPENDS ${def} COMMENT "lcm-gen -c tests/data/msgfields/${type}.lcm" VERBATIM)
  list(APPEND _mf_files ${_mf_c}/mf_${type}.c ${_mf_c}/mf_${type}.h)
endforeach()
add_library(test_mf_msgs STATIC ${_mf_files} ${_mf_data}/mf_check.c)
target_include_directories(test_mf_msgs PUBLIC ${_mf_c} ${_mf_data} ${LCM_INCLUDE_DIR})
target_link_libraries(test_mf_msgs PUBLIC ${LCM_LIBRARY})
target_compile_options(test_mf_msgs PRIVATE -Wno-unused-parameter)
rb_msgfields_gen(test_mf_fields DEFS ${_mf_defs} MSGS test_mf_msgs
                 MSGCHECK ${_mf_data}/mf_check.h)
add_executable(test_mf_log2csv rtbush_log2csv.c)
target_link_libraries(test_mf_log2csv PRIVATE test_mf_fields rtbush_io)

add_test(NAME test_msgfields_log2csv
         COMMAND ${RB_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/test_msgfields.py log2csv
                 --lcm-gen ${LCM_GEN} --log2csv $<TARGET_FILE:rtbush-log2csv>
                 --log2csv-mf $<TARGET_FILE:test_mf_log2csv>
                 --log2csv-omit $<TARGET_FILE:rtbush-log2csv-omit>)
set_tests_properties(test_msgfields_log2csv PROPERTIES WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     TIMEOUT 60)

# clients/driver: rtbush-driver, the closed-loop path-following test driver (ISO 3888 tracks) as
# an LCM client. The driver itself (track, path follower, speed control, scoring, the bisection,
# the JSON report) is the small library rtbush_driver_model in model/ (base, yaml, io, road,
# jansson: no bus, no server; road: a lane of an OpenDRIVE road as the path), which
# rtbush-closedloop (server/app: the same driver on in-process servers) links too.
add_library(rtbush_driver_model STATIC model/driver.c model/report.c)
target_include_directories(rtbush_driver_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/model)
target_link_libraries(rtbush_driver_model PUBLIC rtbush_yaml rtbush_io rtbush_base rtbush_road
                      PkgConfig::JANSSON PkgConfig::YAML m)

add_library(rtbush_driver_core STATIC lcm_run.c)
target_include_directories(rtbush_driver_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rtbush_driver_core PUBLIC rtbush_driver_model rtbush_scenario rtbush_msgs
                      rtbush_auth rtbush_cli m)

add_executable(rtbush-driver rtbush_driver.c)
target_link_libraries(rtbush-driver PRIVATE rtbush_driver_core)

# the model's unit tests (no server); the in-process run at 60 km/h is rtbush-closedloop's test
add_executable(test_driver test_driver.c)
target_link_libraries(test_driver PRIVATE rtbush_driver_model)
add_test(NAME test_driver COMMAND test_driver ${CMAKE_SOURCE_DIR})
set_tests_properties(test_driver PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 300)

# The maximum speed of each variant (bisection, a fresh in-process server per run): slow, so
# opt-in: ctest -C maxspeed -L maxspeed.
foreach(v ideal bushing compliant)
  add_test(NAME driver_max_speed_${v}
           COMMAND rtbush-closedloop --scenario ${CMAKE_CURRENT_SOURCE_DIR}/flat_driver.yaml
                   --track ${CMAKE_CURRENT_SOURCE_DIR}/iso3888_2.yaml --variant ${v}
                   --find-max-speed --json ${CMAKE_BINARY_DIR}/driver_max_speed_${v}.json -v
           CONFIGURATIONS maxspeed)
  set_tests_properties(driver_max_speed_${v} PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       LABELS maxspeed TIMEOUT 1800)
endforeach()

# The same searches over LCM (--over-lcm against one lockstep server per variant in a private
# network namespace), each checked equal to the in-process one: ctest -C maxspeed -L maxspeed.
foreach(v ideal bushing compliant)
  add_test(NAME driver_max_speed_lcm_${v}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_driver_maxspeed_lcm.sh
                   $<TARGET_FILE:rtbush-server> $<TARGET_FILE:rtbush-driver> ${CMAKE_SOURCE_DIR}
                   ${v} ${CMAKE_BINARY_DIR}/driver_max_speed_lcm_${v}.json
                   $<TARGET_FILE:rtbush-closedloop>
           CONFIGURATIONS maxspeed)
  set_tests_properties(driver_max_speed_lcm_${v} PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       LABELS maxspeed SKIP_RETURN_CODE 77 TIMEOUT 1800)
endforeach()

# rtbush-driver as an LCM program against a separate lockstep rtbush-server over udpm, inside a
# private network namespace (skipped, 77, where none can be made): one run; --over-lcm (runs put
# at their speed by set_scenario) at 60 km/h and a short --find-max-speed equal to in-process.
add_test(NAME test_driver_lcm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_driver_lcm.sh $<TARGET_FILE:rtbush-server>
                 $<TARGET_FILE:rtbush-driver> ${CMAKE_SOURCE_DIR} $<TARGET_FILE:rtbush-closedloop>)
set_tests_properties(test_driver_lcm PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 240)

# rtbush-driver following lane -1 of the country road at 80 km/h against a lockstep server on
# config/scenarios/country_road_80.yaml started late (docs/roads.md "Following a lane"), scored
# from ROAD_STATE; about 7 s on a loaded machine, a tick a round trip over udpm: slow.
add_test(NAME test_driver_road_lcm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_driver_road_lcm.sh
                 $<TARGET_FILE:rtbush-server> $<TARGET_FILE:rtbush-driver> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_driver_road_lcm PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS slow)

# The command line (rb_opt: --help, --version, usage errors 2 naming option and value, the
# in-process options pointed to rtbush-closedloop) and runtime failures exit 1 over memq:// (no
# network). rtbush-closedloop's own (the JSON report, its failures): tests/test_closedloop_cli.sh.
add_test(NAME test_driver_cli
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_driver_cli.sh $<TARGET_FILE:rtbush-driver>
                 ${CMAKE_SOURCE_DIR})
set_tests_properties(test_driver_cli PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 120)

# clients/monitor: rtbush-monitor, a terminal view (ncurses) of what an rtbush-server is doing
# (SIM_STATUS, TIMING, VEHICLE_STATE, BUSHING_LOADS), --once [--json] snapshots for scripts and
# --send CMD for SIM_CONTROL. Needs ncurses (Debian: libncurses-dev).
set(CURSES_NEED_NCURSES TRUE)
find_package(Curses REQUIRED)

add_executable(rtbush-monitor rtbush_monitor.c)
target_include_directories(rtbush-monitor PRIVATE ${CURSES_INCLUDE_DIRS})
target_link_libraries(rtbush-monitor PRIVATE rtbush_msgfields ${CURSES_LIBRARIES} m)
target_link_libraries(rtbush-monitor PRIVATE rtbush_auth) # --key: signed SIM_CONTROL
target_link_libraries(rtbush-monitor PRIVATE rtbush_cli rtbush_io PkgConfig::JANSSON) # rb_opt, rb_client.h, rb_file, the JSON

# Options, --help, exit statuses and the --once / --send paths over memq:// (no network).
add_test(NAME test_monitor_cli
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_monitor_cli.sh $<TARGET_FILE:rtbush-monitor>)
set_tests_properties(test_monitor_cli PROPERTIES TIMEOUT 30)

# A 1 kHz realtime server in the private namespace: --once --json shows its tick rate (within
# 5 %) and RUNNING, --send pause makes it PAUSED, --send resume lets it finish; the ncurses view
# in tmux (skipped inside the test when tmux is missing).
add_test(NAME test_monitor_netns
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_monitor_netns.sh $<TARGET_FILE:rtbush-server>
                 $<TARGET_FILE:rtbush-monitor>)
set_tests_properties(test_monitor_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 120)
# It measures a real-time server's tick rate: alone, so that it measures the server.
set_tests_properties(test_monitor_netns PROPERTIES RUN_SERIAL ON)

# Every field of the four types it reads, from a log through LCM's file:// provider (no network):
# --once --json has each under "fields", the rejected_*/window_*/total_* groups have every one,
# the text lists every rejected_* (tests/test_msgfields.py monitor). Negative control:
# rtbush-monitor-omit, the same program on the table without sim_status_t.server_version
# (rtbush_msgfields_omit, clients/replay), must fail it.
add_executable(rtbush-monitor-omit rtbush_monitor.c)
target_include_directories(rtbush-monitor-omit PRIVATE ${CURSES_INCLUDE_DIRS})
target_link_libraries(rtbush-monitor-omit PRIVATE rtbush_msgfields_omit rtbush_auth
                                                  ${CURSES_LIBRARIES} m)
target_link_libraries(rtbush-monitor-omit PRIVATE rtbush_cli rtbush_io PkgConfig::JANSSON) # as rtbush-monitor
add_test(NAME test_msgfields_monitor
         COMMAND ${RB_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/test_msgfields.py monitor
                 --lcm-gen ${LCM_GEN} --monitor $<TARGET_FILE:rtbush-monitor>
                 --monitor-omit $<TARGET_FILE:rtbush-monitor-omit>)
set_tests_properties(test_msgfields_monitor PROPERTIES TIMEOUT 60)

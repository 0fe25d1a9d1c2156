# clients/drive: rtbush-drive, driver in the loop (SDL2 joystick / game controller or keyboard,
# DRIVER_INPUT at a fixed rate, a live SDL window). Needs SDL2 >= 2.0.18 (SDL_RenderGeometry;
# the test needs SDL_JoystickAttachVirtual, 2.0.14) found with pkg-config: Debian libsdl2-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SDL2 REQUIRED IMPORTED_TARGET sdl2>=2.0.18)
find_package(Threads REQUIRED)

add_executable(rtbush-drive rtbush_drive.c controls.c ffb.c keyboard.c haptic.c)
target_link_libraries(rtbush-drive PRIVATE rtbush_msgs rtbush_yaml PkgConfig::SDL2
                      Threads::Threads m)
target_link_libraries(rtbush-drive PRIVATE rtbush_auth) # --key: signed DRIVER_INPUT
target_link_libraries(rtbush-drive PRIVATE rtbush_cli) # rb_opt, rb_client.h

# ffb_level: the force-feedback level from the front aligning moments (zero, sign, linear below
# saturation with exact values, saturation at +-32767).
add_executable(test_ffb test_ffb.c ffb.c)
target_link_libraries(test_ffb PRIVATE m)
add_test(NAME test_ffb COMMAND test_ffb)

# the haptic path (haptic.c) on a stand-in device (ffb_ops): refusals, the constant effect and
# its direction, gain and autocentre, levels on change only, the close sequence.
add_executable(test_haptic test_haptic.c haptic.c ffb.c)
target_link_libraries(test_haptic PRIVATE PkgConfig::SDL2 m)
add_test(NAME test_haptic COMMAND test_haptic)

# the keyboard driver (keyboard.h): left steers left at the rate, the limit, the exponential
# return to centre (1/e after one time constant, monotone, small steps), the pedals.
add_executable(test_keyboard test_keyboard.c keyboard.c controls.c)
target_link_libraries(test_keyboard PRIVATE rtbush_yaml m)
add_test(NAME test_keyboard COMMAND test_keyboard)

# Options, --help, controls.yaml errors with file:line:col, --calibrate on the virtual joystick
# and a headless screenshot with no server (SDL_VIDEODRIVER=dummy, memq://).
add_test(NAME test_drive_cli
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_drive_cli.sh $<TARGET_FILE:rtbush-drive>
                 ${CMAKE_SOURCE_DIR}/config/controls.yaml)
set_tests_properties(test_drive_cli PROPERTIES TIMEOUT 60)

# A 1 kHz realtime server (flat road, 90 km/h) in the private namespace; the virtual joystick
# steers left (then right): the car turns left (right), the server applied our seq, and the
# headless screenshot is not blank and shows the car; then the keyboard (--keys: pushed arrow
# events) steers left at its rate and returns to centre smoothly (check_keys.py, lcm-logger).
add_test(NAME test_drive_netns
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_drive_netns.sh $<TARGET_FILE:rtbush-server>
                 $<TARGET_FILE:rtbush-drive> $<TARGET_FILE:rtbush-monitor>
                 $<TARGET_FILE:rtbush-log2csv>)
set_tests_properties(test_drive_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 120)
# Real-time server and 500 Hz input publication, timed: alone (see server/app/CMakeLists.txt).
set_tests_properties(test_drive_netns PROPERTIES RUN_SERIAL ON)

# The powertrain's keys: a 1 kHz realtime server with the default powertrain (30 km/h); --keys
# pushes e, e, c (held), d, a: DRIVER_INPUT carries the gears 1, 2, 3, 2, 100 and the clutch,
# VEHICLE_STATE's engaged gear follows through each shift's neutral (check_gears.py).
add_test(NAME test_drive_gears_netns
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_drive_gears_netns.sh
                 $<TARGET_FILE:rtbush-server> $<TARGET_FILE:rtbush-drive>
                 $<TARGET_FILE:rtbush-monitor> $<TARGET_FILE:rtbush-log2csv>)
set_tests_properties(test_drive_gears_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 60 RUN_SERIAL ON)

cmake_minimum_required(VERSION 3.18)
project(rtbush VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(RB_WERROR "Treat warnings as errors (CI)" OFF)
add_compile_options(-Wall -Wextra -Wvla -Wshadow -Wno-unused-parameter)
if(RB_WERROR)
  add_compile_options(-Werror)
endif()
add_compile_definitions(_POSIX_C_SOURCE=200809L)
# AddressSanitizer + UndefinedBehaviorSanitizer for every target (engine, msgs, server, clients,
# tests): make test-sanitize. Set before any target is defined so that all of them inherit it.
option(RB_SANITIZE "Build with -fsanitize=address,undefined (make test-sanitize)" OFF)
if(RB_SANITIZE)
  set(RB_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)
  add_compile_options(${RB_SANITIZE_FLAGS})
  add_link_options(${RB_SANITIZE_FLAGS})
endif()
# ---- fuzzing (fuzz/, make fuzz): clang, libFuzzer; coverage for every target, ASan + UBSan ----
option(RB_FUZZ "Build the libFuzzer targets of fuzz/ (CC=clang; make fuzz)" OFF)
if(RB_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RB_FUZZ=ON needs clang (libFuzzer): CC=clang, got ${CMAKE_C_COMPILER_ID}")
  endif()
  set(RB_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer)
  add_compile_options(${RB_FUZZ_FLAGS} -fsanitize=fuzzer-no-link
                      -fsanitize-coverage-ignorelist=${CMAKE_SOURCE_DIR}/fuzz/coverage_ignore.txt)
  add_link_options(${RB_FUZZ_FLAGS})
endif()

# ---- dependencies (Debian packages; see tools/deps.sh) ----------------------------------------
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)

# SUNDIALS 6.4.1 (Debian ships no pkg-config file): ARKODE, CVODE, serial N_Vector.
find_path(SUNDIALS_INCLUDE_DIR arkode/arkode_erkstep.h REQUIRED)
find_library(SUNDIALS_ARKODE sundials_arkode REQUIRED)
find_library(SUNDIALS_CVODE sundials_cvode REQUIRED)
find_library(SUNDIALS_NVECSERIAL sundials_nvecserial REQUIRED)
find_library(SUNDIALS_DENSE sundials_sunlinsoldense REQUIRED)
find_library(SUNDIALS_SUNMATDENSE sundials_sunmatrixdense REQUIRED)
file(STRINGS ${SUNDIALS_INCLUDE_DIR}/sundials/sundials_config.h _sv REGEX "SUNDIALS_VERSION_MAJOR")
string(REGEX MATCH "[0-9]+" SUNDIALS_MAJOR "${_sv}")
if(NOT SUNDIALS_MAJOR EQUAL 6)
  message(FATAL_ERROR "rtbush needs the SUNDIALS 6.x API (Debian 12: 6.4.1), found major ${SUNDIALS_MAJOR}")
endif()

find_library(M_LIBRARY m REQUIRED)

# ---- rtbush_base (server/base): rb_error, RB_ASSERT, the option parser, the version; under all
add_subdirectory(server/base)

# ---- rtbush_io (server/io): regular-file input, checked output, the checked LCM log reader,
# the driver input CSV (rb_inputs.h, the car's and the clients'); on base only, under the rest
add_library(rtbush_io STATIC server/io/file.c server/io/lcmlog.c server/io/inputs.c)
target_include_directories(rtbush_io PUBLIC server/io)
target_link_libraries(rtbush_io PUBLIC rtbush_base) # rb_error (rb_inputs.h)

# ---- rtbush_road (server/road, docs/roads.md): OpenDRIVE road networks (libxml2, Debian
# libxml2-dev) and OpenCRG surfaces, road coordinates to world and back, the tire's query; on
# base and io only (no engine, no car, no bus)
pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
add_library(rtbush_road STATIC server/road/odr.c server/road/crg.c)
target_include_directories(rtbush_road PUBLIC server/road)
target_link_libraries(rtbush_road PUBLIC rtbush_base rtbush_io PRIVATE PkgConfig::LIBXML2)

# ---- rtbush_yaml (server/yaml): the one way YAML files are read (file:line:col errors, size and
# nesting limits), for the loader, the server's configuration, the tools and the clients
add_library(rtbush_yaml STATIC server/yaml/yaml_file.c server/yaml/node.c)
target_include_directories(rtbush_yaml PUBLIC server/yaml)
target_link_libraries(rtbush_yaml PUBLIC rtbush_base rtbush_io PkgConfig::YAML)

# ---- the engine (server/engine: no loader, no car, no LCM, no clock), the model loader
# (server/load: YAML -> rb_spec) and the car (server/car: the paper's car, scenarios, runs, the
# live switch, handling primitives): three libraries, each linking only the layers below it, so
# that an include or a call upwards (the engine using the car) fails to build. The engine and
# the loader (and server/app, rtbush_server_core) keep their public headers in include/ and
# their private ones beside the sources: a dependent's include path has only include/, so its
# include of a private header (rb_internal.h, rb_integrator.h, load_internal.h) fails to build
# (ctest test_layers_build). Tests, bench and fuzz are white-box: rtbush_whitebox below.
file(GLOB RB_ENGINE_SOURCES CONFIGURE_DEPENDS server/engine/*.c)
add_library(rtbush_engine STATIC ${RB_ENGINE_SOURCES})
target_include_directories(rtbush_engine PUBLIC server/engine/include ${SUNDIALS_INCLUDE_DIR}
                           PRIVATE server/engine)
target_link_libraries(rtbush_engine PUBLIC rtbush_base ${SUNDIALS_ARKODE} ${SUNDIALS_CVODE}
                      ${SUNDIALS_NVECSERIAL} ${SUNDIALS_DENSE} ${SUNDIALS_SUNMATDENSE}
                      ${M_LIBRARY})
file(GLOB RB_LOAD_SOURCES CONFIGURE_DEPENDS server/load/*.c)
add_library(rtbush_load STATIC ${RB_LOAD_SOURCES})
target_include_directories(rtbush_load PUBLIC server/load/include PRIVATE server/load)
target_link_libraries(rtbush_load PUBLIC rtbush_engine rtbush_yaml rtbush_io)
# the scenario file (server/scenario): read by the car and by the clients and tools that prepare
# runs; knows no engine
add_library(rtbush_scenario STATIC server/scenario/scenario.c)
target_include_directories(rtbush_scenario PUBLIC server/scenario)
target_link_libraries(rtbush_scenario PUBLIC rtbush_yaml rtbush_base)
# the car's systems (server/vehicle: powertrain, brakes, ABS, ESC, the steering system's EPS and
# hand wheel: the ECU parts, sampled at the tick; base and the engine's public API, no bus, no
# file format)
file(GLOB RB_VEHICLE_SOURCES CONFIGURE_DEPENDS server/vehicle/*.c)
add_library(rtbush_vehicle STATIC ${RB_VEHICLE_SOURCES})
target_include_directories(rtbush_vehicle PUBLIC server/vehicle)
target_link_libraries(rtbush_vehicle PUBLIC rtbush_engine rtbush_base m)
file(GLOB RB_CAR_SOURCES CONFIGURE_DEPENDS server/car/*.c)
add_library(rtbush_car STATIC ${RB_CAR_SOURCES})
target_include_directories(rtbush_car PUBLIC server/car)
target_link_libraries(rtbush_car PUBLIC rtbush_scenario rtbush_load rtbush_vehicle rtbush_engine rtbush_yaml rtbush_io
                      rtbush_road) # OpenDRIVE roads (rb_car_road.h)
# the private header folders, for the white-box programs only (tests, bench, fuzz): the engine's
# rb_internal.h and rb_integrator.h, the loader's load_internal.h, server/app's server_int.h and
# rb_server_test.h
add_library(rtbush_whitebox INTERFACE)
target_include_directories(rtbush_whitebox INTERFACE ${CMAKE_SOURCE_DIR}/server/engine
                           ${CMAKE_SOURCE_DIR}/server/load ${CMAKE_SOURCE_DIR}/server/app)

# ---- LCM messages (msgs/rtbush/*.lcm -> generated C library rtbush_msgs, optional Java jar) ----
add_subdirectory(msgs)

# ---- the server's LCM-free core: server/rt (timing monitor, input safety, policies, clock, loop)
file(GLOB RB_RT_SOURCES CONFIGURE_DEPENDS server/rt/*.c)
add_library(rtbush_rt STATIC ${RB_RT_SOURCES})
target_include_directories(rtbush_rt PUBLIC server/rt)
target_link_libraries(rtbush_rt PUBLIC rtbush_base PkgConfig::JANSSON) # the timing report

# ---- programs ---------------------------------------------------------------------------------
file(GLOB RB_TOOL_SOURCES CONFIGURE_DEPENDS server/tools/*.c)
foreach(src ${RB_TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "_" "-" exe ${name})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE rtbush_car)
endforeach()

# ---- benchmarks -------------------------------------------------------------------------------
file(GLOB RB_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.c)
list(FILTER RB_BENCH_SOURCES EXCLUDE REGEX "bench_mujoco\\.c$")
foreach(src ${RB_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE server/tools)
  target_link_libraries(${name} PRIVATE rtbush_rt rtbush_car rtbush_whitebox PkgConfig::JANSSON)
endforeach()
# the paper car as MuJoCo MJCF (issue 18, docs/performance.md "MuJoCo on an MJCF model of the
# car"): the writer needs no MuJoCo (bench_mjcf, test_mjcf_car); bench_mujoco, which simulates it,
# is built only when Debian's libmujoco-dev is installed. Optional: nothing else needs it.
add_library(rtbush_mjcf STATIC bench/mjcf/mjcf_car.c)
target_include_directories(rtbush_mjcf PUBLIC bench)
target_link_libraries(rtbush_mjcf PUBLIC rtbush_car)
target_link_libraries(bench_mjcf PRIVATE rtbush_mjcf)
add_test(NAME test_mjcf_car COMMAND python3 ${CMAKE_SOURCE_DIR}/tests/test_mjcf_car.py
                                    $<TARGET_FILE:bench_mjcf> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_mjcf_car PROPERTIES TIMEOUT 60)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
  message(STATUS "MuJoCo found (${MUJOCO_LIBRARY}): building bench_mujoco")
  add_executable(bench_mujoco bench/bench_mujoco.c)
  target_include_directories(bench_mujoco PRIVATE ${MUJOCO_INCLUDE_DIR})
  target_link_libraries(bench_mujoco PRIVATE rtbush_mjcf rtbush_car ${MUJOCO_LIBRARY} m)
else()
  message(STATUS "MuJoCo not found (libmujoco-dev): bench_mujoco is not built")
endif()

# ---- tests: one cmocka program per module, tests/test_<module>.c -------------------------------
enable_testing()
file(GLOB RB_TEST_SOURCES CONFIGURE_DEPENDS tests/test_*.c)
foreach(src ${RB_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} tests/rb_test_util.c)
  target_include_directories(${name} PRIVATE tests)
  target_link_libraries(${name} PRIVATE rtbush_rt rtbush_car rtbush_whitebox PkgConfig::CMOCKA)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       ENVIRONMENT "RB_SOURCE_DIR=${CMAKE_SOURCE_DIR}" TIMEOUT 600)
endforeach()
target_link_libraries(test_msgs PRIVATE rtbush_msgs)
# the road library (server/road): its test, its tool and its bench
target_link_libraries(test_odr PRIVATE rtbush_road)
# test_lane_follow (linked in server/app): about 7 s alone in Release, 15 s beside other tests
set_tests_properties(test_lane_follow PROPERTIES LABELS slow)
target_link_libraries(rtbush-road PRIVATE rtbush_road PkgConfig::JANSSON)
target_link_libraries(bench_road PRIVATE rtbush_road)
add_test(NAME test_road_cli COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_road_cli.sh
                                    $<TARGET_FILE:rtbush-road>)
set_tests_properties(test_road_cli PROPERTIES TIMEOUT 60)
target_link_libraries(test_msgfields PRIVATE rtbush_msgfields)

# ---- authenticated control (server/auth, docs/security.md): key files, HMAC-SHA-256 envelopes
# and the replay window, one library for the server and every client that sends DRIVER_INPUT or
# SIM_CONTROL; rtbush-keygen. libsodium: Debian libsodium-dev (tools/deps.sh).
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
add_library(rtbush_auth STATIC server/auth/auth.c)
target_include_directories(rtbush_auth PUBLIC server/auth)
target_link_libraries(rtbush_auth PUBLIC rtbush_msgs rtbush_base PkgConfig::SODIUM)
add_executable(rtbush-keygen server/auth/rtbush_keygen.c)
target_link_libraries(rtbush-keygen PRIVATE rtbush_auth)
# test_auth (tests/test_*.c) links rtbush_server_core in server/app; the namespace test: a signed
# rtbush-replay drives a lockstep server, unsigned, replayed and wrong-key senders are rejected
# and counted on SIM_STATUS (read by auth_netns_status)
add_executable(auth_netns_status tests/auth_netns_status.c)
target_link_libraries(auth_netns_status PRIVATE rtbush_msgs)
add_test(NAME test_auth_netns
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_auth_netns.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_auth_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 120)
# STEERING_FEEDBACK at the tick rate from a server whose car has a steering system (issue 15)
add_test(NAME test_steering_netns
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_steering_netns.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_steering_netns PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 120)
# ---- end authenticated control ----
add_subdirectory(server/app)
add_subdirectory(clients)
# ---- reliability (issue 7: flood, soak, faults, log at SIGTERM, valgrind): tests/reliability ----
add_subdirectory(tests/reliability)
# ---- end reliability ---------------------------------------------------------------------------

# ---- rtbush-bushing (issue 8): bushing laws from rubber and geometry, server/rubber ------------
add_library(rtbush_rubber STATIC server/rubber/rubber.c)
target_include_directories(rtbush_rubber PUBLIC server/rubber)
target_link_libraries(rtbush_rubber PUBLIC ${M_LIBRARY})
target_link_libraries(rtbush-bushing PRIVATE rtbush_rubber)
target_link_libraries(test_rubber PRIVATE rtbush_rubber)
set_tests_properties(test_rubber PROPERTIES ENVIRONMENT
                     "RB_SOURCE_DIR=${CMAKE_SOURCE_DIR};RB_BUSHING_EXE=$<TARGET_FILE:rtbush-bushing>")
# ---- end rtbush-bushing ------------------------------------------------------------------------
# ---- the include walls between the layers (docs/architecture.md, tools/check_layers.py) -------
add_test(NAME test_layers COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_layers.sh)
set_tests_properties(test_layers PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
# and the compiler: a dependent's flags (compile_commands.json) cannot reach a private header
add_test(NAME test_layers_build
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_layers_build.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_layers_build PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
# the engine keeps no state of its own: no thread-local, no mutable file-scope variable, no cast
# to a non-const model pointer (issue 19 item 5, docs/architecture.md "Ownership inside the engine")
add_test(NAME test_engine_state COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_engine_state.sh)
set_tests_properties(test_engine_state PROPERTIES TIMEOUT 60)
# one error style for every YAML loader (issue 19): the same mistakes to model, scenario, server
# configuration, sweep, controls and track, the same message shape (tests/test_yaml_errors.sh)
add_test(NAME test_yaml_errors COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_yaml_errors.sh
                                       ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(test_yaml_errors PROPERTIES TIMEOUT 120)
# ---- rtbush-sweep (issue 8): parameter sweeps on GNU parallel / Slurm, docs/sweeps.md ----------
# (rtbush-sweep itself is built by the server/tools glob above)
add_test(NAME test_sweep COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_sweep.sh
                                 $<TARGET_FILE_DIR:rtbush-sweep>)
set_tests_properties(test_sweep PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS sweep)
# the same sweeps through a real sshd (openssh-server, on 127.0.0.1, started by the test) and on
# a real single-node Slurm (slurm-wlm + munge, started and stopped by the test; root only)
add_test(NAME test_sweep_ssh COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_sweep_ssh.sh
                                     $<TARGET_FILE_DIR:rtbush-sweep>)
set_tests_properties(test_sweep_ssh PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS "sweep;ssh")
add_test(NAME test_sweep_slurm COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_sweep_slurm.sh
                                       $<TARGET_FILE_DIR:rtbush-sweep>)
set_tests_properties(test_sweep_slurm PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "sweep;slurm")
# rtbush-batch's run parameters and summary keys (server/tools/rb_runparams.h): batch, sweep and
# docs/sweeps.md agree; the summary is valid JSON
add_test(NAME test_runparams COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_runparams.sh
                                     $<TARGET_FILE_DIR:rtbush-sweep>)
set_tests_properties(test_runparams PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS sweep)
# ---- end rtbush-sweep --------------------------------------------------------------------------
# ---- rtbush-handling (issue 13): the handling test suite, config/handling/, docs/handling.md ----
# The primitives are server/car/handling.c (in rtbush_car); the tool writes its results as JSON
# through jansson (Debian libjansson-dev, tools/deps.sh). test_handling (tests/test_*.c) is the
# quick subset on the ideal car; handling_quick_bushing runs the same assertions on the bushing
# and compliant variants (stable since RB3 was sized for the trailing arm, issue 13 item 1).
target_link_libraries(rtbush-handling PRIVATE PkgConfig::JANSSON)
# rtbush-batch's --summary-json goes through jansson too (issue 14)
target_link_libraries(rtbush-batch PRIVATE PkgConfig::JANSSON)
# and rtbush-sweep reads it with jansson
target_link_libraries(rtbush-sweep PRIVATE PkgConfig::JANSSON)
add_test(NAME handling_quick_bushing COMMAND test_handling bushing compliant)
set_tests_properties(handling_quick_bushing PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     ENVIRONMENT "RB_SOURCE_DIR=${CMAKE_SOURCE_DIR}" TIMEOUT 600
                     LABELS "handling;bushing")
set_tests_properties(test_handling PROPERTIES LABELS "handling")
# the paper's car on the Magic Formula 6.1 tire (issue 15, docs/vehicle.md "Tire: Magic Formula
# 6.1"): straight running, step steer and constant radius within the bounds of config/handling/mf61
add_test(NAME handling_mf61 COMMAND rtbush-handling -q --out ${CMAKE_BINARY_DIR}/handling-mf61
                                    config/handling/mf61/)
set_tests_properties(handling_mf61 PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 120
                     LABELS "handling;tire")
# and its scenario (the paper's lane-change inputs at 90 km/h) runs in rtbush-batch without a warning
add_test(NAME batch_mf61 COMMAND sh -c "$0 config/scenarios/mf61_lane_change_90.yaml | grep -q '^warnings: 0;'"
                                 $<TARGET_FILE:rtbush-batch>)
set_tests_properties(batch_mf61 PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 120
                     LABELS "tire")
add_test(NAME test_handling_cli COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_handling_cli.sh
                                        $<TARGET_FILE:rtbush-handling>)
set_tests_properties(test_handling_cli PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     TIMEOUT 300 LABELS "handling")
# ---- end rtbush-handling -----------------------------------------------------------------------
# libFuzzer targets (RB_FUZZ=ON) or their corpus replays as ctest tests (fuzz/CMakeLists.txt)
if(EXISTS ${CMAKE_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
# ---- issue 14: log tools on damaged logs, full disks, FIFOs (tests/io) ------------------------
add_test(NAME test_log_damage
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/io/test_log_damage.sh $<TARGET_FILE:rtbush-replay>
                 $<TARGET_FILE:rtbush-log2csv> $<TARGET_FILE:rtbush-logsum>
                 $<TARGET_FILE:test_replay_lockstep>)
set_tests_properties(test_log_damage PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 180)
add_test(NAME test_full_disk
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/io/test_full_disk.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_full_disk PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                     SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME test_cli_files
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/io/test_cli_files.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_cli_files PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 300)
# ---- the one command-line vocabulary (docs/cli.md, server/base/rb_opt.h): every program --------
add_test(NAME test_cli_vocabulary
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_cli_vocabulary.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_cli_vocabulary PROPERTIES TIMEOUT 120)
# ---- issue 14/19: the one command-line vocabulary in the server, csvpub, logsum, keygen and the
# benchmarks (rb_opt), their JSON through jansson (tests/test_cli_app.sh) --------------------------
add_test(NAME test_cli_app COMMAND bash ${CMAKE_SOURCE_DIR}/tests/test_cli_app.sh ${CMAKE_BINARY_DIR})
set_tests_properties(test_cli_app PROPERTIES WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 300)
# ---- the label `slow`: tests that run long simulations of code the faster tests also run --------
# make test runs them; make test-sanitize leaves them out (ctest -LE slow): under ASan/UBSan they
# took 10.5 of the pass's 24 CPU minutes, and what they run (the car's tick, rtbush-batch,
# rtbush-handling, rtbush-sweep's batches) the sanitizers see in test_car, test_handling_cli,
# test_runparams, test_replay_lockstep and the fuzz replays (the 60 s soak is labelled so in
# tests/reliability: its memory is checked under valgrind in make test).
set_property(TEST test_lowspeed test_straight test_handling handling_quick_bushing handling_mf61
                  test_sweep test_sweep_ssh test_sweep_slurm APPEND PROPERTY LABELS slow)

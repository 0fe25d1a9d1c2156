# fuzz/: libFuzzer targets (fuzz/README.md). Each fuzz/fuzz_<name>.c defines
# LLVMFuzzerTestOneInput (and LLVMFuzzerInitialize where it needs set-up).
#   RB_FUZZ=ON (clang; make fuzz, build-fuzz/): fuzz_<name>, linked with -fsanitize=fuzzer; the
#     whole tree is instrumented for coverage (top-level CMakeLists.txt).
#   otherwise (gcc; make test, make test-sanitize): fuzz_<name>_replay, the same source with
#     replay_main.c, and a ctest test fuzz_<name> that runs it over fuzz/corpus/<name>/ and
#     fuzz/regress/<name>/ (the crashers found so far): a regression test of every input.
set(RB_FUZZ_TARGETS model scenario server_config server_msgs inputs_csv replay_log controls track msgs rx_datagram handling xodr crg)
# rtbush-web's frames and BUSHING_LOADS decoder (clients/web/web_msg.c): only with libwebsockets
if(TARGET rtbush_webmsg)
  list(APPEND RB_FUZZ_TARGETS web_msg)
endif()
# the list as configured, for tools/fuzz.sh (which targets this tree can build)
string(REPLACE ";" " " rb_fuzz_list "${RB_FUZZ_TARGETS}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/targets.txt "${rb_fuzz_list}\n")

add_library(rtbush_fuzz_util STATIC fuzz_util.c)
target_include_directories(rtbush_fuzz_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rtbush_fuzz_util PUBLIC rtbush_car rtbush_whitebox) # white-box

foreach(name ${RB_FUZZ_TARGETS})
  set(srcs fuzz_${name}.c)
  if(name STREQUAL "controls") # rtbush-drive builds controls.c into its program, not a library
    list(APPEND srcs ${CMAKE_SOURCE_DIR}/clients/drive/controls.c)
  endif()
  if(RB_FUZZ)
    set(exe fuzz_${name})
    add_executable(${exe} ${srcs})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe fuzz_${name}_replay)
    add_executable(${exe} ${srcs} replay_main.c)
    add_test(NAME fuzz_${name}
             COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regress/${name})
    # RB_FUZZ_FRESH: fuzz_server_msgs opens a new server for each input (reproducible files)
    set_tests_properties(fuzz_${name} PROPERTIES TIMEOUT 120 LABELS fuzz ENVIRONMENT "RB_FUZZ_FRESH=1")
  endif()
  target_link_libraries(${exe} PRIVATE rtbush_fuzz_util)
  if(name STREQUAL "rx_datagram") # the server's udpm framing (server/app/rx.c)
    target_link_libraries(${exe} PRIVATE rtbush_server_core)
  elseif(name STREQUAL "server_config" OR name STREQUAL "server_msgs")
    target_link_libraries(${exe} PRIVATE rtbush_server_core)
    target_compile_definitions(${exe} PRIVATE RB_FUZZ_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  elseif(name STREQUAL "inputs_csv" OR name STREQUAL "replay_log")
    target_link_libraries(${exe} PRIVATE rtbush_replay)
  elseif(name STREQUAL "controls")
    target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR}/clients/drive)
    target_link_libraries(${exe} PRIVATE rtbush_car m)
  elseif(name STREQUAL "track")
    target_link_libraries(${exe} PRIVATE rtbush_driver_model)
  elseif(name STREQUAL "xodr" OR name STREQUAL "crg") # the road library (server/road)
    target_link_libraries(${exe} PRIVATE rtbush_road)
  elseif(name STREQUAL "web_msg")
    target_link_libraries(${exe} PRIVATE rtbush_webmsg)
  elseif(name STREQUAL "msgs") # the checked decoders (rtbush_msgs) and the verifiers
    target_link_libraries(${exe} PRIVATE rtbush_auth)
  endif()
endforeach()

# The encoded-message seeds of fuzz/corpus (server_msgs, replay_log, msgs): run by hand,
# fuzz_make_seeds fuzz/ (the output is committed). rtbush_auth: the signed msgs seeds.
if(NOT RB_FUZZ)
  add_executable(fuzz_make_seeds make_seeds.c)
  target_link_libraries(fuzz_make_seeds PRIVATE rtbush_msgs rtbush_auth)
endif()

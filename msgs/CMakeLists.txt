# msgs/: the LCM types of package rtbush (msgs/rtbush/<type>.lcm, one type per file, the file
# named after the type), generated at build time by lcm-gen into the build directory:
#   rtbush_msgs      static C library; #include "rtbush_<type>.h" (the include directory is
#                    exported), links lcm; with rb_msgcheck.c/.h, the checked decoders of the
#                    types with strings (use them on any bytes from the bus or a log)
#   rtbush_msgfields static C library; rb_msgfields.h: every field of every type as a table
#                    that gen_fields.py (python3) writes at build time, and a walker over it
#   rtbush_msgs.jar  the same types for Java, so that lcm-spy decodes the bus; built only when
#                    javac, jar and lcm.jar (Debian: liblcm-java) are found
# and test_msgs_udpm: tests/test_msgs.c's udpm round trip, inside tools/netns.sh;
# test_msgfields_gen: gen_fields.py's refusals.
# Included by the top-level CMakeLists.txt with add_subdirectory(msgs).

find_program(LCM_GEN lcm-gen REQUIRED)
# Not pkg-config: Debian's lcm.pc requires glib-2.0's development files, which lcm's headers and
# the generated code do not need.
find_path(LCM_INCLUDE_DIR lcm/lcm.h REQUIRED)
find_library(LCM_LIBRARY lcm REQUIRED)

file(GLOB RB_MSG_DEFS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rtbush/*.lcm)
set(RB_MSG_C_DIR ${CMAKE_CURRENT_BINARY_DIR}/c)
set(RB_MSG_JAVA_DIR ${CMAKE_CURRENT_BINARY_DIR}/java)
file(MAKE_DIRECTORY ${RB_MSG_C_DIR} ${RB_MSG_JAVA_DIR})
set(RB_MSG_C_FILES "")
set(RB_MSG_JAVA_FILES "")
foreach(def ${RB_MSG_DEFS})
  get_filename_component(type ${def} NAME_WE)
  # lcm-gen names its outputs after the struct: make a mismatch a clear configure error.
  file(STRINGS ${def} _struct REGEX "^[ \t]*struct[ \t]+${type}([ \t{]|$)")
  if(NOT _struct)
    message(FATAL_ERROR "${def}: expected `struct ${type}` (one type per file, file named after it)")
  endif()
  set(c ${RB_MSG_C_DIR}/rtbush_${type}.c)
  set(h ${RB_MSG_C_DIR}/rtbush_${type}.h)
  add_custom_command(OUTPUT ${c} ${h}
                     COMMAND ${LCM_GEN} -c --c-cpath ${RB_MSG_C_DIR} --c-hpath ${RB_MSG_C_DIR} ${def}
                     DEPENDS ${def} COMMENT "lcm-gen -c rtbush/${type}.lcm" VERBATIM)
  set(java ${RB_MSG_JAVA_DIR}/rtbush/${type}.java)
  add_custom_command(OUTPUT ${java}
                     COMMAND ${LCM_GEN} -j --jpath ${RB_MSG_JAVA_DIR} ${def}
                     DEPENDS ${def} COMMENT "lcm-gen -j rtbush/${type}.lcm" VERBATIM)
  list(APPEND RB_MSG_C_FILES ${c} ${h})
  list(APPEND RB_MSG_JAVA_FILES ${java})
endforeach()

# rb_msgcheck.c: the checked decoders of the types with strings (rb_msgcheck.h), exported with
# the generated headers
add_library(rtbush_msgs STATIC ${RB_MSG_C_FILES} rb_msgcheck.c)
target_include_directories(rtbush_msgs PUBLIC ${RB_MSG_C_DIR} ${CMAKE_CURRENT_SOURCE_DIR}
                                              ${LCM_INCLUDE_DIR})
target_link_libraries(rtbush_msgs PUBLIC ${LCM_LIBRARY})
# Generated code: the fixed-size types' array helpers ignore some parameters. Local to it.
target_compile_options(rtbush_msgs PRIVATE -Wno-unused-parameter)

# ---- rtbush_msgfields: every field of every type, as a table (rb_msgfields.h) -----------------
# gen_fields.py reads the .lcm files through lcm-gen's own parser (lcm-gen -d) and writes the
# table of fields (offsetof in the lcm-gen structs, kinds, dimensions, length fields) with a
# _Static_assert per field against lcm-gen's struct; rb_msgfields.c walks a decoded message by
# it. rtbush-log2csv's columns and rtbush-monitor's field dumps come from it (msgs/README.md).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(RB_MSGS_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "msgs/")
set(RB_PYTHON3 ${Python3_EXECUTABLE} CACHE INTERNAL "python3, for gen_fields.py")
# rb_msgfields_gen(NAME DEFS FILE.lcm... MSGS LIB MSGCHECK HEADER [OMIT TYPE.FIELD]): the library
# NAME, the table of the types in DEFS (their lcm-gen C in the library LIB, their checked
# decoders declared in HEADER) and rb_msgfields.c, the table generated as ${NAME}.c and
# rb_msgfields_types.h in the caller's build folder ${NAME}/. OMIT: leaves a field out and the
# layout checks off, for test_msgfields_log2csv's negative control only.
function(rb_msgfields_gen name)
  cmake_parse_arguments(G "" "OMIT;MSGS;MSGCHECK" "DEFS" ${ARGN})
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/${name})
  file(MAKE_DIRECTORY ${dir})
  set(omit "")
  if(G_OMIT)
    set(omit --omit ${G_OMIT} --no-layout-check)
  endif()
  set(gen ${RB_MSGS_SOURCE_DIR}/gen_fields.py)
  add_custom_command(OUTPUT ${dir}/${name}.c ${dir}/rb_msgfields_types.h
                     COMMAND ${RB_PYTHON3} ${gen} --lcm-gen ${LCM_GEN}
                             --msgcheck ${G_MSGCHECK} --out-c ${dir}/${name}.c
                             --out-h ${dir}/rb_msgfields_types.h ${omit} ${G_DEFS}
                     DEPENDS ${gen} ${G_DEFS} ${G_MSGCHECK}
                     COMMENT "gen_fields.py: ${name}.c ${omit}" VERBATIM)
  add_library(${name} STATIC ${dir}/${name}.c ${RB_MSGS_SOURCE_DIR}/rb_msgfields.c)
  target_include_directories(${name} PUBLIC ${dir} ${RB_MSGS_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${G_MSGS})
endfunction()
rb_msgfields_gen(rtbush_msgfields DEFS ${RB_MSG_DEFS} MSGS rtbush_msgs
                 MSGCHECK ${CMAKE_CURRENT_SOURCE_DIR}/rb_msgcheck.h)

# gen_fields.py refuses what it does not know, loudly, and a table with a field left out does not
# compile (tests/test_msgfields.py gen; test_msgfields_log2csv is in clients/replay)
add_test(NAME test_msgfields_gen
         COMMAND ${RB_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/test_msgfields.py gen --lcm-gen ${LCM_GEN}
                 --cc ${CMAKE_C_COMPILER} --include ${RB_MSG_C_DIR}
                 --include ${CMAKE_CURRENT_SOURCE_DIR} --include ${LCM_INCLUDE_DIR})
set_tests_properties(test_msgfields_gen PROPERTIES TIMEOUT 60)

# ---- rtbush_msgs.jar, for lcm-spy -------------------------------------------------------------
option(RB_MSGS_JAR "Build build/msgs/rtbush_msgs.jar (the types for lcm-spy) when Java is found" ON)
if(RB_MSGS_JAR)
  find_package(Java QUIET COMPONENTS Development)
  pkg_get_variable(_lcm_java_classpath lcm-java classpath)
  if(_lcm_java_classpath AND EXISTS "${_lcm_java_classpath}")
    set(LCM_JAR ${_lcm_java_classpath} CACHE FILEPATH "lcm.jar (liblcm-java)")
  else()
    find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java)
  endif()
  if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
    set(classes ${CMAKE_CURRENT_BINARY_DIR}/classes)
    set(jar ${CMAKE_CURRENT_BINARY_DIR}/rtbush_msgs.jar)
    add_custom_command(OUTPUT ${jar}
                       COMMAND ${CMAKE_COMMAND} -E rm -rf ${classes}
                       COMMAND ${CMAKE_COMMAND} -E make_directory ${classes}
                       COMMAND ${Java_JAVAC_EXECUTABLE} -encoding UTF-8 -cp ${LCM_JAR} -d ${classes}
                               ${RB_MSG_JAVA_FILES}
                       COMMAND ${Java_JAR_EXECUTABLE} cf ${jar} -C ${classes} .
                       DEPENDS ${RB_MSG_JAVA_FILES} COMMENT "javac, jar: rtbush_msgs.jar" VERBATIM)
    add_custom_target(rtbush_msgs_jar ALL DEPENDS ${jar})
    message(STATUS "rtbush_msgs.jar: ${jar} (CLASSPATH=${jar} lcm-spy, see msgs/README.md)")
  else()
    message(STATUS "rtbush_msgs.jar not built, lcm-spy will not decode rtbush types: needs javac "
                   "and jar (a JDK) and lcm.jar (Debian: liblcm-java); "
                   "javac='${Java_JAVAC_EXECUTABLE}' jar='${Java_JAR_EXECUTABLE}' lcm.jar='${LCM_JAR}'")
  endif()
endif()

# ---- udpm round trip in a private network namespace --------------------------------------------
# test_msgs is made by the top-level tests/test_*.c loop; 77 (skip) when no namespace can be made.
# enable_testing() here too: add_test is ignored in a directory added before the top level's.
enable_testing()
add_test(NAME test_msgs_udpm COMMAND ${PROJECT_SOURCE_DIR}/tools/netns.sh $<TARGET_FILE:test_msgs> --udpm)
set_tests_properties(test_msgs_udpm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

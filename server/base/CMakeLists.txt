# server/base: what every layer shares and nothing else (docs/architecture.md): rb_base.h
# (rb_error with file:line:col, RB_ASSERT), rb_pchip.h (the PCHIP interpolant the laws, the road
# profile and its drawing share), rb_opt.h (the one command-line vocabulary: the
# table-driven getopt_long parser, exit codes, --help and --version), and the build's version.
# No dependency but libc and libm.
# rb_version.h (RB_VERSION from project(), RB_GIT_COMMIT from git at build time): rb_version()
# and rb_git_commit() give it to everyone (rtbush-* --version, SIM_STATUS.server_version).
set(RB_VERSION_DIR ${CMAKE_CURRENT_BINARY_DIR}/version)
add_custom_target(rb_version
                  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}
                          -DOUT=${RB_VERSION_DIR}/rb_version.h -DVERSION=${PROJECT_VERSION}
                          -P ${CMAKE_SOURCE_DIR}/cmake/rb_version.cmake
                  BYPRODUCTS ${RB_VERSION_DIR}/rb_version.h
                  COMMENT "rb_version.h" VERBATIM)
add_library(rtbush_base STATIC error.c opt.c clock.c pchip.c)
add_dependencies(rtbush_base rb_version)
target_include_directories(rtbush_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${RB_VERSION_DIR})
target_link_libraries(rtbush_base PUBLIC ${M_LIBRARY})

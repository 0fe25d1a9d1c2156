# clients/web: rtbush-web, the browser cockpit's bridge (libwebsockets, Debian
# libwebsockets-dev) and the web app in app/ (three.js, bundled at build time with esbuild from
# app/node_modules, installed by `npm ci` from the pinned package-lock.json: make web-deps).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LWS IMPORTED_TARGET libwebsockets)
find_package(Threads REQUIRED)
if(NOT LWS_FOUND)
  message(WARNING "libwebsockets not found (Debian: libwebsockets-dev): rtbush-web not built")
  return()
endif()

set(RB_WEB_OUT ${CMAKE_BINARY_DIR}/web)
add_library(rtbush_webmsg STATIC web_msg.c)
target_include_directories(rtbush_webmsg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rtbush_webmsg PUBLIC rtbush_msgs rtbush_msgfields m)

# the road the page draws (web_road.h): OpenDRIVE through server/road, the engine's YAML road
# description re-evaluated here (test_web_road checks it against the engine's)
add_library(rtbush_webroad STATIC web_road.c)
target_include_directories(rtbush_webroad PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rtbush_webroad PUBLIC rtbush_base rtbush_road rtbush_yaml m)

add_executable(rtbush-web rtbush_web.c)
target_compile_definitions(rtbush-web PRIVATE RB_WEB_DIR="${RB_WEB_OUT}")
target_link_libraries(rtbush-web PRIVATE rtbush_webmsg rtbush_webroad rtbush_auth rtbush_yaml rtbush_scenario rtbush_cli
                      PkgConfig::LWS PkgConfig::JANSSON Threads::Threads)

# The web app, bundled into ${RB_WEB_OUT} (index.html, cockpit.css, cockpit.js) by esbuild from
# app/node_modules: offline once `npm ci` has run (make web-deps). Without node or without
# node_modules the app is not built (a message says why) and its browser tests skip (77).
set(RB_WEB_APP ${CMAKE_CURRENT_SOURCE_DIR}/app)
find_program(NODE_EXE node)
if(NODE_EXE AND EXISTS ${RB_WEB_APP}/node_modules/.bin/esbuild)
  file(GLOB RB_WEB_SRC CONFIGURE_DEPENDS ${RB_WEB_APP}/src/*.js)
  add_custom_command(
    OUTPUT ${RB_WEB_OUT}/cockpit.js ${RB_WEB_OUT}/index.html ${RB_WEB_OUT}/cockpit.css
    COMMAND ${CMAKE_COMMAND} -E make_directory ${RB_WEB_OUT}
    COMMAND ${CMAKE_COMMAND} -E copy ${RB_WEB_APP}/index.html ${RB_WEB_APP}/cockpit.css ${RB_WEB_OUT}/
    COMMAND ${RB_WEB_APP}/node_modules/.bin/esbuild ${RB_WEB_APP}/src/main.js
            --bundle --minify --format=esm --log-level=warning --outfile=${RB_WEB_OUT}/cockpit.js
    DEPENDS ${RB_WEB_SRC} ${RB_WEB_APP}/index.html ${RB_WEB_APP}/cockpit.css
            ${RB_WEB_APP}/package-lock.json
    WORKING_DIRECTORY ${RB_WEB_APP}
    COMMENT "esbuild: the cockpit web app into ${RB_WEB_OUT}" VERBATIM)
  add_custom_target(rtbush_webapp ALL DEPENDS ${RB_WEB_OUT}/cockpit.js)
  set(RB_WEBAPP_BUILT 1)
else()
  message(STATUS "cockpit web app not built: ${RB_WEB_APP}/node_modules missing (make web-deps "
                 "runs npm ci) or node not found; its browser tests will skip")
  set(RB_WEBAPP_BUILT 0)
endif()

# The bridge against a real server in the private namespace (test_web_netns.sh, check_bridge.py,
# wsclient.py: ten clients, a stalled client, malformed and oversized frames, input refused
# without --allow-input and steering the car with it; signed input to a server with a key).
add_test(NAME test_web_netns
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_web_netns.sh $<TARGET_FILE:rtbush-server>
                 $<TARGET_FILE:rtbush-web> $<TARGET_FILE:rtbush-monitor>
                 $<TARGET_FILE:rtbush-keygen>)
set_tests_properties(test_web_netns PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 RUN_SERIAL ON)

# The page in headless chromium against the bridge and a real server (test_browser_netns.sh,
# test_browser.mjs, check_browser.py); skipped (77) without node, chromium or the npm packages.
add_test(NAME test_browser_netns
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_browser_netns.sh $<TARGET_FILE:rtbush-server>
                 $<TARGET_FILE:rtbush-web> $<TARGET_FILE:rtbush-monitor>
                 $<TARGET_FILE:rtbush-log2csv> ${CMAKE_BINARY_DIR} $<TARGET_FILE:rtbush-road>)
# About 25 s on a quiet machine; 55 s with the load of a shared 2-core box (chromium start-up and
# SwiftShader shader compilation dominate): label browser, ctest -LE browser leaves it out.
set_tests_properties(test_browser_netns PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL ON
                     LABELS browser)

# web_msg.c against lcm-gen's encoder and the build's field table (no network).
add_executable(test_web_msg test_web_msg.c)
target_link_libraries(test_web_msg PRIVATE rtbush_webmsg)
add_test(NAME test_web_msg COMMAND test_web_msg)

# the road the page draws (web_road.c) against the engine's road heights and the road library
add_executable(test_web_road test_web_road.c)
target_link_libraries(test_web_road PRIVATE rtbush_webroad rtbush_load rtbush_engine
                      PkgConfig::JANSSON)
add_test(NAME test_web_road COMMAND test_web_road ${PROJECT_SOURCE_DIR}/config
                                    ${CMAKE_CURRENT_SOURCE_DIR}/testdata)

# an LD_PRELOAD allocation counter for the bridge (tools/web_alloc.sh; a development tool)
add_library(rtbush_alloccount MODULE alloc_count.c)
set_target_properties(rtbush_alloccount PROPERTIES PREFIX "lib" OUTPUT_NAME rtbush_alloccount)
# the bridge's allocations per WebSocket frame in steady state, counted by that preload, in any
# thread: none (libwebsockets had cut every frame to the protocol's 64-byte rx buffer and
# buffered the rest with an allocation, one a frame, until tx_packet_size was set; SIM_STATUS's
# decoder allocated five strings a message until it was decoded only when it changes); skipped
# (77) under a sanitizer build
add_test(NAME test_web_alloc COMMAND ${CMAKE_COMMAND} -E env RB_ALLOC_MAX=0.01
                                     bash ${PROJECT_SOURCE_DIR}/tools/web_alloc.sh ${CMAKE_BINARY_DIR} 3)
set_tests_properties(test_web_alloc PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 RUN_SERIAL ON)

# the live view and replay: a web page served from web/, fed through the public experiment API
find_package(PkgConfig REQUIRED)
pkg_check_modules(httplib REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(vrl_viewer live_view.cpp run_view.cpp study_view.cpp recorder.cpp replay.cpp http_server.cpp)
add_library(vrl::viewer ALIAS vrl_viewer)
target_link_libraries(vrl_viewer PUBLIC vrl::experiment PRIVATE PkgConfig::httplib Threads::Threads)

vrl_test(viewer_test UNITY test/seqlock_test.cpp test/viewer_test.cpp test/study_view_test.cpp test/http_server_test.cpp LIBS vrl::viewer PkgConfig::httplib)

# the page in a real browser, and many clients against a run; need node, web/node_modules
# (scripts/setup.sh) and Debian's chromium
if(VRL_BUILD_TESTS)
  find_program(NODE node)
  if(NODE)
    set(web ${PROJECT_SOURCE_DIR}/web)
    add_test(NAME viewer.browser COMMAND ${NODE} ${web}/test/live.test.mjs
             --vrl $<TARGET_FILE:vrl> --out ${CMAKE_BINARY_DIR}/viewer-test
             --screenshot ${CMAKE_BINARY_DIR}/viewer-screenshot.png)
    add_test(NAME viewer.load COMMAND ${NODE} ${web}/test/load.test.mjs
             --vrl $<TARGET_FILE:vrl> --out ${CMAKE_BINARY_DIR}/viewer-load)
    add_test(NAME viewer.browser_study COMMAND ${NODE} ${web}/test/study.test.mjs
             --vrl $<TARGET_FILE:vrl> --out ${CMAKE_BINARY_DIR}/viewer-study-test
             --screenshot ${CMAKE_BINARY_DIR}/viewer-study-screenshot.png)
    set_tests_properties(viewer.browser viewer.load viewer.browser_study PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
  else()
    message(WARNING "node not found: the viewer's browser tests are not registered (run scripts/setup.sh)")
  endif()
endif()

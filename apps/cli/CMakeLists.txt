add_executable(vrl main.cpp progress.cpp stop.cpp cmd_learn.cpp cmd_config.cpp cmd_study.cpp
  cmd_node.cpp cmd_up.cpp cmd_keygen.cpp cmd_view.cpp)
target_link_libraries(vrl PRIVATE vrl::experiment vrl::viewer vrl::net CLI11::CLI11)
set_target_properties(vrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

if(VRL_BUILD_TESTS)
  set(expect ${CMAKE_CURRENT_SOURCE_DIR}/test/expect_fail.sh)
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/test/data)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/test-out)
  # one line per case: bad input exits non-zero with a message naming the problem
  add_test(NAME cli.unknown_key COMMAND ${expect} "unknown key\\(s\\): learner.gama" $<TARGET_FILE:vrl> learn --config ${data}/unknown_key.toml --out ${out}/a)
  add_test(NAME cli.ill_typed COMMAND ${expect} "key 'run.max_trials' must be an integer, got a string" $<TARGET_FILE:vrl> learn --config ${data}/ill_typed.toml --out ${out}/b)
  add_test(NAME cli.out_of_range COMMAND ${expect} "learner.lambda must be in \\[0, 1\\] \\(got 2\\)" $<TARGET_FILE:vrl> learn --set learner.lambda=2 --out ${out}/c)
  add_test(NAME cli.malformed COMMAND ${expect} "malformed.toml:2:[0-9]+: malformed TOML" $<TARGET_FILE:vrl> learn --config ${data}/malformed.toml --out ${out}/d)
  add_test(NAME cli.missing_config COMMAND ${expect} "File does not exist" $<TARGET_FILE:vrl> learn --config ${data}/absent.toml --out ${out}/e)
  add_test(NAME cli.bad_model COMMAND ${expect} "model file '.*not_a_model.vrlm': not a vrl model file" $<TARGET_FILE:vrl> learn --init ${data}/not_a_model.vrlm --out ${out}/f)
  add_test(NAME cli.unwritable_out COMMAND ${expect} "output folder '.*/sub': cannot create it" $<TARGET_FILE:vrl> learn --max-trials 1 --out ${data}/unknown_key.toml/sub)
  add_test(NAME cli.study_view_speed COMMAND ${expect} "--view-speed must be >= 0 \\(got -1\\)" $<TARGET_FILE:vrl> study table1 --view --view-speed -1 --out ${out}/h)
  add_test(NAME cli.learn_view_speed COMMAND ${expect} "--view-speed must be >= 0 \\(got -1\\)" $<TARGET_FILE:vrl> learn --view --view-speed -1 --out ${out}/i)
  # the networked set's view: nothing to show without a learner, no pacing on the realtime clock,
  # and no pace so slow that the robot's watchdog stops the arm between set points
  add_test(NAME cli.up_view_needs_out COMMAND ${expect} "--view needs --out: without it only the nodes run" $<TARGET_FILE:vrl> up --view)
  add_test(NAME cli.up_view_realtime COMMAND ${expect} "--view-speed 2 cannot apply with net.clock = \"realtime\"" $<TARGET_FILE:vrl> up --view --view-speed 2 --set net.clock=\"realtime\" --out ${out}/j)
  add_test(NAME cli.node_view_watchdog COMMAND ${expect} "--view-speed 0.01 would leave 2 s between set points, too close to the robot's watchdog \\(net.watchdog_s = 0.5 s\\): use 0 \\(unpaced\\) or at least 0.08" $<TARGET_FILE:vrl> node learner --env virtual --view --view-speed 0.01 --out ${out}/k)
  set_tests_properties(cli.up_view_needs_out cli.up_view_realtime cli.node_view_watchdog PROPERTIES TIMEOUT 30)
  # the command on a terminal: line widths, Ctrl-C, warnings (test/terminal_test.py); Debian's python3
  foreach(_case progress study sigint sigterm init)
    add_test(NAME cli.terminal.${_case} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/terminal_test.py ${_case} $<TARGET_FILE:vrl>)
    set_tests_properties(cli.terminal.${_case} PROPERTIES TIMEOUT 240)
  endforeach()
  add_test(NAME cli.bad_set COMMAND ${expect} "--set 'oops': expected key=value" $<TARGET_FILE:vrl> learn --set oops --out ${out}/g)
endif()

add_executable(vrl main.cpp progress.cpp cmd_learn.cpp cmd_config.cpp cmd_study.cpp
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
  add_test(NAME cli.bad_set COMMAND ${expect} "--set 'oops': expected key=value" $<TARGET_FILE:vrl> learn --set oops --out ${out}/g)
endif()

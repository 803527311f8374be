add_executable(vrl main.cpp progress.cpp stop.cpp cmd_learn.cpp cmd_config.cpp cmd_study.cpp
  cmd_node.cpp cmd_up.cpp cmd_keygen.cpp cmd_view.cpp cmd_sweep.cpp cmd_fit_servo.cpp)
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
  add_test(NAME cli.version COMMAND sh -c "$<TARGET_FILE:vrl> --version | grep -E '^vrl [0-9]+\\.[0-9]+\\.[0-9]+.*-ffp-contract=off'")
  add_test(NAME cli.sweep_bad_cell COMMAND ${expect} "sweep: cell 'learner.lambda=2': config: learner.lambda must be in \\[0, 1\\] \\(got 2\\)" $<TARGET_FILE:vrl> sweep --set learner.lambda=0.5,2 --out ${out}/l)
  add_test(NAME cli.sweep_bad_stage COMMAND ${expect} "sweep: stage 'moon' is not one of sim, virtual, real" $<TARGET_FILE:vrl> sweep --chain sim,moon --out ${out}/m)
  add_test(NAME cli.task_bad_plan COMMAND ${expect} "task: the plan '.*unknown_key.toml' is not a vrl plan" $<TARGET_FILE:vrl> task --plan ${data}/unknown_key.toml --index 0)
  # --engine slurm against stand-ins for sbatch and squeue, then against a real one-node cluster
  # (scripts/slurm-local.sh; skipped without root or Slurm)
  add_test(NAME cli.slurm_engine COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/slurm_test.sh fake $<TARGET_FILE:vrl>)
  add_test(NAME cli.slurm_cluster COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/slurm_test.sh cluster $<TARGET_FILE:vrl>)
  set_tests_properties(cli.slurm_engine cli.slurm_cluster PROPERTIES TIMEOUT 300)
  set_tests_properties(cli.slurm_cluster PROPERTIES SKIP_RETURN_CODE 77)
  # the command on a terminal: line widths, Ctrl-C, warnings (test/terminal_test.py); Debian's python3
  foreach(_case progress study sigint sigterm init)
    add_test(NAME cli.terminal.${_case} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/terminal_test.py ${_case} $<TARGET_FILE:vrl>)
    set_tests_properties(cli.terminal.${_case} PROPERTIES TIMEOUT 240)
  endforeach()
  # numbers are checked, never replaced: a cap of 0, a negative seed, one past int64
  add_test(NAME cli.max_trials_zero COMMAND ${expect} --rc 2 "--max-trials: must be in \\[1, 2147483647\\] \\(got 0\\)" $<TARGET_FILE:vrl> learn --max-trials 0 --out ${out}/l)
  add_test(NAME cli.seed_negative COMMAND ${expect} --rc 2 "--seed: must be in \\[0, 9223372036854775807\\] \\(got -1\\)" $<TARGET_FILE:vrl> learn --seed -1 --out ${out}/m)
  add_test(NAME cli.seed_past_int64 COMMAND ${expect} --rc 2 "--seed: must be in .* \\(got 9223372036854775808\\)" $<TARGET_FILE:vrl> learn --seed 9223372036854775808 --out ${out}/n)
  add_test(NAME cli.study_max_trials_negative COMMAND ${expect} --rc 2 "--max-trials: must be in \\[1, " $<TARGET_FILE:vrl> study table1 --max-trials -3 --out ${out}/o)
  add_test(NAME cli.first_seed_negative COMMAND ${expect} --rc 2 "--first-seed: must be in \\[0, " $<TARGET_FILE:vrl> study table1 --first-seed -5 --out ${out}/p)
  add_test(NAME cli.jobs_huge COMMAND ${expect} --rc 2 "--jobs: must be in \\[0, 1024\\] \\(got 100000\\)" $<TARGET_FILE:vrl> study table1 --jobs 100000 --out ${out}/q)
  # CLI11's own errors are bad usage too: exit 2, as for every other bad input
  add_test(NAME cli.unknown_option COMMAND ${expect} --rc 2 "--bogus" $<TARGET_FILE:vrl> learn --bogus --out ${out}/r)
  # an initial model that is no regular file is named as such before it is opened or read
  add_test(NAME cli.init_folder COMMAND ${expect} --rc 2 "model file '/tmp': is a folder, not a model file" $<TARGET_FILE:vrl> learn --init /tmp --out ${out}/s)
  add_test(NAME cli.init_device COMMAND ${expect} --rc 2 "model file '/dev/zero': not a regular file" $<TARGET_FILE:vrl> learn --init /dev/zero --out ${out}/t)
  # a run folder's files: one run per folder, checked writes, keys never overwritten
  foreach(_case learn_out_reuse learn_disk_full study_out_reuse study_disk_full keygen up_reused_out up_disk_full)
    add_test(NAME cli.run_files.${_case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run_files.sh ${_case} $<TARGET_FILE:vrl>)
    set_tests_properties(cli.run_files.${_case} PROPERTIES TIMEOUT 120)
  endforeach()
  # vrl fit-servo: a run on the stand-in fitted back, its fragment used as a config, --out kept
  add_test(NAME cli.fit_servo COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/fit_servo.sh $<TARGET_FILE:vrl>)
  set_tests_properties(cli.fit_servo PROPERTIES TIMEOUT 120)
  add_test(NAME cli.fit_servo_not_a_run COMMAND ${expect} --rc 2 "'.*/data/config.toml' not found: fit-servo needs the folder of a vrl learn run" $<TARGET_FILE:vrl> fit-servo ${data} --out ${out}/servo.toml)
  add_test(NAME cli.fit_servo_needs_out COMMAND ${expect} --rc 2 "--out is required" $<TARGET_FILE:vrl> fit-servo ${data})
  add_test(NAME cli.bad_set COMMAND ${expect} "--set 'oops': expected key=value" $<TARGET_FILE:vrl> learn --set oops --out ${out}/g)
endif()

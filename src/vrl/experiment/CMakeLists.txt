add_library(vrl_experiment config.cpp figures.cpp learn.cpp provenance.cpp replay.cpp runner.cpp schedule.cpp servo_fit.cpp study.cpp sweep.cpp)
add_library(vrl::experiment ALIAS vrl_experiment)
target_link_libraries(vrl_experiment PUBLIC vrl::envs vrl::learning nlohmann_json::nlohmann_json Threads::Threads)

vrl_test(experiment_test UNITY test/config_test.cpp test/learn_test.cpp test/servo_fit_test.cpp test/study_test.cpp test/sweep_test.cpp
         test/provenance_test.cpp test/schedule_test.cpp LIBS vrl::experiment)

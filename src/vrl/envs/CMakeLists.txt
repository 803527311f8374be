add_library(vrl_envs sim_env.cpp arm_envs.cpp spaces.cpp io_record.cpp wall_clock_plant.cpp watched_env.cpp)
add_library(vrl::envs ALIAS vrl_envs)
target_link_libraries(vrl_envs PUBLIC vrl::core vrl::tasks vrl::robot vrl::devices vrl::physics vrl::safety)

vrl_test(envs_test test/sim_env_test.cpp test/arm_envs_test.cpp test/composition_test.cpp test/io_record_test.cpp
         test/wall_clock_plant_test.cpp
         LIBS vrl::envs)

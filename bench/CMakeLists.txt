add_executable(vrl_bench learning_bench.cpp)
target_link_libraries(vrl_bench PRIVATE vrl::experiment benchmark::benchmark benchmark::benchmark_main)
set_target_properties(vrl_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(vrl_net_bench net_bench.cpp)
target_link_libraries(vrl_net_bench PRIVATE vrl::net benchmark::benchmark benchmark::benchmark_main)
set_target_properties(vrl_net_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(vrl_arm_bench arm_bench.cpp)
target_link_libraries(vrl_arm_bench PRIVATE vrl::experiment mujoco::mujoco benchmark::benchmark benchmark::benchmark_main)
set_target_properties(vrl_arm_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_library(vrl_safety supervisor.cpp)
add_library(vrl::safety ALIAS vrl_safety)
target_link_libraries(vrl_safety PUBLIC vrl::core vrl::robot vrl::devices)

vrl_test(safety_test test/supervisor_test.cpp LIBS vrl::safety)

add_library(vrl_tasks pendulum.cpp)
add_library(vrl::tasks ALIAS vrl_tasks)
target_link_libraries(vrl_tasks PUBLIC vrl::core)

vrl_test(tasks_test test/pendulum_test.cpp LIBS vrl::tasks)

add_library(vrl_learning basis.cpp actor_critic.cpp linear_search.cpp model_lqr.cpp learner.cpp model_file.cpp)
add_library(vrl::learning ALIAS vrl_learning)
target_link_libraries(vrl_learning PUBLIC vrl::core nlohmann_json::nlohmann_json)

vrl_test(learning_test test/basis_test.cpp test/actor_critic_test.cpp test/model_file_test.cpp test/linear_search_test.cpp
         LIBS vrl::learning)
# the basis' exp loop vectorises only when the compiler may evaluate both sides of a select;
# that assumes no floating-point traps are enabled and changes no result
set_source_files_properties(basis.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

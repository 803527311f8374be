add_library(vrl_learning basis.cpp actor_critic.cpp model_file.cpp)
add_library(vrl::learning ALIAS vrl_learning)
# gcc 12 reports a false maybe-uninitialized inside Eigen's AVX-512 reductions
set_source_files_properties(basis.cpp actor_critic.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
target_link_libraries(vrl_learning PUBLIC vrl::core nlohmann_json::nlohmann_json)

vrl_test(learning_test test/basis_test.cpp test/actor_critic_test.cpp test/model_file_test.cpp
         LIBS vrl::learning)

add_library(vrl_learning basis.cpp actor_critic.cpp model_file.cpp)
add_library(vrl::learning ALIAS vrl_learning)
target_link_libraries(vrl_learning PUBLIC vrl::core nlohmann_json::nlohmann_json)

vrl_test(learning_test test/basis_test.cpp test/actor_critic_test.cpp test/model_file_test.cpp
         LIBS vrl::learning)

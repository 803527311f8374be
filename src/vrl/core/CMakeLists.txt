add_library(vrl_core units.cpp config.cpp)
add_library(vrl::core ALIAS vrl_core)
target_include_directories(vrl_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(vrl_core PUBLIC tomlplusplus::tomlplusplus fmt::fmt Eigen3::Eigen)

vrl_test(core_test test/rng_test.cpp test/config_test.cpp test/units_test.cpp test/portable_math_test.cpp
         LIBS vrl::core)

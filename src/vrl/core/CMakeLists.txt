# the version, regenerated at every build from git describe (cmake/version.cmake)
set(VRL_BUILD_INFO_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp)
add_custom_target(vrl_build_info_gen
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${VRL_BUILD_INFO_CPP}
          -DPROJECT_VERSION=${PROJECT_VERSION} "-DBUILD_FLAGS=${VRL_BUILD_FLAGS}"
          -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${VRL_BUILD_INFO_CPP}
  COMMENT "vrl version from git describe" VERBATIM)

add_library(vrl_core units.cpp config.cpp data_dir.cpp lifecycle.cpp cpus.cpp files.cpp portable_math.cpp ${VRL_BUILD_INFO_CPP})
add_library(vrl::core ALIAS vrl_core)
add_dependencies(vrl_core vrl_build_info_gen)
target_include_directories(vrl_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vrl_core PUBLIC tomlplusplus::tomlplusplus fmt::fmt Eigen3::Eigen PRIVATE PkgConfig::SLEEF ${CMAKE_DL_LIBS})

vrl_test(core_test test/rng_test.cpp test/config_test.cpp test/units_test.cpp test/portable_math_test.cpp
         test/cpus_test.cpp test/lifecycle_test.cpp test/data_dir_test.cpp LIBS vrl::core)

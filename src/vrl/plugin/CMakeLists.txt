add_library(vrl_plugin hardware_plugin.cpp)
add_library(vrl::plugin ALIAS vrl_plugin)
target_link_libraries(vrl_plugin PUBLIC vrl::experiment nlohmann_json::nlohmann_json PRIVATE fmt::fmt ${CMAKE_DL_LIBS})

if(VRL_BUILD_TESTS)
  # a lab's plugin as docs/hardware.md section 3b shows it (the stand-ins behind a lab-style arm),
  # one that is not a plugin, and one of another ABI
  add_library(vrl_lab_plugin MODULE test/lab_plugin.cpp)
  target_link_libraries(vrl_lab_plugin PRIVATE vrl::experiment)
  target_include_directories(vrl_lab_plugin PRIVATE ${PROJECT_SOURCE_DIR}/src)
  add_library(vrl_not_a_plugin MODULE test/not_a_plugin.cpp)
  add_library(vrl_wrong_abi_plugin MODULE test/lab_plugin.cpp)
  target_link_libraries(vrl_wrong_abi_plugin PRIVATE vrl::experiment)
  target_compile_definitions(vrl_wrong_abi_plugin PRIVATE VRL_TEST_WRONG_ABI=1)
  # the same library compiled as another compiler would have (its own predefined macros differ)
  add_library(vrl_other_compiler_plugin MODULE test/lab_plugin.cpp)
  target_link_libraries(vrl_other_compiler_plugin PRIVATE vrl::experiment)
  target_compile_definitions(vrl_other_compiler_plugin PRIVATE VRL_TEST_OTHER_COMPILER=1)
  vrl_test(plugin_test test/hardware_plugin_test.cpp LIBS vrl::plugin)
  add_dependencies(plugin_test vrl_lab_plugin vrl_not_a_plugin vrl_wrong_abi_plugin vrl_other_compiler_plugin)
  target_compile_definitions(plugin_test PRIVATE VRL_LAB_PLUGIN="$<TARGET_FILE:vrl_lab_plugin>"
    VRL_NOT_A_PLUGIN="$<TARGET_FILE:vrl_not_a_plugin>" VRL_WRONG_ABI_PLUGIN="$<TARGET_FILE:vrl_wrong_abi_plugin>"
    VRL_OTHER_COMPILER_PLUGIN="$<TARGET_FILE:vrl_other_compiler_plugin>")
endif()

if(VRL_BUILD_TESTS)
  # the fault-injection kit's plugin (docs/safety.md): the stand-ins behind an arm, a device and
  # a tracker that throw, hang, stall, lie or drift on demand (VRL_FAULTS)
  add_library(vrl_fault_plugin MODULE test/fault_plugin.cpp)
  target_link_libraries(vrl_fault_plugin PRIVATE vrl::experiment)
  target_include_directories(vrl_fault_plugin PRIVATE ${PROJECT_SOURCE_DIR}/src)
endif()

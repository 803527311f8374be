add_executable(vrl main.cpp progress.cpp)
target_link_libraries(vrl PRIVATE vrl::experiment CLI11::CLI11)
set_target_properties(vrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

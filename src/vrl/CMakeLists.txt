# dependencies point one way: core <- learning, tasks, physics <- robot, devices <- envs <- experiment <- apps
foreach(module core learning tasks physics robot devices envs experiment)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

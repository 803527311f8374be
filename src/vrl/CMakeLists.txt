# dependencies point one way: core <- learning, tasks, physics <- robot, devices <- envs <- experiment <- net <- apps
set(VRL_MODULES "core;learning;tasks;physics;robot;devices;envs;experiment;net;viewer" CACHE STRING "modules to build")
foreach(module ${VRL_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# MuJoCo stays private: only arm_world.cpp includes it; the public header is MuJoCo-free
# (arm_world_mujoco.h, for benchmarks, is not installed).
# Debian's mujoco target lists /usr/include/libqhull_r/, which may be absent; CMake rejects
# missing interface include paths, so keep only those that exist.
get_target_property(_vrl_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
if(_vrl_mj_inc)
  set(_vrl_mj_keep)
  foreach(_dir ${_vrl_mj_inc})
    if(EXISTS ${_dir})
      list(APPEND _vrl_mj_keep ${_dir})
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_vrl_mj_keep}")
endif()

add_library(vrl_physics arm_world.cpp servo_model.cpp)
add_library(vrl::physics ALIAS vrl_physics)
target_link_libraries(vrl_physics PUBLIC vrl::core PRIVATE mujoco::mujoco fmt::fmt)

vrl_test(physics_test test/servo_test.cpp test/servo_model_test.cpp test/pole_test.cpp test/params_test.cpp
         test/alloc_test.cpp test/geom_test.cpp LIBS vrl::physics)

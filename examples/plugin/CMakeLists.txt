# A lab's hardware plugin built outside vrl's tree, against an installed vrl:
#   cmake -S examples/plugin -B build-plugin -DCMAKE_PREFIX_PATH=/opt/vrl && cmake --build build-plugin
#   vrl learn --env real --hardware-plugin build-plugin/liblab_plugin.so --out runs/lab
cmake_minimum_required(VERSION 3.22)
project(lab_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# vrl's loader compares how the plugin was compiled with how vrl was: a release build, as vrl's
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(vrl REQUIRED)
add_library(lab_plugin MODULE lab_plugin.cpp)
target_link_libraries(lab_plugin PRIVATE vrl::experiment)

# `cmake --install`: the program, the libraries a lab's code links and their headers, vrl's data
# (share/vrl: models, the live view's page, the example configs), a CMake package
# (find_package(vrl), targets vrl::core ... vrl::experiment) and a pkg-config file, every path
# relative to the prefix (docs/install.md). The data is found from where the code is installed
# (core/data_dir.h), never through the source tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(SKBUILD)
  # a wheel (pip install ., pyproject.toml): the program in the environment's bin/ and the data in
  # its share/vrl, which both the program and the Python module find above themselves; the
  # libraries and headers are for C++ users, who install with CMake or the .deb
  install(TARGETS vrl RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
  set(VRL_DATA_INSTALL_DIR ${SKBUILD_DATA_DIR}/share/vrl)
else()
  install(TARGETS vrl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(VRL_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/vrl)

  # the libraries below the network and the viewer: what a plugin or a lab's program links
  set(VRL_EXPORTED_LIBS vrl_core vrl_learning vrl_tasks vrl_physics vrl_robot vrl_devices vrl_safety vrl_envs vrl_experiment)
  foreach(_t ${VRL_EXPORTED_LIBS})
    string(REPLACE "vrl_" "" _name ${_t})
    set_target_properties(${_t} PROPERTIES EXPORT_NAME ${_name})
  endforeach()
  install(TARGETS ${VRL_EXPORTED_LIBS} EXPORT vrlTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  foreach(_dir core learning tasks physics robot devices safety envs experiment)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/vrl/${_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vrl/${_dir}
            FILES_MATCHING PATTERN "*.h" PATTERN "test" EXCLUDE PATTERN "*_mujoco.h" EXCLUDE)
  endforeach()
  install(FILES ${PROJECT_SOURCE_DIR}/src/vrl/plugin/hardware_plugin.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vrl/plugin)

  set(VRL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vrl)
  install(EXPORT vrlTargets NAMESPACE vrl:: DESTINATION ${VRL_CMAKE_DIR} FILE vrlTargets.cmake)
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vrlConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/cmake/vrlConfig.cmake INSTALL_DESTINATION ${VRL_CMAKE_DIR}
                                PATH_VARS CMAKE_INSTALL_DATADIR)
  # a plugin must be built against this very vrl (the loader compares versions): same minor
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/vrlConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/cmake/vrlConfig.cmake ${PROJECT_BINARY_DIR}/cmake/vrlConfigVersion.cmake
          DESTINATION ${VRL_CMAKE_DIR})

  # pkg-config: the same libraries, in link order, and their dependencies; the prefix is found
  # from the file's own folder (lib/pkgconfig, or lib/<multiarch>/pkgconfig under /usr)
  set(VRL_PC_PREFIX "\${pcfiledir}/..")
  string(REPLACE "/" ";" _parts "${CMAKE_INSTALL_LIBDIR}")
  foreach(_p ${_parts})
    string(APPEND VRL_PC_PREFIX "/..")
  endforeach()
  configure_file(${PROJECT_SOURCE_DIR}/cmake/vrl.pc.in ${PROJECT_BINARY_DIR}/cmake/vrl.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/cmake/vrl.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

# the data
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${VRL_DATA_INSTALL_DIR}/models)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${VRL_DATA_INSTALL_DIR}/configs)
# the protocol, for bridges (vrl_bridge generates its message module from it)
install(FILES ${PROJECT_SOURCE_DIR}/proto/vrl_net.proto DESTINATION ${VRL_DATA_INSTALL_DIR}/proto)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/public/ DESTINATION ${VRL_DATA_INSTALL_DIR}/web/public)
# uPlot, from npm (web/package.json), when it was installed: the view draws its curves without it
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/node_modules/uplot/dist/ DESTINATION ${VRL_DATA_INSTALL_DIR}/web/node_modules/uplot/dist
        OPTIONAL)

# the build folder is laid out as a prefix too: build/bin/vrl finds build/share/vrl
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share/vrl)
foreach(_d models configs web proto)
  if(NOT EXISTS ${PROJECT_BINARY_DIR}/share/vrl/${_d})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${_d} ${PROJECT_BINARY_DIR}/share/vrl/${_d} SYMBOLIC)
  endif()
endforeach()

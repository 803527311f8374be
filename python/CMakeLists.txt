# The Python package vrl: the binding (_core) and the pure-Python parts, assembled in
# build/python/vrl, so that PYTHONPATH=build/python imports it (docs/python.md).
set(VRL_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
set(VRL_PYTHON_SOURCES __init__.py _env.py _runs.py bridge.py py.typed __init__.pyi _core.pyi _env.pyi _runs.pyi)

# NO_EXTRAS: no LTO or stripping, which a one-file module gains nothing from
pybind11_add_module(vrl_python MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(vrl_python PRIVATE vrl::viewer fmt::fmt)
set_target_properties(vrl_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${VRL_PYTHON_DIR}/vrl)
# copied at configure time; the build reconfigures when one changes
foreach(f ${VRL_PYTHON_SOURCES})
  configure_file(vrl/${f} ${VRL_PYTHON_DIR}/vrl/${f} COPYONLY)
endforeach()

# the bridge library, importable without the C++ core (python/vrl_bridge.py)
configure_file(vrl_bridge.py ${VRL_PYTHON_DIR}/vrl_bridge.py COPYONLY)

# installed beside Debian's own packages: /usr/lib/python3/dist-packages under /usr,
# PREFIX/lib/python3.X/dist-packages elsewhere (on Debian's sys.path for /usr/local)
if(SKBUILD)
  # a wheel's package goes into the environment's site-packages (pyproject.toml)
  set(_site ${SKBUILD_PLATLIB_DIR})
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_site lib/python3/dist-packages)
else()
  set(_site lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(VRL_PYTHON_INSTALL_DIR ${_site} CACHE PATH "where `cmake --install` puts the vrl package")
install(TARGETS vrl_python LIBRARY DESTINATION ${VRL_PYTHON_INSTALL_DIR}/vrl)
list(TRANSFORM VRL_PYTHON_SOURCES PREPEND vrl/)
install(FILES ${VRL_PYTHON_SOURCES} DESTINATION ${VRL_PYTHON_INSTALL_DIR}/vrl)
install(FILES vrl_bridge.py DESTINATION ${VRL_PYTHON_INSTALL_DIR})

if(VRL_BUILD_TESTS)
  # the C++ learner's V(s) and u(s), for the bit-for-bit test of Model.value and Model.action
  add_executable(vrl_model_probe test/model_probe.cpp)
  target_link_libraries(vrl_model_probe PRIVATE vrl::experiment)
  # the Python tests run in scripts/setup.sh's virtual environment (Debian's python3 and pytest,
  # and python/requirements.txt), or on Debian's python3 alone where there is none
  set(VRL_VENV "${PROJECT_SOURCE_DIR}/.venv" CACHE PATH "the virtual environment whose Python runs the Python tests")
  set(_py ${Python3_EXECUTABLE})
  if(EXISTS ${VRL_VENV}/bin/python)
    set(_py ${VRL_VENV}/bin/python)
  endif()
  # one ctest entry per test file, run by pytest on the built package
  foreach(_case env learn model runs errors bridge gymnasium state stubs)
    add_test(NAME python.${_case}
             COMMAND ${_py} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/test/test_${_case}.py)
    set_tests_properties(python.${_case} PROPERTIES TIMEOUT 120 ENVIRONMENT
      "PYTHONPATH=${VRL_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;VRL_BIN=$<TARGET_FILE:vrl>;VRL_MODEL_PROBE=$<TARGET_FILE:vrl_model_probe>;VRL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
  # skipped, not passed, where gymnasium is absent (pytest: no test collected)
  set_tests_properties(python.gymnasium PROPERTIES SKIP_RETURN_CODE 5)
  # pip install . into a venv of its own, from the wheels setup.sh keeps (root, for the mount namespace)
  add_test(NAME python.pip COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/pip_test.sh ${PROJECT_SOURCE_DIR}
           ${PROJECT_BINARY_DIR} ${VRL_VENV}/wheels)
  set_tests_properties(python.pip PROPERTIES TIMEOUT 1500 SKIP_RETURN_CODE 77)
  # examples/notebook.py end to end, two trials a stage
  add_test(NAME python.notebook COMMAND ${_py} ${PROJECT_SOURCE_DIR}/examples/notebook.py
           --max-trials 2 --force --out ${CMAKE_CURRENT_BINARY_DIR}/notebook-out)
  set_tests_properties(python.notebook PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "wrote .*learning.png"
    ENVIRONMENT "PYTHONPATH=${VRL_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mpl")
endif()

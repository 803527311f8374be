# The documentation site (docs/, mkdocs.yml): built by the test docs.site with Doxygen's C++
# reference and the Python API page from the built package's docstrings, into
# build/docs-site/site; any warning or broken link fails it (cmake/docs/build_site.sh).
# Only with the Python package, which the API page is written from.
if(TARGET vrl_python)
  add_test(NAME docs.site COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/docs/build_site.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(docs.site PROPERTIES TIMEOUT 300)
endif()

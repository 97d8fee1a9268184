# The Python module ctol (docs/python.md): the package python/ctol with the compiled ctol._core,
# laid out in the build tree as build/python/ctol (PYTHONPATH=build/python imports it) and
# installed into a Python site folder under the prefix.
set(CTOL_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python)
set(CTOL_INSTALL_PYTHONDIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages
    CACHE STRING "Where cmake --install puts the Python package ctol (relative to the prefix)")

# One source per topic. No LTO
# (NO_EXTRAS): it would serialise the compiles again at the link.
pybind11_add_module(ctol_python MODULE NO_EXTRAS
  convert.cpp errors.cpp interrupt.cpp inversion.cpp scenarios.cpp controller.cpp runs.cpp falsify.cpp
  module.cpp model.cpp)
set_target_properties(ctol_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CTOL_PYTHON_BUILD_DIR}/ctol
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# The module is a shared object with libctol_core inside: the core is compiled as position-
# independent code (-fPIC) when the module is built (the compiler's default PIE is not enough).
set_target_properties(ctol_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(ctol_python PRIVATE ctol_core fmt::fmt ctol_warnings)
# Each unit spends most of its time on pybind11's own headers and templates, the same in every
# unit: two unity units of five sources each parse them twice instead of ten times and run
# side by side. model.cpp comes last, as its own array_of() would hide convert.cpp's from the
# sources after it in a unit. The bindings are glue (the work is done in libctol_core), so -O1
# in Release.
set_target_properties(ctol_python PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
target_compile_options(ctol_python PRIVATE ${CTOL_SUITE_OPTIMIZATION})

# The package's Python files; _locations.py tells it where the scenarios are (the source tree's
# here, the installed ones beside the installed package).
configure_file(ctol/__init__.py ${CTOL_PYTHON_BUILD_DIR}/ctol/__init__.py COPYONLY)
set(CTOL_PYTHON_SCENARIOS "${PROJECT_SOURCE_DIR}/scenarios")
set(CTOL_PYTHON_SCENARIOS_RELATIVE "")
configure_file(ctol/_locations.py.in ${CTOL_PYTHON_BUILD_DIR}/ctol/_locations.py @ONLY)
file(RELATIVE_PATH CTOL_PYTHON_SCENARIOS_RELATIVE /prefix/${CTOL_INSTALL_PYTHONDIR}/ctol
     /prefix/${CTOL_SCENARIO_DIR})
set(CTOL_PYTHON_SCENARIOS "")
configure_file(ctol/_locations.py.in ${CTOL_PYTHON_BUILD_DIR}/install/_locations.py @ONLY)
install(TARGETS ctol_python LIBRARY DESTINATION ${CTOL_INSTALL_PYTHONDIR}/ctol)
install(FILES ctol/__init__.py ${CTOL_PYTHON_BUILD_DIR}/install/_locations.py
        DESTINATION ${CTOL_INSTALL_PYTHONDIR}/ctol)

# The tests need NumPy, pytest and matplotlib in that Python (scripts/install-python-deps.sh).
execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy, pytest, matplotlib"
                RESULT_VARIABLE CTOL_PYTHON_TEST_MODULES_MISSING OUTPUT_QUIET ERROR_QUIET)
if(CTOL_PYTHON_TEST_MODULES_MISSING)
  set(CTOL_PYTHON_SKIPPED "NumPy, pytest or matplotlib is missing in ${Python_EXECUTABLE}: the Python tests are skipped")
  message(STATUS "ctol: ${CTOL_PYTHON_SKIPPED}")
  add_test(NAME python.skipped COMMAND ${CMAKE_COMMAND} -E echo "${CTOL_PYTHON_SKIPPED}")
  set_tests_properties(python.skipped PROPERTIES SKIP_REGULAR_EXPRESSION "tests are skipped")
  return()
endif()

# The pytest files, one test each (they run side by side), and the example a researcher copies.
set(CTOL_PYTHON_TEST_ENVIRONMENT PYTHONPATH=${CTOL_PYTHON_BUILD_DIR} CTOL_BUILD_DIR=${PROJECT_BINARY_DIR}
    CTOL_SOURCE_DIR=${PROJECT_SOURCE_DIR} MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1)
file(GLOB CTOL_PYTHON_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
foreach(test ${CTOL_PYTHON_TESTS})
  get_filename_component(name ${test} NAME_WE)
  add_test(NAME python.${name}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${CTOL_PYTHON_TEST_ENVIRONMENT}")
endforeach()
add_test(NAME python.example.my_controller
         COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/my_controller.py
                 --out ${PROJECT_BINARY_DIR}/examples/python)
set_tests_properties(python.example.my_controller PROPERTIES
                     ENVIRONMENT "${CTOL_PYTHON_TEST_ENVIRONMENT}")

# The installed package (the consumer tests' install) imports from its site folder alone (run
# outside build/python, which Python would search first) and finds the installed scenarios.
set(CTOL_PYTHON_INSTALLED ${PROJECT_BINARY_DIR}/consumer/install/${CTOL_INSTALL_PYTHONDIR})
add_test(NAME python.installed
         COMMAND ${Python_EXECUTABLE} -c
                 "import sys, ctol; assert ctol.__file__.startswith(sys.argv[1]), ctol.__file__; assert ctol.SCENARIO_FOLDER.is_relative_to(sys.argv[2]), ctol.SCENARIO_FOLDER; print(ctol.load_scenario(ctol.scenario_path('fig6')))"
                 ${CTOL_PYTHON_INSTALLED} ${PROJECT_BINARY_DIR}/consumer/install)
set_tests_properties(python.installed PROPERTIES FIXTURES_REQUIRED ctol_installed
                     WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/consumer
                     ENVIRONMENT "PYTHONPATH=${CTOL_PYTHON_INSTALLED};PYTHONDONTWRITEBYTECODE=1")

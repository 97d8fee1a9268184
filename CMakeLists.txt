cmake_minimum_required(VERSION 3.21)  # PROJECT_IS_TOP_LEVEL
project(ctol VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Reproduction of Al-Hiddabi and McClamroch, aggressive longitudinal aircraft tracking")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# A default build type only for the suite's own build: a project that adds ctol keeps its own.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

option(CTOL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CTOL_BUILD_SUITE "Build the tests, experiments and benchmarks (default: when top level)"
       ${PROJECT_IS_TOP_LEVEL})
option(CTOL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

# What libctol_core needs, and so what its package config looks for (cmake/ctolConfig.cmake.in).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)  # the scoreboard program's command line (scoreboard_main)
find_package(NLopt 2 REQUIRED CONFIG)  # the falsifiers' derivative-free optimisers

# Warnings and sanitizers for the suite's own targets only, never passed on to a consumer.
add_library(ctol_warnings INTERFACE)
target_compile_options(ctol_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(CTOL_SANITIZE)
  target_compile_options(ctol_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=undefined)
  target_link_options(ctol_warnings INTERFACE -fsanitize=address,undefined)
endif()

# ---- the shared core ------------------------------------------------------------------------
include(GNUInstallDirs)
# The sources sit in layer folders (docs/architecture.md); the MPI engine is its own library.
file(GLOB CTOL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/*/*.cpp)
list(FILTER CTOL_CORE_SOURCES EXCLUDE REGEX ".*/sweep/sweep_mpi\\.cpp$")
# The nonlinear_mpc controller needs Ipopt (coinor-libipopt-dev); without it the rest builds.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET ipopt)
endif()
if(NOT IPOPT_FOUND)
  list(FILTER CTOL_CORE_SOURCES EXCLUDE REGEX ".*/controllers/nonlinear_mpc\\.cpp$")
  message(STATUS "ctol: Ipopt not found (coinor-libipopt-dev): the controller nonlinear_mpc and the program mpc are not built")
endif()
# A core source that registers something by name (a line starting with CTOL_REGISTER) gets a link
# anchor, and a generated source the registries call refers to every anchor: linking the static
# core keeps each registration (core/include/ctol/foundation/registry.hpp). A new source is found at once (the
# glob); an existing one that starts registering at the next configure.
set(CTOL_ANCHOR_DECLARATIONS "")
set(CTOL_ANCHOR_USES "")
foreach(source ${CTOL_CORE_SOURCES})
  file(STRINGS ${source} registrations REGEX "^ *CTOL_REGISTER")
  if(registrations)
    file(RELATIVE_PATH relative ${CMAKE_CURRENT_SOURCE_DIR}/core/src ${source})
    string(MAKE_C_IDENTIFIER "anchor_${relative}" anchor)
    set_property(SOURCE ${source} APPEND PROPERTY COMPILE_DEFINITIONS CTOL_LINK_ANCHOR=${anchor})
    string(APPEND CTOL_ANCHOR_DECLARATIONS "extern const char ${anchor};\n")
    string(APPEND CTOL_ANCHOR_USES "  sink = &link_anchors::${anchor};\n")
  endif()
endforeach()
configure_file(cmake/registered_sources.cpp.in ${PROJECT_BINARY_DIR}/generated/registered_sources.cpp
               @ONLY)
# The shipped aircraft files are compiled into the core (aircraft_catalogue.hpp); editing one
# re-runs the configure step.
file(GLOB CTOL_SHIPPED_AIRCRAFT_FILES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/experiments/aircraft/*.json)
list(FILTER CTOL_SHIPPED_AIRCRAFT_FILES EXCLUDE REGEX ".*/dc8\\.json$")
list(SORT CTOL_SHIPPED_AIRCRAFT_FILES)
set(CTOL_SHIPPED_AIRCRAFT_ENTRIES "")
foreach(file ${CTOL_SHIPPED_AIRCRAFT_FILES})
  get_filename_component(name ${file} NAME_WE)
  file(READ ${file} text)
  string(APPEND CTOL_SHIPPED_AIRCRAFT_ENTRIES "    {\"${name}\", R\"ctol_aircraft(${text})ctol_aircraft\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endforeach()
set(CTOL_SHIPPED_AIRCRAFT_HEADER ${CMAKE_CURRENT_SOURCE_DIR}/core/src/model/shipped_aircraft.hpp)
configure_file(cmake/shipped_aircraft.cpp.in ${PROJECT_BINARY_DIR}/generated/shipped_aircraft.cpp
               @ONLY)
add_library(ctol_core ${CTOL_CORE_SOURCES} ${PROJECT_BINARY_DIR}/generated/registered_sources.cpp
                      ${PROJECT_BINARY_DIR}/generated/shipped_aircraft.cpp)
add_library(ctol::core ALIAS ctol_core)
set_target_properties(ctol_core PROPERTIES EXPORT_NAME core)
target_compile_features(ctol_core PUBLIC cxx_std_20)
target_include_directories(ctol_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/core/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The public headers use Eigen and nlohmann/json_fwd.hpp; fmt and SUNDIALS stay in the sources.
target_link_libraries(ctol_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt CLI11::CLI11 NLopt::nlopt $<BUILD_INTERFACE:ctol_warnings>
          SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunnonlinsolfixedpoint_shared)
if(IPOPT_FOUND)
  # libipopt alone, by its full path (a consumer of the static core links it as it is): its own
  # dependencies come after every library a program names, so the MPI stubs of Debian's
  # sequential MUMPS never take the place of a program's real MPI.
  find_library(CTOL_IPOPT_LIBRARY NAMES ipopt HINTS ${IPOPT_LIBRARY_DIRS} REQUIRED)
  target_link_libraries(ctol_core PRIVATE ${CTOL_IPOPT_LIBRARY})
  set(CTOL_IPOPT_OPTIONS ${IPOPT_CFLAGS_OTHER})
  foreach(dir ${IPOPT_INCLUDE_DIRS})  # as system headers: their warnings are not the suite's
    list(APPEND CTOL_IPOPT_OPTIONS -isystem ${dir})
  endforeach()
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/src/controllers/nonlinear_mpc.cpp
                              PROPERTIES COMPILE_OPTIONS "${CTOL_IPOPT_OPTIONS}")
endif()
# Provenance (core/src/results/provenance.cpp): how the suite is built, fixed at configure time, and
# the git commit and dirty flag, refreshed at every build (a header rewritten only when they
# change, so a rebuild after a commit records it without reconfiguring).
set(CTOL_GENERATED_DIR ${PROJECT_BINARY_DIR}/generated)
string(TOUPPER "${CMAKE_BUILD_TYPE}" CTOL_BUILD_TYPE_UPPER)
set(CTOL_PROVENANCE_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
set(CTOL_PROVENANCE_FLAGS "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${CTOL_BUILD_TYPE_UPPER}} -std=c++20 -Wall -Wextra -Wpedantic")
if(CTOL_SANITIZE)
  string(APPEND CTOL_PROVENANCE_FLAGS " -fsanitize=address,undefined")
endif()
string(STRIP "${CTOL_PROVENANCE_FLAGS}" CTOL_PROVENANCE_FLAGS)
string(REGEX REPLACE "  +" " " CTOL_PROVENANCE_FLAGS "${CTOL_PROVENANCE_FLAGS}")
string(REPLACE "\"" "\\\"" CTOL_PROVENANCE_FLAGS "${CTOL_PROVENANCE_FLAGS}")
configure_file(cmake/provenance_build.hpp.in ${CTOL_GENERATED_DIR}/ctol_provenance_build.hpp @ONLY)
set(CTOL_GIT_STATE_COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
    -DOUT=${CTOL_GENERATED_DIR}/ctol_git_state.hpp -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/git_state.cmake)
execute_process(COMMAND ${CTOL_GIT_STATE_COMMAND})
add_custom_target(ctol_git_state COMMAND ${CTOL_GIT_STATE_COMMAND}
                  BYPRODUCTS ${CTOL_GENERATED_DIR}/ctol_git_state.hpp VERBATIM)
add_dependencies(ctol_core ctol_git_state)
# On provenance.cpp alone: the other sources keep their flags (and their compiler cache hits).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/src/results/provenance.cpp PROPERTIES
                            INCLUDE_DIRECTORIES ${CTOL_GENERATED_DIR})
# What most core sources parse, precompiled once (the installed headers do not depend on it).
target_precompile_headers(ctol_core PRIVATE <cmath> <string> <vector> <Eigen/Core> <fmt/format.h>
                                            <nlohmann/json.hpp>)

# ---- the scoreboard's main(): the suite's `scoreboard` and an outside project link this one ---
add_library(ctol_scoreboard_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/apps/scoreboard_main.cpp)
add_library(ctol::scoreboard_main ALIAS ctol_scoreboard_main)
set_target_properties(ctol_scoreboard_main PROPERTIES EXPORT_NAME scoreboard_main)
target_link_libraries(ctol_scoreboard_main PUBLIC ctol_core PRIVATE $<BUILD_INTERFACE:ctol_warnings>)
# Where a program that links it finds the scenarios by default (<ctol/scoreboard/scoreboard.hpp> reads the
# definition): the source tree's here, the installed ones through the package config.
target_compile_definitions(ctol_scoreboard_main INTERFACE
  $<BUILD_INTERFACE:CTOL_SCENARIO_FOLDER="${CMAKE_CURRENT_SOURCE_DIR}/scenarios">)

# ---- install: headers, libctol_core and a package config for find_package(ctol) -------------
include(CMakePackageConfigHelpers)
set(CTOL_CONFIG_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ctol)
set(CTOL_SCENARIO_DIR ${CMAKE_INSTALL_DATADIR}/ctol/scenarios)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/ DESTINATION ${CTOL_SCENARIO_DIR})
install(TARGETS ctol_core ctol_scoreboard_main EXPORT ctolTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# sweep_mpi.hpp belongs to ctol_sweep_mpi, which is built for the suite and not installed.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/core/include/ctol
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN sweep_mpi.hpp EXCLUDE)
install(EXPORT ctolTargets NAMESPACE ctol:: DESTINATION ${CTOL_CONFIG_DIR})
configure_package_config_file(cmake/ctolConfig.cmake.in ${PROJECT_BINARY_DIR}/ctolConfig.cmake
                              INSTALL_DESTINATION ${CTOL_CONFIG_DIR} PATH_VARS CTOL_SCENARIO_DIR)
# 0.x: a new minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ctolConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ctolConfig.cmake ${PROJECT_BINARY_DIR}/ctolConfigVersion.cmake
        DESTINATION ${CTOL_CONFIG_DIR})

if(NOT CTOL_BUILD_SUITE)
  return()
endif()

# ==== the suite: experiments, tests, benchmarks (top level only) =============================
find_package(Catch2 2 REQUIRED)

# Headers every test or experiment translation unit parses; precompiled once per target (the
# experiments share one) they are most of a clean build's parsing time.
set(CTOL_SUITE_PCH <vector> <string> <filesystem> <Eigen/Dense> <fmt/format.h> <nlohmann/json.hpp>)
# The experiments' and the tests' own code is glue around the core (command lines, JSON, checks):
# in Release it is compiled at -O1, which takes a third of -O3's compile time; the core, where the
# work is done, and the benchmarks keep -O3. Without -ffast-math every level gives the same
# floating-point results, so no printed number depends on this.
set(CTOL_SUITE_OPTIMIZATION $<$<CONFIG:Release>:-O1>)

# ---- experiments: one program per figure or study ------------------------------------------
set(CTOL_RESULTS_DIR ${PROJECT_BINARY_DIR}/results)
file(GLOB CTOL_EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiments/*.cpp)
list(FILTER CTOL_EXPERIMENT_SOURCES EXCLUDE REGEX ".*/experiment_common\\.cpp$")
if(NOT IPOPT_FOUND)  # the MPC study flies nonlinear_mpc
  list(FILTER CTOL_EXPERIMENT_SOURCES EXCLUDE REGEX ".*/experiments/mpc\\.cpp$")
endif()
# The shared command line and error handling, compiled once (CLI11 is a heavy header).
add_library(ctol_experiment_common STATIC ${CMAKE_CURRENT_SOURCE_DIR}/experiments/experiment_common.cpp)
target_link_libraries(ctol_experiment_common PUBLIC ctol::core CLI11::CLI11 fmt::fmt
                                             PRIVATE ctol_warnings)
target_compile_options(ctol_experiment_common PRIVATE ${CTOL_SUITE_OPTIMIZATION})
target_compile_definitions(ctol_experiment_common PRIVATE CTOL_RESULTS_DIR="${CTOL_RESULTS_DIR}")
target_precompile_headers(ctol_experiment_common PRIVATE ${CTOL_SUITE_PCH} <CLI/CLI.hpp>)
set(CTOL_EXPERIMENTS "")
foreach(source ${CTOL_EXPERIMENT_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ctol_experiment_common ctol_warnings)
  target_compile_options(${name} PRIVATE ${CTOL_SUITE_OPTIMIZATION})
  target_compile_definitions(${name} PRIVATE CTOL_RESULTS_DIR="${CTOL_RESULTS_DIR}"
                                             CTOL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  target_precompile_headers(${name} REUSE_FROM ctol_experiment_common)
  list(APPEND CTOL_EXPERIMENTS ${name})
endforeach()

# The scoreboard (make scoreboard): every scenario with every registered controller. Its main()
# is that of ctol::scoreboard_main, with the MPI ranks of ctol_sweep_mpi (--mpi) when MPI is found.
add_executable(scoreboard ${CMAKE_CURRENT_SOURCE_DIR}/apps/scoreboard.cpp)
target_link_libraries(scoreboard PRIVATE ctol_core ctol_warnings)
target_compile_definitions(scoreboard PRIVATE
                           CTOL_SCENARIO_FOLDER="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
target_compile_options(scoreboard PRIVATE ${CTOL_SUITE_OPTIMIZATION})

# ---- tests ----------------------------------------------------------------------------------
enable_testing()
include(Catch)
file(GLOB CTOL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
# Catch2's own main, compiled once and without optimisation in every configuration: it is only the
# test runner (and GCC 12 at -O1 and above reports a false -Wmaybe-uninitialized in the <regex>
# it instantiates).
add_library(ctol_test_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/tests/main.cpp)
target_link_libraries(ctol_test_main PRIVATE Catch2::Catch2 ctol_warnings)
target_compile_options(ctol_test_main PRIVATE -O0)
# The test sources are an object library of their own: its compiles wait for nothing, while the
# link of ctol_tests waits for the programs the experiment tests run (add_dependencies below),
# which would otherwise hold back every test compile until the last experiment is linked.
add_library(ctol_test_objects OBJECT ${CTOL_TEST_SOURCES})
target_link_libraries(ctol_test_objects PRIVATE ctol::core Catch2::Catch2 fmt::fmt ctol_warnings)
add_executable(ctol_tests $<TARGET_OBJECTS:ctol_test_objects> $<TARGET_OBJECTS:ctol_test_main>)
target_link_libraries(ctol_tests PRIVATE ctol::core Catch2::Catch2 fmt::fmt ctol_warnings)
target_compile_options(ctol_test_objects PRIVATE ${CTOL_SUITE_OPTIMIZATION})
target_compile_definitions(ctol_test_objects PRIVATE CTOL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                             CTOL_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                             $<$<BOOL:${CTOL_SANITIZE}>:CTOL_SANITIZED>)
target_precompile_headers(ctol_test_objects PRIVATE ${CTOL_SUITE_PCH} <catch2/catch.hpp>)
# Most of a test unit's compile time is parsing the same headers (Catch2, Eigen, fmt, JSON), so
# the tests compile in five unity units, side by side on the cores, each under 1 GB. Sources
# in one unit share its anonymous namespace, so the groups keep apart the files whose helpers have
# the same names (a clash is a compile error, never silent). A test file in no group compiles
# alone, as test_care.cpp (Eigen's solvers in double and long double) and test_normal_form.cpp
# do: each is heavy enough to push a unit past 1 GB.
option(CTOL_TEST_UNITY_BUILD "Compile the tests in a few unity units" ON)
set(CTOL_TEST_UNITY_GROUPS
  "experiments aircraft approximate_minimum_phase calibration collocation_inversion commands control_transform"
  "scenarios dynamics equation_slips gain_fit integral_controller methods"
  "studies ode_verner plant preview provenance registries"
  "enum_names equal_accuracy reliability robust_stability scoreboard simulation specification
  trim"
  "ode_integrator results_io stable_inversion sweep terrain_command terrain_registration turbulence")
if(CTOL_TEST_UNITY_BUILD)
  set_target_properties(ctol_test_objects PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set(group 0)
  foreach(group_names ${CTOL_TEST_UNITY_GROUPS})
    string(REPLACE " " ";" group_names "${group_names}")
    foreach(name ${group_names})
      set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${name}.cpp PROPERTIES
                                  UNITY_GROUP ctol_tests_${group})
    endforeach()
    math(EXPR group "${group} + 1")
  endforeach()
endif()
# The experiment tests run the programs.
add_dependencies(ctol_tests ${CTOL_EXPERIMENTS} scoreboard)
catch_discover_tests(ctol_tests)

# The tracked files speak of the product alone, and the check finds a line that does not.
add_test(NAME product_words COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check-product-words.sh)
add_test(NAME product_words.finds_a_line
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/product_words_finds_a_line.sh)

# No layer of the core includes a higher one (docs/architecture.md), and the check finds one that does.
add_test(NAME core_layers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check-layers.py)
add_test(NAME core_layers.finds_an_include
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_layers_finds_an_include.sh)
# `make test` ends a failing run with each failing test's output and keeps CTest's logs.
add_test(NAME make_test.prints_failures
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/make_test_prints_failures.sh ${CMAKE_COMMAND})
# The tests read no wall clock (docs/development.md, When a test fails).
add_test(NAME aircraft.hidden_file
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/hidden_aircraft.sh ${PROJECT_BINARY_DIR})
add_test(NAME tests.no_wall_time COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_no_wall_time.sh)
# docs/architecture.md names every layer and, in its row, every file of the layer's folders.
add_test(NAME docs_architecture COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_architecture_page.py)
# The docs' generated tables hold what their programs write, timing columns apart: the
# programs run in full into a folder of each test's own (scripts/docs-tables.py). The scoreboard's
# block has a test of its own, the one that flies nonlinear_mpc on the whole board, so that it
# runs beside the other blocks' programs; their costs start both first. The label lets CI's
# repeated runs, which look for races between tests, leave out these long studies that share no
# files.
add_test(NAME docs_tables.rules
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs-tables.py self-test)
add_test(NAME docs_tables COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_docs_tables.sh
                                  ${PROJECT_BINARY_DIR} --except scoreboard)
add_test(NAME docs_tables.scoreboard
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_docs_tables.sh ${PROJECT_BINARY_DIR}
                 --only scoreboard)
set_tests_properties(docs_tables PROPERTIES LABELS whole_study COST 100)
set_tests_properties(docs_tables.scoreboard PROPERTIES LABELS whole_study COST 200)
# Not without Ipopt: the docs' tables hold nonlinear_mpc's rows, which such a build cannot make.
# Not in the sanitizer build either: there the board's runs take half an hour, and the same code
# runs sanitized in smoke.scoreboard, smoke.scoreboard_mpc and smoke.mpc.
if(NOT IPOPT_FOUND OR CTOL_SANITIZE)
  set_tests_properties(docs_tables docs_tables.scoreboard PROPERTIES DISABLED TRUE)
endif()

# The report page (docs/report.md): written from the results present, then opened in headless
# Chromium (scripts/install-report-deps.sh); skipped with a message when no Chromium is installed.
# Not in the sanitizer build: the page is made by Python from the results, no C++ runs.
set(CTOL_PYTHON /usr/bin/python3)
if(NOT CTOL_SANITIZE)
add_test(NAME report.generator
         COMMAND ${CTOL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_report.py)
add_test(NAME report.write
         COMMAND ${CTOL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/report.py --no-run
                 --build ${PROJECT_BINARY_DIR})
add_test(NAME report.browser
         COMMAND ${CTOL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/report_browser.py check
                 ${PROJECT_BINARY_DIR}/report/index.html
                 --screenshot ${PROJECT_BINARY_DIR}/report/screenshot.png)
add_test(NAME report.browser_catches_faults
         COMMAND ${CTOL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/report_browser.py catches-faults
                 ${PROJECT_BINARY_DIR}/report/index.html)
add_test(NAME report.browser_catches_faults_sample
         COMMAND ${CTOL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/report_browser.py self-test)
set_tests_properties(report.write PROPERTIES FIXTURES_SETUP ctol_report_page)
set_tests_properties(report.browser report.browser_catches_faults PROPERTIES
                     FIXTURES_REQUIRED ctol_report_page RESOURCE_LOCK ctol_report_page)
set_tests_properties(report.browser report.browser_catches_faults
                     report.browser_catches_faults_sample PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Every experiment also runs as a smoke test on a short horizon (Drake's habit: examples never rot).
foreach(name ${CTOL_EXPERIMENTS})
  add_test(NAME smoke.${name}
           COMMAND ${name} --smoke --out ${PROJECT_BINARY_DIR}/smoke/${name})
  set_tests_properties(smoke.${name} PROPERTIES FIXTURES_SETUP ctol_smoke_runs)
endforeach()

# The scoreboard runs on every scenario with every method but nonlinear_mpc in seconds, and its
# board is re-run and compared. nonlinear_mpc, which takes 95 % of the whole board's time (an
# Ipopt solve each 0.1 s), flies one scenario of the board here, re-run alike;
# docs_tables.scoreboard flies the whole board.
set(CTOL_BOARD_SKIP "")
if(IPOPT_FOUND)
  set(CTOL_BOARD_SKIP --skip-methods nonlinear_mpc)
  add_test(NAME smoke.scoreboard_mpc
           COMMAND scoreboard --methods nonlinear_mpc --scenarios navion_noe_limited
                   --out ${PROJECT_BINARY_DIR}/smoke/scoreboard_mpc)
  add_test(NAME smoke.scoreboard_mpc.verify
           COMMAND scoreboard --verify ${PROJECT_BINARY_DIR}/smoke/scoreboard_mpc/results.json)
  set_tests_properties(smoke.scoreboard_mpc PROPERTIES FIXTURES_SETUP ctol_scoreboard_mpc_smoke)
  set_tests_properties(smoke.scoreboard_mpc.verify PROPERTIES
                       FIXTURES_REQUIRED ctol_scoreboard_mpc_smoke)
endif()
add_test(NAME smoke.scoreboard
         COMMAND scoreboard ${CTOL_BOARD_SKIP} --out ${PROJECT_BINARY_DIR}/smoke/scoreboard)
add_test(NAME smoke.scoreboard.verify
         COMMAND scoreboard --verify ${PROJECT_BINARY_DIR}/smoke/scoreboard/results.json)
set_tests_properties(smoke.scoreboard PROPERTIES FIXTURES_SETUP "ctol_scoreboard_smoke;ctol_smoke_runs")
# Every metrics.json of every program's smoke run carries its provenance block.
add_test(NAME smoke.provenance
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_provenance_blocks.py
                 ${PROJECT_BINARY_DIR}/smoke ${CTOL_EXPERIMENTS} scoreboard)
set_tests_properties(smoke.provenance PROPERTIES FIXTURES_REQUIRED ctol_smoke_runs)
set_tests_properties(smoke.scoreboard.verify PROPERTIES FIXTURES_REQUIRED ctol_scoreboard_smoke)

# The core as others use it: install it into a folder of the build tree, then configure, build and
# run tests/consumer against that installed tree alone (find_package(ctol)), in this order.
set(CTOL_CONSUMER_PREFIX ${PROJECT_BINARY_DIR}/consumer/install)
set(CTOL_CONSUMER_BUILD ${PROJECT_BINARY_DIR}/consumer/build)
set(CTOL_CONSUMER_FLAGS "")
if(CTOL_SANITIZE)  # libctol_core then needs the sanitizer runtimes, which it does not pass on
  set(CTOL_CONSUMER_FLAGS -DCMAKE_CXX_FLAGS=-fsanitize=address,undefined
                          -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined)
endif()
add_test(NAME consumer.install
         COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${CTOL_CONSUMER_PREFIX}
                 --config $<CONFIG>)
add_test(NAME consumer.configure
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/tests/consumer -B ${CTOL_CONSUMER_BUILD}
                 -G ${CMAKE_GENERATOR} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -DCMAKE_BUILD_TYPE=$<CONFIG> -DCMAKE_PREFIX_PATH=${CTOL_CONSUMER_PREFIX}
                 ${CTOL_CONSUMER_FLAGS})
add_test(NAME consumer.build COMMAND ${CMAKE_COMMAND} --build ${CTOL_CONSUMER_BUILD})
add_test(NAME consumer.run COMMAND ${CTOL_CONSUMER_BUILD}/ctol_consumer)
set_tests_properties(consumer.install PROPERTIES FIXTURES_SETUP ctol_installed)
set_tests_properties(consumer.configure PROPERTIES FIXTURES_REQUIRED ctol_installed
                                                   FIXTURES_SETUP ctol_consumer_configured)
set_tests_properties(consumer.build PROPERTIES FIXTURES_REQUIRED ctol_consumer_configured
                                               FIXTURES_SETUP ctol_consumer_built)
set_tests_properties(consumer.run PROPERTIES FIXTURES_REQUIRED ctol_consumer_built)

# examples/outside_controller: a project of one source against the installed package, whose
# program is the scoreboard with its own LQR autopilot beside the built-in methods (but
# nonlinear_mpc, as smoke.scoreboard), run on the installed scenarios (its default folder); its
# rows are then checked and re-run (--verify).
set(CTOL_EXAMPLE_BUILD ${PROJECT_BINARY_DIR}/examples/outside_controller)
set(CTOL_EXAMPLE_RESULTS ${CTOL_EXAMPLE_BUILD}/results/scoreboard)
add_test(NAME example.outside_controller.configure
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/examples/outside_controller
                 -B ${CTOL_EXAMPLE_BUILD} -G ${CMAKE_GENERATOR}
                 -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCMAKE_BUILD_TYPE=$<CONFIG>
                 -DCMAKE_PREFIX_PATH=${CTOL_CONSUMER_PREFIX} ${CTOL_CONSUMER_FLAGS})
add_test(NAME example.outside_controller.build COMMAND ${CMAKE_COMMAND} --build ${CTOL_EXAMPLE_BUILD})
add_test(NAME example.outside_controller.run
         COMMAND ${CTOL_EXAMPLE_BUILD}/outside_scoreboard ${CTOL_BOARD_SKIP}
                 --out ${CTOL_EXAMPLE_RESULTS})
add_test(NAME example.outside_controller.rows
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_outside_scoreboard.py
                 ${CTOL_EXAMPLE_RESULTS}/results.json ${CMAKE_CURRENT_SOURCE_DIR}/scenarios)
add_test(NAME example.outside_controller.verify
         COMMAND ${CTOL_EXAMPLE_BUILD}/outside_scoreboard --verify ${CTOL_EXAMPLE_RESULTS}/results.json)
set_tests_properties(example.outside_controller.configure PROPERTIES
                     FIXTURES_REQUIRED ctol_installed FIXTURES_SETUP ctol_example_configured)
set_tests_properties(example.outside_controller.build PROPERTIES
                     FIXTURES_REQUIRED ctol_example_configured FIXTURES_SETUP ctol_example_built)
set_tests_properties(example.outside_controller.run PROPERTIES
                     FIXTURES_REQUIRED ctol_example_built FIXTURES_SETUP ctol_example_ran)
set_tests_properties(example.outside_controller.rows example.outside_controller.verify
                     PROPERTIES FIXTURES_REQUIRED ctol_example_ran)

# ---- benchmarks -----------------------------------------------------------------------------
if(CTOL_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  find_package(benchmark REQUIRED)
  # The closed-loop cases shared by the benchmark programs (the one place that calls the
  # simulation API).
  add_library(ctol_bench_cases STATIC ${CMAKE_CURRENT_SOURCE_DIR}/bench/closed_loop_cases.cpp)
  target_link_libraries(ctol_bench_cases PUBLIC ctol::core PRIVATE fmt::fmt ctol_warnings)
  target_include_directories(ctol_bench_cases PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  target_compile_definitions(ctol_bench_cases PRIVATE CTOL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_executable(ctol_bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_ctol.cpp)
  target_link_libraries(ctol_bench PRIVATE ctol_bench_cases benchmark::benchmark fmt::fmt ctol_warnings)
  add_executable(ctol_work_precision ${CMAKE_CURRENT_SOURCE_DIR}/bench/work_precision.cpp)
  target_link_libraries(ctol_work_precision PRIVATE ctol_bench_cases fmt::fmt ctol_warnings)
  add_executable(ctol_peer_values ${CMAKE_CURRENT_SOURCE_DIR}/bench/peer/peer_values.cpp)
  target_link_libraries(ctol_peer_values PRIVATE ctol_bench_cases fmt::fmt ctol_warnings)
  # Run once with a minimal time (one repetition) so no benchmark program rots.
  add_test(NAME smoke.ctol_bench COMMAND ctol_bench --benchmark_min_time=0.000001)
  # A benchmark whose case fails its own check (SkipWithError: a batch run that did not pass)
  # still exits 0; the console line it prints fails the test.
  set_tests_properties(smoke.ctol_bench PROPERTIES FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")
  add_test(NAME smoke.ctol_work_precision
           COMMAND ctol_work_precision ${PROJECT_BINARY_DIR}/smoke/ctol_work_precision 1)
  add_test(NAME smoke.ctol_peer_values
           COMMAND ctol_peer_values ${PROJECT_BINARY_DIR}/smoke/ctol_peer_values)
endif()

# ---- sweeps across MPI ranks: optional, the core never needs MPI -----------------
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  add_library(ctol_sweep_mpi STATIC ${CMAKE_CURRENT_SOURCE_DIR}/core/src/sweep/sweep_mpi.cpp)
  target_link_libraries(ctol_sweep_mpi PUBLIC ctol::core MPI::MPI_CXX)
  target_compile_definitions(ctol_sweep_mpi PUBLIC CTOL_HAVE_MPI)
  target_link_libraries(envelope PRIVATE ctol_sweep_mpi)
  target_link_libraries(robustness PRIVATE ctol_sweep_mpi)
  target_link_libraries(turbulence PRIVATE ctol_sweep_mpi)
  target_link_libraries(scoreboard PRIVATE ctol_sweep_mpi)
  target_link_libraries(falsify PRIVATE ctol_sweep_mpi)
  target_link_libraries(ilc PRIVATE ctol_sweep_mpi)
  target_compile_definitions(ctol_test_objects PRIVATE CTOL_HAVE_MPI
                                                       CTOL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

if(IPOPT_FOUND)
  target_compile_definitions(ctol_test_objects PRIVATE CTOL_HAVE_IPOPT)
endif()

# ---- the Python module ctol (docs/python.md): when pybind11 and the Python headers are found --
# Debian's python3, whose packages (NumPy, pytest, matplotlib) scripts/install-python-deps.sh
# installs, unless another is named with -DPython_EXECUTABLE.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS ${CTOL_PYTHON})
  set(Python_EXECUTABLE ${CTOL_PYTHON})
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python_FOUND AND pybind11_FOUND)
  set(CTOL_PYTHON_AVAILABLE ON)
else()
  set(CTOL_PYTHON_AVAILABLE OFF)
endif()
# On by default and built whenever pybind11 is found: a build folder configured before the
# packages were installed picks the module up at its next configure.
option(CTOL_BUILD_PYTHON "Build the Python module ctol and run its tests (when pybind11 is found)" ON)
if(CTOL_BUILD_PYTHON AND CTOL_PYTHON_AVAILABLE AND NOT CTOL_SANITIZE)
  add_subdirectory(python)
else()
  set(CTOL_PYTHON_SKIPPED "the Python module is not built (pybind11 or the Python headers not found, CTOL_BUILD_PYTHON off, or a sanitizer build): its tests are skipped")
  message(STATUS "ctol: ${CTOL_PYTHON_SKIPPED}")
  add_test(NAME python.skipped COMMAND ${CMAKE_COMMAND} -E echo "${CTOL_PYTHON_SKIPPED}")
  set_tests_properties(python.skipped PROPERTIES SKIP_REGULAR_EXPRESSION "tests are skipped")
endif()

cmake_minimum_required(VERSION 3.20)
project(ctol VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Reproduction of Al-Hiddabi and McClamroch, aggressive longitudinal aircraft tracking")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CTOL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CTOL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Catch2 2 REQUIRED)

add_library(ctol_warnings INTERFACE)
target_compile_options(ctol_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(CTOL_SANITIZE)
  target_compile_options(ctol_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=undefined)
  target_link_options(ctol_warnings INTERFACE -fsanitize=address,undefined)
endif()

# ---- the shared core ------------------------------------------------------------------------
file(GLOB CTOL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/*.cpp)
add_library(ctol_core ${CTOL_CORE_SOURCES})
add_library(ctol::core ALIAS ctol_core)
target_include_directories(ctol_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(ctol_core
  PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json ctol_warnings
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunnonlinsolfixedpoint_shared)

# ---- experiments: one program per figure or study ------------------------------------------
set(CTOL_RESULTS_DIR ${CMAKE_BINARY_DIR}/results)
file(GLOB CTOL_EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiments/*.cpp)
list(FILTER CTOL_EXPERIMENT_SOURCES EXCLUDE REGEX ".*/experiment_common\\.cpp$")
# The shared command line and error handling, compiled once (CLI11 is a heavy header).
add_library(ctol_experiment_common STATIC ${CMAKE_CURRENT_SOURCE_DIR}/experiments/experiment_common.cpp)
target_link_libraries(ctol_experiment_common PUBLIC ctol::core CLI11::CLI11)
target_compile_definitions(ctol_experiment_common PRIVATE CTOL_RESULTS_DIR="${CTOL_RESULTS_DIR}")
set(CTOL_EXPERIMENTS "")
foreach(source ${CTOL_EXPERIMENT_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ctol_experiment_common)
  target_compile_definitions(${name} PRIVATE CTOL_RESULTS_DIR="${CTOL_RESULTS_DIR}"
                                             CTOL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  list(APPEND CTOL_EXPERIMENTS ${name})
endforeach()

# ---- tests ----------------------------------------------------------------------------------
enable_testing()
include(Catch)
file(GLOB CTOL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp)
add_executable(ctol_tests ${CTOL_TEST_SOURCES})
target_link_libraries(ctol_tests PRIVATE ctol::core Catch2::Catch2)
target_compile_definitions(ctol_tests PRIVATE CTOL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                             CTOL_BINARY_DIR="${CMAKE_BINARY_DIR}")
# The experiment tests run the programs.
add_dependencies(ctol_tests ${CTOL_EXPERIMENTS})
catch_discover_tests(ctol_tests)

# Every experiment also runs as a smoke test on a short horizon (Drake's habit: examples never rot).
foreach(name ${CTOL_EXPERIMENTS})
  add_test(NAME smoke.${name}
           COMMAND ${name} --smoke --out ${CMAKE_BINARY_DIR}/smoke/${name})
endforeach()

# ---- benchmarks -----------------------------------------------------------------------------
if(CTOL_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  file(GLOB CTOL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(CTOL_BENCH_SOURCES)
    find_package(benchmark REQUIRED)
    add_executable(ctol_bench ${CTOL_BENCH_SOURCES})
    target_link_libraries(ctol_bench PRIVATE ctol::core benchmark::benchmark)
    # Run once with a minimal time so no benchmark rots.
    add_test(NAME smoke.ctol_bench COMMAND ctol_bench --benchmark_min_time=0.000001)
  endif()
endif()

# ---- sweeps across MPI ranks (issue 10): optional, the core never needs MPI -----------------
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  add_library(ctol_sweep_mpi STATIC ${CMAKE_CURRENT_SOURCE_DIR}/core/mpi/sweep_mpi.cpp)
  target_link_libraries(ctol_sweep_mpi PUBLIC ctol::core MPI::MPI_CXX)
  target_compile_definitions(ctol_sweep_mpi PUBLIC CTOL_HAVE_MPI)
  target_link_libraries(envelope PRIVATE ctol_sweep_mpi)
  target_link_libraries(robustness PRIVATE ctol_sweep_mpi)
  target_compile_definitions(ctol_tests PRIVATE CTOL_HAVE_MPI CTOL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

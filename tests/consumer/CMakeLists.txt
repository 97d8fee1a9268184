# A project that uses the installed ctol core, as a researcher's own code would (run by CTest).
cmake_minimum_required(VERSION 3.21)
project(ctol_consumer LANGUAGES CXX)
find_package(ctol 0.1 REQUIRED)
add_executable(ctol_consumer main.cpp)
target_link_libraries(ctol_consumer PRIVATE ctol::core)

cmake_minimum_required(VERSION 3.25)
project(endoscan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)

option(ENDOSCAN_WERROR "Treat warnings as errors" OFF)
option(ENDOSCAN_BUILD_TESTS "Build the tests" ON)
option(ENDOSCAN_BUILD_BENCHMARKS "Build the benchmarks" ON)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

# Our own warnings, applied per target so generated code is not held to them.
add_library(endoscan_warnings INTERFACE)
target_compile_options(endoscan_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${ENDOSCAN_WERROR}>:-Werror>)

set(ENDOSCAN_IDL_DIR ${PROJECT_SOURCE_DIR}/idl)
include(EndoscanIdl)
endoscan_generate_idl(TARGET endoscan_msgs IDL_DIR ${ENDOSCAN_IDL_DIR}
  OUT_DIR ${PROJECT_BINARY_DIR}/idl_gen)

add_subdirectory(components)
add_subdirectory(tools)

if(ENDOSCAN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# ROS 2 wire-compatibility tests: endoscan's Fast DDS side against an
# independent implementation, Eclipse Cyclone DDS (the ROS 2 default RMW).
#
# Expects ENDOSCAN_IDL_DIR (include root of the ROS 2 IDL, e.g.
# ${PROJECT_SOURCE_DIR}/idl) from the including project.

if(NOT ENDOSCAN_IDL_DIR)
  message(FATAL_ERROR "tests/interop: ENDOSCAN_IDL_DIR is not set")
endif()

# The peer is plain C (Cyclone's C API); the top-level project may be C++ only.
enable_language(C)
find_package(CycloneDDS REQUIRED)
# Debian's CycloneDDS export has no CycloneDDS::idlc target: use the tool.
find_program(CYCLONEDDS_IDLC idlc REQUIRED)

# ---------------------------------------------------------------- cyclone_gen
# ROS 2 message types used by the interop samples, with every IDL they include.
set(INTEROP_IDL_TYPES
  builtin_interfaces/msg/Time
  std_msgs/msg/Header
  geometry_msgs/msg/Point
  geometry_msgs/msg/Quaternion
  geometry_msgs/msg/Pose
  geometry_msgs/msg/PoseStamped
  sensor_msgs/msg/Image
  endoscan_msgs/msg/MosaicShift
  endoscan_msgs/msg/MosaicInfo
  # --messages scan
  geometry_msgs/msg/PoseWithCovariance
  geometry_msgs/msg/PoseWithCovarianceStamped
  nav_msgs/msg/Path
  crtk_msgs/msg/StringStamped
  endoscan_msgs/msg/ScanRequest
  endoscan_msgs/msg/ScanStatus
  endoscan_msgs/msg/SafetyStop
)
set(INTEROP_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/cyclone_gen)

set(INTEROP_IDL_FILES "")
foreach(type IN LISTS INTEROP_IDL_TYPES)
  list(APPEND INTEROP_IDL_FILES ${ENDOSCAN_IDL_DIR}/${type}.idl)
endforeach()

set(INTEROP_GEN_SOURCES "")
foreach(type IN LISTS INTEROP_IDL_TYPES)
  set(gen_c ${INTEROP_GEN_DIR}/${type}.c)
  set(gen_h ${INTEROP_GEN_DIR}/${type}.h)
  add_custom_command(
    OUTPUT ${gen_c} ${gen_h}
    # -t: no XTypes TypeInformation; ROS 2 endpoints send none and Fast DDS
    #     2.9 must match on the type name alone.
    # -b: keep pkg/msg/ in the output tree, because the generated headers
    #     include each other as "std_msgs/msg/Header.h".
    COMMAND ${CMAKE_COMMAND} -E make_directory ${INTEROP_GEN_DIR}
    COMMAND ${CYCLONEDDS_IDLC} -t -I ${ENDOSCAN_IDL_DIR} -b ${ENDOSCAN_IDL_DIR}
            -o ${INTEROP_GEN_DIR} ${ENDOSCAN_IDL_DIR}/${type}.idl
    # All IDL files, not just this one: idlc inlines the ops of nested types
    # (Header, Time, ...) into each descriptor.
    DEPENDS ${INTEROP_IDL_FILES}
    COMMENT "idlc (Cyclone C) ${type}.idl"
    VERBATIM
  )
  list(APPEND INTEROP_GEN_SOURCES ${gen_c})
endforeach()

# --------------------------------------------------------------- cyclone_peer
add_executable(cyclone_peer cyclone_peer.c ${INTEROP_GEN_SOURCES})
set_target_properties(cyclone_peer PROPERTIES
  C_STANDARD 11
  C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF
)
target_compile_options(cyclone_peer PRIVATE -Wall -Wextra)
target_include_directories(cyclone_peer PRIVATE
  ${INTEROP_GEN_DIR}
  ${CMAKE_CURRENT_SOURCE_DIR}
)
target_link_libraries(cyclone_peer PRIVATE CycloneDDS::ddsc)

# ===================================================================
# Fast DDS side: the interop GoogleTest goes here. It can include
# interop_samples.h from ${CMAKE_CURRENT_SOURCE_DIR} and run the peer via
# $<TARGET_FILE:cyclone_peer> (add_dependencies(<test> cyclone_peer)).
# ===================================================================

add_executable(interop_tests test_cyclone_interop.cpp)
target_include_directories(interop_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(interop_tests PRIVATE endoscan_core endoscan_test_support
  GTest::gtest_main endoscan_warnings)
target_compile_definitions(interop_tests PRIVATE CYCLONE_PEER="$<TARGET_FILE:cyclone_peer>")
add_dependencies(interop_tests cyclone_peer)
include(GoogleTest)
gtest_discover_tests(interop_tests PROPERTIES TIMEOUT 60 LABELS interop)

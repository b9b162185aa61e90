include(EmbedMsgDefs)
endoscan_embed_msg_defs(OUT_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_msg_defs.cpp
  IDL_DIR ${ENDOSCAN_IDL_DIR})

add_library(endoscan_core STATIC
  src/clock.cpp
  src/component.cpp
  src/context.cpp
  src/executor.cpp
  src/graph.cpp
  src/host.cpp
  src/launch.cpp
  src/logging.cpp
  src/msg_schema.cpp
  src/names.cpp
  src/node.cpp
  src/params.cpp
  src/publisher.cpp
  src/qos.cpp
  src/subscription.cpp
  src/supervisor.cpp
  src/wire_type.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_msg_defs.cpp)
file(GLOB extra_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cdr_yaml.cpp)
target_sources(endoscan_core PRIVATE ${extra_sources})
target_include_directories(endoscan_core PUBLIC include)
target_link_libraries(endoscan_core
  PUBLIC endoscan_msgs fastrtps fastcdr yaml-cpp spdlog::spdlog Threads::Threads
  PRIVATE endoscan_warnings)

# The Status type alone, for DDS-free libraries that return it.
add_library(endoscan_status INTERFACE)
target_include_directories(endoscan_status INTERFACE include)

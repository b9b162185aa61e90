# The viewer: the HTTP/WebSocket server (DDS-free, Boost.Beast) and, next, the viewer component.
foreach(part server overlay component)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

# HTTP + WebSocket server for the viewer's page (Boost.Beast, header-only over Boost.Asio).
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(Threads REQUIRED)
add_library(endoscan_viewer_server STATIC src/web_server.cpp)
target_include_directories(endoscan_viewer_server PUBLIC include)
target_link_libraries(endoscan_viewer_server PUBLIC endoscan_status
  PRIVATE Boost::system Threads::Threads endoscan_warnings)

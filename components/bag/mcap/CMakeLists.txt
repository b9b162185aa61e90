# MCAP files (https://mcap.dev/spec) written and read by hand: no MCAP C++ library is a Debian
# package. Chunks are compressed with Debian's zstd or lz4; CRCs come from zlib.
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

add_library(endoscan_mcap STATIC
  src/bag_info.cpp
  src/byte_io.cpp
  src/compression.cpp
  src/mcap_reader.cpp
  src/mcap_recover.cpp
  src/mcap_writer.cpp)
target_include_directories(endoscan_mcap PUBLIC include PRIVATE src)
target_link_libraries(endoscan_mcap
  PUBLIC endoscan_status
  PRIVATE ZLIB::ZLIB PkgConfig::ZSTD PkgConfig::LZ4 endoscan_warnings)

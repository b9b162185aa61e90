#pragma once
/// @file compression.hpp
/// Chunk compression as MCAP names it: "" (none), "zstd" (a zstd frame), "lz4" (an LZ4 frame).

#include "endoscan/core/status.hpp"

#include <cstdint>
#include <string_view>
#include <vector>

namespace endoscan::bag::detail {

/// Compresses `input` into `out` with `compression` ("zstd", "lz4"; "" copies). `level` is
/// zstd's level (lz4 uses its fast default).
core::Status compress(std::string_view compression, int level, const std::vector<std::uint8_t>& input,
                      std::vector<std::uint8_t>* out);

/// Decompresses a chunk's records into exactly `uncompressed_size` bytes; an unknown
/// compression, a damaged frame or a size other than promised is an error.
core::Status decompress(std::string_view compression, std::string_view input,
                        std::uint64_t uncompressed_size, std::vector<std::uint8_t>* out);

}  // namespace endoscan::bag::detail

#include "compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <string>

namespace endoscan::bag::detail {
namespace {

// A chunk's uncompressed size is the writer's claim; refuse claims no recording makes
// rather than allocate them.
constexpr std::uint64_t kMaxChunkBytes = 1ULL << 32U;

core::Status zstd_compress(int level, const std::vector<std::uint8_t>& input,
                           std::vector<std::uint8_t>* out) {
  out->resize(ZSTD_compressBound(input.size()));
  const std::size_t size = ZSTD_compress(out->data(), out->size(), input.data(), input.size(), level);
  if (ZSTD_isError(size) != 0U) {
    return core::Status::error(std::string("zstd compression failed: ") + ZSTD_getErrorName(size));
  }
  out->resize(size);
  return core::Status::ok();
}

core::Status lz4_compress(const std::vector<std::uint8_t>& input, std::vector<std::uint8_t>* out) {
  LZ4F_preferences_t preferences{};
  preferences.frameInfo.contentSize = input.size();
  out->resize(LZ4F_compressFrameBound(input.size(), &preferences));
  const std::size_t size =
      LZ4F_compressFrame(out->data(), out->size(), input.data(), input.size(), &preferences);
  if (LZ4F_isError(size) != 0U) {
    return core::Status::error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(size));
  }
  out->resize(size);
  return core::Status::ok();
}

core::Status zstd_decompress(std::string_view input, std::vector<std::uint8_t>* out) {
  const std::size_t size = ZSTD_decompress(out->data(), out->size(), input.data(), input.size());
  if (ZSTD_isError(size) != 0U) {
    return core::Status::error(std::string("zstd: ") + ZSTD_getErrorName(size));
  }
  if (size != out->size()) return core::Status::error("zstd: the chunk is shorter than its header says");
  return core::Status::ok();
}

core::Status lz4_decompress(std::string_view input, std::vector<std::uint8_t>* out) {
  LZ4F_dctx* context = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION)) != 0U) {
    return core::Status::error("lz4: no decompression context");
  }
  std::size_t written = 0;
  std::size_t read = 0;
  std::size_t hint = 1;
  while (hint != 0 && read < input.size() && written < out->size()) {
    std::size_t dst_size = out->size() - written;
    std::size_t src_size = input.size() - read;
    hint = LZ4F_decompress(context, out->data() + written, &dst_size, input.data() + read, &src_size,
                           nullptr);
    if (LZ4F_isError(hint) != 0U) {
      const std::string reason = LZ4F_getErrorName(hint);
      LZ4F_freeDecompressionContext(context);
      return core::Status::error("lz4: " + reason);
    }
    written += dst_size;
    read += src_size;
    if (dst_size == 0 && src_size == 0) break;
  }
  LZ4F_freeDecompressionContext(context);
  if (written != out->size()) return core::Status::error("lz4: the chunk is shorter than its header says");
  return core::Status::ok();
}

}  // namespace

core::Status compress(std::string_view compression, int level, const std::vector<std::uint8_t>& input,
                      std::vector<std::uint8_t>* out) {
  if (compression == "zstd") return zstd_compress(level, input, out);
  if (compression == "lz4") return lz4_compress(input, out);
  if (compression.empty()) {
    *out = input;
    return core::Status::ok();
  }
  return core::Status::error("unknown compression '" + std::string(compression) + "'");
}

core::Status decompress(std::string_view compression, std::string_view input,
                        std::uint64_t uncompressed_size, std::vector<std::uint8_t>* out) {
  if (uncompressed_size > kMaxChunkBytes) {
    return core::Status::error("chunk claims " + std::to_string(uncompressed_size) + " bytes");
  }
  if (compression.empty()) {
    if (input.size() != uncompressed_size) return core::Status::error("uncompressed chunk of the wrong size");
    out->assign(input.begin(), input.end());
    return core::Status::ok();
  }
  out->resize(static_cast<std::size_t>(uncompressed_size));
  if (compression == "zstd") return zstd_decompress(input, out);
  if (compression == "lz4") return lz4_decompress(input, out);
  return core::Status::error("unknown chunk compression '" + std::string(compression) +
                             "' (this reader knows zstd, lz4 and none)");
}

}  // namespace endoscan::bag::detail

#include "endoscan/fusion/cloud_files.hpp"

#include <cstring>
#include <fstream>

namespace endoscan::fusion {
namespace {

constexpr std::size_t kPlyVertexBytes = 3 * sizeof(float) + 4;
constexpr std::size_t kPcdPointBytes = 4 * sizeof(float);

core::Status open_for_writing(const std::string& path, std::ofstream* out) {
  out->open(path, std::ios::binary);
  if (*out) return core::Status::ok();
  return core::Status::error("cannot write '" + path + "': check the folder exists and is writable");
}

core::Status finish(const std::string& path, const std::ofstream& out) {
  return out ? core::Status::ok() : core::Status::error("writing '" + path + "' failed (disk full?)");
}

}  // namespace

core::Status write_fused_ply(const std::string& path, const std::vector<FusedPoint>& points) {
  std::ofstream out;
  if (core::Status s = open_for_writing(path, &out); !s) return s;
  out << "ply\nformat binary_little_endian 1.0\ncomment endoscan fused mosaics, left camera frame, metres\n"
      << "element vertex " << points.size() << '\n'
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar intensity\nend_header\n";
  std::string buffer(points.size() * kPlyVertexBytes, '\0');
  for (std::size_t i = 0; i < points.size(); ++i) {
    char* v = &buffer[i * kPlyVertexBytes];
    std::memcpy(v, points[i].xyz.data(), 3 * sizeof(float));  // x86/ARM are little-endian, as declared
    std::memset(v + 3 * sizeof(float), static_cast<char>(points[i].intensity), 4);
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  return finish(path, out);
}

core::Status write_fused_pcd(const std::string& path, const std::vector<FusedPoint>& points) {
  std::ofstream out;
  if (core::Status s = open_for_writing(path, &out); !s) return s;
  out << "# .PCD v0.7 - endoscan fused mosaics, left camera frame, metres\n"
      << "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      << "WIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size()
      << "\nDATA binary\n";
  std::string buffer(points.size() * kPcdPointBytes, '\0');
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float values[4] = {points[i].xyz.x(), points[i].xyz.y(), points[i].xyz.z(),
                             static_cast<float>(points[i].intensity)};
    std::memcpy(&buffer[i * kPcdPointBytes], values, sizeof(values));
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  return finish(path, out);
}

}  // namespace endoscan::fusion

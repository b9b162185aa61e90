#include "endoscan/stereo/ply_writer.hpp"

#include <cstring>
#include <fstream>
#include <sstream>

namespace endoscan::stereo {
namespace {

constexpr std::size_t kVertexBytes = 6 * sizeof(float) + 3;

const char* const kHeaderProperties =
    "property float x\nproperty float y\nproperty float z\n"
    "property float nx\nproperty float ny\nproperty float nz\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";

void pack_vertex(const SurfacePoint& p, char* out) {
  const float values[6] = {p.x, p.y, p.z, p.normal_x, p.normal_y, p.normal_z};
  std::memcpy(out, values, sizeof(values));  // x86/ARM are little-endian, as the header says
  out[24] = static_cast<char>(p.r);
  out[25] = static_cast<char>(p.g);
  out[26] = static_cast<char>(p.b);
}

SurfacePoint unpack_vertex(const char* in) {
  float values[6];
  std::memcpy(values, in, sizeof(values));
  SurfacePoint p;
  p.x = values[0];
  p.y = values[1];
  p.z = values[2];
  p.normal_x = values[3];
  p.normal_y = values[4];
  p.normal_z = values[5];
  p.r = static_cast<std::uint8_t>(in[24]);
  p.g = static_cast<std::uint8_t>(in[25]);
  p.b = static_cast<std::uint8_t>(in[26]);
  return p;
}

}  // namespace

core::Status write_ply(const std::string& path, const SurfaceCloud& cloud) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return core::Status::error("cannot write '" + path + "': check the folder exists and is writable");
  out << "ply\nformat binary_little_endian 1.0\ncomment endoscan surface, left camera frame, metres\n"
      << "element vertex " << cloud.points.size() << '\n' << kHeaderProperties;
  std::string buffer(cloud.points.size() * kVertexBytes, '\0');
  for (std::size_t i = 0; i < cloud.points.size(); ++i) pack_vertex(cloud.points[i], &buffer[i * kVertexBytes]);
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  return out ? core::Status::ok() : core::Status::error("writing '" + path + "' failed (disk full?)");
}

core::Status read_ply(const std::string& path, SurfaceCloud* cloud) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return core::Status::error("cannot read '" + path + "'");
  std::string line;
  std::size_t count = 0;
  bool header_done = false;
  while (!header_done && std::getline(in, line)) {
    std::istringstream words(line);
    std::string word, element;
    words >> word;
    if (word == "element" && (words >> element >> count) && element != "vertex") count = 0;
    header_done = word == "end_header";
  }
  if (!header_done) return core::Status::error("'" + path + "' is not a PLY file");
  std::string buffer(count * kVertexBytes, '\0');
  in.read(&buffer[0], static_cast<std::streamsize>(buffer.size()));
  if (!in) return core::Status::error("'" + path + "' is truncated");
  cloud->points.resize(count);
  for (std::size_t i = 0; i < count; ++i) cloud->points[i] = unpack_vertex(&buffer[i * kVertexBytes]);
  return core::Status::ok();
}

}  // namespace endoscan::stereo

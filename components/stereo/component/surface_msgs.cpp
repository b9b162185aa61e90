#include "surface_msgs.hpp"

#include "endoscan/core/node.hpp"

#include <array>
#include <cstring>

namespace endoscan::stereo {
namespace {

constexpr std::array<const char*, 7> kFieldNames{"x", "y", "z", "normal_x", "normal_y", "normal_z", "rgb"};
constexpr std::uint32_t kPointStep = 7 * sizeof(float);

float packed_rgb(const SurfacePoint& p) {
  const std::uint32_t rgb = (static_cast<std::uint32_t>(p.r) << 16U) |
                            (static_cast<std::uint32_t>(p.g) << 8U) | p.b;
  float value = 0.0F;
  std::memcpy(&value, &rgb, sizeof(value));
  return value;
}

void unpack_rgb(const std::uint8_t* bytes, SurfacePoint* p) {
  std::uint32_t rgb = 0;
  std::memcpy(&rgb, bytes, sizeof(rgb));
  p->r = static_cast<std::uint8_t>(rgb >> 16U);
  p->g = static_cast<std::uint8_t>(rgb >> 8U);
  p->b = static_cast<std::uint8_t>(rgb);
}

/// Offset of a float32 field, or -1 when the cloud has no such field.
int float_field_offset(const sensor_msgs::msg::PointCloud2& msg, const std::string& name) {
  for (const auto& field : msg.fields()) {
    if (field.name() == name) {
      return field.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32 ? static_cast<int>(field.offset()) : -2;
    }
  }
  return -1;
}

float read_float(const std::uint8_t* point, int offset) {
  float value = 0.0F;
  if (offset >= 0) std::memcpy(&value, point + offset, sizeof(value));
  return value;
}

}  // namespace

sensor_msgs::msg::PointCloud2 float_cloud_msg(const std::vector<std::string>& field_names, std::size_t points,
                                              std::int64_t stamp_ns, const std::string& frame_id) {
  sensor_msgs::msg::PointCloud2 msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  for (std::size_t i = 0; i < field_names.size(); ++i) {
    sensor_msgs::msg::PointField field;
    field.name(field_names[i]);
    field.offset(static_cast<std::uint32_t>(i * sizeof(float)));
    field.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    field.count(1);
    msg.fields().push_back(field);
  }
  const auto point_step = static_cast<std::uint32_t>(field_names.size() * sizeof(float));
  msg.height(1);
  msg.width(static_cast<std::uint32_t>(points));
  msg.is_bigendian(false);
  msg.point_step(point_step);
  msg.row_step(point_step * msg.width());
  msg.is_dense(true);
  msg.data().resize(static_cast<std::size_t>(msg.row_step()));
  return msg;
}

sensor_msgs::msg::PointCloud2 to_point_cloud2(const SurfaceCloud& cloud, std::int64_t stamp_ns,
                                              const std::string& frame_id) {
  sensor_msgs::msg::PointCloud2 msg =
      float_cloud_msg({kFieldNames.begin(), kFieldNames.end()}, cloud.points.size(), stamp_ns, frame_id);
  std::uint8_t* out = msg.data().data();
  for (const SurfacePoint& p : cloud.points) {
    const std::array<float, 7> values{p.x, p.y, p.z, p.normal_x, p.normal_y, p.normal_z, packed_rgb(p)};
    std::memcpy(out, values.data(), kPointStep);
    out += kPointStep;
  }
  return msg;
}

core::Status from_point_cloud2(const sensor_msgs::msg::PointCloud2& msg, SurfaceCloud* cloud) {
  std::array<int, 7> offsets{};
  for (std::size_t i = 0; i < kFieldNames.size(); ++i) offsets[i] = float_field_offset(msg, kFieldNames[i]);
  for (std::size_t i = 0; i < 3; ++i) {
    if (offsets[i] < 0) return core::Status::error(std::string("PointCloud2 has no float32 field '") + kFieldNames[i] + "'");
  }
  const std::size_t count = static_cast<std::size_t>(msg.width()) * msg.height();
  if (msg.is_bigendian() || msg.point_step() < 12 || msg.data().size() < count * msg.point_step()) {
    return core::Status::error("PointCloud2 data does not match width x height x point_step (or is big-endian)");
  }
  cloud->points.assign(count, SurfacePoint{});
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* point = msg.data().data() + i * msg.point_step();
    SurfacePoint& p = cloud->points[i];
    p.x = read_float(point, offsets[0]);
    p.y = read_float(point, offsets[1]);
    p.z = read_float(point, offsets[2]);
    p.normal_x = read_float(point, offsets[3]);
    p.normal_y = read_float(point, offsets[4]);
    p.normal_z = read_float(point, offsets[5]);
    if (offsets[6] >= 0) unpack_rgb(point + offsets[6], &p);
  }
  return core::Status::ok();
}

sensor_msgs::msg::CameraInfo to_camera_info_msg(const CameraInfoArrays& info, std::int64_t stamp_ns,
                                                const std::string& frame_id) {
  sensor_msgs::msg::CameraInfo msg;
  msg.header().stamp(core::to_time_msg(stamp_ns));
  msg.header().frame_id(frame_id);
  msg.width(static_cast<std::uint32_t>(info.width_px));
  msg.height(static_cast<std::uint32_t>(info.height_px));
  msg.distortion_model(info.distortion_model);
  msg.d(info.d);
  msg.k(info.k);
  msg.r(info.r);
  msg.p(info.p);
  return msg;
}

CameraCalibration from_camera_info_msg(const sensor_msgs::msg::CameraInfo& msg,
                                       const std::string& camera_name) {
  CameraInfoArrays arrays;
  arrays.width_px = static_cast<int>(msg.width());
  arrays.height_px = static_cast<int>(msg.height());
  arrays.distortion_model = msg.distortion_model();
  arrays.d = msg.d();
  arrays.k = msg.k();
  arrays.r = msg.r();
  arrays.p = msg.p();
  return from_camera_info_arrays(arrays, camera_name);
}

}  // namespace endoscan::stereo

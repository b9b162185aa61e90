#include "ros_image.hpp"

#include "endoscan/core/node.hpp"

#include <opencv2/imgproc.hpp>

namespace endoscan::stereo {
namespace {

int cv_type_of(const std::string& encoding) {
  if (encoding == "bgr8" || encoding == "rgb8") return CV_8UC3;
  if (encoding == "mono8") return CV_8UC1;
  if (encoding == "32FC1") return CV_32FC1;
  return -1;
}

}  // namespace

core::Status from_image_msg(const sensor_msgs::msg::Image& msg, cv::Mat* image) {
  const int type = cv_type_of(msg.encoding());
  if (type < 0) return core::Status::error("image encoding '" + msg.encoding() + "' is not bgr8, rgb8, mono8 or 32FC1");
  if (msg.is_bigendian() != 0 && type == CV_32FC1) return core::Status::error("big-endian 32FC1 images are not supported");
  const std::size_t row_bytes = static_cast<std::size_t>(msg.width()) * CV_ELEM_SIZE(type);
  if (msg.height() == 0 || msg.width() == 0) return core::Status::error("image is empty (0 rows or columns)");
  if (msg.step() < row_bytes || msg.data().size() < static_cast<std::size_t>(msg.step()) * msg.height()) {
    return core::Status::error("image data (" + std::to_string(msg.data().size()) + " bytes, step " +
                               std::to_string(msg.step()) + ") does not hold " + std::to_string(msg.height()) +
                               " rows of " + std::to_string(row_bytes) + " bytes");
  }
  // The message's buffer is const: wrap it, then copy into an image of our own.
  const cv::Mat view(static_cast<int>(msg.height()), static_cast<int>(msg.width()), type,
                     const_cast<std::uint8_t*>(msg.data().data()), msg.step());  // NOLINT(cppcoreguidelines-pro-type-const-cast)
  if (msg.encoding() == "rgb8") {
    cv::cvtColor(view, *image, cv::COLOR_RGB2BGR);
  } else {
    view.copyTo(*image);
  }
  return core::Status::ok();
}

core::Status to_image_msg(const cv::Mat& image, std::int64_t stamp_ns, const std::string& frame_id,
                          sensor_msgs::msg::Image* msg) {
  switch (image.type()) {
    case CV_8UC3: msg->encoding("bgr8"); break;
    case CV_8UC1: msg->encoding("mono8"); break;
    case CV_32FC1: msg->encoding("32FC1"); break;
    default: return core::Status::error("only bgr8, mono8 and 32FC1 images can be published");
  }
  msg->header().stamp(core::to_time_msg(stamp_ns));
  msg->header().frame_id(frame_id);
  const cv::Mat packed = image.isContinuous() ? image : image.clone();
  msg->height(static_cast<std::uint32_t>(packed.rows));
  msg->width(static_cast<std::uint32_t>(packed.cols));
  msg->step(static_cast<std::uint32_t>(static_cast<std::size_t>(packed.cols) * packed.elemSize()));
  msg->is_bigendian(0);
  msg->data().assign(packed.data, packed.data + packed.total() * packed.elemSize());
  return core::Status::ok();
}

}  // namespace endoscan::stereo

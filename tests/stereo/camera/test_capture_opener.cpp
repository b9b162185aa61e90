// Addresses are routed to the right backend and missing devices are clear errors.
#include "endoscan/stereo/capture_opener.hpp"
#include "endoscan/stereo/stereo_source.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

namespace endoscan::stereo {
namespace {

using core::Status;

std::string missing_device() { return "/dev/video_missing_" + std::to_string(::getpid()); }

TEST(CaptureOpener, DevicePathsAndIndicesUseV4l2UrlsAndPipelinesAnyBackend) {
  EXPECT_TRUE(is_v4l2_address("/dev/video0"));
  EXPECT_TRUE(is_v4l2_address("2"));
  EXPECT_FALSE(is_v4l2_address("session/left.avi"));
  EXPECT_TRUE(is_stream_address("rtsp://10.0.0.5/left"));
  EXPECT_TRUE(is_stream_address("v4l2src device=/dev/video0 ! videoconvert ! appsink"));
  EXPECT_FALSE(is_stream_address("/tmp/left.avi"));
}

TEST(CaptureOpener, MissingDeviceIsAnErrorNamingThePath) {
  cv::VideoCapture capture;
  const Status status = open_capture(missing_device(), {}, &capture);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find(missing_device()), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("does not exist"), std::string::npos) << status.message();
  EXPECT_FALSE(capture.isOpened());
}

TEST(CaptureOpener, FileThatIsNoVideoIsAnError) {
  cv::VideoCapture capture;
  const Status status = open_capture("/etc/hostname", {}, &capture);
  EXPECT_FALSE(status.is_ok());
}

TEST(StereoSourceKinds, NamesRoundTrip) {
  for (const char* name : {"two_devices", "side_by_side", "line_interlaced", "video_files"}) {
    SourceKind kind{};
    ASSERT_TRUE(parse(name, &kind)) << name;
    EXPECT_STREQ(to_string(kind), name);
  }
  SourceKind kind{};
  EXPECT_FALSE(parse("usb", &kind));
}

TEST(StereoSourceKinds, TwoMissingDevicesFailToOpenWithoutThrowing) {
  StereoSourceOptions options;
  options.left = missing_device() + "_l";
  options.right = missing_device() + "_r";
  auto source = make_stereo_source(options);
  const Status status = source->open();
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("left"), std::string::npos) << status.message();
  EXPECT_FALSE(source->is_open());
  StereoPair pair;
  EXPECT_FALSE(source->grab(&pair).is_ok());
  EXPECT_FALSE(source->finished());
}

TEST(StereoSourceKinds, SameDeviceTwiceIsRefused) {
  StereoSourceOptions options;
  options.left = "/dev/video0";
  options.right = "/dev/video0";
  const Status status = make_stereo_source(options)->open();
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("same device"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace endoscan::stereo

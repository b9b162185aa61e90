/*
 * Expected values shared by the Fast DDS interop GoogleTest (C++) and
 * cyclone_peer (C). Both sides build their samples from these constants and
 * compare received samples field by field against them, so a wire-level
 * incompatibility (type name, layout, encapsulation, QoS) shows up as a
 * missing or mismatching sample.
 *
 * Doubles are compared exactly: CDR carries IEEE-754 bits unchanged and both
 * sides start from the same literals.
 */
#ifndef ENDOSCAN_TESTS_INTEROP_INTEROP_SAMPLES_H
#define ENDOSCAN_TESTS_INTEROP_INTEROP_SAMPLES_H

#include <stddef.h>
#include <stdint.h>
#ifndef __cplusplus
#include <stdbool.h> /* true/false below; C++ has them built in */
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* DDS topic names: ROS 2 topic /interop/... is DDS topic rt/interop/... */
#define INTEROP_TOPIC_FROM_FASTDDS_POSE  "rt/interop/from_fastdds/pose"
#define INTEROP_TOPIC_FROM_FASTDDS_IMAGE "rt/interop/from_fastdds/image"
#define INTEROP_TOPIC_FROM_CYCLONE_POSE  "rt/interop/from_cyclone/pose"
#define INTEROP_TOPIC_FROM_CYCLONE_IMAGE "rt/interop/from_cyclone/image"
/* The mosaic messages use their real topics (ARCHITECTURE.md section 5) in
 * both directions; header.frame_id tells the sender apart. */
#define INTEROP_TOPIC_MOSAIC_SHIFT "rt/mosaic/shift"
#define INTEROP_TOPIC_MOSAIC_INFO  "rt/mosaic/info"
/* The autonomous-scan messages, likewise on their real topics. */
#define INTEROP_TOPIC_SCAN_REQUEST    "rt/scan/request"
#define INTEROP_TOPIC_SCAN_STATUS     "rt/scan/status"
#define INTEROP_TOPIC_SAFETY_STOP     "rt/safety/stop"
#define INTEROP_TOPIC_PROBE_POSE      "rt/probe/pose"
#define INTEROP_TOPIC_SCAN_TRAJECTORY "rt/scan/trajectory"
#define INTEROP_TOPIC_SERVO_STATUS    "rt/servo/status"

/* DDS type names as ROS 2 (rmw_fastrtps / rmw_cyclonedds) register them. */
#define INTEROP_TYPE_POSE_STAMPED "geometry_msgs::msg::dds_::PoseStamped_"
#define INTEROP_TYPE_IMAGE        "sensor_msgs::msg::dds_::Image_"
#define INTEROP_TYPE_MOSAIC_SHIFT "endoscan_msgs::msg::dds_::MosaicShift_"
#define INTEROP_TYPE_MOSAIC_INFO  "endoscan_msgs::msg::dds_::MosaicInfo_"
#define INTEROP_TYPE_SCAN_REQUEST "endoscan_msgs::msg::dds_::ScanRequest_"
#define INTEROP_TYPE_SCAN_STATUS  "endoscan_msgs::msg::dds_::ScanStatus_"
#define INTEROP_TYPE_SAFETY_STOP  "endoscan_msgs::msg::dds_::SafetyStop_"
#define INTEROP_TYPE_POSE_WITH_COVARIANCE_STAMPED "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_"
#define INTEROP_TYPE_PATH           "nav_msgs::msg::dds_::Path_"
#define INTEROP_TYPE_STRING_STAMPED "crtk_msgs::msg::dds_::StringStamped_"

/* header.frame_id tells which implementation sent the sample. */
#define INTEROP_FRAME_ID_FASTDDS "fastdds"
#define INTEROP_FRAME_ID_CYCLONE "cyclone"

/* header.stamp, same for every message. */
#define INTEROP_STAMP_SEC     ((int32_t)1234567)
#define INTEROP_STAMP_NANOSEC ((uint32_t)890123456u)

/* PoseStamped.pose */
#define INTEROP_POSITION_X 0.1
#define INTEROP_POSITION_Y (-0.2)
#define INTEROP_POSITION_Z 0.0753
/* Unit quaternion (1,2,3,4)/sqrt(30): every component distinct and non-zero,
 * so a swapped or dropped field cannot go unnoticed. */
#define INTEROP_ORIENTATION_X 0.18257418583505536
#define INTEROP_ORIENTATION_Y 0.3651483716701107
#define INTEROP_ORIENTATION_Z 0.5477225575051661
#define INTEROP_ORIENTATION_W 0.7302967433402214

/* Image: 300x300 mono8 = 90000 bytes, larger than one UDP datagram (64 KB),
 * so it also exercises DATA_FRAG reassembly between the implementations. */
#define INTEROP_IMAGE_HEIGHT       ((uint32_t)300u)
#define INTEROP_IMAGE_WIDTH        ((uint32_t)300u)
#define INTEROP_IMAGE_ENCODING     "mono8"
#define INTEROP_IMAGE_IS_BIGENDIAN ((uint8_t)0u)
#define INTEROP_IMAGE_STEP         ((uint32_t)300u)
#define INTEROP_IMAGE_SIZE         ((size_t)INTEROP_IMAGE_STEP * INTEROP_IMAGE_HEIGHT)

/* MosaicShift and MosaicInfo: every field non-zero and distinct from its
 * neighbours, so a swapped, dropped or misaligned field changes a value.
 * The uint64 values have a different byte in each position (byte order and
 * the high 32 bits show). The booleans differ from each other, so swapping
 * them shows; a dropped boolean shifts what follows. */
#define INTEROP_REGION_ID "region_7"
#define INTEROP_SHIFT_FRAME_SEQUENCE ((uint64_t)0x0123456789ABCDEFull)
#define INTEROP_SHIFT_DX_UM 1.25
#define INTEROP_SHIFT_DY_UM (-2.5)
#define INTEROP_SHIFT_X_UM 123.456
#define INTEROP_SHIFT_Y_UM (-654.321)
#define INTEROP_SHIFT_NCC 0.875
#define INTEROP_SHIFT_VALID true
#define INTEROP_SHIFT_DRIFT_CORRECTED false

#define INTEROP_INFO_UM_PER_PIXEL 0.6875
#define INTEROP_INFO_WIDTH_PX ((uint32_t)1234u)
#define INTEROP_INFO_HEIGHT_PX ((uint32_t)987u)
#define INTEROP_INFO_ORIGIN_X_PX 617.25
#define INTEROP_INFO_ORIGIN_Y_PX 493.75
#define INTEROP_INFO_EXTENT_X_UM 2345.5
#define INTEROP_INFO_EXTENT_Y_UM 1876.125
#define INTEROP_INFO_FRAME_COUNT ((uint64_t)0x1122334455667788ull)
#define INTEROP_INFO_ORIGIN_POSE_KNOWN true
/* origin_pose: other values than PoseStamped's, unit quaternion (2,3,5,7)/sqrt(87). */
#define INTEROP_INFO_POSITION_X 0.012
#define INTEROP_INFO_POSITION_Y (-0.034)
#define INTEROP_INFO_POSITION_Z 0.056
#define INTEROP_INFO_ORIENTATION_X 0.21442250696755896
#define INTEROP_INFO_ORIENTATION_Y 0.3216337604513384
#define INTEROP_INFO_ORIENTATION_Z 0.5360562674188973
#define INTEROP_INFO_ORIENTATION_W 0.7504787743864564

/* Scan messages, same rules as above. The uint8 fields of ScanRequest carry
 * wire test values, not valid enum constants: the enums have only 0..3, so
 * three non-zero, distinct, asymmetric bytes cannot all be valid, and the
 * transport does not care. */
#define INTEROP_SCAN_REGION_ID "region_scan_4"
#define INTEROP_REQUEST_TARGET_MODE ((uint8_t)0x5Au)
#define INTEROP_REQUEST_TARGET_U_PX 321.5
#define INTEROP_REQUEST_TARGET_V_PX 234.25
#define INTEROP_REQUEST_TARGET_X 0.0125
#define INTEROP_REQUEST_TARGET_Y (-0.0175)
#define INTEROP_REQUEST_TARGET_Z 0.0875
#define INTEROP_REQUEST_PATTERN ((uint8_t)0xA6u)
#define INTEROP_REQUEST_WIDTH_MM 4.5
#define INTEROP_REQUEST_LINE_SPACING_UM 118.75
#define INTEROP_REQUEST_POINT_SPACING_UM 35.5
#define INTEROP_REQUEST_SPEED_MM_S 1.75
#define INTEROP_REQUEST_COMMAND ((uint8_t)0xC3u)

#define INTEROP_STATUS_STATE "LOCAL"
#define INTEROP_STATUS_WAYPOINT_INDEX ((uint32_t)0x0A0B0C0Du)
#define INTEROP_STATUS_WAYPOINT_COUNT ((uint32_t)0x10203040u)
#define INTEROP_STATUS_PROGRESS_FRACTION 0.375
#define INTEROP_STATUS_COVERAGE_FRACTION 0.8125
#define INTEROP_STATUS_IN_CONTACT true
#define INTEROP_STATUS_MESSAGE "raster line 3 of 8"

#define INTEROP_STOP_ACTIVE true
#define INTEROP_STOP_SOURCE "interop_pedal"
#define INTEROP_STOP_REASON "foot pedal released"

#define INTEROP_SERVO_STATUS_STRING "tracking waypoint 17 of 240"

/* /probe/pose: unit quaternion (3,5,7,11)/sqrt(204). */
#define INTEROP_PROBE_POSITION_X 0.0231
#define INTEROP_PROBE_POSITION_Y (-0.0452)
#define INTEROP_PROBE_POSITION_Z 0.0673
#define INTEROP_PROBE_ORIENTATION_X 0.21004201260420147
#define INTEROP_PROBE_ORIENTATION_Y 0.3500700210070024
#define INTEROP_PROBE_ORIENTATION_Z 0.4900980294098034
#define INTEROP_PROBE_ORIENTATION_W 0.7701540462154054
#define INTEROP_COVARIANCE_SIZE ((size_t)36u)

/* Covariance element i (row-major 6x6): each one distinct, alternating sign,
 * exact in binary, so a transposed, shifted or truncated array shows. */
static inline double interop_covariance(size_t i)
{
  return (i % 2u == 0u ? 1.0 : -1.0) * (double)(i + 1u) / 64.0;
}

/* /scan/trajectory: nav_msgs/Path with these poses (header.frame_id of the
 * Path itself tells the sender apart, like every other message). Stamps,
 * frame ids and poses all differ between the poses, so a dropped, repeated
 * or reordered element shows. */
#define INTEROP_PATH_POSE_COUNT 3
struct interop_path_pose {
  int32_t sec;
  uint32_t nanosec;
  const char *frame_id;
  double position[3];    /* x, y, z */
  double orientation[4]; /* x, y, z, w: unit quaternions (1,3,5,9), (2,7,8,9), (4,6,9,10) normalised */
};
static const struct interop_path_pose INTEROP_PATH_POSES[INTEROP_PATH_POSE_COUNT] = {
  { 1234601, 111111111u, "camera_a", { 0.011, -0.021, 0.031 },
    { 0.09284766908852593, 0.2785430072655778, 0.4642383454426297, 0.8356290217967335 } },
  { 1234602, 222222222u, "camera_b", { 0.012, -0.022, 0.032 },
    { 0.1421338109037403, 0.49746833816309105, 0.5685352436149612, 0.6396021490668313 } },
  { 1234603, 333333333u, "camera_c", { 0.013, -0.023, 0.033 },
    { 0.26204871283216735, 0.39307306924825103, 0.5896096038723766, 0.6551217820804184 } },
};

/* Pixel i of the image. The row term (i/300) breaks the period-256 pattern
 * of i*7, so a shifted or reordered row changes the content. */
static inline uint8_t interop_image_pixel(size_t i)
{
  return (uint8_t)((i * 7u + i / 300u) & 0xFFu);
}

#ifdef __cplusplus
}
#endif

#endif /* ENDOSCAN_TESTS_INTEROP_INTEROP_SAMPLES_H */

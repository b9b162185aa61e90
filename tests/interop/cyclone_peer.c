/*
 * cyclone_peer: an independent DDS implementation (Eclipse Cyclone DDS 0.10,
 * the ROS 2 default RMW) used to prove that endoscan's Fast DDS endpoints
 * are ROS 2 wire compatible.
 *
 *   cyclone_peer recv --domain D --timeout-ms T [--topics-from fastdds|cyclone]
 *   cyclone_peer send --domain D --duration-ms T
 *   common options: [--messages pose-image|mosaic|scan]  (default pose-image)
 *                   [--trace VERBOSITY]   (Cyclone tracing to stderr, e.g. config, fine)
 *
 * --messages picks the message set: "pose-image" is one PoseStamped and one
 * Image (rt/interop/from_<sender>/pose, .../image), "mosaic" one
 * endoscan_msgs MosaicShift and one MosaicInfo (rt/mosaic/shift,
 * rt/mosaic/info, the same topics in both directions), "scan" the six
 * messages of the autonomous scan on their real topics (rt/scan/request,
 * rt/scan/status, rt/safety/stop, rt/probe/pose, rt/scan/trajectory,
 * rt/servo/status), also in both directions.
 *
 * recv waits for one sample of each type in the set, sent from Fast DDS,
 * checks every field (every pixel) against interop_samples.h and prints one
 * line per topic on stdout: "OK pose", "MISMATCH image: <field> ...",
 * "TIMEOUT shift: ...". Samples whose header.frame_id is not the sender's
 * are counted and ignored (see check_one()). Exit 0 = all intact, 1 = a
 * mismatch (wins over a timeout), 2 = a topic never arrived, 3 = usage or DDS
 * setup error.
 * "--topics-from cyclone" reads the from_cyclone topics instead and expects
 * frame_id "cyclone": a self-test against "cyclone_peer send".
 *
 * send publishes the set on the from_cyclone topics at 20 Hz with frame_id
 * "cyclone" until the duration has elapsed, then exits 0. Transient-local
 * topics are written once, at the start, before any reader can have matched:
 * a reader only gets them from the writer's durable history.
 *
 * Topics use the ROS 2 DDS type names and the ROS 2 default QoS (reliable,
 * volatile, keep last 10), except rt/safety/stop and rt/scan/trajectory:
 * reliable, transient local (ARCHITECTURE.md section 5). Traffic is confined
 * to 127.0.0.1 (see config_xml()).
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "crtk_msgs/msg/StringStamped.h"
#include "dds/dds.h"
#include "endoscan_msgs/msg/MosaicInfo.h"
#include "endoscan_msgs/msg/MosaicShift.h"
#include "endoscan_msgs/msg/SafetyStop.h"
#include "endoscan_msgs/msg/ScanRequest.h"
#include "endoscan_msgs/msg/ScanStatus.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "geometry_msgs/msg/PoseWithCovarianceStamped.h"
#include "nav_msgs/msg/Path.h"
#include "sensor_msgs/msg/Image.h"

#include "interop_samples.h"

enum { EXIT_INTACT = 0, EXIT_MISMATCH = 1, EXIT_TIMEOUT = 2, EXIT_SETUP = 3 };

#define PUBLISH_PERIOD DDS_MSECS(50) /* 20 Hz */
#define WHY_LEN 256

/* Every message type the peer speaks; indexes TYPES[] and direction.topic[]. */
enum msg_kind {
  KIND_POSE, KIND_IMAGE, KIND_SHIFT, KIND_INFO,
  KIND_REQUEST, KIND_STATUS, KIND_STOP, KIND_PROBE_POSE, KIND_TRAJECTORY, KIND_SERVO_STATUS,
  KIND_COUNT
};

/* A message set is exchanged as a whole: recv waits for each of its types. */
#define MAX_SET_SIZE 6
struct msg_set {
  const char *name; /* --messages value */
  int size;
  enum msg_kind kind[MAX_SET_SIZE];
};
static const struct msg_set SETS[] = {
  { "pose-image", 2, { KIND_POSE, KIND_IMAGE } },
  { "mosaic", 2, { KIND_SHIFT, KIND_INFO } },
  { "scan", 6, { KIND_REQUEST, KIND_STATUS, KIND_STOP, KIND_PROBE_POSE, KIND_TRAJECTORY, KIND_SERVO_STATUS } },
};

struct options {
  bool send;
  int domain;
  int64_t ms;                /* recv: timeout, send: duration */
  bool from_cyclone;         /* recv only: self-test topics */
  const struct msg_set *set; /* one of SETS[] */
  const char *trace;         /* Cyclone Tracing/Verbosity, NULL = off */
};

/* Names of one direction (from_fastdds or from_cyclone). */
struct direction {
  const char *topic[KIND_COUNT];
  const char *frame_id;
};

/* Topics used unchanged in both directions (header.frame_id tells the sender). */
#define SHARED_TOPICS                                                                                     \
  [KIND_SHIFT] = INTEROP_TOPIC_MOSAIC_SHIFT, [KIND_INFO] = INTEROP_TOPIC_MOSAIC_INFO,                     \
  [KIND_REQUEST] = INTEROP_TOPIC_SCAN_REQUEST, [KIND_STATUS] = INTEROP_TOPIC_SCAN_STATUS,                 \
  [KIND_STOP] = INTEROP_TOPIC_SAFETY_STOP, [KIND_PROBE_POSE] = INTEROP_TOPIC_PROBE_POSE,                  \
  [KIND_TRAJECTORY] = INTEROP_TOPIC_SCAN_TRAJECTORY, [KIND_SERVO_STATUS] = INTEROP_TOPIC_SERVO_STATUS

static const struct direction FROM_FASTDDS = {
  { [KIND_POSE] = INTEROP_TOPIC_FROM_FASTDDS_POSE, [KIND_IMAGE] = INTEROP_TOPIC_FROM_FASTDDS_IMAGE, SHARED_TOPICS },
  INTEROP_FRAME_ID_FASTDDS
};
static const struct direction FROM_CYCLONE = {
  { [KIND_POSE] = INTEROP_TOPIC_FROM_CYCLONE_POSE, [KIND_IMAGE] = INTEROP_TOPIC_FROM_CYCLONE_IMAGE, SHARED_TOPICS },
  INTEROP_FRAME_ID_CYCLONE
};

/* ------------------------------------------------------------------ setup */

static void usage(void)
{
  fprintf(stderr,
          "usage: cyclone_peer recv --domain D --timeout-ms T [--topics-from fastdds|cyclone]\n"
          "                         [--messages pose-image|mosaic|scan] [--trace V]\n"
          "       cyclone_peer send --domain D --duration-ms T [--messages pose-image|mosaic|scan] [--trace V]\n");
}

static bool parse_int(const char *s, long long lo, long long hi, long long *out)
{
  char *end = NULL;
  long long v = strtoll(s, &end, 10);
  if (end == s || *end != '\0' || v < lo || v > hi)
    return false;
  *out = v;
  return true;
}

static const struct msg_set *find_set(const char *name)
{
  for (size_t i = 0; i < sizeof(SETS) / sizeof(SETS[0]); i++)
    if (strcmp(SETS[i].name, name) == 0)
      return &SETS[i];
  return NULL;
}

/* One "--name value" pair; false on an unknown name or a bad value. */
static bool parse_option(struct options *o, const char *name, const char *val, bool *have_ms)
{
  long long v;
  if (strcmp(name, "--domain") == 0 && parse_int(val, 0, 232, &v)) {
    o->domain = (int)v;
  } else if (strcmp(name, o->send ? "--duration-ms" : "--timeout-ms") == 0 &&
             parse_int(val, 0, INT64_C(86400000), &v)) {
    o->ms = v;
    *have_ms = true;
  } else if (!o->send && strcmp(name, "--topics-from") == 0 &&
             (strcmp(val, "fastdds") == 0 || strcmp(val, "cyclone") == 0)) {
    o->from_cyclone = strcmp(val, "cyclone") == 0;
  } else if (strcmp(name, "--messages") == 0 && find_set(val) != NULL) {
    o->set = find_set(val);
  } else if (strcmp(name, "--trace") == 0) {
    o->trace = val;
  } else {
    return false;
  }
  return true;
}

static bool parse_args(int argc, char **argv, struct options *o)
{
  bool have_domain = false, have_ms = false;
  memset(o, 0, sizeof(*o));
  o->set = &SETS[0];
  if (argc < 2 || (strcmp(argv[1], "send") != 0 && strcmp(argv[1], "recv") != 0))
    return false;
  o->send = strcmp(argv[1], "send") == 0;
  for (int i = 2; i < argc; i += 2) {
    if (i + 1 >= argc || !parse_option(o, argv[i], argv[i + 1], &have_ms)) {
      fprintf(stderr, "cyclone_peer: bad or incomplete option '%s'\n", argv[i]);
      return false;
    }
    have_domain = have_domain || strcmp(argv[i], "--domain") == 0;
  }
  return have_domain && have_ms;
}

/* Loopback only: this host must never send to a non-loopback address, so bind
 * to 127.0.0.1, never use multicast, and find peers by unicast SPDP to the
 * well-known RTPS ports on 127.0.0.1 (7400 + 250*domain + 10 + 2*index for
 * participant index 0..MaxAutoParticipantIndex). ParticipantIndex auto makes
 * Cyclone itself listen on such a well-known port, so a Fast DDS peer that
 * only knows "initial peer 127.0.0.1" finds it too. Shared memory (iceoryx)
 * is compiled into Debian's build but stays off: Fast DDS cannot use it. */
static const char *config_xml(const char *trace)
{
  static char xml[1024];
  char tracing[160] = "";
  if (trace != NULL)
    snprintf(tracing, sizeof(tracing),
             "<Tracing><Verbosity>%.24s</Verbosity><OutputFile>stderr</OutputFile></Tracing>", trace);
  snprintf(xml, sizeof(xml),
           "<CycloneDDS><Domain id=\"any\">"
           "<General>"
           "<Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
           "<AllowMulticast>false</AllowMulticast>"
           "</General>"
           "<Discovery>"
           "<ParticipantIndex>auto</ParticipantIndex>"
           "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
           "<Peers><Peer address=\"127.0.0.1\"/></Peers>"
           "</Discovery>"
           "<SharedMemory><Enable>false</Enable></SharedMemory>"
           "%s"
           "</Domain></CycloneDDS>",
           tracing);
  return xml;
}

/* idlc names the type after the IDL module path ("geometry_msgs::msg::
 * PoseStamped"); ROS 2 endpoints use "geometry_msgs::msg::dds_::PoseStamped_"
 * and DDS matches on that string, so copy the descriptor with the ROS name.
 * The members are const, hence a fresh initializer instead of an assignment. */
static dds_topic_descriptor_t ros_descriptor(const dds_topic_descriptor_t *gen, const char *ros_type)
{
  dds_topic_descriptor_t d = {
    .m_size = gen->m_size,
    .m_align = gen->m_align,
    .m_flagset = gen->m_flagset,
    .m_nkeys = gen->m_nkeys,
    .m_typename = ros_type,
    .m_keys = gen->m_keys,
    .m_nops = gen->m_nops,
    .m_ops = gen->m_ops,
    .m_meta = gen->m_meta,
    .type_information = gen->type_information,
    .type_mapping = gen->type_mapping,
    .restrict_data_representation = gen->restrict_data_representation,
  };
  return d;
}

/* ROS 2 default profile, or with transient-local durability (a transient-local
 * reader does not match a volatile writer, so this also checks that our side
 * offers it). XCDR1 is set explicitly because ROS 2 (and Fast DDS 2.9) only
 * speak plain CDR; an XCDR2 offer would not match. */
static dds_qos_t *ros_qos(bool transient_local)
{
  static const dds_data_representation_id_t xcdr1[] = { DDS_DATA_REPRESENTATION_XCDR1 };
  dds_qos_t *qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_data_representation(qos, 1, xcdr1);
  return qos;
}

static dds_entity_t create_participant(const struct options *o)
{
  dds_entity_t domain = dds_create_domain((dds_domainid_t)o->domain, config_xml(o->trace));
  if (domain < 0) {
    fprintf(stderr, "cyclone_peer: dds_create_domain(%d): %s\n", o->domain, dds_strretcode(domain));
    return domain;
  }
  dds_entity_t pp = dds_create_participant((dds_domainid_t)o->domain, NULL, NULL);
  if (pp < 0)
    fprintf(stderr, "cyclone_peer: dds_create_participant: %s\n", dds_strretcode(pp));
  return pp;
}

/* Topic plus reader (or writer) for it; returns the endpoint or <0. */
static dds_entity_t create_endpoint(dds_entity_t pp, bool writer, const dds_topic_descriptor_t *desc,
                                    const char *topic_name, bool transient_local)
{
  dds_qos_t *qos = ros_qos(transient_local);
  dds_entity_t ep = dds_create_topic(pp, desc, topic_name, qos, NULL);
  if (ep >= 0)
    ep = writer ? dds_create_writer(pp, ep, qos, NULL) : dds_create_reader(pp, ep, qos, NULL);
  if (ep < 0)
    fprintf(stderr, "cyclone_peer: endpoint for %s: %s\n", topic_name, dds_strretcode(ep));
  dds_delete_qos(qos);
  return ep;
}

static double ms_since(dds_time_t t0)
{
  return (double)(dds_time() - t0) / 1e6;
}

/* ------------------------------------------------------------------ checks */

static bool mismatch(char *why, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, WHY_LEN, fmt, ap);
  va_end(ap);
  return false;
}

static bool check_string(const char *name, const char *got, const char *want, char *why)
{
  if (got == NULL || strcmp(got, want) != 0)
    return mismatch(why, "%s got \"%s\" expected \"%s\"", name, got ? got : "(null)", want);
  return true;
}

static bool check_u64(const char *name, uint64_t got, uint64_t want, char *why)
{
  if (got != want)
    return mismatch(why, "%s got %" PRIu64 " expected %" PRIu64, name, got, want);
  return true;
}

static bool check_bool(const char *name, bool got, bool want, char *why)
{
  if (got != want)
    return mismatch(why, "%s got %d expected %d", name, (int)got, (int)want);
  return true;
}

struct u32_field { const char *name; uint32_t got, want; };
struct double_field { const char *name; double got, want; };

static bool check_u32s(const struct u32_field *f, size_t n, char *why)
{
  for (size_t i = 0; i < n; i++)
    if (f[i].got != f[i].want)
      return mismatch(why, "%s got %" PRIu32 " expected %" PRIu32, f[i].name, f[i].got, f[i].want);
  return true;
}

/* Exact comparison on purpose: CDR carries the IEEE-754 bits unchanged. */
static bool check_doubles(const struct double_field *f, size_t n, const char *prefix, char *why)
{
  for (size_t i = 0; i < n; i++)
    if (f[i].got != f[i].want)
      return mismatch(why, "%s%s got %.17g expected %.17g", prefix, f[i].name, f[i].got, f[i].want);
  return true;
}

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static bool check_header(const std_msgs_msg_Header *h, const char *frame_id, char *why)
{
  if (h->stamp.sec != INTEROP_STAMP_SEC)
    return mismatch(why, "header.stamp.sec got %" PRId32 " expected %" PRId32, h->stamp.sec, INTEROP_STAMP_SEC);
  if (h->stamp.nanosec != INTEROP_STAMP_NANOSEC)
    return mismatch(why, "header.stamp.nanosec got %" PRIu32 " expected %" PRIu32, h->stamp.nanosec,
                    INTEROP_STAMP_NANOSEC);
  return check_string("header.frame_id", h->frame_id, frame_id, why);
}

/* Expected geometry_msgs/Pose values (PoseStamped.pose, MosaicInfo.origin_pose). */
struct pose_values { double px, py, pz, ox, oy, oz, ow; };

static const struct pose_values POSE_STAMPED_POSE = {
  INTEROP_POSITION_X, INTEROP_POSITION_Y, INTEROP_POSITION_Z,
  INTEROP_ORIENTATION_X, INTEROP_ORIENTATION_Y, INTEROP_ORIENTATION_Z, INTEROP_ORIENTATION_W
};
static const struct pose_values INFO_ORIGIN_POSE = {
  INTEROP_INFO_POSITION_X, INTEROP_INFO_POSITION_Y, INTEROP_INFO_POSITION_Z,
  INTEROP_INFO_ORIENTATION_X, INTEROP_INFO_ORIENTATION_Y, INTEROP_INFO_ORIENTATION_Z, INTEROP_INFO_ORIENTATION_W
};

/* prefix names the field in a mismatch, e.g. "pose." or "origin_pose.". */
static bool check_pose_fields(const geometry_msgs_msg_Pose *p, const struct pose_values *w, const char *prefix,
                              char *why)
{
  const struct double_field f[] = {
    { "position.x", p->position.x, w->px },
    { "position.y", p->position.y, w->py },
    { "position.z", p->position.z, w->pz },
    { "orientation.x", p->orientation.x, w->ox },
    { "orientation.y", p->orientation.y, w->oy },
    { "orientation.z", p->orientation.z, w->oz },
    { "orientation.w", p->orientation.w, w->ow },
  };
  return check_doubles(f, COUNT(f), prefix, why);
}

static bool check_pose(const geometry_msgs_msg_PoseStamped *s, const char *frame_id, char *why)
{
  return check_header(&s->header, frame_id, why) && check_pose_fields(&s->pose, &POSE_STAMPED_POSE, "pose.", why);
}

/* Reports the first bad pixel and how many are bad, to tell a shifted or
 * truncated buffer from a single corrupted byte. */
static bool check_pixels(const dds_sequence_uint8 *data, char *why)
{
  size_t bad = 0, first = 0;
  if (data->_length != INTEROP_IMAGE_SIZE)
    return mismatch(why, "data length got %" PRIu32 " expected %zu", data->_length, INTEROP_IMAGE_SIZE);
  for (size_t i = 0; i < INTEROP_IMAGE_SIZE; i++)
    if (data->_buffer[i] != interop_image_pixel(i) && bad++ == 0)
      first = i;
  if (bad > 0)
    return mismatch(why, "data[%zu] got %u expected %u (%zu of %zu bytes differ)", first,
                    (unsigned)data->_buffer[first], (unsigned)interop_image_pixel(first), bad, INTEROP_IMAGE_SIZE);
  return true;
}

static bool check_image(const sensor_msgs_msg_Image *s, const char *frame_id, char *why)
{
  const struct u32_field f[] = {
    { "height", s->height, INTEROP_IMAGE_HEIGHT },
    { "width", s->width, INTEROP_IMAGE_WIDTH },
    { "is_bigendian", s->is_bigendian, INTEROP_IMAGE_IS_BIGENDIAN },
    { "step", s->step, INTEROP_IMAGE_STEP },
  };
  return check_header(&s->header, frame_id, why) && check_u32s(f, COUNT(f), why) &&
         check_string("encoding", s->encoding, INTEROP_IMAGE_ENCODING, why) && check_pixels(&s->data, why);
}

static bool check_shift(const endoscan_msgs_msg_MosaicShift *s, const char *frame_id, char *why)
{
  const struct double_field f[] = {
    { "dx_um", s->dx_um, INTEROP_SHIFT_DX_UM },
    { "dy_um", s->dy_um, INTEROP_SHIFT_DY_UM },
    { "x_um", s->x_um, INTEROP_SHIFT_X_UM },
    { "y_um", s->y_um, INTEROP_SHIFT_Y_UM },
    { "ncc", s->ncc, INTEROP_SHIFT_NCC },
  };
  return check_header(&s->header, frame_id, why) && check_string("region_id", s->region_id, INTEROP_REGION_ID, why) &&
         check_u64("frame_sequence", s->frame_sequence, INTEROP_SHIFT_FRAME_SEQUENCE, why) &&
         check_doubles(f, COUNT(f), "", why) && check_bool("valid", s->valid, INTEROP_SHIFT_VALID, why) &&
         check_bool("drift_corrected", s->drift_corrected, INTEROP_SHIFT_DRIFT_CORRECTED, why);
}

/* The scalar fields between region_id and frame_count. */
static bool check_info_geometry(const endoscan_msgs_msg_MosaicInfo *s, char *why)
{
  const struct u32_field size[] = {
    { "width_px", s->width_px, INTEROP_INFO_WIDTH_PX },
    { "height_px", s->height_px, INTEROP_INFO_HEIGHT_PX },
  };
  const struct double_field f[] = {
    { "um_per_pixel", s->um_per_pixel, INTEROP_INFO_UM_PER_PIXEL },
    { "origin_x_px", s->origin_x_px, INTEROP_INFO_ORIGIN_X_PX },
    { "origin_y_px", s->origin_y_px, INTEROP_INFO_ORIGIN_Y_PX },
    { "extent_x_um", s->extent_x_um, INTEROP_INFO_EXTENT_X_UM },
    { "extent_y_um", s->extent_y_um, INTEROP_INFO_EXTENT_Y_UM },
  };
  return check_u32s(size, COUNT(size), why) && check_doubles(f, COUNT(f), "", why);
}

static bool check_info(const endoscan_msgs_msg_MosaicInfo *s, const char *frame_id, char *why)
{
  return check_header(&s->header, frame_id, why) && check_string("region_id", s->region_id, INTEROP_REGION_ID, why) &&
         check_info_geometry(s, why) && check_u64("frame_count", s->frame_count, INTEROP_INFO_FRAME_COUNT, why) &&
         check_bool("origin_pose_known", s->origin_pose_known, INTEROP_INFO_ORIGIN_POSE_KNOWN, why) &&
         check_pose_fields(&s->origin_pose, &INFO_ORIGIN_POSE, "origin_pose.", why);
}

/* ------------------------------------------------------------------- fill */

static void fill_header(std_msgs_msg_Header *h, const char *frame_id)
{
  h->stamp.sec = INTEROP_STAMP_SEC;
  h->stamp.nanosec = INTEROP_STAMP_NANOSEC;
  h->frame_id = (char *)frame_id; /* only read by dds_write */
}

static void fill_pose_fields(geometry_msgs_msg_Pose *p, const struct pose_values *v)
{
  p->position.x = v->px;
  p->position.y = v->py;
  p->position.z = v->pz;
  p->orientation.x = v->ox;
  p->orientation.y = v->oy;
  p->orientation.z = v->oz;
  p->orientation.w = v->ow;
}

static void fill_pose(geometry_msgs_msg_PoseStamped *s, const char *frame_id)
{
  memset(s, 0, sizeof(*s));
  fill_header(&s->header, frame_id);
  fill_pose_fields(&s->pose, &POSE_STAMPED_POSE);
}

/* The pixels live in a static buffer; the sample only borrows it. */
static void fill_image(sensor_msgs_msg_Image *s, const char *frame_id)
{
  static uint8_t pixels[INTEROP_IMAGE_SIZE];
  memset(s, 0, sizeof(*s));
  fill_header(&s->header, frame_id);
  s->height = INTEROP_IMAGE_HEIGHT;
  s->width = INTEROP_IMAGE_WIDTH;
  s->encoding = (char *)INTEROP_IMAGE_ENCODING;
  s->is_bigendian = INTEROP_IMAGE_IS_BIGENDIAN;
  s->step = INTEROP_IMAGE_STEP;
  for (size_t i = 0; i < INTEROP_IMAGE_SIZE; i++)
    pixels[i] = interop_image_pixel(i);
  s->data._buffer = pixels;
  s->data._length = s->data._maximum = (uint32_t)INTEROP_IMAGE_SIZE;
  s->data._release = false;
}

static void fill_shift(endoscan_msgs_msg_MosaicShift *s, const char *frame_id)
{
  memset(s, 0, sizeof(*s));
  fill_header(&s->header, frame_id);
  s->region_id = (char *)INTEROP_REGION_ID;
  s->frame_sequence = INTEROP_SHIFT_FRAME_SEQUENCE;
  s->dx_um = INTEROP_SHIFT_DX_UM;
  s->dy_um = INTEROP_SHIFT_DY_UM;
  s->x_um = INTEROP_SHIFT_X_UM;
  s->y_um = INTEROP_SHIFT_Y_UM;
  s->ncc = INTEROP_SHIFT_NCC;
  s->valid = INTEROP_SHIFT_VALID;
  s->drift_corrected = INTEROP_SHIFT_DRIFT_CORRECTED;
}

static void fill_info(endoscan_msgs_msg_MosaicInfo *s, const char *frame_id)
{
  memset(s, 0, sizeof(*s));
  fill_header(&s->header, frame_id);
  s->region_id = (char *)INTEROP_REGION_ID;
  s->um_per_pixel = INTEROP_INFO_UM_PER_PIXEL;
  s->width_px = INTEROP_INFO_WIDTH_PX;
  s->height_px = INTEROP_INFO_HEIGHT_PX;
  s->origin_x_px = INTEROP_INFO_ORIGIN_X_PX;
  s->origin_y_px = INTEROP_INFO_ORIGIN_Y_PX;
  s->extent_x_um = INTEROP_INFO_EXTENT_X_UM;
  s->extent_y_um = INTEROP_INFO_EXTENT_Y_UM;
  s->frame_count = INTEROP_INFO_FRAME_COUNT;
  s->origin_pose_known = INTEROP_INFO_ORIGIN_POSE_KNOWN;
  fill_pose_fields(&s->origin_pose, &INFO_ORIGIN_POSE);
}

/* ----------------------------------------------------------- field tables */

/* The scan messages are described by tables instead of a fill and a check
 * function each: one row per field with its offset in idlc's C struct and its
 * expected value, in IDL order. fill_fields() and check_fields() walk a table;
 * nested types (Header, Pose, the covariance array, Path's poses) are one row. */
enum field_kind {
  FIELD_HEADER,     /* std_msgs/Header: the common stamp, the direction's frame_id */
  FIELD_STRING,
  FIELD_BOOL,
  FIELD_U8,
  FIELD_U32,
  FIELD_DOUBLE,
  FIELD_POSE,       /* geometry_msgs/Pose, want.pose */
  FIELD_COVARIANCE, /* double[36], interop_covariance(i) */
  FIELD_PATH_POSES  /* sequence<PoseStamped>, INTEROP_PATH_POSES */
};

struct field {
  const char *name;
  enum field_kind kind;
  size_t offset;
  union {
    const char *s;
    bool b;
    uint32_t u; /* FIELD_U8 and FIELD_U32 */
    double d;
    const struct pose_values *pose;
  } want;
};

#define FIELD(type, member, kind, ...) { #member, kind, offsetof(type, member), { __VA_ARGS__ } }

static const struct pose_values PROBE_POSE = {
  INTEROP_PROBE_POSITION_X, INTEROP_PROBE_POSITION_Y, INTEROP_PROBE_POSITION_Z,
  INTEROP_PROBE_ORIENTATION_X, INTEROP_PROBE_ORIENTATION_Y, INTEROP_PROBE_ORIENTATION_Z, INTEROP_PROBE_ORIENTATION_W
};

#define REQ endoscan_msgs_msg_ScanRequest
static const struct field REQUEST_FIELDS[] = {
  FIELD(REQ, header, FIELD_HEADER, .s = NULL),
  FIELD(REQ, region_id, FIELD_STRING, .s = INTEROP_SCAN_REGION_ID),
  FIELD(REQ, target_mode, FIELD_U8, .u = INTEROP_REQUEST_TARGET_MODE),
  FIELD(REQ, target_u_px, FIELD_DOUBLE, .d = INTEROP_REQUEST_TARGET_U_PX),
  FIELD(REQ, target_v_px, FIELD_DOUBLE, .d = INTEROP_REQUEST_TARGET_V_PX),
  FIELD(REQ, target_point.x, FIELD_DOUBLE, .d = INTEROP_REQUEST_TARGET_X),
  FIELD(REQ, target_point.y, FIELD_DOUBLE, .d = INTEROP_REQUEST_TARGET_Y),
  FIELD(REQ, target_point.z, FIELD_DOUBLE, .d = INTEROP_REQUEST_TARGET_Z),
  FIELD(REQ, pattern, FIELD_U8, .u = INTEROP_REQUEST_PATTERN),
  FIELD(REQ, width_mm, FIELD_DOUBLE, .d = INTEROP_REQUEST_WIDTH_MM),
  FIELD(REQ, line_spacing_um, FIELD_DOUBLE, .d = INTEROP_REQUEST_LINE_SPACING_UM),
  FIELD(REQ, point_spacing_um, FIELD_DOUBLE, .d = INTEROP_REQUEST_POINT_SPACING_UM),
  FIELD(REQ, speed_mm_s, FIELD_DOUBLE, .d = INTEROP_REQUEST_SPEED_MM_S),
  FIELD(REQ, command, FIELD_U8, .u = INTEROP_REQUEST_COMMAND),
};
#undef REQ

#define STATUS endoscan_msgs_msg_ScanStatus
static const struct field STATUS_FIELDS[] = {
  FIELD(STATUS, header, FIELD_HEADER, .s = NULL),
  FIELD(STATUS, state, FIELD_STRING, .s = INTEROP_STATUS_STATE),
  FIELD(STATUS, region_id, FIELD_STRING, .s = INTEROP_SCAN_REGION_ID),
  FIELD(STATUS, waypoint_index, FIELD_U32, .u = INTEROP_STATUS_WAYPOINT_INDEX),
  FIELD(STATUS, waypoint_count, FIELD_U32, .u = INTEROP_STATUS_WAYPOINT_COUNT),
  FIELD(STATUS, progress_fraction, FIELD_DOUBLE, .d = INTEROP_STATUS_PROGRESS_FRACTION),
  FIELD(STATUS, coverage_fraction, FIELD_DOUBLE, .d = INTEROP_STATUS_COVERAGE_FRACTION),
  FIELD(STATUS, in_contact, FIELD_BOOL, .b = INTEROP_STATUS_IN_CONTACT),
  FIELD(STATUS, message, FIELD_STRING, .s = INTEROP_STATUS_MESSAGE),
};
#undef STATUS

static const struct field STOP_FIELDS[] = {
  FIELD(endoscan_msgs_msg_SafetyStop, header, FIELD_HEADER, .s = NULL),
  FIELD(endoscan_msgs_msg_SafetyStop, active, FIELD_BOOL, .b = INTEROP_STOP_ACTIVE),
  FIELD(endoscan_msgs_msg_SafetyStop, source, FIELD_STRING, .s = INTEROP_STOP_SOURCE),
  FIELD(endoscan_msgs_msg_SafetyStop, reason, FIELD_STRING, .s = INTEROP_STOP_REASON),
};

static const struct field PROBE_POSE_FIELDS[] = {
  FIELD(geometry_msgs_msg_PoseWithCovarianceStamped, header, FIELD_HEADER, .s = NULL),
  FIELD(geometry_msgs_msg_PoseWithCovarianceStamped, pose.pose, FIELD_POSE, .pose = &PROBE_POSE),
  FIELD(geometry_msgs_msg_PoseWithCovarianceStamped, pose.covariance, FIELD_COVARIANCE, .s = NULL),
};

static const struct field TRAJECTORY_FIELDS[] = {
  FIELD(nav_msgs_msg_Path, header, FIELD_HEADER, .s = NULL),
  FIELD(nav_msgs_msg_Path, poses, FIELD_PATH_POSES, .s = NULL),
};

static const struct field SERVO_STATUS_FIELDS[] = {
  FIELD(crtk_msgs_msg_StringStamped, header, FIELD_HEADER, .s = NULL),
  FIELD(crtk_msgs_msg_StringStamped, string, FIELD_STRING, .s = INTEROP_SERVO_STATUS_STRING),
};

/* Path's poses live in a static buffer; the sample only borrows it. */
static void fill_path_poses(dds_sequence_geometry_msgs_msg_PoseStamped *seq)
{
  static geometry_msgs_msg_PoseStamped poses[INTEROP_PATH_POSE_COUNT];
  for (int i = 0; i < INTEROP_PATH_POSE_COUNT; i++) {
    const struct interop_path_pose *w = &INTEROP_PATH_POSES[i];
    const struct pose_values v = { w->position[0], w->position[1], w->position[2], w->orientation[0],
                                   w->orientation[1], w->orientation[2], w->orientation[3] };
    poses[i].header.stamp.sec = w->sec;
    poses[i].header.stamp.nanosec = w->nanosec;
    poses[i].header.frame_id = (char *)w->frame_id; /* only read by dds_write */
    fill_pose_fields(&poses[i].pose, &v);
  }
  seq->_buffer = poses;
  seq->_length = seq->_maximum = INTEROP_PATH_POSE_COUNT;
  seq->_release = false;
}

static void fill_field(char *sample, const struct field *f, const char *frame_id)
{
  void *p = sample + f->offset;
  switch (f->kind) {
  case FIELD_HEADER: fill_header(p, frame_id); break;
  case FIELD_STRING: *(char **)p = (char *)f->want.s; break; /* only read by dds_write */
  case FIELD_BOOL: *(bool *)p = f->want.b; break;
  case FIELD_U8: *(uint8_t *)p = (uint8_t)f->want.u; break;
  case FIELD_U32: *(uint32_t *)p = f->want.u; break;
  case FIELD_DOUBLE: *(double *)p = f->want.d; break;
  case FIELD_POSE: fill_pose_fields(p, f->want.pose); break;
  case FIELD_COVARIANCE:
    for (size_t i = 0; i < INTEROP_COVARIANCE_SIZE; i++)
      ((double *)p)[i] = interop_covariance(i);
    break;
  case FIELD_PATH_POSES: fill_path_poses(p); break;
  }
}

static void fill_fields(void *sample, size_t size, const struct field *f, size_t n, const char *frame_id)
{
  memset(sample, 0, size);
  for (size_t i = 0; i < n; i++)
    fill_field(sample, &f[i], frame_id);
}

static bool check_covariance(const double *got, const char *name, char *why)
{
  for (size_t i = 0; i < INTEROP_COVARIANCE_SIZE; i++)
    if (got[i] != interop_covariance(i))
      return mismatch(why, "%s[%zu] got %.17g expected %.17g", name, i, got[i], interop_covariance(i));
  return true;
}

/* Each pose of the path against INTEROP_PATH_POSES[i]; the mismatch names the index. */
static bool check_path_pose(const geometry_msgs_msg_PoseStamped *got, int i, char *why)
{
  const struct interop_path_pose *w = &INTEROP_PATH_POSES[i];
  const struct pose_values v = { w->position[0], w->position[1], w->position[2], w->orientation[0],
                                 w->orientation[1], w->orientation[2], w->orientation[3] };
  char prefix[32];
  if (got->header.stamp.sec != w->sec || got->header.stamp.nanosec != w->nanosec)
    return mismatch(why, "poses[%d].header.stamp got %" PRId32 ".%09" PRIu32 " expected %" PRId32 ".%09" PRIu32, i,
                    got->header.stamp.sec, got->header.stamp.nanosec, w->sec, w->nanosec);
  snprintf(prefix, sizeof(prefix), "poses[%d].header.frame_id", i);
  if (!check_string(prefix, got->header.frame_id, w->frame_id, why))
    return false;
  snprintf(prefix, sizeof(prefix), "poses[%d].pose.", i);
  return check_pose_fields(&got->pose, &v, prefix, why);
}

static bool check_path_poses(const dds_sequence_geometry_msgs_msg_PoseStamped *seq, char *why)
{
  if (seq->_length != INTEROP_PATH_POSE_COUNT)
    return mismatch(why, "poses length got %" PRIu32 " expected %d", seq->_length, INTEROP_PATH_POSE_COUNT);
  for (int i = 0; i < INTEROP_PATH_POSE_COUNT; i++)
    if (!check_path_pose(&seq->_buffer[i], i, why))
      return false;
  return true;
}

static bool check_field(const char *sample, const struct field *f, const char *frame_id, char *why)
{
  const void *p = sample + f->offset;
  char prefix[64];
  switch (f->kind) {
  case FIELD_HEADER: return check_header(p, frame_id, why);
  case FIELD_STRING: return check_string(f->name, *(char *const *)p, f->want.s, why);
  case FIELD_BOOL: return check_bool(f->name, *(const bool *)p, f->want.b, why);
  case FIELD_U8: return check_u64(f->name, *(const uint8_t *)p, f->want.u, why);
  case FIELD_U32: return check_u64(f->name, *(const uint32_t *)p, f->want.u, why);
  case FIELD_DOUBLE: {
    const struct double_field d = { f->name, *(const double *)p, f->want.d };
    return check_doubles(&d, 1, "", why);
  }
  case FIELD_POSE:
    snprintf(prefix, sizeof(prefix), "%s.", f->name);
    return check_pose_fields(p, f->want.pose, prefix, why);
  case FIELD_COVARIANCE: return check_covariance(p, f->name, why);
  case FIELD_PATH_POSES: return check_path_poses(p, why);
  }
  return mismatch(why, "%s: unknown field kind %d", f->name, (int)f->kind);
}

static bool check_fields(const void *sample, const struct field *f, size_t n, const char *frame_id, char *why)
{
  for (size_t i = 0; i < n; i++)
    if (!check_field(sample, &f[i], frame_id, why))
      return false;
  return true;
}

/* ------------------------------------------------------------------ types */

/* Storage for one sample of any kind (send side). */
union any_sample {
  geometry_msgs_msg_PoseStamped pose;
  sensor_msgs_msg_Image image;
  endoscan_msgs_msg_MosaicShift shift;
  endoscan_msgs_msg_MosaicInfo info;
  endoscan_msgs_msg_ScanRequest request;
  endoscan_msgs_msg_ScanStatus status;
  endoscan_msgs_msg_SafetyStop stop;
  geometry_msgs_msg_PoseWithCovarianceStamped probe_pose;
  nav_msgs_msg_Path trajectory;
  crtk_msgs_msg_StringStamped servo_status;
};

static bool check_pose_any(const void *s, const char *frame_id, char *why) { return check_pose(s, frame_id, why); }
static bool check_image_any(const void *s, const char *frame_id, char *why) { return check_image(s, frame_id, why); }
static bool check_shift_any(const void *s, const char *frame_id, char *why) { return check_shift(s, frame_id, why); }
static bool check_info_any(const void *s, const char *frame_id, char *why) { return check_info(s, frame_id, why); }
static void fill_pose_any(union any_sample *s, const char *frame_id) { fill_pose(&s->pose, frame_id); }
static void fill_image_any(union any_sample *s, const char *frame_id) { fill_image(&s->image, frame_id); }
static void fill_shift_any(union any_sample *s, const char *frame_id) { fill_shift(&s->shift, frame_id); }
static void fill_info_any(union any_sample *s, const char *frame_id) { fill_info(&s->info, frame_id); }

/* A type is checked and filled either by its two functions or, if fields is
 * set, by walking its field table. */
struct msg_type {
  const char *label;                   /* "pose", "image", ..., as printed by recv */
  const dds_topic_descriptor_t *gen;   /* idlc's descriptor */
  const char *ros_type;                /* DDS type name as ROS 2 registers it */
  bool (*check)(const void *sample, const char *frame_id, char *why);
  void (*fill)(union any_sample *sample, const char *frame_id);
  const struct field *fields;          /* or NULL */
  size_t nfields;
  bool transient_local;                /* else volatile */
};

/* Volatile types with their own functions, and (transient-local or volatile)
 * types described by a field table. */
#define FUNCTION_TYPE(label, desc, ros_type, check, fill) { label, &(desc), ros_type, check, fill, NULL, 0, false }
#define TABLE_TYPE(label, desc, ros_type, fields, transient_local) \
  { label, &(desc), ros_type, NULL, NULL, fields, COUNT(fields), transient_local }

static const struct msg_type TYPES[KIND_COUNT] = {
  [KIND_POSE] = FUNCTION_TYPE("pose", geometry_msgs_msg_PoseStamped_desc, INTEROP_TYPE_POSE_STAMPED, check_pose_any,
                              fill_pose_any),
  [KIND_IMAGE] = FUNCTION_TYPE("image", sensor_msgs_msg_Image_desc, INTEROP_TYPE_IMAGE, check_image_any,
                               fill_image_any),
  [KIND_SHIFT] = FUNCTION_TYPE("shift", endoscan_msgs_msg_MosaicShift_desc, INTEROP_TYPE_MOSAIC_SHIFT,
                               check_shift_any, fill_shift_any),
  [KIND_INFO] = FUNCTION_TYPE("info", endoscan_msgs_msg_MosaicInfo_desc, INTEROP_TYPE_MOSAIC_INFO, check_info_any,
                              fill_info_any),
  [KIND_REQUEST] = TABLE_TYPE("scan_request", endoscan_msgs_msg_ScanRequest_desc, INTEROP_TYPE_SCAN_REQUEST,
                              REQUEST_FIELDS, false),
  [KIND_STATUS] = TABLE_TYPE("scan_status", endoscan_msgs_msg_ScanStatus_desc, INTEROP_TYPE_SCAN_STATUS,
                             STATUS_FIELDS, false),
  [KIND_STOP] = TABLE_TYPE("safety_stop", endoscan_msgs_msg_SafetyStop_desc, INTEROP_TYPE_SAFETY_STOP, STOP_FIELDS,
                           true),
  [KIND_PROBE_POSE] = TABLE_TYPE("probe_pose", geometry_msgs_msg_PoseWithCovarianceStamped_desc,
                                 INTEROP_TYPE_POSE_WITH_COVARIANCE_STAMPED, PROBE_POSE_FIELDS, false),
  [KIND_TRAJECTORY] = TABLE_TYPE("trajectory", nav_msgs_msg_Path_desc, INTEROP_TYPE_PATH, TRAJECTORY_FIELDS, true),
  [KIND_SERVO_STATUS] = TABLE_TYPE("servo_status", crtk_msgs_msg_StringStamped_desc, INTEROP_TYPE_STRING_STAMPED,
                                   SERVO_STATUS_FIELDS, false),
};

static bool check_sample(const struct msg_type *t, const void *sample, const char *frame_id, char *why)
{
  return t->fields != NULL ? check_fields(sample, t->fields, t->nfields, frame_id, why)
                           : t->check(sample, frame_id, why);
}

static void fill_sample(const struct msg_type *t, union any_sample *sample, const char *frame_id)
{
  if (t->fields != NULL)
    fill_fields(sample, t->gen->m_size, t->fields, t->nfields, frame_id);
  else
    t->fill(sample, frame_id);
}

/* -------------------------------------------------------------------- recv */

struct rx_topic {
  const struct msg_type *type;
  const char *topic;
  dds_entity_t reader;
  unsigned received;      /* valid samples taken from the expected sender */
  unsigned foreign;       /* valid samples from another sender, ignored */
  bool matched_logged;
  bool ok;                /* all received samples intact */
  char why[WHY_LEN];      /* first mismatch */
};

/* Matching is logged because its latency is the discovery time, which is
 * what usually fails (or is slow) between implementations. */
static void log_match(struct rx_topic *t, dds_time_t t0)
{
  dds_subscription_matched_status_t st;
  /* Always read: reading resets the status, else the waitset keeps firing. */
  if (dds_get_subscription_matched_status(t->reader, &st) < 0 || t->matched_logged || st.current_count == 0)
    return;
  fprintf(stderr, "cyclone_peer: %s reader matched %" PRIu32 " writer(s) after %.0f ms\n", t->type->label,
          st.current_count, ms_since(t0));
  t->matched_logged = true;
}

/* Every type starts with its std_msgs/Header, so the sender can be read from
 * any sample. */
_Static_assert(offsetof(geometry_msgs_msg_PoseStamped, header) == 0 && offsetof(sensor_msgs_msg_Image, header) == 0 &&
                 offsetof(endoscan_msgs_msg_MosaicShift, header) == 0 &&
                 offsetof(endoscan_msgs_msg_MosaicInfo, header) == 0 &&
                 offsetof(endoscan_msgs_msg_ScanRequest, header) == 0 &&
                 offsetof(endoscan_msgs_msg_ScanStatus, header) == 0 &&
                 offsetof(endoscan_msgs_msg_SafetyStop, header) == 0 &&
                 offsetof(geometry_msgs_msg_PoseWithCovarianceStamped, header) == 0 &&
                 offsetof(nav_msgs_msg_Path, header) == 0 && offsetof(crtk_msgs_msg_StringStamped, header) == 0,
               "every interop type starts with its header");

/* Samples from another sender are skipped, not failed: the mosaic and scan
 * topics have their real names, and a random domain can collide with another
 * test or simulation running on this host. A sample of ours with a corrupted
 * header is skipped too, so it still fails, as a TIMEOUT. */
static void check_one(struct rx_topic *t, const void *sample, const char *frame_id, dds_time_t t0)
{
  const std_msgs_msg_Header *h = sample;
  char why[WHY_LEN];
  if (h->frame_id == NULL || strcmp(h->frame_id, frame_id) != 0) {
    t->foreign++;
    return;
  }
  bool intact = check_sample(t->type, sample, frame_id, why);
  if (t->received++ == 0)
    fprintf(stderr, "cyclone_peer: first %s sample after %.0f ms\n", t->type->label, ms_since(t0));
  if (!intact && t->ok)
    memcpy(t->why, why, sizeof(why));
  t->ok = t->ok && intact;
}

/* Takes everything available (loaned samples) and checks each valid one. */
static void take_and_check(struct rx_topic *t, const char *frame_id, dds_time_t t0)
{
  void *samples[1] = { NULL };
  dds_sample_info_t info[1];
  dds_return_t n;
  while ((n = dds_take(t->reader, samples, info, 1, 1)) > 0) {
    if (info[0].valid_data)
      check_one(t, samples[0], frame_id, t0);
    dds_return_loan(t->reader, samples, n);
  }
  if (n < 0)
    fprintf(stderr, "cyclone_peer: take on %s: %s\n", t->topic, dds_strretcode(n));
}

static int report(const struct rx_topic *t, int n, int64_t timeout_ms)
{
  int rc = EXIT_INTACT;
  for (int i = 0; i < n; i++) {
    if (t[i].received == 0) {
      printf("TIMEOUT %s: no sample on %s within %" PRId64 " ms (%s, %u from other senders ignored)\n",
             t[i].type->label, t[i].topic, timeout_ms, t[i].matched_logged ? "writer matched" : "no writer matched",
             t[i].foreign);
      rc = rc == EXIT_MISMATCH ? rc : EXIT_TIMEOUT;
    } else if (!t[i].ok) {
      printf("MISMATCH %s: %s\n", t[i].type->label, t[i].why);
      rc = EXIT_MISMATCH;
    } else {
      printf("OK %s\n", t[i].type->label);
    }
  }
  fflush(stdout);
  return rc;
}

static bool all_received(const struct rx_topic *t, int n)
{
  for (int i = 0; i < n; i++)
    if (t[i].received == 0)
      return false;
  return true;
}

static int receive_until(struct rx_topic *t, int n, dds_entity_t pp, const struct direction *dir,
                         const struct options *o, dds_time_t t0)
{
  const dds_time_t deadline = t0 + DDS_MSECS(o->ms);
  dds_entity_t ws = dds_create_waitset(pp);
  for (int i = 0; i < n; i++) {
    dds_set_status_mask(t[i].reader, DDS_DATA_AVAILABLE_STATUS | DDS_SUBSCRIPTION_MATCHED_STATUS);
    dds_waitset_attach(ws, t[i].reader, (dds_attach_t)i);
  }
  while (!all_received(t, n) && dds_time() < deadline) {
    dds_waitset_wait_until(ws, NULL, 0, deadline);
    for (int i = 0; i < n; i++) {
      log_match(&t[i], t0);
      take_and_check(&t[i], dir->frame_id, t0);
    }
  }
  return report(t, n, o->ms);
}

/* Descriptor of the set's i-th type, with its ROS type name; unused (zero)
 * past the set's end. The members are const: built by value, never assigned. */
static dds_topic_descriptor_t set_descriptor(const struct options *o, int i)
{
  static const dds_topic_descriptor_t unused;
  return i < o->set->size ? ros_descriptor(TYPES[o->set->kind[i]].gen, TYPES[o->set->kind[i]].ros_type) : unused;
}

#define SET_DESCRIPTORS(o)                                                                                      \
  { set_descriptor(o, 0), set_descriptor(o, 1), set_descriptor(o, 2),                                           \
    set_descriptor(o, 3), set_descriptor(o, 4), set_descriptor(o, 5) }
_Static_assert(MAX_SET_SIZE == 6, "SET_DESCRIPTORS lists MAX_SET_SIZE descriptors");

/* One reader per type of the set; false if any could not be created. */
static bool open_readers(struct rx_topic *t, dds_entity_t pp, const dds_topic_descriptor_t *desc,
                         const struct direction *dir, const struct options *o)
{
  bool ok = true;
  for (int i = 0; i < o->set->size; i++) {
    const enum msg_kind k = o->set->kind[i];
    t[i] = (struct rx_topic){ .type = &TYPES[k], .topic = dir->topic[k], .ok = true };
    t[i].reader = create_endpoint(pp, false, &desc[i], t[i].topic, TYPES[k].transient_local);
    ok = ok && t[i].reader >= 0;
  }
  return ok;
}

static void log_received(const struct rx_topic *t, int n, dds_time_t t0)
{
  fprintf(stderr, "cyclone_peer: recv done after %.0f ms (samples:", ms_since(t0));
  for (int i = 0; i < n; i++)
    fprintf(stderr, " %s %u (+%u foreign)", t[i].type->label, t[i].received, t[i].foreign);
  fprintf(stderr, ")\n");
}

static int run_recv(const struct options *o)
{
  const struct direction *dir = o->from_cyclone ? &FROM_CYCLONE : &FROM_FASTDDS;
  /* Descriptors live until the domain is deleted below. */
  const dds_topic_descriptor_t desc[MAX_SET_SIZE] = SET_DESCRIPTORS(o);
  const dds_time_t t0 = dds_time();
  dds_entity_t pp = create_participant(o);
  if (pp < 0)
    return EXIT_SETUP;
  struct rx_topic t[MAX_SET_SIZE];
  const int n = o->set->size;
  int rc = open_readers(t, pp, desc, dir, o) ? receive_until(t, n, pp, dir, o, t0) : EXIT_SETUP;
  log_received(t, n, t0);
  dds_delete(DDS_CYCLONEDDS_HANDLE);
  return rc;
}

/* -------------------------------------------------------------------- send */

struct tx_topic {
  const struct msg_type *type;
  dds_entity_t writer;
  union any_sample sample;
};

static void log_pub_match(const struct tx_topic *t, dds_time_t t0)
{
  dds_publication_matched_status_t st;
  if (dds_get_publication_matched_status(t->writer, &st) == 0 && st.current_count_change != 0)
    fprintf(stderr, "cyclone_peer: %s writer now matches %" PRIu32 " reader(s) after %.0f ms\n", t->type->label,
            st.current_count, ms_since(t0));
}

/* A failed write is reported but not fatal: with nobody listening there is
 * nothing to fail, and a slow reader only costs that sample. */
static void write_logged(const struct tx_topic *t, unsigned *errors)
{
  dds_return_t rc = dds_write(t->writer, &t->sample);
  if (rc < 0 && (*errors)++ < 5)
    fprintf(stderr, "cyclone_peer: write %s: %s\n", t->type->label, dds_strretcode(rc));
}

/* Absolute deadlines keep the 20 Hz rate free of drift; 0.10 has no
 * dds_sleepuntil, only dds_sleepfor. */
static void sleep_until(dds_time_t t)
{
  dds_duration_t d = t - dds_time();
  if (d > 0)
    dds_sleepfor(d);
}

/* Transient-local topics are written in the first period only, so a reader
 * that gets them got them from the durable history. */
static void publish_until(const struct tx_topic *t, int n, int64_t duration_ms, dds_time_t t0)
{
  unsigned count = 0, errors = 0;
  for (dds_time_t next = t0; next < t0 + DDS_MSECS(duration_ms); next += PUBLISH_PERIOD, count++) {
    for (int i = 0; i < n; i++) {
      log_pub_match(&t[i], t0);
      if (count == 0 || !t[i].type->transient_local)
        write_logged(&t[i], &errors);
    }
    sleep_until(next + PUBLISH_PERIOD);
  }
  fprintf(stderr, "cyclone_peer: sent %u rounds of %d types in %.0f ms (transient local once), %u write errors\n",
          count, n, ms_since(t0), errors);
}

/* One writer and one filled sample per type of the set; false if a writer
 * could not be created. */
static bool open_writers(struct tx_topic *t, dds_entity_t pp, const dds_topic_descriptor_t *desc,
                         const struct options *o)
{
  bool ok = true;
  for (int i = 0; i < o->set->size; i++) {
    const enum msg_kind k = o->set->kind[i];
    t[i].type = &TYPES[k];
    t[i].writer = create_endpoint(pp, true, &desc[i], FROM_CYCLONE.topic[k], TYPES[k].transient_local);
    fill_sample(t[i].type, &t[i].sample, FROM_CYCLONE.frame_id);
    ok = ok && t[i].writer >= 0;
  }
  return ok;
}

static int run_send(const struct options *o)
{
  const dds_topic_descriptor_t desc[MAX_SET_SIZE] = SET_DESCRIPTORS(o);
  struct tx_topic t[MAX_SET_SIZE];
  const int n = o->set->size;
  const dds_time_t t0 = dds_time();
  dds_entity_t pp = create_participant(o);
  if (pp < 0)
    return EXIT_SETUP;
  int rc = EXIT_SETUP;
  if (open_writers(t, pp, desc, o)) {
    publish_until(t, n, o->ms, t0);
    /* Let reliable readers catch up on the last samples before we vanish. */
    for (int i = 0; i < n; i++)
      dds_wait_for_acks(t[i].writer, DDS_MSECS(500));
    rc = EXIT_INTACT;
  }
  dds_delete(DDS_CYCLONEDDS_HANDLE);
  return rc;
}

int main(int argc, char **argv)
{
  struct options o;
  if (!parse_args(argc, argv, &o)) {
    usage();
    return EXIT_SETUP;
  }
  return o.send ? run_send(&o) : run_recv(&o);
}

/*
 * cyclone_peer: an independent DDS implementation (Eclipse Cyclone DDS 0.10,
 * the ROS 2 default RMW) used to prove that endoscan's Fast DDS endpoints
 * are ROS 2 wire compatible.
 *
 *   cyclone_peer recv --domain D --timeout-ms T [--topics-from fastdds|cyclone]
 *   cyclone_peer send --domain D --duration-ms T
 *   common option:  [--trace VERBOSITY]   (Cyclone tracing to stderr, e.g. config, fine)
 *
 * recv waits for one PoseStamped and one Image on the from_fastdds topics,
 * checks every field (every pixel) against interop_samples.h and prints one
 * line per topic on stdout: "OK pose", "MISMATCH image: <field> ...",
 * "TIMEOUT pose: ...". Exit 0 = both intact, 1 = a mismatch (wins over a
 * timeout), 2 = a topic never arrived, 3 = usage or DDS setup error.
 * "--topics-from cyclone" reads the from_cyclone topics instead and expects
 * frame_id "cyclone": a self-test against "cyclone_peer send".
 *
 * send publishes pose and image on the from_cyclone topics at 20 Hz with
 * frame_id "cyclone" until the duration has elapsed, then exits 0.
 *
 * Topics use the ROS 2 DDS type names and the ROS 2 default QoS (reliable,
 * volatile, keep last 10); traffic is confined to 127.0.0.1 (see
 * config_xml()).
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "sensor_msgs/msg/Image.h"

#include "interop_samples.h"

enum { EXIT_INTACT = 0, EXIT_MISMATCH = 1, EXIT_TIMEOUT = 2, EXIT_SETUP = 3 };

#define PUBLISH_PERIOD DDS_MSECS(50) /* 20 Hz */
#define WHY_LEN 256

struct options {
  bool send;
  int domain;
  int64_t ms;             /* recv: timeout, send: duration */
  bool from_cyclone;      /* recv only: self-test topics */
  const char *trace;      /* Cyclone Tracing/Verbosity, NULL = off */
};

/* Names of one direction (from_fastdds or from_cyclone). */
struct direction {
  const char *pose_topic;
  const char *image_topic;
  const char *frame_id;
};

static const struct direction FROM_FASTDDS = {
  INTEROP_TOPIC_FROM_FASTDDS_POSE, INTEROP_TOPIC_FROM_FASTDDS_IMAGE, INTEROP_FRAME_ID_FASTDDS
};
static const struct direction FROM_CYCLONE = {
  INTEROP_TOPIC_FROM_CYCLONE_POSE, INTEROP_TOPIC_FROM_CYCLONE_IMAGE, INTEROP_FRAME_ID_CYCLONE
};

/* ------------------------------------------------------------------ setup */

static void usage(void)
{
  fprintf(stderr,
          "usage: cyclone_peer recv --domain D --timeout-ms T [--topics-from fastdds|cyclone] [--trace V]\n"
          "       cyclone_peer send --domain D --duration-ms T [--trace V]\n");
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

/* ROS 2 default profile. XCDR1 is set explicitly because ROS 2 (and Fast
 * DDS 2.9) only speak plain CDR; an XCDR2 offer would not match. */
static dds_qos_t *ros_default_qos(void)
{
  static const dds_data_representation_id_t xcdr1[] = { DDS_DATA_REPRESENTATION_XCDR1 };
  dds_qos_t *qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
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
                                    const char *topic_name)
{
  dds_qos_t *qos = ros_default_qos();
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

static bool check_header(const std_msgs_msg_Header *h, const char *frame_id, char *why)
{
  if (h->stamp.sec != INTEROP_STAMP_SEC)
    return mismatch(why, "header.stamp.sec got %" PRId32 " expected %" PRId32, h->stamp.sec, INTEROP_STAMP_SEC);
  if (h->stamp.nanosec != INTEROP_STAMP_NANOSEC)
    return mismatch(why, "header.stamp.nanosec got %" PRIu32 " expected %" PRIu32, h->stamp.nanosec,
                    INTEROP_STAMP_NANOSEC);
  if (h->frame_id == NULL || strcmp(h->frame_id, frame_id) != 0)
    return mismatch(why, "header.frame_id got \"%s\" expected \"%s\"", h->frame_id ? h->frame_id : "(null)",
                    frame_id);
  return true;
}

/* Exact comparison on purpose: CDR carries the IEEE-754 bits unchanged. */
static bool check_pose(const geometry_msgs_msg_PoseStamped *s, const char *frame_id, char *why)
{
  const struct { const char *name; double got, want; } f[] = {
    { "pose.position.x", s->pose.position.x, INTEROP_POSITION_X },
    { "pose.position.y", s->pose.position.y, INTEROP_POSITION_Y },
    { "pose.position.z", s->pose.position.z, INTEROP_POSITION_Z },
    { "pose.orientation.x", s->pose.orientation.x, INTEROP_ORIENTATION_X },
    { "pose.orientation.y", s->pose.orientation.y, INTEROP_ORIENTATION_Y },
    { "pose.orientation.z", s->pose.orientation.z, INTEROP_ORIENTATION_Z },
    { "pose.orientation.w", s->pose.orientation.w, INTEROP_ORIENTATION_W },
  };
  if (!check_header(&s->header, frame_id, why))
    return false;
  for (size_t i = 0; i < sizeof(f) / sizeof(f[0]); i++)
    if (f[i].got != f[i].want)
      return mismatch(why, "%s got %.17g expected %.17g", f[i].name, f[i].got, f[i].want);
  return true;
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
  const struct { const char *name; uint32_t got, want; } f[] = {
    { "height", s->height, INTEROP_IMAGE_HEIGHT },
    { "width", s->width, INTEROP_IMAGE_WIDTH },
    { "is_bigendian", s->is_bigendian, INTEROP_IMAGE_IS_BIGENDIAN },
    { "step", s->step, INTEROP_IMAGE_STEP },
  };
  if (!check_header(&s->header, frame_id, why))
    return false;
  for (size_t i = 0; i < sizeof(f) / sizeof(f[0]); i++)
    if (f[i].got != f[i].want)
      return mismatch(why, "%s got %" PRIu32 " expected %" PRIu32, f[i].name, f[i].got, f[i].want);
  if (s->encoding == NULL || strcmp(s->encoding, INTEROP_IMAGE_ENCODING) != 0)
    return mismatch(why, "encoding got \"%s\" expected \"%s\"", s->encoding ? s->encoding : "(null)",
                    INTEROP_IMAGE_ENCODING);
  return check_pixels(&s->data, why);
}

/* -------------------------------------------------------------------- recv */

struct rx_topic {
  const char *label;      /* "pose" / "image" */
  const char *topic;
  dds_entity_t reader;
  bool (*check)(const void *sample, const char *frame_id, char *why);
  unsigned received;      /* valid samples taken */
  bool matched_logged;
  bool ok;                /* all received samples intact */
  char why[WHY_LEN];      /* first mismatch */
};

static bool check_pose_any(const void *s, const char *frame_id, char *why)
{
  return check_pose(s, frame_id, why);
}

static bool check_image_any(const void *s, const char *frame_id, char *why)
{
  return check_image(s, frame_id, why);
}

/* Matching is logged because its latency is the discovery time, which is
 * what usually fails (or is slow) between implementations. */
static void log_match(struct rx_topic *t, dds_time_t t0)
{
  dds_subscription_matched_status_t st;
  /* Always read: reading resets the status, else the waitset keeps firing. */
  if (dds_get_subscription_matched_status(t->reader, &st) < 0 || t->matched_logged || st.current_count == 0)
    return;
  fprintf(stderr, "cyclone_peer: %s reader matched %" PRIu32 " writer(s) after %.0f ms\n", t->label,
          st.current_count, ms_since(t0));
  t->matched_logged = true;
}

/* Takes everything available (loaned samples) and checks each valid one. */
static void take_and_check(struct rx_topic *t, const char *frame_id, dds_time_t t0)
{
  void *samples[1] = { NULL };
  dds_sample_info_t info[1];
  dds_return_t n;
  while ((n = dds_take(t->reader, samples, info, 1, 1)) > 0) {
    if (info[0].valid_data) {
      char why[WHY_LEN];
      bool intact = t->check(samples[0], frame_id, why);
      if (t->received++ == 0)
        fprintf(stderr, "cyclone_peer: first %s sample after %.0f ms\n", t->label, ms_since(t0));
      if (!intact && t->ok)
        memcpy(t->why, why, sizeof(why));
      t->ok = t->ok && intact;
    }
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
      printf("TIMEOUT %s: no sample on %s within %" PRId64 " ms%s\n", t[i].label, t[i].topic, timeout_ms,
             t[i].matched_logged ? " (writer matched)" : " (no writer matched)");
      rc = rc == EXIT_MISMATCH ? rc : EXIT_TIMEOUT;
    } else if (!t[i].ok) {
      printf("MISMATCH %s: %s\n", t[i].label, t[i].why);
      rc = EXIT_MISMATCH;
    } else {
      printf("OK %s\n", t[i].label);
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

static int run_recv(const struct options *o)
{
  const struct direction *dir = o->from_cyclone ? &FROM_CYCLONE : &FROM_FASTDDS;
  /* Descriptors live until the domain is deleted below. */
  const dds_topic_descriptor_t pose_desc = ros_descriptor(&geometry_msgs_msg_PoseStamped_desc, INTEROP_TYPE_POSE_STAMPED);
  const dds_topic_descriptor_t image_desc = ros_descriptor(&sensor_msgs_msg_Image_desc, INTEROP_TYPE_IMAGE);
  const dds_time_t t0 = dds_time();
  dds_entity_t pp = create_participant(o);
  if (pp < 0)
    return EXIT_SETUP;
  struct rx_topic t[2] = {
    { .label = "pose", .topic = dir->pose_topic, .check = check_pose_any, .ok = true,
      .reader = create_endpoint(pp, false, &pose_desc, dir->pose_topic) },
    { .label = "image", .topic = dir->image_topic, .check = check_image_any, .ok = true,
      .reader = create_endpoint(pp, false, &image_desc, dir->image_topic) },
  };
  int rc = (t[0].reader < 0 || t[1].reader < 0) ? EXIT_SETUP : receive_until(t, 2, pp, dir, o, t0);
  fprintf(stderr, "cyclone_peer: recv done after %.0f ms (pose %u, image %u samples)\n", ms_since(t0),
          t[0].received, t[1].received);
  dds_delete(DDS_CYCLONEDDS_HANDLE);
  return rc;
}

/* -------------------------------------------------------------------- send */

static void fill_header(std_msgs_msg_Header *h, const char *frame_id)
{
  h->stamp.sec = INTEROP_STAMP_SEC;
  h->stamp.nanosec = INTEROP_STAMP_NANOSEC;
  h->frame_id = (char *)frame_id; /* only read by dds_write */
}

static void fill_pose(geometry_msgs_msg_PoseStamped *s, const char *frame_id)
{
  memset(s, 0, sizeof(*s));
  fill_header(&s->header, frame_id);
  s->pose.position.x = INTEROP_POSITION_X;
  s->pose.position.y = INTEROP_POSITION_Y;
  s->pose.position.z = INTEROP_POSITION_Z;
  s->pose.orientation.x = INTEROP_ORIENTATION_X;
  s->pose.orientation.y = INTEROP_ORIENTATION_Y;
  s->pose.orientation.z = INTEROP_ORIENTATION_Z;
  s->pose.orientation.w = INTEROP_ORIENTATION_W;
}

/* pixels must hold INTEROP_IMAGE_SIZE bytes; the sample only borrows it. */
static void fill_image(sensor_msgs_msg_Image *s, const char *frame_id, uint8_t *pixels)
{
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

static void log_pub_match(dds_entity_t wr, const char *label, dds_time_t t0)
{
  dds_publication_matched_status_t st;
  if (dds_get_publication_matched_status(wr, &st) == 0 && st.current_count_change != 0)
    fprintf(stderr, "cyclone_peer: %s writer now matches %" PRIu32 " reader(s) after %.0f ms\n", label,
            st.current_count, ms_since(t0));
}

/* A failed write is reported but not fatal: with nobody listening there is
 * nothing to fail, and a slow reader only costs that sample. */
static void write_logged(dds_entity_t wr, const void *sample, const char *label, unsigned *errors)
{
  dds_return_t rc = dds_write(wr, sample);
  if (rc < 0 && (*errors)++ < 5)
    fprintf(stderr, "cyclone_peer: write %s: %s\n", label, dds_strretcode(rc));
}

/* Absolute deadlines keep the 20 Hz rate free of drift; 0.10 has no
 * dds_sleepuntil, only dds_sleepfor. */
static void sleep_until(dds_time_t t)
{
  dds_duration_t d = t - dds_time();
  if (d > 0)
    dds_sleepfor(d);
}

static void publish_until(dds_entity_t pose_wr, dds_entity_t image_wr, int64_t duration_ms, dds_time_t t0)
{
  static uint8_t pixels[INTEROP_IMAGE_SIZE];
  geometry_msgs_msg_PoseStamped pose;
  sensor_msgs_msg_Image image;
  unsigned count = 0, errors = 0;
  fill_pose(&pose, INTEROP_FRAME_ID_CYCLONE);
  fill_image(&image, INTEROP_FRAME_ID_CYCLONE, pixels);
  for (dds_time_t next = t0; next < t0 + DDS_MSECS(duration_ms); next += PUBLISH_PERIOD, count++) {
    log_pub_match(pose_wr, "pose", t0);
    log_pub_match(image_wr, "image", t0);
    write_logged(pose_wr, &pose, "pose", &errors);
    write_logged(image_wr, &image, "image", &errors);
    sleep_until(next + PUBLISH_PERIOD);
  }
  fprintf(stderr, "cyclone_peer: sent %u pose+image pairs in %.0f ms, %u write errors\n", count, ms_since(t0),
          errors);
}

static int run_send(const struct options *o)
{
  const dds_topic_descriptor_t pose_desc = ros_descriptor(&geometry_msgs_msg_PoseStamped_desc, INTEROP_TYPE_POSE_STAMPED);
  const dds_topic_descriptor_t image_desc = ros_descriptor(&sensor_msgs_msg_Image_desc, INTEROP_TYPE_IMAGE);
  const dds_time_t t0 = dds_time();
  dds_entity_t pp = create_participant(o);
  if (pp < 0)
    return EXIT_SETUP;
  dds_entity_t pose_wr = create_endpoint(pp, true, &pose_desc, FROM_CYCLONE.pose_topic);
  dds_entity_t image_wr = create_endpoint(pp, true, &image_desc, FROM_CYCLONE.image_topic);
  int rc = EXIT_SETUP;
  if (pose_wr >= 0 && image_wr >= 0) {
    publish_until(pose_wr, image_wr, o->ms, t0);
    /* Let reliable readers catch up on the last samples before we vanish. */
    dds_wait_for_acks(pose_wr, DDS_MSECS(500));
    dds_wait_for_acks(image_wr, DDS_MSECS(500));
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

#include "endoscan/core/subscription.hpp"

#include "endoscan/core/names.hpp"

namespace endoscan::core {

namespace dds = eprosima::fastdds::dds;

namespace {
std::int64_t to_ns(const eprosima::fastrtps::rtps::Time_t& time) {
  return static_cast<std::int64_t>(time.seconds()) * 1'000'000'000LL + time.nanosec();
}
}  // namespace

SubscriptionBase::SubscriptionBase(Context& context, Executor& executor, std::string ros_topic,
                                   std::string dds_type,
                                   std::shared_ptr<dds::TopicDataType> typed,
                                   const QosProfile& qos)
    : context_(context),
      executor_(executor),
      ros_topic_(std::move(ros_topic)),
      dds_type_(std::move(dds_type)),
      typed_(std::move(typed)),
      qos_(qos) {}

SubscriptionBase::~SubscriptionBase() {
  // Deleting the reader first guarantees no listener call outlives this object.
  if (reader_ != nullptr) context_.subscriber()->delete_datareader(reader_);
  if (topic_ != nullptr) context_.release_topic(topic_);
}

Status SubscriptionBase::init() {
  context_.wire_type(dds_type_, typed_);
  const std::string dds_topic = ros_topic_to_dds(ros_topic_);
  if (Status status = context_.acquire_topic(dds_topic, dds_type_, &topic_); !status) {
    return status;
  }
  // The listener is attached only once reader_ is set: with a latched (transient-local)
  // writer already matched, Fast DDS can report data from inside create_datareader, and
  // the take job would then run on the executor before reader_ was assigned.
  reader_ = context_.subscriber()->create_datareader(topic_, to_reader_qos(qos_), nullptr,
                                                     dds::StatusMask::none());
  if (reader_ == nullptr) return Status::error("could not create a reader on " + ros_topic_);
  if (reader_->set_listener(this, dds::StatusMask::data_available()) !=
      ReturnCode_t::RETCODE_OK) {
    return Status::error("could not attach the listener to the reader on " + ros_topic_);
  }
  // Samples that arrived before the listener was attached raised no callback.
  on_data_available(reader_);
  return Status::ok();
}

int SubscriptionBase::matched_count() const {
  dds::SubscriptionMatchedStatus status;
  reader_->get_subscription_matched_status(status);
  return status.current_count;
}

void SubscriptionBase::on_data_available(dds::DataReader* /*reader*/) { schedule_take(); }

// The flag is cleared before the take: a sample arriving after the take found none raises
// on_data_available, which then posts again.
void SubscriptionBase::schedule_take() {
  if (take_pending_.exchange(true)) return;
  std::weak_ptr<SubscriptionBase> weak = weak_from_this();
  executor_.post([weak] {
    if (auto self = weak.lock()) {
      self->take_pending_.store(false);
      if (self->deliver_one()) self->schedule_take();
    }
  });
}

bool SubscriptionBase::take_one(WireSample* sample, MessageInfo* info) {
  dds::SampleInfo sample_info;
  while (reader_->take_next_sample(sample, &sample_info) == ReturnCode_t::RETCODE_OK) {
    if (!sample_info.valid_data) continue;
    info->source_timestamp_ns = to_ns(sample_info.source_timestamp);
    info->reception_timestamp_ns = to_ns(sample_info.reception_timestamp);
    return true;
  }
  return false;
}

}  // namespace endoscan::core

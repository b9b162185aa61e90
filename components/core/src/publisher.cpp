#include "endoscan/core/publisher.hpp"

#include "endoscan/core/names.hpp"

namespace endoscan::core {

namespace dds = eprosima::fastdds::dds;

PublisherBase::PublisherBase(Context& context, std::string ros_topic, std::string dds_type,
                             std::shared_ptr<dds::TopicDataType> typed, const QosProfile& qos)
    : context_(context),
      ros_topic_(std::move(ros_topic)),
      dds_type_(std::move(dds_type)),
      typed_(std::move(typed)),
      qos_(qos) {}

PublisherBase::~PublisherBase() {
  if (writer_ != nullptr) context_.publisher()->delete_datawriter(writer_);
  if (topic_ != nullptr) context_.release_topic(topic_);
}

Status PublisherBase::init() {
  context_.wire_type(dds_type_, typed_);
  const std::string dds_topic = ros_topic_to_dds(ros_topic_);
  if (Status status = context_.acquire_topic(dds_topic, dds_type_, &topic_); !status) {
    return status;
  }
  writer_ = context_.publisher()->create_datawriter(topic_, to_writer_qos(qos_));
  if (writer_ == nullptr) return Status::error("could not create a writer on " + ros_topic_);
  return Status::ok();
}

int PublisherBase::matched_count() const {
  dds::PublicationMatchedStatus status;
  writer_->get_publication_matched_status(status);
  return status.current_count;
}

bool PublisherBase::write(WireSample* sample) { return writer_->write(sample); }

}  // namespace endoscan::core

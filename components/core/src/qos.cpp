#include "endoscan/core/qos.hpp"

namespace endoscan::core {

const char* to_string(Reliability value) {
  return value == Reliability::kReliable ? "reliable" : "best_effort";
}
const char* to_string(Durability value) {
  return value == Durability::kVolatile ? "volatile" : "transient_local";
}
const char* to_string(History value) {
  return value == History::kKeepLast ? "keep_last" : "keep_all";
}

bool parse(const std::string& text, Reliability* out) {
  if (text == "reliable") *out = Reliability::kReliable;
  else if (text == "best_effort") *out = Reliability::kBestEffort;
  else return false;
  return true;
}
bool parse(const std::string& text, Durability* out) {
  if (text == "volatile") *out = Durability::kVolatile;
  else if (text == "transient_local") *out = Durability::kTransientLocal;
  else return false;
  return true;
}
bool parse(const std::string& text, History* out) {
  if (text == "keep_last") *out = History::kKeepLast;
  else if (text == "keep_all") *out = History::kKeepAll;
  else return false;
  return true;
}

std::string describe(const QosProfile& qos) {
  std::string text = std::string(to_string(qos.reliability)) + ", " + to_string(qos.durability) +
                     ", " + to_string(qos.history);
  if (qos.history == History::kKeepLast) text += " " + std::to_string(qos.depth);
  return text;
}

}  // namespace endoscan::core

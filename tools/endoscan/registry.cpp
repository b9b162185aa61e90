#include "registry.hpp"

#include "demo/listener.hpp"
#include "demo/talker.hpp"

namespace endoscan::cli {

const core::ComponentRegistry& component_registry() {
  static const core::ComponentRegistry registry = [] {
    core::ComponentRegistry components;
    components.add(core::make_component_info<demo::Talker>(
        "talker", "demo: publishes 'hello <n>' on /chatter"));
    components.add(core::make_component_info<demo::Listener>(
        "listener", "demo: logs what arrives on /chatter"));
    return components;
  }();
  return registry;
}

}  // namespace endoscan::cli

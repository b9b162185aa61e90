#include "endoscan/core/component.hpp"

namespace endoscan::core {

void ComponentRegistry::add(ComponentInfo info) {
  const std::string name = info.name;
  components_[name] = std::move(info);
}

const ComponentInfo* ComponentRegistry::find(const std::string& name) const {
  const auto it = components_.find(name);
  return it == components_.end() ? nullptr : &it->second;
}

std::vector<const ComponentInfo*> ComponentRegistry::list() const {
  std::vector<const ComponentInfo*> infos;
  for (const auto& entry : components_) infos.push_back(&entry.second);
  return infos;
}

}  // namespace endoscan::core

#pragma once
/// @file component.hpp
/// Components and the registry that the command line and the launcher build them from.

#include "endoscan/core/node.hpp"
#include "endoscan/core/params.hpp"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace endoscan::core {

/// Base of every component: a class whose constructor `(Node&, const Params&)` declares
/// its parameters, creates its publishers and subscriptions and keeps its algorithm in a
/// DDS-free library. Nothing else is required of it; destruction releases everything.
class Component {
 public:
  virtual ~Component() = default;
};

using ComponentFactory = std::function<std::unique_ptr<Component>(Node&, const Params&)>;

/// A component type as the registry knows it.
struct ComponentInfo {
  std::string name;         ///< as in `endoscan run <name>` and launch files
  std::string description;  ///< one line for `endoscan components`
  ComponentFactory factory;
};

template <class C>
ComponentInfo make_component_info(std::string name, std::string description) {
  return {std::move(name), std::move(description),
          [](Node& node, const Params& params) { return std::make_unique<C>(node, params); }};
}

/// Every component type this executable can run, by name. Filled explicitly at start-up
/// (static registration would be dropped by the linker from static libraries).
class ComponentRegistry {
 public:
  void add(ComponentInfo info);
  const ComponentInfo* find(const std::string& name) const;
  std::vector<const ComponentInfo*> list() const;

 private:
  std::map<std::string, ComponentInfo> components_;
};

}  // namespace endoscan::core

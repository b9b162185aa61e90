#pragma once

#include "endoscan/core/component.hpp"

namespace endoscan::cli {

/// Every component type the `endoscan` executable can run.
const core::ComponentRegistry& component_registry();

}  // namespace endoscan::cli

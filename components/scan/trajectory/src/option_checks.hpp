#pragma once
/// @file option_checks.hpp
/// The planners' checks: the scanning libraries' shared ones (endoscan/scan/checks.hpp).

#include "endoscan/scan/checks.hpp"

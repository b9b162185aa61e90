#pragma once
/// @file bag_commands.hpp
/// `endoscan record`, `play` and `bag info|recover` (bag_commands.cpp).

#include "commands.hpp"

namespace endoscan::cli {

void add_record_command(CLI::App& app, Action* action);
void add_play_command(CLI::App& app, Action* action);
void add_bag_command(CLI::App& app, Action* action);

}  // namespace endoscan::cli

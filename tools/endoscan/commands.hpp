#pragma once
/// @file commands.hpp
/// The `endoscan` command line: one function adds each command to the CLI11 app.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace endoscan::cli {

/// A command's action, run after parsing; returns the process exit code.
using Action = std::function<int()>;

void add_run_command(CLI::App& app, Action* action);
void add_launch_command(CLI::App& app, Action* action, const std::string& self_exe);
void add_components_command(CLI::App& app, Action* action);
void add_topic_command(CLI::App& app, Action* action);
void add_sim_command(CLI::App& app, Action* action);
void add_calibrate_command(CLI::App& app, Action* action);
/// `calibrate hand-eye` and `calibrate probe-tip` (calibrate_marker_command.cpp).
void add_calibrate_marker_subcommands(CLI::App* calibrate, Action* action);
void add_probe_rotation_subcommand(CLI::App* calibrate, Action* action);
/// A chessboard's inner corners as "COLSxROWS" (e.g. 9x6, both at least 2); false if not.
bool parse_board(const std::string& text, int* cols, int* rows);
void add_stereo_command(CLI::App& app, Action* action);
void add_evaluate_command(CLI::App& app, Action* action);
/// `mosaic`: the offline mosaic and track of a directory of pCLE frames or a video.
void add_mosaic_command(CLI::App& app, Action* action);
/// `fuse`: saved mosaics laid onto a surface PLY, to PLY and PCD (fuse_command.cpp).
void add_fuse_command(CLI::App& app, Action* action);
void add_scan_command(CLI::App& app, Action* action);

}  // namespace endoscan::cli

#pragma once
// The aeroptam command line: each sub-command registers itself on the CLI11 app and sets `run`
// to the function that executes it after parsing. Only apps/ parses flags (STYLE.md).
#include <functional>

#include <CLI/CLI.hpp>

namespace aeroptam::app {

/// What a sub-command leaves behind for main(): the action to run once parsing succeeded.
using Action = std::function<int()>;

void register_eval(CLI::App& app, Action& action);
void register_simulate(CLI::App& app, Action& action);
void register_info(CLI::App& app, Action& action);
void register_run(CLI::App& app, Action& action);
void register_eval_obstacles(CLI::App& app, Action& action);
void register_lee(CLI::App& app, Action& action);
void register_eval_points(CLI::App& app, Action& action);
void register_darken(CLI::App& app, Action& action);

}  // namespace aeroptam::app

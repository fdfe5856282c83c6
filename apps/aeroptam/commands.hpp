#pragma once
// The aeroptam command line: each sub-command registers itself on the CLI11 app and sets `run`
// to the function that executes it after parsing. Only apps/ parses flags (STYLE.md).
#include <functional>
#include <string>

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

/// An unexpected exception's message on one line (OpenCV's end with a newline and may hold
/// several): line breaks become spaces, trailing blanks go.
inline std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

}  // namespace aeroptam::app

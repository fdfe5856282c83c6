#pragma once
// Reading JSON Lines files of a run (obstacles.jsonl, warnings.jsonl), one object per line.
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "aeroptam/core/result.hpp"

namespace aeroptam::eval::detail {

/// Calls `fn(json, lineno)` (returning Status) for every non-empty line of `path`. Errors as
/// values: "<path>: cannot open (expected <what>)", "<path>:<line>: not valid JSON", or fn's.
template <class F>
Status for_each_jsonl(const std::filesystem::path& path, const std::string& what, F&& fn) {
  std::ifstream f(path);
  if (!f) return make_error(path.string(), "", "cannot open (expected " + what + ")");
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      return make_error(path.string(), std::to_string(lineno), "not valid JSON");
    }
    if (auto st = fn(j, lineno); !st) return st;
  }
  return Status::success();
}

}  // namespace aeroptam::eval::detail

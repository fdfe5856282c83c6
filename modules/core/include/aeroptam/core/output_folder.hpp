#pragma once
// A folder that a tool writes whole (aeroptam simulate, aeroptam darken): nothing of the user's is
// overwritten, and an earlier output of the same tool is replaced whole, so that none of its
// images (another length or size) stays beside the new frames.txt.
#include <filesystem>
#include <string>

#include "aeroptam/core/result.hpp"

namespace aeroptam {

/// A new or empty `dir` is used as it is. A folder holding `marker` (the file the tool writes into
/// every output, e.g. sim.yaml) is an earlier output: its images/ are removed. Any other folder is
/// refused, naming `tool` and `marker`.
Status prepare_output_folder(const std::filesystem::path& dir, const std::string& marker, const std::string& tool);

}  // namespace aeroptam

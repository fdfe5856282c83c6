#pragma once
// Test support: where the real sequences of ../shared/data are, and a skip that says why.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace aeroptam::testing {

/// The shared data folder: $AEROPTAM_DATA_DIR (set by CMake for every test), else ../shared/data
/// relative to the source tree. nullopt when it does not exist.
std::optional<std::filesystem::path> shared_data_dir();

/// The folder of one sequence (e.g. "tum_fr1_xyz_37"), or nullopt when it is absent.
std::optional<std::filesystem::path> sequence_dir(const std::string& name);

/// A fresh, empty temporary folder unique to the running test (removed at the next call with the
/// same test name, never shared between tests).
std::filesystem::path temp_dir();
/// The source tree (config/ holds the shipped configurations).
std::filesystem::path source_dir();
/// The lines of a text file that are neither blank nor '#' comments (a trailing CR dropped), read
/// independently of the io module.
std::vector<std::string> data_lines(const std::filesystem::path& path);

}  // namespace aeroptam::testing

/// Skips the test with a clear message when the named sequence is not present; otherwise declares
/// `const std::filesystem::path var` pointing at it.
#define AEROPTAM_REQUIRE_SEQUENCE(var, name)                                                    \
  const auto var##_opt = ::aeroptam::testing::sequence_dir(name);                               \
  if (!var##_opt) {                                                                             \
    GTEST_SKIP() << "real data folder '" << (name)                                              \
                 << "' not found (set AEROPTAM_DATA_DIR or provide ../shared/data); skipping";  \
  }                                                                                             \
  const std::filesystem::path var = *var##_opt

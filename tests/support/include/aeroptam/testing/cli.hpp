#pragma once
// Test support for command-line tests: run the aeroptam binary of this build tree and capture
// what it printed.
#include <filesystem>
#include <initializer_list>
#include <string>

#include <gtest/gtest.h>

namespace aeroptam::testing {

struct CliRun {
  int code = -1;  ///< exit code; -1 when the binary was not found or did not exit normally
  std::string out, err;
};

/// The whole content of a file ("" when it cannot be read).
std::string slurp(const std::filesystem::path& path);
/// The aeroptam binary: $AEROPTAM_BIN, else bin/aeroptam of the build tree the test runs from;
/// "" when there is none.
std::string aeroptam_binary();
/// `text` as one shell word: in single quotes, a quote inside written '\''.
std::string shell_quote(const std::string& text);
/// Runs `aeroptam <args>` (args as a shell would split them) with stdout and stderr captured in
/// files of `dir`.
CliRun run_cli(const std::string& args, const std::filesystem::path& dir);
/// Success when `r` ended with exactly one line "aeroptam: error: ..." on stderr that contains
/// every one of `parts`, and exit code `exit_code` (any non-zero code when exit_code < 0).
::testing::AssertionResult one_error_line(const CliRun& r, std::initializer_list<const char*> parts, int exit_code = -1);

}  // namespace aeroptam::testing

#define AEROPTAM_REQUIRE_BIN()                    \
  if (::aeroptam::testing::aeroptam_binary().empty()) \
  GTEST_SKIP() << "aeroptam binary not found (set AEROPTAM_BIN); skipping"

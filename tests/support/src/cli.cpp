#include "aeroptam/testing/cli.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace aeroptam::testing {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string aeroptam_binary() {
  if (const char* env = std::getenv("AEROPTAM_BIN"); env && *env) return env;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const auto guess = exe.parent_path().parent_path() / "bin" / "aeroptam";
  return std::filesystem::exists(guess, ec) ? guess.string() : std::string();
}

std::string shell_quote(const std::string& text) {
  std::string q(1, '\'');
  for (const char c : text) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  q += '\'';
  return q;
}

CliRun run_cli(const std::string& args, const std::filesystem::path& dir) {
  const std::string bin = aeroptam_binary();
  CliRun r;
  if (bin.empty()) return r;
  const auto out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = shell_quote(bin) + " " + args + " >" + shell_quote(out.string()) + " 2>" + shell_quote(err.string());
  const int status = std::system(cmd.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

::testing::AssertionResult one_error_line(const CliRun& r, std::initializer_list<const char*> parts, int exit_code) {
  if (exit_code >= 0 && r.code != exit_code)
    return ::testing::AssertionFailure() << "exit code " << r.code << " (expected " << exit_code << ")";
  if (exit_code < 0 && r.code == 0) return ::testing::AssertionFailure() << "exit code 0";
  std::string e = r.err;
  while (!e.empty() && e.back() == '\n') e.pop_back();
  if (e.find('\n') != std::string::npos) return ::testing::AssertionFailure() << "more than one line: " << r.err;
  if (e.rfind("aeroptam: error: ", 0) != 0) return ::testing::AssertionFailure() << "not an error line: " << r.err;
  for (const char* p : parts)
    if (e.find(p) == std::string::npos) return ::testing::AssertionFailure() << "'" << p << "' missing: " << e;
  return ::testing::AssertionSuccess();
}

}  // namespace aeroptam::testing

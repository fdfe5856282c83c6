#include "aeroptam/testing/data.hpp"

#include <cstdlib>
#include <fstream>
#include <system_error>

namespace aeroptam::testing {

std::optional<std::filesystem::path> shared_data_dir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("AEROPTAM_DATA_DIR"); env != nullptr && *env != '\0') {
    dir = env;
  } else {
    dir = std::filesystem::path(AEROPTAM_SOURCE_DIR) / ".." / "shared" / "data";
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return std::nullopt;
  return std::filesystem::weakly_canonical(dir, ec);
}

std::optional<std::filesystem::path> sequence_dir(const std::string& name) {
  const auto root = shared_data_dir();
  if (!root) return std::nullopt;
  std::error_code ec;
  const auto dir = *root / name;
  if (!std::filesystem::is_directory(dir, ec)) return std::nullopt;
  return dir;
}

std::filesystem::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "aeroptam_test";
  if (info != nullptr) name += std::string("_") + info->test_suite_name() + "_" + info->name();
  for (char& c : name) {
    if (c == '/' || c == '\\') c = '_';
  }
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path source_dir() { return AEROPTAM_SOURCE_DIR; }

std::vector<std::string> data_lines(const std::filesystem::path& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    if (l.empty() || l[0] == '#') continue;
    out.push_back(l);
  }
  return out;
}

}  // namespace aeroptam::testing

#include "aeroptam/core/output_folder.hpp"

namespace aeroptam {

Status prepare_output_folder(const std::filesystem::path& dir, const std::string& marker, const std::string& tool) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec) || fs::is_empty(dir, ec)) return Status::success();
  if (!fs::exists(dir / marker, ec))
    return make_error(dir.string(), "",
                      "expected a new or empty folder, or one `aeroptam " + tool + "` wrote (it has no " + marker + ")");
  fs::remove_all(dir / "images", ec);
  if (ec) return make_error((dir / "images").string(), "", "cannot remove the previous images: " + ec.message());
  return Status::success();
}

}  // namespace aeroptam

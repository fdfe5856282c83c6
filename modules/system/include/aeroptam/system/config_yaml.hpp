#pragma once
// Loading and saving the system configuration as YAML, in one place (STYLE.md "Configuration").
// Every field of SystemConfig has a key of the same name; a file may give any subset (the rest
// keep their documented defaults). Unknown keys and wrong types are errors that name the file,
// line and key.
#include <filesystem>
#include <string>

#include "aeroptam/core/result.hpp"
#include "aeroptam/system/system.hpp"

namespace aeroptam::system {

/// Reads `path` over the defaults in `base`, then validates.
Result<SystemConfig> load_system_config(const std::filesystem::path& path, const SystemConfig& base = {});
/// Parses YAML text (used by tests; `name` is the file name used in messages).
Result<SystemConfig> parse_system_config(const std::string& yaml, const std::string& name,
                                         const SystemConfig& base = {});
/// The whole effective configuration as YAML (loadable again).
std::string dump_system_config(const SystemConfig& config);

}  // namespace aeroptam::system

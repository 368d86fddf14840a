#include "plot_script.hpp"

#include <system_error>

namespace grainpile::app {

namespace fs = std::filesystem;

std::vector<fs::path> scriptCandidates(const std::string& name) {
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
#ifdef GRAINPILE_INSTALL_SCRIPT_DIR
    candidates.push_back((self.parent_path() / GRAINPILE_INSTALL_SCRIPT_DIR / name).lexically_normal());
#endif
    candidates.push_back(self.parent_path() / name);
  }
#ifdef GRAINPILE_SCRIPT_SOURCE_DIR
  candidates.push_back(fs::path(GRAINPILE_SCRIPT_SOURCE_DIR) / name);
#endif
  return candidates;
}

std::optional<fs::path> findScript(const std::string& name) {
  for (const fs::path& c : scriptCandidates(name)) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return c;
  }
  return std::nullopt;
}

std::string candidateList(const std::vector<fs::path>& candidates) {
  std::string list;
  for (const fs::path& c : candidates) list += (list.empty() ? "" : ", ") + c.string();
  return list.empty() ? "nothing" : list;
}

}  // namespace grainpile::app

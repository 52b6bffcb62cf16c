#include "service/source_scan.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace mocarc::service {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// The .asf an .amc takes: the override, else the only .asf in its folder, else one whose stem
// starts the .amc's stem (CMU: 01.asf for 01_01.amc).
std::string find_asf(const fs::path& amc, const std::optional<std::string>& asf_override,
                     std::string& problem) {
  if (asf_override) return *asf_override;
  std::vector<fs::path> candidates;
  std::error_code ec;
  for (const auto& entry :
       fs::directory_iterator(amc.parent_path().empty() ? "." : amc.parent_path(), ec)) {
    if (entry.is_regular_file(ec) && lower_extension(entry.path()) == ".asf")
      candidates.push_back(entry.path());
  }
  std::sort(candidates.begin(), candidates.end());
  if (candidates.size() == 1) return candidates[0].string();
  const std::string stem = amc.stem().string();
  for (const fs::path& c : candidates) {
    if (stem.rfind(c.stem().string(), 0) == 0) return c.string();
  }
  problem = candidates.empty()
                ? "no .asf skeleton in its folder (give --asf)"
                : "several .asf files in its folder and none matches its name (give --asf)";
  return "";
}

void add_file(const fs::path& file, const std::string& name, const std::optional<std::string>& asf,
              std::vector<SourceItem>& out) {
  SourceItem item;
  item.name = name;
  item.path = file.string();
  const std::string ext = lower_extension(file);
  if (ext == ".amc") item.asf_path = find_asf(file, asf, item.problem);
  if (ext == ".asf") item.problem = "an .asf holds a skeleton only: give its .amc motion files";
  out.push_back(std::move(item));
}

}  // namespace

std::vector<SourceItem> scan_sources(const std::vector<std::string>& paths,
                                     const std::optional<std::string>& asf_override) {
  std::vector<SourceItem> out;
  for (const std::string& arg : paths) {
    std::error_code ec;
    const fs::path root(arg);
    if (fs::is_directory(root, ec)) {
      std::vector<fs::path> files;
      for (auto it = fs::recursive_directory_iterator(
               root, fs::directory_options::skip_permission_denied, ec);
           it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (ec) break;
        const std::string ext = lower_extension(it->path());
        if ((ext == ".bvh" || ext == ".amc") && it->is_regular_file(ec))
          files.push_back(it->path());
      }
      std::sort(files.begin(), files.end());
      for (const fs::path& f : files) {
        fs::path relative = f.lexically_relative(root);
        relative.replace_extension();
        add_file(f, relative.generic_string(), asf_override, out);
      }
    } else if (fs::is_regular_file(root, ec)) {
      add_file(root, root.stem().string(), asf_override, out);
    } else {
      out.push_back({root.stem().string(), arg, "", "no such file or folder"});
    }
  }
  return out;
}

}  // namespace mocarc::service

// Finding the sources an ingest names: files, or folders searched recursively for .bvh files and
// .asf + .amc pairs. A clip's name is its path relative to the argument it was found under,
// without the extension, with '/' separators; a file argument's name is its stem.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace mocarc::service {

struct SourceItem {
  std::string name;
  std::string path;      // the .bvh or .amc file
  std::string asf_path;  // for an .amc: its skeleton; empty for BVH
  std::string problem;   // set when the item cannot be ingested (e.g. no .asf for an .amc)
};

// Items in a stable order (sorted by path within each argument). `asf_override` names the
// skeleton for every .amc (--asf). A missing argument becomes an item with a problem.
std::vector<SourceItem> scan_sources(const std::vector<std::string>& paths,
                                     const std::optional<std::string>& asf_override);

}  // namespace mocarc::service

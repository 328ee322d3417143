#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace tvcast {

// Region names of a label atlas, as mricron's aal.nii.txt lists them: "index name code" per line.
struct AtlasLabels {
  std::map<int, std::string> names;  // label value in the atlas volume -> region name

  static AtlasLabels read(const std::filesystem::path& file);
  // Labels whose name matches a glob pattern with '*' (e.g. "*_L": the left hemisphere).
  std::vector<int> matching(const std::string& pattern) const;
};

bool globMatch(const std::string& pattern, const std::string& text);

}  // namespace tvcast

#include "atlas_labels.h"

#include <fstream>
#include <sstream>

#include "core/json_object.h"

namespace tvcast {

AtlasLabels AtlasLabels::read(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open the label list");
  AtlasLabels out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream s(line);
    int index = 0;
    std::string name;
    if (!(s >> index >> name) || index < 0)
      throw InputError(file.string() + ": line " + std::to_string(n) + ": expected \"index name [code]\"");
    out.names[index] = name;
  }
  if (out.names.empty()) throw InputError(file.string() + ": no labels");
  return out;
}

bool globMatch(const std::string& p, const std::string& t) {
  std::size_t pi = 0, ti = 0, star = std::string::npos, mark = 0;
  while (ti < t.size()) {
    if (pi < p.size() && (p[pi] == t[ti] || p[pi] == '?')) {
      ++pi;
      ++ti;
    } else if (pi < p.size() && p[pi] == '*') {
      star = pi++;
      mark = ti;
    } else if (star != std::string::npos) {
      pi = star + 1;
      ti = ++mark;
    } else {
      return false;
    }
  }
  while (pi < p.size() && p[pi] == '*') ++pi;
  return pi == p.size();
}

std::vector<int> AtlasLabels::matching(const std::string& pattern) const {
  std::vector<int> out;
  for (const auto& [index, name] : names)
    if (globMatch(pattern, name)) out.push_back(index);
  return out;
}

}  // namespace tvcast

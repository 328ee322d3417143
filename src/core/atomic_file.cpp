#include "core/atomic_file.h"

#include <fstream>
#include <stdexcept>

namespace tvcast {

namespace fs = std::filesystem;

void checkOutputFile(const fs::path& file, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw std::runtime_error(file.string() + ": is a folder; " + what + " is a file");
  const fs::path parent = file.parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw std::runtime_error(file.string() + ": its folder does not exist (for " + what + ")");
}

void writeFileAtomically(const fs::path& file, const std::string& text, const std::string& what) {
  checkOutputFile(file, what);
  const fs::path tmp = file.string() + ".partial";
  std::error_code ec;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (out) out << text;
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      throw std::runtime_error(file.string() + ": cannot write " + what);
    }
  }
  fs::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error(file.string() + ": cannot write " + what + ": " + ec.message());
  }
}

}  // namespace tvcast

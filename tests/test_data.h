#pragma once
// Debian-packaged data the tests read, at its install paths. A missing file fails the test with the
// package to install.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

namespace tvcast::testdata {

inline std::filesystem::path require(const std::filesystem::path& p, const char* package) {
  if (!std::filesystem::exists(p))
    ADD_FAILURE() << p << " is missing: install the Debian package " << package << " (scripts/setup does)";
  return p;
}
inline std::filesystem::path ch2bet() { return require("/usr/share/mricron/templates/ch2bet.nii.gz", "mricron-data"); }
inline std::filesystem::path aal() { return require("/usr/share/mricron/templates/aal.nii.gz", "mricron-data"); }
inline std::filesystem::path nibabel(const std::string& name) {
  return require("/usr/lib/python3/dist-packages/nibabel/tests/data/" + name, "python3-nibabel");
}

// The message of what f throws ("" when it does not throw).
inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace tvcast::testdata

#include "dicom_geometry.h"

#include <gdcmScanner.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/json_object.h"

namespace tvcast {

namespace {

[[noreturn]] void fail(const std::filesystem::path& p, const std::string& what) { throw InputError(p.string() + ": " + what); }

// A multi-valued decimal string ("a\b\c") as numbers; empty when any is not a finite number.
std::vector<double> numbers(const char* text) {
  std::vector<double> out;
  if (!text) return out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, '\\')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (!std::isfinite(v)) return {};
      out.push_back(v);
    } catch (const std::exception&) {
      return {};
    }
  }
  return out;
}

// A tag's value as shown in a message: without DICOM's padding.
std::string shown(const char* text) {
  std::string s = text ? text : "";
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

void checkDicomGeometry(const std::vector<std::filesystem::path>& files, const std::filesystem::path& where) {
  if (files.empty()) return;
  const gdcm::Tag samples(0x0028, 0x0002), spacing(0x0028, 0x0030), orientation(0x0020, 0x0037), position(0x0020, 0x0032);
  gdcm::Scanner scanner;
  for (const auto& t : {samples, spacing, orientation, position}) scanner.AddTag(t);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.string());
  if (!scanner.Scan(names)) fail(where, "cannot read the series' tags");
  std::vector<double> normal;
  std::vector<double> along;  // each slice's position along the normal, mm
  for (const auto& f : names) {
    const char* s = scanner.GetValue(f.c_str(), samples);
    if (s && std::atoi(s) > 1) fail(f, "SamplesPerPixel (0028,0002) is " + shown(s) + ": a colour image; tvcast reads scalar images");
    if (const char* ps = scanner.GetValue(f.c_str(), spacing)) {
      const auto v = numbers(ps);
      if (v.size() != 2 || !(v[0] > 0) || !(v[1] > 0))
        fail(f, "PixelSpacing (0028,0030) '" + shown(ps) + "' is not two positive spacings (mm)");
    }
    const char* io = scanner.GetValue(f.c_str(), orientation);
    if (!io) continue;  // no patient geometry (a secondary capture, say): ITK's defaults, as every viewer
    const auto o = numbers(io);
    if (o.size() != 6) fail(f, "ImageOrientationPatient (0020,0037) '" + shown(io) + "' is not six numbers");
    const double* row = o.data();
    const double* col = o.data() + 3;
    if (std::abs(std::sqrt(dot(row, row)) - 1) > 1e-2 || std::abs(std::sqrt(dot(col, col)) - 1) > 1e-2 ||
        std::abs(dot(row, col)) > 1e-2)
      fail(f, "ImageOrientationPatient (0020,0037) '" + shown(io) + "': its row and column are not perpendicular unit vectors");
    const std::vector<double> n = {row[1] * col[2] - row[2] * col[1], row[2] * col[0] - row[0] * col[2], row[0] * col[1] - row[1] * col[0]};
    if (normal.empty()) normal = n;
    else if (dot(normal.data(), n.data()) < 0.9999) fail(f, "ImageOrientationPatient (0020,0037) differs from the series' first slice's");
    if (const char* ip = scanner.GetValue(f.c_str(), position)) {
      const auto p = numbers(ip);
      if (p.size() != 3) fail(f, "ImagePositionPatient (0020,0032) '" + shown(ip) + "' is not three numbers");
      along.push_back(dot(p.data(), normal.data()));
    }
  }
  if (along.size() < 2) return;
  std::sort(along.begin(), along.end());
  double minGap = 1e300, maxGap = 0;
  for (std::size_t i = 1; i < along.size(); ++i) {
    const double g = along[i] - along[i - 1];
    if (g < 1e-3) fail(where, "two slices lie at one ImagePositionPatient (0020,0032), " + std::to_string(along[i]) +
                                  " mm along the slice normal: not one volume");
    minGap = std::min(minGap, g);
    maxGap = std::max(maxGap, g);
  }
  if (maxGap > minGap * 1.01)
    fail(where, "the slices are unevenly spaced (ImagePositionPatient (0020,0032) gaps from " + std::to_string(minGap) +
                    " to " + std::to_string(maxGap) + " mm): tvcast needs a regular grid; resample the series");
}

}  // namespace tvcast

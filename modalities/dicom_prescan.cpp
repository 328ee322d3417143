#include "dicom_prescan.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "core/json_object.h"

namespace tvcast {

namespace {

constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;

struct Walker {
  std::span<const std::uint8_t> b;
  bool explicitVr = true;
  std::string problem;

  std::uint16_t u16(std::size_t at) const { return std::uint16_t(b[at] | (b[at + 1] << 8)); }
  std::uint32_t u32(std::size_t at) const {
    return std::uint32_t(b[at]) | (std::uint32_t(b[at + 1]) << 8) | (std::uint32_t(b[at + 2]) << 16) | (std::uint32_t(b[at + 3]) << 24);
  }
  static bool knownVr(std::uint8_t a, std::uint8_t b) {
    static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO", "LT", "OB",
                                       "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM",
                                       "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    for (const char* v : kVrs)
      if (a == std::uint8_t(v[0]) && b == std::uint8_t(v[1])) return true;
    return false;
  }
  static bool longForm(const char vr[2]) {
    for (const char* v : {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"})
      if (vr[0] == v[0] && vr[1] == v[1]) return true;
    return false;
  }
  bool fail(std::uint16_t g, std::uint16_t e, std::uint64_t len, std::size_t left) {
    char t[160];
    std::snprintf(t, sizeof t, "data element (%04X,%04X) declares %llu bytes, but only %zu remain in the file", g, e,
                  static_cast<unsigned long long>(len), left);
    problem = t;
    return false;
  }

  // Elements from `at` until `end` (or an item / sequence delimiter with undefined lengths);
  // false on a problem or a layout it cannot follow (then problem stays empty).
  bool elements(std::size_t& at, std::size_t end, bool explicitNow, int depth) {
    if (depth > 64) return false;
    while (at + 8 <= end) {
      const std::uint16_t g = u16(at), e = u16(at + 2);
      if (g == 0xFFFE) {  // item, item delimiter, sequence delimiter: 4-byte length, no VR
        const std::uint32_t len = u32(at + 4);
        at += 8;
        if (e == 0xE00D || e == 0xE0DD) return true;
        if (e != 0xE000) return false;
        if (len == kUndefined) {
          if (!elements(at, end, explicitNow, depth + 1)) return false;
        } else {
          if (len > end - at) return fail(g, e, len, end - at);
          std::size_t inner = at;
          if (!elements(inner, at + len, explicitNow, depth + 1)) return problem.empty() ? (at += len, true) : false;
          at += len;
        }
        continue;
      }
      // Where an explicit-VR stream holds no VR DICOM defines, GDCM reads on as implicit VR: so
      // does the walk (and finds the lengths GDCM would allocate).
      if (explicitNow && !knownVr(b[at + 4], b[at + 5])) explicitNow = false;
      const bool ex = explicitNow;
      std::uint32_t len;
      bool sequence = false, decimal = false;
      if (ex) {
        const char vr[2] = {char(b[at + 4]), char(b[at + 5])};
        decimal = vr[0] == 'D' && vr[1] == 'S';
        sequence = vr[0] == 'S' && vr[1] == 'Q';
        if (longForm(vr)) {
          if (at + 12 > end) return false;
          len = u32(at + 8);
          at += 12;
        } else {
          len = u16(at + 6);
          at += 8;
        }
      } else {
        len = u32(at + 4);
        at += 8;
      }
      if (len == kUndefined) {  // a sequence, or encapsulated pixel data: items follow
        if (!elements(at, end, explicitNow, depth + 1)) return false;
        continue;
      }
      if (len > end - at) return fail(g, e, len, end - at);
      // A decimal or integer string with other characters (ITK and GDCM parse such a value for
      // seconds: a malformed ImageOrientationPatient kept one busy for half a minute).
      if (decimal) {
        for (std::size_t i = at; i < at + len; ++i)
          if (!std::strchr("0123456789+-.eE\\ ", b[i]) && b[i] != 0) {
            char t[120];
            std::snprintf(t, sizeof t, "data element (%04X,%04X) is a decimal string (DS) holding a byte 0x%02X no number has",
                          g, e, unsigned(b[i]));
            problem = t;
            return false;
          }
      }
      if (sequence) {
        std::size_t inner = at;
        if (!elements(inner, at + len, explicitNow, depth + 1) && !problem.empty()) return false;
      }
      at += len;
    }
    return true;
  }
};

}  // namespace

std::string dicomLengthProblem(std::span<const std::uint8_t> file) {
  Walker w{file};
  if (file.size() < 132 || std::memcmp(file.data() + 128, "DICM", 4) != 0) return "";  // no preamble: GDCM's call
  std::size_t at = 132;
  // The file meta group (0002,xxxx) is always explicit VR little endian; its transfer syntax
  // says how the rest is written.
  std::string syntax;
  while (at + 8 <= file.size() && w.u16(at) == 0x0002) {
    const std::uint16_t e = w.u16(at + 2);
    const char vr[2] = {char(file[at + 4]), char(file[at + 5])};
    std::uint32_t len;
    std::size_t value;
    if (Walker::longForm(vr)) {
      if (at + 12 > file.size()) return "";
      len = w.u32(at + 8);
      value = at + 12;
    } else {
      len = w.u16(at + 6);
      value = at + 8;
    }
    if (len == kUndefined) return "";
    if (len > file.size() - value) {
      w.fail(0x0002, e, len, file.size() - value);
      return w.problem;
    }
    if (e == 0x0010) syntax.assign(reinterpret_cast<const char*>(file.data() + value), len);
    at = value + len;
  }
  while (!syntax.empty() && (syntax.back() == '\0' || syntax.back() == ' ')) syntax.pop_back();
  if (syntax == "1.2.840.10008.1.2") w.explicitVr = false;                 // implicit VR little endian
  else if (syntax == "1.2.840.10008.1.2.2" || syntax == "1.2.840.10008.1.2.1.99") return "";  // big endian, deflated
  w.elements(at, file.size(), w.explicitVr, 0);
  return w.problem;
}

void checkDicomLengths(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string why = dicomLengthProblem({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  if (!why.empty()) throw InputError(file.string() + ": truncated or corrupt: " + why);
}

}  // namespace tvcast

// Seeds for fuzz_dicom, written here byte by byte (no image is committed): a 4x3 MR slice in
// explicit VR little endian, and the three slices that once stalled GDCM or ITK, made from it: a
// VR that is no VR ("bI"), a VR DICOM does not define ("KS"), and an orientation whose decimal
// string holds bytes no number has.
#include <fstream>
#include <string>

#include "fuzz_target.h"

namespace tvcast::fuzz {

namespace {

std::string le16(unsigned v) { return {char(v & 0xff), char((v >> 8) & 0xff)}; }
std::string le32(unsigned v) { return le16(v & 0xffff) + le16(v >> 16); }

// One explicit-VR little-endian element; values padded to an even length.
std::string element(unsigned group, unsigned elem, const std::string& vr, std::string value) {
  if (value.size() % 2) value += vr == "UI" ? '\0' : ' ';
  const bool longForm = vr == "OB" || vr == "OW" || vr == "SQ" || vr == "UN" || vr == "UT";
  std::string e = le16(group) + le16(elem) + vr;
  e += longForm ? std::string(2, '\0') + le32(unsigned(value.size())) : le16(unsigned(value.size()));
  return e + value;
}

struct Slice {
  std::string uidVr = "UI", photometricVr = "CS", orientation = "1\\0\\0\\0\\1\\0";
  std::string bytes() const {
    const std::string sop = "1.2.826.0.1.3680043.2.1125.9.1", mr = "1.2.840.10008.5.1.4.1.1.4";
    std::string meta = element(0x0002, 0x0001, "OB", std::string("\0\1", 2)) + element(0x0002, 0x0002, "UI", mr) +
                       element(0x0002, 0x0003, "UI", sop) + element(0x0002, 0x0010, "UI", "1.2.840.10008.1.2.1");
    std::string pixels;
    for (unsigned i = 0; i < 12; ++i) pixels += le16(i * 100);
    const std::string data =
        element(0x0008, 0x0016, "UI", mr) + element(0x0008, 0x0018, "UI", sop) + element(0x0008, 0x0060, "CS", "MR") +
        element(0x0020, 0x000D, uidVr, "1.2.826.0.1.3680043.2.1125.9.2") +
        element(0x0020, 0x000E, "UI", "1.2.826.0.1.3680043.2.1125.9.3") + element(0x0020, 0x0013, "IS", "1") +
        element(0x0020, 0x0032, "DS", "-10\\5\\3") + element(0x0020, 0x0037, "DS", orientation) +
        element(0x0028, 0x0002, "US", le16(1)) + element(0x0028, 0x0004, photometricVr, "MONOCHROME2") +
        element(0x0028, 0x0010, "US", le16(4)) + element(0x0028, 0x0011, "US", le16(3)) +
        element(0x0028, 0x0030, "DS", "0.9\\1.1") + element(0x0028, 0x0100, "US", le16(16)) +
        element(0x0028, 0x0101, "US", le16(12)) + element(0x0028, 0x0102, "US", le16(11)) +
        element(0x0028, 0x0103, "US", le16(0)) + element(0x7FE0, 0x0010, "OW", pixels);
    return std::string(128, '\0') + "DICM" + element(0x0002, 0x0000, "UL", le32(unsigned(meta.size()))) + meta + data;
  }
};

}  // namespace

void writeSeeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  auto put = [&](const char* name, const Slice& s) { std::ofstream(dir / name, std::ios::binary) << s.bytes(); };
  put("mr_slice.dcm", Slice{});
  Slice badVr, unknownVr, badDecimal;
  badVr.uidVr = "bI";
  unknownVr.photometricVr = "KS";
  badDecimal.orientation = "1.0\\0.0\\0.0\\0.0\xab\xce\xd1\xcf\xa3\xcf\xd1\xcf";
  put("bad_vr.dcm", badVr);
  put("unknown_vr.dcm", unknownVr);
  put("bad_decimal_string.dcm", badDecimal);
}

}  // namespace tvcast::fuzz

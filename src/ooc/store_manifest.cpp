#include "ooc/store_manifest.h"

#include <cmath>
#include <cstdio>
#include <optional>

#include "trl/cell_grid.h"
#include "trl/trl_codec.h"

namespace tvcast {

using nlohmann::json;

std::string storeFileName(std::size_t modality, std::size_t span, const std::string& path, const std::string& suffix) {
  char b[40];
  std::snprintf(b, sizeof b, "m%zu/s%04zu/", modality, span);
  return b + path + suffix;
}

std::string sliceSuffix(int frame) {
  char b[16];
  std::snprintf(b, sizeof b, ".f%04d", frame);
  return b;
}

std::string storeFileIdentity(const std::string& name, const glm::ivec3& lo, const glm::ivec3& hi) {
  char b[160];
  std::snprintf(b, sizeof b, " cells %d %d %d .. %d %d %d", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
  return name + b;
}

namespace {

constexpr const char* kChecksumKey = "manifest_checksum";

std::string hex(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

std::uint64_t checksumOf(json j) {
  j.erase(kChecksumKey);
  const std::string text = j.dump();
  return fnv1a64({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

json boxJson(const std::optional<Box>& b) {
  if (!b) return nullptr;
  return json{{b->lo.x, b->lo.y, b->lo.z}, {b->hi.x, b->hi.y, b->hi.z}};
}

json fileJson(const StoredFile& f) {
  return {{"file", f.file}, {"bytes", f.bytes}, {"raw_bytes", f.rawBytes}, {"checksum", hex(f.checksum)}};
}

json layoutJson(const GridLayout& l) {
  json m = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(l.worldFromIndex[c][r]);
  return {{"dims", {l.dims.x, l.dims.y, l.dims.z}}, {"type", int(l.type)}, {"world_from_index", m}};
}

json blockJson(const BlockInfo& b) {
  json jb = {{"path", b.path}, {"lo", {b.lo.x, b.lo.y, b.lo.z}}, {"hi", {b.hi.x, b.hi.y, b.hi.z}},
             {"file", b.file}, {"bytes", b.bytes}, {"raw_bytes", b.rawBytes}, {"trl_bytes", b.trlBytes},
             {"checksum", hex(b.checksum)}, {"non_empty", boxJson(b.nonEmpty)}, {"changed_at_start", b.changedAtStart}};
  if (b.base) {
    jb["base"] = fileJson(*b.base);
    jb["slices"] = json::array();
    for (const auto& f : b.slices) jb["slices"].push_back(fileJson(f));
  }
  return jb;
}

// Reads a manifest's entries, each checked; errors name the manifest and the JSON path.
class Reader {
 public:
  explicit Reader(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void bad(const std::string& path, const std::string& what) const {
    throw BlockStoreError(where_ + ": " + path + ": " + what);
  }
  const json& at(const json& j, const std::string& path, const char* key) const {
    if (!j.is_object() || !j.contains(key)) bad(path + "/" + key, "missing");
    return j.at(key);
  }
  const json& array(const json& j, const std::string& path, const char* key, std::size_t size = SIZE_MAX) const {
    const json& a = at(j, path, key);
    if (!a.is_array()) bad(path + "/" + key, "expected an array");
    if (size != SIZE_MAX && a.size() != size) bad(path + "/" + key, "expected " + std::to_string(size) + " entries");
    return a;
  }
  double real(const json& v, const std::string& path, double lo, double hi) const {
    if (!v.is_number()) bad(path, "expected a number");
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi)) bad(path, "out of range");
    return d;
  }
  double real(const json& j, const std::string& path, const char* key, double lo = -1e300, double hi = 1e300) const {
    return real(at(j, path, key), path + "/" + key, lo, hi);
  }
  std::int64_t integer(const json& v, const std::string& path, std::int64_t lo, std::int64_t hi) const {
    if (!v.is_number_integer()) bad(path, "expected an integer");
    const std::int64_t i = v.get<std::int64_t>();
    if (i < lo || i > hi || (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(hi))) bad(path, "out of range");
    return i;
  }
  std::int64_t integer(const json& j, const std::string& path, const char* key, std::int64_t lo, std::int64_t hi) const {
    return integer(at(j, path, key), path + "/" + key, lo, hi);
  }
  std::string text(const json& j, const std::string& path, const char* key) const {
    const json& v = at(j, path, key);
    if (!v.is_string()) bad(path + "/" + key, "expected a string");
    return v.get<std::string>();
  }
  bool flag(const json& j, const std::string& path, const char* key) const {
    const json& v = at(j, path, key);
    if (!v.is_boolean()) bad(path + "/" + key, "expected true or false");
    return v.get<bool>();
  }
  std::uint64_t checksum(const json& j, const std::string& path) const {
    const std::string s = text(j, path, "checksum");
    if (s.size() != 16 || s.find_first_not_of("0123456789abcdef") != std::string::npos)
      bad(path + "/checksum", "expected 16 hexadecimal digits");
    return std::stoull(s, nullptr, 16);
  }
  std::optional<Box> box(const json& j, const std::string& path, const char* key) const {
    const json& v = at(j, path, key);
    if (v.is_null()) return std::nullopt;
    const std::string p = path + "/" + key;
    if (!v.is_array() || v.size() != 2 || !v[0].is_array() || !v[1].is_array() || v[0].size() != 3 || v[1].size() != 3)
      bad(p, "expected null or [[x, y, z], [x, y, z]]");
    Box b;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = real(v[0][std::size_t(a)], p, -1e9, 1e9);
      b.hi[a] = real(v[1][std::size_t(a)], p, b.lo[a], 1e9);
    }
    return b;
  }
  // A file entry whose name must be `name`.
  StoredFile file(const json& j, const std::string& path, const std::string& name) const {
    StoredFile f;
    f.file = text(j, path, "file");
    if (f.file != name) bad(path + "/file", "'" + f.file + "' is not this entry's file '" + name + "'");
    f.bytes = std::uint64_t(integer(j, path, "bytes", 16, std::int64_t(1) << 48));
    f.rawBytes = std::uint64_t(integer(j, path, "raw_bytes", 0, std::int64_t(1) << 48));
    f.checksum = checksum(j, path);
    return f;
  }

  GridLayout layout(const json& j, const std::string& path) const {
    GridLayout l;
    const json& d = array(j, path, "dims", 3);
    l.dims = {int(integer(d[0], path + "/dims/0", 1, 1 << 20)), int(integer(d[1], path + "/dims/1", 1, 1 << 20)),
              int(integer(d[2], path + "/dims/2", 1, 1 << 20))};
    l.type = VoxelType(integer(j, path, "type", 0, 2));
    const json& w = array(j, path, "world_from_index", 16);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        l.worldFromIndex[c][r] = real(w[std::size_t(r * 4 + c)], path + "/world_from_index/" + std::to_string(r * 4 + c), -1e12, 1e12);
    return l;
  }

  BlockInfo block(const json& jb, const std::string& p, std::size_t mi, std::size_t si, const Dims& dims, int frames) const {
    BlockInfo b;
    b.path = text(jb, p, "path");
    if (b.path.empty() || b.path.size() > 64 || b.path[0] != 'r' || b.path.find_first_not_of("01234567", 1) != std::string::npos)
      bad(p + "/path", "'" + b.path + "' is not an octree path (r, then digits 0-7)");
    const Dims cells = CellGrid::cellDims(dims);
    const int n[3] = {cells.x, cells.y, cells.z};
    const json& lo = array(jb, p, "lo", 3);
    const json& hi = array(jb, p, "hi", 3);
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = int(integer(lo[std::size_t(a)], p + "/lo/" + std::to_string(a), 0, n[a] - 1));
      b.hi[a] = int(integer(hi[std::size_t(a)], p + "/hi/" + std::to_string(a), b.lo[a] + 1, n[a]));
    }
    const std::string stem = storeFileName(mi, si, b.path, "");
    static_cast<StoredFile&>(b) = file(jb, p, stem + ".blk");
    b.trlBytes = std::uint64_t(integer(jb, p, "trl_bytes", 0, std::int64_t(1) << 48));
    b.nonEmpty = box(jb, p, "non_empty");
    b.changedAtStart = flag(jb, p, "changed_at_start");
    if (jb.contains("base")) {
      b.base = file(at(jb, p, "base"), p + "/base", stem + ".base");
      const json& slices = array(jb, p, "slices", std::size_t(frames));
      for (std::size_t t = 0; t < slices.size(); ++t)
        b.slices.push_back(file(slices[t], p + "/slices/" + std::to_string(t), stem + sliceSuffix(int(t))));
    }
    return b;
  }

  // partialSpans: a part of a shared build, with spans of that many frames (0: one span) that
  // need not cover the frames; a span's files are named by its index among all the spans.
  StoredModality modality(const json& jm, const std::string& p, std::size_t mi,
                          std::optional<int> partialSpans = std::nullopt) const {
    StoredModality m;
    m.name = text(jm, p, "name");
    m.layout = layout(at(jm, p, "layout"), p + "/layout");
    m.frames = int(integer(jm, p, "frames", 1, 65535));
    const json& vr = array(jm, p, "value_range", 2);
    m.valueRange = {real(vr[0], p + "/value_range/0", -1e300, 1e300), real(vr[1], p + "/value_range/1", -1e300, 1e300)};
    m.grain = int(integer(jm, p, "grain", 1, 1 << 20));
    m.region = flag(jm, p, "region");
    m.halo = int(integer(jm, p, "halo", 0, m.frames > 1 ? 1 : 0));
    m.activityThreshold = real(jm, p, "activity_threshold");
    const json& sel = array(jm, p, "activity_selection");
    for (std::size_t r = 0; r < sel.size(); ++r) {
      const std::string rp = p + "/activity_selection/" + std::to_string(r);
      if (!sel[r].is_array() || sel[r].size() != 2) bad(rp, "expected [lo, hi]");
      m.activitySelection.push_back({real(sel[r][0], rp, -1e300, 1e300), real(sel[r][1], rp, -1e300, 1e300)});
    }
    const json& spans = array(jm, p, "spans");
    int next = 0;  // the spans cover frames 0 .. frames-1 in order
    for (std::size_t s = 0; s < spans.size(); ++s) {
      const std::string sp = p + "/spans/" + std::to_string(s);
      SpanInfo si;
      std::size_t index = s;
      if (partialSpans) {
        const int length = *partialSpans > 0 ? std::min(*partialSpans, m.frames) : m.frames;
        si.first = int(integer(spans[s], sp, "first", next, m.frames - 1));
        if (si.first % length != 0) bad(sp + "/first", "not the first frame of a span of " + std::to_string(length));
        const int frames = std::min(length, m.frames - si.first);
        si.frames = int(integer(spans[s], sp, "frames", frames, frames));
        index = std::size_t(si.first / length);
      } else {
        si.first = int(integer(spans[s], sp, "first", next, next));
        si.frames = int(integer(spans[s], sp, "frames", 1, m.frames - si.first));
      }
      next = si.first + si.frames;
      si.nonEmpty = box(spans[s], sp, "non_empty");
      const json& blocks = array(spans[s], sp, "blocks");
      if (blocks.empty()) bad(sp + "/blocks", "a span has at least one block");
      for (std::size_t b = 0; b < blocks.size(); ++b)
        si.blocks.push_back(block(blocks[b], sp + "/blocks/" + std::to_string(b), mi, index, m.layout.dims, si.frames));
      m.spans.push_back(std::move(si));
    }
    if (!partialSpans && next != m.frames) bad(p + "/spans", "the spans do not cover the modality's " + std::to_string(m.frames) + " frames");
    return m;
  }

 private:
  std::string where_;
};

}  // namespace

json manifestJson(const StoreManifest& s) {
  json j;
  j["format"] = StoreManifest::kFormat;
  j["encoder_version"] = s.encoderVersion;
  j["tvcast_version"] = s.tvcastVersion;
  j["fingerprint"] = s.fingerprint;
  j["span_frames"] = s.options.spanFrames;
  j["block_bytes"] = s.options.blockBytes;
  j["build_bytes"] = s.options.buildBytes;
  j["build_seconds"] = s.buildSeconds;
  j["modalities"] = partJson(s.modalities);
  j[kChecksumKey] = hex(checksumOf(j));
  return j;
}

json partJson(const std::vector<StoredModality>& part) {
  json mods = json::array();
  for (const auto& m : part) {
    json jm = {{"name", m.name}, {"layout", layoutJson(m.layout)}, {"frames", m.frames},
               {"value_range", {m.valueRange.lo, m.valueRange.hi}}, {"grain", m.grain}, {"region", m.region},
               {"halo", m.halo}, {"activity_threshold", m.activityThreshold}};
    jm["activity_selection"] = json::array();
    for (const auto& r : m.activitySelection) jm["activity_selection"].push_back({r.lo, r.hi});
    jm["spans"] = json::array();
    for (const auto& sp : m.spans) {
      json js = {{"first", sp.first}, {"frames", sp.frames}, {"non_empty", boxJson(sp.nonEmpty)}};
      js["blocks"] = json::array();
      for (const auto& b : sp.blocks) js["blocks"].push_back(blockJson(b));
      jm["spans"].push_back(js);
    }
    mods.push_back(jm);
  }
  return mods;
}

std::vector<StoredModality> parsePart(const json& j, const std::string& where, int spanFrames) {
  const Reader r(where);
  if (!j.is_array() || j.empty() || j.size() > 4) r.bad("", "a part of a store has 1 to 4 modalities");
  std::vector<StoredModality> out;
  for (std::size_t m = 0; m < j.size(); ++m) {
    std::string path(1, '/');  // appended, not "/" + ...: g++ 12 warns falsely on that (-Wrestrict)
    path += std::to_string(m);
    out.push_back(r.modality(j[m], path, m, spanFrames));
  }
  return out;
}

bool isStoreManifest(const json& j) { return j.is_object() && j.value("format", "") == StoreManifest::kFormat; }

std::string manifestChecksumProblem(const json& j) {
  if (!j.contains(kChecksumKey) || !j[kChecksumKey].is_string()) return std::string("/") + kChecksumKey + ": missing";
  if (j[kChecksumKey].get<std::string>() != hex(checksumOf(j)))
    return std::string("/") + kChecksumKey + ": does not match the manifest (edited or damaged)";
  return "";
}

StoreManifest parseManifest(const json& j, const std::string& where) {
  const Reader r(where);
  StoreManifest s;
  s.encoderVersion = int(r.integer(j, "", "encoder_version", 0, 1 << 30));
  s.tvcastVersion = r.text(j, "", "tvcast_version");
  s.fingerprint = r.text(j, "", "fingerprint");
  s.options.spanFrames = int(r.integer(j, "", "span_frames", 0, 65535));
  s.options.blockBytes = std::size_t(r.integer(j, "", "block_bytes", 1, std::int64_t(1) << 48));
  s.options.buildBytes = std::size_t(r.integer(j, "", "build_bytes", 1, std::int64_t(1) << 48));
  s.buildSeconds = r.real(j, "", "build_seconds", 0.0, 1e9);
  const json& mods = r.array(j, "", "modalities");
  if (mods.empty() || mods.size() > 4) r.bad("/modalities", "a store has 1 to 4 modalities");
  for (std::size_t m = 0; m < mods.size(); ++m) s.modalities.push_back(r.modality(mods[m], "/modalities/" + std::to_string(m), m));
  return s;
}

}  // namespace tvcast

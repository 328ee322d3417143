#include "trl/trl_codec.h"

#include <bit>
#include <cstring>
#include <string>

#include "core/byte_io.h"

namespace tvcast {

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes, std::uint64_t h) {
  for (const std::uint8_t b : bytes) {
    h ^= b;
    h *= 0x100000001b3ull;
  }
  return h;
}

namespace {

struct Writer : ByteWriter {
  void frames(const FrameArray& a, bool wide) {
    pod(std::uint64_t(a.size()));
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (wide) pod(std::uint16_t(a[i]));
      else pod(std::uint8_t(a[i]));
    }
  }
  void box(const std::optional<Box>& b) {
    pod(std::uint8_t(b ? 1 : 0));
    if (b) pod(*b);
  }
};

struct Reader : ByteReader {
  void frames(FrameArray& a, bool wide, std::size_t limit) {
    const std::uint64_t n = pod<std::uint64_t>();
    if (n > limit) throw std::runtime_error(what + " has an array longer than its grid allows");
    need(std::size_t(n) * (wide ? 2 : 1));  // the bytes are there before anything is allocated
    a.assign(std::size_t(n), wide);
    for (std::size_t i = 0; i < n; ++i) a.set(i, wide ? pod<std::uint16_t>() : pod<std::uint8_t>());
  }
  std::optional<Box> box() {
    if (!pod<std::uint8_t>()) return std::nullopt;
    return pod<Box>();
  }
};

constexpr std::uint32_t kMagic = 0x4c525456;  // "VTRL"

// Each changing voxel's cursor at its first code, walking the lists word by word; an image whose
// counts, ranks or lists do not fit together is refused (a list must end inside its word's codes).
template <class T>
void placeCursors(TrlData<T>& d, int frames, std::size_t changingVoxels) {
  if (countSetBits(d.changing) != changingVoxels)
    throw std::runtime_error("the TRL image's cursors do not match its changing voxels");
  d.cursor.resize(changingVoxels);
  std::size_t r = 0;
  for (std::size_t w = 0; w < d.changing.size(); ++w) {
    if (d.rankBase[w] != r || d.codeBase[w] > d.codeBase[w + 1])
      throw std::runtime_error("the TRL image's word ranks or code starts do not fit together");
    std::size_t code = d.codeBase[w];
    for (std::uint64_t bits = d.changing[w]; bits; bits &= bits - 1) {
      d.cursor[r++] = std::uint32_t(code);
      // A seek writes a changing voxel's value from its cursor (docs/trl.md): at frame 0 it must
      // be its first code's (the bytes compared, so that a NaN equals itself).
      const std::size_t v = w * 64 + std::size_t(std::countr_zero(bits));
      if (v >= d.current.size() || code >= d.codeValue.size() ||
          std::memcmp(&d.current[v], &d.codeValue[code], sizeof(T)) != 0)
        throw std::runtime_error("the TRL image's value of changing voxel " + std::to_string(v) +
                                 " is not its first code's");
      while (code < d.codeBase[w + 1] && d.codeNext[code] != frames) ++code;
      if (code == d.codeBase[w + 1]) throw std::runtime_error("the TRL image has a code list that does not end");
      ++code;
    }
    if (code != d.codeBase[w + 1]) throw std::runtime_error("the TRL image's code lists do not fill their words");
  }
}

}  // namespace

std::vector<std::uint8_t> TrlCodec::serialize(const Trl& trl) {
  if (trl.frame_ != 0) throw std::logic_error("TrlCodec::serialize: the cursors are not at frame 0");
  Writer w;
  w.pod(kMagic);
  w.pod(trl.layout_.dims);
  w.pod(std::int32_t(trl.layout_.type));
  w.pod(trl.layout_.worldFromIndex);
  w.pod(std::int32_t(trl.frames_));
  w.pod(trl.stats_);
  w.box(trl.nonEmpty_);
  w.box(trl.selected_);
  const bool wide = trl.frames_ > 255;
  std::visit(
      [&](const auto& d) {
        w.array(d.current);
        w.array(d.changing);
        w.array(d.rankBase);
        w.array(d.codeBase);
        FrameArray cursors;  // each changing voxel's code within its list: 0 at frame 0
        cursors.assign(d.cursor.size(), wide);
        w.frames(cursors, wide);
        w.array(d.codeValue);
        w.frames(d.codeNext, wide);
      },
      trl.data_);
  return std::move(w.out);
}

Trl TrlCodec::deserialize(std::span<const std::uint8_t> bytes) {
  Reader r{{bytes, "the TRL image"}};
  if (r.pod<std::uint32_t>() != kMagic) throw std::runtime_error("not a TRL image");
  Trl trl;
  trl.layout_.dims = r.pod<Dims>();
  const std::int32_t type = r.pod<std::int32_t>();
  if (type < 0 || type > int(VoxelType::Float32)) throw std::runtime_error("the TRL image has an unknown voxel type");
  trl.layout_.type = VoxelType(type);
  trl.layout_.worldFromIndex = r.pod<glm::dmat4>();
  trl.frames_ = r.pod<std::int32_t>();
  const Dims d = trl.layout_.dims;
  if (d.x < 1 || d.y < 1 || d.z < 1 || d.count() >= std::size_t(UINT32_MAX) || trl.frames_ < 1 ||
      trl.frames_ > Trl::kMaxFrames)
    throw std::runtime_error("the TRL image has an impossible grid or frame count");
  trl.stats_ = r.pod<TrlStats>();
  trl.nonEmpty_ = r.box();
  trl.selected_ = r.box();
  const std::size_t nv = d.count(), words = (nv + 63) / 64, maxCodes = nv * std::size_t(trl.frames_);
  const bool wide = trl.frames_ > 255;
  auto fill = [&](auto& data) {
    r.array(data.current, nv);
    r.array(data.changing, words);
    r.array(data.rankBase, words);
    r.array(data.codeBase, words + 1);
    FrameArray cursors;
    r.frames(cursors, wide, nv);
    r.array(data.codeValue, maxCodes);
    r.frames(data.codeNext, wide, maxCodes);
    if (data.current.size() != nv || data.changing.size() != words || data.codeBase.size() != words + 1 ||
        data.codeValue.size() != data.codeNext.size() || data.codeBase.back() != data.codeValue.size())
      throw std::runtime_error("the TRL image's arrays do not fit together");
    for (std::size_t i = 0; i < cursors.size(); ++i)
      if (cursors[i] != 0) throw std::runtime_error("the TRL image's cursors are not at frame 0");
    placeCursors(data, trl.frames_, cursors.size());
  };
  switch (trl.layout_.type) {
    case VoxelType::UInt8: fill(trl.data_.emplace<0>()); break;
    case VoxelType::UInt16: fill(trl.data_.emplace<1>()); break;
    case VoxelType::Float32: fill(trl.data_.emplace<2>()); break;
  }
  if (r.at != bytes.size()) throw std::runtime_error("the TRL image has trailing bytes");
  return trl;
}

}  // namespace tvcast

#include "trl.h"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace tvcast {

namespace {

template <class T>
bool changingBit(const TrlData<T>& d, std::size_t v) {
  return (d.changing[v >> 6] >> (v & 63)) & 1u;
}

// Calls fn(voxel, rank, firstCode) for every changing voxel in rank order; O(codes).
template <class T, class F>
void forEachChanging(const TrlData<T>& d, int frames, F fn) {
  std::size_t r = 0;
  for (std::size_t w = 0; w < d.changing.size(); ++w) {
    std::uint64_t bits = d.changing[w];
    std::size_t code = d.codeBase[w];
    while (bits) {
      const int b = std::countr_zero(bits);
      fn(w * 64 + std::size_t(b), r++, code);
      while (d.codeNext[code] != frames) ++code;  // to the voxel's last code
      ++code;
      bits &= bits - 1;
    }
  }
}

template <class T>
std::size_t firstCodeOf(const TrlData<T>& d, int frames, std::size_t v) {
  const std::size_t w = v >> 6;
  std::size_t code = d.codeBase[w];
  std::uint64_t below = (v & 63) ? d.changing[w] & ((std::uint64_t(1) << (v & 63)) - 1) : 0;
  for (int n = std::popcount(below); n > 0; --n) {
    while (d.codeNext[code] != frames) ++code;
    ++code;
  }
  return code;
}

template <class T>
std::size_t rankOf(const TrlData<T>& d, std::size_t v) {
  const std::uint64_t below = (v & 63) ? d.changing[v >> 6] & ((std::uint64_t(1) << (v & 63)) - 1) : 0;
  return d.rankBase[v >> 6] + std::size_t(std::popcount(below));
}

template <class T>
struct Event {
  std::uint32_t voxel;
  std::uint16_t frame;
  T value;
};

struct BoxAccumulator {
  glm::ivec3 lo{INT_MAX}, hi{INT_MIN};
  void add(int i, int j, int k) {
    lo = glm::min(lo, glm::ivec3(i, j, k));
    hi = glm::max(hi, glm::ivec3(i, j, k));
  }
  std::optional<Box> box() const {
    if (lo.x > hi.x) return std::nullopt;
    return Box{glm::dvec3(lo), glm::dvec3(hi)};
  }
};

template <class T>
TrlData<T> buildTyped(const Sequence& seq, const TransferFunction& tf, double tolerance, const std::uint8_t* inside,
                      TrlStats& stats, std::optional<Box>& nonEmpty, std::optional<Box>& selected) {
  const Dims dims = seq.dims();
  const std::size_t nv = dims.count();
  const int nf = seq.frameCount();
  const double thr = tf.emptyThreshold;
  TrlData<T> d;
  std::vector<T> coded;  // decoded value at the frame being read
  // Events by frame, each frame's list allocated once at its exact size.
  std::vector<std::vector<Event<T>>> eventsByFrame(static_cast<std::size_t>(nf));
  std::vector<Event<T>> scratch;
  BoxAccumulator nonEmptyBox, selectedBox;
  double maxErr = 0.0, sumSq = 0.0;
  // Voxel classes of the decoded values: bit 0 non-empty, bit 1 selected (a table for integers).
  std::vector<std::uint8_t> table;
  if constexpr (std::is_integral_v<T>) {
    table.resize(std::size_t(std::numeric_limits<T>::max()) + 1);
    for (std::size_t x = 0; x < table.size(); ++x)
      table[x] = double(x) < thr ? 0 : (tf.selected(double(x)) ? 3 : 1);
  }
  auto classOf = [&](T x) -> std::uint8_t {
    if constexpr (std::is_integral_v<T>) return table[std::size_t(x)];
    else return double(x) < thr ? 0 : (tf.selected(double(x)) ? 3 : 1);
  };
  std::vector<std::uint8_t> ever(nv, 0);  // classes a voxel's decoded value had at some frame
  std::int64_t selectedNow = 0;  // decoded voxels selected at the frame being read
  for (int t = 0; t < nf; ++t) {
    const Volume frame = seq.frame(t);
    const T* x = frame.data<T>();
    if (t == 0) {
      d.current.assign(x, x + nv);
      coded = d.current;
      for (std::size_t v = 0; v < nv; ++v) {
        const std::uint8_t cls = inside && !inside[v] ? 0 : classOf(x[v]);
        ever[v] = cls;
        selectedNow += cls >> 1;
      }
    } else {
      scratch.clear();
      for (std::size_t v = 0; v < nv; ++v) {
        const T c = coded[v];
        if (x[v] == c) continue;
        if (inside && !inside[v]) continue;  // outside the region: empty, its changes are not coded
        const double xv = double(x[v]), cv = double(c);
        const bool bothEmpty = xv < thr && cv < thr;
        const bool small = std::abs(xv - cv) <= tolerance && (xv < thr) == (cv < thr);
        if (bothEmpty || small) {  // not coded: the decoded value stays
          const double err = std::abs(xv - cv);
          maxErr = std::max(maxErr, err);
          sumSq += err * err;
          continue;
        }
        scratch.push_back({std::uint32_t(v), std::uint16_t(t), x[v]});
        const std::uint8_t cls = classOf(x[v]);
        ever[v] |= cls;
        selectedNow += std::int64_t(cls >> 1) - std::int64_t(classOf(c) >> 1);
        coded[v] = x[v];
      }
      eventsByFrame[std::size_t(t)].assign(scratch.begin(), scratch.end());
    }
    stats.selectedValues += std::size_t(selectedNow);
  }
  std::size_t voxel = 0;
  for (int k = 0; k < dims.z; ++k)
    for (int j = 0; j < dims.y; ++j)
      for (int i = 0; i < dims.x; ++i, ++voxel) {
        if (ever[voxel] & 1) nonEmptyBox.add(i, j, k);
        if (ever[voxel] & 2) selectedBox.add(i, j, k);
      }
  nonEmpty = nonEmptyBox.box();
  selected = selectedBox.box();
  stats.voxels = nv;
  stats.maxDecodeError = maxErr;
  stats.rmsDecodeError = std::sqrt(sumSq / (double(nv) * nf));

  // Group the events by voxel (stable: each voxel's events stay in frame order).
  std::vector<std::uint16_t> count(nv, 0);
  for (const auto& frameEvents : eventsByFrame)
    for (const auto& e : frameEvents) ++count[e.voxel];
  const std::size_t words = (nv + 63) / 64;
  d.changing.assign(words, 0);
  d.rankBase.assign(words, 0);
  d.codeBase.assign(words + 1, 0);
  std::size_t changingVoxels = 0, codes = 0;
  for (std::size_t w = 0; w < words; ++w) {
    d.rankBase[w] = std::uint32_t(changingVoxels);
    d.codeBase[w] = std::uint32_t(codes);
    for (std::size_t v = w * 64; v < std::min(nv, w * 64 + 64); ++v)
      if (count[v]) {
        d.changing[w] |= std::uint64_t(1) << (v & 63);
        ++changingVoxels;
        codes += std::size_t(count[v]) + 1;
      }
  }
  d.codeBase[words] = std::uint32_t(codes);
  const bool wide = nf > 255;
  d.cursor.assign(changingVoxels, wide);
  d.codeValue.resize(codes);
  d.codeNext.assign(codes, wide);
  // Each voxel: its frame-0 code, then one code per event; the last code never ends.
  std::vector<std::uint32_t> fill(changingVoxels);
  std::size_t code = 0, r = 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (count[v]) {
      fill[r++] = std::uint32_t(code);
      d.codeValue[code] = d.current[v];
      code += std::size_t(count[v]) + 1;
      d.codeNext.set(code - 1, nf);
    }
  for (const auto& frameEvents : eventsByFrame)
    for (const auto& e : frameEvents) {
      std::uint32_t& f = fill[rankOf(d, e.voxel)];
      d.codeNext.set(f, e.frame);
      d.codeValue[++f] = e.value;
    }
  stats.changingVoxels = changingVoxels;
  stats.codes = (nv - changingVoxels) + codes;
  return d;
}

}  // namespace

Trl Trl::build(const Sequence& seq, const TransferFunction& tf, double tolerance,
               const std::vector<std::uint8_t>* inside) {
  if (inside && inside->size() != seq.dims().count())
    throw std::invalid_argument("sequence '" + seq.name() + "': the region mask does not match the grid");
  if (seq.frameCount() > kMaxFrames)
    throw std::invalid_argument("sequence '" + seq.name() + "': " + std::to_string(seq.frameCount()) +
                                " frames exceed the TRL's limit of " + std::to_string(kMaxFrames));
  if (seq.dims().count() >= std::size_t(UINT32_MAX))
    throw std::invalid_argument("sequence '" + seq.name() + "': too many voxels for the TRL");
  Trl trl;
  trl.layout_ = seq.layout();
  trl.frames_ = seq.frameCount();
  const std::uint8_t* in = inside ? inside->data() : nullptr;
  switch (seq.type()) {
    case VoxelType::UInt8:
      trl.data_ = buildTyped<std::uint8_t>(seq, tf, tolerance, in, trl.stats_, trl.nonEmpty_, trl.selected_);
      break;
    case VoxelType::UInt16:
      trl.data_ = buildTyped<std::uint16_t>(seq, tf, tolerance, in, trl.stats_, trl.nonEmpty_, trl.selected_);
      break;
    case VoxelType::Float32:
      trl.data_ = buildTyped<float>(seq, tf, tolerance, in, trl.stats_, trl.nonEmpty_, trl.selected_);
      break;
  }
  return trl;  // the cursors sit at frame 0
}

std::size_t Trl::firstCode(std::size_t v) const {
  return std::visit([&](const auto& d) { return firstCodeOf(d, frames_, v); }, data_);
}

double Trl::valueAtCursor(std::size_t v) const {
  return std::visit([v](const auto& d) { return double(d.current[v]); }, data_);
}

int Trl::nextChange(std::size_t v) const {
  return std::visit(
      [&](const auto& d) {
        if (!changingBit(d, v)) return frames_;
        return int(d.codeNext[firstCodeOf(d, frames_, v) + d.cursor[rankOf(d, v)]]);
      },
      data_);
}

double Trl::valueAt(std::size_t v, int frame) const {
  return std::visit(
      [&](const auto& d) {
        if (!changingBit(d, v)) return double(d.current[v]);
        std::size_t i = firstCodeOf(d, frames_, v);
        while (d.codeNext[i] <= frame) ++i;
        return double(d.codeValue[i]);
      },
      data_);
}

void Trl::seek(int t, std::vector<std::uint32_t>* changed) {
  if (t < 0 || t >= frames_) throw std::out_of_range("TRL seek to frame " + std::to_string(t));
  std::visit(
      [&](auto& d) {
        if (t < frame_) {
          forEachChanging(d, frames_, [&](std::size_t v, std::size_t r, std::size_t first) {
            d.cursor.set(r, 0);
            d.current[v] = d.codeValue[first];
          });
          frame_ = 0;
        }
        while (frame_ < t) {
          const int next = frame_ + 1;
          forEachChanging(d, frames_, [&](std::size_t v, std::size_t r, std::size_t first) {
            const std::size_t i = first + d.cursor[r];
            if (d.codeNext[i] == next) {
              d.cursor.set(r, d.cursor[r] + 1);
              d.current[v] = d.codeValue[i + 1];
              if (changed) changed->push_back(std::uint32_t(v));
            }
          });
          frame_ = next;
        }
      },
      data_);
}

Volume Trl::decode(int t) const {
  if (t < 0 || t >= frames_) throw std::out_of_range("TRL decode of frame " + std::to_string(t));
  Volume out(layout_.dims, layout_.type, layout_.worldFromIndex);
  std::visit(
      [&](const auto& d) {
        using T = typename std::decay_t<decltype(d.current)>::value_type;
        T* o = out.data<T>();
        std::copy(d.current.begin(), d.current.end(), o);
        forEachChanging(d, frames_, [&](std::size_t v, std::size_t, std::size_t i) {
          while (d.codeNext[i] <= t) ++i;
          o[v] = d.codeValue[i];
        });
      },
      data_);
  return out;
}

Sequence Trl::decodedSequence(std::shared_ptr<const Trl> trl, const std::string& name) {
  const GridLayout layout = trl->layout_;
  const int frames = trl->frames_;
  return Sequence(name, layout, uniformTiming(frames), [trl](int t) { return trl->decode(t); });
}

const void* Trl::currentData() const {
  return std::visit([](const auto& d) -> const void* { return d.current.data(); }, data_);
}

std::size_t Trl::bytes() const {
  return std::visit(
      [](const auto& d) {
        auto b = [](const auto& v) { return v.size() * sizeof(v[0]); };
        return b(d.current) + b(d.changing) + b(d.rankBase) + b(d.codeBase) + d.cursor.bytes() + b(d.codeValue) +
               d.codeNext.bytes();
      },
      data_);
}

std::size_t Trl::paperBytes() const {
  const std::size_t nb = bytesPerVoxel(layout_.type);
  return (stats_.voxels + stats_.codes) * (nb + 1);
}

double Trl::rSel() const { return double(stats_.selectedValues) / (double(stats_.voxels) * frames_); }
double Trl::rCoh() const { return double(stats_.codes) / (double(stats_.voxels) * frames_); }
double Trl::rOcc() const {
  return double(bytes()) / (double(stats_.voxels) * frames_ * double(bytesPerVoxel(layout_.type)));
}
double Trl::rOccPaper() const {
  return double(paperBytes()) / (double(stats_.voxels) * frames_ * double(bytesPerVoxel(layout_.type)));
}

}  // namespace tvcast

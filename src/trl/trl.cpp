#include "trl/trl.h"

#include "core/parallel.h"
#include "trl/row_box.h"
#include "trl/trl_encoder.h"

#include <algorithm>
#include <bit>
#include <climits>
#include <cstdint>
#include <cmath>
#include <limits>
#include <type_traits>
#include <stdexcept>

namespace tvcast {

namespace {

template <class T>
bool changingBit(const TrlData<T>& d, std::size_t v) {
  return (d.changing[v >> 6] >> (v & 63)) & 1u;
}

// Calls fn(voxel, rank, firstCode) for every changing voxel of 64-voxel word w, in voxel order;
// O(codes of the word).
template <class T, class F>
void forEachChangingInWord(const TrlData<T>& d, int frames, std::size_t w, F&& fn) {
  std::uint64_t bits = d.changing[w];
  std::size_t code = d.codeBase[w], r = d.rankBase[w];
  while (bits) {
    fn(w * 64 + std::size_t(std::countr_zero(bits)), r++, code);
    while (d.codeNext[code] != frames) ++code;  // to the voxel's last code
    ++code;
    bits &= bits - 1;
  }
}

// The same for every changing voxel, in rank order; O(codes).
template <class T, class F>
void forEachChanging(const TrlData<T>& d, int frames, F fn) {
  for (std::size_t w = 0; w < d.changing.size(); ++w) forEachChangingInWord(d, frames, w, fn);
}

template <class T>
std::size_t firstCodeOf(const TrlData<T>& d, int frames, std::size_t v) {
  const std::size_t w = v >> 6;
  std::size_t code = d.codeBase[w];
  for (std::size_t n = setBitsBelowInWord(d.changing[w], v); n > 0; --n) {
    while (d.codeNext[code] != frames) ++code;
    ++code;
  }
  return code;
}

template <class T>
std::size_t rankOf(const TrlData<T>& d, std::size_t v) {
  return d.rank(v);
}

}  // namespace

Trl Trl::build(const Sequence& seq, const TransferFunction& tf, double tolerance,
               const std::vector<std::uint8_t>* inside, int spanFrames, int threads) {
  if (inside && inside->size() != seq.dims().count())
    throw std::invalid_argument("sequence '" + seq.name() + "': the region mask does not match the grid");
  TrlEncoder encoder(seq.name(), seq.layout(), seq.frameCount(), tf, tolerance, inside ? inside->data() : nullptr,
                     spanFrames, threads, /*wholeGrid=*/true);
  for (int t = 0; t < seq.frameCount(); ++t) encoder.add(*seq.sharedFrame(t));
  Trl trl = encoder.finish();  // the cursors sit at frame 0
  trl.threads_ = threads;
  return trl;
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
        return int(d.codeNext[d.cursor[rankOf(d, v)]]);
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

namespace {

// seekWalk's onChange when no one hears of the changes.
struct NoVoxel {
  void operator()(std::size_t, std::size_t, std::uint64_t) const {}
};

// One frame's step over the words [w0, w1): in each word due at `next` (its wordNext), the voxels
// changing at `next` move their cursors on to their next code and take its value, and then
// onChange(chunk, w, bits) hears of them (bit i: voxel 64 w + i); the word's wordNext becomes its
// first change after `next`. About half of a due word's voxels change, and a branch on it mispredicts: every
// voxel of the word moves its cursor by 0 or 1 and is written the value at it (a voxel that stays
// is written the value it holds), and the changes are told from their bits afterwards. Through
// local pointers: a store to a voxel's value (of one byte) may alias any array's bookkeeping,
// which the compiler would otherwise load again at every voxel.
// The cursors and values stepped are the TRL's (seek) or a reader's (readStepping).
template <class T, class Next, class OnChange>
void stepWords(const TrlData<T>& d, std::uint32_t* cursor, T* current, const Next* codeNext, std::uint16_t* wordNext,
               std::size_t chunk, std::size_t w0, std::size_t w1, int next, int frames, const OnChange& onChange) {
  const std::uint64_t* changing = d.changing.data();
  const std::uint32_t* rankBase = d.rankBase.data();
  const T* codeValue = d.codeValue.data();
  for (std::size_t w = w0; w < w1; ++w) {
    if (wordNext[w] != next) continue;
    int soonest = frames;
    std::uint32_t* c = cursor + rankBase[w];
    std::uint64_t changed = 0;
    for (std::uint64_t bits = changing[w]; bits; bits &= bits - 1, ++c) {
      const int bit = std::countr_zero(bits);
      std::uint32_t i = *c;
      const std::uint32_t moves = codeNext[i] == next ? 1u : 0u;
      i += moves;
      current[w * 64 + std::size_t(bit)] = codeValue[i];
      changed |= std::uint64_t(moves) << bit;
      *c = i;
      soonest = std::min<int>(soonest, codeNext[i]);
    }
    wordNext[w] = std::uint16_t(soonest);
    if constexpr (!std::is_same_v<OnChange, NoVoxel>)
      if (changed) onChange(chunk, w, changed);
  }
}


}  // namespace

std::size_t Trl::seekChunks() const {
  const std::size_t words = std::visit([](const auto& d) { return d.changing.size(); }, data_);
  return (words + kSeekWordsPerChunk - 1) / kSeekWordsPerChunk;
}

template <class Fn>
void Trl::forEachWordChunk(const Fn& fn) const {
  const std::size_t words = std::visit([](const auto& d) { return d.changing.size(); }, data_);
  forEachIndex(int(seekChunks()), threads_, [&](int c) {
    const std::size_t w0 = std::size_t(c) * kSeekWordsPerChunk;
    fn(std::size_t(c), w0, std::min(words, w0 + kSeekWordsPerChunk));
  });
}

template <class OnChange, class AfterStep>
void Trl::seekWalk(int t, const OnChange& onChange, const AfterStep& afterStep) {
  if (t < 0 || t >= frames_) throw std::out_of_range("TRL seek to frame " + std::to_string(t));
  std::visit(
      [&](auto& d) {
        if (t < frame_) {  // back to frame 0, and each word's first change after it
          wordNext_.resize(d.changing.size());
          forEachWordChunk([&](std::size_t, std::size_t w0, std::size_t w1) {
            for (std::size_t w = w0; w < w1; ++w) {
              int soonest = frames_;
              forEachChangingInWord(d, frames_, w, [&](std::size_t v, std::size_t r, std::size_t first) {
                d.cursor[r] = std::uint32_t(first);
                d.current[v] = d.codeValue[first];
                soonest = std::min<int>(soonest, d.codeNext[first]);
              });
              wordNext_[w] = std::uint16_t(soonest);
            }
          });
          frame_ = 0;
        }
        if (frame_ == t) return;
        const std::size_t words = d.changing.size();
        if (wordNext_.size() != words) {  // per word, the first change after the cursor frame
          wordNext_.assign(words, std::uint16_t(frames_));
          forEachWordChunk([&](std::size_t, std::size_t w0, std::size_t w1) {
            d.codeNext.withData([&](const auto* codeNext) {
              for (std::size_t w = w0; w < w1; ++w) {
                const std::size_t r0 = d.rankBase[w], r1 = r0 + std::size_t(std::popcount(d.changing[w]));
                std::uint16_t soonest = std::uint16_t(frames_);
                for (std::size_t r = r0; r < r1; ++r) soonest = std::min<std::uint16_t>(soonest, codeNext[d.cursor[r]]);
                wordNext_[w] = soonest;
              }
            });
          });
        }
        // Words are walked in fixed chunks of kSeekWordsPerChunk, by the threads on a large grid;
        // onChange(chunk, word, bits) is called in word order within a chunk.
        while (frame_ < t) {
          const int next = frame_ + 1;
          // Only the words with a voxel changing at `next` are walked, in voxel order; each
          // changing voxel's cursor is its current code.
          forEachWordChunk([&](std::size_t chunk, std::size_t w0, std::size_t w1) {
            d.codeNext.withData([&](const auto* codeNext) {
              stepWords(d, d.cursor.data(), d.current.data(), codeNext, wordNext_.data(), chunk, w0, w1, next, frames_,
                        onChange);
            });
          });
          afterStep();
          frame_ = next;
        }
      },
      data_);
}

void Trl::seek(int t, std::vector<std::uint32_t>* changed) {
  if (!changed) {
    seekWalk(t, NoVoxel{}, [] {});
    return;
  }
  // Each chunk's changed voxels are kept apart and joined in chunk order after each frame
  // stepped, so `changed` ascends per frame for any thread count.
  seekParts_.resize(seekChunks());
  for (auto& part : seekParts_) part.voxels.clear();
  seekWalk(
      t,
      [&](std::size_t chunk, std::size_t w, std::uint64_t bits) {
        for (; bits; bits &= bits - 1) seekParts_[chunk].voxels.push_back(std::uint32_t(w * 64 + std::size_t(std::countr_zero(bits))));
      },
      [&] {
        for (auto& part : seekParts_) {
          changed->insert(changed->end(), part.voxels.begin(), part.voxels.end());
          part.voxels.clear();
        }
      });
}

std::optional<std::pair<std::size_t, std::size_t>> Trl::seekMarking(int t, std::uint64_t* marks,
                                                                     std::pair<glm::ivec3, glm::ivec3>* box) {
  struct alignas(64) Range {  // one cache line per chunk: the threads do not share them
    std::size_t lo = SIZE_MAX, hi = 0;
    RowBox box;
  };
  std::vector<Range> range(seekChunks());
  const Dims& d = layout_.dims;
  const std::size_t rowLength = std::size_t(d.x);
  seekWalk(
      t,
      [&](std::size_t chunk, std::size_t w, std::uint64_t bits) {
        const std::size_t first = w * 64 + std::size_t(std::countr_zero(bits));
        const std::size_t last = w * 64 + 63 - std::size_t(std::countl_zero(bits));
        marks[w] |= bits;  // the chunk's own word
        Range& r = range[chunk];
        r.lo = std::min(r.lo, first);
        r.hi = std::max(r.hi, last);
        if (!box) return;
        // Changes come in voxel order within a chunk. Within one row, the word's first and last
        // change give the box all of them would.
        if (first / rowLength == last / rowLength) {
          r.box.add(first, d);
          r.box.add(last, d);
        } else {
          for (std::uint64_t b = bits; b; b &= b - 1) r.box.add(w * 64 + std::size_t(std::countr_zero(b)), d);
        }
      },
      [] {});
  std::size_t lo = SIZE_MAX, hi = 0;
  BoxAccumulator all;
  for (Range& r : range) {
    lo = std::min(lo, r.lo), hi = std::max(hi, r.hi);
    r.box.flush();
    all.join(r.box.box);
  }
  if (lo == SIZE_MAX) return std::nullopt;
  if (box) *box = {all.lo, all.hi};
  return std::pair<std::size_t, std::size_t>(lo, hi);
}

Volume Trl::decode(int t) const {
  Volume out;
  decodeInto(t, out);
  return out;
}

void Trl::decodeInto(int t, Volume& out) const { decodeSetting(t, out, nullptr); }

void Trl::decodeSetting(int t, Volume& out, TrlCursors* own) const {
  if (t < 0 || t >= frames_) throw std::out_of_range("TRL decode of frame " + std::to_string(t));
  if (!(out.dims() == layout_.dims) || out.type() != layout_.type)
    out = Volume::onHugePages(layout_.dims, layout_.type, layout_.worldFromIndex);
  out.setWorldFromIndex(layout_.worldFromIndex);
  std::visit(
      [&](const auto& d) {
        using T = typename std::decay_t<decltype(d.current)>::value_type;
        T* o = out.data<T>();
        const std::size_t voxels = d.current.size();
        if (own) {
          own->frame = -1;
          own->cursor.resize(d.cursor.size());
          own->wordNext.resize(d.changing.size());
        }
        std::uint32_t* cursor = own ? own->cursor.data() : nullptr;
        std::uint16_t* wordNext = own ? own->wordNext.data() : nullptr;
        forEachWordChunk([&](std::size_t, std::size_t w0, std::size_t w1) {
          std::copy(d.current.begin() + std::ptrdiff_t(w0 * 64),
                    d.current.begin() + std::ptrdiff_t(std::min(voxels, w1 * 64)), o + w0 * 64);
          for (std::size_t w = w0; w < w1; ++w) {
            int soonest = frames_;
            forEachChangingInWord(d, frames_, w, [&](std::size_t v, std::size_t r, std::size_t i) {
              while (d.codeNext[i] <= t) ++i;
              o[v] = d.codeValue[i];
              if (!cursor) return;
              cursor[r] = std::uint32_t(i);
              soonest = std::min<int>(soonest, d.codeNext[i]);
            });
            if (wordNext) wordNext[w] = std::uint16_t(soonest);
          }
        });
      },
      data_);
  if (own) own->frame = t;
}

void Trl::readStepping(int t, Volume& out, int held, TrlCursors& own) const {
  if (t < 0 || t >= frames_) throw std::out_of_range("TRL decode of frame " + std::to_string(t));
  const bool fits = out.dims() == layout_.dims && out.type() == layout_.type;
  if (!fits || held < 0 || held != own.frame || t < held) {
    decodeSetting(t, out, &own);
    return;
  }
  std::visit(
      [&](const auto& d) {
        using T = typename std::decay_t<decltype(d.current)>::value_type;
        T* o = out.data<T>();
        for (int next = held + 1; next <= t; ++next)
          forEachWordChunk([&](std::size_t chunk, std::size_t w0, std::size_t w1) {
            d.codeNext.withData([&](const auto* codeNext) {
              stepWords(d, own.cursor.data(), o, codeNext, own.wordNext.data(), chunk, w0, w1, next, frames_,
                        NoVoxel{});
            });
          });
      },
      data_);
  own.frame = t;
}

namespace {

// The decoded sequence's stepper: cursors of its own over the shared TRL.
class TrlStepper final : public FrameStepper {
 public:
  explicit TrlStepper(std::shared_ptr<const Trl> trl) : trl_(std::move(trl)) {}
  void readInto(int t, Volume& out, int held) override { trl_->readStepping(t, out, held, own_); }

 private:
  std::shared_ptr<const Trl> trl_;
  TrlCursors own_;
};

}  // namespace

Sequence Trl::decodedSequence(std::shared_ptr<const Trl> trl, const std::string& name) {
  const GridLayout layout = trl->layout_;
  const int frames = trl->frames_;
  Sequence s(name, layout, uniformTiming(frames), [trl](int t) { return trl->decode(t); });
  s.setIntoReader([trl](int t, Volume& out) { trl->decodeInto(t, out); });
  s.setStepper([trl] { return std::make_unique<TrlStepper>(trl); });
  return s;
}

const void* Trl::currentData() const {
  return std::visit([](const auto& d) -> const void* { return d.current.data(); }, data_);
}

std::size_t Trl::bytes() const {
  return std::visit(
      [](const auto& d) {
        auto b = [](const auto& v) { return v.size() * sizeof(v[0]); };
        return b(d.current) + b(d.changing) + b(d.rankBase) + b(d.codeBase) + b(d.cursor) + b(d.codeValue) +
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

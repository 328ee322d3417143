#pragma once
#include <bit>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <variant>
#include <vector>

#include "classify/transfer_function.h"
#include "core/box.h"
#include "core/ranked_bits.h"
#include "core/sequence.h"
#include "core/uninitialized_allocator.h"

namespace tvcast {

// Frame numbers in one byte when a sequence has at most 255 frames, else in two.
class FrameArray {
 public:
  void assign(std::size_t n, bool wide) {
    wide_ = wide;
    if (wide) wideData_.assign(n, 0);
    else narrow_.assign(n, 0);
  }
  // n entries left unset, for a caller that sets every one (by several threads, each its own).
  void allocate(std::size_t n, bool wide) {
    wide_ = wide;
    if (wide) wideData_.resize(n);
    else narrow_.resize(n);
  }
  std::uint16_t operator[](std::size_t i) const { return wide_ ? wideData_[i] : narrow_[i]; }
  void set(std::size_t i, int v) {
    if (wide_) wideData_[i] = std::uint16_t(v);
    else narrow_[i] = std::uint8_t(v);
  }
  std::size_t size() const { return wide_ ? wideData_.size() : narrow_.size(); }
  // f(pointer to the entries), typed by their width: for loops that test the width once.
  template <class F>
  decltype(auto) withData(F&& f) const {
    return wide_ ? f(wideData_.data()) : f(narrow_.data());
  }
  template <class F>
  decltype(auto) withData(F&& f) {
    return wide_ ? f(wideData_.data()) : f(narrow_.data());
  }
  std::size_t bytes() const { return wide_ ? wideData_.size() * 2 : narrow_.size(); }

 private:
  bool wide_ = false;
  UninitializedVector<std::uint8_t> narrow_;
  UninitializedVector<std::uint16_t> wideData_;
};

// Temporal run-length encoding of one modality (the paper's TRL, section 4; layout and byte
// image: docs/trl.md).
//
// Per voxel a list of codes <value, frame at which the value changes> and a cursor. Model no more
// than the scene needs: a voxel whose decoded value never changes has no code list and no cursor,
// only its value in the dense `current` array and a 0 bit in the `changing` bit set. Changing
// voxels are numbered by their rank among the set bits. Their codes are stored in rank order; the
// codes of the changing voxels of 64-voxel word w start at codeBase[w], and each voxel's last code
// has codeNext == frames, which delimits the lists. A changing voxel's cursor is the index of its
// current code among all codes (four bytes where the paper has one, the code within the voxel's
// list: a seek then reads each due voxel's code at once instead of walking the lists before it).
//
// A change that leaves a voxel empty (value < emptyThreshold) is not coded while no voxel it
// shares an interpolation cell with is non-empty at that frame (inside the region): then no sample
// that can contribute reads it, and it keeps a stale value that is empty too. Every voxel of a cell
// that may contribute decodes to its raw value, so the decoded frames render as the raw frames and
// do not depend on where decoding started (docs/exactness.md §6). Changes of at most `tolerance`
// that keep a voxel on the same side of the threshold are not coded either (the lossy TRL; 0:
// lossless). The decoded frames are what every method renders.
template <class T>
struct TrlData {
  // The per-voxel and per-word arrays come from the LargeAllocator (huge pages; why: docs/trl.md,
  // and `tvcast bench`'s first_touch_GBps). `current` is set in full by its builder.
  UninitializedVector<T> current;        // value at the cursor, per voxel; index space, x fastest
  LargeVector<std::uint64_t> changing;   // bit v: voxel v has more than one code
  LargeVector<std::uint32_t> rankBase;   // set bits before word w
  LargeVector<std::uint32_t> codeBase;   // first code of word w's changing voxels, plus an end entry
  UninitializedVector<std::uint32_t> cursor;  // per changing voxel: the index of its current code
  UninitializedVector<T> codeValue;      // per code
  FrameArray codeNext;                   // per code: first frame of the next code; `frames` on the last

  // Rank of voxel v among the changing voxels (valid when its bit is set).
  std::size_t rank(std::size_t v) const {
    return rankOf(changing, rankBase, v);
  }
};

// Cursors of a reader's own over a TRL whose cursors it does not move (Trl::readStepping's).
struct TrlCursors {
  UninitializedVector<std::uint32_t> cursor;  // per changing voxel (rank order): its code at `frame`
  LargeVector<std::uint16_t> wordNext;        // per 64-voxel word: its first change after `frame`
  int frame = -1;                             // -1: not set
};

struct TrlStats {
  std::size_t voxels = 0, changingVoxels = 0, codes = 0;  // codes: all voxels' codes (static: 1)
  std::size_t selectedValues = 0;      // voxel values selected over all frames (raw)
  double maxDecodeError = 0.0, rmsDecodeError = 0.0;  // decoded against raw frames
};

class Trl {
 public:
  static constexpr int kMaxFrames = 65535;

  // One pass over the frames, reading one frame at a time. tf gives the empty threshold and the
  // selection (for the "selected at some frame" box and r_sel). With `inside` (per voxel, 1 inside
  // a region), voxels outside are empty at every frame: none of their changes is coded. With
  // spanFrames > 0 the sequence is cut into time spans of that many frames (out-of-core): at each
  // span's first frame every voxel restarts from its raw value, so a span decodes as if encoded
  // alone. `threads` (0: all cores) share the voxels of a large grid; the TRL is the same for any.
  static Trl build(const Sequence& seq, const TransferFunction& tf, double tolerance = 0.0,
                   const std::vector<std::uint8_t>* inside = nullptr, int spanFrames = 0, int threads = 0);

  int frames() const { return frames_; }
  const GridLayout& layout() const { return layout_; }
  const Dims& dims() const { return layout_.dims; }
  VoxelType type() const { return layout_.type; }
  int cursorFrame() const { return frame_; }

  // Cursor queries at the cursor frame.
  double valueAtCursor(std::size_t voxel) const;
  // The first frame > cursor frame at which the voxel's decoded value changes; frames() if never.
  int nextChange(std::size_t voxel) const;
  // Value of a voxel at any frame (walks its codes; not for hot loops).
  double valueAt(std::size_t voxel, int frame) const;

  // Moves every cursor to frame t (forward, or back through a rewind). With `changed`, appends the
  // voxels whose code changes on the way forward, ascending per frame stepped. A large grid is
  // walked by the threads given to build().
  void seek(int t, std::vector<std::uint32_t>* changed = nullptr);
  // seek(t), setting bit v of `marks` (bit v % 64 of word v / 64, (voxels + 63) / 64 words) for
  // the voxels whose code changes on the way forward; returns the lowest and the highest of them,
  // nullopt when none changes. With `box`, also their index-space box (inclusive voxel indices).
  std::optional<std::pair<std::size_t, std::size_t>> seekMarking(int t, std::uint64_t* marks,
                                                                 std::pair<glm::ivec3, glm::ivec3>* box = nullptr);
  // The decoded frame t, without moving the cursors.
  Volume decode(int t) const;
  // decode(t) into `out`, reusing its voxels' memory when it has the TRL's grid and type.
  void decodeInto(int t, Volume& out) const;
  // decodeInto(t, out) through cursors of the caller's: `out` stepped on from own.frame to t when
  // it holds that frame as the last call left it (held == own.frame <= t), the words due on the
  // way only; else decoded anew, which sets them. The TRL's own cursors do not move.
  void readStepping(int t, Volume& out, int held, TrlCursors& own) const;
  // A sequence of the decoded frames (for brute force, which must render the same data); it reads
  // through `trl`, whose cursors it does not move.
  static Sequence decodedSequence(std::shared_ptr<const Trl> trl, const std::string& name);
  // The dense values at the cursor, as the caster samples them.
  const void* currentData() const;

  // Index-space boxes (voxel centres) of the voxels non-empty at some frame and of those whose value
  // is selected at some frame; nullopt when there are none.
  const std::optional<Box>& nonEmptyVoxels() const { return nonEmpty_; }
  const std::optional<Box>& selectedVoxels() const { return selected_; }

  const TrlStats& stats() const { return stats_; }
  // Bytes of this layout, all arrays counted.
  std::size_t bytes() const;
  // The paper's Occup(TRL) = sum over voxels of (1 + ncodes) * (nb + 1).
  std::size_t paperBytes() const;
  // Table 1 ratios as the paper defines them.
  double rSel() const;
  double rCoh() const;
  double rOcc() const;  // actual bytes / (voxels * frames * bytes per voxel)
  double rOccPaper() const;

  bool isChanging(std::size_t voxel) const {
    return std::visit([voxel](const auto& d) { return (d.changing[voxel >> 6] >> (voxel & 63)) & 1u; }, data_) != 0;
  }
  // The first code of a changing voxel (walks the codes of its word; not for hot loops).
  std::size_t firstCode(std::size_t voxel) const;

  using Data = std::variant<TrlData<std::uint8_t>, TrlData<std::uint16_t>, TrlData<float>>;
  const Data& data() const { return data_; }

 private:
  friend class TrlEncoder;
  friend class TrlCodec;
  GridLayout layout_;
  int frames_ = 0;
  int frame_ = 0;
  LargeVector<std::uint16_t> wordNext_;  // per 64-voxel word: its first change after frame_ (seek's cache)
  int threads_ = 0;                      // seek's threads (build's; 0: all cores)
  struct alignas(64) SeekPart {  // one chunk's changed voxels, on cache lines of its own
    std::vector<std::uint32_t> voxels;
  };
  std::vector<SeekPart> seekParts_;  // seek's, per word chunk, kept for reuse
  static constexpr std::size_t kSeekWordsPerChunk = 2048;
  // The word chunks seek walks, on the threads.
  std::size_t seekChunks() const;
  // fn(chunk, w0, w1) for each chunk of words [w0, w1), on the threads given to build(); each
  // chunk owns its words' voxels, cursors and codes.
  template <class Fn>
  void forEachWordChunk(const Fn& fn) const;
  // decodeInto, and with `own` its cursors set at t.
  void decodeSetting(int t, Volume& out, TrlCursors* own) const;
  template <class OnChange, class AfterStep>
  void seekWalk(int t, const OnChange& onChange, const AfterStep& afterStep);
  Data data_;
  std::optional<Box> nonEmpty_, selected_;
  TrlStats stats_;
};

}  // namespace tvcast

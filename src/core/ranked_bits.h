#pragma once
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tvcast {

// Bit sets kept as 64-bit words (bit i in word i / 64, bit i % 64), with per word the number of set
// bits before it (`rankBase`), so that the rank of a set bit among all set bits is O(1): how the TRL
// numbers its changing voxels and the cell activity its cells with events.

// The set bits of word i / 64 below bit i.
inline std::size_t setBitsBelowInWord(std::uint64_t word, std::size_t i) {
  return std::size_t(std::popcount(word & ((std::uint64_t(1) << (i & 63)) - 1)));  // bit 0: no bits below
}

// The set bits before bit i, 0 <= i < 64 * words.size().
template <class WordAlloc, class RankAlloc>
std::size_t rankOf(const std::vector<std::uint64_t, WordAlloc>& words,
                   const std::vector<std::uint32_t, RankAlloc>& rankBase, std::size_t i) {
  return rankBase[i >> 6] + setBitsBelowInWord(words[i >> 6], i);
}

// rankBase[w] = the set bits in the words before w; returns the set bits in all.
template <class WordAlloc, class RankAlloc>
std::uint32_t fillRankBase(const std::vector<std::uint64_t, WordAlloc>& words,
                           std::vector<std::uint32_t, RankAlloc>& rankBase) {
  rankBase.resize(words.size());
  std::uint32_t running = 0;
  for (std::size_t w = 0; w < words.size(); ++w) {
    rankBase[w] = running;
    running += std::uint32_t(std::popcount(words[w]));
  }
  return running;
}

// The bits of word w (of a set's words) that stand for indices in [first, end), first >> 6 <= w <=
// (end - 1) >> 6.
inline std::uint64_t bitsWithin(std::uint64_t bits, std::size_t w, std::size_t first, std::size_t end) {
  if (w == first >> 6) bits &= ~std::uint64_t(0) << (first & 63);
  if (w == (end - 1) >> 6 && (end & 63)) bits &= (std::uint64_t(1) << (end & 63)) - 1;
  return bits;
}

// fn(i) for the set bits i of words in [first, end), ascending (first < end <= 64 * words.size()).
template <class WordAlloc, class Fn>
void forEachSetBitIn(const std::vector<std::uint64_t, WordAlloc>& words, std::size_t first, std::size_t end,
                     const Fn& fn) {
  for (std::size_t w = first >> 6; w <= (end - 1) >> 6; ++w) {
    if (!words[w]) continue;  // sparse sets: most words are empty
    std::uint64_t bits = bitsWithin(words[w], w, first, end);
    for (; bits; bits &= bits - 1) fn(w * 64 + std::size_t(std::countr_zero(bits)));
  }
}

template <class WordAlloc>
std::size_t countSetBits(const std::vector<std::uint64_t, WordAlloc>& words) {
  std::size_t n = 0;
  for (const std::uint64_t w : words) n += std::size_t(std::popcount(w));
  return n;
}

}  // namespace tvcast

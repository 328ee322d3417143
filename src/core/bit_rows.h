#pragma once
#include <cstddef>
#include <cstdint>

namespace tvcast {

// Rows of bits in 64-bit words (bit i in word i / 64, bit i % 64), for masks over a grid's voxels
// or cells whose rows start anywhere within a word: a row read out at any bit, and ORed shifted.

// out[i] |= bits start + 64 i .. start + 64 i + 63 of `words` (wordCount words), n bits in all
// (those past n not set; words past wordCount read as zero).
inline void orBitsFrom(const std::uint64_t* words, std::size_t wordCount, std::size_t start, std::size_t n,
                       std::uint64_t* out) {
  for (std::size_t i = 0; i * 64 < n; ++i) {
    const std::size_t at = start + i * 64, w = at >> 6, sh = at & 63;
    std::uint64_t v = w < wordCount ? words[w] >> sh : 0;
    if (sh && w + 1 < wordCount) v |= words[w + 1] << (64 - sh);
    if (n - i * 64 < 64) v &= (std::uint64_t(1) << (n - i * 64)) - 1;
    out[i] |= v;
  }
}

// dst bit i |= src bit i + o over dst's n words (bits of src below 0 or past its srcWords words
// read as zero; |o| < 64).
inline void orShifted(const std::uint64_t* src, std::size_t srcWords, int o, std::uint64_t* dst, std::size_t n) {
  auto at = [&](std::size_t i) { return i < srcWords ? src[i] : 0; };
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t v;
    if (o == 0) v = at(i);
    else if (o > 0) v = (at(i) >> o) | (at(i + 1) << (64 - o));
    else v = (at(i) << -o) | (i > 0 ? at(i - 1) >> (64 + o) : 0);
    dst[i] |= v;
  }
}

}  // namespace tvcast

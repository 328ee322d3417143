#pragma once

namespace tvcast {

// x clamped to [0, hi] as x > 0 ? x : 0, then that < hi ? it : hi: the form of x86's max and min
// instructions, which the SIMD sampling kernel uses for the same clamps (render/sample_kernel.cpp),
// so a NaN and -0 become +0 in the scalar functions and in every kernel target alike. locate()'s
// coordinates and the classifier's table position are clamped so.
inline float clampToRange(float x, float hi) {
  x = x > 0.0f ? x : 0.0f;
  return x < hi ? x : hi;
}

}  // namespace tvcast

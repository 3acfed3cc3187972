// bfloat16 (1 sign, 8 exponent, 7 mantissa bits: the top half of an IEEE float) as the
// learner's bf16 mode uses it: GEMM inputs rounded to bf16, products and sums in fp32.
//
// Contract: RoundToBf16() rounds a float to the nearest bf16 value, ties to even (what
// vcvtne2ps2bf16 does), and returns it as a float whose low 16 bits are zero; NaN stays
// a (quiet) NaN, infinities stay infinite, finite values above the largest bf16 round to
// infinity as IEEE rounding does. Because a product of two bf16 values (8-bit
// significands) is exact in fp32 (24-bit significand), an fp32 GEMM over RoundToBf16()
// inputs computes exactly "bf16 inputs, exact products, fp32 accumulation": the portable
// reference of the AVX512_BF16 kernel's numerics (that kernel may differ in the order
// of its fp32 additions and flushes bf16 denormals, nothing else). Pure functions.
#ifndef SOFTARM_LIBS_NN_BF16_H_
#define SOFTARM_LIBS_NN_BF16_H_

#include <bit>
#include <cstdint>

namespace softarm::nn {

// The 16 stored bits of bf16 round-to-nearest-even(x).
inline std::uint16_t Bf16Bits(float x) {
  const auto u = std::bit_cast<std::uint32_t>(x);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((u >> 16) | 0x0040u);
  const std::uint32_t rounded = u + 0x7fffu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(rounded >> 16);
}

inline float Bf16BitsToFloat(std::uint16_t bits) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(bits) << 16);
}

inline float RoundToBf16(float x) { return Bf16BitsToFloat(Bf16Bits(x)); }

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_BF16_H_

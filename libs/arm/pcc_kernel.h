// The PCC kinematics as branch-free templates over the scalar type, shared by the
// scalar model (double, and Eigen AutoDiffScalar for the exact Jacobian) and by the
// batched environment (vectorised loops over structure-of-arrays state).
//
// Contract: pure functions, no allocation, no branches on data. Valid for bending angles
// up to kMaxBendingAngleRad (ArmParams::Validate enforces it for the whole length box).
//
// Why series: with u = theta^2, f = (1 - cos theta) / theta^2 and g = sin theta / theta
// are entire functions of u, so evaluating their Taylor series in u needs no sqrt, no trig
// and has no singularity at the straight pose (theta = 0), which keeps the Jacobian smooth
// there and lets the compiler vectorise the batch loop.
#ifndef SOFTARM_LIBS_ARM_PCC_KERNEL_H_
#define SOFTARM_LIBS_ARM_PCC_KERNEL_H_

#include <array>

namespace softarm::arm::kernel {

// Number of series terms: for u <= 16 (theta <= 4 rad) the first omitted term of either
// series is below 1e-19, under double rounding.
inline constexpr int kSeriesTerms = 18;

// kGCoeff[k] = (-1)^k / (2k+1)!,  kFCoeff[k] = (-1)^k / (2k+2)!.
inline constexpr std::array<double, kSeriesTerms> MakeCoefficients(int offset) {
  std::array<double, kSeriesTerms> c{};
  double factorial = 1.0;
  int n = 1;
  for (int k = 0; k < kSeriesTerms; ++k) {
    while (n <= 2 * k + offset) factorial *= n++;
    c[k] = (k % 2 == 0 ? 1.0 : -1.0) / factorial;
  }
  return c;
}
inline constexpr std::array<double, kSeriesTerms> kGCoeff = MakeCoefficients(1);
inline constexpr std::array<double, kSeriesTerms> kFCoeff = MakeCoefficients(2);

// f(u) = (1 - cos sqrt(u)) / u and g(u) = sin sqrt(u) / sqrt(u), by Horner's rule.
template <typename T>
inline void ArcFunctions(const T& u, T* f, T* g) {
  T fa = T(kFCoeff[kSeriesTerms - 1]);
  T ga = T(kGCoeff[kSeriesTerms - 1]);
  // Unrolled so that batch loops over envs stay free of inner loops and vectorise.
#pragma GCC unroll 32
  for (int k = kSeriesTerms - 2; k >= 0; --k) {
    fa = fa * u + kFCoeff[k];
    ga = ga * u + kGCoeff[k];
  }
  *f = fa;
  *g = ga;
}

// Rigid transform of one segment's tip relative to its base. r is row-major 3x3.
template <typename T>
struct SegmentTransform {
  T r[9];
  T p[3];
};

// Segment transform from its three chamber lengths (chambers at 90, 210, 330 degrees).
// R = Rz(phi) Ry(theta) Rz(-phi): bending without twist about the segment axis.
// P is the parameters' scalar type (double, or a dual number when differentiating with
// respect to the arm's parameters, as libs/calib does).
template <typename T, typename P = double>
inline SegmentTransform<T> Segment(const T& l1, const T& l2, const T& l3, const P& chamber_radius) {
  constexpr double kInvSqrt3 = 0.57735026918962576451;
  const T s = (l1 + l2 + l3) * (1.0 / 3.0);
  const T tx = (l2 - l3) * (kInvSqrt3 / chamber_radius);
  const T ty = (l2 + l3 - 2.0 * l1) * (1.0 / (3.0 * chamber_radius));
  const T u = tx * tx + ty * ty;
  T f, g;
  ArcFunctions(u, &f, &g);
  const T txf = tx * f;
  const T tyf = ty * f;
  const T txg = tx * g;
  const T tyg = ty * g;
  SegmentTransform<T> out;
  out.r[0] = 1.0 - tx * txf;
  out.r[1] = -tx * tyf;
  out.r[2] = txg;
  out.r[3] = out.r[1];
  out.r[4] = 1.0 - ty * tyf;
  out.r[5] = tyg;
  out.r[6] = -txg;
  out.r[7] = -tyg;
  out.r[8] = 1.0 - u * f;
  out.p[0] = s * txf;
  out.p[1] = s * tyf;
  out.p[2] = s * g;
  return out;
}

// Tip of the two-segment arm in its base frame: T1(l[0..2]) * Tz(connector) * T2(l[3..5])
// applied to 0, with l the actual chamber lengths.
template <typename T, typename P = double>
inline void Tip(const T* l, const P& radius1, const P& radius2, const P& connector, T* tip) {
  const SegmentTransform<T> a = Segment(l[0], l[1], l[2], radius1);
  const SegmentTransform<T> b = Segment(l[3], l[4], l[5], radius2);
  const T q0 = b.p[0];
  const T q1 = b.p[1];
  const T q2 = b.p[2] + connector;
  tip[0] = a.p[0] + a.r[0] * q0 + a.r[1] * q1 + a.r[2] * q2;
  tip[1] = a.p[1] + a.r[3] * q0 + a.r[4] * q1 + a.r[5] * q2;
  tip[2] = a.p[2] + a.r[6] * q0 + a.r[7] * q1 + a.r[8] * q2;
}

// Everything the placed tip needs, precomputed from ArmParams (PccModel::Constants()).
struct ArmConstants {
  double radius1;
  double radius2;
  double connector;
  double offset[6];  // actual length = commanded + offset
  double rot[9];     // base frame -> tracker frame, row-major
  double pos[3];
};

// Tip in the tracker frame for the commanded lengths: R * Tip(commanded + offset) + pos.
// With zero offsets, R = identity and pos = 0 this is Tip() bit for bit (x + 0, 1 * x and
// 0 * y are exact), so the nominal arm's numbers do not change.
template <typename T>
inline void PlacedTip(const T* commanded, const ArmConstants& k, T* out) {
  T l[6];
  for (int i = 0; i < 6; ++i) l[i] = commanded[i] + k.offset[i];
  T p[3];
  Tip(l, k.radius1, k.radius2, k.connector, p);
  for (int r = 0; r < 3; ++r) {
    out[r] = k.rot[3 * r] * p[0] + k.rot[3 * r + 1] * p[1] + k.rot[3 * r + 2] * p[2] + k.pos[r];
  }
}

}  // namespace softarm::arm::kernel

#endif  // SOFTARM_LIBS_ARM_PCC_KERNEL_H_

// The vertex stage's matrix: MVP with the viewport and the depth mapping folded in.
#pragma once

#include <gfxcore/math.h>

namespace gfxcore::detail {

// Rows that map an object-space point p (w = 1) to homogeneous screen coordinates
//   (X, Y, D, W) = rows * p,   then   x_s = X / W,  y_s = Y / W,  depth = D / W,
// where, with clip c = mvp * p:
//   X = (c.x + c.w) * width / 2      -> x_s = (x_ndc + 1) / 2 * width
//   Y = (c.w - c.y) * height / 2     -> y_s = (1 - y_ndc) / 2 * height
//   D = (c.z + c.w) / 2              -> depth = (z_ndc + 1) / 2
//   W = c.w
// The sums are formed in double and rounded to float once, so the cancellation in
// c.z + c.w happens exactly (for reversed-Z with an infinite far plane D is the
// constant `near`, and depth = near / w keeps every bit float can give it).
// Clip-space planes become: -w <= x  <=>  X >= 0,  x <= w  <=>  X <= width * W, and
// likewise -w <= z <= w  <=>  0 <= D <= W.
struct ScreenTransform {
  float row[4][4];  // row[0] -> X, row[1] -> Y, row[2] -> D, row[3] -> W
};

inline ScreenTransform make_screen_transform(const Mat4& mvp, int width, int height) {
  const double hw = 0.5 * width, hh = 0.5 * height;
  ScreenTransform st{};
  for (int c = 0; c < 4; ++c) {
    const double x = mvp(0, c), y = mvp(1, c), z = mvp(2, c), w = mvp(3, c);
    st.row[0][c] = static_cast<float>((x + w) * hw);
    st.row[1][c] = static_cast<float>((w - y) * hh);
    st.row[2][c] = static_cast<float>((z + w) * 0.5);
    st.row[3][c] = static_cast<float>(w);
  }
  return st;
}

}  // namespace gfxcore::detail

#version 450
#extension GL_GOOGLE_include_directive : require
// Triquadratic interpolation of the diffusion field T at points (the GPU twin of
// interpolateTriquadratic in engine/diffusion/src/interpolate.cpp, the specification): per axis
// the three cell centers around the nearest one (clamped inside the grid), Lagrange weights at
// the offset t, summed x innermost, then y, then z; all in double. One invocation per point.

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(std430, binding = kInterpBindingT) readonly buffer TBuf { float tv[]; };
layout(std430, binding = kInterpBindingPoints) readonly buffer Points { double pts[]; };
layout(std430, binding = kInterpBindingOut) writeonly buffer OutBuf { double out_v[]; };

layout(push_constant, std430) uniform Push { DiffusionInterpPush pc; };

// Axis stencil: first cell and three weights (quadraticStencil in interpolate.cpp).
void axisStencil(double u, int n, out int first, out double w0, out double w1, out double w2) {
  first = 0;
  w0 = 0.0;
  w1 = 0.0;
  w2 = 0.0;
  if (n <= 1) {
    w0 = 1.0;
    return;
  }
  if (n == 2) {
    precise double a = 1.0 - u;
    w0 = a;
    w1 = u;
    return;
  }
  int c = clamp(int(floor(u + 0.5)), 1, n - 2);
  precise double t = u - double(c);
  first = c - 1;
  precise double l0 = 0.5 * t * (t - 1.0);
  precise double l1 = (1.0 - t) * (1.0 + t);
  precise double l2 = 0.5 * t * (t + 1.0);
  w0 = l0;
  w1 = l1;
  w2 = l2;
}

void main() {
  uint k = gl_GlobalInvocationID.x;
  if (k >= pc.count) return;
  uint p = pc.first + k;
  ivec3 n = ivec3(pc.nx, pc.ny, pc.nz);
  double origin[3] = double[3](pc.origin_x, pc.origin_y, pc.origin_z);
  int first[3];
  double w[3][3];
  for (int a = 0; a < 3; ++a) {
    precise double u = (pts[3u * p + uint(a)] - origin[a]) / pc.cell_size - 0.5;
    u = clamp(u, -0.5, double(n[a]) - 0.5);
    axisStencil(u, n[a], first[a], w[a][0], w[a][1], w[a][2]);
  }
  int kx = min(3, n.x), ky = min(3, n.y), kz = min(3, n.z);
  precise double sum = 0.0;
  for (int c = 0; c < kz; ++c) {
    precise double plane = 0.0;
    for (int b = 0; b < ky; ++b) {
      uint row = uint(first[0]) + uint(n.x) * (uint(first[1] + b) + uint(n.y) * uint(first[2] + c));
      precise double line = 0.0;
      for (int a = 0; a < kx; ++a) line += w[0][a] * double(tv[row + uint(a)]);
      plane += w[1][b] * line;
    }
    sum += w[2][c] * plane;
  }
  out_v[p] = sum;
}

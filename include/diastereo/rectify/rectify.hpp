#pragma once
// Epipolar rectification of an RPC image pair, made safe for multi-date pairs (RECTIFICATION.md
// §9.3): virtual RPC matches → affine F → rectifying similarities → shear → polarity →
// match-based translation and vertical correction → warp.

namespace diastereo::rectify {}

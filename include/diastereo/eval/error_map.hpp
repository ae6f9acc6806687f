#pragma once
// A picture of where a DSM fails: the signed error on a diverging colour map (blue: prediction
// below the GT, white: exact, red: above), clipped at ±range, grey where nothing was compared
// (no GT, no prediction, or masked classes), with a colour bar and its labels underneath.

#include "diastereo/core/image.hpp"

namespace diastereo::eval {

// 3-band picture of `error` (metres, NaN = not compared) plus a legend strip; `range_m` > 0.
ImageU8 error_picture(const ImageF& error, double range_m);

// A range for the picture: the 98th percentile of |error| rounded up to a "nice" value, at
// least 0.5 m.
double error_picture_range(const ImageF& error);

}  // namespace diastereo::eval

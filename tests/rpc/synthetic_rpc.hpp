#pragma once
// A hand-made RPC with every kind of term non-zero, for tests that must not depend on files.

#include "diastereo/rpc/model.hpp"

namespace diastereo::test {

inline rpc::RpcModel synthetic_rpc() {
  rpc::RpcModel m;
  m.row_offset = 2000.5;
  m.col_offset = 3000.25;
  m.lat_offset = 30.35;
  m.lon_offset = -81.66;
  m.alt_offset = 20.0;
  m.row_scale = 2100.0;
  m.col_scale = 3100.0;
  m.lat_scale = 0.03;
  m.lon_scale = 0.04;
  m.alt_scale = 500.0;
  // Mostly an oblique affine view (row falls with latitude, both shift with height) plus small
  // higher-order terms, so the Jacobians' every branch is exercised.
  m.row_num = {0.002, 0.05, -1.01, 0.12, 1e-3, -2e-4, 3e-4, 2e-4, -1e-4, 5e-5,
               1e-5, -2e-5, 3e-5, 1e-6, -4e-6, 2e-6, 3e-6, -1e-6, 2e-6, 1e-7};
  m.row_den = {1, 1e-3, -2e-3, 5e-4, 1e-5, 2e-5, -1e-5, 3e-6, 1e-6, -2e-6,
               1e-7, 2e-7, -1e-7, 3e-8, 1e-8, -2e-8, 1e-8, 2e-8, -1e-8, 1e-9};
  m.col_num = {-0.001, 1.02, 0.04, -0.09, -2e-3, 1e-4, -3e-4, 1e-4, 2e-4, -6e-5,
               -1e-5, 2e-5, -3e-5, 2e-6, 4e-6, -2e-6, 1e-6, 3e-6, -2e-6, -1e-7};
  m.col_den = {1, -1e-3, 1e-3, -4e-4, 2e-5, -1e-5, 2e-5, -3e-6, 2e-6, 1e-6,
               -1e-7, 1e-7, 2e-7, -2e-8, 3e-8, 1e-8, -1e-8, 1e-8, 2e-8, -1e-9};
  return m;
}

}  // namespace diastereo::test

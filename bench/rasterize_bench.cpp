// rasterize_bench: throughput of DSM rasterization, in million points per second. Not a test:
// it asserts nothing and prints a table.
//
//   rasterize_bench [--points N] [--area M] [--resolution R] [--no-ply]
//
// N random points (default 20 M) uniform over an M × M metre square (default 2000 m) at R m
// (default 0.5: a 4000 × 4000 grid), heights 0–50 m. Rows: the in-memory Accumulator (add +
// finish) for max, mean, median and mean with radius 1, σ = R, then max and mean on points in
// scan order (as triangulate writes them); then PLY writing and reading, and run_rasterize_dsm from
// a PLY file (header, reading, the bounds pass and the GeoTIFF) for max and mean.

#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "diastereo/dsm/accumulate.hpp"
#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/ply.hpp"

namespace {

using namespace diastereo;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void row(const char* what, std::size_t points, double seconds) {
  std::printf("%-34s %10.2f s %10.1f Mpt/s\n", what, seconds, points / seconds / 1e6);
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 20'000'000;
  double area = 2000, resolution = 0.5;
  bool ply = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--points" && i + 1 < argc)
      n = std::strtoull(argv[++i], nullptr, 10);
    else if (arg == "--area" && i + 1 < argc)
      area = std::atof(argv[++i]);
    else if (arg == "--resolution" && i + 1 < argc)
      resolution = std::atof(argv[++i]);
    else if (arg == "--no-ply")
      ply = false;
    else {
      std::fprintf(stderr,
                   "usage: rasterize_bench [--points N] [--area M] [--resolution R] [--no-ply]\n");
      return 2;
    }
  }
  io::PlyCloud cloud;
  cloud.epsg = 32631;
  cloud.xyz.resize(3 * n);
  std::mt19937_64 random(42);
  std::uniform_real_distribution<double> coordinate(0, area), height(0, 50);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.xyz[3 * i] = 500000 + coordinate(random);
    cloud.xyz[3 * i + 1] = 4000000 + coordinate(random);
    cloud.xyz[3 * i + 2] = height(random);
  }
  dsm::Bounds box{500000, 4000000, 500000 + area, 4000000 + area};
  const dsm::Grid grid = dsm::grid_for_box(box, resolution, 32631);
  std::printf("%zu random points on %d x %d cells of %.2f m, %d OpenMP threads available\n", n,
              grid.width, grid.height, resolution, omp_get_max_threads());
  struct Case {
    const char* name;
    dsm::AccumulateOptions options;
  };
  const Case cases[] = {
      {"accumulate max", {dsm::Aggregation::Max, 0, INFINITY}},
      {"accumulate mean", {dsm::Aggregation::Mean, 0, INFINITY}},
      {"accumulate median", {dsm::Aggregation::Median, 0, INFINITY}},
      {"accumulate mean radius 1 sigma R", {dsm::Aggregation::Mean, 1, resolution}},
  };
  for (const Case& c : cases) {
    const auto start = Clock::now();
    dsm::Accumulator accumulator(grid, c.options);
    accumulator.add(cloud.xyz);
    const ImageF result = accumulator.finish();
    row(c.name, n, seconds_since(start));
  }
  // The same number of points in scan order (a jittered lattice row by row), as triangulate
  // writes them from a height raster: neighbouring points land in neighbouring cells.
  std::vector<double> scan(3 * n);
  const std::size_t side = static_cast<std::size_t>(std::ceil(std::sqrt(double(n))));
  std::uniform_real_distribution<double> jitter(0, area / side);
  for (std::size_t i = 0; i < n; ++i) {
    scan[3 * i] = 500000 + double(i % side) * area / side + jitter(random);
    scan[3 * i + 1] = 4000000 + area - double(i / side + 1) * area / side + jitter(random);
    scan[3 * i + 2] = height(random);
  }
  for (const Case& c : {cases[0], cases[1]}) {
    const auto start = Clock::now();
    dsm::Accumulator accumulator(grid, c.options);
    accumulator.add(scan);
    const ImageF result = accumulator.finish();
    row((std::string(c.name) + " (scan order)").c_str(), n, seconds_since(start));
  }
  scan = {};
  if (!ply) return 0;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("rasterize_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  auto start = Clock::now();
  io::write_ply(dir / "cloud.ply", cloud);
  row("write_ply", n, seconds_since(start));
  cloud = {};
  start = Clock::now();
  io::PlyReader reader(dir / "cloud.ply");
  io::PlyCloud chunk;
  while (reader.read(chunk, 1 << 20) > 0) {
  }
  row("PlyReader (1 M-point chunks)", n, seconds_since(start));
  for (const char* aggregation : {"max", "mean"}) {
    dsm::RasterizeJob job;
    job.groups = {{dir / "cloud.ply"}};
    job.output = dir / "dsm.tif";
    job.resolution = resolution;
    job.accumulate.aggregation = dsm::aggregation_names().parse(aggregation);
    start = Clock::now();
    dsm::run_rasterize_dsm(job, {"rasterize_bench", "", "", ""});
    row((std::string("run_rasterize_dsm ") + aggregation + " (PLY->GeoTIFF)").c_str(), n,
        seconds_since(start));
  }
  std::filesystem::remove_all(dir);
  return 0;
}

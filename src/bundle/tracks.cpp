// Union-find over (image, keypoint) nodes: every pairwise match joins two nodes, every set is a
// track (docs/design/bundle-adjustment.md §1).

#include <algorithm>
#include <numeric>

#include "diastereo/bundle/bundle.hpp"
#include "diastereo/core/error.hpp"

namespace diastereo::bundle {
namespace {

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

std::vector<Track> link_tracks(const std::vector<std::vector<Point2>>& points,
                               const std::vector<std::array<int, 2>>& pairs,
                               const std::vector<std::vector<std::array<int, 2>>>& matches) {
  if (pairs.size() != matches.size())
    throw_usage_error("link_tracks: ", pairs.size(), " pairs but ", matches.size(), " match lists");
  std::vector<std::size_t> first(points.size() + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) first[i + 1] = first[i] + points[i].size();
  std::vector<std::size_t> parent(first.back());
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  std::vector<char> matched(first.back(), 0);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto [a, b] = pairs[k];
    for (const auto& [i, j] : matches[k]) {
      if (i < 0 || j < 0 || std::size_t(i) >= points[a].size() ||
          std::size_t(j) >= points[b].size())
        throw_usage_error("link_tracks: match (", i, ", ", j, ") beyond the keypoints of pair ", a,
                          "-", b);
      const std::size_t u = first[a] + i, v = first[b] + j;
      matched[u] = matched[v] = 1;
      std::size_t ru = find_root(parent, u), rv = find_root(parent, v);
      if (ru != rv) parent[std::max(ru, rv)] = std::min(ru, rv);  // the smaller index leads
    }
  }
  // Nodes in index order, so tracks and their observations come out in a fixed order.
  std::vector<std::size_t> track_of(first.back(), SIZE_MAX);
  std::vector<Track> tracks;
  std::vector<char> broken;
  for (std::size_t image = 0; image < points.size(); ++image)
    for (std::size_t j = 0; j < points[image].size(); ++j) {
      const std::size_t node = first[image] + j;
      if (!matched[node]) continue;
      const std::size_t root = find_root(parent, node);
      if (track_of[root] == SIZE_MAX) {
        track_of[root] = tracks.size();
        tracks.emplace_back();
        broken.push_back(0);
      }
      Track& t = tracks[track_of[root]];
      const int im = static_cast<int>(image);
      if (std::any_of(t.begin(), t.end(), [&](const Observation& o) { return o.image == im; }))
        broken[track_of[root]] = 1;
      t.push_back({im, points[image][j]});
    }
  std::vector<Track> out;
  for (std::size_t t = 0; t < tracks.size(); ++t)
    if (!broken[t] && tracks[t].size() >= 2) out.push_back(std::move(tracks[t]));
  return out;
}

}  // namespace diastereo::bundle

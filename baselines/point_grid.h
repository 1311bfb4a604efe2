// Exact k-nearest-neighbour search over a fixed 3D point set with a uniform grid: points are
// bucketed by cell (keys sorted, so the layout is deterministic), and a query visits cells in
// growing Chebyshev rings around its own until the k-th distance found is no larger than the
// distance to the next unvisited ring.
//
// Results are sorted by squared distance, ties broken by the smaller point index, so they equal a
// brute-force search's exactly and do not depend on the thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace lt3d {

class PointGrid {
 public:
  // Indexes n points (xyz[3i..3i+2]); the array must outlive the grid. cell_size <= 0 picks one
  // from the bounding box so that a cell holds a few points on average.
  PointGrid(const float* xyz, size_t n, float cell_size = 0);

  size_t Size() const { return n_; }
  float CellSize() const { return cell_size_; }
  // The min(k, Size()) nearest points to `query`: indices and squared distances, nearest first.
  void Knn(const Eigen::Vector3f& query,
           int k,
           std::vector<int>* indices,
           std::vector<float>* sq_distances) const;

 private:
  Eigen::Vector3i CellOf(const Eigen::Vector3f& x) const;
  static uint64_t Key(const Eigen::Vector3i& cell);
  // Range [begin, end) into order_ of the points in `cell` (empty when none).
  std::pair<uint32_t, uint32_t> CellRange(const Eigen::Vector3i& cell) const;

  const float* xyz_;
  size_t n_;
  float cell_size_ = 1;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  Eigen::Vector3i min_cell_ = Eigen::Vector3i::Zero(), max_cell_ = Eigen::Vector3i::Zero();
  std::vector<uint64_t> cell_keys_;   // sorted, one per occupied cell
  std::vector<uint32_t> cell_begin_;  // cell_keys_.size() + 1 offsets into order_
  std::vector<uint32_t> order_;       // point indices grouped by cell, ascending within a cell
};

}  // namespace lt3d

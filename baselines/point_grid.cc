#include "baselines/point_grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "core/error.h"

namespace lt3d {
namespace {

constexpr int kKeyBits = 21;
constexpr int kMaxCellsPerAxis = (1 << kKeyBits) - 1;

// A cell size giving about two points per cell if the points filled their bounding box (or its
// plane or line when it is flat).
float AutoCellSize(const Eigen::Vector3f& extent, size_t n) {
  std::array<double, 3> e = {extent.x(), extent.y(), extent.z()};
  std::sort(e.begin(), e.end(), std::greater<double>());
  const double per_point = 2.0 / static_cast<double>(n);
  double cell = 0;
  if (e[2] > 1e-3 * e[0]) {
    cell = std::cbrt(e[0] * e[1] * e[2] * per_point);
  } else if (e[1] > 1e-3 * e[0]) {
    cell = std::sqrt(e[0] * e[1] * per_point);
  } else {
    cell = e[0] * per_point;
  }
  return cell > 0 ? static_cast<float>(cell) : 1.f;
}

}  // namespace

PointGrid::PointGrid(const float* xyz, size_t n, float cell_size) : xyz_(xyz), n_(n) {
  LT3D_ASSERT(n < (size_t{1} << 32));
  if (n == 0) {
    cell_begin_.push_back(0);
    return;
  }
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    LT3D_ASSERT_MSG(p.allFinite(), "PointGrid: point {} is not finite", i);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f extent = hi - lo;
  cell_size_ = cell_size > 0 ? cell_size : AutoCellSize(extent, n);
  cell_size_ = std::max(cell_size_, extent.maxCoeff() / (kMaxCellsPerAxis - 1));
  origin_ = lo;
  min_cell_ = Eigen::Vector3i::Zero();
  max_cell_ = CellOf(hi).cwiseMin(kMaxCellsPerAxis);

  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    const Eigen::Vector3i c = CellOf(p).cwiseMax(min_cell_).cwiseMin(max_cell_);
    keyed[i] = {Key(c), static_cast<uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  order_.resize(n);
  for (size_t j = 0; j < n; ++j) {
    order_[j] = keyed[j].second;
    if (j == 0 || keyed[j].first != keyed[j - 1].first) {
      cell_keys_.push_back(keyed[j].first);
      cell_begin_.push_back(static_cast<uint32_t>(j));
    }
  }
  cell_begin_.push_back(static_cast<uint32_t>(n));
}

Eigen::Vector3i PointGrid::CellOf(const Eigen::Vector3f& x) const {
  const Eigen::Vector3f c = ((x - origin_) / cell_size_).array().floor();
  // Clamp before the cast so far-away queries cannot overflow.
  const float limit = 4.0f * kMaxCellsPerAxis;
  return c.cwiseMax(-limit).cwiseMin(limit).cast<int>();
}

uint64_t PointGrid::Key(const Eigen::Vector3i& cell) {
  return (static_cast<uint64_t>(cell.x()) << (2 * kKeyBits)) |
         (static_cast<uint64_t>(cell.y()) << kKeyBits) | static_cast<uint64_t>(cell.z());
}

std::pair<uint32_t, uint32_t> PointGrid::CellRange(const Eigen::Vector3i& cell) const {
  const uint64_t key = Key(cell);
  const auto it = std::lower_bound(cell_keys_.begin(), cell_keys_.end(), key);
  if (it == cell_keys_.end() || *it != key) return {0, 0};
  const size_t j = static_cast<size_t>(it - cell_keys_.begin());
  return {cell_begin_[j], cell_begin_[j + 1]};
}

void PointGrid::Knn(const Eigen::Vector3f& query,
                    int k,
                    std::vector<int>* indices,
                    std::vector<float>* sq_distances) const {
  indices->clear();
  sq_distances->clear();
  const size_t want = std::min(static_cast<size_t>(std::max(k, 0)), n_);
  if (want == 0) return;
  // Best candidates so far as (squared distance, index), sorted, at most `want`.
  std::vector<std::pair<float, int>> best;
  best.reserve(want + 1);
  auto consider = [&](uint32_t i) {
    const Eigen::Vector3f p(xyz_[3 * i], xyz_[3 * i + 1], xyz_[3 * i + 2]);
    const std::pair<float, int> candidate((p - query).squaredNorm(), static_cast<int>(i));
    if (best.size() == want && !(candidate < best.back())) return;
    best.insert(std::upper_bound(best.begin(), best.end(), candidate), candidate);
    if (best.size() > want) best.pop_back();
  };
  auto visit = [&](const Eigen::Vector3i& cell) {
    const auto [begin, end] = CellRange(cell);
    for (uint32_t j = begin; j < end; ++j) consider(order_[j]);
  };
  const Eigen::Vector3i qc = CellOf(query);
  // Rings closer than the grid's box hold no cell; rings beyond r_all add nothing new.
  const int r_start = std::max({0, (min_cell_ - qc).maxCoeff(), (qc - max_cell_).maxCoeff()});
  const int r_all =
      std::max((qc - min_cell_).cwiseAbs().maxCoeff(), (max_cell_ - qc).cwiseAbs().maxCoeff());
  // Only the part of each ring inside the box is visited.
  const Eigen::Vector3i lo = min_cell_ - qc, hi = max_cell_ - qc;
  // Cells of the cube of rings 0..r inside the box.
  auto cube_cells = [&](int r) -> size_t {
    if (r < 0) return 0;
    size_t cells = 1;
    for (int a = 0; a < 3; ++a) {
      const int extent = std::min(r, hi[a]) - std::max(-r, lo[a]) + 1;
      if (extent <= 0) return 0;
      cells *= static_cast<size_t>(extent);
    }
    return cells;
  };
  size_t cells_visited = 0;
  for (int r = r_start; r <= r_all; ++r) {
    // Once a search would look at more cells than there are points (queries far from the points,
    // or a cell size far below their spacing), scanning every point is cheaper and as exact.
    cells_visited += cube_cells(r) - cube_cells(r - 1);
    if (cells_visited > n_ + 64) {
      best.clear();
      for (uint32_t i = 0; i < n_; ++i) consider(i);
      break;
    }
    for (int dx = std::max(-r, lo.x()); dx <= std::min(r, hi.x()); ++dx) {
      for (int dy = std::max(-r, lo.y()); dy <= std::min(r, hi.y()); ++dy) {
        if (std::abs(dx) == r || std::abs(dy) == r) {
          for (int dz = std::max(-r, lo.z()); dz <= std::min(r, hi.z()); ++dz) {
            visit(qc + Eigen::Vector3i(dx, dy, dz));
          }
        } else {
          for (const int dz : {-r, r}) {
            if (dz < lo.z() || dz > hi.z() || (r == 0 && dz > 0)) continue;
            visit(qc + Eigen::Vector3i(dx, dy, dz));
          }
        }
      }
    }
    // Every point outside rings 0..r is at least r cells away from the query.
    const float reach = static_cast<float>(r) * cell_size_;
    if (best.size() == want && best.back().first < reach * reach) break;
  }
  for (const auto& [d2, i] : best) {
    indices->push_back(i);
    sq_distances->push_back(d2);
  }
}

}  // namespace lt3d

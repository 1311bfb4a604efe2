#include "tracker/model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <mutex>
#include <string>

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>

#include "core/error.h"

namespace lt3d::tracker {
namespace {

torch::Tensor Leaky(const torch::Tensor& x) { return torch::leaky_relu(x, 0.1); }

// Unique indices (sorted) and the inverse map, so shared neighbours are decoded once.
std::pair<torch::Tensor, torch::Tensor> UniqueInverse(const torch::Tensor& idx) {
  auto result = torch::_unique(idx.reshape({-1}), /*sorted=*/true, /*return_inverse=*/true);
  return {std::get<0>(result), std::get<1>(result)};
}

// Positions of `ref` at `nbr` [M,K] relative to `centre` [M,3], divided by `voxel`.
torch::Tensor Relative(const torch::Tensor& ref, const torch::Tensor& nbr,
                       const torch::Tensor& centre, double voxel) {
  const int64_t m = nbr.size(0), k = nbr.size(1);
  return (ref.index_select(0, nbr.reshape({-1})).view({m, k, 3}) - centre.unsqueeze(1)) / voxel;
}

torch::Tensor Gather(const torch::Tensor& feats, const torch::Tensor& nbr) {
  return feats.index_select(0, nbr.reshape({-1})).view({nbr.size(0), nbr.size(1), feats.size(1)});
}

// Every Linear layer: Kaiming-normal weights for LeakyReLU(0.1) and zero biases, so activations
// keep their spread through the deep backbone. LibTorch's default (Kaiming-uniform with a = sqrt(5),
// uniform biases) shrinks the variance about threefold per layer while the biases stay: measured
// at init, the level-3 encoder features varied by 0.0006 across a cloud's points against a mean
// magnitude of 0.089, so every point looked alike and the cost volume could match nothing.
// The flow head's output layer starts 10x smaller and the fusion output at zero (stage 2 then
// starts from the stage-1 solution).
void InitWeights(torch::nn::Module& root) {
  torch::NoGradGuard no_grad;
  for (const auto& item : root.named_modules(/*name_prefix=*/"", /*include_self=*/false)) {
    auto* linear = item.value()->as<torch::nn::Linear>();
    if (!linear) continue;
    torch::nn::init::kaiming_normal_(linear->weight, 0.1, torch::kFanIn, torch::kLeakyReLU);
    linear->bias.zero_();
    const std::string& key = item.key();
    if (key.size() >= 8 && key.compare(key.size() - 8, 8, "flow_out") == 0) linear->weight.mul_(0.1);
    if (key.size() >= 8 && key.compare(key.size() - 8, 8, "fu_fuse2") == 0) linear->weight.zero_();
  }
}

}  // namespace

RandomStateGuard::RandomStateGuard() {
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  saved_ = generator.get_state();
}

RandomStateGuard::~RandomStateGuard() {
  at::Generator generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(saved_);
}

GridSubsampleResult GridSubsample(const torch::Tensor& points, double voxel) {
  LT3D_CHECK_INPUT(points.dim() == 2 && points.size(1) == 3, InvalidArgument,
                   "GridSubsample: expected points [N,3]");
  const torch::Tensor p = points.to(torch::kCPU, torch::kFloat).contiguous();
  const int64_t n = p.size(0);
  const float* data = p.data_ptr<float>();
  std::vector<std::array<int64_t, 3>> keys(n);
  for (int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) keys[i][c] = static_cast<int64_t>(std::floor(data[3 * i + c] / voxel));
  }
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int64_t a, int64_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  torch::Tensor assign = torch::empty({n}, torch::kLong);
  int64_t* assign_data = assign.data_ptr<int64_t>();
  std::vector<std::array<double, 4>> sums;
  for (int64_t r = 0; r < n; ++r) {
    const int64_t i = order[r];
    if (r == 0 || keys[i] != keys[order[r - 1]]) sums.push_back({0, 0, 0, 0});
    auto& s = sums.back();
    for (int c = 0; c < 3; ++c) s[c] += data[3 * i + c];
    s[3] += 1;
    assign_data[i] = static_cast<int64_t>(sums.size()) - 1;
  }
  torch::Tensor out = torch::empty({static_cast<int64_t>(sums.size()), 3}, torch::kFloat);
  float* out_data = out.data_ptr<float>();
  for (size_t v = 0; v < sums.size(); ++v) {
    for (int c = 0; c < 3; ++c) out_data[3 * v + c] = static_cast<float>(sums[v][c] / sums[v][3]);
  }
  return {out.to(points.device()), assign.to(points.device())};
}

namespace {

// The k best (squared distance, index) pairs seen so far, in lexicographic order: of equal
// distances the lower index goes first, so the result does not depend on the visiting order.
struct KBest {
  explicit KBest(int k_) : k(k_) {}
  void Offer(float d, int64_t j) {
    if (count == k && !(d < dist[k - 1] || (d == dist[k - 1] && j < index[k - 1]))) return;
    int pos = count < k ? count++ : k - 1;
    while (pos > 0 && (dist[pos - 1] > d || (dist[pos - 1] == d && index[pos - 1] > j))) {
      dist[pos] = dist[pos - 1];
      index[pos] = index[pos - 1];
      --pos;
    }
    dist[pos] = d;
    index[pos] = j;
  }
  // When there were fewer than k candidates, the missing slots repeat the nearest one.
  void Write(int64_t* out) const {
    for (int s = 0; s < k; ++s) out[s] = index[s < count ? s : 0];
  }
  int k, count = 0;
  std::array<float, 64> dist;
  std::array<int64_t, 64> index;
};

// The same squared distance expression everywhere, so every path picks the same neighbours.
inline float SquaredDistance(const float* r, float x, float y, float z) {
  const float dx = r[0] - x, dy = r[1] - y, dz = r[2] - z;
  return dx * dx + dy * dy + dz * dz;
}

// Uniform grid over the reference cloud: the points sorted by cell (counting sort, ascending
// index within a cell) and each cell's range.
struct KnnGrid {
  double origin[3], cell;
  double max_abs = 0;  // largest |coordinate| of the cloud
  int64_t dims[3];
  std::vector<int64_t> start;  // per cell + 1
  std::vector<int64_t> order;  // point indices by cell
  int64_t CellIndex(int64_t cx, int64_t cy, int64_t cz) const { return (cx * dims[1] + cy) * dims[2] + cz; }
};

// False when the cloud is not all finite or spreads over too many cells (the caller then searches
// by brute force).
bool BuildGrid(const float* rd, int64_t n, int k, KnnGrid* grid) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (int64_t j = 0; j < n; ++j) {
    for (int c = 0; c < 3; ++c) {
      const double v = rd[3 * j + c];
      if (!std::isfinite(v)) return false;
      lo[c] = std::min(lo[c], v);
      hi[c] = std::max(hi[c], v);
    }
  }
  // About k points a cell were the cloud spread through its box; clouds of surfaces are denser
  // in their occupied cells, which costs time, never correctness.
  double volume = 1, extent = 0;
  for (int c = 0; c < 3; ++c) {
    volume *= std::max(hi[c] - lo[c], 1e-6);
    extent = std::max(extent, hi[c] - lo[c]);
    grid->max_abs = std::max({grid->max_abs, std::abs(lo[c]), std::abs(hi[c])});
  }
  // At most about 1000 cells an axis, so that every point falls inside the grid.
  grid->cell = std::max({std::cbrt(volume * k / static_cast<double>(n)), extent / 1000, 1e-6});
  int64_t cells = 1;
  for (int c = 0; c < 3; ++c) {
    grid->origin[c] = lo[c];
    grid->dims[c] = static_cast<int64_t>((hi[c] - lo[c]) / grid->cell) + 1;
    cells *= grid->dims[c];
  }
  if (cells > 4 * n + 64) return false;  // degenerate spread: brute force is as good
  auto cell_of = [&](const float* p, int c) {
    return std::clamp<int64_t>(static_cast<int64_t>((p[c] - grid->origin[c]) / grid->cell), 0, grid->dims[c] - 1);
  };
  std::vector<int64_t> cell(n);
  grid->start.assign(cells + 1, 0);
  for (int64_t j = 0; j < n; ++j) {
    const float* p = rd + 3 * j;
    cell[j] = grid->CellIndex(cell_of(p, 0), cell_of(p, 1), cell_of(p, 2));
    ++grid->start[cell[j] + 1];
  }
  for (int64_t c = 0; c < cells; ++c) grid->start[c + 1] += grid->start[c];
  grid->order.resize(n);
  std::vector<int64_t> fill(grid->start.begin(), grid->start.end() - 1);
  for (int64_t j = 0; j < n; ++j) grid->order[fill[cell[j]]++] = j;
  return true;
}

// The k nearest of one query: shells of cells at Chebyshev distance r = 0, 1, ... around the
// query's cell, until every unvisited cell is farther than the k-th best. A point in shell r + 1
// is at least r * cell from the query (the query lies in its cell, or outside the grid, which only
// adds), so the search may stop after shell r once the k-th distance is below (r * cell)^2, with
// a margin for the float rounding of the distances (each coordinate difference is off by at most
// an ulp of the largest coordinate; 1e-6 of it is several ulps). The walk starts at the first
// shell that reaches the grid and visits only the cells of each shell inside it, so a query far
// outside the cloud (a point in the sky, thousands of cells away) costs at most one pass over the
// grid's cells, not a walk over every empty shell between. A query farther from the grid than
// the grid's own size would visit every cell all the same (its k-th distance exceeds the walk's
// bound until the last shell): false, searched by brute force instead, which is cheaper and
// gives the same neighbours.
bool GridSearch(const KnnGrid& grid, const float* rd, float x, float y, float z, KBest* best) {
  const double q[3] = {x, y, z};
  const double slack = 1e-6 * (std::max({grid.max_abs, std::abs(q[0]), std::abs(q[1]), std::abs(q[2])}) + 1);
  int64_t qc[3];
  int64_t first = 0;  // shells nearer than this one hold no cell of the grid
  int64_t reach = 0;  // shells needed to cover the whole grid from the query's cell
  for (int c = 0; c < 3; ++c) {
    const double f = std::floor((q[c] - grid.origin[c]) / grid.cell);
    qc[c] = static_cast<int64_t>(std::clamp(f, -4e6, 4e6));
    first = std::max({first, -qc[c], qc[c] - (grid.dims[c] - 1)});
    reach = std::max({reach, std::abs(qc[c]), std::abs(grid.dims[c] - 1 - qc[c])});
  }
  if (first > std::max({grid.dims[0], grid.dims[1], grid.dims[2]})) return false;
  auto visit = [&](int64_t cx, int64_t cy, int64_t cz) {
    const int64_t id = grid.CellIndex(cx, cy, cz);
    for (int64_t s = grid.start[id]; s < grid.start[id + 1]; ++s) {
      const int64_t j = grid.order[s];
      best->Offer(SquaredDistance(rd + 3 * j, x, y, z), j);
    }
  };
  for (int64_t r = first; r <= reach; ++r) {
    const int64_t x0 = std::max<int64_t>(qc[0] - r, 0), x1 = std::min(qc[0] + r, grid.dims[0] - 1);
    const int64_t y0 = std::max<int64_t>(qc[1] - r, 0), y1 = std::min(qc[1] + r, grid.dims[1] - 1);
    const int64_t z0 = std::max<int64_t>(qc[2] - r, 0), z1 = std::min(qc[2] + r, grid.dims[2] - 1);
    for (int64_t cx = x0; cx <= x1; ++cx) {
      const bool x_face = cx == qc[0] - r || cx == qc[0] + r;
      for (int64_t cy = y0; cy <= y1; ++cy) {
        if (x_face || cy == qc[1] - r || cy == qc[1] + r) {
          for (int64_t cz = z0; cz <= z1; ++cz) visit(cx, cy, cz);
        } else {
          // Only the shell: inner cells were visited at smaller r (or lie outside the grid).
          if (qc[2] - r >= z0) visit(cx, cy, qc[2] - r);
          if (r > 0 && qc[2] + r <= z1) visit(cx, cy, qc[2] + r);
        }
      }
    }
    if (best->count == best->k) {
      const double bound = static_cast<double>(r) * grid.cell - slack;
      if (bound > 0 && static_cast<double>(best->dist[best->k - 1]) < bound * bound) return true;
    }
  }
  return true;
}

// Both searches: `grid` false visits every point for every query (the reference).
torch::Tensor KnnSearch(const torch::Tensor& query, const torch::Tensor& ref, int k, bool grid_search) {
  LT3D_CHECK_INPUT(k >= 1 && k <= 64, InvalidArgument, "Knn: k = {} outside [1, 64]", k);
  LT3D_CHECK_INPUT(ref.size(0) >= 1, InvalidArgument, "Knn: empty reference cloud");
  const torch::Tensor q = query.to(torch::kCPU, torch::kFloat).contiguous();
  const torch::Tensor r = ref.to(torch::kCPU, torch::kFloat).contiguous();
  const int64_t m = q.size(0), n = r.size(0);
  torch::Tensor out = torch::empty({m, k}, torch::kLong);
  const float* qd = q.data_ptr<float>();
  const float* rd = r.data_ptr<float>();
  int64_t* od = out.data_ptr<int64_t>();
  KnnGrid grid;
  // Small clouds: a pass over every point is cheaper than the grid.
  const bool use_grid = grid_search && n > 4 * k && static_cast<double>(n) * static_cast<double>(m) > 2e5 &&
                        BuildGrid(rd, n, k, &grid);
  // Queries are independent: LibTorch's intra-op pool (the threads the caller set) splits them,
  // and any split gives the same neighbours.
  at::parallel_for(0, m, 64, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const float x = qd[3 * i], y = qd[3 * i + 1], z = qd[3 * i + 2];
      KBest best(k);
      const bool searched = use_grid && std::isfinite(x) && std::isfinite(y) && std::isfinite(z) &&
                            GridSearch(grid, rd, x, y, z, &best);
      if (!searched) {
        for (int64_t j = 0; j < n; ++j) best.Offer(SquaredDistance(rd + 3 * j, x, y, z), j);
      }
      best.Write(od + i * k);
    }
  });
  return out.to(query.device());
}

}  // namespace

torch::Tensor KnnBruteForce(const torch::Tensor& query, const torch::Tensor& ref, int k) {
  return KnnSearch(query, ref, k, /*grid_search=*/false);
}

torch::Tensor Knn(const torch::Tensor& query, const torch::Tensor& ref, int k) {
  return KnnSearch(query, ref, k, /*grid_search=*/true);
}

WeightNetImpl::WeightNetImpl(int out) {
  l1 = register_module("l1", torch::nn::Linear(3, 8));
  l2 = register_module("l2", torch::nn::Linear(8, 8));
  l3 = register_module("l3", torch::nn::Linear(8, out));
}

torch::Tensor WeightNetImpl::forward(const torch::Tensor& rel) {
  return torch::relu(l3(torch::relu(l2(torch::relu(l1(rel))))));
}

PointConvImpl::PointConvImpl(int in, int out, int mid_channels) : mid(mid_channels) {
  weight = register_module("weight", WeightNet(mid));
  linear = register_module("linear", torch::nn::Linear(in * mid, out));
}

torch::Tensor PointConvImpl::forward(const torch::Tensor& feats, const torch::Tensor& rel) {
  const int64_t m = feats.size(0);
  const torch::Tensor w = weight(rel);                        // [M,K,mid]
  const torch::Tensor x = feats.transpose(1, 2).matmul(w);    // [M,C,mid]
  return linear(x.reshape({m, -1}) / static_cast<double>(feats.size(1)));
}

PcfBlockImpl::PcfBlockImpl(int in, int out, int mid, int num_heads, bool is_strided)
    : heads(num_heads), strided(is_strided) {
  const int c = out / 4;
  reduce = register_module("reduce", torch::nn::Linear(in, c));
  expand = register_module("expand", torch::nn::Linear(c, out));
  guide = register_module("guide", torch::nn::Linear(c, heads));
  pos = register_module("pos", torch::nn::Linear(3, heads));
  conv = register_module("conv", PointConv(c, c, mid));
  if (in != out) shortcut = register_module("shortcut", torch::nn::Linear(in, out));
}

torch::Tensor PcfBlockImpl::forward(const torch::Tensor& support, const torch::Tensor& nbr,
                                    const torch::Tensor& rel) {
  const int64_t m = nbr.size(0), k = nbr.size(1);
  const torch::Tensor r = Leaky(reduce(support));
  const int64_t c = r.size(1);
  const torch::Tensor g = Gather(r, nbr);                     // [M,K,c]
  const torch::Tensor self = strided ? std::get<0>(g.max(1)) : r;
  const torch::Tensor score = torch::sigmoid(guide(self.unsqueeze(1) - g) + pos(rel));  // [M,K,H]
  const torch::Tensor attended =
      (g.view({m, k, heads, c / heads}) * score.unsqueeze(-1)).view({m, k, c});
  const torch::Tensor y = expand(Leaky(conv(attended, rel)));
  torch::Tensor skip = strided ? std::get<0>(Gather(support, nbr).max(1)) : support;
  if (shortcut) skip = shortcut(skip);
  return Leaky(y + skip);
}

BackboneImpl::BackboneImpl(const TrackerConfig& cfg) : config(cfg) {
  const auto& ch = config.channels;
  const int num_levels = config.NumLevels();
  stem = register_module("stem", torch::nn::Linear(3, ch[0]));
  for (int l = 0; l < num_levels; ++l) {
    if (l > 0) {
      down.push_back(register_module("down" + std::to_string(l),
                                     PcfBlock(ch[l - 1], ch[l], config.weight_mid, config.pcf_heads, true)));
    }
    same.push_back(register_module("same" + std::to_string(l),
                                   PcfBlock(ch[l], ch[l], config.weight_mid, config.pcf_heads, false)));
    if (l + 1 < num_levels) {
      up.push_back(register_module("up" + std::to_string(l), PointConv(ch[l + 1], ch[l], config.weight_mid)));
      up_out.push_back(register_module("up_out" + std::to_string(l), torch::nn::Linear(ch[l], ch[l])));
    }
  }
}

FramePyramid BackboneImpl::Encode(const torch::Tensor& points, const torch::Tensor& colours,
                                  bool selective) {
  const int num_levels = config.NumLevels();
  FramePyramid p;
  p.points.push_back(points);
  for (int l = 1; l < num_levels; ++l) p.points.push_back(GridSubsample(p.points[l - 1], config.Voxel(l + 1)).points);
  p.enc.resize(num_levels);
  p.dec.resize(num_levels);
  p.touched.resize(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    const double voxel = config.Voxel(l + 1);
    torch::Tensor x;
    if (l == 0) {
      x = Leaky(stem(colours - 0.5));  // centred: colour contrast, not brightness
    } else {
      const torch::Tensor nbr = Knn(p.points[l], p.points[l - 1], config.k);
      x = down[l - 1](p.enc[l - 1], nbr, Relative(p.points[l - 1], nbr, p.points[l], voxel));
    }
    const torch::Tensor nbr = Knn(p.points[l], p.points[l], config.k);
    p.enc[l] = same[l](x, nbr, Relative(p.points[l], nbr, p.points[l], voxel));
    if (l + 1 < num_levels) p.knn_up.push_back(Knn(p.points[l], p.points[l + 1], config.k));
    p.touched[l].assign(p.points[l].size(0), 0);
  }
  p.dec[num_levels - 1] = p.enc[num_levels - 1];
  std::fill(p.touched[num_levels - 1].begin(), p.touched[num_levels - 1].end(), 1);
  for (int l = num_levels - 2; l >= 0; --l) {
    if (selective && l < 2) continue;
    const auto all = torch::arange(p.points[l].size(0), torch::TensorOptions().dtype(torch::kLong).device(points.device()));
    p.dec[l] = Decode(p, l, all);
  }
  return p;
}

torch::Tensor BackboneImpl::Decode(FramePyramid& p, int level, const torch::Tensor& idx) {
  if (p.dec[level].defined()) return p.dec[level].index_select(0, idx);
  const torch::Tensor idx_cpu = idx.to(torch::kCPU).contiguous();
  const int64_t* id = idx_cpu.data_ptr<int64_t>();
  for (int64_t i = 0; i < idx_cpu.numel(); ++i) p.touched[level][id[i]] = 1;
  const torch::Tensor nbr = p.knn_up[level].index_select(0, idx);
  const auto [unique, inverse] = UniqueInverse(nbr);
  const torch::Tensor coarse =
      Decode(p, level + 1, unique).index_select(0, inverse).view({nbr.size(0), nbr.size(1), -1});
  const torch::Tensor centre = p.points[level].index_select(0, idx);
  const torch::Tensor rel = Relative(p.points[level + 1], nbr, centre, config.Voxel(level + 2));
  return Leaky(up_out[level](up[level](coarse, rel)) + p.enc[level].index_select(0, idx));
}

QueryLevelImpl::QueryLevelImpl(const TrackerConfig& cfg, int channels, int lvl)
    : config(cfg), level(lvl) {
  const int d = config.query_dim, c = config.cost_dim, mid = config.weight_mid;
  query_conv = register_module("query_conv", PointConv(channels, d, mid));
  query_mlp = register_module("query_mlp", torch::nn::Linear(d, d));
  cost_q = register_module("cost_q", torch::nn::Linear(d, c));
  cost_p = register_module("cost_p", torch::nn::Linear(channels, c));
  cost_r = register_module("cost_r", torch::nn::Linear(3, c));
  cost_2 = register_module("cost_2", torch::nn::Linear(c, c));
  cost_weight = register_module("cost_weight", WeightNet(c));
  corr_p = register_module("corr_p", torch::nn::Linear(channels, c));
  cost_e = register_module("cost_e", torch::nn::Linear(4, c));
  corr_log_temp = register_parameter("corr_log_temp", torch::full({1}, std::log(10.0)));
  corr_gain = register_parameter("corr_gain", torch::zeros({1}));
  direct1 = register_module("direct1", torch::nn::Linear(c + d, d));
  direct2 = register_module("direct2", torch::nn::Linear(d, d));
  prior1 = register_module("fu_prior1", torch::nn::Linear(3 * config.motion_history, d));
  prior2 = register_module("fu_prior2", torch::nn::Linear(d, d));
  prior_norm = register_module("fu_prior_norm", torch::nn::GroupNorm(4, d));
  token_proj = register_module("fu_token_proj", torch::nn::Linear(c + d, d));
  query_proj = register_module("fu_query_proj", torch::nn::Linear(2 * d, d));
  fuse1 = register_module("fu_fuse1", torch::nn::Linear(d, d));
  fuse2 = register_module("fu_fuse2", torch::nn::Linear(d, d));
  token_e = register_parameter("fu_token_e", torch::randn({d}) * 0.02);
  token_query = register_parameter("fu_token_query", torch::randn({d}) * 0.02);
  for (int i = 0; i < config.fusion_layers; ++i) {
    const std::string s = std::to_string(i);
    ln_q.push_back(register_module("fu_ln_q" + s, torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}))));
    ln_kv.push_back(register_module("fu_ln_kv" + s, torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}))));
    ln_ff.push_back(register_module("fu_ln_ff" + s, torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}))));
    att_q.push_back(register_module("fu_att_q" + s, torch::nn::Linear(d, d)));
    att_kv.push_back(register_module("fu_att_kv" + s, torch::nn::Linear(d, 2 * d)));
    att_out.push_back(register_module("fu_att_out" + s, torch::nn::Linear(d, d)));
    ff1.push_back(register_module("fu_ff1" + s, torch::nn::Linear(d, 2 * d)));
    ff2.push_back(register_module("fu_ff2" + s, torch::nn::Linear(2 * d, d)));
  }
  flow1 = register_module("flow1", torch::nn::Linear(3 * d, d));
  flow2 = register_module("flow2", torch::nn::Linear(d, d));
  flow_out = register_module("flow_out", torch::nn::Linear(d, 3));
  occ1 = register_module("occ1", torch::nn::Linear(d, d / 2));
  occ2 = register_module("occ2", torch::nn::Linear(d / 2, 1));
}

TrackerNetImpl::TrackerNetImpl(const TrackerConfig& cfg) : config(cfg) {
  config.Validate();
  backbone = register_module("backbone", Backbone(config));
  for (int l = 0; l < config.NumLevels(); ++l) {
    levels.push_back(register_module("level" + std::to_string(l), QueryLevel(config, config.channels[l], l)));
  }
  InitWeights(*this);
  if (config.static_gate) {
    const RandomStateGuard keep_draws;
    const int d = config.query_dim;
    fu_gate1 = register_module("fu_gate1", torch::nn::Linear(2 * d + 4 + 3 * config.motion_history, d / 2));
    fu_gate2 = register_module("fu_gate2", torch::nn::Linear(d / 2, 1));
    {
      torch::NoGradGuard no_grad;
      for (auto* linear : {fu_gate1.get(), fu_gate2.get()}) {
        torch::nn::init::kaiming_normal_(linear->weight, 0.1, torch::kFanIn, torch::kLeakyReLU);
        linear->bias.zero_();
      }
    }
  }
  ring_size = 1;
  for (int o : config.memory_offsets) ring_size = std::max(ring_size, o + 1);
}

FramePyramid TrackerNetImpl::Encode(const torch::Tensor& points, const torch::Tensor& colours) {
  return backbone->Encode(points, colours, config.selective_decoding);
}

QueryState TrackerNetImpl::NewState(const torch::Tensor& positions) const {
  const int64_t m = positions.size(0);
  const auto options = positions.options();
  QueryState s;
  s.position = positions;
  s.motions = torch::zeros({m, config.motion_history, 3}, options);
  const int64_t width = config.query_dim + config.cost_dim;
  s.appearance0 = torch::zeros({m, config.NumLevels(), width}, options);
  s.ring = torch::zeros({m, ring_size, config.NumLevels(), width}, options);
  s.age = torch::zeros({m}, options.dtype(torch::kLong));
  return s;
}

StepOutput TrackerNetImpl::Step(FramePyramid& f0, FramePyramid& f1, const QueryState& s,
                                bool fusion, QueryState* next, bool apply_gate) {
  const int num_levels = config.NumLevels();
  const int64_t m = s.position.size(0);
  const int d = config.query_dim, k = config.k;
  const auto options = s.position.options();
  const torch::Tensor q = s.position;
  const torch::Tensor rows = torch::arange(m, options.dtype(torch::kLong));
  std::vector<torch::Tensor> current(num_levels);
  // What a level reads of the query at T, the same in every pass: its feature, its appearances
  // (with their validity) and the motion prior.
  std::vector<torch::Tensor> query_feature(num_levels), appearances(num_levels), appearance_keys(num_levels),
      appearance_valid(num_levels), prior(num_levels);
  StepOutput out;
  out.motion.resize(num_levels);
  out.occlusion.resize(num_levels);
  const torch::Tensor history = s.motions.reshape({m, -1}) / config.voxel_base;
  const torch::Tensor first = (s.age == 0).unsqueeze(1);
  for (int l = num_levels - 1; l >= 0; --l) {
    QueryLevelImpl& lev = *levels[l];
    const double voxel = config.Voxel(l + 1);
    const int64_t channels = config.channels[l];
    // Query appearance at T: PointConv over its neighbours in p_T(l), then an MLP.
    const torch::Tensor nbr0 = Knn(q, f0.points[l], k);
    const auto [u0, inv0] = UniqueInverse(nbr0);
    const torch::Tensor feats0 = backbone->Decode(f0, l, u0).index_select(0, inv0).view({m, k, channels});
    const torch::Tensor rel0 = Relative(f0.points[l], nbr0, q, voxel);
    const torch::Tensor fq = Leaky(lev.query_mlp(Leaky(lev.query_conv(feats0, rel0))));
    // Correlation key: f^D interpolated at q (inverse distance over its neighbours), projected
    // and normalised; the same projection is applied to the neighbours in T+1.
    const torch::Tensor idw = 1.0 / (rel0.norm(2, 2, true) + 1e-2);                // [M,K,1]
    const torch::Tensor interp = (feats0 * idw).sum(1) / idw.sum(1);               // [M,C_l]
    const torch::Tensor key = torch::nn::functional::normalize(
        lev.corr_p(interp), torch::nn::functional::NormalizeFuncOptions().dim(-1));
    current[l] = torch::cat({fq, key}, 1);
    // Appearances: {t0, T-6, T-2, T}, clipped to t0 and deduplicated through the mask.
    torch::Tensor slots = current[l].unsqueeze(1);
    torch::Tensor valid = torch::ones({m, 1}, options.dtype(torch::kBool));
    if (fusion && config.multi_appearance) {
      std::vector<torch::Tensor> list = {torch::where(first, current[l], s.appearance0.select(1, l))};
      std::vector<torch::Tensor> masks = {torch::ones({m}, options.dtype(torch::kBool))};
      for (int o : config.memory_offsets) {
        const torch::Tensor slot = torch::remainder(s.age - o, ring_size);
        list.push_back(s.ring.index({rows, slot, l}));
        masks.push_back(s.age > o);
      }
      list.push_back(current[l]);
      masks.push_back(s.age > 0);
      slots = torch::stack(list, 1);
      valid = torch::stack(masks, 1);
    }
    query_feature[l] = fq;
    appearance_keys[l] = slots.slice(2, d);
    appearances[l] = slots.slice(2, 0, d);
    appearance_valid[l] = valid;
    if (fusion) {
      prior[l] = config.use_motion_prior ? lev.prior_norm(lev.prior2(Leaky(lev.prior1(history))))
                                         : torch::zeros({m, d}, options);
    }
  }
  torch::Tensor start = torch::zeros({m, 3}, options);  // the motion a pass starts from
  for (int pass = 0; pass < config.refine_iterations; ++pass) {
    if (pass > 0) start = out.motion[0].detach();
    torch::Tensor motion_up = start;
    torch::Tensor head_up = torch::zeros({m, d}, options);
    for (int l = num_levels - 1; l >= 0; --l) {
      QueryLevelImpl& lev = *levels[l];
      const double voxel = config.Voxel(l + 1);
      const int64_t channels = config.channels[l];
      const torch::Tensor& fq = query_feature[l];
      const torch::Tensor& slots = appearances[l];
      const torch::Tensor& slot_keys = appearance_keys[l];
      // Cost volume per appearance around the warped query in p_{T+1}(l).
      const torch::Tensor warped = q + motion_up;
      const torch::Tensor nbr1 = Knn(warped, f1.points[l], k);
      const auto [u1, inv1] = UniqueInverse(nbr1);
      const torch::Tensor feats1 = backbone->Decode(f1, l, u1).index_select(0, inv1).view({m, k, channels});
      const torch::Tensor rel1 = Relative(f1.points[l], nbr1, warped, voxel);
      const torch::Tensor h = Leaky(lev.cost_q(slots).unsqueeze(2) + (lev.cost_p(feats1) + lev.cost_r(rel1)).unsqueeze(1));
      torch::Tensor matched;  // [M,3] expected rel of the current appearance (voxel units)
      torch::Tensor cost = (Leaky(lev.cost_2(h)) * lev.cost_weight(rel1).unsqueeze(1)).sum(2) / static_cast<double>(k);
      {
        const torch::Tensor keys1 = torch::nn::functional::normalize(
            lev.corr_p(feats1), torch::nn::functional::NormalizeFuncOptions().dim(-1));  // [M,K,C]
        const torch::Tensor corr = torch::einsum("mac,mkc->mak", {slot_keys, keys1}) * lev.corr_log_temp.exp();
        const torch::Tensor att = torch::softmax(corr, -1);                    // [M,A,K]
        const torch::Tensor expected = torch::einsum("mak,mkx->max", {att, rel1});  // [M,A,3]
        cost = cost + lev.cost_e(torch::cat({expected, std::get<0>(att.max(-1, true))}, -1));
        matched = expected.select(1, expected.size(1) - 1);
      }
      const int64_t a = slots.size(1);
      torch::Tensor chat = Leaky(lev.direct2(Leaky(lev.direct1(torch::cat({cost.select(1, a - 1), fq}, 1)))));
      if (fusion) {
        const torch::Tensor& phi = prior[l];
        torch::Tensor tokens = lev.token_proj(torch::cat({cost, slots}, 2));
        tokens = torch::cat({tokens, lev.token_e.view({1, 1, d}).expand({m, 1, d})}, 1);
        const torch::Tensor mask =
            torch::cat({appearance_valid[l], torch::ones({m, 1}, options.dtype(torch::kBool))}, 1);
        const int heads = config.fusion_heads, dh = d / heads;
        torch::Tensor x = lev.query_proj(torch::cat({phi, lev.token_query.view({1, d}).expand({m, d})}, 1));
        for (int i = 0; i < config.fusion_layers; ++i) {
          const torch::Tensor qh = lev.att_q[i](lev.ln_q[i](x)).view({m, heads, dh});
          const torch::Tensor kv = lev.att_kv[i](lev.ln_kv[i](tokens)).view({m, a + 1, 2, heads, dh});
          torch::Tensor scores = torch::einsum("mhd,mahd->mha", {qh, kv.select(2, 0)}) / std::sqrt(static_cast<double>(dh));
          scores = scores.masked_fill(mask.logical_not().unsqueeze(1), -1e9);
          const torch::Tensor att = torch::softmax(scores, -1);
          x = x + lev.att_out[i](torch::einsum("mha,mahd->mhd", {att, kv.select(2, 1)}).reshape({m, d}));
          x = x + lev.ff2[i](Leaky(lev.ff1[i](lev.ln_ff[i](x))));
        }
        chat = chat + lev.fuse2(Leaky(lev.fuse1(x + phi)));
      }
      // Flow head: residual on the level l+1 motion; occlusion logit.
      const torch::Tensor head = Leaky(lev.flow2(Leaky(lev.flow1(torch::cat({chat, head_up, fq}, 1)))));
      const torch::Tensor motion = motion_up + (lev.flow_out(head) + lev.corr_gain * matched) * voxel;
      out.motion[l] = motion;
      out.occlusion[l] = lev.occ2(Leaky(lev.occ1(chat))).squeeze(-1);
      if (l == 0 && fusion && fu_gate1) {
        // What the gate reads: the fused cost features, the flow head's features, the motion and
        // the occlusion logit just predicted (in the last pass), and the motions applied in the
        // last frames (zero for a query it has held).
        const torch::Tensor in =
            torch::cat({chat, head, motion / config.voxel_base, out.occlusion[0].unsqueeze(1), history}, 1).detach();
        out.moving = fu_gate2(Leaky(fu_gate1(in))).squeeze(-1);
      }
      motion_up = motion;
      head_up = head;
    }
  }
  if (next) {
    const torch::Tensor appearance = torch::stack(current, 1);  // [M,L,D]
    torch::Tensor applied = out.motion[0].detach();
    if (apply_gate && out.moving.defined()) applied = applied * (out.moving.detach() > 0).unsqueeze(1).to(applied.dtype());
    next->position = q + applied;
    next->motions = torch::cat({s.motions.slice(1, 1), applied.unsqueeze(1)}, 1);
    next->appearance0 = torch::where(first.unsqueeze(2), appearance, s.appearance0);
    next->ring = s.ring.index_put({rows, torch::remainder(s.age, ring_size)}, appearance);
    next->age = s.age + 1;
  }
  return out;
}

std::vector<torch::Tensor> TrackerNetImpl::BackboneParameters() {
  std::vector<torch::Tensor> params;
  for (const auto& item : named_parameters()) {
    if (item.key().rfind("backbone.", 0) == 0) params.push_back(item.value());
  }
  return params;
}

std::vector<torch::Tensor> TrackerNetImpl::FusionParameters() {
  std::vector<torch::Tensor> params;
  for (const auto& item : named_parameters()) {
    if (item.key().find(".fu_") != std::string::npos) params.push_back(item.value());
  }
  return params;
}

std::vector<torch::Tensor> TrackerNetImpl::HeadParameters() {
  std::vector<torch::Tensor> params;
  for (const auto& item : named_parameters()) {
    if (item.key().rfind("backbone.", 0) != 0 && item.key().find(".fu_") == std::string::npos) {
      params.push_back(item.value());
    }
  }
  return params;
}

std::vector<double> CompressionRatios(const FramePyramid& pyramid) {
  std::vector<double> ratios;
  for (const auto& touched : pyramid.touched) {
    const double count = static_cast<double>(std::count(touched.begin(), touched.end(), 1));
    ratios.push_back(count > 0 ? static_cast<double>(touched.size()) / count : 0.0);
  }
  return ratios;
}

}  // namespace lt3d::tracker

// The process placement of data-parallel training (from the environment) and its collectives: c10d
// ProcessGroupGloo over a TCPStore rendezvous, both from this LibTorch build (libtorch_cpu).
#include "tracker/distributed.h"

#include <cstdlib>

#include <fmt/format.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "core/error.h"
#include "tracker/internal.h"

namespace lt3d::tracker {
namespace {

int ParseInt(const char* name, const std::string& text, int min, int max) {
  size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  LT3D_CHECK_INPUT(used == text.size() && !text.empty() && value >= min && value <= max, InvalidArgument,
                   "distributed training: {}='{}' is not an integer in [{}, {}]", name, text, min, max);
  return static_cast<int>(value);
}

// The first line of an exception's message (c10::Error without its backtrace).
std::string FirstLine(const std::exception& e) {
  const auto* c10_error = dynamic_cast<const c10::Error*>(&e);
  std::string text = c10_error ? c10_error->what_without_backtrace() : e.what();
  return text.substr(0, text.find('\n'));
}

}  // namespace

std::string FirstSlurmHost(const std::string& nodelist) {
  std::string host;
  int depth = 0;
  bool in_first_value = false;  // inside brackets, still reading their first value
  for (char ch : nodelist) {
    if (depth == 0 && ch == ',') break;
    if (ch == '[') {
      LT3D_CHECK_INPUT(depth == 0, InvalidArgument, "Slurm node list '{}': nested brackets", nodelist);
      depth = 1;
      in_first_value = true;
    } else if (ch == ']') {
      LT3D_CHECK_INPUT(depth == 1, InvalidArgument, "Slurm node list '{}': ']' without '['", nodelist);
      depth = 0;
    } else if (depth == 1) {
      if (ch == ',' || ch == '-') in_first_value = false;
      if (in_first_value) host += ch;
    } else {
      host += ch;
    }
  }
  LT3D_CHECK_INPUT(depth == 0, InvalidArgument, "Slurm node list '{}': '[' without ']'", nodelist);
  LT3D_CHECK_INPUT(!host.empty(), InvalidArgument, "Slurm node list '{}': no host", nodelist);
  return host;
}

DistributedEnv ReadDistributedEnv(const std::function<const char*(const char*)>& getenv) {
  auto get = [&](const char* name) -> std::string {
    const char* value = getenv ? getenv(name) : std::getenv(name);
    return value ? value : "";
  };
  auto require = [&](const char* name, const char* because) {
    const std::string value = get(name);
    LT3D_CHECK_INPUT(!value.empty(), InvalidArgument, "distributed training: {} is not set ({})", name, because);
    return value;
  };
  DistributedEnv env;
  if (!get("RANK").empty() || !get("WORLD_SIZE").empty()) {
    const char* because = "a torchrun-style launch sets RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT";
    env.world_size = ParseInt("WORLD_SIZE", require("WORLD_SIZE", because), 1, 1 << 20);
    env.rank = ParseInt("RANK", require("RANK", because), 0, env.world_size - 1);
    env.source = "torchrun";
    if (env.world_size > 1) {
      env.master_addr = require("MASTER_ADDR", because);
      env.master_port = ParseInt("MASTER_PORT", require("MASTER_PORT", because), 1, 65535);
    }
    return env;
  }
  if (!get("SLURM_STEP_ID").empty() && !get("SLURM_NTASKS").empty()) {
    const char* because = "srun sets it for every task";
    env.world_size = ParseInt("SLURM_NTASKS", get("SLURM_NTASKS"), 1, 1 << 20);
    env.rank = ParseInt("SLURM_PROCID", require("SLURM_PROCID", because), 0, env.world_size - 1);
    env.source = "slurm";
    if (env.world_size > 1) {
      env.master_addr = get("MASTER_ADDR");
      if (env.master_addr.empty()) {
        const std::string step_nodes = get("SLURM_STEP_NODELIST");
        env.master_addr = FirstSlurmHost(step_nodes.empty() ? require("SLURM_JOB_NODELIST", because) : step_nodes);
      }
      const std::string port = get("MASTER_PORT");
      env.master_port = port.empty()
                            ? kSlurmPortBase + ParseInt("SLURM_JOB_ID", require("SLURM_JOB_ID", because), 0, 1 << 30) %
                                                   kSlurmPortSpread
                            : ParseInt("MASTER_PORT", port, 1, 65535);
    }
  }
  return env;
}

struct DataParallel::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

DataParallel::DataParallel(const DistributedEnv& env, std::chrono::seconds timeout)
    : env_(env), timeout_(timeout), impl_(std::make_unique<Impl>()) {
  LT3D_ASSERT(env.Active());
  const char* stage = "the TCPStore";
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<uint16_t>(env.master_port);
    store_options.isServer = env.rank == 0;
    store_options.numWorkers = static_cast<size_t>(env.world_size);
    store_options.waitWorkers = true;
    store_options.timeout = timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, store_options);
    stage = "connecting the gloo process group";
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    const char* interface = std::getenv("GLOO_SOCKET_IFNAME");  // as torch.distributed reads it
    options->devices.push_back(interface ? c10d::ProcessGroupGloo::createDeviceForInterface(interface)
                                         : c10d::ProcessGroupGloo::createDefaultDevice());
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, env.rank, env.world_size, options);
  } catch (const std::exception& e) {
    throw Error(fmt::format("train: rank {} of {}: the rendezvous at {}:{} ({} variables) failed within --dist-timeout "
                            "{} s ({}: {})",
                            env.rank, env.world_size, env.master_addr, env.master_port, env.source, timeout.count(),
                            stage, FirstLine(e)));
  }
}

DataParallel::~DataParallel() = default;

namespace {

// One flat float tensor of `tensors`, and the copy back.
torch::Tensor Flatten(const std::vector<torch::Tensor>& tensors) {
  std::vector<torch::Tensor> flat;
  for (const auto& t : tensors) flat.push_back(t.detach().reshape({-1}));
  return torch::cat(flat).contiguous();
}

void Unflatten(const torch::Tensor& flat, std::vector<torch::Tensor>& tensors) {
  torch::NoGradGuard no_grad;
  int64_t offset = 0;
  for (auto& t : tensors) {
    t.copy_(flat.slice(0, offset, offset + t.numel()).view_as(t));
    offset += t.numel();
  }
}

// Starts one collective and waits for it; a failure becomes one line naming who and what.
void RunCollective(const DistributedEnv& env, std::chrono::seconds timeout, const std::string& what,
                   const std::function<c10::intrusive_ptr<c10d::Work>()>& start) {
  try {
    start()->wait();
  } catch (const std::exception& e) {
    const std::string peer = env.world_size == 2 ? fmt::format("rank {}", 1 - env.rank) : "another rank";
    throw Error(fmt::format("train: rank {} of {}: {} failed: {} died or did not answer within --dist-timeout {} s ({})",
                            env.rank, env.world_size, what, peer, timeout.count(), FirstLine(e)));
  }
}

}  // namespace

void DataParallel::Broadcast(std::vector<torch::Tensor>& tensors, const std::string& what) {
  std::vector<torch::Tensor> buffer = {Flatten(tensors)};
  c10d::BroadcastOptions options;
  options.rootRank = 0;
  RunCollective(env_, timeout_, what, [&] { return impl_->group->broadcast(buffer, options); });
  Unflatten(buffer[0], tensors);
}

void DataParallel::SumInPlace(torch::Tensor& tensor, const std::string& what) {
  std::vector<torch::Tensor> buffer = {tensor.contiguous()};
  RunCollective(env_, timeout_, what, [&] { return impl_->group->allreduce(buffer); });
  if (!buffer[0].is_same(tensor)) tensor.copy_(buffer[0]);
}

void DataParallel::SumGradients(const std::vector<torch::Tensor>& params, const std::string& what) {
  std::vector<torch::Tensor> grads;
  torch::Tensor defined = torch::zeros({static_cast<int64_t>(params.size())});
  for (size_t i = 0; i < params.size(); ++i) {
    const torch::Tensor& g = params[i].grad();
    grads.push_back(g.defined() ? g : torch::zeros_like(params[i]));
    defined[static_cast<int64_t>(i)] = g.defined() ? 1.0 : 0.0;
  }
  grads.push_back(defined);
  torch::Tensor flat = Flatten(grads);
  SumInPlace(flat, what);
  int64_t offset = 0;
  const int64_t flags = flat.numel() - static_cast<int64_t>(params.size());
  for (size_t i = 0; i < params.size(); ++i) {
    torch::Tensor p = params[i];
    const torch::Tensor sum = flat.slice(0, offset, offset + p.numel()).view_as(p);
    offset += p.numel();
    if (flat[flags + static_cast<int64_t>(i)].item<float>() == 0) continue;
    if (p.grad().defined()) {
      p.mutable_grad().copy_(sum);
    } else {
      p.mutable_grad() = sum.clone();
    }
  }
}

}  // namespace lt3d::tracker

// softarm.ReachEnv and softarm.VectorReachEnv over env::BatchedReachEnv
// (libs/python/bindings.h; the Gymnasium-style spaces are added in softarm/__init__.py).
//
// ReachEnv is one env of a batch of one, stepped the Gymnasium way: reset(seed=) starts
// a new stream, step() returns (obs, reward, terminated, truncated, info), and the caller
// resets after an episode ends (reset() then draws the next episode exactly as the C++
// env's ResetFinished() does). VectorReachEnv steps n envs per call and resets the envs
// whose episode ended in the same call (Gymnasium's same-step autoreset; the C++
// Step() + ResetFinished() of every rollout worker), returning their last observation in
// info["final_obs"] with the mask info["_final_obs"]. Both refuse non-finite actions
// (ValueError) instead of applying them as 0.
#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "libs/env/env_settings.h"
#include "libs/env/observation.h"
#include "libs/env/reach_env.h"
#include "libs/python/bindings.h"

namespace softarm::python {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Whether no value is NaN or infinite: an exponent of all ones, tested on the bits so that
// the loop vectorises (a float compare reduction does not without -ffast-math).
bool AllFinite(const float* v, std::size_t n) {
  std::uint32_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, v + i, sizeof(bits));
    bad |= static_cast<std::uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return bad == 0;
}

// Bounds of each observation row, from the blocks' definitions (observation.h).
std::pair<std::vector<float>, std::vector<float>> ObservationBounds(
    const env::ObservationLayout& layout) {
  std::vector<float> low, high;
  const float inf = std::numeric_limits<float>::infinity();
  for (env::ObsBlock b : layout.blocks) {
    const bool bounded = b == env::ObsBlock::kPreviousAction || b == env::ObsBlock::kLengths ||
                         b == env::ObsBlock::kErrorFine;
    for (int i = 0; i < env::BlockSize(b); ++i) {
      low.push_back(bounded ? -1.0f : -inf);
      high.push_back(bounded ? 1.0f : inf);
    }
  }
  return {low, high};
}

std::vector<std::string> BlockNames(const env::ObservationLayout& layout) {
  std::vector<std::string> names;
  for (env::ObsBlock b : layout.blocks) names.emplace_back(env::BlockName(b));
  return names;
}

// What both classes share: the settings, the seed and the batch.
class EnvBase {
 public:
  EnvBase(const py::object& config, int num_envs, const std::optional<std::uint64_t>& seed) {
    const Config c = ToConfig(config);
    settings_ = c.run.trainer.env;
    seed_ = seed.value_or(c.run.trainer.rollout.seed);
    if (num_envs < 1)
      throw py::value_error("num_envs: must be >= 1, got " + std::to_string(num_envs));
    num_envs_ = num_envs;
    Rebuild();
  }

  // Held by every call that touches the batch: a step runs with the GIL released, so
  // another Python thread may call in meanwhile; it waits instead of racing.
  [[nodiscard]] std::unique_lock<std::recursive_mutex> Lock() const {
    return std::unique_lock<std::recursive_mutex>(mutex_);
  }

  int num_envs() const { return num_envs_; }
  int obs_dim() const { return env_->obs_dim(); }
  std::uint64_t seed() const { return seed_; }
  const env::BatchedReachEnv& env() const { return *env_; }
  const env::EnvSettings& settings() const { return settings_; }

  // A new batch from `seed`: every env's stream starts over, as a new C++ env would.
  void Reseed(std::uint64_t seed) {
    const auto lock = Lock();
    seed_ = seed;
    Rebuild();
  }

  DoubleArray PerEnv3(Eigen::Vector3d (env::BatchedReachEnv::*get)(int) const) const {
    const auto lock = Lock();
    DoubleArray out({static_cast<py::ssize_t>(num_envs_), py::ssize_t{3}});
    for (int i = 0; i < num_envs_; ++i) {
      const Eigen::Vector3d v = (env_.get()->*get)(i);
      std::memcpy(out.mutable_data() + i * 3, v.data(), 3 * sizeof(double));
    }
    return out;
  }
  py::array_t<double> Distances() const {
    const auto lock = Lock();
    py::array_t<double> out(static_cast<py::ssize_t>(num_envs_));
    std::memcpy(out.mutable_data(), env_->distances().data(), num_envs_ * sizeof(double));
    return out;
  }
  DoubleArray Lengths() const {
    const auto lock = Lock();
    DoubleArray out({static_cast<py::ssize_t>(num_envs_), py::ssize_t{6}});
    for (int i = 0; i < num_envs_; ++i) {
      const arm::Lengths l = env_->lengths(i);
      std::memcpy(out.mutable_data() + i * 6, l.data(), 6 * sizeof(double));
    }
    return out;
  }

  FloatArray Observations(std::span<const float> rows) const {
    const auto lock = Lock();
    FloatArray out({static_cast<py::ssize_t>(num_envs_), static_cast<py::ssize_t>(obs_dim())});
    std::memcpy(out.mutable_data(), rows.data(), rows.size() * sizeof(float));
    return out;
  }

  // Applies reset options: {"target": (n, 3) or (3,), "lengths": (n, 6) or (6,)}.
  void ApplyOptions(const py::object& options) {
    const auto lock = Lock();
    if (options.is_none()) return;
    if (!py::isinstance<py::dict>(options))
      throw py::type_error("options: expected a dict or None");
    const py::dict d = options.cast<py::dict>();
    for (const auto& [key, value] : d) {
      const std::string k = py::str(key).cast<std::string>();
      if (k != "target" && k != "lengths") {
        throw py::value_error("options: unknown key '" + k + "' (target, lengths)");
      }
    }
    if (!d.contains("target")) {
      if (d.contains("lengths")) throw py::value_error("options: lengths needs a target");
      return;
    }
    const DoubleArray target = d["target"].cast<DoubleArray>();
    const std::vector<double> t = PerEnvRows(target, 3, "options['target']");
    if (d.contains("lengths")) {
      const DoubleArray lengths = d["lengths"].cast<DoubleArray>();
      const std::vector<double> l = PerEnvRows(lengths, 6, "options['lengths']");
      for (int i = 0; i < num_envs_; ++i) {
        env_->ResetTo(i, Eigen::Map<const arm::Lengths>(l.data() + i * 6),
                      Eigen::Map<const Eigen::Vector3d>(t.data() + i * 3));
      }
    } else {
      for (int i = 0; i < num_envs_; ++i) {
        env_->Reset(i, Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(t.data() + i * 3)));
      }
    }
  }

 protected:
  // (width,) broadcast to every env or (num_envs, width), finite.
  std::vector<double> PerEnvRows(const DoubleArray& a, int width, const char* what) const {
    std::vector<double> rows(static_cast<std::size_t>(num_envs_) * width);
    if (a.ndim() == 1 && a.shape(0) == width) {
      for (int i = 0; i < num_envs_; ++i)
        std::memcpy(&rows[i * width], a.data(), width * sizeof(double));
    } else if (a.ndim() == 2 && a.shape(0) == num_envs_ && a.shape(1) == width) {
      std::memcpy(rows.data(), a.data(), rows.size() * sizeof(double));
    } else {
      throw py::value_error(std::string(what) + ": expected shape (" + std::to_string(width) +
                            ",) or (" + std::to_string(num_envs_) + ", " + std::to_string(width) +
                            "), got " + ShapeText(a));
    }
    CheckFinite(rows.data(), rows.size(), what);
    return rows;
  }

  std::unique_ptr<env::BatchedReachEnv> env_;

 private:
  mutable std::recursive_mutex mutex_;
  void Rebuild() {
    try {
      env_ = std::make_unique<env::BatchedReachEnv>(settings_, num_envs_, seed_);
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError(e.what());
    }
  }

  env::EnvSettings settings_;
  int num_envs_ = 1;
  std::uint64_t seed_ = 1;
};

class ReachEnv : public EnvBase {
 public:
  ReachEnv(const py::object& config, const std::optional<std::uint64_t>& seed)
      : EnvBase(config, 1, seed) {}

  py::tuple Reset(const std::optional<std::uint64_t>& seed, const py::object& options) {
    const auto lock = Lock();
    if (seed) {
      Reseed(*seed);  // the constructor has drawn the first episode
    } else if (!fresh_) {
      env_->Reset(0);
    }
    fresh_ = false;
    ApplyOptions(options);
    return py::make_tuple(Observation(env_->observations()), ResetInfo());
  }

  py::tuple Step(const FloatArray& action) {
    if (action.ndim() != 1 || action.shape(0) != env::kActionDim) {
      throw py::value_error("action: expected shape (6,), got " + ShapeText(action));
    }
    CheckFinite(action.data(), env::kActionDim, "action");
    const auto lock = Lock();
    env_->Step(std::span<const float>(action.data(), env::kActionDim));
    fresh_ = false;
    const double distance = env_->distances()[0];
    py::dict info;
    info["distance_mm"] = distance;
    info["is_success"] = distance <= settings().reward.success_threshold_mm;
    return py::make_tuple(
        Observation(env_->next_observations()), static_cast<double>(env_->rewards()[0]),
        static_cast<bool>(env_->terminated()[0]), static_cast<bool>(env_->truncated()[0]), info);
  }

 private:
  py::array_t<float> Observation(std::span<const float> row) const {
    py::array_t<float> out(static_cast<py::ssize_t>(row.size()));
    std::memcpy(out.mutable_data(), row.data(), row.size() * sizeof(float));
    return out;
  }
  py::dict ResetInfo() const {
    py::dict info;
    const Eigen::Vector3d t = env_->target(0);
    const Eigen::Vector3d p = env_->tip(0);
    info["target"] = py::make_tuple(t.x(), t.y(), t.z());
    info["tip"] = py::make_tuple(p.x(), p.y(), p.z());
    info["distance_mm"] = (t - p).norm();
    info["episode"] = env_->episode_index(0);
    return info;
  }

  // The constructor drew the first episode; the first reset() without a seed keeps it,
  // so that ReachEnv(seed=s).reset() and reset(seed=s) give the same episode.
  bool fresh_ = true;
};

class VectorReachEnv : public EnvBase {
 public:
  VectorReachEnv(int num_envs, const py::object& config, const std::optional<std::uint64_t>& seed)
      : EnvBase(config, num_envs, seed) {}

  py::tuple Reset(const std::optional<std::uint64_t>& seed, const py::object& options) {
    const auto lock = Lock();
    if (seed) {
      Reseed(*seed);
    } else if (!fresh_) {
      env_->ResetAll();
    }
    fresh_ = false;
    ApplyOptions(options);
    return py::make_tuple(Observations(env_->observations()), py::dict());
  }

  py::tuple Step(const FloatArray& actions) {
    const int n = num_envs();
    if (actions.ndim() != 2 || actions.shape(0) != n || actions.shape(1) != env::kActionDim) {
      throw py::value_error("actions: expected shape (" + std::to_string(n) + ", 6), got " +
                            ShapeText(actions));
    }
    const std::size_t d = static_cast<std::size_t>(obs_dim());
    FloatArray obs({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(d)});
    FloatArray final_obs({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(d)});
    py::array_t<float> rewards(n);
    py::array_t<bool> terminated(n), truncated(n), done(n);
    bool any_nonfinite = false;
    {
      float* o = obs.mutable_data();
      float* f = final_obs.mutable_data();
      float* r = rewards.mutable_data();
      bool* te = terminated.mutable_data();
      bool* tr = truncated.mutable_data();
      bool* dn = done.mutable_data();
      const float* a = actions.data();
      py::gil_scoped_release release;
      const auto lock = Lock();
      const bool all = AllFinite(a, static_cast<std::size_t>(n) * env::kActionDim);
      any_nonfinite = !all;
      if (all) {
        env_->Step(std::span<const float>(a, static_cast<std::size_t>(n) * env::kActionDim));
        std::memcpy(f, env_->next_observations().data(), n * d * sizeof(float));
        std::memcpy(r, env_->rewards().data(), n * sizeof(float));
        // The env's flags are 0 or 1, which is numpy's bool.
        static_assert(sizeof(bool) == sizeof(std::uint8_t));
        const std::uint8_t* t0 = env_->terminated().data();
        const std::uint8_t* t1 = env_->truncated().data();
        std::memcpy(te, t0, n);
        std::memcpy(tr, t1, n);
        std::uint8_t* d8 = reinterpret_cast<std::uint8_t*>(dn);
        for (int i = 0; i < n; ++i) d8[i] = t0[i] | t1[i];
        env_->ResetFinished();
        std::memcpy(o, env_->observations().data(), n * d * sizeof(float));
      }
    }
    fresh_ = false;
    if (any_nonfinite) CheckFinite(actions.data(), static_cast<std::size_t>(n) * 6, "actions");
    py::dict info;
    info["final_obs"] = final_obs;
    info["_final_obs"] = done;
    return py::make_tuple(obs, rewards, terminated, truncated, info);
  }

 private:
  bool fresh_ = true;
};

template <typename Class>
void BindCommon(Class& c) {
  using E = typename Class::type;
  c.def_property_readonly("num_envs", &E::num_envs)
      .def_property_readonly("obs_dim", &E::obs_dim)
      .def_property_readonly("seed", &E::seed, "The seed of the current stream.")
      .def_property_readonly("max_steps", [](const E& e) { return e.settings().max_steps; })
      .def_property_readonly("success_threshold_mm",
                             [](const E& e) { return e.settings().reward.success_threshold_mm; })
      .def_property_readonly(
          "observation_blocks", [](const E& e) { return BlockNames(e.settings().observation); },
          "The observation's blocks in order (observation.h).")
      .def_property_readonly("_observation_bounds",
                             [](const E& e) { return ObservationBounds(e.settings().observation); })
      .def_property_readonly("arm", [](const E& e) { return MakeArm(e.settings().arm); })
      .def_property_readonly(
          "tip", [](const E& e) { return e.PerEnv3(&env::BatchedReachEnv::tip); },
          "(num_envs, 3) tip positions now, mm.")
      .def_property_readonly(
          "target", [](const E& e) { return e.PerEnv3(&env::BatchedReachEnv::target); },
          "(num_envs, 3) targets now, mm.")
      .def_property_readonly("lengths", &E::Lengths, "(num_envs, 6) chamber lengths now, mm.")
      .def_property_readonly("distances", &E::Distances,
                             "(num_envs,) tip-to-target distance after the last step, mm.")
      .def_property_readonly(
          "observations", [](const E& e) { return e.Observations(e.env().observations()); },
          "(num_envs, obs_dim): the state each env is in now.");
}

}  // namespace

void BindEnv(py::module_& m) {
  py::class_<ReachEnv> reach(m, "_ReachEnv");
  reach
      .def(py::init<const py::object&, const std::optional<std::uint64_t>&>(),
           py::arg("config") = py::none(), py::arg("seed") = py::none())
      .def("reset", &ReachEnv::Reset, py::kw_only(), py::arg("seed") = py::none(),
           py::arg("options") = py::none())
      .def("step", &ReachEnv::Step, py::arg("action"));
  BindCommon(reach);
  py::class_<VectorReachEnv> vec(m, "_VectorReachEnv");
  vec.def(py::init<int, const py::object&, const std::optional<std::uint64_t>&>(),
          py::arg("num_envs"), py::arg("config") = py::none(), py::arg("seed") = py::none())
      .def("reset", &VectorReachEnv::Reset, py::kw_only(), py::arg("seed") = py::none(),
           py::arg("options") = py::none())
      .def("step", &VectorReachEnv::Step, py::arg("actions"));
  BindCommon(vec);
}

}  // namespace softarm::python

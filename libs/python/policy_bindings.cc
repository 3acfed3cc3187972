// softarm.Policy (a policy file: its actor, environment and report), softarm.play (the
// schedule of `softarm play`) and softarm.evaluate (the evaluator's suite)
// (libs/python/bindings.h).
#include <pybind11/stl.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"
#include "libs/env/observation.h"
#include "libs/env/tasks.h"
#include "libs/eval/evaluation.h"
#include "libs/eval/reports_codec.h"
#include "libs/nn/mlp.h"
#include "libs/policy/policy_controller.h"
#include "libs/policy/policy_file.h"
#include "libs/python/bindings.h"

namespace softarm::python {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

class Policy {
 public:
  static Policy Load(const std::string& path) {
    if (!std::filesystem::exists(path)) throw FileMissing(path + ": no such file");
    util::Result<policy::LoadedPolicy> loaded = policy::LoadPolicyFile(path);
    if (!loaded.ok()) throw FileError(loaded.error().message());
    return Policy(std::move(loaded).value(), path);
  }

  const policy::LoadedPolicy& loaded() const { return *loaded_; }
  const std::string& path() const { return path_; }
  int obs_dim() const { return loaded_->actor.input_size(); }

  // The actor's deterministic action for each observation: (..., obs_dim) -> (..., 6),
  // the forward pass of policy::PolicyController (fp32 workspace).
  py::array_t<float> Act(const FloatArray& obs) {
    py::ssize_t rows = 0;
    std::vector<py::ssize_t> shape = BatchShape(obs, obs_dim(), "obs", &rows);
    CheckFinite(obs.data(), static_cast<std::size_t>(rows) * obs_dim(), "obs");
    shape.push_back(env::kActionDim);
    py::array_t<float> out(shape);
    if (rows == 0) return out;
    float* o = out.mutable_data();
    const float* in = obs.data();
    {
      py::gil_scoped_release release;
      // Another Python thread may call act() on this policy meanwhile: it waits.
      const std::lock_guard<std::mutex> lock(*mutex_);
      const int n = static_cast<int>(rows);
      if (ws_->max_batch() < n) *ws_ = nn::MlpWorkspace(loaded_->actor, n);
      const nn::ConstMatrixView y =
          loaded_->actor.Forward(nn::ConstMatrixView(in, obs_dim(), n), ws_.get());
      for (int e = 0; e < n; ++e) {
        for (int k = 0; k < env::kActionDim; ++k) o[e * env::kActionDim + k] = y(k, e);
      }
    }
    return out;
  }

  // BuildObservation() of this policy's layout, batched over the leading dimensions.
  py::array_t<float> Observation(const DoubleArray& target, const DoubleArray& tip,
                                 const py::object& previous_action, const py::object& lengths,
                                 const py::object& target_velocity) const {
    py::ssize_t rows = 0;
    std::vector<py::ssize_t> shape = BatchShape(target, 3, "target", &rows);
    auto matching = [&](const DoubleArray& a, py::ssize_t width, const char* what) {
      py::ssize_t r = 0;
      if (BatchShape(a, width, what, &r) != std::vector<py::ssize_t>(shape)) {
        throw py::value_error(std::string(what) + ": expected the batch shape of target, got " +
                              ShapeText(a));
      }
      CheckFinite(a.data(), static_cast<std::size_t>(r) * width, what);
    };
    matching(target, 3, "target");
    matching(tip, 3, "tip");
    const env::EnvSettings& s = loaded_->env;
    std::optional<FloatArray> action;
    std::optional<DoubleArray> len, vel;
    if (!previous_action.is_none()) {
      action = previous_action.cast<FloatArray>();
      py::ssize_t r = 0;
      if (BatchShape(*action, 6, "previous_action", &r) != shape) {
        throw py::value_error("previous_action: expected the batch shape of target, got " +
                              ShapeText(*action));
      }
      CheckFinite(action->data(), static_cast<std::size_t>(r) * 6, "previous_action");
    }
    if (!lengths.is_none()) {
      len = lengths.cast<DoubleArray>();
      matching(*len, 6, "lengths");
    } else if (env::BlockOffset(s.observation, env::ObsBlock::kLengths) >= 0) {
      throw py::value_error("lengths: this policy's observation has a lengths block; give lengths");
    }
    if (!target_velocity.is_none()) {
      vel = target_velocity.cast<DoubleArray>();
      matching(*vel, 3, "target_velocity");
    }
    const int d = env::ObservationSize(s.observation);
    shape.push_back(d);
    py::array_t<float> out(shape);
    const std::vector<float> zero_action(6, 0.0f);
    const std::vector<double> zero3(3, 0.0), zero6(6, 0.0);
    for (py::ssize_t r = 0; r < rows; ++r) {
      double error[3];
      for (int i = 0; i < 3; ++i) error[i] = target.data()[r * 3 + i] - tip.data()[r * 3 + i];
      env::ObservationInputs in;
      in.error_mm = error;
      in.previous_action = action ? action->data() + r * 6 : zero_action.data();
      in.lengths_mm = len ? len->data() + r * 6 : zero6.data();
      in.target_velocity = vel ? vel->data() + r * 3 : zero3.data();
      in.min_length_mm = s.arm.min_length_mm;
      in.max_length_mm = s.arm.max_length_mm;
      env::BuildObservation(s.observation, in, out.mutable_data() + r * d);
    }
    return out;
  }

 private:
  Policy(policy::LoadedPolicy loaded, std::string path)
      : loaded_(std::make_shared<policy::LoadedPolicy>(std::move(loaded))),
        ws_(std::make_shared<nn::MlpWorkspace>()),
        mutex_(std::make_shared<std::mutex>()),
        path_(std::move(path)) {}

  std::shared_ptr<policy::LoadedPolicy> loaded_;
  std::shared_ptr<nn::MlpWorkspace> ws_;
  std::shared_ptr<std::mutex> mutex_;
  std::string path_;
};

py::dict TraceToDict(const eval::TaskResult& result) {
  const py::ssize_t t = static_cast<py::ssize_t>(result.trace.size());
  py::array_t<int> step(t);
  py::array_t<double> lengths({t, py::ssize_t{6}}), tip({t, py::ssize_t{3}}),
      target({t, py::ssize_t{3}}), error(t);
  for (py::ssize_t s = 0; s < t; ++s) {
    const eval::StepTrace& st = result.trace[s];
    step.mutable_data()[s] = static_cast<int>(s + 1);
    std::memcpy(lengths.mutable_data() + s * 6, st.lengths.data(), 6 * sizeof(double));
    std::memcpy(tip.mutable_data() + s * 3, st.tip.data(), 3 * sizeof(double));
    std::memcpy(target.mutable_data() + s * 3, st.target.data(), 3 * sizeof(double));
    error.mutable_data()[s] = st.error_mm;
  }
  py::dict out;
  out["step"] = step;
  out["lengths"] = lengths;
  out["tip"] = tip;
  out["target"] = target;
  out["error_mm"] = error;
  out["name"] = result.name;
  out["success"] = result.success;
  out["steps_to_reach"] = result.steps_to_reach;
  out["final_error_mm"] = result.final_error_mm;
  out["steady_state_error_mm"] = result.steady_state_error_mm;
  out["mean_error_mm"] = result.mean_error_mm;
  out["max_error_mm"] = result.max_error_mm;
  return out;
}

// Steady-state window of a position run, shortened for short runs (as `softarm play`).
constexpr int kSteadyStateWindow = 50;

py::dict Play(const py::object& policy_obj, const py::object& target_obj,
              const py::object& trajectory_obj, int steps, const std::optional<double>& speed,
              const std::optional<int>& settle, const py::object& start_obj, bool baseline,
              const py::object& config) {
  if (target_obj.is_none() == trajectory_obj.is_none()) {
    throw py::value_error("give exactly one of target=(x, y, z) or trajectory=NAME|points");
  }
  if (policy_obj.is_none() && !baseline) {
    throw py::value_error("policy is required (or baseline=True for the IK baseline)");
  }
  if (steps < 1 || steps > 1000000) throw py::value_error("steps: must be in [1, 1000000]");
  std::optional<Policy> policy;
  if (!policy_obj.is_none()) {
    policy = py::isinstance<Policy>(policy_obj)
                 ? policy_obj.cast<Policy>()
                 : Policy::Load(py::str(policy_obj).cast<std::string>());
  }
  env::EnvSettings env_settings;
  if (!config.is_none()) {
    env_settings = ToConfig(config).run.trainer.env;
    if (policy && !(env_settings.arm == policy->loaded().env.arm)) {
      throw py::value_error(
          "config: its arm is not the one the policy was trained on; a policy runs on its "
          "own arm (leave out config)");
    }
  }
  if (policy) env_settings = policy->loaded().env;
  const arm::PccModel model(env_settings.arm);
  arm::Lengths start = model.InitialLengths();
  if (!start_obj.is_none()) {
    const DoubleArray s = start_obj.cast<DoubleArray>();
    if (s.ndim() != 1 || s.shape(0) != 6) {
      throw py::value_error("start: expected shape (6,), got " + ShapeText(s));
    }
    for (int k = 0; k < 6; ++k) {
      start[k] = s.data()[k];
      if (!(start[k] >= env_settings.arm.min_length_mm &&
            start[k] <= env_settings.arm.max_length_mm)) {
        throw py::value_error("start: length " + std::to_string(k + 1) + " (" +
                              config::FormatDouble(start[k]) +
                              " mm) is outside the arm's bounds [" +
                              config::FormatDouble(env_settings.arm.min_length_mm) + ", " +
                              config::FormatDouble(env_settings.arm.max_length_mm) + "] mm");
      }
    }
  }
  const eval::Controller controller =
      baseline ? eval::IkBaselineController(model, env_settings.max_increment_mm)
               : policy::PolicyController(policy->loaded().actor);
  if (!target_obj.is_none()) {
    if (speed || settle)
      throw py::value_error("speed and settle apply to trajectories, not to target");
    const DoubleArray t = target_obj.cast<DoubleArray>();
    if (t.ndim() != 1 || t.shape(0) != 3) {
      throw py::value_error("target: expected shape (3,), got " + ShapeText(t));
    }
    CheckFinite(t.data(), 3, "target");
    const Eigen::Vector3d target(t.data()[0], t.data()[1], t.data()[2]);
    eval::TaskResult result;
    {
      py::gil_scoped_release release;
      result = eval::RunPositionFrom(env_settings, {"target", target}, steps,
                                     std::min(kSteadyStateWindow, steps), start, controller);
    }
    return TraceToDict(result);
  }
  std::optional<env::Trajectory> trajectory;
  if (py::isinstance<py::str>(trajectory_obj)) {
    trajectory = env::TrajectoryByName(trajectory_obj.cast<std::string>(),
                                       speed.value_or(env::kDefaultTrackingSpeed),
                                       settle.value_or(env::kDefaultSettleSteps));
  } else {
    if (speed)
      throw py::value_error("speed applies to a named trajectory; points set their timing");
    const DoubleArray p = trajectory_obj.cast<DoubleArray>();
    if (p.ndim() != 2 || p.shape(1) != 3 || p.shape(0) < 1) {
      throw py::value_error("trajectory: expected a name or points of shape (T, 3), got " +
                            ShapeText(p));
    }
    CheckFinite(p.data(), static_cast<std::size_t>(p.shape(0)) * 3, "trajectory");
    std::vector<std::pair<int, Eigen::Vector3d>> points;
    for (py::ssize_t i = 0; i < p.shape(0); ++i) {
      points.emplace_back(static_cast<int>(i), Eigen::Vector3d(p.data()[i * 3], p.data()[i * 3 + 1],
                                                               p.data()[i * 3 + 2]));
    }
    trajectory = env::Trajectory::FromTimedPoints("points", points,
                                                  settle.value_or(env::kDefaultSettleSteps));
  }
  eval::TaskResult result;
  {
    py::gil_scoped_release release;
    result = eval::RunTrajectoryFrom(env_settings, *trajectory, start, controller);
  }
  return TraceToDict(result);
}

py::dict Evaluate(const py::object& policy_obj, const py::object& config, bool baseline) {
  const Config c = ToConfig(config);
  eval::EvalSettings settings = c.run.trainer.eval;
  settings.keep_traces = false;
  std::optional<Policy> policy;
  if (!policy_obj.is_none()) {
    policy = py::isinstance<Policy>(policy_obj)
                 ? policy_obj.cast<Policy>()
                 : Policy::Load(py::str(policy_obj).cast<std::string>());
  } else if (!baseline) {
    throw py::value_error("policy is required (or baseline=True for the IK baseline)");
  }
  const env::EnvSettings env_settings = policy ? policy->loaded().env : c.run.trainer.env;
  eval::EvalReport report;
  {
    py::gil_scoped_release release;
    eval::EvalSuite suite = eval::BuildSuite(env_settings, settings);
    const eval::EvalReport ik = eval::MarkUnreachable(env_settings, settings, &suite);
    if (baseline) {
      report = ik;
    } else {
      report = eval::Evaluate(env_settings, settings, suite,
                              policy::PolicyController(policy->loaded().actor));
    }
  }
  proto::EvaluationReport proto = eval::ToProto(report);
  proto.set_baseline(baseline);
  return ReportToDict(proto);
}

}  // namespace

void BindPolicy(py::module_& m) {
  py::class_<Policy>(m, "Policy", "A policy file: the trained actor and its environment.")
      .def_static(
          "load",
          [](const py::object& path) { return Policy::Load(py::str(path).cast<std::string>()); },
          py::arg("path"),
          "Reads a policy file (best.pb, `softarm pull --out`), checked as `softarm "
          "play --policy` checks it.")
      .def("act", &Policy::Act, py::arg("obs"),
           "Deterministic actions (..., 6) in [-1, 1] for observations (..., obs_dim).")
      .def("__call__", &Policy::Act, py::arg("obs"))
      .def("observation", &Policy::Observation, py::arg("target"), py::arg("tip"),
           py::arg("previous_action") = py::none(), py::arg("lengths") = py::none(),
           py::arg("target_velocity") = py::none(),
           "The observation this policy was trained on (env::BuildObservation of its "
           "layout), batched; previous_action and target_velocity default to 0.")
      .def_property_readonly("obs_dim", &Policy::obs_dim)
      .def_property_readonly("path", &Policy::path)
      .def_property_readonly("observation_blocks",
                             [](const Policy& p) {
                               std::vector<std::string> names;
                               for (env::ObsBlock b : p.loaded().env.observation.blocks) {
                                 names.emplace_back(env::BlockName(b));
                               }
                               return names;
                             })
      .def_property_readonly("arm", [](const Policy& p) { return MakeArm(p.loaded().env.arm); })
      .def_property_readonly("max_increment_mm",
                             [](const Policy& p) { return p.loaded().env.max_increment_mm; })
      .def_property_readonly("run_id", [](const Policy& p) { return p.loaded().file.run_id(); })
      .def_property_readonly("policy_version",
                             [](const Policy& p) { return p.loaded().file.policy_version(); })
      .def_property_readonly("updates", [](const Policy& p) { return p.loaded().file.updates(); })
      .def_property_readonly(
          "report",
          [](const Policy& p) -> py::object {
            if (!p.loaded().file.has_report()) return py::none();
            return ReportToDict(p.loaded().file.report());
          },
          "The evaluation report that ranked this policy (a dict), or None.")
      .def("__repr__", [](const Policy& p) {
        return "softarm.Policy('" + p.path() + "', obs_dim=" + std::to_string(p.obs_dim()) +
               ", run_id='" + p.loaded().file.run_id() + "')";
      });
  m.def("_play", &Play, py::arg("policy"), py::arg("target"), py::arg("trajectory"),
        py::arg("steps"), py::arg("speed"), py::arg("settle"), py::arg("start"),
        py::arg("baseline"), py::arg("config"));
  m.def("_evaluate", &Evaluate, py::arg("policy"), py::arg("config"), py::arg("baseline"));
}

}  // namespace softarm::python

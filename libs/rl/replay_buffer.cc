#include "libs/rl/replay_buffer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "libs/wire/limits.h"
#include "proto/checkpoint.pb.h"

namespace softarm::rl {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the checkpoint's raw replay section is written in native byte order");

std::string FormatBytes(std::uint64_t bytes) {
  char text[64];
  std::snprintf(text, sizeof(text), "%llu bytes (%.2f GiB)", static_cast<unsigned long long>(bytes),
                static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0));
  return text;
}

// Appends / consumes n elements of T as raw bytes.
template <typename T>
void PutArray(std::string* raw, const T* data, std::size_t n) {
  raw->append(reinterpret_cast<const char*>(data), n * sizeof(T));
}
template <typename T>
void GetArray(std::string_view* raw, T* data, std::size_t n) {
  std::memcpy(data, raw->data(), n * sizeof(T));
  raw->remove_prefix(n * sizeof(T));
}

// The arrays of one slot: obs, next_obs, action and reward floats, the terminal flag
// and the step count, and with teacher actions the teacher's action and its flag.
std::uint64_t SlotBytes(int obs_dim, int action_dim, bool teacher_actions) {
  const auto floats = static_cast<std::uint64_t>(2 * obs_dim + action_dim + 1);
  std::uint64_t bytes = floats * sizeof(float) + 2;
  if (teacher_actions) bytes += static_cast<std::uint64_t>(action_dim) * sizeof(float) + 1;
  return bytes;
}

}  // namespace

std::uint64_t ReplayBytesPerTransition(const ReplaySettings& s) {
  std::uint64_t bytes = SlotBytes(s.obs_dim, s.action_dim, s.teacher_actions);
  if (s.prioritized) bytes += 2 * sizeof(double);  // sum tree, amortised (<= 2x leaves)
  return bytes;
}

std::uint64_t ReplayBytesNeeded(const ReplaySettings& s) {
  const auto capacity = static_cast<std::uint64_t>(std::max<std::int64_t>(s.capacity, 0));
  std::uint64_t bytes = capacity * SlotBytes(s.obs_dim, s.action_dim, s.teacher_actions);
  if (s.prioritized) bytes += SumTree::BytesFor(static_cast<std::size_t>(capacity));
  return bytes;
}

std::optional<std::uint64_t> MemAvailableBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t value = 0;
  std::string unit;
  while (in >> key >> value) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return value * 1024;  // reported in kB
  }
  return std::nullopt;
}

std::int64_t LargestFittingCapacity(const ReplaySettings& settings, std::uint64_t available) {
  const double budget = settings.max_memory_fraction * static_cast<double>(available);
  ReplaySettings probe = settings;
  auto fits = [&](std::int64_t capacity) {
    probe.capacity = capacity;
    return static_cast<double>(ReplayBytesNeeded(probe)) <= budget;
  };
  if (fits(settings.capacity)) return settings.capacity;
  std::int64_t lo = 0, hi = settings.capacity;  // fits(lo), !fits(hi)
  while (hi - lo > 1) {
    const std::int64_t mid = lo + (hi - lo) / 2;
    (fits(mid) ? lo : hi) = mid;
  }
  return lo;
}

std::string CheckReplayFits(const ReplaySettings& settings) {
  const std::uint64_t needed = ReplayBytesNeeded(settings);
  const std::optional<std::uint64_t> available = MemAvailableBytes();
  if (!available) return {};  // cannot tell; let the allocation decide
  const double budget = settings.max_memory_fraction * static_cast<double>(*available);
  if (static_cast<double>(needed) <= budget) return {};
  return "replay capacity " + std::to_string(settings.capacity) + " needs " + FormatBytes(needed) +
         " (" + std::to_string(ReplayBytesPerTransition(settings)) +
         " bytes per transition) but only " + FormatBytes(static_cast<std::uint64_t>(budget)) +
         " may be used (" + std::to_string(settings.max_memory_fraction) + " of MemAvailable " +
         FormatBytes(*available) + "); the largest capacity that fits is " +
         std::to_string(LargestFittingCapacity(settings, *available));
}

ReplayBuffer::ReplayBuffer(const ReplaySettings& settings, std::uint64_t seed)
    : settings_(settings), rng_(seed) {
  if (settings.capacity <= 0 || settings.obs_dim <= 0 || settings.action_dim <= 0) {
    throw std::invalid_argument("replay: capacity, obs_dim and action_dim must be > 0");
  }
  if (settings.alpha < 0.0 || settings.beta0 < 0.0 || settings.beta0 > 1.0 ||
      settings.priority_epsilon <= 0.0) {
    throw std::invalid_argument("replay: need alpha >= 0, beta0 in [0, 1], epsilon > 0");
  }
  if (std::string error = CheckReplayFits(settings); !error.empty()) {
    throw std::runtime_error(error);
  }
  const auto n = static_cast<std::size_t>(settings.capacity);
  // new T[] without () leaves pages untouched, so a large ring costs memory only as it
  // fills.
  obs_.reset(new float[n * static_cast<std::size_t>(settings.obs_dim)]);
  next_obs_.reset(new float[n * static_cast<std::size_t>(settings.obs_dim)]);
  action_.reset(new float[n * static_cast<std::size_t>(settings.action_dim)]);
  reward_.reset(new float[n]);
  terminal_.reset(new std::uint8_t[n]);
  steps_.reset(new std::uint8_t[n]);
  if (settings.teacher_actions) {
    teacher_.reset(new float[n * static_cast<std::size_t>(settings.action_dim)]);
    has_teacher_.reset(new std::uint8_t[n]);
  }
  if (settings.prioritized) tree_ = SumTree(n);
}

void ReplayBuffer::Add(const TransitionView& t) {
  const auto od = static_cast<std::size_t>(settings_.obs_dim);
  const auto ad = static_cast<std::size_t>(settings_.action_dim);
  if (t.obs.size() != od || t.next_obs.size() != od || t.action.size() != ad || t.steps < 1 ||
      t.steps > 255 || (!t.teacher_action.empty() && t.teacher_action.size() != ad)) {
    throw std::invalid_argument("replay: transition has the wrong shape or steps");
  }
  const auto slot = static_cast<std::size_t>(next_);
  std::copy(t.obs.begin(), t.obs.end(), obs_.get() + slot * od);
  std::copy(t.next_obs.begin(), t.next_obs.end(), next_obs_.get() + slot * od);
  std::copy(t.action.begin(), t.action.end(), action_.get() + slot * ad);
  reward_[slot] = t.reward;
  terminal_[slot] = t.terminal ? 1 : 0;
  steps_[slot] = static_cast<std::uint8_t>(t.steps);
  if (settings_.teacher_actions) {
    has_teacher_[slot] = t.teacher_action.empty() ? 0 : 1;
    if (t.teacher_action.empty()) {
      std::fill_n(teacher_.get() + slot * ad, ad, 0.0f);
    } else {
      std::copy(t.teacher_action.begin(), t.teacher_action.end(), teacher_.get() + slot * ad);
    }
  }
  // New transitions get the largest priority seen so they are replayed at least once.
  if (settings_.prioritized) tree_.Set(slot, max_priority_);
  next_ = (next_ + 1) % settings_.capacity;
  size_ = std::min(size_ + 1, settings_.capacity);
  ++total_added_;
}

double ReplayBuffer::beta() const {
  if (settings_.beta_anneal_samples <= 0) return 1.0;
  const double progress = std::min(
      1.0, static_cast<double>(sample_calls_) / static_cast<double>(settings_.beta_anneal_samples));
  return settings_.beta0 + (1.0 - settings_.beta0) * progress;
}

bool ReplayBuffer::Sample(int batch_size, Batch* batch) {
  if (size_ == 0 || batch_size <= 0 || batch_size > batch->max_batch()) return false;
  const auto od = static_cast<std::size_t>(settings_.obs_dim);
  const auto ad = static_cast<std::size_t>(settings_.action_dim);
  const double b = beta();
  double max_weight = 0.0;
  const double total = settings_.prioritized ? tree_.Total() : 0.0;
  for (int j = 0; j < batch_size; ++j) {
    std::size_t slot;
    if (settings_.prioritized) {
      // Stratified: one draw per equal slice of the priority mass lowers variance.
      const double segment = total / batch_size;
      const double u = std::min(segment * (j + rng_.Uniform01()), std::nextafter(total, 0.0));
      slot = tree_.Find(u);
      const double p = tree_.Get(slot) / total;
      // w_i = (N P(i))^-beta, normalised below by the batch maximum.
      const double w = std::pow(static_cast<double>(size_) * p, -b);
      batch->weight[j] = static_cast<float>(w);
      max_weight = std::max(max_weight, w);
    } else {
      slot = static_cast<std::size_t>(rng_.UniformInt(static_cast<std::uint64_t>(size_)));
      batch->weight[j] = 1.0f;
    }
    batch->index[static_cast<std::size_t>(j)] = static_cast<std::int64_t>(slot);
    std::copy_n(obs_.get() + slot * od, od, batch->obs.col(j).data());
    std::copy_n(next_obs_.get() + slot * od, od, batch->next_obs.col(j).data());
    std::copy_n(action_.get() + slot * ad, ad, batch->action.col(j).data());
    batch->reward[j] = reward_[slot];
    batch->terminal[j] = terminal_[slot] ? 1.0f : 0.0f;
    batch->steps[j] = static_cast<float>(steps_[slot]);
    if (settings_.teacher_actions) {
      std::copy_n(teacher_.get() + slot * ad, ad, batch->teacher_action.col(j).data());
      batch->has_teacher[j] = has_teacher_[slot] ? 1.0f : 0.0f;
    }
  }
  if (settings_.prioritized && max_weight > 0.0) {
    const auto scale = static_cast<float>(1.0 / max_weight);
    for (int j = 0; j < batch_size; ++j) batch->weight[j] *= scale;
  }
  batch->size = batch_size;
  ++sample_calls_;
  return true;
}

void ReplayBuffer::UpdatePriorities(std::span<const std::int64_t> index,
                                    std::span<const float> td_error) {
  if (!settings_.prioritized) return;
  const std::size_t n = std::min(index.size(), td_error.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(td_error[i]) || index[i] < 0 || index[i] >= size_) continue;
    const double p = std::pow(
        std::abs(static_cast<double>(td_error[i])) + settings_.priority_epsilon, settings_.alpha);
    if (!std::isfinite(p)) continue;
    tree_.Set(static_cast<std::size_t>(index[i]), p);
    max_priority_ = std::max(max_priority_, p);
  }
}

// Raw layout for `size` filled slots: obs, next_obs (size*obs_dim floats each), action
// (size*action_dim floats), reward (size floats), terminal, steps (size bytes each), then
// for prioritized replay the leaf priorities (size doubles), then with teacher actions
// the teacher actions (size*action_dim floats) and their flags (size bytes). The
// teacher arrays come last so that a ring without them keeps the older layout.
std::size_t ReplayBuffer::RawBytesFor(std::int64_t size, bool teacher_actions) const {
  const auto n = static_cast<std::size_t>(size);
  std::size_t bytes = n * SlotBytes(settings_.obs_dim, settings_.action_dim, teacher_actions);
  if (settings_.prioritized) bytes += n * sizeof(double);
  return bytes;
}

void ReplayBuffer::SaveState(proto::ReplayState* state) const {
  state->set_capacity(static_cast<std::uint64_t>(settings_.capacity));
  state->set_obs_dim(static_cast<std::uint32_t>(settings_.obs_dim));
  state->set_action_dim(static_cast<std::uint32_t>(settings_.action_dim));
  state->set_size(static_cast<std::uint64_t>(size_));
  state->set_next_index(static_cast<std::uint64_t>(next_));
  state->set_total_added(static_cast<std::uint64_t>(total_added_));
  state->set_prioritized(settings_.prioritized);
  state->set_max_priority(max_priority_);
  state->set_sample_calls(static_cast<std::uint64_t>(sample_calls_));
  state->mutable_rng()->set_mt19937_64(rng_.SaveState());
  state->set_raw_bytes(RawBytes(size_));
  state->set_teacher_actions(settings_.teacher_actions);
}

void ReplayBuffer::AppendRaw(std::string* raw) const {
  const auto n = static_cast<std::size_t>(size_);
  const auto od = static_cast<std::size_t>(settings_.obs_dim);
  const auto ad = static_cast<std::size_t>(settings_.action_dim);
  raw->reserve(raw->size() + RawBytes(size_));
  PutArray(raw, obs_.get(), n * od);
  PutArray(raw, next_obs_.get(), n * od);
  PutArray(raw, action_.get(), n * ad);
  PutArray(raw, reward_.get(), n);
  PutArray(raw, terminal_.get(), n);
  PutArray(raw, steps_.get(), n);
  if (settings_.prioritized) {
    for (std::size_t i = 0; i < n; ++i) {
      const double p = tree_.Get(i);
      PutArray(raw, &p, 1);
    }
  }
  if (settings_.teacher_actions) {
    PutArray(raw, teacher_.get(), n * ad);
    PutArray(raw, has_teacher_.get(), n);
  }
}

util::Status ReplayBuffer::CheckState(const proto::ReplayState& state, std::string_view raw) const {
  auto fail = [](std::string message) { return util::BadInput("replay state: " + message); };
  if (state.obs_dim() != static_cast<std::uint32_t>(settings_.obs_dim) ||
      state.action_dim() != static_cast<std::uint32_t>(settings_.action_dim)) {
    return fail("obs/action dims differ from the configured ones");
  }
  if (state.prioritized() != settings_.prioritized) return fail("prioritized flag differs");
  // A crafted size or capacity near 2^63 would overflow every offset computed below:
  // bound them by the ring sizes a learner can hold and by the bytes actually present.
  if (state.capacity() == 0 || state.capacity() > wire::kMaxReplayCapacity) {
    return fail("capacity " + std::to_string(state.capacity()) + " out of range (1.." +
                std::to_string(wire::kMaxReplayCapacity) + ")");
  }
  const bool saved_teacher = state.teacher_actions();
  if (state.size() > raw.size() / std::max<std::size_t>(RawBytesFor(1, saved_teacher), 1)) {
    return fail("size " + std::to_string(state.size()) + " does not fit the " +
                std::to_string(raw.size()) + "-byte raw section");
  }
  if (state.size() > state.capacity() || state.next_index() >= state.capacity() ||
      (state.size() < state.capacity() && state.next_index() != state.size())) {
    return fail("size/next_index inconsistent");
  }
  const std::size_t expected = RawBytesFor(static_cast<std::int64_t>(state.size()), saved_teacher);
  if (state.raw_bytes() != expected || raw.size() != expected) {
    return fail("raw section has " + std::to_string(raw.size()) + " bytes, expected " +
                std::to_string(expected));
  }
  if (!std::isfinite(state.max_priority()) || state.max_priority() <= 0.0) {
    return fail("max_priority is not a positive finite number");
  }
  Rng probe;
  if (util::Status rng = probe.LoadState(state.rng().mt19937_64()); !rng.ok()) {
    return fail(rng.error().message());
  }
  const auto n = static_cast<std::size_t>(state.size());
  const auto od = static_cast<std::size_t>(settings_.obs_dim);
  const auto ad = static_cast<std::size_t>(settings_.action_dim);
  const char* steps = raw.data() + n * (2 * od + ad + 1) * sizeof(float) + n;
  for (std::size_t i = 0; i < n; ++i) {
    if (steps[i] == 0) return fail("a transition spans 0 steps");
  }
  if (settings_.prioritized) {
    const char* p = steps + n;
    for (std::size_t i = 0; i < n; ++i) {
      double value;
      std::memcpy(&value, p + i * sizeof(double), sizeof(double));
      if (!std::isfinite(value) || value < 0.0) return fail("a priority is not finite");
    }
  }
  if (saved_teacher) {
    // The teacher arrays follow the section a ring without them has.
    const char* teacher = raw.data() + RawBytesFor(state.size(), false);
    for (std::size_t i = 0; i < n * ad; ++i) {
      float value;
      std::memcpy(&value, teacher + i * sizeof(float), sizeof(float));
      if (!(value >= -1.0f && value <= 1.0f)) return fail("a teacher action is outside [-1, 1]");
    }
    const char* flags = teacher + n * ad * sizeof(float);
    for (std::size_t i = 0; i < n; ++i) {
      if (flags[i] != 0 && flags[i] != 1) return fail("a teacher flag is not 0 or 1");
    }
  }
  return util::OkStatus();
}

void ReplayBuffer::ApplyState(const proto::ReplayState& state, std::string_view raw) {
  // Checked by CheckState(); cannot fail here.
  (void)rng_.LoadState(state.rng().mt19937_64());
  total_added_ = static_cast<std::int64_t>(state.total_added());
  sample_calls_ = static_cast<std::int64_t>(state.sample_calls());
  max_priority_ = state.max_priority();
  const auto n = static_cast<std::size_t>(state.size());
  const auto od = static_cast<std::size_t>(settings_.obs_dim);
  const auto ad = static_cast<std::size_t>(settings_.action_dim);
  if (state.capacity() == static_cast<std::uint64_t>(settings_.capacity)) {
    // Same ring: restore it slot for slot, so that sampling resumes bit for bit.
    size_ = static_cast<std::int64_t>(state.size());
    next_ = static_cast<std::int64_t>(state.next_index());
    GetArray(&raw, obs_.get(), n * od);
    GetArray(&raw, next_obs_.get(), n * od);
    GetArray(&raw, action_.get(), n * ad);
    GetArray(&raw, reward_.get(), n);
    GetArray(&raw, terminal_.get(), n);
    GetArray(&raw, steps_.get(), n);
    if (settings_.prioritized) {
      tree_ = SumTree(static_cast<std::size_t>(settings_.capacity));
      for (std::size_t i = 0; i < n; ++i) {
        double p;
        GetArray(&raw, &p, 1);
        tree_.Set(i, p);
      }
    }
    ApplyTeacher(state.teacher_actions(), raw, n, 0, n, n);
    return;
  }
  // A ring of another capacity (e.g. the paper preset sized to a different machine's
  // memory): keep the newest transitions, oldest first from slot 0.
  const auto saved_capacity = static_cast<std::size_t>(state.capacity());
  const std::size_t oldest = n < saved_capacity ? 0 : static_cast<std::size_t>(state.next_index());
  const std::size_t keep = std::min(n, static_cast<std::size_t>(settings_.capacity));
  const std::size_t skip = n - keep;
  const char* obs = raw.data();
  const char* next_obs = obs + n * od * sizeof(float);
  const char* action = next_obs + n * od * sizeof(float);
  const char* reward = action + n * ad * sizeof(float);
  const char* terminal = reward + n * sizeof(float);
  const char* steps = terminal + n;
  const char* priority = steps + n;
  if (settings_.prioritized) tree_ = SumTree(static_cast<std::size_t>(settings_.capacity));
  for (std::size_t j = 0; j < keep; ++j) {
    const std::size_t src = (oldest + skip + j) % saved_capacity;
    std::memcpy(obs_.get() + j * od, obs + src * od * sizeof(float), od * sizeof(float));
    std::memcpy(next_obs_.get() + j * od, next_obs + src * od * sizeof(float), od * sizeof(float));
    std::memcpy(action_.get() + j * ad, action + src * ad * sizeof(float), ad * sizeof(float));
    std::memcpy(reward_.get() + j, reward + src * sizeof(float), sizeof(float));
    terminal_[j] = static_cast<std::uint8_t>(terminal[src]);
    steps_[j] = static_cast<std::uint8_t>(steps[src]);
    if (settings_.prioritized) {
      double p;
      std::memcpy(&p, priority + src * sizeof(double), sizeof(double));
      tree_.Set(j, p);
    }
  }
  ApplyTeacher(state.teacher_actions(), raw.substr(RawBytesFor(state.size(), false)), n,
               (oldest + skip) % saved_capacity, keep, saved_capacity);
  size_ = static_cast<std::int64_t>(keep);
  next_ = static_cast<std::int64_t>(keep) % settings_.capacity;
}

void ReplayBuffer::ApplyTeacher(bool saved, std::string_view raw, std::size_t n, std::size_t first,
                                std::size_t keep, std::size_t ring) {
  if (!settings_.teacher_actions) return;  // saved ones are dropped
  const auto ad = static_cast<std::size_t>(settings_.action_dim);
  if (!saved) {
    // A ring saved without teacher actions: every transition has none.
    std::fill_n(has_teacher_.get(), keep, std::uint8_t{0});
    std::fill_n(teacher_.get(), keep * ad, 0.0f);
    return;
  }
  const char* teacher = raw.data();
  const char* flags = teacher + n * ad * sizeof(float);
  for (std::size_t j = 0; j < keep; ++j) {
    const std::size_t src = (first + j) % ring;
    std::memcpy(teacher_.get() + j * ad, teacher + src * ad * sizeof(float), ad * sizeof(float));
    has_teacher_[j] = static_cast<std::uint8_t>(flags[src]);
  }
}

}  // namespace softarm::rl

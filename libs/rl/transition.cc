#include "libs/rl/transition.h"

namespace softarm::rl {

Batch::Batch(int max_batch, int obs_dim, int action_dim)
    : obs(Eigen::MatrixXf::Zero(obs_dim, max_batch)),
      action(Eigen::MatrixXf::Zero(action_dim, max_batch)),
      next_obs(Eigen::MatrixXf::Zero(obs_dim, max_batch)),
      reward(Eigen::VectorXf::Zero(max_batch)),
      terminal(Eigen::VectorXf::Zero(max_batch)),
      steps(Eigen::VectorXf::Ones(max_batch)),
      weight(Eigen::VectorXf::Ones(max_batch)),
      teacher_action(Eigen::MatrixXf::Zero(action_dim, max_batch)),
      has_teacher(Eigen::VectorXf::Zero(max_batch)),
      index(static_cast<std::size_t>(max_batch), 0) {}

}  // namespace softarm::rl

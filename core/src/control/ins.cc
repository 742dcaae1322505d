#include "tiltsitter/control/ins.h"

#include <cmath>

#include "tiltsitter/math/rotation.h"

namespace tiltsitter {

void Ins::Reset(const Eigen::Vector3d& p_W, const Eigen::Vector3d& v_W) {
  p_ = p_W;
  v_ = v_W;
  a_.setZero();
  bias_W_.setZero();
  for (auto& e : hist_) e = Entry{};
  head_ = 0;
  gps_seen_ = 0;
  initialised_ = true;
}

void Ins::Update(const Measurements& m) {
  // Propagate with the specific force: a_W = R_WB f_B + g.
  a_ = m.q_WB_est * m.accel_B + Eigen::Vector3d(0, 0, kGravity) - bias_W_;
  p_ += dt_ * v_ + 0.5 * dt_ * dt_ * a_;
  v_ += dt_ * a_;
  head_ = (head_ + 1) % kHistory;
  hist_[head_] = Entry{m.t, p_, v_};

  if (m.gps_valid && m.gps_count != gps_seen_) {
    gps_seen_ = m.gps_count;
    // Estimate at the fix time: the newest history entry not after gps_t.
    const Entry* past = &hist_[head_];
    for (int k = 0; k < kHistory; ++k) {
      const Entry& e = hist_[(head_ - k + kHistory) % kHistory];
      if (e.t < 0) break;
      past = &e;
      if (e.t <= m.gps_t + 1e-9) break;
    }
    const Eigen::Vector3d ep = m.gps_p_W - past->p;
    const Eigen::Vector3d ev = m.gps_v_W - past->v;
    const Eigen::Vector3d dp = gains_.pos * ep;
    const Eigen::Vector3d dv = gains_.vel * ev + gains_.pos_to_vel * 0.1 * ep;
    p_ += dp;
    v_ += dv;
    bias_W_ -= gains_.accel_bias * ev;
    // Shift the stored history by the same correction so later fixes compare consistently.
    for (auto& e : hist_) {
      if (e.t < 0) continue;
      e.p += dp;
      e.v += dv;
    }
  }
}

}  // namespace tiltsitter

// The walking controller's foot-mass terms (walker/control/foot_masses.py): the planned sole positions of both
// feet along a footstep plan (FeetPositions.positions, itself FeetTrajectory.poses of a plan on flat ground) and
// the per-frame terms D and S of the feet as point masses (foot_mass_terms_at), filled lazily frame by frame as
// WalkingController._ensure_terms does. Each step is the Python one's arithmetic in the Python one's order, and
// Python's float ** is C's pow, so the results are the Python path's bit for bit. The Python side hands over
// the plan's footsteps and reads nothing back but the arrays this fills; this file knows no robot.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace walker::feet {

constexpr int kLeft = 0, kRight = 1;

// One footstep of a plan: its side, sole position and the times of its support.
struct Step {
  int side = kLeft;
  double x = 0.0, y = 0.0;
  double t_begin = 0.0, t_single = 0.0, t_end = 0.0;  // t_single = t_begin + double_support (Footstep.t_single)
};

// A footstep plan, with what FeetPositions derives from it on construction: the support end times (for the
// bisection) and, for each footstep i, the footsteps the left and right foot stand on (or lift off from) while i
// supports (-1, -1 until both sides have had a footstep: phase_at raises there).
struct Plan {
  std::vector<Step> steps;
  std::vector<double> ends;
  std::vector<std::array<int, 2>> stance;

  void finish() {
    ends.clear();
    stance.clear();
    std::array<int, 2> last = {-1, -1};
    for (size_t i = 0; i < steps.size(); ++i) {
      ends.push_back(steps[i].t_end);
      last[steps[i].side] = static_cast<int>(i);
      stance.push_back(last[0] >= 0 && last[1] >= 0 ? last : std::array<int, 2>{-1, -1});
    }
  }
};

// bisect.bisect_right as CPython runs it (the same probes, so the same index even if the ends were not sorted)
inline long bisect_right(const std::vector<double>& a, double x) {
  long lo = 0, hi = static_cast<long>(a.size());
  while (lo < hi) {
    const long mid = (lo + hi) / 2;
    if (x < a[mid])
      hi = mid;
    else
      lo = mid + 1;
  }
  return lo;
}

// sigma(s) of walker.gait.swing.min_jerk (the position only)
inline double min_jerk(double s) {
  if (s <= 0.0) return 0.0;
  if (s >= 1.0) return 1.0;
  return std::pow(s, 3.0) * (10.0 - 15.0 * s + 6.0 * s * s);
}

// b(s) of walker.gait.swing.bump (the position only)
inline double bump(double s) {
  if (s <= 0.0 || s >= 1.0) return 0.0;
  const double u = 1.0 - s;
  return 64.0 * std::pow(s, 3.0) * std::pow(u, 3.0);
}

// FeetPositions.positions: the (left, right) sole positions at time t into out[0..5] (left x, y, z, right x, y,
// z). False where the Python one raises (no footstep of one side yet, footsteps that do not alternate about a
// swing, too short a plan): out is then unchanged and the caller lets the Python path raise its error.
inline bool positions(const Plan& plan, double height, double t, double* out) {
  const long n = static_cast<long>(plan.steps.size());
  if (n < 2) return false;
  long i = std::min(bisect_right(plan.ends, t), n - 1);
  const Step& step = plan.steps[i];
  bool swinging = false;
  if (step.t_single <= t && t < step.t_end) {
    // swing_of(plan, i)
    if (1 <= i && i < n - 1 && !(step.t_end <= step.t_single)) {
      const Step& nxt = plan.steps[i + 1];
      if (nxt.side == step.side || plan.steps[i - 1].side != nxt.side) return false;  // swing_of raises
      swinging = true;
    }
  }
  if (t < plan.steps[0].t_begin) {
    i = 0;
    swinging = false;
  }
  const std::array<int, 2>& stance = plan.stance[std::max(i, 1L)];
  if (stance[0] < 0) return false;  // phase_at raises
  for (int side = 0; side < 2; ++side) {
    double* p = out + 3 * side;
    if (swinging && plan.steps[i + 1].side == side) {
      // SwingTrajectory._nominal: p0 + (p1 - p0) sigma(s), plus the bump on z
      const Step &p0 = plan.steps[i - 1], &p1 = plan.steps[i + 1];
      const double s = (t - step.t_single) / (step.t_end - step.t_single);
      const double sg = min_jerk(s), b = bump(s);
      const double zero = 0.0;  // the flat ground's z at lift-off and touch-down
      p[0] = p0.x + (p1.x - p0.x) * sg;
      p[1] = p0.y + (p1.y - p0.y) * sg;
      p[2] = (zero + (zero - zero) * sg) + height * b;
    } else {
      const Step& f = plan.steps[stance[side]];
      p[0] = f.x;
      p[1] = f.y;
      p[2] = 0.0;
    }
  }
  return true;
}

// The point-mass constants of the terms (foot_mass_terms_at's arguments but the samples).
struct Masses {
  double dt = 0.0;           // [s] frame period
  double mass = 0.0;         // [kg] the whole robot's M (D adds M g)
  double foot_mass = 0.0;    // [kg] m_f per foot
  double mass_height = 0.0;  // [m] h_f
  double gravity = 0.0;      // [m/s^2]
};

// foot_mass_terms_at for frame j of the n frames of samples ((n, 2, 3), C order), plus M g on D: D[j], S[j].
inline void terms_at(const double* samples, long n, long j, const Masses& m, double* D, double* S) {
  const double* b = samples + 6 * j;
  double acc[2][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  if (0 < j && j < n - 1) {
    const double *a = b - 6, *c = b + 6;
    const double dt2 = m.dt * m.dt;
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 3; ++k) acc[i][k] = (c[3 * i + k] - 2.0 * b[3 * i + k] + a[3 * i + k]) / dt2;
  }
  const double zdd[2] = {acc[0][2], acc[1][2]};
  const double z[2] = {b[2] + m.mass_height, b[5] + m.mass_height};
  // numpy's sum over the two feet starts from +0.0 (so -0.0 + -0.0 is +0.0): the leading 0.0 does the same
  const double d = m.foot_mass * (0.0 + zdd[0] + zdd[1]);
  D[j] = m.mass * m.gravity + d;
  for (int k = 0; k < 2; ++k)
    S[2 * j + k] = m.foot_mass * (0.0 + (b[k] * (m.gravity + zdd[0]) - z[0] * acc[0][k]) +
                                  (b[3 + k] * (m.gravity + zdd[1]) - z[1] * acc[1][k]));
}

// Where a fill stopped: the frames valid and sampled after it; the frame whose sample the Python path cannot take
// (-1 if none; then the samples before it are written and the counts are the old ones); whether the Python path
// raises ZeroDivisionError for dt * dt = 0 (its one-by-one branch divides Python floats; then the samples and the
// terms before the first frame that divides are written, and the counts are the old ones, where the Python path
// has counted the samples: the next fill takes them again, the same numbers).
struct FillResult {
  long valid, sampled, failed;
  bool zero_division;
};

// WalkingController._ensure_terms on n frames of samples (n, 2, 3), D (n,) and S (n, 2), frame j at time
// t0 + j dt: make them valid for frames < upto (<= n), given the frames valid (D, S) and sampled so far. The
// samples past the last sampled one are taken along the plan; the terms of the frames whose neighbours changed
// are redone (the Python path's one-by-one and vectorised branches give the same numbers frame by frame: the
// vectorised one's slice ends never fall on a frame it writes, except the run's first and last, whose
// accelerations are zero in both). No terms with foot_mass = 0 (the Python path's `if self.m_foot`).
inline FillResult fill(const Plan& plan, double height, double t0, const Masses& m, long n, long upto, long valid,
                       long sampled, double* samples, double* D, double* S) {
  const long stop = std::min(upto + 1, n);
  const long fresh = sampled;
  for (long j = fresh; j < stop; ++j)
    if (!positions(plan, height, t0 + static_cast<double>(j) * m.dt, samples + 6 * j))
      return {valid, sampled, j, false};
  if (m.foot_mass != 0.0) {
    const long first = std::max(std::min(valid, fresh - 1), 0L);
    const long last = stop == n ? stop : stop - 1;
    const bool python_floats = last - first <= 4 && m.dt * m.dt == 0.0;  // the one-by-one branch, dividing by 0
    for (long j = first; j < last; ++j) {
      if (python_floats && 0 < j && j < n - 1) return {valid, sampled, -1, true};
      terms_at(samples, n, j, m, D, S);
    }
  }
  return {upto, std::max(fresh, stop), -1, false};
}

}  // namespace walker::feet

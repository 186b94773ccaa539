// The seeds of nearest-solution IK (armangle.nearest.ik_nearest): whether a seed is within its
// limits and reaches its pose (seed_solves), its arm angle and GC (seed_arm_angle, the
// arithmetic of armangle.kinematics.arm_angles_from_joints for one joint vector), such seeds as
// their own answers (own_seeds), and the one-call nearest solution of one pose and seed
// (nearest_packed).
//
// namespace armangle::seeds
//   SEED_TOL
//   bool seed_solves(pose (4, 4), q (7,), pack, lower (7,), upper (7,))
//   SeedAngle seed_arm_angle(pose (4, 4), theta (7,), args, d (7,))      {psi, gc}
//   SeedAngle seed_arm_angle_from(x_sw (3,), dist, shoulder, theta (7,), args, d (7,))
//   void own_seeds(poses (n, 4, 4), seeds (n, 7), thetas (n, 7), pack, q (n, 7), gc, psi, d2 (n,))
//   NearestOne nearest_packed(pose (4, 4), seed_q (7,), pack, max_d2)    {q, gc, psi, d2}
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "common.hpp"
#include "ik.hpp"
#include "nearest.hpp"
#include "packed.hpp"
#include "plane.hpp"
#include "view.hpp"

namespace armangle::seeds {

using V1 = View<const double, 1>;
using V2 = View<const double, 2>;
using V3 = View<const double, 3>;
using W1 = View<double, 1>;
using W2 = View<double, 2>;
using W3 = View<double, 3>;
using packed::GC_SIGNS;

// A seed solves its pose when its tool pose equals the pose to this: each rotation entry, and
// each translation entry relative to max(1 m, the pose's largest coordinate).
constexpr double SEED_TOL = 1e-12;

// Whether joints q (7,) [rad] are within [lower, upper] (7,) and reach pose (4, 4) to
// SEED_TOL, the arm's constants packed by armangle.kernels.ik.pack_args.
inline bool seed_solves(V2 pose, V1 q, const double* pack, V1 lower, V1 upper) {
    for (int j = 0; j < 7; ++j)
        if (!(lower(j) <= q(j) && q(j) <= upper(j))) return false;
    double t_m[16];
    const double q_m[7] = {q(0), q(1), q(2), q(3), q(4), q(5), q(6)};
    ik::fk_packed(V2(q_m, {1, 7}), pack, W3(t_m, {1, 4, 4}));
    const W2 t(t_m, {4, 4});
    const double scale =
        SEED_TOL * std::max(std::max(std::max(1.0, std::abs(pose(0, 3))), std::abs(pose(1, 3))), std::abs(pose(2, 3)));
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            if (!(std::abs(t(r, c) - pose(r, c)) <= (c == 3 ? scale : SEED_TOL))) return false;
    return true;
}

struct SeedAngle {
    double psi;
    int gc;
};

// (psi [rad], GC index) of DH angles theta (7,) that reach pose (4, 4): the rotation about the
// shoulder-wrist axis u that takes the pose's reference shoulder rotation R_s0 to the joints'
// own R_s = R1 R2 R3, R(u, psi) = R_s R_s0^T (a zero angle counts as +); args the arm's
// PlaneArgs, d its DH offsets (7,) [m]. seed_arm_angle_from: the same from the pose's plane
// (x_sw (3,), its length dist and the shoulder rotations (2, 3, 3, 3) of plane::plane_one).
inline SeedAngle seed_arm_angle_from(V1 x_sw, double dist, View<const double, 4> shoulder, V1 theta,
                                     const plane::PlaneArgs& args, V1 d) {
    double frames_m[128];
    const W3 frames(frames_m, {8, 4, 4});
    plane::dh_chain(theta, d, args.cos_alpha, args.sin_alpha, frames);
    int signs[3];
    for (int k = 0; k < 3; ++k) signs[k] = wrap_mod(theta(2 * k + 1) + PI, TWO_PI) - PI < 0.0 ? -1 : 1;
    int gc = 0;
    for (int g = 0; g < 8; ++g)
        if (GC_SIGNS[g][0] == signs[0] && GC_SIGNS[g][1] == signs[1] && GC_SIGNS[g][2] == signs[2]) gc = g;
    const int i4 = signs[1] < 0 ? 1 : 0;
    double rs0[3][3], m[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) rs0[i][j] = shoulder(i4, 1, i, j) + shoulder(i4, 2, i, j);
    for (int i = 0; i < 3; ++i)  // R_s R_s0^T
        for (int j = 0; j < 3; ++j)
            m[i][j] = frames(3, i, 0) * rs0[j][0] + frames(3, i, 1) * rs0[j][1] + frames(3, i, 2) * rs0[j][2];
    // The wrist on the shoulder (distance 0): u is the joint-1 axis, as in the plane.
    double u[3];
    if (dist == 0.0) {
        u[0] = 0.0;
        u[1] = 0.0;
        u[2] = 1.0;
    } else {
        for (int k = 0; k < 3; ++k) u[k] = x_sw(k) / dist;
    }
    const double s =
        0.5 * ((m[2][1] - m[1][2]) * u[0] + (m[0][2] - m[2][0]) * u[1] + (m[1][0] - m[0][1]) * u[2]);
    const double c = 0.5 * (m[0][0] + m[1][1] + m[2][2] - 1.0);
    return {std::atan2(s, c), gc};
}

inline SeedAngle seed_arm_angle(V2 pose, V1 theta, const plane::PlaneArgs& args, V1 d) {
    double x_sw[3], theta4[2], shoulder_m[54], wrist_m[54];
    plane::PlaneWork work;
    const View<double, 4> shoulder(shoulder_m, {2, 3, 3, 3});
    // In a window the plane of the joints' own bend (armangle.arm.window.own_bend).
    const double w4 = std::abs(wrap_mod(theta(3) + PI, TWO_PI) - PI);
    const double dist =
        plane::plane_one(pose, args, W1(x_sw, {3}), W1(theta4, {2}), shoulder, View<double, 4>(wrist_m, {2, 3, 3, 3}),
                         work, std::min(w4, PI - w4))
            .distance;
    return seed_arm_angle_from(V1(x_sw, {3}), dist, shoulder, theta, args, d);
}

// Where a seed of (n, 7) [rad] solves its pose of (n, 4, 4) (seed_solves, the limits of pack):
// the seed itself, at distance 0, with its arm angle and GC index, written over rows of q
// (n, 7), gc (n,), psi (n,) and d2 (n,); thetas (n, 7) are the seeds' DH angles.
inline void own_seeds(V3 poses, V2 seeds, V2 thetas, const double* pack, W2 q, View<std::int64_t, 1> gc, W1 psi,
                      W1 d2) {
    const auto [args, ja] = ik::unpack_args(pack);
    const V1 d(pack + ik::D_AT, {7});
    for (idx i = 0; i < poses.shape[0]; ++i) {
        if (seed_solves(poses[i], seeds[i], pack, ja.lower, ja.upper)) {
            const SeedAngle a = seed_arm_angle(poses[i], thetas[i], args, d);
            psi(i) = a.psi;
            gc(i) = a.gc;
            for (int j = 0; j < 7; ++j) q(i, j) = seeds(i, j);
            d2(i) = 0.0;
        }
    }
}

struct NearestOne {
    double q[7];
    std::int64_t gc;
    double psi;
    double d2;
};

// nearest_range of one pose (4, 4) and seed (7,) [rad] with the arm's constants packed
// (ik.pack_args followed by pack_limits), the seed's DH angles computed here: (q (7,), GC
// index, psi, squared distance); GC index -2 for a seed that is not finite. A seed that solves
// the pose is its own answer (own_seeds).
inline NearestOne nearest_packed(V2 pose, V1 seed_q, const double* pack, double max_d2) {
    const auto [args, ja] = ik::unpack_args(pack);
    const sweep::LimitArgs lim = packed::unpack_limits(pack + ik::PACK_SIZE);
    NearestOne r;
    double seed_m[7], seed_dh[7];
    for (int j = 0; j < 7; ++j) {
        if (!std::isfinite(seed_q(j))) {
            for (double& v : r.q) v = NAN;
            r.gc = -2;
            r.psi = NAN;
            r.d2 = std::numeric_limits<double>::infinity();
            return r;
        }
        seed_m[j] = seed_q(j);
        seed_dh[j] = ja.sign(j) * seed_q(j) + pack[ik::OFFSET_AT + j];
    }
    const idx ext[3] = {1, 4, 4}, str[3] = {0, pose.stride[0], pose.stride[1]};
    const V3 poses(pose.data, ext, str);
    const V2 seeds(seed_m, {1, 7}), seeds_dh(seed_dh, {1, 7});
    const W2 q(r.q, {1, 7});
    const View<std::int64_t, 1> gc(&r.gc, {1});
    const W1 psi(&r.psi, {1}), d2(&r.d2, {1});
    nearest::nearest_range(poses, seeds, seeds_dh, args, lim, ja, max_d2, q, gc, psi, d2, 0, 1);
    own_seeds(poses, seeds, seeds_dh, pack, q, gc, psi, d2);
    return r;
}

}  // namespace armangle::seeds

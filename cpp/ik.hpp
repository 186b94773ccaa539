// Closed-form IK of the SRS arm (the formulas are documented in armangle.kinematics): the
// joints of one GC at one arm angle from the arm plane's coefficients, with the
// well-conditioned forms near theta_2 (theta_6) = 0 or pi and the choice of the split of
// theta_1 +- theta_3 (theta_5 +- theta_7) at singular arm angles; the map of DH angles into
// the arm's joint coordinates with its limit test; and the packed one-call entries.
//
// One IK entry is a (pose, arm angle) pair; consecutive entries of the same pose share its
// arm plane (computed once, for the GC4 the asked GCs need only).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "common.hpp"
#include "plane.hpp"
#include "singular.hpp"
#include "view.hpp"

namespace armangle::ik {

// Within this of 0 or pi [rad], theta_2 and theta_6 (and the joints beside them) are taken
// from the well-conditioned forms (acos loses half the digits near +-1).
constexpr double NEAR_SINGULAR = 1e-2;
// Slack of the limit test of returned joints [rad] (a joint computed at a limit lands within
// a few ulps of it).
constexpr double LIMIT_TOL = 1e-10;
// Slack [rad] of the arc tests that choose a split at a singular point.
constexpr double SPLIT_TOL = 1e-12;

constexpr int OK = 0;

// (GC2, GC4, GC6) of the 8 GCs, in the order of armangle.configurations.GCS.
constexpr std::int64_t GC_SIGNS[8][3] = {{1, 1, 1},  {1, 1, -1},  {1, -1, 1},  {1, -1, -1},
                                         {-1, 1, 1}, {-1, 1, -1}, {-1, -1, 1}, {-1, -1, -1}};

// Offsets into the flat pack of an arm's constants (armangle.kernels.ik.pack_args builds it).
constexpr idx DH0_INV = 0, TOOL_INV = 16, FLAGS = 32, GEOM = 34, CA = 40, SA = 47, TOLS = 54;
constexpr idx SIGN = 56, OFFSET = 63, LOWER = 70, UPPER = 77, START = 84, WIDTH = 91, IDENTITY = 98;
constexpr idx D = 99, DH0 = 106, TOOL = 122;
constexpr idx PACK_SIZE = 138;
// The plane's part (PlaneArgs) comes first in the pack.
constexpr idx PLANE_PACK_SIZE = 56;
constexpr idx OFFSET_AT = OFFSET, D_AT = D;

// An arm's joint map and a set of limits: joint signs, DH angle at q = 0, lower and upper
// limits, each joint's arc of DH angle (start, width) [rad], and whether DH angle -> q needs
// no 2 pi shift.
struct JointArgs {
    View<const double, 1> sign, offset, lower, upper, start, width;
    bool identity = false;
};

// x wrapped into [-pi, pi).
inline double wrap(double x) { return wrap_mod(x + PI, TWO_PI) - PI; }

// x within the arc [start, start + width] (to SPLIT_TOL).
inline bool arc(double x, double start, double width) {
    const double d = wrap_mod(x - start, TWO_PI);
    return width >= TWO_PI || d <= width + SPLIT_TOL || d >= TWO_PI - SPLIT_TOL;
}

// The point of arc A = [a0, a0 + aw] within arc C = [c0, c0 + cw] nearest `target` (the
// target itself or an arc end); the target where A and C do not meet.
inline double nearest_split(double target, double a0, double aw, double c0, double cw) {
    double best = target, dist = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 5; ++k) {
        const double c = k == 0 ? target : (k == 1 ? a0 : (k == 2 ? a0 + aw : (k == 3 ? c0 : c0 + cw)));
        if (arc(c, a0, aw) && arc(c, c0, cw)) {
            const double d = std::abs(wrap(c - target));
            if (d < dist) {
                best = c;
                dist = d;
            }
        }
    }
    return best;
}

// The representative of angle x in the arc [start, start + width]; for an arc wider than
// 2 pi, of the representatives in it the one nearest `near`.
inline double rep(double x, double start, double width, double near) {
    if (width >= TWO_PI) {
        const double r = start + wrap_mod(x - start, TWO_PI);
        double best = r;
        const double alts[2] = {r + TWO_PI, r - TWO_PI};
        for (double alt : alts) {
            if (start <= alt && alt <= start + width && std::abs(alt - near) < std::abs(best - near)) best = alt;
        }
        return best;
    }
    const double d = wrap_mod(x - start, TWO_PI);
    return start + (d <= width + SPLIT_TOL ? d : d - TWO_PI);
}

// The split theta_a (theta_b = total - theta_a for kind 1, theta_a - total for kind 2)
// within both joints' arcs nearest the seed (sa, sb) in joint space, distances measured to
// the in-arc representatives (the joints move within their arcs, not across them).
// Candidates: the optimum on each 2 pi branch and the arcs' ends.
inline double seeded_split(double total, int kind, double sa, double sb, double a0, double aw, double b0,
                           double bw, double c0) {
    const double other = kind == 1 ? total - sb : total + sb;
    const double base = sa + wrap(other - sa) / 2.0;
    double best = std::numeric_limits<double>::quiet_NaN(), dist = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 9; ++k) {
        double c;
        if (k < 5) {
            c = base + static_cast<double>(k - 2) * PI;
        } else {
            c = k == 5 ? a0 : (k == 6 ? a0 + aw : (k == 7 ? c0 : c0 + bw));
        }
        if (!(arc(c, a0, aw) && arc(c, c0, bw))) continue;
        const double b = kind == 1 ? total - c : c - total;
        const double da = rep(c, a0, aw, sa) - sa;
        const double db = rep(b, b0, bw, sb) - sb;
        const double d = da * da + db * db;
        if (d < dist) {
            best = c;
            dist = d;
        }
    }
    return std::isnan(best) ? base : best;
}

// a[j, r, 0] s + a[j, r, 1] co + a[j, r, 2]: the coefficients of row (j, r) at psi.
inline double lin_at(const View<const double, 3>& a, idx j, idx r, double s, double co) {
    return a(j, r, 0) * s + a(j, r, 1) * co + a(j, r, 2);
}

// The split coefficients (6, 2, 3), singular points (4,) and degenerate sides (2,) of one GC4,
// computed already (ensure() does nothing).
struct SingularReady {
    View<const double, 3> split;
    View<const double, 1> sing;
    View<const std::int8_t, 1> deg;
    bool lazy = false;
    void ensure() const {}
};

// joints_at with the singular data from `src` and sin/cos of psi given (s, c). A lazy source
// (src.lazy) computes its data at the first ensure(), which is called only where a side
// is within NEAR_SINGULAR of 0 or pi: elsewhere the data cannot change the result. (The
// cos-type joint's argument f and the tilt are the last column of a rotation, f^2 + tilt^2
// = 1 to the pose's orthonormality tolerance; |t| in [NEAR_SINGULAR, pi - NEAR_SINGULAR]
// makes the tilt at least ~NEAR_SINGULAR there, so the side is neither degenerate (tilt
// <= DEGENERATE_TOL at every psi) nor within SNAP_TOL of a singular point (tilt <=
// SINGULAR_TOL, the tilt moving by at most ~3 SNAP_TOL over SNAP_TOL), and kind stays 0.)
template <class Src>
inline void joints_at_from(const View<const double, 3>& coef, Src& src, double theta4, double g2, double g6,
                           double psi, double s, double c, const JointArgs& ja, const View<const double, 1>& seed,
                           bool has_seed, const View<double, 1>& theta) {
    for (int side = 0; side < 2; ++side) {
        const double g = side == 0 ? g2 : g6;
        const idx j0 = 3 * side, d0 = 4 * side;  // psi joint and DH index of the side's first joint
        const double n0 = g * lin_at(coef, j0, 0, s, c), dd0 = g * lin_at(coef, j0, 1, s, c);
        const double f = lin_at(coef, j0 + 1, 0, s, c);
        const double n2 = g * lin_at(coef, j0 + 2, 0, s, c), dd2 = g * lin_at(coef, j0 + 2, 1, s, c);
        double first = std::atan2(n0, dd0);
        double t = g * std::acos(std::min(std::max(f, -1.0), 1.0));
        double third = std::atan2(n2, dd2);
        bool windowed = false;
        const bool near = std::abs(t) < NEAR_SINGULAR || std::abs(t) > PI - NEAR_SINGULAR;
        if (!near && src.lazy) {
            theta(d0) = first;
            theta(d0 + 1) = t;
            theta(d0 + 2) = third;
            continue;
        }
        src.ensure();
        const View<const double, 3> split = src.split;
        const View<const double, 1> sing = src.sing;
        const View<const std::int8_t, 1> deg = src.deg;
        if (near) {
            // theta_2 from the tilt |sin theta_2| and f = cos theta_2; theta_3 from the sum
            // (cos theta_2 > 0) or the difference with theta_1.
            const double tilt =
                std::hypot(lin_at(split, 3 * side + 2, 0, s, c), lin_at(split, 3 * side + 2, 1, s, c));
            windowed = tilt <= singular::SINGULAR_TOL;  // singular::in_window, sin and cos reused
            t = g * std::atan2(tilt, f);
            if (std::cos(t) > 0) {
                const double total =
                    std::atan2(lin_at(split, 3 * side, 0, s, c), lin_at(split, 3 * side, 1, s, c));
                third = wrap(total - first);
            } else {
                const idx row1 = 3 * side + 1;
                const double diff = std::atan2(lin_at(split, row1, 0, s, c), lin_at(split, row1, 1, s, c));
                third = wrap(first - diff);
            }
        }
        // The split at a singular arm angle or on a degenerate side.
        int kind = static_cast<int>(deg(side));
        if (kind == 0) {
            for (int u = 0; u < 2; ++u) {
                const double p = sing(2 * side + u);
                if (!std::isnan(p) && std::abs(wrap(psi - p)) <= singular::SNAP_TOL) kind = u + 1;
            }
        }
        if (kind == 0 && windowed) kind = std::cos(t) > 0 ? 1 : 2;
        if (kind > 0) {
            const View<const double, 2> row = split[3 * side + kind - 1];
            const double total = std::atan2(singular::lin(row[0], s, c), singular::lin(row[1], s, c));
            const double a0 = ja.start(d0), aw = ja.width(d0);
            const double b0 = ja.start(d0 + 2), bw = ja.width(d0 + 2);
            const double c0 = kind == 1 ? total - b0 - bw : total + b0;
            if (has_seed) {
                first = seeded_split(total, kind, seed(d0), seed(d0 + 2), a0, aw, b0, bw, c0);
            } else {
                // theta_a just below psi: atan2 of minus the psi-derivatives of its N and D.
                const double dn = g * (coef(j0, 0, 0) * c - coef(j0, 0, 1) * s);
                const double dd = g * (coef(j0, 1, 0) * c - coef(j0, 1, 1) * s);
                const bool none = std::hypot(dn, dd) < singular::SINGULAR_TOL || deg(side) > 0;
                const double below = none ? 0.0 : std::atan2(-dn, -dd);
                first = nearest_split(below, a0, aw, c0, bw);
                const double above = below + PI;
                if (!none && std::abs(wrap(first - below)) > SPLIT_TOL && arc(above, a0, aw) && arc(above, c0, bw))
                    first = above;
            }
            third = kind == 1 ? total - first : first - total;
            first = wrap(first);
            third = wrap(third);
        }
        theta(d0) = first;
        theta(d0 + 1) = t;
        theta(d0 + 2) = third;
    }
    theta(3) = theta4;
}

// DH angles theta (7,) of one GC (signs g2, g6) at psi from its GC4's joint coefficients
// coef (6, 2, 3), split coefficients split (6, 2, 3), singular points sing (4,), degenerate
// sides deg (2,) and theta4. `seed` (7,) DH angles picks the split when has_seed.
inline void joints_at(const View<const double, 3>& coef, const View<const double, 3>& split,
                      const View<const double, 1>& sing, const View<const std::int8_t, 1>& deg, double theta4,
                      double g2, double g6, double psi, const JointArgs& ja, const View<const double, 1>& seed,
                      bool has_seed, const View<double, 1>& theta) {
    SingularReady src{split, sing, deg};
    joints_at_from(coef, src, theta4, g2, g6, psi, std::sin(psi), std::cos(psi), ja, seed, has_seed, theta);
}

// Joint coordinates of DH angles theta (7,) into q (7,); whether all are within the limits.
inline bool to_joints(const View<const double, 1>& theta, const JointArgs& ja, const View<double, 1>& q) {
    bool ok = true;
    for (int j = 0; j < 7; ++j) {
        double v = ja.sign(j) * (theta(j) - ja.offset(j));
        const double lo = ja.lower(j), hi = ja.upper(j);
        if (!ja.identity) {
            const double shifted = lo + wrap_mod(v - lo, TWO_PI);
            const double below = shifted - TWO_PI;
            v = (shifted > hi && (lo - below) < (shifted - hi)) ? below : shifted;
        }
        q(j) = v;
        ok = ok && lo - LIMIT_TOL <= v && v <= hi + LIMIT_TOL;
    }
    return ok;
}

// A joint computed at a limit may land past it: by a few ulps anywhere, and near a
// singular side (theta_2 or theta_6 near 0 or pi) by up to ~eps / |sin theta_2| rad, since
// theta_1 and theta_3 (theta_5, theta_7) turn at up to 1 / |sin theta_2| rad per rad of psi and
// an arm angle at a limit (an endpoint, a root of coefficients of order 1) is known to
// ~eps. Such a joint is put exactly onto its limit: alone where it is past by at most
// ALONE_TOL (the tool moves by at most ALONE_TOL times the arm's reach), or, on a side
// near singular, with its partner turned the other way by the same DH angle, so that the
// sum theta_1 + theta_3 (difference, near pi) is kept and R_s moves by at most
// 2 |sin theta_2| times the shift, allowed up to PAIR_TOL: the tool then moves by at most
// 2 PAIR_TOL times the reach, what a split in the singular window (tilt <= SINGULAR_TOL)
// moves it by already (the partner must stay within its limits, or land on one to
// ALONE_TOL, both joints of the pair being on limits). Past those bounds the joints are left as computed (`within` then says false).
constexpr double ALONE_TOL = 1e-12;
constexpr double PAIR_TOL = 1e-12;

// q (7,) of DH angles theta (7,) settled onto the limits (the rule above).
inline void settle_onto_limits(const View<const double, 1>& theta, const JointArgs& ja, const View<double, 1>& q) {
    for (int j = 0; j < 7; ++j) {
        const double lo = ja.lower(j), hi = ja.upper(j);
        const double v = q(j);
        if (v >= lo && v <= hi) continue;
        const double limit = v > hi ? hi : lo;
        const double over = std::abs(v - limit);
        if (over <= ALONE_TOL) {
            q(j) = limit;
            continue;
        }
        if (j == 1 || j == 3 || j == 5) continue;
        const int side = j < 3 ? 0 : 1;
        const double t = theta(4 * side + 1);
        if (!(over * std::abs(std::sin(t)) <= PAIR_TOL)) continue;
        const int k = j == 4 * side ? 4 * side + 2 : 4 * side;  // the partner
        // q = sign (theta - offset): the DH shift of j, and the partner's opposite one
        // (the same one for the difference, cos theta_2 < 0).
        const double dth = (limit - v) * ja.sign(j);
        const double dk = (std::cos(t) > 0.0 ? -dth : dth) * ja.sign(k);
        double qk = q(k) + dk;
        // Both on limits (the pose fixing their sum): the partner lands on its own to round-off.
        if (qk < ja.lower(k) && ja.lower(k) - qk <= ALONE_TOL) qk = ja.lower(k);
        if (qk > ja.upper(k) && qk - ja.upper(k) <= ALONE_TOL) qk = ja.upper(k);
        if (qk >= ja.lower(k) && qk <= ja.upper(k)) {
            q(j) = limit;
            q(k) = qk;
        }
    }
}

// The GCs `gcs` of one entry (plane arrays of one pose, status, psi) into q (G, 7) and
// within (G,); theta (7,) is work.
// solve_entry with one pose's plane arrays from `planes` (coef(i4), theta4(i4), and
// singular(i4), the source of joints_at_from); sin and cos of psi taken once per entry.
template <class Planes>
inline void solve_entry_from(Planes& planes, int status, double psi, const View<const std::int64_t, 1>& gcs,
                             const JointArgs& ja, const View<const double, 1>& seed, bool has_seed,
                             const View<double, 2>& q, const View<bool, 1>& within, const View<double, 1>& theta) {
    const double s = std::sin(psi), c = std::cos(psi);
    for (idx k = 0; k < gcs.shape[0]; ++k) {
        const std::int64_t gc = gcs(k);
        const idx i4 = GC_SIGNS[gc][1] > 0 ? 0 : 1;
        if (status != OK) {
            q[k].fill(std::numeric_limits<double>::quiet_NaN());
            within(k) = false;
            continue;
        }
        auto src = planes.singular(i4);
        joints_at_from(planes.coef(i4), src, planes.theta4(i4), static_cast<double>(GC_SIGNS[gc][0]),
                       static_cast<double>(GC_SIGNS[gc][2]), psi, s, c, ja, seed, has_seed, theta);
        to_joints(theta, ja, q[k]);
        settle_onto_limits(theta, ja, q[k]);
        bool ok = true;
        for (int j = 0; j < 7; ++j) ok = ok && ja.lower(j) - LIMIT_TOL <= q(k, j) && q(k, j) <= ja.upper(j) + LIMIT_TOL;
        within(k) = ok;
    }
}

// Plane arrays of one pose computed already: coef, split (2, 6, 2, 3), sing (2, 4), deg
// (2, 2), theta4 (2,).
struct PlanesReady {
    View<const double, 4> co, sp;
    View<const double, 2> sg;
    View<const std::int8_t, 2> dg;
    View<const double, 1> t4;
    View<const double, 3> coef(idx i4) const { return co[i4]; }
    double theta4(idx i4) const { return t4(i4); }
    SingularReady singular(idx i4) const { return SingularReady{sp[i4], sg[i4], dg[i4], false}; }
};

inline void solve_entry(const View<const double, 4>& coef, const View<const double, 4>& split,
                        const View<const double, 2>& sing, const View<const std::int8_t, 2>& deg,
                        const View<const double, 1>& theta4, int status, double psi,
                        const View<const std::int64_t, 1>& gcs, const JointArgs& ja,
                        const View<const double, 1>& seed, bool has_seed, const View<double, 2>& q,
                        const View<bool, 1>& within, const View<double, 1>& theta) {
    PlanesReady planes{coef, split, sing, deg, theta4};
    solve_entry_from(planes, status, psi, gcs, ja, seed, has_seed, q, within, theta);
}

// The GC4 indices [lo, hi) that the GCs `gcs` need.
struct G4Range {
    int lo, hi;
};
inline G4Range g4_range(const View<const std::int64_t, 1>& gcs) {
    bool need0 = false, need1 = false;
    for (idx k = 0; k < gcs.shape[0]; ++k) {
        if (GC_SIGNS[gcs(k)][1] > 0) need0 = true;
        else need1 = true;
    }
    return {need0 ? 0 : 1, need1 ? 2 : 1};
}

// Largest orthonormality tolerance of the pose check for which the singular data are
// computed lazily (joints_at_from: the tilt at least ~NEAR_SINGULAR away from the near-singular
// forms needs f^2 + tilt^2 = 1 to well within NEAR_SINGULAR^2 = 1e-4); above it, eagerly.
constexpr double LAZY_ORTH_TOL = 1e-6;

// One pose's arm plane: the work of ik_range between poses. compute() makes the plane and the
// joint coefficients; the split coefficients, singular points and degenerate sides follow at
// the first entry that needs them (joints_at_from), most entries of most poses needing none.
struct PlaneState {
    plane::PlaneWork work;
    Small<double, 3> x_sw;
    Small<double, 2> theta4_s;
    Small<double, 2, 3, 3, 3> shoulder, wrist;
    Small<double, 2, 6, 2, 3> coef_s, split_s;
    Small<double, 2, 4> sing_s;
    Small<std::int8_t, 2, 2> deg_s;
    int g_lo = 0, g_hi = 0;
    bool lazy = false, done = false;
    int window = 0;  // the plane's window flag (plane::PlaneResult)

    // The plane of pose p (4, 4) for GC4 g_lo..g_hi-1 (at a bend in a window, NaN: bend 0); its status.
    int compute(const View<const double, 2>& p, const plane::PlaneArgs& args, int lo, int hi, double bend = NAN) {
        auto sh = shoulder.view(), wr = wrist.view();
        const plane::PlaneResult pr = plane::plane_range(p, args, x_sw.view(), theta4_s.view(), sh, wr, work, lo, hi, bend);
        const int st = pr.status;
        window = pr.window;
        plane::coefficients_range(sh, wr, coef_s.view(), lo, hi);
        g_lo = lo;
        g_hi = hi;
        done = false;
        lazy = args.orth_tol <= LAZY_ORTH_TOL;
        if (!lazy) ensure();
        return st;
    }
    void ensure() {
        if (done) return;
        singular::split_coefficients_range(shoulder.view(), wrist.view(), split_s.view(), g_lo, g_hi);
        singular::singular_range(coef_s.view(), split_s.view(), sing_s.view(), deg_s.view(), g_lo, g_hi);
        done = true;
    }

    // The source of joints_at_from for GC4 i4: views of this state's arrays, filled on ensure().
    struct Lazy {
        PlaneState* ps;
        View<const double, 3> split;
        View<const double, 1> sing;
        View<const std::int8_t, 1> deg;
        bool lazy;
        void ensure() const { ps->ensure(); }
    };
    View<const double, 3> coef(idx i4) { return View<const double, 4>(coef_s.view())[i4]; }
    double theta4(idx i4) { return theta4_s.mem[static_cast<std::size_t>(i4)]; }
    Lazy singular(idx i4) {
        return Lazy{this, View<const double, 4>(split_s.view())[i4], View<const double, 2>(sing_s.view())[i4],
                    View<const std::int8_t, 2>(deg_s.view())[i4], lazy};
    }
};

// IK of entries first..stop-1, entry k = (pose pose_idx[k] of pose (n, 4, 4), psi[k]), for
// the GC indices gcs (G,), into q (m, G, 7) [rad], status (m,) and within (m, G). seed is
// (m, 7) DH angles when has_seed (else any (1, 7)). Disjoint ranges may run in parallel.
inline void ik_range(const View<const double, 3>& pose, const View<const std::int64_t, 1>& pose_idx,
                     const View<const double, 1>& psi, const View<const std::int64_t, 1>& gcs,
                     const plane::PlaneArgs& args, const JointArgs& ja, const View<const double, 2>& seed,
                     bool has_seed, const View<double, 3>& q, const View<std::int8_t, 1>& status,
                     const View<bool, 2>& within, idx first, idx stop) {
    const G4Range g = g4_range(gcs);
    PlaneState ps;
    Small<double, 7> theta;
    idx last = -1;
    int st = 0;
    for (idx k = first; k < stop; ++k) {
        const idx i = pose_idx(k);
        if (i != last) {
            st = ps.compute(pose[i], args, g.lo, g.hi);
            last = i;
        }
        status(k) = static_cast<std::int8_t>(st);
        solve_entry_from(ps, st, psi(k), gcs, ja, has_seed ? seed[k] : seed[0], has_seed, q[k], within[k],
                         theta.view());
    }
}

// ik_range from arm planes already computed (arrays (n, ...) as in armangle.arm_plane.ArmPlane),
// entries k = (plane plane_idx[k], psi[k]), all m of them, into q (m, G, 7), out_status (m,)
// and within (m, G); entries first..stop-1 only where given.
inline void ik_from_planes(const View<const double, 5>& coef, const View<const double, 5>& split,
                           const View<const double, 3>& sing, const View<const std::int8_t, 3>& deg,
                           const View<const double, 2>& theta4, const View<const std::int8_t, 1>& status,
                           const View<const std::int64_t, 1>& plane_idx, const View<const double, 1>& psi,
                           const View<const std::int64_t, 1>& gcs, const JointArgs& ja,
                           const View<const double, 2>& seed, bool has_seed, const View<double, 3>& q,
                           const View<std::int8_t, 1>& out_status, const View<bool, 2>& within, idx first = 0,
                           idx stop = -1) {
    Small<double, 7> theta;
    const idx m = stop < 0 ? psi.shape[0] : stop;
    for (idx k = first; k < m; ++k) {
        const idx i = plane_idx(k);
        out_status(k) = status(i);
        solve_entry(coef[i], split[i], sing[i], deg[i], theta4[i], status(i), psi(k), gcs, ja,
                    has_seed ? seed[k] : seed[0], has_seed, q[k], within[k], theta.view());
    }
}

// The PlaneArgs of a flat pack (138,), as views into it.
inline plane::PlaneArgs unpack_plane(const double* pack) {
    plane::PlaneArgs a;
    a.dh0_inv = View<const double, 2>(pack + DH0_INV, {4, 4});
    a.tool_inv = View<const double, 2>(pack + TOOL_INV, {4, 4});
    a.use_dh0 = pack[FLAGS] != 0.0;
    a.use_tool = pack[FLAGS + 1] != 0.0;
    a.geom = View<const double, 1>(pack + GEOM, {6});
    a.cos_alpha = View<const double, 1>(pack + CA, {7});
    a.sin_alpha = View<const double, 1>(pack + SA, {7});
    a.orth_tol = pack[TOLS];
    a.reach_tol = pack[TOLS + 1];
    return a;
}

// The JointArgs of a flat pack, as views into it.
inline JointArgs unpack_joints(const double* pack) {
    JointArgs j;
    j.sign = View<const double, 1>(pack + SIGN, {7});
    j.offset = View<const double, 1>(pack + OFFSET, {7});
    j.lower = View<const double, 1>(pack + LOWER, {7});
    j.upper = View<const double, 1>(pack + UPPER, {7});
    j.start = View<const double, 1>(pack + START, {7});
    j.width = View<const double, 1>(pack + WIDTH, {7});
    j.identity = pack[IDENTITY] != 0.0;
    return j;
}

struct Unpacked {
    plane::PlaneArgs plane;
    JointArgs joints;
};

// The PlaneArgs and JointArgs of a flat pack (contiguous, PACK_SIZE entries).
inline Unpacked unpack_args(const double* pack) { return {unpack_plane(pack), unpack_joints(pack)}; }

// ik_range with the arm's constants in a flat pack.
inline void ik_packed(const View<const double, 3>& pose, const View<const std::int64_t, 1>& pose_idx,
                      const View<const double, 1>& psi, const View<const std::int64_t, 1>& gcs, const double* pack,
                      const View<const double, 2>& seed, bool has_seed, const View<double, 3>& q,
                      const View<std::int8_t, 1>& status, const View<bool, 2>& within, idx first, idx stop) {
    const Unpacked u = unpack_args(pack);
    ik_range(pose, pose_idx, psi, gcs, u.plane, u.joints, seed, has_seed, q, status, within, first, stop);
}

// IK of one pose (4, 4) at one arm angle for the GC indices gcs (G,) into q (G, 7) and
// within (G,); returns the status. The same arithmetic as ik_range.
// In a window with no bend given, the status has plane::WINDOW_BIT or-ed in (q is bend 0's).
inline int ik_single(const View<const double, 2>& pose, double psi, const View<const std::int64_t, 1>& gcs,
                     const double* pack, const View<double, 2>& q, const View<bool, 1>& within, double bend = NAN) {
    const Unpacked u = unpack_args(pack);
    const G4Range g = g4_range(gcs);
    PlaneState ps;
    const int st = ps.compute(pose, u.plane, g.lo, g.hi, bend);
    Small<double, 7> theta, no_seed;
    solve_entry_from(ps, st, psi, gcs, u.joints, no_seed.view(), false, q, within, theta.view());
    return st | (ps.window != 0 && st == plane::OK && std::isnan(bend) ? plane::WINDOW_BIT : 0);
}

// Tool poses out (n, 4, 4) of joint vectors q (n, 7) [rad]: the map q -> DH angle, then
// plane::fk.
inline void fk_packed(const View<const double, 2>& q, const double* pack, const View<double, 3>& out) {
    const idx n = q.shape[0];
    Buf<double, 2> theta({n, 7});
    for (idx i = 0; i < n; ++i)
        for (idx j = 0; j < 7; ++j) theta.v(i, j) = pack[SIGN + j] * q(i, j) + pack[OFFSET + j];
    plane::fk(theta.v, View<const double, 1>(pack + D, {7}), View<const double, 1>(pack + CA, {7}),
              View<const double, 1>(pack + SA, {7}), View<const double, 2>(pack + DH0, {4, 4}),
              View<const double, 2>(pack + TOOL, {4, 4}), pack[FLAGS] != 0.0, pack[FLAGS + 1] != 0.0, out);
}

// The tool pose out (4, 4) of one joint vector q (7,) [rad]; false (and NaN) where q is not
// finite.
inline bool fk_single(const View<const double, 1>& q, const double* pack, const View<double, 2>& out) {
    for (idx j = 0; j < 7; ++j) {
        if (!std::isfinite(q(j))) {
            out.fill(std::numeric_limits<double>::quiet_NaN());
            return false;
        }
    }
    Small<double, 1, 7> theta;
    auto th = theta.view();
    for (idx j = 0; j < 7; ++j) th(0, j) = pack[SIGN + j] * q(j) + pack[OFFSET + j];
    View<double, 3> o;
    o.data = out.data;
    o.shape[0] = 1;
    o.shape[1] = out.shape[0];
    o.shape[2] = out.shape[1];
    o.stride[0] = 16;
    o.stride[1] = out.stride[0];
    o.stride[2] = out.stride[1];
    plane::fk(th, View<const double, 1>(pack + D, {7}), View<const double, 1>(pack + CA, {7}),
              View<const double, 1>(pack + SA, {7}), View<const double, 2>(pack + DH0, {4, 4}),
              View<const double, 2>(pack + TOOL, {4, 4}), pack[FLAGS] != 0.0, pack[FLAGS + 1] != 0.0, o);
    return true;
}

}  // namespace armangle::ik

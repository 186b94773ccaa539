// Certified collision-free arm angles (armangle.collision.free): the closed-form distances of
// armangle.collision.distance, the joint rate bounds over an arc of armangle.collision.rates,
// the body speed bounds of armangle.collision.model and the covering loop itself, for one
// pose and all its GCs at a time.
//
// The certificate and the rules are those of the Python module (docs/collision.md): over
// an arc every body moves at most at its speed bound v, so a pair at distance d at the
// midpoint psi_0 with g = d - clearance stays farther than the clearance for
// |psi - psi_0| < (g - DISTANCE_SLACK) / (v_a + v_b) when every pair has g > DISTANCE_SLACK
// (a free ball), and one pair with g < -DISTANCE_SLACK stays closer for
// |psi - psi_0| < (-g - DISTANCE_SLACK) / (v_a + v_b) (a colliding ball). The numpy loop
// queried every open gap of a round at once; here each gap is queried on its own, depth
// first, its depth the numpy round it would have been queried in: the same queries, the
// same balls and the same gaps (MAX_ROUNDS rounds deep at most), so the same free pieces.
//
// Convex pairs (a mesh's hull grown by a radius) go through armangle::gjk::hull_distance
// (cpp/gjk.hpp) where that header exists: its lower bound certifies free balls and its upper
// bound colliding ones. Without it a scene with convex pairs is refused (the Python keeps
// such scenes on its own path).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common.hpp"
#include "ik.hpp"
#include "plane.hpp"
#include "view.hpp"

#if defined(__has_include)
#if __has_include("gjk.hpp")
#include "gjk.hpp"
#define ARMANGLE_HAVE_GJK 1
#endif
#endif
#ifndef ARMANGLE_HAVE_GJK
#define ARMANGLE_HAVE_GJK 0
#endif

namespace armangle::collision {

// Taken off every distance before it certifies anything [m] (free.py's DISTANCE_SLACK).
constexpr double DISTANCE_SLACK = 1e-12;
// A gap between two free arcs is queried on until it is FLOOR * tol wide.
constexpr double FLOOR = 1e-3;
// Depth (numpy rounds) of queries before the gaps still open are given up as not free.
constexpr int MAX_ROUNDS = 200;
// Relative widening of each sinusoid's range for round-off (rates.py's RATE_SLACK).
constexpr double RATE_SLACK = 1e-12;
// Pair kinds: capsule-capsule, capsule-box (the capsule first), convex (a hull either side).
constexpr std::int8_t PAIR_CAPSULES = 0, PAIR_BOX = 1, PAIR_CONVEX = 2;
// Frame index of the world in a scene's `frame` (DH frames are 0..7).
constexpr idx WORLD_FRAME = 8;
constexpr bool HAVE_GJK = ARMANGLE_HAVE_GJK != 0;

constexpr double INF = std::numeric_limits<double>::infinity();

inline double dot3(const double* u, const double* v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }

// num / den where den > 0, else 0 (distance.py's _div).
inline double div0(double num, double den) { return den > 0.0 ? num / den : 0.0; }

// numpy's clip(x, 0, 1).
inline double clip01(double x) { return std::min(std::max(x, 0.0), 1.0); }

// numpy's minimum / maximum: NaN if either is NaN.
inline double np_min(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? a + b : (b < a ? b : a); }
inline double np_max(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? a + b : (b > a ? b : a); }

// Distance between the segments p1 -> q1 and p2 -> q2 [m] (distance.py's segment_distance:
// the closest points of the lines, clamped to the segments; parallel and zero-length
// segments included).
inline double segment_distance(const double* p1, const double* q1, const double* p2, const double* q2) {
    double d1[3], d2[3], r[3];
    for (int i = 0; i < 3; ++i) {
        d1[i] = q1[i] - p1[i];
        d2[i] = q2[i] - p2[i];
        r[i] = p1[i] - p2[i];
    }
    const double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
    const double c = dot3(d1, r), b = dot3(d1, d2);
    const double denom = a * e - b * b;
    const bool skew = denom > 1e-14 * std::max(a * e, 1e-300);
    double s = skew ? clip01(div0(b * f - c * e, denom)) : 0.0;
    if (!(e > 0.0)) s = clip01(div0(-c, a));  // a point: the closest point of segment 1
    double t = div0(b * s + f, e);
    const bool low = t < 0.0, high = t > 1.0;
    t = clip01(t);
    if (low) s = clip01(div0(-c, a));
    else if (high) s = clip01(div0(b - c, a));
    double diff[3];
    for (int i = 0; i < 3; ++i) diff[i] = p1[i] + s * d1[i] - p2[i] - t * d2[i];
    return std::sqrt(dot3(diff, diff));
}

// Distance of a point p in a box's frame to the box of half extents `half`.
inline double point_box_distance(const double* p, const double* half) {
    double o[3];
    for (int i = 0; i < 3; ++i) o[i] = std::max(std::abs(p[i]) - half[i], 0.0);
    return std::sqrt(dot3(o, o));
}

// Whether the segment p -> p + d (box frame) meets the box (slab clipping).
inline bool segment_meets_box(const double* p, const double* d, const double* half) {
    double enter = -INF, leave = INF;
    for (int i = 0; i < 3; ++i) {
        double lo, hi;
        if (d[i] == 0.0) {
            const bool inside = std::abs(p[i]) <= half[i];
            lo = inside ? -INF : INF;
            hi = inside ? INF : -INF;
        } else {
            const double t1 = (-half[i] - p[i]) / d[i], t2 = (half[i] - p[i]) / d[i];
            lo = np_min(t1, t2);
            hi = np_max(t1, t2);
        }
        enter = np_max(enter, lo);
        leave = np_min(leave, hi);
    }
    return np_max(enter, 0.0) <= np_min(leave, 1.0);
}

// Distance between the segment p -> q (world) and a box given by its world-to-box transform
// inv (4, 4, row-major) and half extents [m] (distance.py's segment_box_distance: zero where
// they meet, else the least of the ends' distances and the distances to the 12 edges).
inline double segment_box_distance(const double* p, const double* q, const double* inv, const double* half) {
    double pb[3], qb[3], d[3];
    for (int i = 0; i < 3; ++i) {
        pb[i] = inv[4 * i] * p[0] + inv[4 * i + 1] * p[1] + inv[4 * i + 2] * p[2] + inv[4 * i + 3];
        qb[i] = inv[4 * i] * q[0] + inv[4 * i + 1] * q[1] + inv[4 * i + 2] * q[2] + inv[4 * i + 3];
    }
    for (int i = 0; i < 3; ++i) d[i] = qb[i] - pb[i];
    if (segment_meets_box(pb, d, half)) return 0.0;
    double out = np_min(point_box_distance(pb, half), point_box_distance(qb, half));
    double along = INF;
    bool first = true;
    for (int axis = 0; axis < 3; ++axis) {
        const int o1 = axis == 0 ? 1 : 0, o2 = axis == 2 ? 1 : 2;
        for (int s1 = -1; s1 <= 1; s1 += 2) {
            for (int s2 = -1; s2 <= 1; s2 += 2) {
                double a[3], b[3];
                a[o1] = b[o1] = s1 * half[o1];
                a[o2] = b[o2] = s2 * half[o2];
                a[axis] = -half[axis];
                b[axis] = half[axis];
                const double de = segment_distance(pb, qb, a, b);
                along = first ? de : np_min(along, de);
                first = false;
            }
        }
    }
    return np_min(out, along);
}

// The range (min, max) of a sin + b cos + c over the arc [lo, hi] (width hi - lo <= 2 pi) from
// the constants of the sinusoid (amp = hypot(a, b), top = atan2(a, b)) and sin and cos of the
// ends, widened by RATE_SLACK of the coefficients' size (rates.py's sinusoid_range).
struct Sinusoid {
    double a = 0.0, b = 0.0, c = 0.0, amp = 0.0, top = 0.0, top_pi = 0.0, slack = 0.0;
    void set(double a_, double b_, double c_) {
        a = a_;
        b = b_;
        c = c_;
        amp = std::hypot(a, b);
        top = std::atan2(a, b);
        top_pi = top + PI;
        slack = RATE_SLACK * (amp + std::abs(c));
    }
};

struct Arc {
    double lo, hi, width, sin_lo, cos_lo, sin_hi, cos_hi;
};

inline Arc make_arc(double lo, double hi) { return {lo, hi, hi - lo, std::sin(lo), std::cos(lo), std::sin(hi), std::cos(hi)}; }

inline void sinusoid_range(const Sinusoid& f, const Arc& arc, double& fmin, double& fmax) {
    const double f_lo = f.a * arc.sin_lo + f.b * arc.cos_lo + f.c;
    const double f_hi = f.a * arc.sin_hi + f.b * arc.cos_hi + f.c;
    const bool has_max = wrap_mod(f.top - arc.lo, TWO_PI) <= arc.width;
    const bool has_min = wrap_mod(f.top_pi - arc.lo, TWO_PI) <= arc.width;
    fmin = has_min ? f.c - f.amp : np_min(f_lo, f_hi);
    fmax = has_max ? f.c + f.amp : np_max(f_lo, f_hi);
    fmin -= f.slack;
    fmax += f.slack;
}

inline double absmax(double lo, double hi) { return np_max(std::abs(lo), std::abs(hi)); }
inline double minsq(double lo, double hi) { return (lo <= 0.0 && hi >= 0.0) ? 0.0 : np_min(lo * lo, hi * hi); }

// The sinusoids of one GC4's six psi joints (joints 1, 2, 3, 5, 6, 7): value and derivative
// of the numerator (row 0) and denominator (row 1); the cos-type joints (2 and 6, indices 1
// and 4) use row 0 only.
struct JointSinusoids {
    Sinusoid val[6][2], der[6][2];
};

// coef (6, 2, 3) of one GC4 of the arm plane.
inline void joint_sinusoids(const View<const double, 3>& coef, JointSinusoids& out) {
    for (int j = 0; j < 6; ++j) {
        for (int r = 0; r < 2; ++r) {
            const double a = coef(j, r, 0), b = coef(j, r, 1), c = coef(j, r, 2);
            out.val[j][r].set(a, b, c);
            out.der[j][r].set(-b, a, 0.0);  // d/dpsi: a cos - b sin
        }
    }
}

// Upper bounds of |d theta / d psi| of the six psi joints over the arc (inf where no finite
// bound holds) into rate (6,) (rates.py's joint_rate_bounds).
inline void joint_rate_bounds(const JointSinusoids& js, const Arc& arc, double* rate) {
    for (int j = 0; j < 6; ++j) {
        double v0lo, v0hi, d0lo, d0hi;
        sinusoid_range(js.val[j][0], arc, v0lo, v0hi);
        sinusoid_range(js.der[j][0], arc, d0lo, d0hi);
        const double num_abs = absmax(v0lo, v0hi), dnum = absmax(d0lo, d0hi);
        if (j == 1 || j == 4) {
            const double top = np_min(num_abs * num_abs, 1.0);
            rate[j] = top < 1.0 ? dnum / std::sqrt(1.0 - top) : INF;
            continue;
        }
        double v1lo, v1hi, d1lo, d1hi;
        sinusoid_range(js.val[j][1], arc, v1lo, v1hi);
        sinusoid_range(js.der[j][1], arc, d1lo, d1hi);
        const double den_abs = absmax(v1lo, v1hi), dden = absmax(d1lo, d1hi);
        const double floor = minsq(v0lo, v0hi) + minsq(v1lo, v1hi);
        rate[j] = floor > 0.0 ? (dnum * den_abs + num_abs * dden) / floor : INF;
    }
}

// A scene as the arrays of armangle.collision.model.scene_arrays (body b: its frame 0..7 or
// WORLD_FRAME, npts[b] hull points ends[b] in it, radius, the constant speed factor rho, and
// for boxes the world-to-box transform and half extents; pairs (i, j) of kinds PAIR_*), with
// each convex body's vertices (in its frame) verts[vstart[b]:vstart[b + 1]].
struct Scene {
    View<const std::int64_t, 1> frame, npts;
    View<const double, 3> ends;
    View<const double, 1> radius, rho;
    View<const std::int64_t, 2> pairs;
    View<const std::int8_t, 1> kind;
    View<const double, 3> box_inverse;
    View<const double, 2> half;
    View<const double, 2> verts;
    View<const std::int64_t, 1> vstart;
    double gjk_eps = 1e-9;
    // per vertex row its first neighbour in adj (n_vertices + 1 entries), and the neighbours
    // (indices within the body); an empty range: that body's supports scan every vertex
    View<const std::int32_t, 1> adj_start, adj;
};

// The arm's constants of a flat pack (cpp/ik.hpp's layout).
struct Arm {
    const double* pack;
    plane::PlaneArgs plane;
    ik::JointArgs joints;
    explicit Arm(const double* p) : pack(p) {
        const ik::Unpacked u = ik::unpack_args(p);
        plane = u.plane;
        joints = u.joints;
    }
};

// Work of one pose: its plane, its joint sinusoids, and the buffers of one evaluation.
class PoseCover {
  public:
    PoseCover(const Arm& arm, const Scene& scene, double clearance, double tol)
        : arm_(arm), sc_(scene), clearance_(clearance), tol_(tol) {
        const idx nb = scene.frame.shape[0], np_ = scene.pairs.shape[0];
        use_dh0_ = arm.plane.use_dh0;
        for (idx b = 0; b < nb; ++b) {
            const idx f = scene.frame(b);
            need_frame_[f] = true;
            if (f == 3 || f == 4) turning_ = true;
        }
        if (turning_) need_frame_[1] = need_frame_[5] = true;
        double* w8 = world_ + 16 * WORLD_FRAME;
        for (int i = 0; i < 16; ++i) w8[i] = (i % 5 == 0) ? 1.0 : 0.0;
        hull_.assign(static_cast<std::size_t>(nb * 8 * 3), 0.0);
        speed_.assign(static_cast<std::size_t>(nb), 0.0);
        g_free_.assign(static_cast<std::size_t>(np_), 0.0);
        g_hit_.assign(static_cast<std::size_t>(np_), 0.0);
        for (idx p = 0; p < np_; ++p) {
            if (scene.kind(p) == PAIR_CONVEX && !HAVE_GJK)
                throw std::invalid_argument("collision: convex pairs need cpp/gjk.hpp, which this build lacks");
        }
        // Each convex body's bounding sphere in its frame (centre of its vertices' box, radius
        // the farthest vertex plus the body's radius, widened for rounding): the distance of
        // two spheres is a lower bound of the pair's, which spares GJK where it cannot matter.
        sphere_.assign(static_cast<std::size_t>(nb * 4), 0.0);
        for (idx b = 0; b < nb; ++b) {
            const idx v0 = scene.vstart(b), v1 = scene.vstart(b + 1);
            if (v1 == v0) continue;
            double lo[3], hi[3];
            for (int c = 0; c < 3; ++c) lo[c] = hi[c] = scene.verts(v0, c);
            for (idx r = v0; r < v1; ++r)
                for (int c = 0; c < 3; ++c) {
                    lo[c] = std::min(lo[c], scene.verts(r, c));
                    hi[c] = std::max(hi[c], scene.verts(r, c));
                }
            double* sp = &sphere_[static_cast<std::size_t>(4 * b)];
            for (int c = 0; c < 3; ++c) sp[c] = 0.5 * (lo[c] + hi[c]);
            double far = 0.0;
            for (idx r = v0; r < v1; ++r) {
                double d2 = 0.0;
                for (int c = 0; c < 3; ++c) d2 += (scene.verts(r, c) - sp[c]) * (scene.verts(r, c) - sp[c]);
                far = std::max(far, std::sqrt(d2));
            }
            sp[3] = (far + scene.radius(b)) * (1.0 + 1e-12) + 1e-12;
        }
    }

    // The arm plane of pose p (4, 4); its status (ik::OK when the pose is valid).
    int set_pose(const View<const double, 2>& pose) {
        status_ = ps_.compute(pose, arm_.plane, 0, 2);
        if (status_ == ik::OK) {
            for (int g4 = 0; g4 < 2; ++g4) joint_sinusoids(ps_.coef(g4), sinusoids_[g4]);
        }
        return status_;
    }

    // The certified free pieces of GC k from its feasible intervals iv (count, 2), sorted and
    // merged, appended to `free` as (lo, hi) pairs; returns the evaluations made.
    std::int64_t cover(int k, const View<const double, 2>& iv, idx count, std::vector<double>& free) {
        free.clear();
        if (count == 0 || status_ != ik::OK) return 0;
        if (sc_.pairs.shape[0] == 0) {  // nothing to check: the feasible set is free
            for (idx i = 0; i < count; ++i) {
                free.push_back(iv(i, 0));
                free.push_back(iv(i, 1));
            }
            return 0;
        }
        gc_ = k;
        g4_ = ik::GC_SIGNS[k][1] > 0 ? 0 : 1;
        pieces_.clear();
        stack_.clear();
        const bool wraps = iv(0, 0) == -PI && iv(count - 1, 1) == PI;
        for (idx i = count - 1; i >= 0; --i) {
            const double lo = iv(i, 0), hi = iv(i, 1);
            stack_.push_back({lo, hi, lo == -PI && wraps, hi == PI && wraps, 0});
        }
        std::int64_t evaluations = 0;
        while (!stack_.empty()) {
            const Gap gap = stack_.back();
            stack_.pop_back();
            const double mid = 0.5 * (gap.lo + gap.hi);
            double radius;
            const bool is_free = query(mid, gap.lo, gap.hi, radius);
            ++evaluations;
            const double a = np_max(gap.lo, mid - radius), b = np_min(gap.hi, mid + radius);
            if (is_free && b > a) pieces_.emplace_back(a, b);
            if (gap.depth + 1 >= MAX_ROUNDS) continue;
            // the right gap pushed first, so that the left one is queried first
            push({b, gap.hi, is_free, gap.right, gap.depth + 1});
            push({gap.lo, a, gap.left, is_free, gap.depth + 1});
        }
        std::sort(pieces_.begin(), pieces_.end(),
                  [](const std::pair<double, double>& x, const std::pair<double, double>& y) { return x.first < y.first; });
        for (std::size_t i = 0; i < pieces_.size(); ++i) {
            const double lo = std::min(std::max(pieces_[i].first, -PI), PI);
            const double hi = std::min(std::max(pieces_[i].second, -PI), PI);
            if (!free.empty() && lo <= free.back()) {
                free.back() = std::max(free.back(), hi);
            } else {
                free.push_back(lo);
                free.push_back(hi);
            }
        }
        return evaluations;
    }

    // The bounds (lower, upper) of every pair's distance [m] at psi for GC k into lower and
    // upper (n_pairs,) (equal but for convex pairs), after set_pose: the covering's own values.
    void distances_at(int k, double psi, double* lower, double* upper) {
        gc_ = k;
        g4_ = ik::GC_SIGNS[k][1] > 0 ? 0 : 1;
        place(psi);
        for (idx p = 0; p < sc_.pairs.shape[0]; ++p) pair_distance(p, lower[p], upper[p]);
    }

  private:
    void pair_distance(idx p, double& lower, double& upper) const {
        const idx i = sc_.pairs(p, 0), j = sc_.pairs(p, 1);
        const double* hi_ = &hull_[static_cast<std::size_t>(i * 24)];
        if (sc_.kind(p) == PAIR_CAPSULES) {
            const double* hj = &hull_[static_cast<std::size_t>(j * 24)];
            lower = upper = segment_distance(hi_, hi_ + 3, hj, hj + 3) - sc_.radius(i) - sc_.radius(j);
        } else if (sc_.kind(p) == PAIR_BOX) {
            double inv[16];
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) inv[4 * r + c] = sc_.box_inverse(j, r, c);
            const double h[3] = {sc_.half(j, 0), sc_.half(j, 1), sc_.half(j, 2)};
            lower = upper = segment_box_distance(hi_, hi_ + 3, inv, h) - sc_.radius(i);
        } else {
            convex_distance(i, j, lower, upper);
        }
    }

    struct Gap {
        double lo, hi;
        bool left, right;  // whether the arm angles beyond each end are free
        int depth;
    };

    void push(const Gap& g) {
        const double floor = (g.left && g.right) ? FLOOR * tol_ : tol_;
        if (g.hi - g.lo > floor) stack_.push_back(g);
    }

    // The world pose (row-major 4 x 4) of frame f of this evaluation.
    const double* world(idx f) const { return world_ + 16 * f; }

    // Distances, speeds and the certified ball at psi = mid over the arc [lo, hi]: whether
    // the ball is free, and its radius (0 where nothing is certified).
    bool query(double mid, double lo, double hi, double& radius) {
        place(mid);
        const idx nb = sc_.frame.shape[0], np_ = sc_.pairs.shape[0];
        // body speeds over the arc
        double rate[6];
        joint_rate_bounds(sinusoids_[g4_], make_arc(lo, hi), rate);
        double factor[9] = {0, rate[0], rate[0] + rate[1], 0, 0, rate[4] + rate[5], rate[5], 0, 0};
        double s[3] = {0.0, 0.0, 0.0}, u[3] = {0.0, 0.0, 0.0};
        if (turning_) {
            double nrm2 = 0.0;
            for (int i = 0; i < 3; ++i) {
                s[i] = world(1)[4 * i + 3];
                u[i] = world(5)[4 * i + 3] - s[i];
            }
            nrm2 = dot3(u, u);
            const double nrm = std::sqrt(nrm2);
            for (int i = 0; i < 3; ++i) u[i] /= nrm;
        }
        for (idx b = 0; b < nb; ++b) {
            const idx f = sc_.frame(b);
            if (f == 3 || f == 4) {
                double best = 0.0;
                const idx n = sc_.npts(b);
                for (idx k = 0; k < n; ++k) {
                    const double* p = &hull_[static_cast<std::size_t>((b * 8 + k) * 3)];
                    double rel[3] = {p[0] - s[0], p[1] - s[1], p[2] - s[2]};
                    const double along = dot3(rel, u);
                    const double d = std::sqrt(std::max(dot3(rel, rel) - along * along, 0.0));
                    best = k == 0 ? d : np_max(best, d);
                }
                speed_[static_cast<std::size_t>(b)] = best + sc_.radius(b);
            } else {
                const double rho = sc_.rho(b);
                speed_[static_cast<std::size_t>(b)] = rho > 0.0 ? factor[f] * rho : 0.0;
            }
        }
        // distances: a convex pair whose bounding spheres are farther apart than the clearance
        // is free; its sphere distance stands for its distance until the ball needs better
        bool all_free = true;
        deferred_.clear();
        for (idx p = 0; p < np_; ++p) {
            double lower, upper;
            if (sc_.kind(p) == PAIR_CONVEX) {
                const double cheap = sphere_distance(sc_.pairs(p, 0), sc_.pairs(p, 1));
                if (cheap - clearance_ > DISTANCE_SLACK) {
                    g_free_[static_cast<std::size_t>(p)] = g_hit_[static_cast<std::size_t>(p)] = cheap - clearance_;
                    deferred_.push_back(p);
                    continue;
                }
            }
            pair_distance(p, lower, upper);
            const double gf = lower - clearance_, gh = upper - clearance_;
            g_free_[static_cast<std::size_t>(p)] = gf;
            g_hit_[static_cast<std::size_t>(p)] = gh;
            all_free = all_free && gf > DISTANCE_SLACK;
        }
        if (all_free && !deferred_.empty()) {
            // The ball is the least (g - slack) / v over the pairs. A deferred pair's true radius
            // is at least its spheres' one, so only those below the least radius so far need
            // their exact distance (most first): the ball comes out as with every pair exact.
            double r = INF;
            for (idx p = 0; p < np_; ++p) {
                if (std::find(deferred_.begin(), deferred_.end(), p) != deferred_.end()) continue;
                r = np_min(r, ball(p));
            }
            std::sort(deferred_.begin(), deferred_.end(), [this](idx a, idx b) { return ball(a) < ball(b); });
            for (const idx p : deferred_) {
                if (!(ball(p) < r)) break;
                double lower, upper;
                pair_distance(p, lower, upper);
                g_free_[static_cast<std::size_t>(p)] = lower - clearance_;
                g_hit_[static_cast<std::size_t>(p)] = upper - clearance_;
                r = np_min(r, ball(p));
            }
        }
        // the certified ball
        double r = all_free ? INF : 0.0;
        for (idx p = 0; p < np_; ++p) {
            const double v = speed_[static_cast<std::size_t>(sc_.pairs(p, 0))] +
                             speed_[static_cast<std::size_t>(sc_.pairs(p, 1))];
            if (all_free) {
                const double x = v > 0.0 ? (g_free_[static_cast<std::size_t>(p)] - DISTANCE_SLACK) / v : INF;
                r = np_min(r, x);
            } else {
                const double g = g_hit_[static_cast<std::size_t>(p)];
                const double x = g < -DISTANCE_SLACK ? (v > 0.0 ? (-g - DISTANCE_SLACK) / v : INF) : 0.0;
                r = np_max(r, x);
            }
        }
        radius = std::isnan(r) ? 0.0 : r;
        return all_free;
    }

    // The joints of GC gc_ at psi, the world frames the scene needs, and the hull points.
    void place(double psi) {
        Small<double, 1, 7> q_s;
        Small<bool, 1> within_s;
        Small<double, 7> theta_s, dh_s;
        Small<std::int64_t, 1> gcs_s;
        gcs_s.mem[0] = gc_;
        Small<double, 7> no_seed;
        const View<const std::int64_t, 1> gcs(gcs_s.view());
        auto q = q_s.view();
        ik::solve_entry_from(ps_, status_, psi, gcs, arm_.joints, View<const double, 1>(no_seed.view()), false, q,
                             within_s.view(), theta_s.view());
        auto dh = dh_s.view();
        for (int j = 0; j < 7; ++j) dh(j) = arm_.pack[ik::SIGN + j] * q(0, j) + arm_.pack[ik::OFFSET + j];
        Small<double, 8, 4, 4> frames_s;
        auto frames = frames_s.view();
        plane::dh_chain(View<const double, 1>(dh), View<const double, 1>(arm_.pack + ik::D, {7}),
                        View<const double, 1>(arm_.pack + ik::CA, {7}), View<const double, 1>(arm_.pack + ik::SA, {7}),
                        frames);
        // dh0 @ frame (rows 0..2; row 3 stays 0 0 0 1); without a dh0 (the identity) the frame itself,
        // which is what the product with the identity gives.
        const double* dh0 = arm_.pack + ik::DH0;
        for (idx f = 0; f < 8; ++f) {
            if (!need_frame_[f]) continue;
            double* w = world_ + 16 * f;
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 4; ++j)
                    w[4 * i + j] = use_dh0_ ? dh0[4 * i] * frames(f, 0, j) + dh0[4 * i + 1] * frames(f, 1, j) +
                                                  dh0[4 * i + 2] * frames(f, 2, j) + dh0[4 * i + 3] * frames(f, 3, j)
                                            : frames(f, i, j);
        }
        const idx nb = sc_.frame.shape[0];
        for (idx b = 0; b < nb; ++b) {
            const double* w = world(sc_.frame(b));
            const idx n = sc_.npts(b);
            for (idx k = 0; k < n; ++k) {
                double* p = &hull_[static_cast<std::size_t>((b * 8 + k) * 3)];
                const double e0 = sc_.ends(b, k, 0), e1 = sc_.ends(b, k, 1), e2 = sc_.ends(b, k, 2);
                for (int i = 0; i < 3; ++i) p[i] = w[4 * i] * e0 + w[4 * i + 1] * e1 + w[4 * i + 2] * e2 + w[4 * i + 3];
            }
        }
    }

    // The free ball radius of pair p from its stored g_free (as the certified ball's loop).
    double ball(idx p) const {
        const double v = speed_[static_cast<std::size_t>(sc_.pairs(p, 0))] +
                         speed_[static_cast<std::size_t>(sc_.pairs(p, 1))];
        return v > 0.0 ? (g_free_[static_cast<std::size_t>(p)] - DISTANCE_SLACK) / v : INF;
    }

    // The distance of bodies i and j's bounding spheres at this evaluation: a lower bound of
    // the distance of the bodies (each inside its sphere).
    double sphere_distance(idx i, idx j) const {
        double c[2][3];
        const idx body[2] = {i, j};
        for (int s = 0; s < 2; ++s) {
            const double* w = world(sc_.frame(body[s]));
            const double* sp = &sphere_[static_cast<std::size_t>(4 * body[s])];
            for (int r = 0; r < 3; ++r) c[s][r] = w[4 * r] * sp[0] + w[4 * r + 1] * sp[1] + w[4 * r + 2] * sp[2] + w[4 * r + 3];
        }
        double d2 = 0.0;
        for (int r = 0; r < 3; ++r) d2 += (c[0][r] - c[1][r]) * (c[0][r] - c[1][r]);
        const double ri = sphere_[static_cast<std::size_t>(4 * i + 3)], rj = sphere_[static_cast<std::size_t>(4 * j + 3)];
        return (std::sqrt(d2) - ri - rj) - 1e-12 * (1.0 + std::sqrt(d2));  // less the rounding
    }

    // Lower and upper bounds of a convex pair's distance (its hulls grown by their radii).
    void convex_distance(idx i, idx j, double& lower, double& upper) const {
#if ARMANGLE_HAVE_GJK
        double rot[2][9], tr[2][3];
        const idx body[2] = {i, j};
        for (int s = 0; s < 2; ++s) {
            const double* w = world(sc_.frame(body[s]));
            for (int r = 0; r < 3; ++r) {
                for (int c = 0; c < 3; ++c) rot[s][3 * r + c] = w[4 * r + c];
                tr[s][r] = w[4 * r + 3];
            }
        }
        const idx a0 = sc_.vstart(i), a1 = sc_.vstart(i + 1), b0 = sc_.vstart(j), b1 = sc_.vstart(j + 1);
        const gjk::Hull ha = hull_of(a0, a1), hb = hull_of(b0, b1);
        const gjk::HullDistance d =
            gjk::hull_distance(ha, rot[0], tr[0], sc_.radius(i), hb, rot[1], tr[1], sc_.radius(j), sc_.gjk_eps);
        lower = d.lower;
        upper = d.upper;
#else
        (void)i;
        (void)j;
        lower = upper = std::numeric_limits<double>::quiet_NaN();
#endif
    }

#if ARMANGLE_HAVE_GJK
    // Vertex rows v0..v1 as a hull, with their adjacency when the scene has it.
    gjk::Hull hull_of(idx v0, idx v1) const {
        const bool adj = sc_.adj_start(v1) > sc_.adj_start(v0);
        return gjk::Hull{sc_.verts.data + v0 * 3, static_cast<int>(v1 - v0), adj ? sc_.adj_start.data + v0 : nullptr,
                         adj ? sc_.adj.data : nullptr, -1.0};
    }
#endif

    const Arm& arm_;
    const Scene& sc_;
    double clearance_, tol_;
    ik::PlaneState ps_;
    int status_ = -1;
    JointSinusoids sinusoids_[2];
    int gc_ = 0, g4_ = 0;
    bool turning_ = false, use_dh0_ = true;
    bool need_frame_[10] = {};
    double world_[16 * 9] = {};
    std::vector<double> hull_, speed_, g_free_, g_hit_, sphere_;
    std::vector<idx> deferred_;
    std::vector<std::pair<double, double>> pieces_;
    std::vector<Gap> stack_;
};

// The free sets of poses first..stop-1: pose i (4, 4) with its feasible intervals iv[i] (8, K,
// 2) and counts count[i] (8,); free[8 i + k] gets GC k's merged free pieces as (lo, hi) pairs
// and evals(i, k) its evaluations. A pose whose plane is invalid gets empty sets.
inline void cover_range(const View<const double, 3>& pose, const View<const double, 4>& iv,
                        const View<const std::int64_t, 2>& count, const Arm& arm, const Scene& scene,
                        double clearance, double tol, std::vector<std::vector<double>>& free,
                        const View<std::int64_t, 2>& evals, idx first, idx stop) {
    PoseCover pc(arm, scene, clearance, tol);
    for (idx i = first; i < stop; ++i) {
        bool any = false;
        for (int k = 0; k < 8; ++k) any = any || count(i, k) > 0;
        for (int k = 0; k < 8; ++k) evals(i, k) = 0;
        if (!any) {
            for (int k = 0; k < 8; ++k) free[static_cast<std::size_t>(8 * i + k)].clear();
            continue;
        }
        pc.set_pose(pose[i]);
        for (int k = 0; k < 8; ++k)
            evals(i, k) = pc.cover(k, iv[i][k], count(i, k), free[static_cast<std::size_t>(8 * i + k)]);
    }
}

}  // namespace armangle::collision

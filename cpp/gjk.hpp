// The distance between two convex bodies, each the convex hull of a few points grown by a
// radius, by GJK (Gilbert, Johnson and Keerthi's iteration on the Minkowski difference), with
// certified bounds. Header-only, allocation-free (a fixed simplex of 4 points on the stack):
// the collision covering loop calls it inside its own loop.
//
//   HullDistance hull_distance(va, na, Ra, ta, ra, vb, nb, Rb, tb, rb, eps)
//   HullDistance hull_distance(const Hull& a, ..., const Hull& b, ..., eps)   (hill climbing)
//
// The quantity bounded is d = sd(A, B) - ra - rb, with A = Ra conv(va) + ta and
// B = Rb conv(vb) + tb the hulls in the world and sd(A, B) their signed distance: the
// Euclidean distance where they are apart, minus the penetration depth (the origin's distance
// to the boundary of A - B) where they overlap. So d <= 0 exactly where the grown bodies touch
// or overlap, and d is 1-Lipschitz in the bodies' motion (what the covering's balls need).
//
// The iteration. D = A - B is convex, dist(A, B) = min |x| over x in D. The simplex holds up to
// 4 points w = a - b of D (a a vertex of A, b one of B); v is the point of the simplex's hull
// nearest the origin, a convex combination of them, so |v| is the distance of a real pair of
// points (sum l_i a_i in A, sum l_i b_i in B): an upper bound. The support point w of D in the
// direction -v gives min over D of (v / |v|) . x = v . w / |v|, and as D lies on one side of
// that plane, max(0, v . w / |v|) is a lower bound (for any v, however it was rounded). The
// iteration stops when upper - lower <= eps, when the support point adds nothing (it is in
// the simplex already, or the simplex's nearest point stops getting nearer: at the limit of
// the arithmetic), or after MAX_ITERATIONS; the bounds it returns are valid in every case.
//
// The sub-simplex solver: the new nearest point lies on a face of the simplex that holds the
// newest point w (else it would be the previous v). Every such face (the point, 3 edges,
// 3 triangles, the tetrahedron) is projected on: the origin's projection on the face's affine
// hull, in barycentric coordinates from cross and triple products of the edges from w; a
// projection whose coordinates are all > 0 is a point of the face, and the nearest such point
// over the faces is the answer (the true nearest point is the projection on the face whose
// relative interior holds it). Faces whose edges are dependent (a repeated point, collinear
// or coplanar points) are skipped: their hull is covered by their smaller faces. No Voronoi
// sign test decides anything, so rounding can only make a candidate a little worse, never
// take a point that is not in the simplex's hull. A tetrahedron with all four coordinates
// > 0 holds the origin: the hulls overlap. Near a contact v is tiny beside the points it is
// made of, and its direction is what the lower bound needs: a triangle's v is taken along
// its normal (a cross product of its edges, exact to rounding whatever |v|), an edge's is
// refined once to be orthogonal to the edge. A face exactly as near as the previous v is
// taken too (the squared distance stops changing in floating point before the direction
// stops improving).
//
// Stalling. Where the support point repeats or no face comes as near, with upper - lower
// still > eps, the normals of the simplex's triangles (and of those it makes with the last
// support point) are tried as separating directions, one support query each: near a face
// contact of D they are the face's normal, where v's own direction is only as good as the
// coordinates' rounding over |v|. What remains is the limit of the arithmetic, reached next
// to features thinner than about sqrt(u) of the scale (a 0.25 x 1e-9 m rectangle) or at
// scales where 2 m > eps; the Report says so.
//
// Rounding. Both bounds are widened by m = 32 u S (u = 2^-53, S the 1-norms of the
// translations plus the largest 1-norm of each body's points plus ra + rb: a bound on every
// coordinate, dot product and distance formed), which covers the rounding of placing the
// points, of the support's dot products, of the nearest point's combination and of
// subtracting the radii: the bounds hold for the exact geometry the floating-point inputs
// describe. upper - lower is at least 2 m (7e-15 S), so eps below that is met only at the
// limit of the arithmetic (the iteration then stops for want of progress and returns its
// bounds). Where the hulls are found to overlap (an enclosing tetrahedron, or v exactly 0),
// upper = -(ra + rb) - p with p a lower bound of the penetration (the origin's least distance
// to the tetrahedron's face planes, less their rounding; 0 for v = 0), and lower =
// -(ra + rb) - 2 (extents), a bound no penetration exceeds. Where no gap is proven (the lower
// bound of the hull distance does not clear the rounding), lower is that same deep bound.
//
// Support mappings: the direction is turned into the body's frame (R^T d) and the vertex of
// largest dot product taken, by a scan of all points, or, for a Hull with vertex adjacency,
// by hill climbing from the vertex found last (a vertex no neighbour beats is the maximum of
// a convex polytope's linear function; the climb is checked against plateaus by stepping
// only to a strictly larger value).
#pragma once

#include <cmath>

namespace armangle::gjk {

struct HullDistance {
    double lower, upper;
};

// A convex hull with the adjacency of its vertices, for hill-climbing supports: the
// neighbours of vertex i are adj[adj_start[i] .. adj_start[i + 1]) (adj_start has n + 1
// entries). The vertices must be the hull's vertices and the edges its edges (each vertex
// joined to every vertex it shares an edge with), as coal's Convex provides them.
struct Hull {
    const double* v;        // n x 3, row-major, in the body's frame
    int n;
    const int* adj_start;   // n + 1 offsets into adj (nullptr: scan every vertex)
    const int* adj;
    double reach;           // >= the largest 1-norm |x| + |y| + |z| of the points (< 0: found by the first scan)
};

// The iteration cap (a polytope pair converges in a few tens of iterations; the cap only
// guards against cycling at the limit of the arithmetic).
constexpr int MAX_ITERATIONS = 128;
// Hulls with at most this many vertices are scanned even when adjacency is given.
constexpr int SCAN_BELOW = 24;

// How an iteration ended (for tests and diagnostics; the bounds are valid in every case):
// upper - lower <= eps; the hulls overlap; stalled at the limit of the arithmetic (a support
// point repeats or no face comes nearer, with upper - lower still > eps: near a feature
// thinner than about sqrt(u) times the scale, e.g. a 0.25 x 1e-9 m rectangle); the cap.
enum Status { CONVERGED = 0, OVERLAP = 1, STALLED = 2, CAPPED = 3 };
struct Report {
    int status;
    int iterations;
};

namespace detail {

struct V3 {
    double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// One body: its points, their adjacency (or none), its placement, and the vertex found last.
struct Body {
    const double* v;
    int n;
    const int* adj_start;
    const int* adj;
    const double* R;
    const double* t;
    double reach;  // the largest 1-norm of the points, < 0 where not known yet
    int last;

    // The index of a point maximising d . (R p + t) (the first of equal values when scanning).
    int support(V3 d) {
        const double lx = R[0] * d.x + R[3] * d.y + R[6] * d.z;
        const double ly = R[1] * d.x + R[4] * d.y + R[7] * d.z;
        const double lz = R[2] * d.x + R[5] * d.y + R[8] * d.z;
        if (adj_start == nullptr || n <= SCAN_BELOW) {
            int best = 0;
            double top = lx * v[0] + ly * v[1] + lz * v[2];
            for (int i = 1; i < n; ++i) {
                const double* p = v + 3 * i;
                const double s = lx * p[0] + ly * p[1] + lz * p[2];
                if (s > top) {
                    top = s;
                    best = i;
                }
            }
            return best;
        }
        int cur = last;
        const double* p = v + 3 * cur;
        double top = lx * p[0] + ly * p[1] + lz * p[2];
        for (int steps = 0; steps < n; ++steps) {
            int next = -1;
            for (int k = adj_start[cur]; k < adj_start[cur + 1]; ++k) {
                const double* q = v + 3 * adj[k];
                const double s = lx * q[0] + ly * q[1] + lz * q[2];
                if (s > top) {
                    top = s;
                    next = adj[k];
                }
            }
            if (next < 0) break;
            cur = next;
        }
        last = cur;
        return cur;
    }

    V3 world(int i) const {
        const double* p = v + 3 * i;
        return {R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + t[0], R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + t[1],
                R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + t[2]};
    }

    // The first support, which also finds the largest 1-norm of the points where it is not
    // known (one pass over them for both).
    int first_support(V3 d) {
        if (reach >= 0.0) return support(d);
        const double lx = R[0] * d.x + R[3] * d.y + R[6] * d.z;
        const double ly = R[1] * d.x + R[4] * d.y + R[7] * d.z;
        const double lz = R[2] * d.x + R[5] * d.y + R[8] * d.z;
        int best = 0;
        double top = lx * v[0] + ly * v[1] + lz * v[2];
        double norm = std::fabs(v[0]) + std::fabs(v[1]) + std::fabs(v[2]);
        for (int i = 1; i < n; ++i) {
            const double* p = v + 3 * i;
            const double s = lx * p[0] + ly * p[1] + lz * p[2];
            const double a = std::fabs(p[0]) + std::fabs(p[1]) + std::fabs(p[2]);
            if (a > norm) norm = a;
            if (s > top) {
                top = s;
                best = i;
            }
        }
        reach = norm;
        if (adj_start != nullptr && n > SCAN_BELOW) last = best;
        return best;
    }

    // The largest 1-norm of the points plus that of the translation (after first_support).
    double extent() const { return reach + std::fabs(t[0]) + std::fabs(t[1]) + std::fabs(t[2]); }
};

struct Point {
    V3 w;       // a - b
    int ia, ib; // the vertices of A and B
};

// The nearest point to the origin of the hull of the simplex y[0..k] (y[k] the newest point)
// over the faces holding y[k] (file comment). Writes the face's points back into y (count
// returned), their barycentric coordinates into lam and the point into v; `inside` is set
// where a tetrahedron holds the origin. Returns 0 where no face comes as near as `limit`
// (the previous |v|^2): a face as near is taken, since near the nearest point the squared
// distance stops changing in floating point while its direction still improves (a point
// 3 m from a segment whose end is 4e-9 m past the foot of the perpendicular); the iteration
// ends when a support point repeats.
inline int nearest(Point* y, int k, double limit, double* lam, V3& v, bool& inside) {
    const V3 a = y[k].w;
    int best_mask = 0;
    double best = limit;
    double bl[4] = {0, 0, 0, 0};
    V3 bv{0, 0, 0};
    inside = false;
    // The newest point alone.
    {
        const double d = dot(a, a);
        if (d <= best) {
            best = d;
            best_mask = 1 << k;
            bl[k] = 1.0;
            bv = a;
        }
    }
    // Edges (a, y[i]).
    for (int i = 0; i < k; ++i) {
        const V3 e = y[i].w - a;
        const double ee = dot(e, e);
        if (!(ee > 0.0)) continue;
        const double s = -dot(a, e) / ee;
        if (!(s > 0.0 && s < 1.0)) continue;
        // One step of refinement: a + s e is off along e by the rounding of s, which
        // the small dot product p . e measures accurately and removes.
        V3 p = a + s * e;
        p = p - (dot(p, e) / ee) * e;
        const double d = dot(p, p);
        if (d <= best) {
            best = d;
            best_mask = (1 << k) | (1 << i);
            for (double& l : bl) l = 0.0;
            bl[k] = 1.0 - s;
            bl[i] = s;
            bv = p;
        }
    }
    // Triangles (a, y[i], y[j]).
    for (int i = 0; i < k; ++i) {
        for (int j = i + 1; j < k; ++j) {
            const V3 e1 = y[i].w - a, e2 = y[j].w - a;
            const V3 nrm = cross(e1, e2);
            const double nn = dot(nrm, nrm);
            if (!(nn > 0.0)) continue;
            const double s1 = -dot(a, cross(e2, nrm)) / nn;
            const double s2 = dot(a, cross(e1, nrm)) / nn;
            const double s0 = 1.0 - s1 - s2;
            if (!(s1 > 0.0 && s2 > 0.0 && s0 > 0.0)) continue;
            // The projection along the normal: its direction is the normal's, as exact as
            // the cross product, where a + s1 e1 + s2 e2 would carry the rounding of
            // points far larger than itself near a contact.
            const V3 p = (dot(a, nrm) / nn) * nrm;
            const double d = dot(p, p);
            if (d <= best) {
                best = d;
                best_mask = (1 << k) | (1 << i) | (1 << j);
                for (double& l : bl) l = 0.0;
                bl[k] = s0;
                bl[i] = s1;
                bl[j] = s2;
                bv = p;
            }
        }
    }
    // The tetrahedron (k == 3): the origin inside it, or not a candidate (its interior is
    // no face of the boundary where the nearest point lies otherwise).
    if (k == 3) {
        const V3 e1 = y[0].w - a, e2 = y[1].w - a, e3 = y[2].w - a;
        const V3 c23 = cross(e2, e3), c31 = cross(e3, e1), c12 = cross(e1, e2);
        const double det = dot(e1, c23);
        if (det != 0.0 && std::isfinite(det)) {
            const double s1 = -dot(a, c23) / det, s2 = -dot(a, c31) / det, s3 = -dot(a, c12) / det;
            const double s0 = 1.0 - s1 - s2 - s3;
            if (s1 > 0.0 && s2 > 0.0 && s3 > 0.0 && s0 > 0.0) {
                inside = true;
                lam[0] = s1;
                lam[1] = s2;
                lam[2] = s3;
                lam[3] = s0;
                v = V3{0, 0, 0};
                return 4;
            }
        }
    }
    if (best_mask == 0) return 0;
    int m = 0;
    Point kept[4];
    for (int i = 0; i <= k; ++i)
        if (best_mask & (1 << i)) {
            kept[m] = y[i];
            lam[m] = bl[i];
            ++m;
        }
    for (int i = 0; i < m; ++i) y[i] = kept[i];
    v = bv;
    return m;
}

// The lower bound from the normals of the triangles of the simplex y[0..k) and of those it
// makes with w (if given), where the iteration stalls before upper - lower <= eps: within
// about u S R / |v| of a contact (R the size of the difference set's face there) v's direction
// is too uncertain to close the gap, while a triangle of that face has the face's normal to
// the rounding of a cross product of its edges. Each normal, oriented away from the origin,
// gives min over D of n . x by one support query: a valid bound whatever the triangle.
inline double probe(Body& A, Body& B, const Point* y, int k, const Point* w, double lower) {
    V3 p[5];
    int n = 0;
    for (int i = 0; i < k; ++i) p[n++] = y[i].w;
    if (w) p[n++] = w->w;
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
            for (int l = j + 1; l < n; ++l) {
                if (w && l != n - 1) continue;  // with w: only the triangles through it
                V3 nrm = cross(p[j] - p[i], p[l] - p[i]);
                const double nn = dot(nrm, nrm);
                if (!(nn > 0.0)) continue;
                nrm = (1.0 / std::sqrt(nn)) * nrm;
                if (dot(nrm, p[i]) < 0.0) nrm = -1.0 * nrm;
                const int ia = A.support(-1.0 * nrm), ib = B.support(nrm);
                const double gap = dot(nrm, A.world(ia) - B.world(ib));
                if (gap > lower) lower = gap;
            }
    return lower;
}

// A lower bound of the penetration depth of A into B where the simplex y[0..3] (points of
// D = A - B) holds the origin: the tetrahedron lies in D, so the origin's distance to D's
// boundary is at least its distance to the tetrahedron's boundary, the least over its four
// faces of the distance to the face's plane; each less twice the rounding allowance scaled by
// the face normal's conditioning (0 where that leaves nothing).
inline double tetra_depth(const Point* y, double margin) {
    double depth = INFINITY;
    for (int skip = 0; skip < 4; ++skip) {
        V3 p[3];
        int n = 0;
        for (int i = 0; i < 4; ++i)
            if (i != skip) p[n++] = y[i].w;
        const V3 e1 = p[1] - p[0], e2 = p[2] - p[0];
        const V3 nrm = cross(e1, e2);
        const double nn = dot(nrm, nrm);
        if (!(nn > 0.0)) return 0.0;  // a flat tetrahedron: no interior to measure
        const double len = std::sqrt(nn);
        // the normal's rounding is relative to |e1| |e2|, amplified by 1 / sin of their angle
        const double cond = std::fmax(1.0, std::sqrt(dot(e1, e1) * dot(e2, e2)) / len);
        depth = std::fmin(depth, std::fabs(dot(nrm, p[0])) / len - 2.0 * margin * cond);
    }
    return std::fmax(0.0, depth);
}

inline HullDistance run(Body& A, Body& B, double ra, double rb, double eps, Report* report) {
    Report local;
    Report& rep = report ? *report : local;
    rep = Report{CONVERGED, 0};
    const double grow = ra + rb;
    // Where the hulls overlap: d <= -(ra + rb) - depth, with depth a lower bound of the
    // penetration (the signed distance of the hulls is minus the penetration depth); and
    // d >= -(ra + rb) - 2 (extents), as no penetration exceeds the difference set's diameter.
    const double deepest = 2.0 * (A.extent() + B.extent());
    // Start from the support in the direction from B's origin to A's, reversed.
    V3 d0{B.t[0] - A.t[0], B.t[1] - A.t[1], B.t[2] - A.t[2]};
    if (!(dot(d0, d0) > 0.0)) d0 = V3{1.0, 0.0, 0.0};
    Point y[4];
    double lam[4] = {1.0, 0.0, 0.0, 0.0};
    y[0].ia = A.first_support(d0);
    y[0].ib = B.first_support(-1.0 * d0);
    y[0].w = A.world(y[0].ia) - B.world(y[0].ib);
    const double margin = 32.0 * 0x1p-53 * (A.extent() + B.extent() + grow);
    int k = 1;
    V3 v = y[0].w;
    double lower = 0.0;  // the hull distance's bounds before the rounding allowance
    double upper = INFINITY;
    rep.status = CAPPED;
    for (int it = 0; it < MAX_ITERATIONS; ++it) {
        rep.iterations = it + 1;
        const double vv = dot(v, v);
        if (!(vv > 0.0)) {
            rep.status = OVERLAP;
            return HullDistance{-grow - deepest, -grow};
        }
        const double len = std::sqrt(vv);
        if (len < upper) upper = len;
        Point w;
        w.ia = A.support(-1.0 * v);
        w.ib = B.support(v);
        w.w = A.world(w.ia) - B.world(w.ib);
        const double gap = dot(v, w.w) / len;
        if (gap > lower) lower = gap;
        if (upper - lower + 2.0 * margin <= eps) {
            rep.status = CONVERGED;
            break;
        }
        bool seen = false;
        for (int i = 0; i < k; ++i) seen = seen || (y[i].ia == w.ia && y[i].ib == w.ib);
        if (seen) {
            lower = probe(A, B, y, k, nullptr, lower);
            rep.status = upper - lower + 2.0 * margin <= eps ? CONVERGED : STALLED;
            break;
        }
        y[k] = w;
        V3 next;
        bool inside = false;
        const int m = nearest(y, k, vv, lam, next, inside);
        if (inside) {
            rep.status = OVERLAP;
            // the points of D carry no radius: their rounding is 32 u of the extents alone
            return HullDistance{-grow - deepest, -grow - tetra_depth(y, 32.0 * 0x1p-53 * (A.extent() + B.extent()))};
        }
        if (m == 0) {  // no nearer point: the limit of the arithmetic
            lower = probe(A, B, y, k, &w, lower);
            rep.status = upper - lower + 2.0 * margin <= eps ? CONVERGED : STALLED;
            break;
        }
        k = m;
        v = next;
    }
    // A lower bound of the hull distance that does not clear the rounding proves no gap, so the
    // hulls may overlap: d's lower bound is then the deepest penetration's.
    const double low = lower - margin > 0.0 ? (lower - grow) - margin : -grow - deepest;
    return HullDistance{low, (upper - grow) + margin};
}

}  // namespace detail

// Distance between (convex hull of the na points va, row-major na x 3 in body a's own frame,
// placed in the world by rotation Ra (row-major 3x3) and translation ta) grown by radius ra,
// and the same for b: bounds on d = dist(hull A, hull B) - ra - rb (file comment).
// lower <= d <= upper and upper - lower <= eps (absolute, m) unless the iteration stopped at
// the limit of the arithmetic or the cap (the bounds are valid still). A value <= 0 means
// touching or overlapping; where the hulls overlap, upper is -(ra + rb) less a bound of the
// penetration and lower a bound below any penetration (file comment).
inline HullDistance hull_distance(const double* va, int na, const double Ra[9], const double ta[3], double ra,
                                  const double* vb, int nb, const double Rb[9], const double tb[3], double rb,
                                  double eps) {
    detail::Body A{va, na, nullptr, nullptr, Ra, ta, -1.0, 0};
    detail::Body B{vb, nb, nullptr, nullptr, Rb, tb, -1.0, 0};
    return detail::run(A, B, ra, rb, eps, nullptr);
}

// The same with hill-climbing supports over each hull's vertex adjacency (Hull).
inline HullDistance hull_distance(const Hull& a, const double Ra[9], const double ta[3], double ra, const Hull& b,
                                  const double Rb[9], const double tb[3], double rb, double eps,
                                  Report* report = nullptr) {
    detail::Body A{a.v, a.n, a.adj_start, a.adj, Ra, ta, a.reach, 0};
    detail::Body B{b.v, b.n, b.adj_start, b.adj, Rb, tb, b.reach, 0};
    return detail::run(A, B, ra, rb, eps, report);
}

}  // namespace armangle::gjk

/* Exact distances of the collision candidates through coal's C++ API (native_core.py,
   Geometry; the Python path calls the same coal code through pinocchio's
   computeDistances, collision.py).

   It mirrors pinocchio's GeometryData: one coal::ComputeDistance functor and one
   coal::DistanceRequest(true) with a cached GJK guess per collision pair, the result
   cleared before each query, so the same shapes at the same placements give the same
   numbers. The shapes are the controller's conservative model (collision.py: fitted
   capsules for meshes, boxes with a swept-sphere radius, primitives as they are).
   Results are written as pinocchio_views reads them: [d, normal (a to b), p_a, p_b]. */
#include <coal/distance.h>
#include <coal/shape/geometric_shapes.h>

#include <memory>
#include <vector>

extern "C" {

int rd_capsule_box(const double *Mc, double rc, double hl, const double *Mb, const double *h,
                   double rb, int capsule_first, double *out);

enum { RD_SPHERE = 0, RD_CAPSULE = 1, RD_BOX = 2, RD_CYLINDER = 3, RD_CONE = 4,
       RD_ELLIPSOID = 5 };

struct rd_distance {
    std::vector<std::shared_ptr<coal::ShapeBase>> shapes;
    std::vector<std::unique_ptr<coal::ComputeDistance>> functors;  /* per pair (lazy) */
    std::vector<coal::DistanceRequest> requests;
    std::vector<coal::DistanceResult> results;
    std::vector<int> pair_a, pair_b;
    std::vector<int> kind;
    std::vector<double> param, swept;
};

/* shapes: ng kinds (RD_*) with 4 parameters each (sphere r; capsule r, length; box
   x, y, z sides; cylinder and cone r, length; ellipsoid radii) and a swept-sphere radius;
   pairs: np geometry pairs (a, b). NULL on an unknown kind. */
rd_distance *rd_distance_new(int ng, const int *kind, const double *param,
                             const double *swept, int np, const int *pa, const int *pb) {
    auto *d = new rd_distance();
    for (int g = 0; g < ng; ++g) {
        const double *p = param + 4 * g;
        std::shared_ptr<coal::ShapeBase> s;
        switch (kind[g]) {
            case RD_SPHERE: s = std::make_shared<coal::Sphere>(p[0]); break;
            case RD_CAPSULE: s = std::make_shared<coal::Capsule>(p[0], p[1]); break;
            case RD_BOX: s = std::make_shared<coal::Box>(p[0], p[1], p[2]); break;
            case RD_CYLINDER: s = std::make_shared<coal::Cylinder>(p[0], p[1]); break;
            case RD_CONE: s = std::make_shared<coal::Cone>(p[0], p[1]); break;
            case RD_ELLIPSOID: s = std::make_shared<coal::Ellipsoid>(p[0], p[1], p[2]); break;
            default: delete d; return nullptr;
        }
        s->setSweptSphereRadius(swept[g]);
        d->shapes.push_back(s);
    }
    d->kind.assign(kind, kind + ng);
    d->param.assign(param, param + 4 * ng);
    d->swept.assign(swept, swept + ng);
    d->pair_a.assign(pa, pa + np);
    d->pair_b.assign(pb, pb + np);
    d->functors.resize(np);
    d->results.resize(np);
    d->requests.assign(np, coal::DistanceRequest(true));
    for (auto &r : d->requests) r.enable_cached_gjk_guess = true;
    return d;
}

void rd_distance_free(rd_distance *d) { delete d; }

/* Forget the cached GJK guesses (pinocchio: a fresh GeometryData). */
void rd_distance_reset(rd_distance *d) {
    for (auto &f : d->functors) f.reset();
    d->requests.assign(d->requests.size(), coal::DistanceRequest(true));
    for (auto &r : d->requests) r.enable_cached_gjk_guess = true;
}

static coal::Transform3s transform(const double *m) {
    coal::Matrix3s R;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) R(r, c) = m[3 * c + r];
    return coal::Transform3s(R, coal::Vec3s(m[9], m[10], m[11]));
}

/* Capsule-box pairs in closed form (closed_form.c); 0 when done, -1: ask coal. */
static int closed_form(const rd_distance *d, int a, int b, const double *oMg, double *out) {
    int ka = d->kind[a], kb = d->kind[b];
    int cap = ka == RD_CAPSULE && kb == RD_BOX ? a : (kb == RD_CAPSULE && ka == RD_BOX ? b : -1);
    if (cap < 0) return -1;
    int box = cap == a ? b : a;
    const double *pc = &d->param[4 * cap], *pb = &d->param[4 * box];
    double h[3] = {0.5 * pb[0], 0.5 * pb[1], 0.5 * pb[2]};
    return rd_capsule_box(oMg + 12 * cap, pc[0] + d->swept[cap], 0.5 * pc[1], oMg + 12 * box,
                          h, d->swept[box], cap == a, out);
}

/* Distances of the pairs whose entry of the ng x ng map `active` (row a, column b) is set,
   at the geometry placements oMg (ng x 12), into results (np x stride doubles); with
   `fast`, capsule-box pairs in closed form. Returns -1 when coal throws (the caller falls
   back), else 0. */
int rd_distance_compute(rd_distance *d, int ng, const unsigned char *active,
                        const double *oMg, double *results, long stride, int fast) {
    try {
        int np = (int)d->pair_a.size();
        for (int k = 0; k < np; ++k) {
            int a = d->pair_a[k], b = d->pair_b[k];
            if (!active[(long)a * ng + b]) continue;
            if (fast && closed_form(d, a, b, oMg, results + stride * k) == 0) continue;
            if (!d->functors[k])
                d->functors[k].reset(new coal::ComputeDistance(d->shapes[a].get(),
                                                               d->shapes[b].get()));
            coal::DistanceResult &res = d->results[k];
            res.clear();
            (*d->functors[k])(transform(oMg + 12 * a), transform(oMg + 12 * b),
                              d->requests[k], res);
            double *out = results + stride * k;
            out[0] = res.min_distance;
            for (int r = 0; r < 3; ++r) {
                out[1 + r] = res.normal[r];
                out[4 + r] = res.nearest_points[0][r];
                out[7 + r] = res.nearest_points[1][r];
            }
        }
    } catch (...) {
        return -1;
    }
    return 0;
}

}  /* extern "C" */

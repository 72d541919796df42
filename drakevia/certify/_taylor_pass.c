/* The Newton-Euler pass on Taylor models (dynamics.inverse_dynamics: forward and backward) and the points'
 * kinematics (dynamics.world_points) of drakevia.certify._taylor_ne at one interval (see _taylor_ne.h). */
#include "_taylor_ne.h"

#include <string.h>

/* Body j's matrix model (a entries) at interval k into (c: D+1 blocks of a, r): trig_combo of the joint's
 * cos and sin when t.basis is set, else read from c (D+1, K, n, a), r (K, n, a). */
static void load_matrix(int d, int a, long n, long kk, long k, long j, const Trig *t, const double *c,
                        const double *r, double *oc, double *orr) {
    const long e = k * n + j;
    if (t->basis) {
        tm_trig_entry(d, a, t->basis + j * 3 * a, t->cc + e, t->cr[e], t->sc + e, t->sr[e], n * kk, oc, orr, a);
        return;
    }
    for (int z = 0; z <= d; z++) memcpy(oc + z * a, c + ((z * kk + k) * n + j) * a, sizeof(double) * (size_t)a);
    memcpy(orr, r + e * a, sizeof(double) * (size_t)a);
}

/* Body j's transform at interval k into x (c, r, pmag: D+1 blocks of 36, 36, 36). */
static void load_x(const Pass *p, long k, long j, double *xc, double *xr, double *xpm) {
    load_matrix(p->d, 36, p->n, p->kk, k, j, &p->trig, p->xc, p->xr, xc, xr);
    tm_pmag(p->d, 36, xc, xpm);
}

/* Per body: motion v, a and force f, each c (D+1, 6) and r (6). */
#define V_C(b) ((b) + 0)
#define V_R(b) ((b) + NC * 6)
#define A_C(b) ((b) + NC * 6 + 6)
#define A_R(b) ((b) + 2 * NC * 6 + 6)
#define F_C(b) ((b) + 2 * NC * 6 + 12)
#define F_R(b) ((b) + 3 * NC * 6 + 12)

/* The forward pass at interval k: v_j, a_j and f_j = [I_j | G_j] [a_j; v_a v_b] of every body. */
void tm_forward(const Pass *p, long k, double *work) {
    const int d = p->d;
    const long nk = p->n * p->kk;
    double xc[NC * 36], xr[36], xpm[36];
    for (long i = 0; i < p->n; i++) {
        const long j = p->order[i], par = p->parent[j];
        double *body = work + j * SLOT, *vc = V_C(body), *vr = V_R(body), *ac = A_C(body), *ar = A_R(body);
        const double *qd = p->qdc + k * p->n + j, *qdd = p->qddc + k * p->n + j;  /* coefficient stride nk */
        const double qdr = p->qdr[k * p->n + j], qddr = p->qddr[k * p->n + j];
        load_x(p, k, j, xc, xr, xpm);
        if (par < 0) {  /* a child of the root, which is at rest: v_p = 0, a_p = a_root */
            tm_lin_model_vec(d, 6, xc, xr, xpm, p->a_root, ac, ar);
            memset(vc, 0, sizeof(double) * NC * 6);
            memset(vr, 0, sizeof(double) * 6);
            tm_add_at(d, vc, vr, 2, qd, (int)nk, qdr);
            tm_add_at(d, ac, ar, 2, qdd, (int)nk, qddr);
        } else {  /* v = X v_p + S qd, a = X a_p + (X v_p) x S qd + S qdd */
            const double *pb = work + par * SLOT;
            double xvc[NC * 6], xvr[6], xac[NC * 6], xar[6], zc[NC * 6], zr[6], tc[NC * 6], tr[6];
            tm_matmul_col(d, xc, xr, xpm, 6, 1, V_C(pb), V_R(pb), xvc, xvr);
            tm_matmul_col(d, xc, xr, xpm, 6, 1, A_C(pb), A_R(pb), xac, xar);
            memcpy(vc, xvc, sizeof(double) * NC * 6);
            memcpy(vr, xvr, sizeof(double) * 6);
            tm_add_at(d, vc, vr, 2, qd, (int)nk, qdr);
            tm_crm_z(d, xvc, xvr, zc, zr);
            for (int e = 0; e < 6; e++) tm_mul_entry(d, zc + e, 6, zr[e], qd, (int)nk, qdr, tc + e, 6, tr + e);
            tm_add(d, 6, xac, xar, tc, tr, ac, ar);
            tm_add_at(d, ac, ar, 2, qdd, (int)nk, qddr);
        }
        double yc[NC * NY], yr[NY];  /* _cat(a, v[:, _IA] * v[:, _IB]) */
        for (int e = 0; e < 6; e++) {
            for (int z = 0; z <= d; z++) yc[z * NY + e] = ac[z * 6 + e];
            yr[e] = ar[e];
        }
        int e = 6;
        for (int a = 0; a < 6; a++)
            for (int b = a; b < 6; b++, e++) tm_mul_entry(d, vc + a, 6, vr[a], vc + b, 6, vr[b], yc + e, NY, yr + e);
        tm_lin_map(d, NY, p->maps + j * 6 * NY, yc, yr, F_C(body), F_R(body));
    }
}

/* The backward pass at interval k: f_p += X_j^T f_j, tau_j = f_j[2] + damping qd_j + reflected qdd_j. */
void tm_backward(const Pass *p, long k, double *work) {
    const int d = p->d;
    const long n = p->n, kk = p->kk, nk = n * kk;
    double xc[NC * 36], xr[36], xpm[36], rc[NC * 6], rr[6], a0c[NC * 6] = {0.0}, a0r[6] = {0.0};
    memcpy(a0c, p->a_root, sizeof(double) * 6);  /* const(a_root): exact, zero remainder */
    tm_lin_map(d, 6, p->root_inertia, a0c, a0r, rc, rr);
    for (long i = n - 1; i >= 0; i--) {
        const long j = p->order[i], par = p->parent[j];
        double *body = work + j * SLOT, *fc = F_C(body), *fr = F_R(body), upc[NC * 6], upr[6];
        load_x(p, k, j, xc, xr, xpm);
        tm_matmul_col(d, xc, xr, xpm, 1, 6, fc, fr, upc, upr);  /* X^T f: rows and columns swapped */
        double *tc = par < 0 ? rc : F_C(work + par * SLOT), *tr = par < 0 ? rr : F_R(work + par * SLOT);
        tm_add(d, 6, tc, tr, upc, upr, tc, tr);
        /* tau = TM(f_j[2]) + qd * damping + qdd * reflected, left to right */
        double dc[NC], dr, gc[NC], gr, oc[NC], orr;
        const double *qd = p->qdc + k * n + j, *qdd = p->qddc + k * n + j;
        tm_scale_entry(d, qd, (int)nk, p->qdr[k * n + j], p->damping[j], dc, &dr);
        tm_scale_entry(d, qdd, (int)nk, p->qddr[k * n + j], p->reflected[j], gc, &gr);
        double fzc[NC], fzr = fr[2];
        for (int z = 0; z <= d; z++) fzc[z] = fc[z * 6 + 2];
        tm_add(d, 1, fzc, &fzr, dc, &dr, oc, &orr);
        tm_add(d, 1, oc, &orr, gc, &gr, oc, &orr);
        for (int z = 0; z <= d; z++) p->tauc[z * nk + k * n + j] = oc[z];
        p->taur[k * n + j] = orr;
    }
    for (int z = 0; z <= d; z++) memcpy(p->rootc + (z * kk + k) * 6, rc + z * 6, sizeof(double) * 6);
    memcpy(p->rootr + k * 6, rr, sizeof(double) * 6);
}

/* Rotation and origin of each body on the points' paths (RSLOT doubles each, see Points). */
#define RO_C(b) ((b) + 0)
#define RO_R(b) ((b) + 9 * NC)
#define RO_P(b) ((b) + 9 * NC + 9)
#define OR_C(b) ((b) + 9 * NC + 18)
#define OR_R(b) ((b) + 12 * NC + 18)

/* dynamics.world_points at interval k (see Points in _taylor_ne.h). */
void tm_points_interval(const Points *p, long k, double *work) {
    const int d = p->d;
    for (long i = 0; i < p->n; i++) {
        const long j = p->order[i], par = p->parent[j];
        if (!p->needed[j]) continue;
        double *body = work + j * RSLOT, relc[NC * 9], relr[9], relp[9];
        load_matrix(d, 9, p->n, p->kk, k, j, &p->trig, p->relc, p->relr, relc, relr);
        tm_pmag(d, 9, relc, relp);
        if (par < 0) {  /* rot = rel, org = const(offset_j) */
            memcpy(RO_C(body), relc, sizeof(double) * 9 * NC);
            memcpy(RO_R(body), relr, sizeof(double) * 9);
            memset(OR_C(body), 0, sizeof(double) * 3 * NC);
            memcpy(OR_C(body), p->offset + 3 * j, sizeof(double) * 3);
            memset(OR_R(body), 0, sizeof(double) * 3);
        } else {
            const double *pb = work + par * RSLOT;
            double lc[NC * 3], lr[3];
            tm_matmul33(d, RO_C(pb), RO_R(pb), RO_P(pb), relc, relr, relp, RO_C(body), RO_R(body));
            tm_lin_model_vec(d, 3, RO_C(pb), RO_R(pb), RO_P(pb), p->offset + 3 * j, lc, lr);
            tm_add(d, 3, OR_C(pb), OR_R(pb), lc, lr, OR_C(body), OR_R(body));
        }
        tm_pmag(d, 9, RO_C(body), RO_P(body));
    }
    const long kp = p->kk * p->np;
    for (long i = 0; i < p->np; i++) {
        const long b = p->nodes[i];
        double pc[NC * 3] = {0.0}, pr[3] = {0.0};
        if (b < 0) {  /* on the root (the support foot): fixed in the world */
            memcpy(pc, p->local + 3 * i, sizeof(double) * 3);
        } else {
            const double *body = work + b * RSLOT;
            double lc[NC * 3], lr[3];
            tm_lin_model_vec(d, 3, RO_C(body), RO_R(body), RO_P(body), p->local + 3 * i, lc, lr);
            tm_add(d, 3, OR_C(body), OR_R(body), lc, lr, pc, pr);
        }
        for (int z = 0; z <= d; z++)
            for (int e = 0; e < 3; e++) p->outc[(z * kp + k * p->np + i) * 3 + e] = pc[z * 3 + e];
        memcpy(p->outr + (k * p->np + i) * 3, pr, sizeof(double) * 3);
    }
}

/* The models that feed the passes and the rows' ranges (enclosure.py, taylor.py, dynamics.trig_combo) of
 * drakevia.certify._taylor_ne, one interval or entry at a time (see _taylor_ne.h). */
#include "_taylor_ne.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* Highest index i with breaks[i] <= x, less 1, clipped to 0 .. S - 1: np.clip(np.searchsorted(breaks, x,
 * side="right") - 1, 0, S - 1). */
static long segment_of(const double *breaks, long s, double x) {
    long lo = 0, hi = s + 1;  /* searchsorted right: the first i with breaks[i] > x (not x >= breaks[i]) */
    while (lo < hi) {
        const long mid = lo + (hi - lo) / 2;
        if (x >= breaks[mid]) lo = mid + 1; else hi = mid;
    }
    const long seg = lo - 1;
    return seg < 0 ? 0 : (seg > s - 1 ? s - 1 : seg);
}

/* enclosure.joint_models at interval k: the models of q, qdot, qddot of every joint (out[0..2], c with
 * coefficient stride K n, r). pd_i = p_(i+d) fall_i / h^d; b_l = sum_i (C(i, l) xm^(i-l) w^l) pd_i (the Taylor
 * shift to xm and scale by w); c = b[:D+1]; r = sum |b[D+1..]| + 4 ROUND sum_i |pd_i| (|xm| + w)^i. */
void tm_joint_interval(long n, long s, int deg, const double *coef, const double *breaks, double t_lo,
                       double t_hi, double *const outc[3], double *const outr[3], long cs) {
    const double mid = 0.5 * (t_lo + t_hi);
    const long seg = segment_of(breaks, s, mid);
    const double hs = breaks[seg + 1] - breaks[seg], xm = (mid - breaks[seg]) / hs;
    double w = 0.5 * (t_hi - t_lo) / hs;
    w = w * (1 + 8 * ROUND) + 8 * ROUND;
    static const double binom[6][6] = {{1, 1, 1, 1, 1, 1}, {0, 1, 2, 3, 4, 5}, {0, 0, 1, 3, 6, 10},
                                       {0, 0, 0, 1, 4, 10}, {0, 0, 0, 0, 1, 5}, {0, 0, 0, 0, 0, 1}};
    for (int d = 0; d < 3; d++) {
        const int len = 6 - d, keep = deg + 1 < len ? deg + 1 : len;
        const double hd = d == 0 ? 1.0 : (d == 1 ? hs : hs * hs);
        double shift[6][6], grow[6], xp[6], wp[6];  /* numpy's powers (pow), each computed once */
        for (int e = 0; e < len; e++) xp[e] = pow(xm, e), wp[e] = pow(w, e), grow[e] = pow(fabs(xm) + w, e);
        for (int l = 0; l < len; l++)
            for (int i = 0; i < len; i++) shift[l][i] = binom[l][i] * xp[i > l ? i - l : 0] * wp[l];
        for (long j = 0; j < n; j++) {
            const double *p = coef + (seg * n + j) * 6;
            double pd[6], b[6], absum = 0.0, tail = 0.0;
            for (int i = 0; i < len; i++) {
                double fall = 1.0;
                for (int t = 0; t < d; t++) fall *= i + d - t;
                pd[i] = p[i + d] * fall / hd;
                absum += fabs(pd[i]) * grow[i];
            }
            for (int l = 0; l < len; l++) {
                b[l] = 0.0;
                for (int i = 0; i < len; i++) b[l] += shift[l][i] * pd[i];
            }
            for (int l = keep; l < len; l++) tail += fabs(b[l]);
            for (int z = 0; z <= deg; z++) outc[d][z * cs + j] = z < keep ? b[z] : 0.0;
            outr[d][j] = tail + 4 * ROUND * absum;
        }
    }
}

/* TM.cos_sin, one entry (q's coefficients at qc[z qs]; the outputs' at [z os]): delta = q - c_0; cos and sin
 * by their degree-D Taylor expansion about c_0, each term's err = power.r + ROUND |power|, the Lagrange tail
 * |delta|^(D+1) / (D+1)!, the libm allowance 4 u; r = (r + tail) UP + ROUND (D + 1). */
void tm_cos_sin_entry(int d, const double *qc, long qs, double qr, double *cc, double *cr, double *sc,
                      double *sr, long os) {
    double dc[NC] = {0.0}, pc[NC], pr = qr, dm = 0.0;
    for (int z = 1; z <= d; z++) dc[z] = qc[z * qs], dm += fabs(dc[z]);
    dm += qr;  /* delta.mag() = pmag + r */
    memcpy(pc, dc, sizeof pc);
    const double c0 = cos(qc[0]), s0 = sin(qc[0]);
    const double dcos[4] = {c0, -s0, -c0, s0}, dsin[4] = {s0, c0, -s0, -c0};
    double oc[NC] = {c0}, os_[NC] = {s0}, rc = 4 * U, rs = 4 * U, fact = 1.0;
    for (int k = 1; k <= d; k++) {
        fact *= k;
        const double f = 1.0 / fact;
        double pm = 0.0;
        for (int z = 0; z <= d; z++) {
            oc[z] += (dcos[k % 4] * f) * pc[z];
            os_[z] += (dsin[k % 4] * f) * pc[z];
            pm += fabs(pc[z]);
        }
        const double err = pr + ROUND * (pm + pr);
        rc = rc + fabs(dcos[k % 4]) * f * err;
        rs = rs + fabs(dsin[k % 4]) * f * err;
        if (k < d) {
            double nc[NC], nr;
            tm_mul_entry(d, pc, 1, pr, dc, 1, qr, nc, 1, &nr);
            memcpy(pc, nc, sizeof nc), pr = nr;
        }
    }
    const double tail = pow(dm, d + 1) / (fact * (d + 1)), pad = ROUND * (d + 1);
    for (int z = 0; z <= d; z++) cc[z * os] = oc[z], sc[z * os] = os_[z];
    *cr = (rc + tail) * UP + pad;
    *sr = (rs + tail) * UP + pad;
}

/* dynamics.trig_combo, one joint at one interval: the a entries cos b0 + sin b1 + b2 (basis rows b0, b1, b2 of
 * a entries each, the cos and sin models' coefficients at [z cs]): r = (|b0| r_cos + |b1| r_sin) (1 + ROUND)
 * + ROUND (|b0| |cos| + |b1| |sin| + |b2|). Output coefficient z of entry e at oc[z os + e]. */
void tm_trig_entry(int d, int a, const double *basis, const double *cc, double cr, const double *sc, double sr,
                   long cs, double *oc, double *orr, long os) {
    double cm = 0.0, sm = 0.0;
    for (int z = 0; z <= d; z++) cm += fabs(cc[z * cs]), sm += fabs(sc[z * cs]);
    cm += cr, sm += sr;  /* TM.mag() = pmag + r */
    const double *b0 = basis, *b1 = basis + a, *b2 = basis + 2 * a;
    for (int e = 0; e < a; e++) {
        for (int z = 0; z <= d; z++) oc[z * os + e] = cc[z * cs] * b0[e] + sc[z * cs] * b1[e];
        oc[e] += b2[e];
        const double a0 = fabs(b0[e]), a1 = fabs(b1[e]);
        const double mag = a0 * cm + a1 * sm;
        orr[e] = (a0 * cr + a1 * sr) * (1 + ROUND) + ROUND * (mag + fabs(b2[e]));
    }
}

/* np.minimum / np.maximum: NaN if either is NaN. */
static double nmin(double a, double b) { return a != a ? a : (b != b ? b : (b < a ? b : a)); }
static double nmax(double a, double b) { return a != a ? a : (b != b ? b : (b > a ? b : a)); }

/* taylor._cubic_range at one entry: the ends and the derivative's roots inside (a3 = 0: the vertex). */
static void cubic_range(double a0, double a1, double a2, double a3, double *lo, double *hi) {
#define AT(t) (a0 + (t) * (a1 + (t) * (a2 + (t) * a3)))
    const double em = AT(-1.0), ep = AT(1.0);
    double l = nmin(em, ep), h = nmax(em, ep);
    const double disc = 4 * a2 * a2 - 12 * a1 * a3, root = sqrt(disc > 0.0 ? disc : (disc != disc ? disc : 0.0));
    const int cubic = a3 != 0, ok_any = cubic ? disc >= 0 : a2 != 0;
    const double den = cubic ? 6 * a3 : 1.0, quad_den = a2 != 0 ? 2 * a2 : 1.0;
    const double cand[2] = {cubic ? (-2 * a2 + root) / den : -a1 / quad_den,
                            cubic ? (-2 * a2 - root) / den : -a1 / quad_den};
    for (int i = 0; i < 2; i++) {
        const int inside = ok_any && fabs(cand[i]) < 1;
        const double v = AT(inside ? cand[i] : 1.0);
        if (inside) l = nmin(l, v), h = nmax(h, v);
    }
#undef AT
    *lo = l, *hi = h;
}

/* TM.ranges, one entry (coefficients at c[z cs]): the exact range [lo, hi] of the polynomial part (D <= 3) and
 * pad = r UP + ROUND pmag, as np.nan_to_num(pad, nan=inf) (NaN -> inf, +-inf -> +-the largest double). */
void tm_range_entry(int d, const double *c, long cs, double r, double *lo, double *hi, double *pad) {
    const double a0 = c[0];
    double pm = 0.0;
    for (int z = 0; z <= d; z++) pm += fabs(c[z * cs]);
    if (d == 0) {
        *lo = *hi = a0;
    } else if (d == 1) {
        *lo = a0 - fabs(c[cs]), *hi = a0 + fabs(c[cs]);
    } else if (d == 2) {
        const double a1 = c[cs], a2 = c[2 * cs], e0 = a0 - a1 + a2, e1 = a0 + a1 + a2;
        const double safe = a2 != 0 ? a2 : 1.0, tv = a2 != 0 ? -a1 / (2 * safe) : 2.0;
        const double vert = fabs(tv) < 1 ? a0 + tv * (a1 + a2 * tv) : e0;
        *lo = nmin(nmin(e0, e1), vert), *hi = nmax(nmax(e0, e1), vert);
    } else {
        cubic_range(a0, c[cs], c[2 * cs], c[3 * cs], lo, hi);
    }
    const double p = r * UP + ROUND * pm;
    *pad = p != p ? INFINITY : (p == INFINITY ? DBL_MAX : (p == -INFINITY ? -DBL_MAX : p));
}

/* TM.reciprocal, one entry (g's coefficients at gc[z gs]; the output's at oc[z os]): where min g = lo - pad > 0
 * and c_0 > 0, 1/g = sum_k (-delta)^k / c_0^(k+1) (power * constant, then + as TM's operations) plus
 * the tail |delta|^(D+1) / min(g)^(D+2) and 4 u / c_0 for the division; elsewhere (f0 = min = 1 in the
 * coefficients) r = inf. */
void tm_reciprocal_entry(int d, const double *gc, long gs, double gr, double *oc, long os, double *orr) {
    double lo, hi, pad;
    tm_range_entry(d, gc, gs, gr, &lo, &hi, &pad);
    lo = lo - pad;
    const double f0 = gc[0];
    const int ok = (lo > 0) && (f0 > 0);
    const double f0s = ok ? f0 : 1.0, los = ok ? lo : 1.0;
    double dc[NC] = {0.0}, pc[NC], pr = gr, dm = 0.0, out[NC] = {0.0}, outr = 4 * U / f0s;
    for (int z = 1; z <= d; z++) dc[z] = gc[z * gs], dm += fabs(dc[z]);
    dm += gr;
    memcpy(pc, dc, sizeof pc);
    out[0] = 1.0 / f0s;
    for (int k = 1; k <= d; k++) {
        double tc[NC], tr;
        tm_scale_entry(d, pc, 1, pr, (k % 2 ? -1.0 : 1.0) / pow(f0s, k + 1), tc, &tr);
        tm_add(d, 1, out, &outr, tc, &tr, out, &outr);
        if (k < d) {
            double nc[NC], nr;
            tm_mul_entry(d, pc, 1, pr, dc, 1, gr, nc, 1, &nr);
            memcpy(pc, nc, sizeof nc), pr = nr;
        }
    }
    const double tail = pow(dm, d + 1) / pow(los, d + 2);
    for (int z = 0; z <= d; z++) oc[z * os] = out[z];
    *orr = ok ? (outr + tail) * UP : INFINITY;
}

/* The Taylor-model arithmetic of drakevia.certify._taylor_ne (see _taylor_ne.h): taylor.py's TM operations and
 * dynamics.py's helpers, each with its numpy counterpart's rounding inflation term for term. */
#include "_taylor_ne.h"

#include <math.h>

/* TM.pmag: sum_z |c_z| for m entries. */
void tm_pmag(int d, int m, const double *c, double *out) {
    for (int i = 0; i < m; i++) {
        double s = 0.0;
        for (int z = 0; z <= d; z++) s += fabs(c[z * m + i]);
        out[i] = s;
    }
}

/* taylor.matmul, one column of the product: a 6 x 6 model, entry (i, b) at i rs + b cs of each of its
 * coefficient blocks (36 apart), with its pmag apm laid out alike; b a 6-vector model; out 6 entries.
 * full = all coefficient products summed by degree; r = (|a| @ |b|) (1 + 2 ROUND) - pmag(a) @ pmag(b)
 * plus |full[D+1..2D]|, times UP. (A column of matmul is matmul with that column: the same formulas.
 * The sums run over b outermost, so that the six rows' sums are independent chains.) */
void tm_matmul_col(int d, const double *ac, const double *ar, const double *apm, int rs, int cs,
                   const double *bc, const double *br, double *oc, double *orr) {
    double bpm[6], full[NF][6] = {{0.0}}, mm[6] = {0.0}, pp[6] = {0.0};
    tm_pmag(d, 6, bc, bpm);
    for (int b = 0; b < 6; b++) {
        const double bm = bpm[b] + br[b];
        for (int i = 0; i < 6; i++) {
            const int e = i * rs + b * cs;
            mm[i] += (apm[e] + ar[e]) * bm;
            pp[i] += apm[e] * bpm[b];
        }
        for (int p = 0; p <= d; p++)
            for (int q = 0; q <= d; q++) {
                const double x = bc[q * 6 + b], *ap = ac + p * 36 + b * cs;
                for (int i = 0; i < 6; i++) full[p + q][i] += ap[i * rs] * x;
            }
    }
    for (int i = 0; i < 6; i++) {
        double tail = 0.0;
        for (int s = d + 1; s <= 2 * d; s++) tail += fabs(full[s][i]);
        orr[i] = (mm[i] * (1 + 2 * ROUND) - pp[i] + tail) * UP;
        for (int z = 0; z <= d; z++) oc[z * 6 + i] = full[z][i];
    }
}

/* TM.__mul__ of two models, one entry: a's coefficients at ac[z as], b's at bc[z bs], the product's at
 * oc[z os]. full = the convolution; r = |a| |b| (1 + 2 ROUND) - pmag(a) pmag(b) + |full[D+1..2D]|, times UP. */
void tm_mul_entry(int d, const double *ac, int as, double ar, const double *bc, int bs, double br,
                  double *oc, int os, double *orr) {
    double full[NF] = {0.0}, pa = 0.0, pb = 0.0;
    for (int p = 0; p <= d; p++)
        for (int q = 0; q <= d; q++) full[p + q] += ac[p * as] * bc[q * bs];
    for (int z = 0; z <= d; z++) pa += fabs(ac[z * as]), pb += fabs(bc[z * bs]);
    double tail = 0.0;
    for (int s = d + 1; s <= 2 * d; s++) tail += fabs(full[s]);
    *orr = ((pa + ar) * (pb + br) * (1 + 2 * ROUND) - pa * pb + tail) * UP;
    for (int z = 0; z <= d; z++) oc[z * os] = full[z];
}

/* TM.__mul__ by a constant k, one entry: c = k c; r = |k| r UP + ROUND pmag(result). */
void tm_scale_entry(int d, const double *xc, int xs, double xr, double k, double *oc, double *orr) {
    double s = 0.0;
    for (int z = 0; z <= d; z++) oc[z] = xc[z * xs] * k, s += fabs(oc[z]);
    *orr = (fabs(k) * xr) * UP + ROUND * s;
}

/* TM.__add__ of two models of m entries (oc may be ac): c = a + b; r = (ra + rb) UP + ROUND pmag(c). */
void tm_add(int d, int m, const double *ac, const double *ar, const double *bc, const double *br,
            double *oc, double *orr) {
    for (int i = 0; i < m; i++) {
        double s = 0.0;
        for (int z = 0; z <= d; z++) oc[z * m + i] = ac[z * m + i] + bc[z * m + i], s += fabs(oc[z * m + i]);
        orr[i] = (ar[i] + br[i]) * UP + ROUND * s;
    }
}

/* dynamics._add_at, in place: entry ``at`` of x (6 entries) plus the scalar model y (coefficients at
 * yc[z ys]): c += y.c; r = (r + y.r) UP + ROUND sum_z |c_z|; the other entries are unchanged. */
void tm_add_at(int d, double *c, double *r, int at, const double *yc, int ys, double yr) {
    double s = 0.0;
    for (int z = 0; z <= d; z++) c[z * 6 + at] += yc[z * ys], s += fabs(c[z * 6 + at]);
    r[at] = (r[at] + yr) * UP + ROUND * s;
}

/* dynamics._crm_z: x x [e_z; 0] = sign * x[perm], exact. */
void tm_crm_z(int d, const double *xc, const double *xr, double *oc, double *orr) {
    static const int perm[6] = {1, 0, 2, 4, 3, 5};
    static const double sign[6] = {1.0, -1.0, 0.0, 1.0, -1.0, 0.0};
    for (int i = 0; i < 6; i++) {
        for (int z = 0; z <= d; z++) oc[z * 6 + i] = xc[z * 6 + perm[i]] * sign[i];
        orr[i] = xr[perm[i]] * fabs(sign[i]);
    }
}

/* taylor.lin "ab,kb->ka": the constant 6 x cols matrix mm (row-major) times the model x (cols entries):
 * c = mm c_x; r = (r_x @ |mm|^T) UP + ROUND (|x| @ |mm|^T). (Sums over b outermost: six independent chains.) */
void tm_lin_map(int d, int cols, const double *mm, const double *xc, const double *xr, double *oc,
                double *orr) {
    double acc[NC][6] = {{0.0}}, s1[6] = {0.0}, s2[6] = {0.0};
    for (int b = 0; b < cols; b++) {
        double xm = xr[b];
        for (int z = 0; z <= d; z++) xm += fabs(xc[z * cols + b]);  /* pmag + r, as TM.mag */
        for (int a = 0; a < 6; a++) {
            const double w = fabs(mm[a * cols + b]);
            s1[a] += xr[b] * w;
            s2[a] += xm * w;
        }
        for (int z = 0; z <= d; z++) {
            const double x = xc[z * cols + b];
            for (int a = 0; a < 6; a++) acc[z][a] += mm[a * cols + b] * x;
        }
    }
    for (int a = 0; a < 6; a++) {
        for (int z = 0; z <= d; z++) oc[z * 6 + a] = acc[z][a];
        orr[a] = s1[a] * UP + ROUND * s2[a];
    }
}

/* taylor.lin "b,kab->ka": a dim x dim matrix model x (coefficient blocks dim^2 apart; its pmag xpm) times the
 * constant vector v: c = c_x v; r = (r_x @ |v|) UP + ROUND (|x| @ |v|). */
void tm_lin_model_vec(int d, int dim, const double *xc, const double *xr, const double *xpm, const double *v,
                      double *oc, double *orr) {
    double acc[NC][6] = {{0.0}}, s1[6] = {0.0}, s2[6] = {0.0};
    for (int b = 0; b < dim; b++) {
        const double w = fabs(v[b]);
        for (int a = 0; a < dim; a++) {
            s1[a] += xr[a * dim + b] * w;
            s2[a] += (xpm[a * dim + b] + xr[a * dim + b]) * w;
        }
        for (int z = 0; z <= d; z++)
            for (int a = 0; a < dim; a++) acc[z][a] += xc[z * dim * dim + a * dim + b] * v[b];
    }
    for (int a = 0; a < dim; a++) {
        for (int z = 0; z <= d; z++) oc[z * dim + a] = acc[z][a];
        orr[a] = s1[a] * UP + ROUND * s2[a];
    }
}

/* taylor.matmul of two 3 x 3 models (coefficient blocks 9 apart; their pmags apm, bpm): full = all coefficient
 * products summed by degree; r = (|a| @ |b|) (1 + 2 ROUND) - pmag(a) @ pmag(b) + |full[D+1..2D]|, times UP. */
void tm_matmul33(int d, const double *ac, const double *ar, const double *apm, const double *bc,
                 const double *br, const double *bpm, double *oc, double *orr) {
    double full[NF][9] = {{0.0}}, mm[9] = {0.0}, pp[9] = {0.0};
    for (int b = 0; b < 3; b++) {
        for (int i = 0; i < 3; i++)
            for (int col = 0; col < 3; col++) {
                mm[i * 3 + col] += (apm[i * 3 + b] + ar[i * 3 + b]) * (bpm[b * 3 + col] + br[b * 3 + col]);
                pp[i * 3 + col] += apm[i * 3 + b] * bpm[b * 3 + col];
            }
        for (int p = 0; p <= d; p++)
            for (int q = 0; q <= d; q++)
                for (int i = 0; i < 3; i++)
                    for (int col = 0; col < 3; col++)
                        full[p + q][i * 3 + col] += ac[p * 9 + i * 3 + b] * bc[q * 9 + b * 3 + col];
    }
    for (int e = 0; e < 9; e++) {
        double tail = 0.0;
        for (int s = d + 1; s <= 2 * d; s++) tail += fabs(full[s][e]);
        orr[e] = (mm[e] * (1 + 2 * ROUND) - pp[e] + tail) * UP;
        for (int z = 0; z <= d; z++) oc[z * 9 + e] = full[z][e];
    }
}

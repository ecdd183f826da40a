/* The rotor's time stepping for the standalone FMU.  Part of rotorsim (MIT licence).
 *
 * The same equations, coordinates and output map as rotorsim.simulate / rotorsim.stepper:
 *
 *   x = (q, q'), x' = A(W, W') x + b(W, W') + B_r (g_c cos th + g_s sin th),
 *   A = [[0, I], [-Mi (K + W D - W^2 N + W' H), -Mi (C + W G)]],  b = ub Mi (W^2 U + W' V),
 *
 * in the integrated coordinates (the full q, or xi of the Sec. 4 modal basis with the static
 * correction of the truncated modes in the outputs).  The rotating loads are states of the
 * augmented vector w = (x, 1, a, b), a = g_c cos th + g_s sin th, b = g_c sin th - g_s cos th
 * (a' = -W b, b' = W a), so the held inputs stay outside the matrices:
 *
 * - constant speed: x(t+h) = T w with T the x rows of expm(Aug h), cached per (W, h): exact;
 * - changing speed: the step's transition T(W0) is a smooth function of the speed W0 at the
 *   step's start (for a given step h and drive input); it is tabulated on a grid of speeds
 *   W_j = j g (each entry: fourth-order Magnus sub-steps at Gauss points of the speed profile,
 *   as rotorsim.stepper takes them) and interpolated by a Lagrange polynomial in W0 (6 points for
 *   the reduced model, 8 for the full one).
 *   No exponential is taken in a step unless the speed reaches a new grid entry.  A change of
 *   the drive input p (the acceleration, or the drive torque) within dp of the table's p_r is
 *   taken to first order from a second table at p_r + dp (the second-order term is below 1e-11
 *   for the tested rotors); beyond it the table restarts at the new p.
 */
#include "rs_engine.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rs_linalg.h"

/* Lagrange points and grid spacing g = phase / h (rad/s) of the tabulated transitions: the reduced
 * model rebuilds its table at each basis refresh (fewer points pay), the full model never does
 * (a wider grid pays).  Measured against rotorsim.stepper on the Table 3 rotor: below 3e-8 of each
 * channel's range (tests/test_standalone_fmu.py, docs/standalone-fmu.md). */
#ifndef RS_POINTS_REDUCED
#define RS_POINTS_REDUCED 6
#endif
#ifndef RS_PHASE_REDUCED
#define RS_PHASE_REDUCED 0.03
#endif
#ifndef RS_POINTS_FULL
#define RS_POINTS_FULL 8
#endif
#ifndef RS_PHASE_FULL
#define RS_PHASE_FULL 0.08
#endif
#define NI_MAX 8
#ifndef RS_NODE_SLOTS
#define RS_NODE_SLOTS 16
#endif
#ifndef RS_EXACT_SLOTS
#define RS_EXACT_SLOTS 4
#endif
#ifndef RS_DRIVE_STEP
#define RS_DRIVE_STEP 10.0 /* rad/s^2: dp of the drive input's first-order table (times Ip for a torque) */
#endif

#define GAUSS1 0.21132486540518711775 /* 1/2 - sqrt(3)/6 */
#define GAUSS2 0.78867513459481288225 /* 1/2 + sqrt(3)/6 */
#define MAGNUS_C 0.14433756729740644113 /* sqrt(3)/12 */

typedef struct {
    int n;          /* integrated coordinates */
    double speed;   /* basis speed (reduced model) */
    long gen;       /* identity of these coordinates in the caches */
    int valid;
    double* P;      /* ndof x n basis (reduced only) */
    double *Mr, *Cr, *Gr, *Kr, *Dr, *Nr, *Hr; /* n x n, in the coordinates */
    double *ur, *vr, *lyr, *lzr;              /* n */
    double *MK, *MD, *MN, *MH, *MC, *MG;      /* -Mi K, -Mi D, Mi N, -Mi H, -Mi C, -Mi G */
    double *MU, *MV;                          /* Mi U, Mi V */
    double* Br;                               /* n x mr: Mi L_Y, Mi L_Z, Mi P[f_Y], Mi P[f_Z] ... */
    double* Pq;                               /* nrows x n: rows of q for the outputs */
    double* res;                              /* nrows x nl: static correction (reduced only) */
    double *PqT, *resT;                       /* the same, column-major (for the vectorised kernel) */
    double ws;                                /* velocity scale of the balanced exponentials */
} coords;

typedef struct {
    int valid;
    long gen;
    double h, p, speed; /* p: drive input of a table entry; speed: W of an exact entry */
    long j;
    unsigned long used;
    double* T; /* R x S, column-major */
} slot;

struct rs_engine {
    const rs_model* m;
    rs_settings s;
    int nd, half, n, R, mr, S, nrows, nl, nf, ns, nb, reduced;
    int points;   /* Lagrange points of the tabulated transitions */
    double phase; /* their grid spacing times the step */
    coords cbuf[2];
    int cur; /* index of the current coordinates in cbuf */
    long next_gen;
    /* state */
    double t, speed, angle, accel, drive_torque;
    double trig_angle, trig_cos, trig_sin; /* cos and sin of trig_angle (the outputs' angle is the next step's) */
    double *x, *forces;
    long checked;
    int table_valid;
    double table_h, table_p; /* the table's step and drive input p_r */
    /* caches */
    slot nodes[RS_NODE_SLOTS], exact[RS_EXACT_SLOTS];
    unsigned long clock;
    /* scratch */
    double *A1, *A2, *X, *E, *Prod, *Tmp, *ework; /* S x S, ework 5 S^2 */
    double *w, *wl, *y, *ynode, *ydiff;           /* S, S, R, NI x R, 3 x R */
    double *gc, *gs;                              /* mr */
    double *qrow, *vrow, *coef;                   /* nrows, 2nb, nl */
    double *bd;  /* coordinate-build scratch */
    int* piv;
    size_t bd_size;
    rs_stats stats;
};

/* ------------------------------------------------------------------------------------------ */
static void say(char* msg, size_t len, const char* text) {
    if (msg && len) {
        strncpy(msg, text, len - 1);
        msg[len - 1] = 0;
    }
}

static int alloc_coords(coords* c, int nd, int n, int mr, int nrows, int nl, int reduced) {
    size_t nn = (size_t)n * n;
    size_t total = 13 * nn + 6 * (size_t)n + (size_t)n * mr + 2 * (size_t)nrows * n + (size_t)nrows * nl;
    if (reduced) total += (size_t)nd * n + (size_t)nrows * nl;
    double* p = (double*)calloc(total, sizeof(double));
    if (!p) return 1;
    c->n = n;
    c->Mr = p, p += nn;
    c->Cr = p, p += nn;
    c->Gr = p, p += nn;
    c->Kr = p, p += nn;
    c->Dr = p, p += nn;
    c->Nr = p, p += nn;
    c->Hr = p, p += nn;
    c->MK = p, p += nn;
    c->MD = p, p += nn;
    c->MN = p, p += nn;
    c->MH = p, p += nn;
    c->MC = p, p += nn;
    c->MG = p, p += nn;
    c->ur = p, p += n;
    c->vr = p, p += n;
    c->lyr = p, p += n;
    c->lzr = p, p += n;
    c->MU = p, p += n;
    c->MV = p, p += n;
    c->Br = p, p += (size_t)n * mr;
    c->Pq = p, p += (size_t)nrows * n;
    c->PqT = p, p += (size_t)nrows * n;
    c->resT = p, p += (size_t)nrows * nl;
    if (reduced) {
        c->P = p, p += (size_t)nd * n;
        c->res = p, p += (size_t)nrows * nl;
    } else {
        c->P = NULL, c->res = NULL;
    }
    c->valid = 0;
    return 0;
}

static int output_dof(const rs_engine* e, int row) {
    /* rows: Y of every sensor, Z of every sensor, then (Y, Z) of every bearing */
    const rs_model* m = e->m;
    if (row < e->ns) return m->sensor_dofs[2 * row];
    if (row < 2 * e->ns) return m->sensor_dofs[2 * (row - e->ns) + 1];
    return m->bearing_dofs[row - 2 * e->ns];
}

/* P^T A P for the block-diagonal basis P (nd x n): out n x n; AP scratch nd x n. */
static void project(const rs_engine* e, const double* P, const double* A, double* AP, double* out) {
    int nd = e->nd, n = e->n;
    rs_matmul(nd, nd, n, A, P, AP);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0.0;
            for (int k = 0; k < nd; k++) s += P[(size_t)k * n + i] * AP[(size_t)k * n + j];
            out[(size_t)i * n + j] = s;
        }
}

static void project_vec(const rs_engine* e, const double* P, const double* v, double* out) {
    for (int i = 0; i < e->n; i++) {
        double s = 0.0;
        for (int k = 0; k < e->nd; k++) s += P[(size_t)k * e->n + i] * v[k];
        out[i] = s;
    }
}

/* The coordinates at basis speed W (Simulator._coords_for / simulate._Coordinates). */
static int build_coords(rs_engine* e, coords* c, double speed, char* msg, size_t msglen) {
    const rs_model* m = e->m;
    int nd = e->nd, n = e->n, hh = e->half, nrows = e->nrows, nl = e->nl, mr = e->mr;
    size_t nn = (size_t)n * n;
    double* b = e->bd;
    double *AP = b, *KW = AP + (size_t)nd * n, *L = KW + (size_t)nd * nd, *L2 = L + (size_t)nd * nl;
    double *kp = L2 + (size_t)nd * nl, *mp = kp + (size_t)hh * hh, *V = mp + (size_t)hh * hh, *lam = V + (size_t)hh * hh;
    double *Mi = lam + hh, *T1 = Mi + nn, *T2 = T1 + nn;
    int* piv = e->piv;
    e->stats.basis_builds++;
    c->speed = speed;
    if (e->reduced) {
        int r = n / 2;
        memset(c->P, 0, sizeof(double) * (size_t)nd * n);
        for (int plane = 0; plane < 2; plane++) {
            /* Eqs. (31)-(32) with the erratum: (k - W^2 n) phi = lambda m phi per plane, phi^T m phi = I */
            int o = plane * hh;
            for (int i = 0; i < hh; i++)
                for (int j = 0; j < hh; j++) {
                    size_t ij = (size_t)(o + i) * nd + (o + j), ji = (size_t)(o + j) * nd + (o + i);
                    kp[(size_t)i * hh + j] = 0.5 * ((m->K[ij] - speed * speed * m->N[ij]) + (m->K[ji] - speed * speed * m->N[ji]));
                    mp[(size_t)i * hh + j] = 0.5 * (m->M[ij] + m->M[ji]);
                }
            if (rs_cholesky(hh, mp)) {
                say(msg, msglen, "the mass matrix of a plane is not positive definite: no modal basis (use modes = 0)");
                return 1;
            }
            /* W = L^-1 k L^-T (mp now holds L in its lower triangle) */
            for (int j = 0; j < hh; j++) /* columns of k: forward substitution */
                for (int i = 0; i < hh; i++) {
                    double s = kp[(size_t)i * hh + j];
                    for (int k = 0; k < i; k++) s -= mp[(size_t)i * hh + k] * kp[(size_t)k * hh + j];
                    kp[(size_t)i * hh + j] = s / mp[(size_t)i * hh + i];
                }
            for (int i = 0; i < hh; i++) /* rows: (L^-1 (L^-1 k)^T)^T */
                for (int j = 0; j < hh; j++) {
                    double s = kp[(size_t)i * hh + j];
                    for (int k = 0; k < j; k++) s -= mp[(size_t)j * hh + k] * kp[(size_t)i * hh + k];
                    kp[(size_t)i * hh + j] = s / mp[(size_t)j * hh + j];
                }
            for (int i = 0; i < hh; i++) /* symmetrise the rounding */
                for (int j = i + 1; j < hh; j++) {
                    double a = 0.5 * (kp[(size_t)i * hh + j] + kp[(size_t)j * hh + i]);
                    kp[(size_t)i * hh + j] = kp[(size_t)j * hh + i] = a;
                }
            rs_symmetric_eigen(hh, kp, lam, V);
            /* phi = L^-T y for the r lowest */
            for (int col = 0; col < r; col++)
                for (int i = hh - 1; i >= 0; i--) {
                    double s = V[(size_t)i * hh + col];
                    for (int k = i + 1; k < hh; k++) s -= mp[(size_t)k * hh + i] * c->P[(size_t)(o + k) * n + plane * r + col];
                    c->P[(size_t)(o + i) * n + plane * r + col] = s / mp[(size_t)i * hh + i];
                }
        }
        project(e, c->P, m->M, AP, c->Mr);
        project(e, c->P, m->C, AP, c->Cr);
        project(e, c->P, m->G, AP, c->Gr);
        project(e, c->P, m->K, AP, c->Kr);
        project(e, c->P, m->D, AP, c->Dr);
        project(e, c->P, m->N, AP, c->Nr);
        project(e, c->P, m->H, AP, c->Hr);
        project_vec(e, c->P, m->U, c->ur);
        project_vec(e, c->P, m->V, c->vr);
        project_vec(e, c->P, m->LY, c->lyr);
        project_vec(e, c->P, m->LZ, c->lzr);
    } else {
        memcpy(c->Mr, m->M, sizeof(double) * nn);
        memcpy(c->Cr, m->C, sizeof(double) * nn);
        memcpy(c->Gr, m->G, sizeof(double) * nn);
        memcpy(c->Kr, m->K, sizeof(double) * nn);
        memcpy(c->Dr, m->D, sizeof(double) * nn);
        memcpy(c->Nr, m->N, sizeof(double) * nn);
        memcpy(c->Hr, m->H, sizeof(double) * nn);
        memcpy(c->ur, m->U, sizeof(double) * n);
        memcpy(c->vr, m->V, sizeof(double) * n);
        memcpy(c->lyr, m->LY, sizeof(double) * n);
        memcpy(c->lzr, m->LZ, sizeof(double) * n);
    }
    /* Mi = inverse of the (projected) mass matrix */
    memcpy(T1, c->Mr, sizeof(double) * nn);
    if (rs_lu(n, T1, piv)) {
        say(msg, msglen, "the mass matrix is singular");
        return 1;
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) Mi[(size_t)i * n + j] = i == j ? 1.0 : 0.0;
    rs_lu_solve(n, T1, piv, n, Mi);
    const double* src[6] = {c->Kr, c->Dr, c->Nr, c->Hr, c->Cr, c->Gr};
    double* dst[6] = {c->MK, c->MD, c->MN, c->MH, c->MC, c->MG};
    const double sign[6] = {-1.0, -1.0, 1.0, -1.0, -1.0, -1.0};
    for (int k = 0; k < 6; k++) {
        rs_matmul(n, n, n, Mi, src[k], dst[k]);
        if (sign[k] < 0)
            for (size_t i = 0; i < nn; i++) dst[k][i] = -dst[k][i];
    }
    rs_matvec(n, n, Mi, c->ur, c->MU);
    rs_matvec(n, n, Mi, c->vr, c->MV);
    /* Br columns: Mi L_Y, Mi L_Z, then Mi P[dof]^T for (Y, Z) of each force node */
    for (int col = 0; col < mr; col++) {
        for (int k = 0; k < n; k++) {
            double v;
            if (col == 0) v = c->lyr[k];
            else if (col == 1) v = c->lzr[k];
            else {
                int dof = m->force_dofs[col - 2];
                v = e->reduced ? c->P[(size_t)dof * n + k] : (k == dof ? 1.0 : 0.0);
            }
            T2[k] = v;
        }
        for (int i = 0; i < n; i++) {
            double s = 0.0;
            for (int k = 0; k < n; k++) s += Mi[(size_t)i * n + k] * T2[k];
            c->Br[(size_t)i * mr + col] = s;
        }
    }
    /* output rows of q */
    for (int row = 0; row < nrows; row++) {
        int dof = output_dof(e, row);
        for (int k = 0; k < n; k++)
            c->Pq[(size_t)row * n + k] = e->reduced ? c->P[(size_t)dof * n + k] : (k == dof ? 1.0 : 0.0);
    }
    /* static correction of the truncated modes: K_W^-1 L - P (P^T K_W P)^-1 P^T L at the basis speed,
     * L = [U V L_Y L_Z, unit loads at the force DOFs] (simulate._Coordinates) */
    if (e->reduced) {
        for (int i = 0; i < nd; i++) {
            for (int j = 0; j < nd; j++) {
                size_t ij = (size_t)i * nd + j;
                KW[ij] = m->K[ij] + speed * m->D[ij] - speed * speed * m->N[ij];
            }
            L[(size_t)i * nl + 0] = m->U[i];
            L[(size_t)i * nl + 1] = m->V[i];
            L[(size_t)i * nl + 2] = m->LY[i];
            L[(size_t)i * nl + 3] = m->LZ[i];
            for (int f = 0; f < 2 * e->nf; f++) L[(size_t)i * nl + 4 + f] = m->force_dofs[f] == i ? 1.0 : 0.0;
        }
        /* reduced part first (KW still intact): P (P^T K P)^-1 P^T L */
        project(e, c->P, KW, AP, T1);
        double* PL = L2; /* n x nl */
        for (int i = 0; i < n; i++)
            for (int j = 0; j < nl; j++) {
                double s = 0.0;
                for (int k = 0; k < nd; k++) s += c->P[(size_t)k * n + i] * L[(size_t)k * nl + j];
                PL[(size_t)i * nl + j] = s;
            }
        if (rs_lu(n, T1, piv)) {
            say(msg, msglen, "the reduced stiffness is singular at the basis speed");
            return 1;
        }
        rs_lu_solve(n, T1, piv, nl, PL);
        if (rs_lu(nd, KW, piv)) {
            say(msg, msglen, "the stiffness K + W D - W^2 N is singular at the basis speed");
            return 1;
        }
        rs_lu_solve(nd, KW, piv, nl, L); /* L <- K_W^-1 L */
        for (int row = 0; row < nrows; row++) {
            int dof = output_dof(e, row);
            for (int j = 0; j < nl; j++) {
                double s = 0.0;
                for (int k = 0; k < n; k++) s += c->P[(size_t)dof * n + k] * PL[(size_t)k * nl + j];
                c->res[(size_t)row * nl + j] = L[(size_t)dof * nl + j] - s;
            }
        }
    }
    for (int row = 0; row < nrows; row++) {
        for (int k = 0; k < n; k++) c->PqT[(size_t)k * nrows + row] = c->Pq[(size_t)row * n + k];
        if (e->reduced)
            for (int k = 0; k < nl; k++) c->resT[(size_t)k * nrows + row] = c->res[(size_t)row * nl + k];
    }
    double wmax = 1.0;
    for (int i = 0; i < n; i++) {
        double s = 0.0;
        for (int k = 0; k < n; k++) s += fabs(c->MK[(size_t)i * n + k]);
        if (s > wmax) wmax = s;
    }
    c->ws = sqrt(wmax);
    c->gen = e->next_gen++;
    c->valid = 1;
    return 0;
}

/* xi = (P^T M P)^-1 P^T M q of a physical q (ndof), for the current coordinates. */
static int project_state(rs_engine* e, const coords* c, const double* q, double* xi) {
    int nd = e->nd, n = e->n;
    double *Mq = e->bd, *Mt = Mq + nd;
    rs_matvec(nd, nd, e->m->M, q, Mq);
    project_vec(e, c->P, Mq, xi);
    memcpy(Mt, c->Mr, sizeof(double) * (size_t)n * n);
    if (rs_lu(n, Mt, e->piv)) return 1;
    rs_lu_solve(n, Mt, e->piv, 1, xi);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
rs_engine* rs_engine_new(const rs_model* m, const rs_settings* s, char* msg, size_t msglen) {
    if (s->modes < 0 || s->modes > m->half) {
        char text[160];
        snprintf(text, sizeof text, "modes must be 0 (full model) .. %d for this mesh, got %d", m->half, s->modes);
        say(msg, msglen, text);
        return NULL;
    }
    rs_engine* e = (rs_engine*)calloc(1, sizeof(rs_engine));
    if (!e) {
        say(msg, msglen, "out of memory");
        return NULL;
    }
    e->m = m, e->s = *s;
    e->nd = m->ndof, e->half = m->half;
    e->reduced = s->modes > 0;
    e->n = e->reduced ? 2 * s->modes : m->ndof;
    e->nf = m->n_force, e->ns = m->n_sensor, e->nb = m->n_bearing;
    e->R = 2 * e->n;
    e->mr = 2 + 2 * e->nf;
    e->S = e->R + 1 + 2 * e->mr;
    e->nrows = 2 * e->ns + 2 * e->nb;
    e->nl = 4 + 2 * e->nf;
    e->next_gen = 1;
    e->points = e->reduced ? RS_POINTS_REDUCED : RS_POINTS_FULL;
    e->phase = e->reduced ? RS_PHASE_REDUCED : RS_PHASE_FULL;
    if (e->points < 3 || e->points > NI_MAX) e->points = 6;
    int fail = 0;
    for (int k = 0; k < 2; k++) fail |= alloc_coords(&e->cbuf[k], e->nd, e->n, e->mr, e->nrows, e->nl, e->reduced);
    size_t SS = (size_t)e->S * e->S, RS = (size_t)e->R * e->S;
    size_t nd = e->nd, n = e->n, hh = e->half, nl = e->nl;
    e->bd_size = nd * n + nd * nd + 2 * nd * nl + 3 * hh * hh + hh + 3 * n * n + 8 * n * n + 4 * n + 4 * nd;
    size_t total = 11 * SS + (RS_NODE_SLOTS + RS_EXACT_SLOTS) * RS + 2 * e->S + (size_t)e->R * (1 + NI_MAX + 3) + 2 * e->mr +
                   e->nrows + 2 * e->nb + e->nl + 2 * n + 2 * e->nf + e->bd_size;
    double* p = fail ? NULL : (double*)calloc(total, sizeof(double));
    e->piv = (int*)calloc(nd + 2 * n + 1, sizeof(int));
    if (!p || !e->piv) {
        say(msg, msglen, "out of memory");
        rs_engine_free(e);
        if (p) free(p);
        return NULL;
    }
    e->A1 = p, p += SS;
    e->A2 = p, p += SS;
    e->X = p, p += SS;
    e->E = p, p += SS;
    e->Prod = p, p += SS;
    e->Tmp = p, p += SS;
    e->ework = p, p += 5 * SS;
    for (int k = 0; k < RS_NODE_SLOTS; k++) e->nodes[k].T = p, p += RS;
    for (int k = 0; k < RS_EXACT_SLOTS; k++) e->exact[k].T = p, p += RS;
    e->w = p, p += e->S;
    e->wl = p, p += e->S;
    e->y = p, p += e->R;
    e->ynode = p, p += (size_t)NI_MAX * e->R;
    e->ydiff = p, p += (size_t)3 * e->R;
    e->gc = p, p += e->mr;
    e->gs = p, p += e->mr;
    e->qrow = p, p += e->nrows;
    e->vrow = p, p += 2 * e->nb;
    e->coef = p, p += e->nl;
    e->x = p, p += 2 * n;
    e->forces = p, p += 2 * e->nf;
    e->bd = p;
    e->cur = 0;
    /* the full model's coordinates never change; a reduced basis is built at the start speed by reset */
    if (!e->reduced && build_coords(e, &e->cbuf[0], 0.0, msg, msglen)) {
        rs_engine_free(e);
        return NULL;
    }
    return e;
}

void rs_engine_free(rs_engine* e) {
    if (!e) return;
    if (e->A1) free(e->A1);
    for (int k = 0; k < 2; k++)
        if (e->cbuf[k].Mr) free(e->cbuf[k].Mr);
    free(e->piv);
    free(e);
}

static coords* cur(rs_engine* e) { return &e->cbuf[e->cur]; }

static void trig(rs_engine* e, double angle, double* c, double* s) {
    if (angle != e->trig_angle) e->trig_angle = angle, e->trig_cos = cos(angle), e->trig_sin = sin(angle);
    *c = e->trig_cos, *s = e->trig_sin;
}

/* Coordinates at basis speed W: the current ones, the spare if it matches, or rebuilt in the spare. */
static int use_coords(rs_engine* e, double speed, char* msg, size_t msglen) {
    if (!e->reduced) return 0;
    if (cur(e)->valid && cur(e)->speed == speed) return 0;
    coords* spare = &e->cbuf[1 - e->cur];
    if (!(spare->valid && spare->speed == speed))
        if (build_coords(e, spare, speed, msg, msglen)) return 1;
    e->cur = 1 - e->cur;
    return 0;
}

static double spin_torque(const rs_engine* e, double speed) {
    double friction = speed > 0 ? e->s.load_torque : (speed < 0 ? -e->s.load_torque : 0.0);
    return e->drive_torque - friction - e->s.load_viscous * speed - e->s.load_quadratic * speed * fabs(speed);
}

/* RK4 of (theta, W) over h, as rotorsim.stepper.RotorStepper._rk4_spin. */
static void rk4_spin(const rs_engine* e, double* theta, double* speed, double h) {
    const double Ip = e->m->polar_inertia, w0 = *speed;
    double k1 = spin_torque(e, w0) / Ip;
    double k2 = spin_torque(e, w0 + 0.5 * h * k1) / Ip;
    double k3 = spin_torque(e, w0 + 0.5 * h * k2) / Ip;
    double k4 = spin_torque(e, w0 + h * k3) / Ip;
    double w1 = w0 + 0.5 * h * k1, w2 = w0 + 0.5 * h * k2, w3 = w0 + h * k3;
    *theta = *theta + h / 6.0 * (w0 + 2 * w1 + 2 * w2 + w3);
    *speed = w0 + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
}

int rs_engine_reset(rs_engine* e, double speed, double drive, int initial, char* msg, size_t msglen) {
    const rs_model* m = e->m;
    int n = e->n, nd = e->nd;
    size_t nn = (size_t)n * n;
    e->t = 0.0, e->speed = speed, e->angle = 0.0;
    e->trig_angle = 0.0, e->trig_cos = 1.0, e->trig_sin = 0.0;
    if (m->drive == 1) {
        e->drive_torque = drive;
        e->accel = spin_torque(e, speed) / m->polar_inertia;
    } else {
        e->drive_torque = 0.0;
        e->accel = drive;
    }
    e->checked = 0;
    e->table_valid = 0;
    for (int k = 0; k < 2 * e->nf; k++) e->forces[k] = 0.0;
    if (e->reduced) {
        e->cbuf[0].valid = e->cbuf[1].valid = 0;
        if (build_coords(e, &e->cbuf[e->cur], speed, msg, msglen)) return 1;
    }
    coords* c = cur(e);
    double *q = e->x, *v = e->x + n;
    memset(e->x, 0, sizeof(double) * 2 * n);
    double* b = e->bd;
    if (initial == RS_REST) return 0;
    if (initial == RS_SAG) {
        /* static sag under gravity at theta = 0 (full K), spinning with the frame */
        double *K = b, *qf = K + (size_t)nd * nd, *vf = qf + nd;
        memcpy(K, m->K, sizeof(double) * (size_t)nd * nd);
        for (int i = 0; i < nd; i++) qf[i] = e->s.gravity_y * m->LY[i] + e->s.gravity_z * m->LZ[i];
        if (rs_lu(nd, K, e->piv)) {
            say(msg, msglen, "the stiffness matrix is singular: no static sag (initial = rest avoids it)");
            return 1;
        }
        rs_lu_solve(nd, K, e->piv, 1, qf);
        for (int i = 0; i < e->half; i++) vf[i] = speed * qf[e->half + i], vf[e->half + i] = -speed * qf[i];
        if (!e->reduced) {
            memcpy(q, qf, sizeof(double) * nd);
            memcpy(v, vf, sizeof(double) * nd);
            return 0;
        }
        /* project_state uses bd from its start: move qf, vf out of the way first */
        double* hold = b + (size_t)nd * nd + 2 * nd;
        memcpy(hold, qf, sizeof(double) * nd);
        memcpy(hold + nd, vf, sizeof(double) * nd);
        double* keep = hold + 2 * nd;
        memcpy(keep, hold, sizeof(double) * 2 * nd);
        if (project_state(e, c, keep, q) || project_state(e, c, keep + nd, v)) {
            say(msg, msglen, "the projected mass matrix is singular");
            return 1;
        }
        return 0;
    }
    /* steady: the steady unbalance and gravity response at (W, theta = 0) (Simulator.steady_state) */
    double *K = b, *A = K + nn, *rhs = A + 4 * nn;
    const double W = speed, a = e->accel, ub = e->s.unbalance;
    for (size_t i = 0; i < nn; i++) K[i] = c->Kr[i] + W * c->Dr[i] - W * W * c->Nr[i] + a * c->Hr[i];
    for (int i = 0; i < n; i++) q[i] = ub * (W * W * c->ur[i] + a * c->vr[i]);
    if (rs_lu(n, K, e->piv)) {
        say(msg, msglen, "K + W D - W^2 N is singular at the start speed: no steady state (use initial = rest)");
        return 1;
    }
    rs_lu_solve(n, K, e->piv, 1, q);
    const double gy = e->s.gravity_y, gz = e->s.gravity_z;
    if (gy != 0.0 || gz != 0.0) {
        /* [(K_W - W^2 M) - j W (C + W G)] qc = Qc + j Qs as a real 2n system */
        int n2 = 2 * n;
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) {
                size_t ij = (size_t)i * n + j;
                double ar = c->Kr[ij] + W * c->Dr[ij] - W * W * c->Nr[ij] - W * W * c->Mr[ij];
                double ai = -W * (c->Cr[ij] + W * c->Gr[ij]);
                A[(size_t)i * n2 + j] = ar, A[(size_t)i * n2 + n + j] = -ai;
                A[(size_t)(n + i) * n2 + j] = ai, A[(size_t)(n + i) * n2 + n + j] = ar;
            }
        for (int i = 0; i < n; i++) {
            rhs[i] = gy * c->lyr[i] + gz * c->lzr[i];
            rhs[n + i] = gz * c->lyr[i] - gy * c->lzr[i];
        }
        if (rs_lu(n2, A, e->piv)) {
            say(msg, msglen, "the gravity response is singular at the start speed (use initial = sag or rest)");
            return 1;
        }
        rs_lu_solve(n2, A, e->piv, 1, rhs);
        for (int i = 0; i < n; i++) q[i] += rhs[i], v[i] = W * rhs[n + i];
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Balanced augmented matrix (S x S) at (W, W'), times `scale`, into A: order (q, v/ws, 1, a, b). */
static void augmented(const rs_engine* e, const coords* c, double W, double dW, double scale, double* A) {
    int n = e->n, S = e->S, mr = e->mr;
    const double ws = c->ws, iws = 1.0 / ws, ub = e->s.unbalance;
    memset(A, 0, sizeof(double) * (size_t)S * S);
    for (int i = 0; i < n; i++) A[(size_t)i * S + n + i] = scale * ws;
    for (int i = 0; i < n; i++) {
        double* row = A + (size_t)(n + i) * S;
        const size_t o = (size_t)i * n;
        for (int j = 0; j < n; j++) {
            row[j] = scale * iws * (c->MK[o + j] + W * c->MD[o + j] + W * W * c->MN[o + j] + dW * c->MH[o + j]);
            row[n + j] = scale * (c->MC[o + j] + W * c->MG[o + j]);
        }
        row[2 * n] = scale * iws * ub * (W * W * c->MU[i] + dW * c->MV[i]);
        for (int k = 0; k < mr; k++) row[2 * n + 1 + k] = scale * iws * c->Br[(size_t)i * mr + k];
    }
    int ia = 2 * n + 1, ib = ia + mr;
    for (int k = 0; k < mr; k++) {
        A[(size_t)(ia + k) * S + ib + k] = -scale * W;
        A[(size_t)(ib + k) * S + ia + k] = scale * W;
    }
}

/* Store the x rows of a balanced S x S propagator E as T (R x S, column-major, unbalanced). */
static void store(const rs_engine* e, const coords* c, const double* E, double* T) {
    int n = e->n, R = e->R, S = e->S;
    for (int col = 0; col < S; col++) {
        double dc = (col >= n && col < 2 * n) ? 1.0 / c->ws : 1.0;
        for (int r = 0; r < R; r++) T[(size_t)col * R + r] = (r >= n ? c->ws : 1.0) * E[(size_t)r * S + col] * dc;
    }
}

static slot* pick(slot* slots, int count, unsigned long* clock) {
    slot* best = &slots[0];
    for (int k = 0; k < count; k++) {
        if (!slots[k].valid) return &slots[k];
        if (slots[k].used < best->used) best = &slots[k];
    }
    (void)clock;
    return best;
}

/* Exact transition at constant speed W over h (cached). */
static const double* exact_transition(rs_engine* e, double W, double h) {
    coords* c = cur(e);
    for (int k = 0; k < RS_EXACT_SLOTS; k++) {
        slot* s = &e->exact[k];
        if (s->valid && s->gen == c->gen && s->speed == W && s->h == h) {
            s->used = ++e->clock;
            return s->T;
        }
    }
    slot* s = pick(e->exact, RS_EXACT_SLOTS, &e->clock);
    augmented(e, c, W, 0.0, h, e->X);
    rs_expm(e->S, e->X, e->E, e->ework);
    e->stats.exponentials++;
    store(e, c, e->E, s->T);
    s->valid = 1, s->gen = c->gen, s->speed = W, s->h = h, s->used = ++e->clock;
    return s->T;
}

/* The step's speed and rate at the two Gauss points of each Magnus sub-step (as RotorStepper). */
static void magnus_product(rs_engine* e, const coords* c, double W0, double h, double p) {
    const rs_model* m = e->m;
    int S = e->S;
    size_t SS = (size_t)S * S;
    double maxsub = e->reduced ? m->max_substep_reduced : m->max_substep_full;
    int count = (int)ceil(h / maxsub - 1e-9);
    if (count < 1) count = 1;
    double hs = h / count, om = W0, keep_torque = e->drive_torque;
    if (m->drive == 1) e->drive_torque = p;
    for (int k = 0; k < count; k++) {
        double W1, a1, W2, a2;
        if (m->drive == 1) {
            double th = 0.0, w = om;
            rk4_spin(e, &th, &w, GAUSS1 * hs);
            W1 = w, a1 = spin_torque(e, w) / m->polar_inertia;
            rk4_spin(e, &th, &w, (GAUSS2 - GAUSS1) * hs);
            W2 = w, a2 = spin_torque(e, w) / m->polar_inertia;
            rk4_spin(e, &th, &w, (1.0 - GAUSS2) * hs);
            om = w;
        } else {
            W1 = om + p * GAUSS1 * hs, a1 = p;
            W2 = om + p * GAUSS2 * hs, a2 = p;
            om += p * hs;
        }
        augmented(e, c, W1, a1, 1.0, e->A1);
        augmented(e, c, W2, a2, 1.0, e->A2);
        /* Omega = h/2 (A1 + A2) + sqrt(3)/12 h^2 [A2, A1] */
        rs_matmul(S, S, S, e->A2, e->A1, e->X);
        rs_matmul(S, S, S, e->A1, e->A2, e->Tmp);
        const double cc = MAGNUS_C * hs * hs;
        for (size_t i = 0; i < SS; i++) e->X[i] = 0.5 * hs * (e->A1[i] + e->A2[i]) + cc * (e->X[i] - e->Tmp[i]);
        rs_expm(S, e->X, k == 0 ? e->Prod : e->E, e->ework);
        e->stats.exponentials++;
        if (k > 0) {
            rs_matmul(S, S, S, e->E, e->Prod, e->Tmp);
            memcpy(e->Prod, e->Tmp, sizeof(double) * SS);
        }
    }
    e->drive_torque = keep_torque;
}

/* Table entry j (start speed j g) of the step h with drive input p. */
static const double* table_entry(rs_engine* e, double h, double g, double p, long j) {
    coords* c = cur(e);
    for (int k = 0; k < RS_NODE_SLOTS; k++) {
        slot* s = &e->nodes[k];
        if (s->valid && s->gen == c->gen && s->h == h && s->p == p && s->j == j) {
            s->used = ++e->clock;
            return s->T;
        }
    }
    slot* s = pick(e->nodes, RS_NODE_SLOTS, &e->clock);
    magnus_product(e, c, (double)j * g, h, p);
    store(e, c, e->Prod, s->T);
    e->stats.transitions_built++;
    s->valid = 1, s->gen = c->gen, s->h = h, s->p = p, s->j = j, s->used = ++e->clock;
    return s->T;
}

static void lagrange(int points, double u, double* l) {
    /* nodes 0 .. points-1, evaluation at u */
    for (int j = 0; j < points; j++) {
        double v = 1.0;
        for (int i = 0; i < points; i++)
            if (i != j) v *= (u - i) / (double)(j - i);
        l[j] = v;
    }
}

/* y = T(W0) w by the tabulated transitions (see the file's header). */
static void tabulated(rs_engine* e, double W0, double h, double p) {
    const rs_model* m = e->m;
    int R = e->R, S = e->S;
    double dp = RS_DRIVE_STEP * (m->drive == 1 ? m->polar_inertia : 1.0);
    if (!e->table_valid || e->table_h != h || fabs(p - e->table_p) > dp) {
        e->table_valid = 1, e->table_h = h, e->table_p = p;
    }
    double pr = e->table_p;
    const int NI = e->points;
    double g = e->phase / h;
    double u = W0 / g;
    long j0 = (NI % 2) ? (long)floor(u + 0.5) - NI / 2 : (long)floor(u) - (NI / 2 - 1);
    double l[NI_MAX], l4[NI_MAX];
    lagrange(NI, u - (double)j0, l);
    const double* T[NI_MAX];
    for (int k = 0; k < NI; k++) T[k] = table_entry(e, h, g, pr, j0 + k);
    /* y = sum_k T_k (l_k w): one pass per entry, no per-entry vectors */
    for (int r = 0; r < R; r++) e->y[r] = 0.0;
    for (int k = 0; k < NI; k++) {
        for (int c = 0; c < S; c++) e->wl[c] = l[k] * e->w[c];
        rs_matvec_cols_add(R, S, T[k], e->wl, e->y);
    }
    int need_nodes = p != e->table_p || (e->stats.tabulated_steps % 64) == 0;
    if (need_nodes)
        for (int k = 0; k < NI; k++) rs_matvec_cols(R, S, T[k], e->w, e->ynode + (size_t)k * R);
    /* error estimate, every 64th step: the interpolant on the NI - 1 points nearest W0 */
    if ((e->stats.tabulated_steps % 64) == 0) {
        double uu = u - (double)j0;
        int off = (uu < 0.5 * (NI - 1)) ? 0 : 1;
        lagrange(NI - 1, uu - off, l4);
        double num = 0.0, den = 0.0;
        for (int r = 0; r < R; r++) {
            double s = 0.0;
            for (int k = 0; k < NI - 1; k++) s += l4[k] * e->ynode[(size_t)(k + off) * R + r];
            num = fmax(num, fabs(s - e->y[r]));
            den = fmax(den, fabs(e->y[r]));
        }
        if (den > 0 && num / den > e->stats.max_interpolation_estimate) e->stats.max_interpolation_estimate = num / den;
    }
    if (p != pr) {
        /* first order in the drive input: (p - pr)/dp (T(pr + dp) - T(pr)), quadratic in W0 */
        double alpha = (p - pr) / dp, l3[3];
        long jc = (long)floor(u + 0.5) - 1;
        lagrange(3, u - (double)jc, l3);
        for (int k = 0; k < 3; k++) {
            const double* T = table_entry(e, h, g, pr + dp, jc + k);
            rs_matvec_cols(R, S, T, e->w, e->ydiff + (size_t)k * R);
        }
        for (int r = 0; r < R; r++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++) s += l3[k] * (e->ydiff[(size_t)k * R + r] - e->ynode[(size_t)(jc + k - j0) * R + r]);
            e->y[r] += alpha * s;
        }
    }
}

int rs_engine_step(rs_engine* e, double h, double speed, double acceleration, double drive_torque, const double* forces,
                   char* msg, size_t msglen) {
    const rs_model* m = e->m;
    int n = e->n, mr = e->mr;
    char text[256];
    if (!(h > 0.0) || !isfinite(h)) {
        snprintf(text, sizeof text, "the step size must be a positive finite number of seconds, got %g", h);
        say(msg, msglen, text);
        return 1;
    }
    for (int k = 0; k < 2 * e->nf; k++) e->forces[k] = forces[k];
    if (m->drive == 1) e->drive_torque = drive_torque;
    /* rotating-load coefficients: gravity, then (F_Y, F_Z) per force node */
    const double gy = e->s.gravity_y, gz = e->s.gravity_z;
    e->gc[0] = gy, e->gc[1] = gz, e->gs[0] = gz, e->gs[1] = -gy;
    for (int f = 0; f < e->nf; f++) {
        double fy = forces[2 * f], fz = forces[2 * f + 1];
        e->gc[2 + 2 * f] = fy, e->gc[3 + 2 * f] = fz;
        e->gs[2 + 2 * f] = fz, e->gs[3 + 2 * f] = -fy;
    }
    double c0, s0;
    trig(e, e->angle, &c0, &s0);
    memcpy(e->w, e->x, sizeof(double) * 2 * n);
    e->w[2 * n] = 1.0;
    for (int k = 0; k < mr; k++) {
        e->w[2 * n + 1 + k] = e->gc[k] * c0 + e->gs[k] * s0;
        e->w[2 * n + 1 + mr + k] = e->gc[k] * s0 - e->gs[k] * c0;
    }
    double angle = e->angle, W = e->speed, dW;
    if (m->drive == 0) {
        if (acceleration == 0.0 && speed == e->speed) {
            rs_matvec_cols(e->R, e->S, exact_transition(e, speed, h), e->w, e->y);
            e->stats.exact_steps++;
        } else {
            tabulated(e, speed, h, acceleration);
            e->stats.tabulated_steps++;
        }
        angle += speed * h + 0.5 * acceleration * h * h;
        W = speed + acceleration * h;
        dW = acceleration;
    } else {
        tabulated(e, e->speed, h, drive_torque);
        e->stats.tabulated_steps++;
        double maxsub = e->reduced ? m->max_substep_reduced : m->max_substep_full;
        int count = (int)ceil(h / maxsub - 1e-9);
        if (count < 1) count = 1;
        double hs = h / count;
        for (int k = 0; k < count; k++) {
            rk4_spin(e, &angle, &W, GAUSS1 * hs);
            rk4_spin(e, &angle, &W, (GAUSS2 - GAUSS1) * hs);
            rk4_spin(e, &angle, &W, (1.0 - GAUSS2) * hs);
        }
        dW = spin_torque(e, W) / m->polar_inertia;
    }
    for (int r = 0; r < e->R; r++)
        if (!isfinite(e->y[r])) {
            snprintf(text, sizeof text,
                     "the state is no longer finite after the step at t = %.9g s (speed %.6g rad/s): the motion is unstable",
                     e->t, e->speed);
            say(msg, msglen, text);
            return 1;
        }
    memcpy(e->x, e->y, sizeof(double) * e->R);
    e->angle = angle, e->speed = W, e->accel = dW;
    e->t += h;
    /* reduced basis: checked where simulate() checks it (RotorStepper._check_refresh) */
    if (e->reduced) {
        int check = 1;
        if (m->refresh_interval > 0) {
            long k = (long)floor(e->t / m->refresh_interval + 1e-9);
            if (k <= e->checked) check = 0;
            else e->checked = k;
        }
        coords* c = cur(e);
        double scale = fmax(fabs(c->speed), m->refresh_floor);
        if (check && fabs(e->speed - c->speed) > m->refresh * scale) {
            /* q = P xi in the old basis, projected on the new one (RotorStepper._maybe_refresh) */
            int nd = e->nd;
            double* hold = e->bd + e->bd_size - 4 * (size_t)nd; /* past what build_coords uses */
            rs_matvec(nd, n, c->P, e->x, hold);
            rs_matvec(nd, n, c->P, e->x + n, hold + nd);
            if (use_coords(e, e->speed, msg, msglen)) return 1;
            double* keep = hold + 2 * nd;
            memcpy(keep, hold, sizeof(double) * 2 * nd);
            if (project_state(e, cur(e), keep, e->x) || project_state(e, cur(e), keep + nd, e->x + n)) {
                say(msg, msglen, "the projected mass matrix is singular");
                return 1;
            }
        }
    }
    return 0;
}

void rs_engine_outputs(rs_engine* e, double* y, double* z, double* fy, double* fz, double* spin) {
    /* rotorsim.stepper._OutputMap: the recorder's formulas on the needed rows */
    const rs_model* m = e->m;
    coords* c = cur(e);
    int n = e->n, ns = e->ns, nb = e->nb, nrows = e->nrows;
    double ct, st;
    trig(e, e->angle, &ct, &st);
    const double W = e->speed, ub = e->s.unbalance;
    rs_matvec_cols(nrows, n, c->PqT, e->x, e->qrow);
    if (e->reduced) {
        const double gy = e->s.gravity_y, gz = e->s.gravity_z;
        e->coef[0] = ub * W * W, e->coef[1] = ub * e->accel;
        e->coef[2] = gy * ct + gz * st, e->coef[3] = gz * ct - gy * st;
        for (int f = 0; f < e->nf; f++) {
            double fY = e->forces[2 * f], fZ = e->forces[2 * f + 1];
            e->coef[4 + 2 * f] = ct * fY + st * fZ;
            e->coef[5 + 2 * f] = -st * fY + ct * fZ;
        }
        rs_matvec_cols_add(nrows, e->nl, c->resT, e->coef, e->qrow);
    }
    /* bearing rows of the velocities: the last 2 nb rows of PqT, column by column */
    for (int j = 0; j < 2 * nb; j++) e->vrow[j] = 0.0;
    for (int k = 0; k < n; k++) {
        const double xv = e->x[n + k];
        if (xv == 0.0) continue;
        const double* col = c->PqT + (size_t)k * nrows + 2 * ns;
        for (int j = 0; j < 2 * nb; j++) e->vrow[j] += col[j] * xv;
    }
    for (int k = 0; k < ns; k++) {
        double Y = e->qrow[k], Z = e->qrow[ns + k];
        y[k] = ct * Y - st * Z;
        z[k] = st * Y + ct * Z;
    }
    for (int j = 0; j < nb; j++) {
        const double *K = m->bearing_K + 4 * j, *C = m->bearing_C + 4 * j;
        double Y = e->qrow[2 * ns + 2 * j], Z = e->qrow[2 * ns + 2 * j + 1];
        double dY = e->vrow[2 * j] - W * Z, dZ = e->vrow[2 * j + 1] + W * Y;
        double ys = ct * Y - st * Z, zs = st * Y + ct * Z;
        double vys = ct * dY - st * dZ, vzs = st * dY + ct * dZ;
        fy[j] = -(K[0] * ys + K[1] * zs + C[0] * vys + C[1] * vzs);
        fz[j] = -(K[2] * ys + K[3] * zs + C[2] * vys + C[3] * vzs);
    }
    spin[0] = e->speed, spin[1] = e->angle, spin[2] = e->accel;
}

void rs_engine_set_forces(rs_engine* e, const double* forces) {
    for (int k = 0; k < 2 * e->nf; k++) e->forces[k] = forces[k];
}

double rs_engine_time(const rs_engine* e) { return e->t; }
double rs_engine_speed(const rs_engine* e) { return e->speed; }
int rs_engine_coordinates(const rs_engine* e) { return e->n; }
void rs_engine_stats(const rs_engine* e, rs_stats* s) { *s = e->stats; }

/* snapshot: t, speed, angle, accel, drive_torque, basis speed, checked, table_valid, table_h,
 * table_p, n, forces (2 nf), x (2 n) */
#define SNAP_HEAD 11
size_t rs_engine_snapshot_size(const rs_engine* e) { return SNAP_HEAD + 2 * (size_t)e->nf + 2 * (size_t)e->n; }

void rs_engine_save(const rs_engine* e, double* s) {
    s[0] = e->t, s[1] = e->speed, s[2] = e->angle, s[3] = e->accel, s[4] = e->drive_torque;
    s[5] = e->cbuf[e->cur].speed, s[6] = (double)e->checked, s[7] = e->table_valid, s[8] = e->table_h;
    s[9] = e->table_p, s[10] = e->n;
    memcpy(s + SNAP_HEAD, e->forces, sizeof(double) * 2 * e->nf);
    memcpy(s + SNAP_HEAD + 2 * e->nf, e->x, sizeof(double) * 2 * e->n);
}

int rs_engine_restore(rs_engine* e, const double* s, char* msg, size_t msglen) {
    if ((int)s[10] != e->n) {
        say(msg, msglen, "the state was saved by an instance with another number of modes");
        return 1;
    }
    for (size_t k = 0; k < rs_engine_snapshot_size(e); k++)
        if (!isfinite(s[k])) {
            say(msg, msglen, "the state holds non-finite values: it is damaged");
            return 1;
        }
    if (use_coords(e, s[5], msg, msglen)) return 1;
    e->t = s[0], e->speed = s[1], e->angle = s[2], e->accel = s[3], e->drive_torque = s[4];
    e->checked = (long)s[6], e->table_valid = (int)s[7], e->table_h = s[8], e->table_p = s[9];
    memcpy(e->forces, s + SNAP_HEAD, sizeof(double) * 2 * e->nf);
    memcpy(e->x, s + SNAP_HEAD + 2 * e->nf, sizeof(double) * 2 * e->n);
    return 0;
}

/* Dense linear algebra for the standalone rotor FMU (see rs_linalg.h).  Part of rotorsim (MIT licence).
 *
 * The loops accumulate every output element in a fixed order (no reassociation), so a
 * compiler that vectorises them across elements gives the same sums as one that does not.
 */
#include "rs_linalg.h"

#include <math.h>
#include <string.h>

/* The step kernel is the hot loop: with GCC on x86-64 Linux a copy for AVX2/FMA is added and
 * chosen at load time (the default copy runs on any x86-64). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && !defined(RS_NO_CLONES)
#define RS_HOT __attribute__((target_clones("default", "arch=haswell")))
#else
#define RS_HOT
#endif

RS_HOT void rs_matmul(int n, int m, int p, const double* A, const double* B, double* restrict C) {
    /* four rows of C at a time share each row of B; every c[i][j] still sums k = 0, 1, ... in order */
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        double *restrict c0 = C + (size_t)i * p, *restrict c1 = c0 + p, *restrict c2 = c1 + p, *restrict c3 = c2 + p;
        const double *a0 = A + (size_t)i * m, *a1 = a0 + m, *a2 = a1 + m, *a3 = a2 + m;
        for (int j = 0; j < p; j++) c0[j] = c1[j] = c2[j] = c3[j] = 0.0;
        for (int k = 0; k < m; k++) {
            const double x0 = a0[k], x1 = a1[k], x2 = a2[k], x3 = a3[k];
            if (x0 == 0.0 && x1 == 0.0 && x2 == 0.0 && x3 == 0.0) continue;
            const double* restrict b = B + (size_t)k * p;
            for (int j = 0; j < p; j++) {
                const double bj = b[j];
                c0[j] += x0 * bj;
                c1[j] += x1 * bj;
                c2[j] += x2 * bj;
                c3[j] += x3 * bj;
            }
        }
    }
    for (; i < n; i++) {
        double* restrict c = C + (size_t)i * p;
        for (int j = 0; j < p; j++) c[j] = 0.0;
        const double* a = A + (size_t)i * m;
        for (int k = 0; k < m; k++) {
            const double aik = a[k];
            if (aik == 0.0) continue;
            const double* restrict b = B + (size_t)k * p;
            for (int j = 0; j < p; j++) c[j] += aik * b[j];
        }
    }
}

RS_HOT void rs_matvec_cols_add(int rows, int cols, const double* restrict T, const double* w, double* restrict y) {
    /* y += sum_c T[:, c] w[c], four columns per pass over y, the terms added in column order */
    int idx[4], k = 0;
    for (int c = 0; c < cols; c++) {
        if (w[c] == 0.0) continue;
        idx[k++] = c;
        if (k == 4) {
            const double *t0 = T + (size_t)idx[0] * rows, *t1 = T + (size_t)idx[1] * rows;
            const double *t2 = T + (size_t)idx[2] * rows, *t3 = T + (size_t)idx[3] * rows;
            const double w0 = w[idx[0]], w1 = w[idx[1]], w2 = w[idx[2]], w3 = w[idx[3]];
            for (int i = 0; i < rows; i++) y[i] = (((y[i] + t0[i] * w0) + t1[i] * w1) + t2[i] * w2) + t3[i] * w3;
            k = 0;
        }
    }
    for (int q = 0; q < k; q++) {
        const double* t = T + (size_t)idx[q] * rows;
        const double wq = w[idx[q]];
        for (int i = 0; i < rows; i++) y[i] += t[i] * wq;
    }
}

void rs_matvec_cols(int rows, int cols, const double* T, const double* w, double* y) {
    for (int i = 0; i < rows; i++) y[i] = 0.0;
    rs_matvec_cols_add(rows, cols, T, w, y);
}

void rs_matvec(int rows, int cols, const double* A, const double* x, double* y) {
    for (int i = 0; i < rows; i++) {
        const double* a = A + (size_t)i * cols;
        double s = 0.0;
        for (int j = 0; j < cols; j++) s += a[j] * x[j];
        y[i] = s;
    }
}

double rs_norm1(int n, const double* A) {
    double best = 0.0;
    for (int j = 0; j < n; j++) {
        double s = 0.0;
        for (int i = 0; i < n; i++) s += fabs(A[(size_t)i * n + j]);
        if (s > best || s != s) best = s;
    }
    return best;
}

/* 1/k! for k = 0 .. 16 */
static const double TAYLOR[17] = {
    1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0, 1.0 / 5040.0, 1.0 / 40320.0, 1.0 / 362880.0,
    1.0 / 3628800.0, 1.0 / 39916800.0, 1.0 / 479001600.0, 1.0 / 6227020800.0, 1.0 / 87178291200.0,
    1.0 / 1307674368000.0, 1.0 / 20922789888000.0};

void rs_expm(int n, const double* X, double* E, double* work) {
    /* After scaling to ||X/2^s||_1 <= 1 the truncation of the degree-16 Taylor series is below
     * 1/17! = 2.8e-15; Paterson-Stockmeyer in Y^4 needs 6 products, then s squarings. */
    const size_t nn = (size_t)n * n;
    double *Y = work, *Y2 = work + nn, *Y3 = work + 2 * nn, *Y4 = work + 3 * nn, *T = work + 4 * nn;
    double norm = rs_norm1(n, X);
    int s = 0;
    if (!(norm == norm) || norm > 1e300) { /* non-finite input: propagate NaN for the caller to detect */
        for (size_t k = 0; k < nn; k++) E[k] = NAN;
        return;
    }
    if (norm > 1.0) s = (int)ceil(log2(norm));
    const double scale = ldexp(1.0, -s);
    for (size_t k = 0; k < nn; k++) Y[k] = X[k] * scale;
    rs_matmul(n, n, n, Y, Y, Y2);
    rs_matmul(n, n, n, Y2, Y, Y3);
    rs_matmul(n, n, n, Y2, Y2, Y4);
    /* E = B3 + c16 Y^4, with B_k = c_4k I + c_4k+1 Y + c_4k+2 Y^2 + c_4k+3 Y^3 */
    for (size_t k = 0; k < nn; k++) E[k] = TAYLOR[13] * Y[k] + TAYLOR[14] * Y2[k] + TAYLOR[15] * Y3[k] + TAYLOR[16] * Y4[k];
    for (int i = 0; i < n; i++) E[(size_t)i * n + i] += TAYLOR[12];
    for (int blk = 2; blk >= 0; blk--) {
        rs_matmul(n, n, n, E, Y4, T);
        const double c0 = TAYLOR[4 * blk], c1 = TAYLOR[4 * blk + 1], c2 = TAYLOR[4 * blk + 2], c3 = TAYLOR[4 * blk + 3];
        for (size_t k = 0; k < nn; k++) E[k] = T[k] + c1 * Y[k] + c2 * Y2[k] + c3 * Y3[k];
        for (int i = 0; i < n; i++) E[(size_t)i * n + i] += c0;
    }
    for (int k = 0; k < s; k++) {
        rs_matmul(n, n, n, E, E, T);
        memcpy(E, T, nn * sizeof(double));
    }
}

int rs_lu(int n, double* A, int* piv) {
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = fabs(A[(size_t)k * n + k]);
        for (int i = k + 1; i < n; i++) {
            double v = fabs(A[(size_t)i * n + k]);
            if (v > best) best = v, p = i;
        }
        piv[k] = p;
        if (best == 0.0 || best != best) return k + 1;
        if (p != k)
            for (int j = 0; j < n; j++) {
                double t = A[(size_t)k * n + j];
                A[(size_t)k * n + j] = A[(size_t)p * n + j];
                A[(size_t)p * n + j] = t;
            }
        const double inv = 1.0 / A[(size_t)k * n + k];
        for (int i = k + 1; i < n; i++) {
            double* ai = A + (size_t)i * n;
            const double f = ai[k] * inv;
            ai[k] = f;
            if (f == 0.0) continue;
            const double* ak = A + (size_t)k * n;
            for (int j = k + 1; j < n; j++) ai[j] -= f * ak[j];
        }
    }
    return 0;
}

void rs_lu_solve(int n, const double* LU, const int* piv, int nrhs, double* B) {
    for (int k = 0; k < n; k++) {
        int p = piv[k];
        if (p != k)
            for (int j = 0; j < nrhs; j++) {
                double t = B[(size_t)k * nrhs + j];
                B[(size_t)k * nrhs + j] = B[(size_t)p * nrhs + j];
                B[(size_t)p * nrhs + j] = t;
            }
    }
    for (int i = 1; i < n; i++) /* L y = P b (unit lower) */
        for (int k = 0; k < i; k++) {
            const double f = LU[(size_t)i * n + k];
            if (f == 0.0) continue;
            for (int j = 0; j < nrhs; j++) B[(size_t)i * nrhs + j] -= f * B[(size_t)k * nrhs + j];
        }
    for (int i = n - 1; i >= 0; i--) { /* U x = y */
        for (int k = i + 1; k < n; k++) {
            const double f = LU[(size_t)i * n + k];
            if (f == 0.0) continue;
            for (int j = 0; j < nrhs; j++) B[(size_t)i * nrhs + j] -= f * B[(size_t)k * nrhs + j];
        }
        const double inv = 1.0 / LU[(size_t)i * n + i];
        for (int j = 0; j < nrhs; j++) B[(size_t)i * nrhs + j] *= inv;
    }
}

int rs_cholesky(int n, double* A) {
    for (int j = 0; j < n; j++) {
        double d = A[(size_t)j * n + j];
        for (int k = 0; k < j; k++) d -= A[(size_t)j * n + k] * A[(size_t)j * n + k];
        if (!(d > 0.0)) return j + 1;
        d = sqrt(d);
        A[(size_t)j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double s = A[(size_t)i * n + j];
            for (int k = 0; k < j; k++) s -= A[(size_t)i * n + k] * A[(size_t)j * n + k];
            A[(size_t)i * n + j] = s / d;
        }
    }
    return 0;
}

void rs_symmetric_eigen(int n, double* A, double* w, double* V) {
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) V[(size_t)i * n + j] = i == j ? 1.0 : 0.0;
    double total = 0.0;
    for (size_t k = 0; k < (size_t)n * n; k++) total += A[k] * A[k];
    for (int sweep = 0; sweep < 100; sweep++) {
        double off = 0.0;
        for (int p = 0; p < n; p++)
            for (int q = p + 1; q < n; q++) off += A[(size_t)p * n + q] * A[(size_t)p * n + q];
        if (off <= 1e-32 * total || off == 0.0) break;
        for (int p = 0; p < n; p++)
            for (int q = p + 1; q < n; q++) {
                const double apq = A[(size_t)p * n + q];
                if (apq == 0.0) continue;
                const double app = A[(size_t)p * n + p], aqq = A[(size_t)q * n + q];
                /* the rotation that zeroes a_pq: t = tan(phi), the smaller root of t^2 + 2 theta t - 1 = 0 */
                const double theta = (aqq - app) / (2.0 * apq);
                const double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                const double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < n; k++) { /* columns p, q */
                    const double akp = A[(size_t)k * n + p], akq = A[(size_t)k * n + q];
                    A[(size_t)k * n + p] = c * akp - s * akq;
                    A[(size_t)k * n + q] = s * akp + c * akq;
                }
                for (int k = 0; k < n; k++) { /* rows p, q */
                    const double apk = A[(size_t)p * n + k], aqk = A[(size_t)q * n + k];
                    A[(size_t)p * n + k] = c * apk - s * aqk;
                    A[(size_t)q * n + k] = s * apk + c * aqk;
                }
                A[(size_t)p * n + q] = A[(size_t)q * n + p] = 0.0;
                for (int k = 0; k < n; k++) {
                    const double vkp = V[(size_t)k * n + p], vkq = V[(size_t)k * n + q];
                    V[(size_t)k * n + p] = c * vkp - s * vkq;
                    V[(size_t)k * n + q] = s * vkp + c * vkq;
                }
            }
    }
    for (int i = 0; i < n; i++) w[i] = A[(size_t)i * n + i];
    for (int i = 0; i < n; i++) { /* selection sort, ascending, columns of V follow */
        int m = i;
        for (int j = i + 1; j < n; j++)
            if (w[j] < w[m]) m = j;
        if (m != i) {
            double t = w[i];
            w[i] = w[m], w[m] = t;
            for (int k = 0; k < n; k++) {
                t = V[(size_t)k * n + i];
                V[(size_t)k * n + i] = V[(size_t)k * n + m];
                V[(size_t)k * n + m] = t;
            }
        }
    }
}

/* The matvec floor of benchmarks/standalone_fmu.py: x <- Phi x with the standalone FMU's own step
 * kernel (rs_matvec_cols, compiled from the same source with the same flags), for a state of the
 * size of the FMU's: the cost below which no step of that state size can go.
 *
 * usage: standalone_floor R S ITERATIONS REPEATS  -> "ns_RxR ns_RxS" (medians per matvec)
 * R = 2n (the state), S = R + 1 + 2 m_r (the constant-speed step's augmented columns).
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "rs_linalg.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void* a, const void* b) {
    double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

static double run(int R, int S, long iterations) {
    double *T = malloc(sizeof(double) * R * S), *w = malloc(sizeof(double) * S), *y = malloc(sizeof(double) * R);
    for (int k = 0; k < R * S; k++) T[k] = (k % 7 - 3) * (0.9 / S);
    for (int k = 0; k < S; k++) w[k] = 1.0 / (k + 1);
    double t0 = now();
    for (long i = 0; i < iterations; i++) {
        rs_matvec_cols(R, S, T, w, y);
        for (int k = 0; k < R; k++) w[k] = y[k]; /* x <- Phi x: each product waits for the last */
    }
    double t = (now() - t0) / iterations;
    if (w[0] == 12345.678) printf("!");
    free(T), free(w), free(y);
    return t;
}

int main(int argc, char** argv) {
    if (argc != 5) return fprintf(stderr, "usage: %s R S ITERATIONS REPEATS\n", argv[0]), 2;
    int R = atoi(argv[1]), S = atoi(argv[2]), reps = atoi(argv[3 + 1]);
    long it = atol(argv[3]);
    double a[64], b[64];
    if (reps > 64) reps = 64;
    for (int r = 0; r < reps; r++) a[r] = run(R, R, it), b[r] = run(R, S, it);
    qsort(a, reps, sizeof(double), cmp);
    qsort(b, reps, sizeof(double), cmp);
    printf("%.3f %.3f\n", 1e9 * a[reps / 2], 1e9 * b[reps / 2]);
    return 0;
}

/* The machine's measured rates (floor.c) for the floor of a step. */
#ifndef AS_BENCH_FLOOR_H
#define AS_BENCH_FLOOR_H

typedef struct as_floor_rates {
    int width;           /* doubles per vector at the level measured: 8, 4 or 2 */
    double gflops;       /* FMA peak, GFLOP/s (an FMA is 2 flops) */
    double gsqrt, gdiv;  /* square roots, divisions per ns (G/s), throughput */
    double gadd, gmul;   /* adds alone, multiplies alone, per ns (G/s), throughput */
    double gmix;         /* adds and multiplies side by side, per ns (G/s) */
    double sink;
} as_floor_rates;

/* Measures the rates again, keeping in *r the best seen (start from {0}). */
void as_floor_measure(as_floor_rates *r);
/* Best time of one sweep of the compulsory traffic of a network of nv
 * vertices and ns springs (bytes into *bytes), seconds. */
double as_floor_stream_seconds(int nv, int ns, double *bytes);

#endif

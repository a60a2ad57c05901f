/* The steps on which a threshold watch of the curvature need not look:
 * where no spring can have crossed, proved from how far the vertices
 * moved since the watch last compared. The run then computes no curvature;
 * the next step's forces are still made where the comparison's fused pass
 * would have made them, with the same bits (as_quantity_forces), so the
 * run is bitwise the one that looks at every step, force count included;
 * only the work differs.
 *
 * The bound. Spring i's chi = (theta_a + theta_b) / (2 L) (curvature.c;
 * pole.c's ring turn, theta / L, is the same with theta_a = theta_b),
 * each theta the angle between i's unit tangent and a neighbour's along
 * its loop (or its chord 2 sin(theta / 2), which moves less). Let no
 * vertex be farther than delta from where chi was computed, and Lm the
 * shortest of i and its two neighbours there, with delta <= Lm / 4. Each
 * of the three springs' vectors then moved by at most 2 delta, so its
 * tangent turned by at most asin(2 delta / L) <= (2 pi / 3) delta / Lm
 * =: alpha (asin x <= x pi / 3 for x <= 1/2), theta_a + theta_b moved by
 * at most 4 alpha, and L by at most 2 delta. So chi stays on its side of
 * a threshold c > 0 while 2 L |chi - c| > 4 alpha + 4 c delta, that is
 *     delta < L Lm |chi - c| / (4 pi / 3 + 2 c Lm).
 * (For c <= 0 nothing crosses at all, chi >= 0; the formula with c = 0
 * stands.) Each delta is also kept small enough that no turn can grow
 * past 120 degrees (each of i's turns is at most 2 L chi, and grows by at
 * most 2 alpha): near 180 degrees the exact angle's arcsine magnifies
 * the chord's rounding without bound, and a spring with a turn that
 * large gets no bound at all. The bound is half the smallest delta over
 * the springs, each |chi - c| first reduced by a generous bound on chi's
 * rounding error, twice (at the comparison and at the step that would
 * cross). */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A bound costs about a step of the network to make (its lengths, the
 * per-spring bound, the copy) and saves about half a step for each step
 * it skips; one expected to skip fewer steps than this is not made. */
#define MIN_SKIPS 8

struct as_crossing_bound {
    double *ref;       /* the positions of the last comparison (as_positions_copy) */
    size_t cap;        /* doubles ref holds */
    int layout;        /* the copy's layout */
    double move2;      /* how far (squared) a vertex may move from ref; 0: no bound, compare */
    int exact, pole;   /* the curvature's definition it was proved for */
    long checks;       /* steps checked against this ref */
    double step2;      /* the squared move of one step, from the first check (< 0: not known) */
    double per_margin; /* the last bound over the smallest |chi - c| (an estimate for the next) */
    long lazy;         /* comparisons that made no bound because it would not have lasted MIN_SKIPS steps */
    int backoff;       /* bounds in a row that skipped fewer than MIN_SKIPS steps, up to 6 */
    long wait;         /* comparisons to make before the next bound (2^backoff after such a one) */
    int *nb;           /* each spring's two neighbours along its loop */
    double *len;       /* each spring's length at the comparison */
    size_t ns;         /* the springs nb and len were made for */
};

/* The bound's arrays are counted as the shell's are and refused over the
 * memory cap (the watch then compares every step): as_counted_calloc. */
static void *take(size_t n, size_t size)
{
    char why[160];
    return as_counted_calloc(n, size, "watch bound", why, sizeof why);
}

void as_watch_bound_free(as_crossing_bound *b)
{
    if (!b) return;
    as_counted_free(b->ref, b->cap, sizeof *b->ref);
    as_counted_free(b->nb, 2 * b->ns, sizeof *b->nb);
    as_counted_free(b->len, b->ns, sizeof *b->len);
    as_counted_free(b, 1, sizeof *b);
}

/* Does the bound cover this step? Then the watch skips its comparison. */
int as_watch_bound_holds(as_shell *s, as_watch *w)
{
    as_crossing_bound *b = w->bound;
    if (!b || !(b->move2 > 0)) return 0;
    if (!s->watch_bound || b->exact != s->dyn.exact_angle || b->pole != s->dyn.pole || s->symmetry)
        return b->move2 = 0, 0;
    int ok;
    if (b->checks++ == 0) { /* the first step after the copy: how far one step moves */
        double d2 = as_positions_moved2(s, b->ref, b->layout);
        if (isfinite(d2)) b->step2 = d2;
        ok = d2 <= b->move2; /* (NaN: not) */
    } else {
        ok = as_positions_within(s, b->ref, b->layout, b->move2);
    }
    if (ok) return 1;
    b->move2 = 0;
    /* a bound that skipped too little to pay for itself (a chattering
     * model, a shape still moving fast): wait longer before the next */
    if (b->checks - 1 < MIN_SKIPS) {
        if (b->backoff < 6) b->backoff++;
        b->wait = 1L << b->backoff;
    } else {
        b->backoff = 0;
    }
    return 0;
}

/* The smallest |q - c|, NaN if any q is NaN (as_bits_of: vectorised). */
AS_CLONES static double min_margin(const double *restrict q, int n, double c)
{
    int64_t m = as_bits_of(INFINITY);
    int nan = 0;
    for (int i = 0; i < n; i++) {
        double d = fabs(q[i] - c);
        int64_t b = as_bits_of(d);
        nan |= d != d;
        m = b < m ? b : m;
    }
    return nan ? NAN : as_double_of(m);
}

/* Each spring's neighbours along its loop (the loops are closed). */
static int *neighbours(const as_shell *s, as_crossing_bound *b)
{
    int *nb = take(2 * (size_t)s->ns, sizeof *nb);
    if (!nb) return NULL;
    for (int i = 0; i < s->ns; i++) nb[2 * i] = nb[2 * i + 1] = i;
    for (int L = 0; L < s->nloops; L++) {
        int o = s->loop_off[L], n = s->loop_off[L + 1] - o;
        for (int j = 0; j < n; j++) {
            int sp = s->loop_s[o + j];
            nb[2 * sp] = s->loop_s[o + (j + n - 1) % n], nb[2 * sp + 1] = s->loop_s[o + (j + 1) % n];
        }
    }
    return nb;
}

/* The bound for the curvature q and threshold c of n springs of lengths
 * len and neighbours nb (the header's formula): 0 if there is none. */
static double bound_delta(const double *q, const double *len, const int *nb, int n, double c)
{
    double cp = c > 0 ? c : 0, best = INFINITY;
    int bad = 0;
    for (int i = 0; i < n; i++) {
        double L = len[i], Lp = len[nb[2 * i]], Ln = len[nb[2 * i + 1]];
        double Lm = L < Lp ? L : Lp;
        Lm = Lm < Ln ? Lm : Ln;
        /* chi's rounding: a few ulps of the turns (absolute, about 1e-16)
         * over L, and of chi itself; 2e-14 is generous while no turn is
         * above 120 degrees, where the exact angle, 2 asin(chord / 2),
         * magnifies the chord's ulps by at most 1 / cos(60 deg) = 2 (at a
         * hairpin, near 180 degrees, without bound) */
        double m = fabs(q[i] - c), meff = m * (1 - 1e-12) - 2e-14 * (1 / Lm + fabs(c));
        double d = L * Lm * meff / (4 * M_PI / 3 + 2 * cp * Lm);
        d = d < 0.25 * Lm ? d : 0.25 * Lm;
        /* so every turn stays below 120 degrees: each of i's two is at most
         * their sum 2 L chi now, and grows by at most 2 alpha */
        double turn_room = (2 * M_PI / 3) * (1 - 1e-12) - 2 * L * q[i];
        double dt = turn_room * Lm * 3 / (4 * M_PI);
        d = d < dt ? d : dt;
        bad |= !(d > 0); /* (a NaN too) */
        best = d < best ? d : best;
    }
    return bad ? 0 : 0.5 * best;
}

/* After the watch compared quantity q at the current positions: the bound
 * for the next steps. Costs a pass over q; the lengths, the bound and the
 * copy only when the bound would outlast MIN_SKIPS steps, by the last one's
 * measure (every 16th time it is made anyway, so the measure stays
 * current), and not for 2, 4, .. 64 comparisons after bounds that did
 * not. */
void as_watch_bound_set(as_shell *s, as_watch *w, const double *q)
{
    as_crossing_bound *b = w->bound;
    if (b) b->move2 = 0;
    if (w->quantity != AS_Q_CURVATURE || s->symmetry || !s->watch_bound) return;
    if (!b) {
        if (!(b = w->bound = take(1, sizeof *b))) return; /* no memory: compare every step */
        b->ns = (size_t)s->ns;
        b->step2 = -1;
    }
    if (b->wait > 0) {
        b->wait--;
        return;
    }
    double m = min_margin(q, s->ns, w->threshold);
    if (!(m > 0)) return;
    if (b->per_margin > 0 && b->step2 >= 0) {
        double d = b->per_margin * m;
        if (d * d < (double)MIN_SKIPS * MIN_SKIPS * b->step2 && b->lazy++ % 16) return;
    }
    if (!b->nb && !(b->nb = neighbours(s, b))) return;
    if (!b->len && !(b->len = take((size_t)s->ns, sizeof *b->len))) return;
    as_positions_spring_len2(s, b->len);
    for (int i = 0; i < s->ns; i++) b->len[i] = sqrt(b->len[i]);
    double d = bound_delta(q, b->len, b->nb, s->ns, w->threshold);
    if (!(d > 0)) return;
    b->per_margin = d / m;
    size_t np = as_positions_doubles(s);
    if (np > b->cap) {
        /* its old positions are not kept: the copy below replaces them */
        as_counted_free(b->ref, b->cap, sizeof *b->ref);
        b->ref = NULL, b->cap = 0;
        if (!(b->ref = take(np, sizeof *b->ref))) return;
        b->cap = np;
    }
    b->layout = as_positions_copy(s, b->ref);
    b->exact = s->dyn.exact_angle, b->pole = s->dyn.pole;
    b->checks = 0;
    b->move2 = d * d;
}

double as_watch_bound_radius(const as_watch *w) { return w->bound && w->bound->move2 > 0 ? sqrt(w->bound->move2) : 0; }

void as_watch_bound_drop(as_watch *w)
{
    if (w->bound) w->bound->move2 = 0;
}

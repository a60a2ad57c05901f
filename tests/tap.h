/* A tiny TAP helper shared by the C tests: ok(cond, fmt, ...) prints
 * "ok N - ..." or "not ok N - ...", tap_done() prints the plan and gives
 * the exit status; test_globe() builds a network or exits. Header-only:
 * each test is one program. */
#ifndef AS_TESTS_TAP_H
#define AS_TESTS_TAP_H

#include "activeshell.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

static int ntests, nfail;

static void ok(int cond, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void ok(int cond, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    printf("%s %d - ", cond ? "ok" : "not ok", ++ntests);
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    if (!cond) nfail++;
}

/* Skipped: TAP's "ok N - what # SKIP why", counted apart by tests/run.sh. */
__attribute__((unused)) static void tap_skip(const char *what, const char *why)
{
    printf("ok %d - %s # SKIP %s\n", ++ntests, what, why);
}

/* The most threads a test can ask of this build: n, or 1 without OpenMP
 * (make OPENMP=), where s.threads > 1 is refused; said once, as a skip. */
__attribute__((unused)) static int tap_threads(int n)
{
    static int said;
    if (as_max_threads() > 0) return n;
    if (!said++) tap_skip("the cases on more than one thread", "this build has no OpenMP (make OPENMP=)");
    return 1;
}

static int tap_done(void)
{
    printf("1..%d\n", ntests);
    return nfail ? 1 : 0;
}

static as_shell *test_globe(int ntheta, int nphi)
{
    as_globe_def d = as_default_globe();
    d.ntheta = ntheta;
    d.nphi = nphi;
    as_shell *s;
    char err[256];
    if (as_globe(&s, &d, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    return s;
}

#endif

/* Declarations shared by the core's source files; not part of the API. */
#ifndef AS_INTERNAL_H
#define AS_INTERNAL_H

#include "activeshell.h"
#include <signal.h>

/* Set by a signal handler; the run loop stops at the next step boundary. */
extern volatile sig_atomic_t as_interrupted;

/* Total force (springs + pressure) at positions x into f; counts one force
 * evaluation. */
void as_eval_forces(as_shell *s, const double *x, double *f);

double as_now(void); /* monotonic wall clock, seconds */

#endif

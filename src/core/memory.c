/* The memory of all shells, counted, and its cap (as_set_memory_cap, the
 * program's --max-memory): the network's arrays (network.c counts them as
 * it makes them) and the workspaces made later (as_counted_calloc). */
#include "activeshell.h"
#include "internal.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static size_t memory_in_use, memory_cap;

size_t as_memory_in_use(void) { return memory_in_use; }
void as_set_memory_cap(size_t bytes) { memory_cap = bytes; }
size_t as_memory_cap(void) { return memory_cap; }
void as_memory_account(long long delta) { memory_in_use = (size_t)((long long)memory_in_use + delta); }
int as_memory_over_cap(size_t more) { return memory_cap && memory_in_use + more > memory_cap; }

void *as_counted_calloc(size_t n, size_t size, const char *what, char *err, size_t errlen)
{
    if (n == 0) n = 1;
    if (size && n > SIZE_MAX / size) {
        snprintf(err, errlen, "%s: out of memory (%zu items of %zu bytes)", what, n, size);
        return NULL;
    }
    if (as_memory_over_cap(n * size)) {
        snprintf(err, errlen, "%s: the memory cap of %.1f MB is reached (it takes %.2f MB more)", what,
                 memory_cap / 1048576.0, (double)(n * size) / 1048576.0);
        return NULL;
    }
    void *p = calloc(n, size);
    if (!p) snprintf(err, errlen, "%s: out of memory (%.2f MB)", what, (double)(n * size) / 1048576.0);
    else as_memory_account((long long)(n * size));
    return p;
}

void as_counted_free(void *p, size_t n, size_t size)
{
    if (!p) return;
    free(p);
    as_memory_account(-(long long)((n ? n : 1) * size));
}

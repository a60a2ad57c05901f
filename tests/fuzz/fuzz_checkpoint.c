/* libFuzzer target for the checkpoint reader (`make fuzz`). Each input is
 * read twice: as it is (magic, version, lengths, checksum), and with its
 * checksum made right, so that mutations reach the payload parser. The
 * properties, beyond "no crash, no leak, no undefined behaviour":
 *   - a refused input always comes with a message;
 *   - an accepted one saves back to exactly the same bytes (one of an
 *     older format, which saves in the current one: that save loads and
 *     saves back to itself);
 *   - a loaded shell runs two steps and frees cleanly. */
#include "activeshell.h"
#include "internal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void check(int cond, const char *what)
{
    if (!cond) {
        fprintf(stderr, "fuzz_checkpoint: property violated: %s\n", what);
        abort();
    }
}

static void load_one(const uint8_t *data, size_t size)
{
    as_shell *s;
    void *extra;
    size_t xl;
    char err[256] = "";
    if (as_load_mem(&s, data, size, &extra, &xl, err, sizeof err) != AS_OK) {
        check(err[0] != 0 && s == NULL, "a refusal has a message and no shell");
        return;
    }
    void *again;
    size_t len;
    check(as_save_mem(s, extra, xl, &again, &len, err, sizeof err) == AS_OK, "an accepted state saves");
    uint32_t version = (uint32_t)data[8] | (uint32_t)data[9] << 8 | (uint32_t)data[10] << 16 | (uint32_t)data[11] << 24;
    if (version == AS_CHECKPOINT_VERSION) {
        check(len == size && !memcmp(again, data, size), "load then save gives the same bytes");
    } else { /* (a format-7 file without hooks is a format-8 one but for its version) */
        as_shell *t;
        void *x2, *third;
        size_t l2, len3;
        check(as_load_mem(&t, again, len, &x2, &l2, err, sizeof err) == AS_OK, "an older format's save loads");
        check(as_save_mem(t, x2, l2, &third, &len3, err, sizeof err) == AS_OK, "and saves");
        check(len3 == len && !memcmp(third, again, len), "an older format's save saves back to the same bytes");
        free(third);
        free(x2);
        as_free(t);
    }
    free(again);
    free(extra);
    /* drop any waiting watch states (no watches installed: refused) */
    check(as_restore_watches(s, err, sizeof err) <= 0, "nothing to restore onto");
    as_run_def d = {INFINITY, 2, 0};
    as_run(s, &d, NULL);
    as_free(s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    load_one(data, size);
    if (size < 32) return 0;
    uint8_t *b = malloc(size);
    memcpy(b, data, size);
    uint64_t h = as_checkpoint_sum(b, size - 32); /* (by the version: from 9 on, the header's fields too) */
    for (int i = 0; i < 8; i++) b[24 + i] = (uint8_t)(h >> (8 * i));
    load_one(b, size);
    free(b);
    return 0;
}

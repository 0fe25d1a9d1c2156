/* fuzz_model.c: the YAML model loader (server/load/load.c) and the model compiler on any bytes.
 *
 * The input is a model file. Its size modulo 4 picks the variant asked for (the file's default,
 * ideal, bushing, compliant), so that a mutation explores every variant of the paper car's file
 * without a separate target. A model that loads is compiled; a compiled model gets its data and
 * one right-hand side at the initial state. A failed load or compile must leave an error that
 * names the file (and a position, when it has one) and a message.
 */
#include <stdint.h>
#include <string.h>

#include "fuzz_util.h"
#include "rb_load.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const variants[4] = {NULL, "ideal", "bushing", "compliant"};
    const char *path = fuzz_file(data, size);
    rb_error e;
    rb_spec *s = rb_spec_load_variant(path, variants[size % 4], &e);
    if (!s) {
        fuzz_check_error(&e, path);
        return 0;
    }
    memset(&e, 0, sizeof e);
    rb_model *m = rb_model_compile(s, &e);
    rb_spec_free(s);
    if (!m) {
        FUZZ_CHECK(e.msg[0] != 0);
        return 0;
    }
    rb_data *d = rb_data_make(m);
    if (d) {
        rb_rhs(m, d, 0.0, d->y, d->ydot);
        rb_data_free(d);
    }
    rb_model_free(m);
    return 0;
}

/* rb_load.h: model files (YAML) -> rb_spec / rb_model. The format is in config/models/README.md.
 *
 * Every problem (syntax, unknown key, bad number, unknown name, ...) returns NULL and fills err:
 * err->file = path, err->line/err->col = 1-based position of the offending node (0 when the
 * problem has no position, e.g. a missing file), err->msg = what is wrong, with the value found.
 * Nothing is left allocated on an error path.
 */
#ifndef RB_LOAD_H
#define RB_LOAD_H

#include "rb.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Parse and check a model file. The caller frees the spec with rb_spec_free. err may be NULL. */
rb_spec *rb_spec_load(const char *path, rb_error *err);

/* rb_spec_load, then rb_model_compile (the spec is freed). A compile error leaves err as the
 * compiler filled it. The caller frees the model with rb_model_free. */
rb_model *rb_model_load(const char *path, rb_error *err);

/* The same for one variant of a model that declares `variants:` (NULL or "": the file's
 * default). Elements with a `variants: [...]` list exist only in those variants; a joint's
 * `models: {variant: ideal|bushing}` overrides its model in those variants. */
rb_spec *rb_spec_load_variant(const char *path, const char *variant, rb_error *err);
rb_model *rb_model_load_variant(const char *path, const char *variant, rb_error *err);

#ifdef __cplusplus
}
#endif
#endif

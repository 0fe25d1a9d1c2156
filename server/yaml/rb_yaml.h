/* rb_yaml.h: the one way YAML files are read (model files, scenarios, the server configuration,
 * sweeps): libyaml's document API behind the checks a file needs before it is parsed.
 *
 * Why a nesting limit: libyaml's scanner looks through its whole stack of possible simple keys
 * for every token it fetches, one entry per open flow collection ([ or {), so a file nested d
 * levels deep costs about d times its size: 200 kB of [[[...]]] took 17.7 s to load, 400 kB 77 s.
 * The depth is counted on libyaml's events in a first pass that stops at the first collection
 * nested deeper than RB_YAML_MAX_DEPTH; the document is built in a second pass only then. Every
 * file rtbush reads nests at most 6 levels.
 */
#ifndef RB_YAML_H
#define RB_YAML_H

#include <yaml.h>

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RB_YAML_MAX_DEPTH 64
#define RB_YAML_MAX_BYTES (64L * 1024 * 1024)

/* Reads path (a regular file only: no FIFO or device, rb_file.h; at most RB_YAML_MAX_BYTES),
 * refuses a NUL byte (a binary or UTF-16 file without a byte-order mark; with one libyaml reads
 * UTF-16 itself) and collections nested deeper than RB_YAML_MAX_DEPTH, then loads the file's one
 * YAML document into doc (yaml_document_delete it). `what` names the file in the messages ("the
 * model file", "the scenario"). 0, or -1 with err filled: file:line:col and what is wrong. An
 * empty file gives 0 and a document without a root node. */
int rb_yaml_load(const char *path, const char *what, yaml_document_t *doc, rb_error *err);

#ifdef __cplusplus
}
#endif
#endif

/* opt.c: the table-driven option parser on getopt_long (rb_opt.h). */
#include "rb_opt.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "rb_version.h"

#define MAX_OPTS 96  /* a table longer than this is a programming error (checked) */
#define KEY_BASE 256 /* getopt_long's val for an option without a short letter: KEY_BASE + index   \
                      */
#define KEY_HELP    (KEY_BASE + MAX_OPTS)
#define KEY_VERSION (KEY_BASE + MAX_OPTS + 1)

const char *rb_version(void)
{
    return RB_VERSION;
}
const char *rb_git_commit(void)
{
    return RB_GIT_COMMIT;
}

static FILE *err_of(const rb_opt_prog *p)
{
    return p->err ? p->err : stderr;
}
static FILE *out_of(const rb_opt_prog *p)
{
    return p->out ? p->out : stdout;
}

int rb_opt_usage_error(const rb_opt_prog *p, const char *fmt, ...)
{
    FILE *e = err_of(p);
    fprintf(e, "%s: ", p->name);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(e, fmt, ap);
    va_end(ap);
    fprintf(e, "\ntry '%s --help'\n", p->name);
    return RB_OPT_USAGE;
}

/* text from column col on, broken at spaces into lines of at most HELP_WIDTH columns (a word
 * longer than the room left stays whole), each further line indented to col */
#define HELP_WIDTH 100
static void print_wrapped(FILE *o, const char *text, int col)
{
    int room = HELP_WIDTH - col, used = 0;
    while (*text) {
        while (*text == ' ')
            text++;
        size_t w = strcspn(text, " ");
        if (!w) break;
        if (used && used + 1 + (int)w > room) {
            fprintf(o, "\n%*s", col, "");
            used = 0;
        }
        fprintf(o, "%s%.*s", used ? " " : "", (int)w, text);
        used += (used ? 1 : 0) + (int)w;
        text += w;
    }
    fputc('\n', o);
}

static void print_help(const rb_opt_prog *p, const rb_opt *opts)
{
    FILE *o = out_of(p);
    fprintf(o, "usage: %s %s\n", p->name, p->usage ? p->usage : "[options]");
    if (p->about) fprintf(o, "%s%s", p->about, p->about[strlen(p->about) - 1] == '\n' ? "" : "\n");
    fprintf(o, "\noptions:\n");
    for (const rb_opt *q = opts; q->name; q++) {
        char left[96];
        int n = snprintf(left, sizeof left, "  %s%c%s--%s%s%s", q->key ? "-" : "",
                         q->key ? q->key : ' ', q->key ? ", " : "  ", q->name, q->arg ? " " : "",
                         q->arg ? q->arg : "");
        if (q->key == 0) /* no stray blank where the letter would be */
            n = snprintf(left, sizeof left, "      --%s%s%s", q->name, q->arg ? " " : "",
                         q->arg ? q->arg : "");
        if (n < 28)
            fprintf(o, "%-28s ", left);
        else
            fprintf(o, "%s\n%-28s ", left, "");
        print_wrapped(o, q->help ? q->help : "", 29);
    }
    fprintf(o, "%-28s %s\n", "  -h, --help", "print this help and exit");
    fprintf(o, "%-28s %s\n", "      --version", "print the version and git commit and exit");
    if (p->footer)
        fprintf(o, "\n%s%s", p->footer, p->footer[strlen(p->footer) - 1] == '\n' ? "" : "\n");
}

static int bounded(const rb_opt *q)
{
    return !(q->min == 0 && q->max == 0);
}

/* "expects a number in [a, b]" style description of the accepted values */
static void expected(const rb_opt *q, char *buf, size_t n)
{
    const char *what = q->kind == RB_OPT_DOUBLE ? "a number" : "an integer";
    if (!bounded(q))
        snprintf(buf, n, "%s", what);
    else if (q->flags & RB_OPT_ABOVE_MIN)
        snprintf(buf, n, "%s above %g and at most %g", what, q->min, q->max);
    else
        snprintf(buf, n, "%s from %g to %g", what, q->min, q->max);
    if (q->flags & RB_OPT_AUTO) {
        size_t l = strlen(buf);
        snprintf(buf + l, n - l, ", or 'auto'");
    }
}

static int in_range(const rb_opt *q, double v)
{
    if (!bounded(q)) return 1;
    if (q->flags & RB_OPT_ABOVE_MIN) return v > q->min && v <= q->max;
    return v >= q->min && v <= q->max;
}

/* one option's value into its destination; 0, or a usage error */
static int store(const rb_opt_prog *p, const rb_opt *q, const char *v)
{
    char want[128];
    switch (q->kind) {
    case RB_OPT_FLAG:
        *(int *)q->dest = 1;
        return 0;
    case RB_OPT_STRING:
        if (!*v) return rb_opt_usage_error(p, "--%s needs a non-empty value", q->name);
        *(const char **)q->dest = v;
        return 0;
    case RB_OPT_INT:
    case RB_OPT_INT64: {
        if ((q->flags & RB_OPT_AUTO) && !strcmp(v, "auto")) {
            if (q->kind == RB_OPT_INT)
                *(int *)q->dest = 0;
            else
                *(long long *)q->dest = 0;
            return 0;
        }
        char *end;
        errno = 0;
        long long x = strtoll(v, &end, 10);
        double lim = q->kind == RB_OPT_INT ? 2147483647.0 : 9.2e18;
        if (errno || end == v || *end || !in_range(q, (double)x) || fabs((double)x) > lim) {
            expected(q, want, sizeof want);
            return rb_opt_usage_error(p, "--%s expects %s (got '%s')", q->name, want, v);
        }
        if (q->kind == RB_OPT_INT)
            *(int *)q->dest = (int)x;
        else
            *(long long *)q->dest = x;
        return 0;
    }
    case RB_OPT_DOUBLE: {
        char *end;
        double x = strtod(v, &end); /* overflow gives HUGE_VAL (refused), underflow ~0 */
        if (end == v || *end || !isfinite(x) || !in_range(q, x)) {
            expected(q, want, sizeof want);
            return rb_opt_usage_error(p, "--%s expects %s (got '%s')", q->name, want, v);
        }
        *(double *)q->dest = x;
        return 0;
    }
    case RB_OPT_CHOICE: {
        for (int i = 0; q->choices[i]; i++)
            if (!strcmp(v, q->choices[i])) {
                *(int *)q->dest = i;
                return 0;
            }
        char list[256] = "";
        for (int i = 0; q->choices[i]; i++) {
            size_t l = strlen(list);
            snprintf(list + l, sizeof list - l, "%s'%s'", i ? ", " : "", q->choices[i]);
        }
        return rb_opt_usage_error(p, "--%s expects one of %s (got '%s')", q->name, list, v);
    }
    case RB_OPT_FN: {
        char e[256] = "";
        if (q->fn(v, q->dest, e, sizeof e) == 0) return 0;
        if (v) return rb_opt_usage_error(p, "--%s '%s': %s", q->name, v, e[0] ? e : "bad value");
        return rb_opt_usage_error(p, "--%s: %s", q->name, e[0] ? e : "bad use");
    }
    }
    return rb_opt_usage_error(p, "--%s: unknown option kind (a bug)", q->name);
}

int rb_opt_parse(const rb_opt_prog *p, const rb_opt *opts, int argc, char **argv)
{
    struct option lo[MAX_OPTS + 3];
    char shorts[3 * MAX_OPTS + 4];
    int n = 0, s = 0;
    shorts[s++] = ':'; /* a missing value is ':', an unknown option '?' */
    for (; opts[n].name; n++) {
        if (n >= MAX_OPTS) {
            fprintf(err_of(p), "%s: more than %d options in the table (a bug)\n", p->name,
                    MAX_OPTS);
            return RB_OPT_USAGE;
        }
        const rb_opt *q = &opts[n];
        int has = q->kind == RB_OPT_FLAG                                   ? no_argument
                  : (q->kind == RB_OPT_FN && (q->flags & RB_OPT_OPTIONAL)) ? optional_argument
                                                                           : required_argument;
        lo[n] = (struct option){q->name, has, NULL, q->key ? q->key : KEY_BASE + n};
        if (q->key) {
            shorts[s++] = (char)q->key;
            if (has == required_argument) shorts[s++] = ':';
            if (has == optional_argument) shorts[s++] = ':', shorts[s++] = ':';
        }
    }
    shorts[s++] = 'h';
    shorts[s] = 0;
    lo[n] = (struct option){"help", no_argument, NULL, KEY_HELP};
    lo[n + 1] = (struct option){"version", no_argument, NULL, KEY_VERSION};
    lo[n + 2] = (struct option){0, 0, 0, 0};

    opterr = 0;
    optind = 0; /* full re-initialisation (glibc): rb_opt_parse may be called again */
    for (;;) {
        int li = -1;
        int c = getopt_long(argc, argv, shorts, lo, &li);
        if (c == -1) break;
        /* getopt_long takes any unambiguous prefix of a long name: refused, so that a prefix
         * never silently means another option (--speed taken as --speed-kmh) */
        if (li >= 0 && c != '?' && c != ':') {
            /* the option's word: the one before its value when the value was a word of its own */
            const char *w = optarg && optind >= 2 && optarg == argv[optind - 1] ? argv[optind - 2]
                                                                                : argv[optind - 1];
            if (!strncmp(w, "--", 2)) {
                size_t len = strcspn(w + 2, "=");
                if (len != strlen(lo[li].name))
                    return rb_opt_usage_error(p, "unknown option '%.*s' (did you mean --%s?)",
                                              (int)len + 2, w, lo[li].name);
            }
        }
        if (c == 'h' || c == KEY_HELP) {
            print_help(p, opts);
            return RB_OPT_DONE;
        }
        if (c == KEY_VERSION) {
            fprintf(out_of(p), "%s %s (git %s)\n", p->name, RB_VERSION, RB_GIT_COMMIT);
            return RB_OPT_DONE;
        }
        /* the word getopt_long just read: a long option when it starts with "--" */
        const char *word = optind > 0 && optind - 1 < argc ? argv[optind - 1] : "";
        int is_long = !strncmp(word, "--", 2);
        if (c == ':') {
            if (is_long) return rb_opt_usage_error(p, "%s needs a value", word);
            return rb_opt_usage_error(p, "-%c needs a value", optopt);
        }
        if (c == '?') {
            if (is_long && optopt) /* a known option that takes no value given one: --flag=x */
                for (int i = 0; i < n; i++)
                    if (lo[i].val == optopt)
                        return rb_opt_usage_error(p, "'%s': --%s takes no value", word,
                                                  opts[i].name);
            if (is_long) return rb_opt_usage_error(p, "unknown or ambiguous option '%s'", word);
            return rb_opt_usage_error(p, "unknown option '-%c'", optopt);
        }
        const rb_opt *q = NULL;
        if (c >= KEY_BASE && c < KEY_BASE + n)
            q = &opts[c - KEY_BASE];
        else
            for (int i = 0; i < n && !q; i++)
                if (opts[i].key == c) q = &opts[i];
        if (!q) return rb_opt_usage_error(p, "unknown option '%s'", word);
        if (store(p, q, optarg) != 0) return RB_OPT_USAGE;
    }
    int npos = argc - optind;
    if (npos < p->min_pos) {
        if (p->min_pos == 1)
            return rb_opt_usage_error(p, "missing argument (usage: %s %s)", p->name,
                                      p->usage ? p->usage : "");
        return rb_opt_usage_error(p, "expects %d arguments, got %d (usage: %s %s)", p->min_pos,
                                  npos, p->name, p->usage ? p->usage : "");
    }
    if (p->max_pos >= 0 && npos > p->max_pos)
        return rb_opt_usage_error(p, "unexpected argument '%s'", argv[optind + p->max_pos]);
    return optind;
}

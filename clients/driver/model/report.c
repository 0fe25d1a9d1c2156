/* report.c: the entry-speed bisection and the JSON report of a closed-loop driver run, shared by
 * rtbush-driver (runs over LCM) and rtbush-closedloop (runs in process). */
#include "driver.h"

#include <jansson.h>
#include <stdio.h>
#include <string.h>

#include "rb_file.h"

double drv_bisect_speed(drv_run_fn run, void *ctx, double lo, double hi, double tol, int *n_runs,
                        drv_result *best, char *err, size_t errn)
{
    drv_result r;
    *n_runs = 0;
    int rc0 = run(ctx, lo, &r, err, errn);
    ++*n_runs;
    if (rc0 < 0 || !r.passed) return -1;
    *best = r;
    double good = lo, bad = hi;
    int rc = run(ctx, hi, &r, err, errn);
    ++*n_runs;
    if (rc == 0 && r.passed) {
        *best = r;
        return hi;
    }
    while (bad - good > tol) {
        double mid = 0.5 * (good + bad);
        rc = run(ctx, mid, &r, err, errn);
        ++*n_runs;
        if (rc == 0 && r.passed)
            good = mid, *best = r;
        else
            bad = mid;
    }
    return good;
}

int drv_report_write(const char *prog, const char *out, const char *track, const char *variant,
                     int over_lcm, const drv_max_report *mx, const drv_result *r)
{
    json_t *root = json_object(), *res = drv_result_json(r), *fm = NULL;
    int bad = !root || !res;
    if (!bad) {
        bad |= json_object_set_new(root, "track", json_string(track));
        bad |= json_object_set_new(root, "variant", json_string(variant ? variant : ""));
        if (over_lcm) bad |= json_object_set_new(root, "over_lcm", json_true());
        if (mx) {
            fm = json_object();
            bad |= !fm;
            if (fm) {
                bad |= json_object_set_new(fm, "max_speed_kmh", drv_json_round(mx->vmax, 3));
                bad |= json_object_set_new(fm, "min_kmh", json_real(mx->lo));
                bad |= json_object_set_new(fm, "max_kmh", json_real(mx->hi));
                bad |= json_object_set_new(fm, "tol_kmh", json_real(mx->tol));
                bad |= json_object_set_new(fm, "runs", json_integer(mx->runs));
                bad |= json_object_set_new(root, "find_max_speed", fm);
            }
        }
        bad |= json_object_set_new(root, "result", res);
        res = NULL;
    }
    if (bad) { /* json_string refuses a name that is no UTF-8, or memory ran out */
        fprintf(stderr,
                "%s: %s: cannot make the JSON report (a name that is not UTF-8, or out of "
                "memory)\n",
                prog, out);
        json_decref(root);
        json_decref(res);
        return -1;
    }
    FILE *f = strcmp(out, "-") ? rb_file_open_write(prog, out) : stdout;
    if (!f) {
        json_decref(root);
        return -1;
    }
    int wr = json_dumpf(root, f, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(15));
    json_decref(root);
    if (wr == 0) fputc('\n', f);
    if (f == stdout) return rb_file_check_stdout(prog) || wr ? -1 : 0;
    /* a failed json_dumpf leaves the stream's error flag set: the close names the file */
    int rc = rb_file_close_write(f, prog, out);
    return rc || wr ? -1 : 0;
}

void drv_print_result(const char *track, double speed_kmh, const drv_result *r)
{
    char margin[64] = "not measured (no ROAD_STATE)";
    if (r->margin_known) snprintf(margin, sizeof margin, "%.3f m min", r->min_margin);
    if (r->road)
        printf("%s: %.1f km/h (mean %.2f km/h) over %.1f m: lane offset %.3f m max, tire margin "
               "%s, %s\n",
               track, speed_kmh, r->mean_speed * 3.6, r->s_travelled, r->max_offset, margin,
               r->passed ? "PASS" : "FAIL");
    else
        printf("%s: %.1f km/h (entry %.2f km/h): %d cones, %d edge violations, %s\n", track,
               speed_kmh, r->entry_speed * 3.6, r->cones_hit, r->edge_violations,
               r->passed ? "PASS" : "FAIL");
}

/* rtbush-drive: driver in the loop for rtbush-server. SDL2 joystick or keyboard input shaped by
 * controls.yaml, DRIVER_INPUT published at a fixed rate from its own thread, and a live SDL
 * window (top view with the path, speed, steering, lateral acceleration, bushing loads against
 * their peaks, a red mark on overruns or faults), and force feedback on a haptic wheel from the
 * front tires' aligning moments (ffb.h). */
#define _GNU_SOURCE
#include <SDL.h>
#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "controls.h"
#include "ffb.h"
#include "haptic.h"
#include "keyboard.h"
#include "rb_auth.h"
#include "rb_client.h"
#include "rb_opt.h"
#include "rb_msgcheck.h"
#include "rtbush_bushing_loads_t.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_timing_t.h"
#include "rtbush_vehicle_state_t.h"
#include "rtbush_steering_feedback_t.h"

#define WIN_W 960
/* the status light (top right): grey (these values) until VEHICLE_STATE arrives and when none
 * came for STATE_STALE_S seconds; green, yellow (degraded), red (fault, overrun) while it does.
 * check_bmp.py --light reads it. */
#define LIGHT_NONE_R  110
#define LIGHT_NONE_G  110
#define LIGHT_NONE_B  110
#define STATE_STALE_S 0.5
#define WIN_H         600
#define MAXB          64
#define TRAIL         8192

/* colours the test looks for */
#define BG_R  24
#define BG_G  26
#define BG_B  32
#define CAR_R 255
#define CAR_G 176
#define CAR_B 0

static const char DRIVE_ABOUT[] =
    "Drive an rtbush-server: joystick or game controller (axis mapping from --controls) or\n"
    "the keyboard (arrows: left/right steer, returning to centre when released; up\n"
    "throttle; down brake; c clutch pedal while held; e / d gear up / down, a automatic\n"
    "drive (GEAR_AUTO), the gear starting at DRIVE (1); Esc or q quits), DRIVER_INPUT\n"
    "published at --rate with an increasing seq, and a live window of the car from VEHICLE_STATE,\n"
    "BUSHING_LOADS, TIMING and SIM_STATUS. A joystick with a haptic device and a constant-\n"
    "force effect gets force feedback from the steering system's hand-wheel torque on\n"
    "STEERING_FEEDBACK (a car with a steering system: the wheel pushes back with the torque\n"
    "the driver must hold, full force at --ffb-torque-max), updated as it arrives; without it\n"
    "from the front tires' aligning moments (a positive moment, turning the wheels left,\n"
    "pushes the steering wheel left), updated at 100 Hz.";
static const char DRIVE_FOOTER[] =
    "--wall-time is wall-clock seconds: rtbush-drive follows a real-time server and has no\n"
    "simulated time of its own (--duration, simulated seconds in every rtbush tool, is\n"
    "refused here).\n"
    "Exit status: 0 done, 1 runtime error (SDL, LCM, screenshot), 2 bad options, controls\n"
    "file or key file.";

/* ---- shared state ------------------------------------------------------------------------ */

typedef struct {
    pthread_mutex_t mu;
    double steer, throttle, brake; /* joystick values, or the keyboard's last (read by draw) */
    int gear;                      /* driver_input_t's gear: e / d / a keys (DRIVE at start) */
    double clutch;                 /* 1 while c is held */
    /* keyboard: the UI thread sets the keys, the publisher integrates them at each message so
     * that the published angle moves at the documented rates over the time between messages,
     * whatever stalls the UI thread (drawing, a loaded machine) */
    kb_state kb;
    const controls_t *ctl;
    int use_kb;
    atomic_int stop;
    lcm_t *lcm;
    char channel[256];
    double rate;
    long long sent;
    rb_auth_signer *signer; /* --key: signed inputs; NULL: plain */
} pub_t;

typedef struct {
    int have_vs, have_bl, have_tm, have_st;
    double vs_wall; /* wall time (CLOCK_MONOTONIC) of the last VEHICLE_STATE */
    rtbush_vehicle_state_t vs;
    int have_sf;    /* a STEERING_FEEDBACK arrived (a car with a steering system) */
    double sf_wall; /* its wall time */
    rtbush_steering_feedback_t sf;
    int nb;
    char bname[MAXB][32];
    double bforce[MAXB], bpeak[MAXB];
    int64_t overruns_total, overruns_seen;
    double overrun_flash_t; /* wall time of the last new overrun */
    int health, state;
    int32_t rate_hz;
    double rtf;
    double trail[TRAIL][2];
    int trail_n, trail_head;
} view_t;

static atomic_int g_quit;
static void on_sig(int s)
{
    (void)s;
    g_quit = 1;
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int64_t utime_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (int64_t)t.tv_sec * 1000000 + t.tv_nsec / 1000;
}

static void *publisher(void *arg)
{
    pub_t *p = arg;
    rtbush_driver_input_t m = {0};
    m.gear = RTBUSH_DRIVER_INPUT_T_GEAR_DRIVE;
    int size = rtbush_driver_input_t_encoded_size(&m);
    unsigned char buf[256];
    if (size <= 0 || size > (int)sizeof buf) return NULL;
    long period_ns = (long)(1e9 / p->rate);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    int64_t seq = 0;
    double tprev = now_s();
    while (!p->stop) {
        double t = now_s();
        pthread_mutex_lock(&p->mu);
        kb_step(&p->kb, p->ctl, t - tprev); /* the keys as the UI thread last saw them */
        tprev = t;
        if (p->use_kb) p->steer = p->kb.steer, p->throttle = p->kb.throttle, p->brake = p->kb.brake;
        m.steering_wheel_angle = p->steer;
        m.throttle = p->throttle;
        m.brake = p->brake;
        m.gear = (int8_t)p->gear;
        m.clutch = p->clutch;
        pthread_mutex_unlock(&p->mu);
        m.utime = utime_now();
        m.seq = seq++;
        if (rb_auth_publish_driver_input(p->lcm, p->channel, &m, p->signer) == 0) p->sent++;
        next.tv_nsec += period_ns;
        while (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        struct timespec cur;
        clock_gettime(CLOCK_MONOTONIC, &cur);
        if (cur.tv_sec > next.tv_sec + 1) next = cur; /* fell far behind: no burst */
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {
        }
    }
    return NULL;
}

/* ---- LCM handlers ------------------------------------------------------------------------ */

static void on_sf(const lcm_recv_buf_t *rb, const char *ch, const rtbush_steering_feedback_t *msg,
                  void *u)
{
    view_t *v = u;
    v->sf = *msg;
    v->have_sf = 1;
    v->sf_wall = now_s();
}

static void on_vs(const lcm_recv_buf_t *rb, const char *ch, const rtbush_vehicle_state_t *msg,
                  void *u)
{
    view_t *v = u;
    v->vs = *msg;
    v->have_vs = 1;
    v->vs_wall = now_s();
    double x = msg->position[0], y = msg->position[1];
    if (v->trail_n) {
        int last = (v->trail_head + TRAIL - 1) % TRAIL;
        double dx = x - v->trail[last][0], dy = y - v->trail[last][1];
        if (dx * dx + dy * dy < 0.04) return;
    }
    v->trail[v->trail_head][0] = x;
    v->trail[v->trail_head][1] = y;
    v->trail_head = (v->trail_head + 1) % TRAIL;
    if (v->trail_n < TRAIL) v->trail_n++;
}

/* BUSHING_LOADS and SIM_STATUS carry strings: raw subscriptions and the checked decoders
 * (rb_msgcheck.h), not lcm-gen's typed ones, whose decoder mallocs a string's length unchecked (a
 * length of -1 from any sender on the bus crashed this program) */
static void on_bl(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    rtbush_bushing_loads_t m;
    if (rtbush_bushing_loads_t_decode_checked(rb->data, (int)rb->data_size, &m) < 0) return;
    const rtbush_bushing_loads_t *msg = &m;
    view_t *v = u;
    int n = msg->n < MAXB ? msg->n : MAXB;
    for (int i = 0; i < n; i++) {
        snprintf(v->bname[i], sizeof v->bname[i], "%s", msg->name[i] ? msg->name[i] : "");
        v->bforce[i] =
            sqrt(msg->force[i][0] * msg->force[i][0] + msg->force[i][1] * msg->force[i][1] +
                 msg->force[i][2] * msg->force[i][2]);
        v->bpeak[i] = msg->peak_force[i];
    }
    v->nb = n;
    v->have_bl = 1;
    rtbush_bushing_loads_t_decode_cleanup(&m);
}

static void on_tm(const lcm_recv_buf_t *rb, const char *ch, const rtbush_timing_t *msg, void *u)
{
    view_t *v = u;
    if (v->have_tm && msg->total_tick_overruns > v->overruns_total) v->overrun_flash_t = now_s();
    if (msg->window_tick_overruns > 0) v->overrun_flash_t = now_s();
    v->overruns_total = msg->total_tick_overruns;
    v->health = msg->health;
    v->rate_hz = msg->rate_hz;
    v->rtf = msg->real_time_factor;
    v->have_tm = 1;
}

static void on_st(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    rtbush_sim_status_t m;
    if (rtbush_sim_status_t_decode_checked(rb->data, (int)rb->data_size, &m) < 0) return;
    view_t *v = u;
    v->state = m.state;
    v->have_st = 1;
    rtbush_sim_status_t_decode_cleanup(&m);
}

/* ---- drawing ----------------------------------------------------------------------------- */

/* 3x5 font: five rows of three bits (4 = left column) */
static const char *glyph(char c)
{
    static const char *digits[] = {"75557", "26227", "71747", "71717", "55711",
                                   "74717", "74757", "71111", "75757", "75717"};
    static const char *letters[] = {"25755", "65656", "34443", "65556", "74647", "74644", "34553",
                                    "55755", "72227", "11152", "55655", "44447", "57755", "65555",
                                    "25552", "65644", "25563", "65655", "34216", "72222", "55557",
                                    "55552", "55775", "55255", "55222", "71247"};
    if (c >= '0' && c <= '9') return digits[c - '0'];
    if (c >= 'a' && c <= 'z') c = (char)(c - 'a' + 'A');
    if (c >= 'A' && c <= 'Z') return letters[c - 'A'];
    switch (c) {
    case '.':
        return "00002";
    case '-':
        return "00700";
    case '/':
        return "11244";
    case ':':
        return "02020";
    case '%':
        return "51245";
    case '+':
        return "02720";
    case '_':
        return "00007";
    case '(':
        return "12221";
    case ')':
        return "42224";
    case '=':
        return "07070";
    case '|':
        return "22222";
    default:
        return "00000";
    }
}

static void text(SDL_Renderer *r, int x, int y, int s, const char *str)
{
    for (; *str; str++, x += 4 * s) {
        const char *g = glyph(*str);
        for (int row = 0; row < 5; row++) {
            int bits = g[row] - '0';
            for (int col = 0; col < 3; col++)
                if (bits & (4 >> col)) {
                    SDL_Rect px = {x + col * s, y + row * s, s, s};
                    SDL_RenderFillRect(r, &px);
                }
        }
    }
}

static void textf(SDL_Renderer *r, int x, int y, int s, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
static void textf(SDL_Renderer *r, int x, int y, int s, const char *fmt, ...)
{
    char b[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(b, sizeof b, fmt, ap);
    va_end(ap);
    text(r, x, y, s, b);
}

/* world (x forward at start, y left) to screen, centred on the car, world x up the screen */
typedef struct {
    double cx, cy, ox, oy, scale;
} proj_t;
static void w2s(const proj_t *p, double wx, double wy, float *sx, float *sy)
{
    *sx = (float)(p->cx - (wy - p->oy) * p->scale);
    *sy = (float)(p->cy - (wx - p->ox) * p->scale);
}

static void draw(SDL_Renderer *r, const view_t *v, const pub_t *pub, int keyboard, double t)
{
    SDL_SetRenderDrawColor(r, BG_R, BG_G, BG_B, 255);
    SDL_RenderClear(r);
    const int vw = 600; /* top view on the left, panel on the right */
    proj_t p = {vw / 2.0, WIN_H / 2.0, 0, 0, 8.0};
    double yaw = 0;
    if (v->have_vs) {
        p.ox = v->vs.position[0];
        p.oy = v->vs.position[1];
        yaw = v->vs.rpy[2];
    }
    /* grid every 10 m */
    SDL_SetRenderDrawColor(r, 48, 52, 60, 255);
    double span = vw / p.scale;
    for (double gx = floor((p.ox - span) / 10) * 10; gx <= p.ox + span; gx += 10) {
        float x1, y1, x2, y2;
        w2s(&p, gx, p.oy - span, &x1, &y1);
        w2s(&p, gx, p.oy + span, &x2, &y2);
        SDL_RenderDrawLineF(r, x1, y1, x2, y2);
    }
    for (double gy = floor((p.oy - span) / 10) * 10; gy <= p.oy + span; gy += 10) {
        float x1, y1, x2, y2;
        w2s(&p, p.ox - span, gy, &x1, &y1);
        w2s(&p, p.ox + span, gy, &x2, &y2);
        SDL_RenderDrawLineF(r, x1, y1, x2, y2);
    }
    /* path trail */
    SDL_SetRenderDrawColor(r, 80, 200, 255, 255);
    for (int i = 1; i < v->trail_n; i++) {
        int a = (v->trail_head - v->trail_n + i - 1 + 2 * TRAIL) % TRAIL;
        int b = (a + 1) % TRAIL;
        float x1, y1, x2, y2;
        w2s(&p, v->trail[a][0], v->trail[a][1], &x1, &y1);
        w2s(&p, v->trail[b][0], v->trail[b][1], &x2, &y2);
        SDL_RenderDrawLineF(r, x1, y1, x2, y2);
    }
    /* the car: 4.5 m x 1.8 m, rotated by yaw */
    {
        double c = cos(yaw), s = sin(yaw), hl = 2.25, hw = 0.9;
        double lx[4] = {hl, hl, -hl, -hl}, ly[4] = {hw, -hw, -hw, hw};
        SDL_Vertex vx[4];
        for (int i = 0; i < 4; i++) {
            double wx = p.ox + c * lx[i] - s * ly[i], wy = p.oy + s * lx[i] + c * ly[i];
            w2s(&p, wx, wy, &vx[i].position.x, &vx[i].position.y);
            vx[i].color = (SDL_Color){CAR_R, CAR_G, CAR_B, 255};
            vx[i].tex_coord = (SDL_FPoint){0, 0};
        }
        int idx[6] = {0, 1, 2, 0, 2, 3};
        SDL_RenderGeometry(r, NULL, vx, 4, idx, 6);
        /* heading line, front wheels' direction */
        SDL_SetRenderDrawColor(r, 255, 255, 255, 255);
        double d = yaw + (v->have_vs ? v->vs.road_wheel_angle[0] : 0);
        float fx, fy, tx, ty;
        w2s(&p, p.ox + c * hl, p.oy + s * hl, &fx, &fy);
        w2s(&p, p.ox + c * hl + cos(d) * 2.0, p.oy + s * hl + sin(d) * 2.0, &tx, &ty);
        SDL_RenderDrawLineF(r, fx, fy, tx, ty);
    }
    /* panel */
    SDL_SetRenderDrawColor(r, 36, 40, 48, 255);
    SDL_Rect panel = {vw, 0, WIN_W - vw, WIN_H};
    SDL_RenderFillRect(r, &panel);
    int x0 = vw + 16, y = 16;
    SDL_SetRenderDrawColor(r, 230, 230, 230, 255);
    double steer, thr, brk;
    pthread_mutex_lock((pthread_mutex_t *)&pub->mu);
    steer = pub->steer;
    thr = pub->throttle;
    brk = pub->brake;
    pthread_mutex_unlock((pthread_mutex_t *)&pub->mu);
    textf(r, x0, y, 3, "RTBUSH-DRIVE  %s", keyboard ? "KEYBOARD" : "JOYSTICK");
    y += 24;
    if (v->have_vs) {
        textf(r, x0, y, 2, "SPEED %.1f KM/H", 3.6 * v->vs.speed);
        y += 16;
        textf(r, x0, y, 2, "STEER %.1f DEG (CMD %.1f)", v->vs.steering_wheel_angle * 57.29578,
              steer * 57.29578);
        y += 16;
        textf(r, x0, y, 2, "LAT ACC %.2f M/S2", v->vs.acceleration[1]);
        y += 16;
        textf(r, x0, y, 2, "YAW RATE %.3f RAD/S", v->vs.angular_velocity[2]);
        y += 16;
        textf(r, x0, y, 2, "X %.1f  Y %.2f M", v->vs.position[0], v->vs.position[1]);
    } else {
        textf(r, x0, y, 2, "NO VEHICLE_STATE YET");
    }
    y += 20;
    /* pedals and steering bars */
    SDL_SetRenderDrawColor(r, 70, 200, 90, 255);
    SDL_Rect bt = {x0 + 70, y, (int)(200 * thr), 10};
    SDL_RenderFillRect(r, &bt);
    SDL_SetRenderDrawColor(r, 230, 230, 230, 255);
    text(r, x0, y, 2, "THR");
    y += 14;
    SDL_SetRenderDrawColor(r, 220, 70, 70, 255);
    SDL_Rect bb = {x0 + 70, y, (int)(200 * brk), 10};
    SDL_RenderFillRect(r, &bb);
    SDL_SetRenderDrawColor(r, 230, 230, 230, 255);
    text(r, x0, y, 2, "BRK");
    y += 14;
    {
        int mid = x0 + 170, w = (int)(-100 * steer / 1.5);
        if (w > 100) w = 100;
        if (w < -100) w = -100;
        SDL_SetRenderDrawColor(r, 120, 160, 255, 255);
        SDL_Rect bs = {w < 0 ? mid + w : mid, y, w < 0 ? -w : w, 10};
        SDL_RenderFillRect(r, &bs);
        SDL_SetRenderDrawColor(r, 230, 230, 230, 255);
        SDL_RenderDrawLine(r, mid, y - 2, mid, y + 12);
        text(r, x0, y, 2, "STR");
    }
    y += 22;
    /* timing */
    SDL_SetRenderDrawColor(r, 230, 230, 230, 255);
    if (v->have_tm)
        textf(r, x0, y, 2, "TICK %d HZ  RTF %.3f  OVR %lld", v->rate_hz, v->rtf,
              (long long)v->overruns_total);
    else
        text(r, x0, y, 2, "NO TIMING YET");
    y += 16;
    static const char *states[] = {"INIT", "READY", "RUNNING", "PAUSED", "FAULT", "STOPPED"};
    textf(r, x0, y, 2, "STATE %s  HEALTH %s  SENT %lld",
          v->have_st && v->state >= 0 && v->state < 6 ? states[v->state] : "-",
          !v->have_tm      ? "-"
          : v->health == 0 ? "OK"
          : v->health == 1 ? "DEGRADED"
                           : "FAULT",
          pub->sent);
    int bad = (v->have_tm &&
               (v->health == RTBUSH_TIMING_T_HEALTH_FAULT || t - v->overrun_flash_t < 2.0)) ||
              (v->have_st && v->state == RTBUSH_SIM_STATUS_T_FAULT);
    int degraded = v->have_tm && v->health == RTBUSH_TIMING_T_HEALTH_DEGRADED;
    /* green only while vehicle state arrives: none yet, or none for STATE_STALE_S, is grey */
    int live = v->have_vs && t - v->vs_wall < STATE_STALE_S;
    SDL_Rect mark = {WIN_W - 40, 12, 28, 28};
    if (bad)
        SDL_SetRenderDrawColor(r, 230, 20, 20, 255);
    else if (!live)
        SDL_SetRenderDrawColor(r, LIGHT_NONE_R, LIGHT_NONE_G, LIGHT_NONE_B, 255);
    else if (degraded)
        SDL_SetRenderDrawColor(r, 230, 200, 20, 255);
    else
        SDL_SetRenderDrawColor(r, 40, 160, 60, 255);
    SDL_RenderFillRect(r, &mark);
    y += 24;
    /* bushing loads against their peaks (scaled by the largest peak) */
    double pmax = 1.0;
    for (int i = 0; i < v->nb; i++)
        if (v->bpeak[i] > pmax) pmax = v->bpeak[i];
    SDL_SetRenderDrawColor(r, 230, 230, 230, 255);
    textf(r, x0, y, 2, "BUSHING |F| / PEAK (FULL %.0f N)", pmax);
    y += 16;
    int rowh = v->nb ? (WIN_H - y - 8) / v->nb : 12;
    if (rowh > 14) rowh = 14;
    if (rowh < 6) rowh = 6;
    for (int i = 0; i < v->nb; i++, y += rowh) {
        int bw = 220;
        SDL_SetRenderDrawColor(r, 200, 200, 200, 255);
        if (rowh >= 12) text(r, x0, y, 2, v->bname[i]);
        SDL_SetRenderDrawColor(r, 60, 64, 72, 255);
        SDL_Rect back = {x0 + 100, y, bw, rowh - 3};
        SDL_RenderFillRect(r, &back);
        SDL_SetRenderDrawColor(r, 255, 120, 60, 255);
        SDL_Rect fr = {x0 + 100, y, (int)(bw * v->bforce[i] / pmax), rowh - 3};
        SDL_RenderFillRect(r, &fr);
        SDL_SetRenderDrawColor(r, 255, 255, 255, 255);
        int px = x0 + 100 + (int)(bw * v->bpeak[i] / pmax);
        SDL_RenderDrawLine(r, px, y, px, y + rowh - 4);
    }
}

static int save_bmp(SDL_Renderer *r, const char *file)
{
    int w, h;
    if (SDL_GetRendererOutputSize(r, &w, &h)) return -1;
    SDL_Surface *s = SDL_CreateRGBSurfaceWithFormat(0, w, h, 32, SDL_PIXELFORMAT_ARGB8888);
    if (!s) return -1;
    int rc = SDL_RenderReadPixels(r, NULL, SDL_PIXELFORMAT_ARGB8888, s->pixels, s->pitch);
    if (!rc) rc = SDL_SaveBMP(s, file);
    SDL_FreeSurface(s);
    return rc;
}

/* ---- main -------------------------------------------------------------------------------- */

static SDL_Joystick *open_joystick(const controls_t *c)
{
    for (int i = 0; i < SDL_NumJoysticks(); i++) {
        const char *name = SDL_JoystickNameForIndex(i);
        if (c->device[0] && (!name || !strstr(name, c->device))) continue;
        SDL_Joystick *j = SDL_JoystickOpen(i);
        if (j) return j;
    }
    return NULL;
}

static void ffb_report(int ok, const char *why, double gain, double max_nm)
{
    if (ok)
        fprintf(stderr,
                "rtbush-drive: force feedback: on (constant force, gain %g, full at %g N m)\n",
                gain, max_nm);
    else
        fprintf(stderr, "rtbush-drive: force feedback: off (%s)\n", why);
}

/* --keys: one scheduled press of an arrow key (KB_LEFT..KB_DOWN) or of a powertrain key */
enum { KEY_CLUTCH = KB_NKEYS, KEY_GEAR_UP, KEY_GEAR_DOWN, KEY_AUTO, KEY_COUNT };
static const char *const key_names[KEY_COUNT] = {"left", "right", "up", "down", "c", "e", "d", "a"};

typedef struct {
    int key;
    double t0, t1; /* press and release, wall seconds after the loop starts */
    int down_sent, up_sent;
} key_press_t;

/* "left@0.5-1.0,up@0-0.2" -> presses; 0, or -1 when malformed. */
static int parse_keys(const char *s, key_press_t *k, int *n)
{
    *n = 0;
    while (*s) {
        char name[16];
        int len = 0;
        while (s[len] && s[len] != '@' && len < 15)
            name[len] = s[len], len++;
        name[len] = 0;
        if (s[len] != '@' || *n >= 16) return -1;
        int key = kb_key_by_name(name);
        for (int q = KB_NKEYS; key < 0 && q < KEY_COUNT; q++)
            if (!strcmp(name, key_names[q])) key = q;
        char *end;
        double a = strtod(s + len + 1, &end);
        if (key < 0 || end == s + len + 1 || *end != '-') return -1;
        const char *b0 = end + 1;
        double b = strtod(b0, &end);
        if (end == b0 || (*end && *end != ',') || !(a >= 0 && b > a && b < 1e6)) return -1;
        k[*n] = (key_press_t){key, a, b, 0, 0};
        (*n)++;
        s = *end ? end + 1 : end;
    }
    return *n ? 0 : -1;
}

static int arrow_key(SDL_Scancode sc)
{
    switch (sc) {
    case SDL_SCANCODE_LEFT:
        return KB_LEFT;
    case SDL_SCANCODE_RIGHT:
        return KB_RIGHT;
    case SDL_SCANCODE_UP:
        return KB_UP;
    case SDL_SCANCODE_DOWN:
        return KB_DOWN;
    default:
        return -1;
    }
}

/* Push the key events of the presses due at time t (s after the start) into SDL's queue. */
static void push_scripted_keys(key_press_t *k, int n, double t)
{
    static const SDL_Scancode sc[KEY_COUNT] = {
        SDL_SCANCODE_LEFT, SDL_SCANCODE_RIGHT, SDL_SCANCODE_UP, SDL_SCANCODE_DOWN,
        SDL_SCANCODE_C,    SDL_SCANCODE_E,     SDL_SCANCODE_D,  SDL_SCANCODE_A};
    for (int i = 0; i < n; i++) {
        int down = !k[i].down_sent && t >= k[i].t0,
            up = k[i].down_sent && !k[i].up_sent && t >= k[i].t1;
        if (!down && !up) continue;
        SDL_Event e;
        memset(&e, 0, sizeof e);
        e.type = down ? SDL_KEYDOWN : SDL_KEYUP;
        e.key.state = down ? SDL_PRESSED : SDL_RELEASED;
        e.key.keysym.scancode = sc[k[i].key];
        e.key.keysym.sym = SDL_GetKeyFromScancode(sc[k[i].key]);
        if (SDL_PushEvent(&e) < 0)
            fprintf(stderr, "rtbush-drive: SDL_PushEvent: %s\n", SDL_GetError());
        if (down)
            k[i].down_sent = 1;
        else
            k[i].up_sent = 1;
        fprintf(stderr, "rtbush-drive: key %s %s at %.3f s\n", key_names[k[i].key],
                down ? "down" : "up", t);
    }
}

/* --keys SCRIPT into a keys_opt */
typedef struct {
    key_press_t k[16];
    int n;
} keys_opt;

static int opt_keys(const char *v, void *dest, char *err, size_t n)
{
    keys_opt *o = dest;
    if (parse_keys(v, o->k, &o->n) == 0) return 0;
    snprintf(err, n,
             "expects KEY@T0-T1[,...] (KEY left, right, up, down, c, e, d or a; 0 <= T0 < "
             "T1; at most 16)");
    return -1;
}

/* --duration: simulated seconds in every rtbush tool; this program's limit is wall time */
static int opt_duration(const char *v, void *dest, char *err, size_t n)
{
    (void)v, (void)dest;
    snprintf(err, n,
             "rtbush-drive runs on the wall clock: its time limit is --wall-time S "
             "(--duration is simulated seconds in every rtbush tool)");
    return -1;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *prefix = RB_CLIENT_DEFAULT_PREFIX, *controls_file = NULL, *shot = NULL;
    const char *key = NULL; /* --key: authenticated control */
    double rate = 500, duration = -1, vsteer = NAN;
    double ffb_gain = 1.0, ffb_max = 30.0, ffb_torque_max = 8.0;
    int calibrate = 0, virt = 0, nowin = 0, noffb = 0;
    static keys_opt ks; /* --keys */
    const rb_opt opts[] = {
        RB_STR("lcm-url", 0, &url, "URL", "LCM URL (default: LCM's own default)"),
        RB_CALL("prefix", 0, &prefix, "P", "channel prefix (default \"CAR1.\", the server's)",
                rb_client_prefix),
        RB_STR("controls", 0, &controls_file, "FILE",
               "axis mapping YAML (default: built-in, the same as config/controls.yaml)"),
        RB_NUM("rate", 0, &rate, "HZ", "DRIVER_INPUT rate, 1..5000 Hz (default 500)", 1, 5000),
        RB_NUM("wall-time", 0, &duration, "S",
               "exit after S wall-clock seconds, 0..1e6 (default: until closed)", 0, 1e6),
        RB_CALL("duration", 0, NULL, "S", "refused: the limit is wall time, --wall-time S",
                opt_duration),
        RB_STR("screenshot", 0, &shot, "F.bmp",
               "save the window as BMP and exit after --wall-time (default 3 s)"),
        RB_FLAG("calibrate", 0, &calibrate,
                "print the raw axis values of every joystick (10 Hz) and exit after --wall-time "
                "or Ctrl-C; no window, nothing published"),
        RB_FLAG("no-window", 0, &nowin, "publish without a window (keyboard unavailable)"),
        RB_NUM("ffb-gain", 0, &ffb_gain, "G",
               "force feedback gain on the front tires' aligning moments, -1000..1000 "
               "(default 1; negative flips the direction)",
               -1000, 1000),
        RB_NUM("ffb-max", 0, &ffb_max, "NM",
               "aligning moment (sum of FL and FR, times the gain) of full force, 0.01..10000 "
               "N m (default 30)",
               0.01, 10000),
        RB_NUM("ffb-torque-max", 0, &ffb_torque_max, "NM",
               "hand-wheel torque (STEERING_FEEDBACK, times the gain) of full force, 0.01..1000 "
               "N m (default 8: set the wheel's own peak torque for a 1:1 feel)",
               0.01, 1000),
        RB_FLAG("no-ffb", 0, &noffb, "no force feedback even if the joystick has it"),
        RB_STR("key", 0, &key, "FILE",
               "sign every DRIVER_INPUT with this shared key (a server with auth.key_file; "
               "docs/security.md)"),
        RB_NUM("virtual-steer", 0, &vsteer, "V",
               "test only: attach SDL's virtual joystick and hold its steering axis at raw V "
               "(-1..1, SDL sign: negative = left with the default invert: true); its pedal "
               "axes rest released",
               -1, 1),
        RB_CALL("keys", 0, &ks, "SCRIPT",
                "test only: press keys on a schedule, KEY@T0-T1[,...] (KEY "
                "left|right|up|down, or c|e|d|a: clutch, gear up, gear down, automatic; "
                "pressed T0 and released T1 wall seconds after the start; at most 16), as SDL "
                "key events pushed into the event queue (SDL_PushEvent); needs the window",
                opt_keys),
        RB_OPT_END};
    const rb_opt_prog prog = {"rtbush-drive", "[options]", DRIVE_ABOUT, DRIVE_FOOTER, 0, 0,
                              NULL,           NULL};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    virt = !isnan(vsteer);
    if (!virt) vsteer = 0;
    int nkeys = ks.n;
    key_press_t *keys = ks.k;
    static rb_auth_signer signer; /* --key */
    if (key) {
        rb_error e;
        char b[900];
        if (rb_auth_signer_open(&signer, key, &e)) {
            fprintf(stderr, "rtbush-drive: %s\n", rb_error_str(&e, b, sizeof b));
            return 2;
        }
    }
    if (shot && nowin)
        return RB_OPT_EXIT(
            rb_opt_usage_error(&prog, "--screenshot needs the window (drop --no-window)"));
    if (shot && duration < 0) duration = 3;
    if (nkeys && nowin)
        return RB_OPT_EXIT(rb_opt_usage_error(&prog, "--keys needs the window (drop --no-window)"));

    controls_t ctl;
    if (controls_file) {
        char err[512];
        if (controls_load(controls_file, &ctl, err, sizeof err)) {
            fprintf(stderr, "rtbush-drive: %s\n", err);
            return 2;
        }
    } else {
        controls_default(&ctl);
    }

    signal(SIGINT, on_sig);
    signal(SIGTERM, on_sig);
    SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
    SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
    Uint32 flags = SDL_INIT_JOYSTICK | SDL_INIT_EVENTS | (calibrate || nowin ? 0 : SDL_INIT_VIDEO);
    if (SDL_Init(flags)) {
        fprintf(stderr, "rtbush-drive: SDL_Init: %s\n", SDL_GetError());
        return 1;
    }
    SDL_Joystick *joy = NULL;
    if (virt) {
        int naxes = 6;
        int need[3] = {ctl.steering.axis, ctl.throttle.axis, ctl.brake.axis};
        for (int k = 0; k < 3; k++)
            if (need[k] + 1 > naxes) naxes = need[k] + 1;
        int idx = SDL_JoystickAttachVirtual(SDL_JOYSTICK_TYPE_GAMECONTROLLER, naxes, 4, 0);
        if (idx < 0 || !(joy = SDL_JoystickOpen(idx))) {
            fprintf(stderr, "rtbush-drive: virtual joystick: %s\n", SDL_GetError());
            SDL_Quit();
            return 1;
        }
        if (ctl.steering.axis >= 0)
            SDL_JoystickSetVirtualAxis(joy, ctl.steering.axis, (Sint16)lround(vsteer * 32767));
        if (ctl.throttle.axis >= 0)
            SDL_JoystickSetVirtualAxis(joy, ctl.throttle.axis,
                                       (Sint16)controls_pedal_rest_raw(&ctl.throttle));
        if (ctl.brake.axis >= 0)
            SDL_JoystickSetVirtualAxis(joy, ctl.brake.axis,
                                       (Sint16)controls_pedal_rest_raw(&ctl.brake));
        SDL_JoystickUpdate();
    }

    double t0 = now_s();
    if (calibrate) {
        int n = SDL_NumJoysticks();
        SDL_Joystick *js[16];
        int nj = 0;
        for (int i = 0; i < n && nj < 16; i++) {
            SDL_Joystick *j =
                (joy && SDL_JoystickGetDeviceInstanceID(i) == SDL_JoystickInstanceID(joy))
                    ? joy
                    : SDL_JoystickOpen(i);
            if (j) {
                js[nj++] = j;
                printf("joystick %d: '%s', %d axes, %d buttons\n", nj - 1, SDL_JoystickName(j),
                       SDL_JoystickNumAxes(j), SDL_JoystickNumButtons(j));
            }
        }
        if (!nj) printf("no joystick found\n");
        fflush(stdout);
        while (!g_quit && (duration < 0 || now_s() - t0 < duration)) {
            SDL_JoystickUpdate();
            SDL_Event e;
            while (SDL_PollEvent(&e))
                if (e.type == SDL_QUIT) g_quit = 1;
            for (int k = 0; k < nj; k++) {
                printf("js%d", k);
                for (int a = 0; a < SDL_JoystickNumAxes(js[k]); a++)
                    printf(" a%d=%d", a, SDL_JoystickGetAxis(js[k], a));
                printf("\n");
            }
            fflush(stdout);
            SDL_Delay(100);
        }
        SDL_Quit();
        return 0;
    }

    if (!joy) joy = open_joystick(&ctl);
    if (joy)
        fprintf(stderr, "rtbush-drive: joystick '%s' (%d axes)\n", SDL_JoystickName(joy),
                SDL_JoystickNumAxes(joy));
    else
        fprintf(stderr, "rtbush-drive: no joystick: keyboard (arrows)\n");
    ffb_t ffb = {NULL, NULL, -1, 0, {0}};
    const char *ffb_why = "--no-ffb";
    int ffb_ok = !noffb && !ffb_open(&ffb, &ffb_sdl_ops, joy, &ffb_why);
    ffb_report(ffb_ok, ffb_why, ffb_gain, ffb_max);

    SDL_Window *win = NULL;
    SDL_Renderer *ren = NULL;
    if (!nowin) {
        win = SDL_CreateWindow("rtbush-drive", SDL_WINDOWPOS_UNDEFINED, SDL_WINDOWPOS_UNDEFINED,
                               WIN_W, WIN_H, 0);
        if (win) ren = SDL_CreateRenderer(win, -1, 0);
        if (win && !ren) ren = SDL_CreateRenderer(win, -1, SDL_RENDERER_SOFTWARE);
        if (!ren) {
            fprintf(stderr, "rtbush-drive: window: %s\n", SDL_GetError());
            SDL_Quit();
            return 1;
        }
    }

    lcm_t *sub = lcm_create(url);
    static pub_t pub;
    pub.gear = RTBUSH_DRIVER_INPUT_T_GEAR_DRIVE;
    pub.lcm = lcm_create(url);
    if (!sub || !pub.lcm) {
        fprintf(stderr, "rtbush-drive: lcm_create(%s) failed\n", url ? url : "default");
        SDL_Quit();
        return 1;
    }
    static view_t view;
    char ch[256];
    snprintf(ch, sizeof ch, "%sVEHICLE_STATE", prefix);
    /* Kept to unsubscribe at exit: each subscription is a malloc'd wrapper lcm_destroy does not
     * free. */
    rtbush_vehicle_state_t_subscription_t *s_vs =
        rtbush_vehicle_state_t_subscribe(sub, ch, on_vs, &view);
    snprintf(ch, sizeof ch, "%sSTEERING_FEEDBACK", prefix);
    rtbush_steering_feedback_t_subscription_t *s_sf =
        rtbush_steering_feedback_t_subscribe(sub, ch, on_sf, &view);
    snprintf(ch, sizeof ch, "%sBUSHING_LOADS", prefix);
    lcm_subscription_t *s_bl = lcm_subscribe(sub, ch, on_bl, &view);
    snprintf(ch, sizeof ch, "%sTIMING", prefix);
    rtbush_timing_t_subscription_t *s_tm = rtbush_timing_t_subscribe(sub, ch, on_tm, &view);
    snprintf(ch, sizeof ch, "%sSIM_STATUS", prefix);
    lcm_subscription_t *s_st = lcm_subscribe(sub, ch, on_st, &view);
    snprintf(pub.channel, sizeof pub.channel, "%sDRIVER_INPUT", prefix);
    pub.rate = rate;
    pub.signer = key ? &signer : NULL;
    pthread_mutex_init(&pub.mu, NULL);
    pthread_t th;
    kb_init(&pub.kb);
    pub.ctl = &ctl; /* before the publisher starts: it integrates the keyboard */
    if (pthread_create(&th, NULL, publisher, &pub)) {
        fprintf(stderr, "rtbush-drive: pthread_create failed\n");
        SDL_Quit();
        return 1;
    }

    double next_frame = 0, next_ffb = 0, tk0 = now_s();
    int rc = 0;
    while (!g_quit) {
        double t = now_s();
        if (duration >= 0 && t - t0 >= duration) break;
        push_scripted_keys(keys, nkeys, t - tk0);
        SDL_Event e;
        while (SDL_PollEvent(&e)) {
            if (e.type == SDL_QUIT) g_quit = 1;
            if (e.type == SDL_KEYDOWN &&
                (e.key.keysym.sym == SDLK_ESCAPE || e.key.keysym.sym == SDLK_q))
                g_quit = 1;
            /* gear and clutch keys (a car with a powertrain, docs/vehicle.md "Powertrain") */
            if ((e.type == SDL_KEYDOWN || e.type == SDL_KEYUP) && !e.key.repeat) {
                SDL_Keycode kc = e.key.keysym.sym;
                int down = e.type == SDL_KEYDOWN, auto_g = RTBUSH_DRIVER_INPUT_T_GEAR_AUTO;
                pthread_mutex_lock(&pub.mu);
                if (kc == SDLK_c) pub.clutch = down ? 1.0 : 0.0;
                if (down && kc == SDLK_a) pub.gear = auto_g;
                if (down && kc == SDLK_e && pub.gear != auto_g &&
                    pub.gear < RTBUSH_DRIVER_INPUT_T_GEAR_MAX)
                    pub.gear++;
                if (down && kc == SDLK_d)
                    pub.gear = pub.gear == auto_g ? 0 : (pub.gear > -1 ? pub.gear - 1 : -1);
                pthread_mutex_unlock(&pub.mu);
            }
            /* the arrows, from the key events (so that pushed events drive it too) */
            if (win && (e.type == SDL_KEYDOWN || e.type == SDL_KEYUP) && !e.key.repeat) {
                int k = arrow_key(e.key.keysym.scancode);
                if (k >= 0) {
                    pthread_mutex_lock(&pub.mu);
                    kb_set(&pub.kb, (kb_key)k, e.type == SDL_KEYDOWN);
                    pthread_mutex_unlock(&pub.mu);
                }
            }
            if (e.type == SDL_JOYDEVICEADDED && !joy) {
                joy = open_joystick(&ctl);
                if (joy && !noffb) {
                    ffb_ok = !ffb_open(&ffb, &ffb_sdl_ops, joy, &ffb_why);
                    ffb_report(ffb_ok, ffb_why, ffb_gain, ffb_max);
                }
            }
        }
        SDL_JoystickUpdate();
        /* the keyboard is integrated by the publisher, message by message */
        double st = 0, th_ = 0, br = 0;
        pthread_mutex_lock(&pub.mu);
        int use_kb = !joy || pub.kb.used;
        pthread_mutex_unlock(&pub.mu);
        if (joy && !use_kb) {
            int na = SDL_JoystickNumAxes(joy);
            if (ctl.steering.axis >= 0 && ctl.steering.axis < na)
                st = controls_steer(&ctl.steering, SDL_JoystickGetAxis(joy, ctl.steering.axis));
            if (ctl.throttle.axis >= 0 && ctl.throttle.axis < na)
                th_ = controls_pedal(&ctl.throttle, SDL_JoystickGetAxis(joy, ctl.throttle.axis));
            if (ctl.brake.axis >= 0 && ctl.brake.axis < na)
                br = controls_pedal(&ctl.brake, SDL_JoystickGetAxis(joy, ctl.brake.axis));
        }
        pthread_mutex_lock(&pub.mu);
        pub.use_kb = use_kb;
        if (!use_kb) pub.steer = st, pub.throttle = th_, pub.brake = br;
        pthread_mutex_unlock(&pub.mu);
        /* LCM: drain, at most ~2 ms */
        for (int k = 0; k < 200; k++)
            if (lcm_handle_timeout(sub, 0) <= 0) break;
        /* force feedback: the steering system's hand-wheel torque (STEERING_FEEDBACK) at every
         * pass (its tick rate, as fast as the loop goes), else the aligning moments at 100 Hz */
        int src = ffb_source(view.have_sf, t - view.sf_wall, view.have_vs);
        if (ffb.h && (src == FFB_FROM_STEERING || t >= next_ffb)) {
            int lvl = src == FFB_FROM_STEERING
                          ? ffb_level_torque(view.sf.hand_wheel_torque, ffb_gain, ffb_torque_max)
                      : src == FFB_FROM_ALIGNING
                          ? ffb_level(view.vs.aligning_moment[0], view.vs.aligning_moment[1],
                                      ffb_gain, ffb_max)
                          : 0;
            ffb_set(&ffb, lvl);
            next_ffb = t + 0.01;
        }
        if (ren && t >= next_frame) {
            draw(ren, &view, &pub, use_kb, t);
            SDL_RenderPresent(ren);
            next_frame = t + 1.0 / 60;
        }
        lcm_handle_timeout(sub, 2);
    }
    if (shot && ren) {
        draw(ren, &view, &pub, !joy || pub.kb.used, now_s());
        if (save_bmp(ren, shot)) {
            fprintf(stderr, "rtbush-drive: screenshot %s: %s\n", shot, SDL_GetError());
            rc = 1;
        } else {
            fprintf(stderr, "rtbush-drive: screenshot %s\n", shot);
        }
    }
    ffb_close(&ffb);
    pub.stop = 1;
    pthread_join(th, NULL);
    fprintf(stderr, "rtbush-drive: %lld DRIVER_INPUT sent\n", pub.sent);
    if (s_vs) rtbush_vehicle_state_t_unsubscribe(sub, s_vs);
    if (s_sf) rtbush_steering_feedback_t_unsubscribe(sub, s_sf);
    if (s_bl) lcm_unsubscribe(sub, s_bl);
    if (s_tm) rtbush_timing_t_unsubscribe(sub, s_tm);
    if (s_st) lcm_unsubscribe(sub, s_st);
    lcm_destroy(sub);
    lcm_destroy(pub.lcm);
    if (ren) SDL_DestroyRenderer(ren);
    if (win) SDL_DestroyWindow(win);
    if (virt && joy) SDL_JoystickClose(joy);
    SDL_Quit();
    return rc;
}

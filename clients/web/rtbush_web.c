/* rtbush-web: the browser cockpit's bridge (clients/web/README.md). Serves the bundled web app
 * over HTTP and relays one car's LCM channels to WebSocket clients as JSON text frames
 * (web_msg.h); with --allow-input, the page's binary input frames become DRIVER_INPUT and
 * SIM_CONTROL (seq assigned here, signed with --key).
 *
 * Threads: the LCM thread decodes each message into its channel's latest-value slot (one JSON
 * frame, mutex, generation counter) and wakes the WebSocket thread (lws_cancel_service); the
 * WebSocket thread (libwebsockets' service loop) sends each client the newest frame of each
 * channel it has not sent yet, at most --max-rate-hz per channel, and only when the client's
 * socket takes it: a slow client skips frames (counted) and never holds up the others, the
 * bridge or the LCM thread. Every buffer is made at start-up (the slots, one send buffer per
 * client slot, --max-clients of them): nothing is allocated per message in steady state
 * (SIM_STATUS goes through lcm-gen's checked decoder, which allocates its strings, only when it
 * differs from the last one in more than its utime). */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <jansson.h>
#include <libwebsockets.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include <lcm/lcm.h>

#include "rb_auth.h"
#include "rb_client.h"
#include "rb_msgcheck.h"
#include "rb_opt.h"
#include "rb_scenario.h"
#include "rb_yaml.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_control_t.h"
#include "web_msg.h"
#include "web_road.h"

#ifndef RB_WEB_DIR
#define RB_WEB_DIR "."
#endif

#define RX_MAX 64 /* the largest input frame (26 bytes) with room; more is refused */

enum { CH_VS, CH_BL, CH_TM, CH_ST, NCH };
static const char *const ch_suffix[NCH] = {"VEHICLE_STATE", "BUSHING_LOADS", "TIMING",
                                           "SIM_STATUS"};

typedef struct slot {
    pthread_mutex_t mu;
    uint64_t gen; /* 0: nothing yet */
    int len;
    char json[RBW_FRAME_MAX];
} slot;

typedef struct pss {
    struct lws *wsi;
    int pool;       /* index of the send buffer, -1 none */
    int track_sent; /* the track frame goes first */
    uint64_t sent_gen[NCH], eligible_gen[NCH];
    int64_t next_ns[NCH]; /* the rate cap: not before this */
    int64_t next_bridge_ns;
    int64_t sent, dropped, dropped_slow;
    size_t rx_len;
    int rx_binary;
    unsigned char rx[RX_MAX];
} pss;

static struct {
    slot slots[NCH];
    struct lws_context *ctx;
    lcm_t *sub, *pub;
    const char *prefix;
    char ch_in[128], ch_ctl[128];
    int allow_input;
    rb_auth_signer *signer;
    int64_t period_ns;
    int max_clients;
    unsigned char *txpool; /* max_clients * (LWS_PRE + RBW_FRAME_MAX) */
    pss **clients;         /* by pool index */
    char *track_json;      /* LWS_PRE + the track frame */
    int track_len;
    char *road_json; /* the road mesh served at /road.json (web_road.h), NULL: none */
    size_t road_len;
    pss *driver; /* the client that holds the driver's seat */
    int64_t driver_last_ns;
    int64_t seq;
    /* counters (the WebSocket thread's; the LCM thread's are atomic) */
    int64_t connections, refused_clients, refused_origin, input_accepted, input_refused, input_busy,
        input_oversized, input_text, publish_failed, dropped_total, dropped_slow_total, sent_total;
    int64_t input_invalid[RBW_IN_NREASON];
    atomic_llong lcm_received[NCH], lcm_undecodable[NCH], lcm_toolarge;
    int nclients;
    atomic_int stop;
} B;

static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

/* ---- LCM thread ------------------------------------------------------------------------------ */

static void slot_put(int ch, const char *json, int len)
{
    slot *s = &B.slots[ch];
    if (len < 0) {
        atomic_fetch_add(&B.lcm_toolarge, 1);
        return;
    }
    pthread_mutex_lock(&s->mu);
    memcpy(s->json, json, (size_t)len);
    s->len = len;
    s->gen++;
    pthread_mutex_unlock(&s->mu);
    if (B.ctx) lws_cancel_service(B.ctx);
}

static void on_raw(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)channel;
    int ch = (int)(intptr_t)user;
    static char scratch[RBW_FRAME_MAX]; /* the LCM thread's only */
    static rtbush_vehicle_state_t vs;
    static rtbush_timing_t tm;
    static rbw_loads bl;
    int len = -1, ok = 0;
    atomic_fetch_add(&B.lcm_received[ch], 1);
    switch (ch) {
    case CH_VS: /* fixed size: lcm-gen's decoder allocates nothing */
        if (rtbush_vehicle_state_t_decode(rb->data, 0, (int)rb->data_size, &vs) ==
            (int)rb->data_size) {
            ok = 1;
            len = rbw_json_vehicle_state(&vs, scratch, sizeof scratch);
        }
        break;
    case CH_TM:
        if (rtbush_timing_t_decode(rb->data, 0, (int)rb->data_size, &tm) == (int)rb->data_size) {
            ok = 1;
            len = rbw_json_timing(&tm, scratch, sizeof scratch);
        }
        break;
    case CH_BL:
        if (rbw_decode_loads(rb->data, rb->data_size, &bl) == RBW_DEC_OK) {
            ok = 1;
            len = rbw_json_loads(&bl, scratch, sizeof scratch);
        }
        break;
    case CH_ST: {
        /* lcm-gen's decoder allocates the five strings: decoded only when the message differs
         * from the last one in more than its utime (the first field, big-endian, after the
         * 8-byte fingerprint), which in steady state it does not */
        static rtbush_sim_status_t st;
        static unsigned char last[RBW_FRAME_MAX];
        static size_t last_n;
        static int have;
        const unsigned char *d = rb->data;
        size_t n = rb->data_size;
        if (have && n == last_n && n >= 16 && !memcmp(d, last, 8) &&
            !memcmp(d + 16, last + 16, n - 16)) {
            uint64_t u = 0;
            for (int i = 8; i < 16; i++)
                u = (u << 8) | d[i];
            st.utime = (int64_t)u;
            ok = 1;
        } else {
            if (have) rtbush_sim_status_t_decode_cleanup(&st);
            have = rtbush_sim_status_t_decode_checked(d, (int)n, &st) >= 0;
            ok = have;
            last_n = have && n <= sizeof last ? n : 0;
            if (last_n) memcpy(last, d, n);
            have = have && last_n; /* (a message too large to keep: decoded every time) */
            if (ok && !have) {
                len = rbw_json_sim_status(&st, scratch, sizeof scratch);
                rtbush_sim_status_t_decode_cleanup(&st);
                break;
            }
        }
        if (ok) len = rbw_json_sim_status(&st, scratch, sizeof scratch);
        break;
    }
    }
    if (!ok) {
        atomic_fetch_add(&B.lcm_undecodable[ch], 1);
        return;
    }
    slot_put(ch, scratch, len);
}

static void *lcm_thread(void *arg)
{
    (void)arg;
    while (!atomic_load(&B.stop))
        if (lcm_handle_timeout(B.sub, 100) < 0) break;
    return NULL;
}

/* ---- the track: its YAML file as JSON ------------------------------------------------------- */

static json_t *yaml_to_json(yaml_document_t *doc, yaml_node_t *n, int depth)
{
    if (!n || depth > RB_YAML_MAX_DEPTH) return json_null();
    if (n->type == YAML_SCALAR_NODE) {
        const char *t = (const char *)n->data.scalar.value;
        double v;
        if (n->data.scalar.style == YAML_PLAIN_SCALAR_STYLE &&
            rb_yaml_parse_num(t, n->data.scalar.length, &v) == 0)
            return json_real(v);
        return json_stringn(t, n->data.scalar.length);
    }
    if (n->type == YAML_SEQUENCE_NODE) {
        json_t *a = json_array();
        for (yaml_node_item_t *i = n->data.sequence.items.start; i < n->data.sequence.items.top;
             i++)
            json_array_append_new(a, yaml_to_json(doc, yaml_document_get_node(doc, *i), depth + 1));
        return a;
    }
    if (n->type == YAML_MAPPING_NODE) {
        json_t *o = json_object();
        for (yaml_node_pair_t *p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top;
             p++) {
            yaml_node_t *k = yaml_document_get_node(doc, p->key);
            if (!k || k->type != YAML_SCALAR_NODE) continue;
            json_object_set_new(
                o, (const char *)k->data.scalar.value,
                yaml_to_json(doc, yaml_document_get_node(doc, p->value), depth + 1));
        }
        return o;
    }
    return json_null();
}

/* The frame {"type":"track","file":...,"track":{...}} (the file's top-level "track" map, or
 * null without --track). 0, or -1 with the reason printed. */
static int load_track(const char *path)
{
    json_t *root = json_object();
    json_t *track = json_null();
    if (path) {
        yaml_document_t doc;
        rb_error e = {0};
        if (rb_yaml_load(path, "the track file", &doc, &e)) {
            if (e.line > 0)
                fprintf(stderr, "rtbush-web: %s:%d:%d: %s\n", e.file, e.line, e.col, e.msg);
            else
                fprintf(stderr, "rtbush-web: %s: %s\n", e.file[0] ? e.file : path, e.msg);
            json_decref(root);
            return -1;
        }
        yaml_node_t *r = yaml_document_get_root_node(&doc);
        json_t *all = yaml_to_json(&doc, r, 0);
        yaml_document_delete(&doc);
        json_t *t = json_is_object(all) ? json_object_get(all, "track") : NULL;
        if (!json_is_object(t)) {
            fprintf(stderr, "rtbush-web: %s: no 'track' map at the top level\n", path);
            json_decref(all);
            json_decref(root);
            return -1;
        }
        track = json_incref(t);
        json_decref(all);
    }
    json_object_set_new(root, "type", json_string("track"));
    json_object_set_new(root, "file", path ? json_string(path) : json_null());
    json_object_set_new(root, "track", track);
    char *s = json_dumps(root, JSON_COMPACT);
    json_decref(root);
    if (!s) return -1;
    size_t n = strlen(s);
    if (n > RBW_FRAME_MAX) {
        fprintf(stderr, "rtbush-web: %s: the track is too large (%zu bytes as JSON, at most %d)\n",
                path, n, RBW_FRAME_MAX);
        free(s);
        return -1;
    }
    B.track_json = malloc(LWS_PRE + n);
    if (!B.track_json) {
        free(s);
        return -1;
    }
    memcpy(B.track_json + LWS_PRE, s, n);
    B.track_len = (int)n;
    free(s);
    return 0;
}

/* ---- WebSocket thread ----------------------------------------------------------------------- */

static unsigned char *txbuf(const pss *p)
{
    return B.txpool + (size_t)p->pool * (LWS_PRE + RBW_FRAME_MAX) + LWS_PRE;
}

static int bridge_json(const pss *p, char *buf, size_t cap)
{
    int k = snprintf(
        buf, cap,
        "{\"type\":\"bridge\",\"clients\":%d,\"allow_input\":%s,\"signed\":%s,\"max_rate_hz\":%.6g,"
        "\"driver\":%s,\"input_accepted\":%" PRId64 ",\"input_refused\":%" PRId64
        ",\"input_invalid\":%" PRId64 ",\"input_busy\":%" PRId64 ",\"input_oversized\":%" PRId64
        ",\"seq\":%" PRId64 ",\"sent\":%" PRId64 ",\"dropped\":%" PRId64
        ",\"dropped_slow\":%" PRId64 ",\"dropped_slow_total\":%" PRId64 ",\"connections\":%" PRId64
        ",\"refused_clients\":%" PRId64 "}",
        B.nclients, B.allow_input ? "true" : "false", B.signer ? "true" : "false",
        1e9 / (double)B.period_ns, B.driver == p ? "true" : "false", B.input_accepted,
        B.input_refused,
        B.input_invalid[RBW_IN_LENGTH] + B.input_invalid[RBW_IN_TYPE] +
            B.input_invalid[RBW_IN_NONFINITE] + B.input_invalid[RBW_IN_RANGE] + B.input_text,
        B.input_busy, B.input_oversized, B.seq, p->sent, p->dropped, p->dropped_slow,
        B.dropped_slow_total, B.connections, B.refused_clients);
    return k < 0 || (size_t)k >= cap ? -1 : k;
}

/* Send one frame (one lws_write per WRITEABLE); ask again while more is due. */
static int on_writeable(struct lws *wsi, pss *p)
{
    if (p->pool < 0) return -1;
    unsigned char *out = txbuf(p);
    int64_t now = mono_ns();
    int len = -1;
    if (!p->track_sent) {
        memcpy(out, B.track_json + LWS_PRE, (size_t)B.track_len);
        len = B.track_len;
        p->track_sent = 1;
    } else if (now >= p->next_bridge_ns) {
        len = bridge_json(p, (char *)out, RBW_FRAME_MAX);
        p->next_bridge_ns = now + 500000000;
    } else {
        for (int ch = 0; ch < NCH; ch++) {
            slot *s = &B.slots[ch];
            if (now < p->next_ns[ch]) continue;
            pthread_mutex_lock(&s->mu);
            uint64_t g = s->gen;
            if (g != p->sent_gen[ch]) {
                memcpy(out, s->json, (size_t)s->len);
                len = s->len;
            }
            pthread_mutex_unlock(&s->mu);
            if (len < 0) continue;
            if (p->sent_gen[ch] && g > p->sent_gen[ch] + 1)
                p->dropped += (int64_t)(g - p->sent_gen[ch] - 1);
            p->sent_gen[ch] = g;
            p->next_ns[ch] = now + B.period_ns;
            break;
        }
    }
    if (len > 0) {
        if (lws_write(wsi, out, (size_t)len, LWS_WRITE_TEXT) < len) return -1;
        p->sent++;
        B.sent_total++;
    }
    /* more due now: write again when the socket takes it; due later: a timer */
    int64_t wait = INT64_MAX;
    for (int ch = 0; ch < NCH; ch++) {
        if (B.slots[ch].gen == p->sent_gen[ch]) continue; /* (a racy read: a hint only) */
        int64_t d = p->next_ns[ch] - now;
        if (d < wait) wait = d;
    }
    if (p->next_bridge_ns - now < wait) wait = p->next_bridge_ns - now;
    if (wait <= 0)
        lws_callback_on_writable(wsi);
    else if (wait != INT64_MAX)
        lws_set_timer_usecs(wsi, (lws_usec_t)(wait / 1000 + 1));
    return 0;
}

/* At every wake from the LCM thread: a frame that was due to a client (its rate cap allowed it)
 * and is replaced before the client's socket took it is dropped for slowness. */
static void on_new_data(void)
{
    int64_t now = mono_ns();
    for (int i = 0; i < B.max_clients; i++) {
        pss *p = B.clients[i];
        if (!p) continue;
        for (int ch = 0; ch < NCH; ch++) {
            uint64_t g = B.slots[ch].gen;
            if (p->eligible_gen[ch] && p->eligible_gen[ch] > p->sent_gen[ch] &&
                g != p->eligible_gen[ch]) {
                p->dropped_slow++;
                B.dropped_slow_total++;
            }
            if (now >= p->next_ns[ch]) p->eligible_gen[ch] = g;
        }
        lws_callback_on_writable(p->wsi);
    }
}

static void handle_input(pss *p)
{
    if (!B.allow_input) {
        B.input_refused++;
        return;
    }
    if (!p->rx_binary) {
        B.input_text++;
        return;
    }
    rbw_input in;
    int r = rbw_parse_input(p->rx, p->rx_len, &in);
    if (r != RBW_IN_OK) {
        B.input_invalid[r]++;
        return;
    }
    int64_t now = mono_ns();
    /* one driver at a time: the seat frees when its holder leaves or is silent for 1 s */
    if (B.driver && B.driver != p && now - B.driver_last_ns < 1000000000) {
        B.input_busy++;
        return;
    }
    B.driver = p;
    B.driver_last_ns = now;
    int rc;
    if (in.kind == RBW_IN_DRIVE) {
        rtbush_driver_input_t m = {.utime = rb_auth_now_us(),
                                   .seq = ++B.seq,
                                   .steering_wheel_angle = in.steer,
                                   .throttle = in.throttle,
                                   .brake = in.brake,
                                   .gear = in.gear,
                                   .flags = 0};
        rc = rb_auth_publish_driver_input(B.pub, B.ch_in, &m, B.signer);
    } else {
        char empty[1] = "";
        rtbush_sim_control_t m = {
            .utime = rb_auth_now_us(), .seq = ++B.seq, .command = in.command, .argument = empty};
        rc = rb_auth_publish_sim_control(B.pub, B.ch_ctl, &m, B.signer);
    }
    if (rc == 0)
        B.input_accepted++;
    else
        B.publish_failed++;
}

static int origin_ok(struct lws *wsi)
{
    char origin[256], host[256];
    int no = lws_hdr_copy(wsi, origin, sizeof origin, WSI_TOKEN_ORIGIN);
    if (no <= 0) return 1; /* not a browser: no Origin header */
    int nh = lws_hdr_copy(wsi, host, sizeof host, WSI_TOKEN_HOST);
    if (nh <= 0) return 0;
    const char *o = origin;
    if (!strncmp(o, "http://", 7))
        o += 7;
    else if (!strncmp(o, "https://", 8))
        o += 8;
    else
        return 0;
    return strcmp(o, host) == 0;
}

/* /road.json: the road mesh, sent in chunks as the socket takes them (start-up data, once per
 * page load: lws may buffer a partial chunk) */
typedef struct http_pss {
    size_t off;
} http_pss;
#define HTTP_CHUNK 16384

static int cb_http(struct lws *wsi, enum lws_callback_reasons reason, void *user, void *in,
                   size_t len)
{
    http_pss *h = user;
    static unsigned char chunk[LWS_PRE + HTTP_CHUNK]; /* the service thread's only */
    switch (reason) {
    case LWS_CALLBACK_HTTP: {
        unsigned char hdr[LWS_PRE + 512], *start = hdr + LWS_PRE, *p = start,
                                          *end = hdr + sizeof hdr - 1;
        h->off = 0;
        if (!B.road_json) {
            lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, "no --road given to rtbush-web");
            return lws_http_transaction_completed(wsi) ? -1 : 0;
        }
        if (lws_add_http_common_headers(wsi, HTTP_STATUS_OK, "application/json", B.road_len, &p,
                                        end) ||
            lws_finalize_write_http_header(wsi, start, &p, end))
            return 1;
        lws_callback_on_writable(wsi);
        return 0;
    }
    case LWS_CALLBACK_HTTP_WRITEABLE: {
        if (!B.road_json || h->off >= B.road_len) return 0;
        size_t n = B.road_len - h->off;
        if (n > HTTP_CHUNK) n = HTTP_CHUNK;
        memcpy(chunk + LWS_PRE, B.road_json + h->off, n);
        int final = h->off + n == B.road_len;
        if (lws_write(wsi, chunk + LWS_PRE, n, final ? LWS_WRITE_HTTP_FINAL : LWS_WRITE_HTTP) !=
            (int)n)
            return 1;
        h->off += n;
        if (final) return lws_http_transaction_completed(wsi) ? -1 : 0;
        lws_callback_on_writable(wsi);
        return 0;
    }
    default:
        return lws_callback_http_dummy(wsi, reason, user, in, len);
    }
}

static int cb_ws(struct lws *wsi, enum lws_callback_reasons reason, void *user, void *in,
                 size_t len)
{
    pss *p = user;
    switch (reason) {
    case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
        if (B.nclients >= B.max_clients) {
            B.refused_clients++;
            return 1;
        }
        if (!origin_ok(wsi)) { /* another site's page in the same browser */
            B.refused_origin++;
            return 1;
        }
        return 0;
    case LWS_CALLBACK_ESTABLISHED:
        memset(p, 0, sizeof *p);
        p->wsi = wsi;
        p->pool = -1;
        for (int i = 0; i < B.max_clients; i++)
            if (!B.clients[i]) {
                B.clients[i] = p;
                p->pool = i;
                break;
            }
        if (p->pool < 0) return -1;
        B.nclients++;
        B.connections++;
        lws_callback_on_writable(wsi);
        return 0;
    case LWS_CALLBACK_CLOSED:
        if (p->pool >= 0) {
            B.clients[p->pool] = NULL;
            B.nclients--;
            B.dropped_total += p->dropped;
        }
        p->pool = -1;
        if (B.driver == p) B.driver = NULL;
        return 0;
    case LWS_CALLBACK_SERVER_WRITEABLE:
        return on_writeable(wsi, p);
    case LWS_CALLBACK_TIMER:
        lws_callback_on_writable(wsi);
        return 0;
    case LWS_CALLBACK_RECEIVE:
        if (lws_is_first_fragment(wsi)) {
            p->rx_len = 0;
            p->rx_binary = lws_frame_is_binary(wsi);
        }
        if (p->rx_len + len > RX_MAX) { /* an oversized message: refused, the client closed */
            B.input_oversized++;
            lws_close_reason(wsi, LWS_CLOSE_STATUS_MESSAGE_TOO_LARGE, (unsigned char *)"too large",
                             9);
            return -1;
        }
        memcpy(p->rx + p->rx_len, in, len);
        p->rx_len += len;
        if (lws_is_final_fragment(wsi) && !lws_remaining_packet_payload(wsi)) {
            handle_input(p);
            p->rx_len = 0;
        }
        return 0;
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
        on_new_data();
        return 0;
    default:
        return 0;
    }
}

static void on_signal(int sig)
{
    (void)sig;
    atomic_store(&B.stop, 1);
    if (B.ctx) lws_cancel_service(B.ctx);
}

#define WEB_ABOUT                                                                                  \
    "The browser cockpit's bridge: serves the web app (http://ADDRESS:PORT/) and relays one\n"     \
    "car's VEHICLE_STATE, BUSHING_LOADS, TIMING and SIM_STATUS to WebSocket clients as JSON,\n"    \
    "at most --max-rate-hz per channel and client (the newest frame; older ones are dropped).\n"   \
    "With --allow-input the page's keyboard and gamepad drive the car (DRIVER_INPUT) and its\n"    \
    "buttons send START/PAUSE/RESUME/RESET (SIM_CONTROL); without it their input is refused\n"     \
    "and counted."
#define WEB_FOOTER                                                                                 \
    "Listens on 127.0.0.1 only, by default. --address 0.0.0.0 (or another interface's address)\n"  \
    "lets other machines watch and, with --allow-input, drive: there is no login on the page,\n"   \
    "so do that only on a network you trust (docs/security.md). Exit status: 0 after SIGINT,\n"    \
    "SIGTERM or --wall-time, 1 when it cannot start (port taken, LCM), 2 usage (also a bad\n"      \
    "--key or --track file)."

int main(int argc, char **argv)
{
    const char *url = NULL, *prefix = RB_CLIENT_DEFAULT_PREFIX, *address = "127.0.0.1";
    const char *key = NULL, *track = NULL, *web_dir = RB_WEB_DIR, *road = NULL, *scenario = NULL;
    double road_step = 1.0;
    int port = 8765, max_clients = 16, allow_input = 0;
    double max_rate = 60, wall_time = 0;
    const rb_opt opts[] = {
        RB_STR("lcm-url", 0, &url, "URL", "LCM URL (default: LCM's own default)"),
        RB_CALL("prefix", 0, &prefix, "P", "channel prefix (default \"CAR1.\", the server's)",
                rb_client_prefix),
        RB_INT("port", 0, &port, "N", "HTTP and WebSocket port, 1..65535 (default 8765)", 1, 65535),
        RB_STR("address", 0, &address, "ADDR",
               "listen on this address (default 127.0.0.1; see the warning below)"),
        RB_POSNUM("max-rate-hz", 0, &max_rate, "HZ",
                  "frames per channel and client, at most (default 60)", 1000),
        RB_INT("max-clients", 0, &max_clients, "N",
               "WebSocket clients at once, 1..256 (default 16)", 1, 256),
        RB_FLAG("allow-input", 0, &allow_input,
                "relay the page's driver input and run commands to the server"),
        RB_STR("key", 0, &key, "FILE",
               "sign every DRIVER_INPUT and SIM_CONTROL with this shared key (docs/security.md)"),
        RB_STR("track", 0, &track, "FILE",
               "a track file (config/tracks/*.yaml) sent to the page: its cones"),
        RB_STR(
            "road", 0, &road, "FILE",
            "the road drawn in the page: OpenDRIVE (.xodr) or a road file (config/roads/*.yaml)"),
        RB_STR("scenario", 0, &scenario, "FILE",
               "draw this scenario's road (its road: file) unless --road is given"),
        RB_NUM("road-step", 0, &road_step, "M",
               "OpenDRIVE roads sampled every M metres along s (default 1)", 0.05, 100),
        RB_STR("web-dir", 0, &web_dir, "DIR", "the web app's files (default: the build's)"),
        RB_NUM("wall-time", 0, &wall_time, "S", "exit after S wall seconds (default 0: never)", 0,
               1e6),
        RB_OPT_END};
    const rb_opt_prog prog = {"rtbush-web", "[options]", WEB_ABOUT, WEB_FOOTER, 0, 0, NULL, NULL};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);

    static rb_auth_signer signer;
    if (key) {
        if (!allow_input)
            return RB_OPT_EXIT(
                rb_opt_usage_error(&prog, "--key signs input: it needs --allow-input"));
        rb_error e = {0};
        if (rb_auth_signer_open(&signer, key, &e)) {
            fprintf(stderr, "rtbush-web: %s\n", e.msg);
            return RB_EXIT_USAGE; /* a bad file named on the command line (docs/cli.md) */
        }
        B.signer = &signer;
    }
    struct stat st;
    char index[4096];
    snprintf(index, sizeof index, "%s/index.html", web_dir);
    if (stat(index, &st) != 0)
        fprintf(stderr, "rtbush-web: warning: %s: %s (the web app is not built: WebSocket only)\n",
                index, strerror(errno));
    if (load_track(track)) return RB_EXIT_USAGE;
    static rb_scenario sc;
    if (!road && scenario) {
        rb_error e = {0};
        char eb[1024];
        if (rb_scenario_load(scenario, &sc, &e)) {
            fprintf(stderr, "rtbush-web: %s\n", rb_error_str(&e, eb, sizeof eb));
            return RB_EXIT_USAGE;
        }
        if (sc.road[0]) road = sc.road;
    }
    if (road) {
        rb_error e = {0};
        char eb[1024];
        B.road_json = rbw_road_mesh(road, road_step, &B.road_len, &e);
        if (!B.road_json) {
            fprintf(stderr, "rtbush-web: %s\n", rb_error_str(&e, eb, sizeof eb));
            return RB_EXIT_USAGE;
        }
    }

    B.prefix = prefix;
    B.allow_input = allow_input;
    B.period_ns = (int64_t)(1e9 / max_rate);
    B.max_clients = max_clients;
    B.txpool = calloc((size_t)max_clients, LWS_PRE + RBW_FRAME_MAX);
    B.clients = calloc((size_t)max_clients, sizeof *B.clients);
    if (!B.txpool || !B.clients) return RB_EXIT_FAIL;
    for (int i = 0; i < NCH; i++)
        pthread_mutex_init(&B.slots[i].mu, NULL);
    snprintf(B.ch_in, sizeof B.ch_in, "%sDRIVER_INPUT", prefix);
    snprintf(B.ch_ctl, sizeof B.ch_ctl, "%sSIM_CONTROL", prefix);

    B.sub = lcm_create(url);
    B.pub = lcm_create(url);
    if (!B.sub || !B.pub) {
        fprintf(stderr, "rtbush-web: lcm_create(%s) failed\n", url ? url : "default");
        return RB_EXIT_FAIL;
    }
    lcm_subscription_t *subs[NCH];
    for (int i = 0; i < NCH; i++) {
        char ch[160];
        snprintf(ch, sizeof ch, "%s%s", prefix, ch_suffix[i]);
        subs[i] = lcm_subscribe(B.sub, ch, on_raw, (void *)(intptr_t)i);
    }

    lws_set_log_level(LLL_ERR, NULL);
    static const struct lws_protocols protocols[] = {
        {"http", cb_http, sizeof(http_pss), 0, 0, NULL, 0},
        /* tx_packet_size: lws_issue_raw hands the socket at most this (or, when 0, the
         * protocol's rx_buffer_size, our 64 bytes) + LWS_PRE + 4 bytes per write and buffers the
         * rest of the frame with an allocation: a whole frame and its header in one send */
        {"rtbush", cb_ws, sizeof(pss), RX_MAX, 0, NULL, RBW_FRAME_MAX + 16},
        {NULL, NULL, 0, 0, 0, NULL, 0}};
    static struct lws_http_mount mount;
    mount.mountpoint = "/";
    mount.mountpoint_len = 1;
    mount.origin = web_dir;
    mount.def = "index.html";
    mount.origin_protocol = LWSMPRO_FILE;
    static struct lws_http_mount mount_road; /* /road.json: cb_http (the longer mountpoint) */
    mount_road.mountpoint = "/road.json";
    mount_road.mountpoint_len = 10;
    mount_road.origin = "http";
    mount_road.origin_protocol = LWSMPRO_CALLBACK;
    mount_road.mount_next = &mount;
    struct lws_context_creation_info info;
    memset(&info, 0, sizeof info);
    info.port = port;
    info.iface = address;
    info.protocols = protocols;
    info.mounts = &mount_road;
    info.options = LWS_SERVER_OPTION_DISABLE_IPV6;
    /* the service buffer holds a whole frame: lws_write of a longer one sends a part and keeps
     * the rest in a buffer it allocates */
    info.pt_serv_buf_size = LWS_PRE + RBW_FRAME_MAX + 1024;
    info.gid = -1;
    info.uid = -1;
    B.ctx = lws_create_context(&info);
    if (!B.ctx) {
        fprintf(stderr, "rtbush-web: cannot listen on %s:%d (in use, or no such address)\n",
                address, port);
        return RB_EXIT_FAIL;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);
    pthread_t th;
    if (pthread_create(&th, NULL, lcm_thread, NULL)) return RB_EXIT_FAIL;
    fprintf(stderr, "rtbush-web: http://%s:%d/ (prefix \"%s\", input %s%s, %g Hz per client)\n",
            address, port, prefix, allow_input ? "allowed" : "refused", B.signer ? ", signed" : "",
            max_rate);
    int64_t end = wall_time > 0 ? mono_ns() + (int64_t)(wall_time * 1e9) : INT64_MAX;
    while (!atomic_load(&B.stop) && mono_ns() < end)
        if (lws_service(B.ctx, 0) < 0) break;
    atomic_store(&B.stop, 1);
    pthread_join(th, NULL);
    for (int i = 0; i < B.max_clients; i++)
        if (B.clients[i]) B.dropped_total += B.clients[i]->dropped;
    lws_context_destroy(B.ctx);
    fprintf(stderr,
            "rtbush-web: {\"connections\":%" PRId64 ",\"refused_clients\":%" PRId64
            ",\"refused_origin\":%" PRId64 ",\"sent\":%" PRId64 ",\"dropped\":%" PRId64
            ",\"dropped_slow\":%" PRId64 ",\"input_accepted\":%" PRId64
            ",\"input_refused\":%" PRId64 ",\"input_busy\":%" PRId64 ",\"input_oversized\":%" PRId64
            ",\"input_text\":%" PRId64 ",\"input_length\":%" PRId64 ",\"input_type\":%" PRId64
            ",\"input_nonfinite\":%" PRId64 ",\"input_range\":%" PRId64
            ",\"publish_failed\":%" PRId64 ",\"lcm_received\":[%lld,%lld,%lld,%lld]"
            ",\"lcm_undecodable\":[%lld,%lld,%lld,%lld],\"frame_too_large\":%lld}\n",
            B.connections, B.refused_clients, B.refused_origin, B.sent_total, B.dropped_total,
            B.dropped_slow_total, B.input_accepted, B.input_refused, B.input_busy,
            B.input_oversized, B.input_text, B.input_invalid[RBW_IN_LENGTH],
            B.input_invalid[RBW_IN_TYPE], B.input_invalid[RBW_IN_NONFINITE],
            B.input_invalid[RBW_IN_RANGE], B.publish_failed, (long long)B.lcm_received[0],
            (long long)B.lcm_received[1], (long long)B.lcm_received[2],
            (long long)B.lcm_received[3], (long long)B.lcm_undecodable[0],
            (long long)B.lcm_undecodable[1], (long long)B.lcm_undecodable[2],
            (long long)B.lcm_undecodable[3], (long long)B.lcm_toolarge);
    for (int i = 0; i < NCH; i++)
        if (subs[i]) lcm_unsubscribe(B.sub, subs[i]);
    lcm_destroy(B.sub);
    lcm_destroy(B.pub);
    if (B.signer) rb_auth_signer_close(B.signer);
    free(B.txpool);
    free(B.clients);
    free(B.track_json);
    free(B.road_json);
    return RB_EXIT_OK;
}

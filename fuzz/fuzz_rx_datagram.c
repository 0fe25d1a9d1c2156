/* fuzz_rx_datagram.c: the server's reading of LCM's udpm framing (rb_rx_parse_datagram,
 * server/app/rx.c), the first code every datagram on the bus meets.
 *
 * The input is one datagram; its first byte says whether the read truncated it (bit 0), the
 * rest is the datagram. Checked: an accepted datagram has an LCM magic, its channel starts at
 * the header's end (8 bytes "LC02", 20 "LC03"), is NUL-terminated inside the datagram and at
 * most RB_RX_CHANNEL_MAX long; a whole message is "LC02" not truncated, and header, channel,
 * NUL and payload add up to the datagram; a fragment is fragment 0 and carries no payload. A
 * rejected datagram is one of: shorter than a header, no LCM magic, a later fragment, no
 * channel end within RB_RX_CHANNEL_MAX + 1 bytes; recomputed here independently.
 */
#include <stdint.h>
#include <string.h>

#include "fuzz_util.h"
#include "rb_rx.h"

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    int truncated = data[0] & 1;
    const uint8_t *p = data + 1;
    size_t n = size - 1;
    rb_rx_datagram d;
    memset(&d, 0xa5, sizeof d);
    int ok = rb_rx_parse_datagram(p, n, truncated, &d);

    /* the expectation, from LCM's header layout */
    int expect = 0;
    size_t hdr = 0;
    if (n >= 8 && be32(p) == 0x4c433032u) hdr = 8;
    if (n >= 20 && be32(p) == 0x4c433033u && p[16] == 0 && p[17] == 0) hdr = 20;
    if (hdr) {
        size_t len = 0;
        while (hdr + len < n && p[hdr + len] && len <= RB_RX_CHANNEL_MAX) len++;
        expect = hdr + len < n && p[hdr + len] == 0 && len <= RB_RX_CHANNEL_MAX;
    }
    FUZZ_CHECK(ok == expect);
    if (!ok) return 0;

    FUZZ_CHECK((const uint8_t *)d.channel == p + hdr);
    size_t len = strlen(d.channel);
    FUZZ_CHECK(len <= RB_RX_CHANNEL_MAX && hdr + len < n);
    FUZZ_CHECK(d.whole == (hdr == 8 && !truncated));
    FUZZ_CHECK(d.data == p + hdr + len + 1);
    if (d.whole)
        FUZZ_CHECK(hdr + len + 1 + d.size == n);
    else
        FUZZ_CHECK(d.size == 0);
    return 0;
}

/* The simulator's number format: "%.17g" (every double written round-trips exactly).
 *
 * glibc converts each number with multi-precision arithmetic; that was half the time of a
 * simulation writing its CSV.  Here a double a = m 2^e2 (m < 2^53) of magnitude in
 * [1e-6, 1e17) is scaled exactly: m 10^k (k <= 22) is below 2^127, so one unsigned 128-bit
 * product and shift give q = a 10^k rounded half to even, 17 digits.  The text follows
 * C99 7.19.6.1 for %g with precision 17 and no '#' flag: style f when -4 <= X < 17 (X
 * the decimal exponent after rounding), style e otherwise, trailing zeros removed. */
#include "wmr_fmt.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static int fallback(char *buf, double v)
{
    return snprintf(buf, WMR_FMT_G17_SIZE, "%.17g", v);
}

#if defined(__SIZEOF_INT128__)
__extension__ typedef unsigned __int128 u128;

static const uint64_t P10[20] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
    100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
    10000000000000ULL, 100000000000000ULL, 1000000000000000ULL, 10000000000000000ULL,
    100000000000000000ULL, 1000000000000000000ULL, 10000000000000000000ULL};

/* q = m 2^e2 10^k rounded half to even, for 0 <= k <= 22; 0 when it needs more than 64
 * bits or the shift is out of range. */
static uint64_t scaled(uint64_t m, int e2, int k)
{
    u128 p = k < 20 ? (u128)P10[k] : (u128)P10[19] * P10[k - 19];
    u128 n = (u128)m * p, q, r, half;
    int s;
    if (e2 >= 0) {
        if (e2 > 8) return 0;
        n <<= e2;
        return (n >> 64) ? 0 : (uint64_t)n;
    }
    s = -e2;
    if (s > 120) return 0;
    q = n >> s;
    r = n - (q << s);
    half = (u128)1 << (s - 1);
    if (r > half || (r == half && (q & 1u))) q++;
    return (q >> 64) ? 0 : (uint64_t)q;
}

int wmr_fmt_g17(char *buf, double v)
{
    static const uint64_t LO = 10000000000000000ULL, HI = 100000000000000000ULL;
    uint64_t bits, m = 0, q = 0;
    int neg, be, e2, X, tries, i, n, first, last;
    char d[17];
    char *p = buf;
    double a;
    memcpy(&bits, &v, sizeof bits);
    neg = (int)(bits >> 63);
    be = (int)((bits >> 52) & 0x7ff);
    if (be == 0 && (bits << 1) == 0) {
        if (neg) *p++ = '-';
        *p++ = '0';
        *p = '\0';
        return (int)(p - buf);
    }
    a = fabs(v);
    if (be == 0 || be == 0x7ff || !(a >= 1e-6 && a < 1e17)) return fallback(buf, v);
    m = (bits & ((1ULL << 52) - 1)) | (1ULL << 52);
    e2 = be - 1075;
    X = (int)floor(log10(a));
    for (tries = 0;; tries++) {
        if (tries > 3 || X < -6 || X > 16) return fallback(buf, v);
        q = scaled(m, e2, 16 - X);
        if (q == 0) return fallback(buf, v);
        if (q >= HI) X++;
        else if (q < LO) X--;
        else break;
    }
    if (q == LO) {                      /* 10^16 also when a 10^(16-X) < 10^16 rounds up: */
        uint64_t q1;                    /* the exponent is X - 1 when its digits fit */
        if (X - 1 < -6) return fallback(buf, v);
        q1 = scaled(m, e2, 17 - X);
        if (q1 == 0) return fallback(buf, v);
        if (q1 < HI) {
            X--;
            q = q1;
        }
    }
    for (i = 16; i >= 0; i--) {
        d[i] = (char)('0' + (int)(q % 10u));
        q /= 10u;
    }
    for (last = 16; last > 0 && d[last] == '0'; last--) {
    }
    if (neg) *p++ = '-';
    if (X >= -4) {                      /* style f, 16 - X decimals */
        if (X >= 0) {
            for (i = 0; i <= X; i++) *p++ = d[i];
            first = X + 1;
        } else {
            *p++ = '0';
            *p++ = '.';
            for (i = 0; i < -X - 1; i++) *p++ = '0';
            first = 0;
        }
        if (last >= first) {
            if (X >= 0) *p++ = '.';
            for (i = first; i <= last; i++) *p++ = d[i];
        }
    } else {                            /* style e: X = -5 or -6 */
        *p++ = d[0];
        if (last >= 1) {
            *p++ = '.';
            for (i = 1; i <= last; i++) *p++ = d[i];
        }
        n = -X;
        *p++ = 'e';
        *p++ = '-';
        *p++ = (char)('0' + n / 10);
        *p++ = (char)('0' + n % 10);
    }
    *p = '\0';
    return (int)(p - buf);
}
#else
int wmr_fmt_g17(char *buf, double v)
{
    return fallback(buf, v);
}
#endif

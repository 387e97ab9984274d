/* wmr_fmt_g17 against the C library's snprintf("%.17g"): every value gives the same text.
 * Usage: fmt_g17_check N SEED; prints "<checked> <mismatches>" and the first mismatches,
 * exits 1 on any. */
#include "wmr_fmt.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t state;
static long checked, bad;

static uint64_t next(void)
{
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
}

static double unit(void) { return (double)(next() >> 11) / 9007199254740992.0; }

static void check(double v)
{
    char a[WMR_FMT_G17_SIZE], b[64];
    int la = wmr_fmt_g17(a, v), lb = snprintf(b, sizeof b, "%.17g", v);
    checked++;
    if (la != lb || strcmp(a, b) != 0) {
        if (bad < 10) printf("mismatch: %s (%d) for %s (%d)\n", a, la, b, lb);
        bad++;
    }
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 100000, i;
    int k;
    state = argc > 2 ? strtoull(argv[2], NULL, 10) | 1u : 88172645463325252ULL;
    for (i = 0; i < n; i++) {           /* any bit pattern: NaN, Inf, subnormals too */
        uint64_t bits = next();
        double v;
        memcpy(&v, &bits, sizeof v);
        check(v);
    }
    for (i = 0; i < n; i++)             /* log-uniform over the fast range and past it */
        check((next() & 1u ? -1.0 : 1.0) * pow(10.0, -8.0 + 27.0 * unit()));
    for (i = 0; i < n; i++) {           /* exact ties at the 17th digit (x.25, x.75) */
        double base = (double)(1000000000000000ULL + next() % 1251799813685248ULL);
        check(base + 0.25);
        check(base + 0.75);
        check(base + 0.5);
    }
    for (k = -30; k <= 30; k++) {       /* the powers of ten and their neighbours */
        double p = pow(10.0, k);
        check(p);
        check(-p);
        check(nextafter(p, 0.0));
        check(nextafter(p, INFINITY));
    }
    check(0.0);
    check(-0.0);
    check(INFINITY);
    check(-INFINITY);
    check(NAN);
    check(5e-324);
    check(2.2250738585072014e-308);
    check(1.7976931348623157e308);
    check(0.1);
    check(1.0 / 3.0);
    check(2.5e-5);
    check(99999999999999999.0);
    printf("%ld %ld\n", checked, bad);
    return bad != 0;
}

/* The simulator's number format: the text of printf("%.17g", v), written faster. */
#ifndef WMR_FMT_H
#define WMR_FMT_H

/* Room for any "%.17g" conversion of a double plus the terminating NUL. */
#define WMR_FMT_G17_SIZE 32

/* Write to buf (at least WMR_FMT_G17_SIZE chars) exactly what snprintf(buf, n, "%.17g", v)
 * writes under the default rounding mode, and return its length.  Finite doubles of
 * magnitude in [1e-6, 1e17) (and zeros) are converted with exact 128-bit integer
 * arithmetic (17 significant digits, rounded half to even as glibc does); every other
 * value, and every value on a compiler without unsigned __int128, goes to snprintf. */
int wmr_fmt_g17(char *buf, double v);

#endif

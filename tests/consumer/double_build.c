/* The double build through the consumer's link line: z = T(x) and back, x = T^-1(z).
 * Prints "roundtrip <max abs error>" and exits non-zero on a bad status. */
#include <math.h>
#include <stdio.h>

#include "wmr.h"

int main(void)
{
  const double p[WMR_NP] = {0.05, 0.135, 4.0, 2.5, 0.05};
  const double x[WMR_NX] = {0.3, -0.7, 0.6458, 1.5, -0.5};
  double z[WMR_NZ], back[WMR_NX], err = 0.0;
  int i;
  if (wmr_T(x, p, z) != WMR_OK || wmr_Tinv(z, p, back) != WMR_OK) {
    return 1;
  }
  for (i = 0; i < WMR_NX; ++i) {
    err = fmax(err, fabs(back[i] - x[i]));
  }
  printf("roundtrip %.3g\n", err);
  return 0;
}

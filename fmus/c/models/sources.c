/* C models of blocks/sources.py: constant, step, ramp, sine, table. y = value(t);
 * initialize sets value(t0), do_step sets value(t + h). */
#include <math.h>
#include "cf_model.h"

static size_t no_work(const cf_node *n) { (void)n; return 0; }

static int finite_params(cf_node *n) {
    for (int i = 0; n->type->params[i]; i++)
        if (!isfinite(CF_P(n, i)))
            return cf_fail(n, "parameter '%s' must be finite, got %g", n->type->params[i], CF_P(n, i));
    return 0;
}

#define SOURCE(NAME, VALUE_EXPR, SETUP)                                                        \
    static double NAME##_value(const cf_node *n, double t) { (void)t; return VALUE_EXPR; }      \
    static void NAME##_init(cf_node *n, double t0) { n->y[0] = NAME##_value(n, t0); }          \
    static int NAME##_step(cf_node *n, double t, double h) { n->y[0] = NAME##_value(n, t + h); return 0; } \
    const cf_type cf_type_##NAME = {#NAME, NAME##_params, no_work, SETUP, NAME##_init, NULL, NAME##_step};

/* constant: y = value */
static const char *const constant_params[] = {"value", NULL};
SOURCE(constant, CF_P(n, 0), finite_params)

/* step: y = before (t < t_step), after (t >= t_step) */
static const char *const step_params[] = {"t_step", "before", "after", NULL};
SOURCE(step, (t < CF_P(n, 0) ? CF_P(n, 1) : CF_P(n, 2)), finite_params)

/* ramp: y = offset + slope (t - t_start) for t > t_start, else offset */
static const char *const ramp_params[] = {"t_start", "slope", "offset", NULL};
SOURCE(ramp, (t > CF_P(n, 0) ? CF_P(n, 2) + CF_P(n, 1) * (t - CF_P(n, 0)) : CF_P(n, 2)), finite_params)

/* sine: y = offset + amplitude sin(2 pi frequency t + phase) */
static const char *const sine_params[] = {"amplitude", "frequency", "phase", "offset", NULL};
SOURCE(sine, (CF_P(n, 3) + CF_P(n, 0) * sin((2.0 * M_PI * CF_P(n, 1)) * t + CF_P(n, 2))), finite_params)

/* table: linear interpolation in (times, values), first/last value held outside */
static const char *const table_params[] = {"times", "values", NULL};
static int table_setup(cf_node *n) {
    const int m = CF_PLEN(n, 0);
    if (m < 1 || CF_PLEN(n, 1) != m) return cf_fail(n, "times and values must have the same non-zero length");
    for (int i = 1; i < m; i++)
        if (CF_PA(n, 0)[i] < CF_PA(n, 0)[i - 1]) return cf_fail(n, "times must not decrease");
    return 0;
}
static int bisect_right(const double *a, int m, double t) {
    int lo = 0, hi = m;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (t < a[mid]) hi = mid; else lo = mid + 1;
    }
    return lo;
}
static double table_value(const cf_node *n, double t) {
    const double *ts = CF_PA(n, 0), *vs = CF_PA(n, 1);
    const int m = CF_PLEN(n, 0);
    if (t <= ts[0]) return t < ts[0] ? vs[0] : vs[bisect_right(ts, m, t) - 1];
    if (t >= ts[m - 1]) return vs[m - 1];
    const int k = bisect_right(ts, m, t) - 1;
    const double t0 = ts[k], t1 = ts[k + 1];
    return vs[k] + (vs[k + 1] - vs[k]) * (t - t0) / (t1 - t0);
}
static void table_init(cf_node *n, double t0) { n->y[0] = table_value(n, t0); }
static int table_step(cf_node *n, double t, double h) { n->y[0] = table_value(n, t + h); return 0; }
const cf_type cf_type_table = {"table", table_params, no_work, table_setup, table_init, NULL, table_step};

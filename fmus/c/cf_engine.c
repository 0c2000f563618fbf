/* The in-process compiled engine: the core's fixed-step master (cf_core.c, the same code the
 * whole-diagram FMU steps with) driven from Python through ctypes, without the FMI layer.
 *
 * This file includes cf_core.c, so that its master (prepare, master_step, propagate) is used
 * as it is rather than copied; a library of the engine is built from this file instead of
 * cf_core.c, with cf_linalg.c, the C models and the generated cf_config.c.
 *
 * One library serves a diagram's structure (node types, wiring, array lengths, strings):
 * cfe_set_node writes each run's parameter values, so a parameter study compiles once.
 *
 * cfe_run steps k -> kend on the grid t_k = t0 + k h (the Python master's times, computed
 * the same way) and writes a row (t, recorded values) every `every` steps into the caller's
 * buffer: no Python call per step. It stops at the first step after which an output is
 * not finite, or at a failing model, and says which with *status. cfe_exchange is one call
 * of a compiled part of a diagram stepped by the Python master (beside FMU nodes): inputs
 * in, initialise / step / refresh, outputs out. cf_explicit.c (included at the end) is the
 * second strategy: the explicit coupling (extrapolated inputs, node rates), cfx_run.
 */
#include "cf_core.c"

#define CFE_API __attribute__((visibility("default")))
#define CFE_MSG 1200

/* status of cfe_run / cfe_exchange */
enum { CFE_OK = 0, CFE_NON_FINITE = 1, CFE_FAILED = 2 };
/* what cfe_exchange does between copying the inputs in and the outputs out */
enum { CFE_INIT = 0, CFE_STEP = 1, CFE_OUTPUTS = 2 };

static void cfe_log(void *inst, int status, const char *category, const char *message) {
    (void)category;
    cf_instance *c = inst;
    if (status >= ST_ERROR) {
        strncpy((char *)c->env, message, CFE_MSG - 1);
        ((char *)c->env)[CFE_MSG - 1] = 0;
    }
}

CFE_API cf_instance *cfe_new(void) {
    char *msg = calloc(CFE_MSG, 1);
    if (!msg) return NULL;
    cf_instance *c = cf_new("engine", msg, NULL, cfe_log, 0);
    if (!c) free(msg);
    return c;
}

CFE_API void cfe_free(cf_instance *c) {
    if (!c) return;
    free(c->env);
    cf_free(c);
}

CFE_API int cfe_nnodes(void) { return CF_NNODES; }
CFE_API const char *cfe_message(const cf_instance *c) { return (const char *)c->env; }

/* A node's parameter values (in the packing of cf_config.c), input and output start values
 * for this run, so that one library serves every parameter value of a diagram's structure.
 * 0, or -1 when these values need another memory layout than the library was built with. */
CFE_API int cfe_set_node(cf_instance *c, int node, int nvalues, const double *values, int nu, const double *u0,
                         int ny, const double *y0) {
    cf_node *n = &c->nodes[node];
    const cf_node_def *d = &CF_NODES[node];
    if (nvalues != d->nvalues || nu != d->nu || ny != d->ny) return -1;
    memcpy(n->p, values, (size_t)d->nvalues * sizeof(double));
    memcpy(n->u, u0, (size_t)d->nu * sizeof(double));
    memcpy(n->y, y0, (size_t)d->ny * sizeof(double));
    const double *end = node + 1 < CF_NNODES ? c->nodes[node + 1].w : c->mem + c->nmem;
    return n->type->work_size(n) == (size_t)(end - n->w) ? 0 : -1;
}

/* any output of any node not finite */
static int non_finite(const cf_instance *c) {
    for (int i = 0; i < CF_NNODES; i++)
        for (int j = 0; j < c->nodes[i].ny; j++)
            if (!isfinite(c->nodes[i].y[j])) return 1;
    return 0;
}

/* Setup, initial state and outputs at t0 as crawlerfeed.master._initialize (the core's
 * prepare): call after the held inputs are written. 0, or CFE_FAILED with a message. */
CFE_API int cfe_init(cf_instance *c, double t0) {
    ((char *)c->env)[0] = 0;
    if (cf_enter_init(c, t0) || cf_exit_init(c)) return CFE_FAILED;
    return CFE_OK;
}

static int classify(cf_instance *c, int st) {
    if (st == ST_OK) return CFE_OK;
    return non_finite(c) ? CFE_NON_FINITE : CFE_FAILED;
}

/* values[r]: input (kind 0) or output (kind 1) index[r] of node node[r] */
static void read_ports(const cf_instance *c, int count, const int *node, const int *kind, const int *index,
                       double *values) {
    for (int r = 0; r < count; r++) {
        const cf_node *n = &c->nodes[node[r]];
        values[r] = kind[r] ? n->y[index[r]] : n->u[index[r]];
    }
}

/* the current values of recorded ports (see read_ports), e.g. the row at t0 */
CFE_API void cfe_read(const cf_instance *c, int count, const int *node, const int *kind, const int *index,
                      double *values) {
    read_ports(c, count, node, kind, index, values);
}

/* one base step of a way of stepping (the plain master, or cf_explicit.c's coupling) */
typedef int (*cfe_stepper)(void *ctx, long k, double t, double h);

static int plain_step(void *ctx, long k, double t, double h) {
    (void)k;
    return master_step(ctx, t, h);
}

/* The loop of cfe_run with `step` taking each step (ctx: its state); shared by the strategies. */
static long run_rows(cf_instance *c, cfe_stepper step, void *ctx, long k, long kend, long every, double t0,
                     double h, int nrec, const int *rnode, const int *rkind, const int *rindex, double *rows,
                     long *nrows, int *status) {
    long n = *nrows;
    *status = CFE_OK;
    while (k < kend) {
        const double t = t0 + (double)k * h;
        int st = step(ctx, k, t, h);
        if (st != ST_OK) { *status = classify(c, st); break; }
        k++;
        if (k % every == 0) {
            double *row = rows + n++ * (nrec + 1);
            row[0] = t0 + (double)k * h;
            read_ports(c, nrec, rnode, rkind, rindex, row + 1);
        }
    }
    c->time = t0 + (double)k * h;
    *nrows = n;
    return k;
}

/* Steps from k to kend (t_k = t0 + k h); a row every `every` steps at rows + *nrows (nrec + 1
 * doubles each: time, then node input (rkind 0) or output (1) rindex of node rnode).
 * Returns the steps done: kend, or the step during which the run stopped (*status). */
CFE_API long cfe_run(cf_instance *c, long k, long kend, long every, double t0, double h, int nrec,
                     const int *rnode, const int *rkind, const int *rindex, double *rows, long *nrows,
                     int *status) {
    return run_rows(c, plain_step, c, k, kend, every, t0, h, nrec, rnode, rkind, rindex, rows, nrows, status);
}

/* One call of a compiled part stepped by the Python master: the part's inputs (node inputs
 * fed from outside it) are written, then `what` (CFE_INIT at t, CFE_STEP t -> t + h, or
 * CFE_OUTPUTS: the feedthrough outputs at t), then the part's outputs are read. A
 * non-finite output is CFE_NON_FINITE (the master's row check reports it); a model that
 * fails is CFE_FAILED with a message. */
CFE_API int cfe_exchange(cf_instance *c, int what, double t, double h,
                         int nin, const int *in_node, const int *in_index, double *in_values,
                         int nout, const int *out_node, const int *out_kind, const int *out_index,
                         double *out_values) {
    int st = CFE_OK;
    for (int r = 0; r < nin; r++) c->nodes[in_node[r]].u[in_index[r]] = in_values[r];
    if (what == CFE_INIT) st = cfe_init(c, t);
    else if (what == CFE_STEP) st = classify(c, master_step(c, t, h));
    else propagate(c, t);
    read_ports(c, nout, out_node, out_kind, out_index, out_values);
    return st;
}

/* the explicit coupling (extrapolated inputs, node rates) as a second strategy of the engine */
#include "cf_explicit.c"

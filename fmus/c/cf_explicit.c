/* The explicit coupling of crawlerfeed/coupling/explicit.py as a C strategy of the compiled
 * engine: one Gauss-Seidel or Jacobi pass per base step h, inputs extrapolated, nodes at
 * their own rates, the same arithmetic in the same order as the Python strategy (so the two
 * agree to the bit, compiled with -ffp-contract=off). Included by cf_engine.c.
 *
 * Extrapolation (crawlerfeed/coupling/extrapolation.py). A link of order q from node s to
 * node d holds over d's step [k, k + m_d] (base steps) the mean of the polynomial p through
 * the source's last min(q + 1, published) values y_j at times T_j:
 *
 *     u_held = 1/L integral_0^L p dx = sum_j w_j y_j,   nodes s_j = T_j - k,  L = m_d
 *     w_j = (B_j(0) + 4 B_j(L/2) + B_j(L)) / 6           (Simpson: exact for degree <= 3)
 *     B_j(x) = prod_{i != j} (x - s_i) / (s_j - s_i)     (the Lagrange basis)
 *
 * and at a point (L = 0, the refresh of a feedthrough node at its step end) w_j = B_j(0).
 * Order 0 is the source's current output. Across rates with rate_transition: hold the
 * caller gives order 0.
 *
 * Gauss-Seidel: nodes in execution order; a node of rate m steps at k = 0 mod m over m h,
 * its inputs held as above; a direct-feedthrough node with an extrapolated input is then
 * refreshed with the inputs' values at k + m (`refresh`); its outputs are published at
 * k + m. Jacobi: every active node's inputs first, then all step, all publish, then the
 * feedthrough nodes of rate 1 (or `refresh`) are refreshed in order with the inputs at
 * k + m and their published values replaced.
 */

#define CFX_DEPTH 3   /* values kept per node: order 2 needs three */

typedef struct {                   /* the weights of the last offsets and length asked for */
    int nkey;
    long key[CFX_DEPTH + 1];
    double w[CFX_DEPTH];
} cfx_memo;

typedef struct {
    int src, port, input, order;
    cfx_memo memo[2];              /* [0] the held mean (L > 0), [1] the point value (L = 0) */
} cfx_link;

typedef struct {
    cf_instance *c;
    int jacobi;
    cfx_link *links;               /* node i's input links: links[start[i] .. start[i + 1]) */
    int *start, *rate, *refresh, *feedthrough;
    long *htime;                   /* node i's publication times, newest first: htime[i * DEPTH + j] */
    int *hcount;
    double *hy;                    /* ... and outputs: hy + hoff[i] + j * ny */
    size_t *hoff;
} cfx;

/* B_j(x), in the order of crawlerfeed.coupling.extrapolation.basis */
static double cfx_basis(const double *s, int n, int j, double x) {
    double v = 1.0;
    for (int i = 0; i < n; i++)
        if (i != j) v *= (x - s[i]) / (s[j] - s[i]);
    return v;
}

/* the weights for the nodes s_j = d[j] (j < n) over [0, len] into w (extrapolation.weights) */
static void cfx_weights(const long *d, int n, long len, double *w) {
    double s[CFX_DEPTH];
    for (int j = 0; j < n; j++) s[j] = (double)d[j];
    const double L = (double)len, mid = 0.5 * (0.0 + L);
    for (int j = 0; j < n; j++)
        w[j] = len == 0 ? cfx_basis(s, n, j, 0.0)
                        : (cfx_basis(s, n, j, 0.0) + 4.0 * cfx_basis(s, n, j, mid) + cfx_basis(s, n, j, L)) / 6.0;
}

/* link l's value: the mean over [a, b] (base steps) of its source's polynomial, or the
 * source's output for order 0. The weights depend on the offsets T_j - a and b - a only:
 * remembered per link (the same every step once the histories are full and the rates one). */
static double cfx_value(cfx *x, cfx_link *l, long a, long b) {
    const cf_node *src = &x->c->nodes[l->src];
    if (l->order == 0) return src->y[l->port];
    int n = x->hcount[l->src];
    if (n > l->order + 1) n = l->order + 1;
    const long *T = x->htime + l->src * CFX_DEPTH;
    cfx_memo *m = &l->memo[b == a];
    int same = m->nkey == n && m->key[n] == b - a;
    for (int j = 0; same && j < n; j++) same = m->key[j] == T[j] - a;
    if (!same) {
        for (int j = 0; j < n; j++) m->key[j] = T[j] - a;
        m->key[n] = b - a;
        m->nkey = n;
        cfx_weights(m->key, n, b - a, m->w);
    }
    const double *y = x->hy + x->hoff[l->src];
    double v = 0.0;
    for (int j = 0; j < n; j++) v += m->w[j] * y[j * src->ny + l->port];
    return v;
}

static void cfx_inputs(cfx *x, int i, long a, long b) {
    double *u = x->c->nodes[i].u;
    for (int r = x->start[i]; r < x->start[i + 1]; r++) u[x->links[r].input] = cfx_value(x, &x->links[r], a, b);
}

/* node i publishes its outputs at base step `time` (newest first, CFX_DEPTH kept) */
static void cfx_push(cfx *x, int i, long time) {
    const cf_node *n = &x->c->nodes[i];
    double *y = x->hy + x->hoff[i];
    long *T = x->htime + i * CFX_DEPTH;
    memmove(y + n->ny, y, (size_t)(CFX_DEPTH - 1) * (size_t)n->ny * sizeof(double));
    memmove(T + 1, T, (CFX_DEPTH - 1) * sizeof(long));
    memcpy(y, n->y, (size_t)n->ny * sizeof(double));
    T[0] = time;
    if (x->hcount[i] < CFX_DEPTH) x->hcount[i]++;
}

/* the feedthrough outputs of node i at t from its inputs at base step `time`; ST_ERROR when
 * one is not finite */
static int cfx_refresh(cfx *x, int i, long time, double t) {
    cf_node *n = &x->c->nodes[i];
    cfx_inputs(x, i, time, time);
    if (n->type->outputs) n->type->outputs(n, t);
    for (int j = 0; j < n->ny; j++)
        if (!isfinite(n->y[j])) return ST_ERROR;
    return ST_OK;
}

static int cfx_gauss_seidel(cfx *x, long k, double t, double h) {
    for (int i = 0; i < CF_NNODES; i++) {
        const int m = x->rate[i];
        if (k % m) continue;
        cfx_inputs(x, i, k, k + m);
        if (step_node(x->c, i, t, (double)m * h)) return ST_ERROR;
        if (x->refresh[i] && cfx_refresh(x, i, k + m, t + (double)m * h)) return ST_ERROR;
        cfx_push(x, i, k + m);
    }
    return ST_OK;
}

static int cfx_jacobi(cfx *x, long k, double t, double h) {
    for (int i = 0; i < CF_NNODES; i++)
        if (k % x->rate[i] == 0) cfx_inputs(x, i, k, k + x->rate[i]);
    for (int i = 0; i < CF_NNODES; i++)
        if (k % x->rate[i] == 0 && step_node(x->c, i, t, (double)x->rate[i] * h)) return ST_ERROR;
    for (int i = 0; i < CF_NNODES; i++)
        if (k % x->rate[i] == 0) cfx_push(x, i, k + x->rate[i]);
    for (int i = 0; i < CF_NNODES; i++) {
        const int m = x->rate[i];
        if (k % m || !x->feedthrough[i] || !(m == 1 || x->refresh[i])) continue;
        if (cfx_refresh(x, i, k + m, t + (double)m * h)) return ST_ERROR;
        memcpy(x->hy + x->hoff[i], x->c->nodes[i].y, (size_t)x->c->nodes[i].ny * sizeof(double));
    }
    return ST_OK;
}

CFE_API void cfx_free(cfx *x) {
    if (!x) return;
    free(x->links); free(x->start); free(x->rate); free(x->refresh); free(x->feedthrough);
    free(x->htime); free(x->hcount); free(x->hy); free(x->hoff); free(x);
}

/* The strategy over instance c (nodes in execution order): node i's input links are
 * src/port/input/order[start[i] .. start[i + 1]) in the order Python gathers them; rate,
 * refresh and feedthrough per node. NULL when out of memory. */
CFE_API cfx *cfx_new(cf_instance *c, int jacobi, const int *start, const int *src, const int *port,
                     const int *input, const int *order, const int *rate, const int *refresh, const int *feedthrough) {
    const int N = CF_NNODES, nl = start[N];
    cfx *x = calloc(1, sizeof *x);
    if (!x) return NULL;
    x->c = c; x->jacobi = jacobi;
    x->links = calloc(nl ? (size_t)nl : 1, sizeof *x->links);
    x->start = malloc((size_t)(N + 1) * sizeof(int));
    x->rate = malloc((N ? (size_t)N : 1) * sizeof(int));
    x->refresh = malloc((N ? (size_t)N : 1) * sizeof(int));
    x->feedthrough = malloc((N ? (size_t)N : 1) * sizeof(int));
    x->htime = calloc((N ? (size_t)N : 1) * CFX_DEPTH, sizeof(long));
    x->hcount = calloc(N ? (size_t)N : 1, sizeof(int));
    x->hoff = malloc((size_t)(N + 1) * sizeof(size_t));
    if (!x->links || !x->start || !x->rate || !x->refresh || !x->feedthrough || !x->htime || !x->hcount || !x->hoff) {
        cfx_free(x);
        return NULL;
    }
    x->hoff[0] = 0;
    for (int i = 0; i < N; i++) x->hoff[i + 1] = x->hoff[i] + (size_t)CFX_DEPTH * (size_t)c->nodes[i].ny;
    x->hy = calloc(x->hoff[N] ? x->hoff[N] : 1, sizeof(double));
    if (!x->hy) { cfx_free(x); return NULL; }
    memcpy(x->start, start, (size_t)(N + 1) * sizeof(int));
    memcpy(x->rate, rate, (size_t)N * sizeof(int));
    memcpy(x->refresh, refresh, (size_t)N * sizeof(int));
    memcpy(x->feedthrough, feedthrough, (size_t)N * sizeof(int));
    for (int r = 0; r < nl; r++) {
        x->links[r].src = src[r]; x->links[r].port = port[r]; x->links[r].input = input[r];
        x->links[r].order = order[r];
    }
    return x;
}

/* after cfe_init: every node's outputs at t0 published at base step 0 */
CFE_API void cfx_start(cfx *x) {
    for (int i = 0; i < CF_NNODES; i++) {
        x->hcount[i] = 0;
        cfx_push(x, i, 0);
    }
}

static int cfx_step(void *ctx, long k, double t, double h) {
    cfx *x = ctx;
    return x->jacobi ? cfx_jacobi(x, k, t, h) : cfx_gauss_seidel(x, k, t, h);
}

/* Steps k -> kend (t_k = t0 + k h) with rows as cfe_run; returns the steps done (kend, or
 * the step during which the run stopped, *status saying why). */
CFE_API long cfx_run(cfx *x, long k, long kend, long every, double t0, double h, int nrec, const int *rnode,
                     const int *rkind, const int *rindex, double *rows, long *nrows, int *status) {
    return run_rows(x->c, cfx_step, x, k, kend, every, t0, h, nrec, rnode, rkind, rindex, rows, nrows, status);
}

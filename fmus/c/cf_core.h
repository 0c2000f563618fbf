/* The generic FMU core shared by the FMI 2 and FMI 3 layers: the instance, its memory (one
 * array of doubles holding every node's parameters, inputs, outputs and work memory), the
 * value-reference table and a fixed-step master over the nodes (a single block is a diagram
 * of one node). The diagram itself (nodes, parameters, connections, order, variables) is
 * generated C data in cf_config.c.
 */
#ifndef CF_CORE_H
#define CF_CORE_H

#include <stddef.h>
#include "cf_model.h"

/* CF_INPUT_VIEW: a node input shown as an FMU output (a recorded input port of a diagram) */
enum { CF_TIME = 0, CF_PARAM = 1, CF_INPUT = 2, CF_OUTPUT = 3, CF_CONST = 4, CF_INPUT_VIEW = 5 };
enum { CF_GAUSS_SEIDEL = 0, CF_JACOBI = 1 };

typedef struct {
    const cf_type *type;
    const char *name;
    int np;                    /* number of declared parameters */
    const int *poff, *plen;    /* per parameter: offset into the node's values, count */
    int nvalues;               /* doubles of parameter values */
    const double *values;      /* parameter values in SI (defaults or set at export) */
    const char *const *strings;/* per parameter: string value or NULL */
    int nu, ny;
    const double *u0, *y0;     /* start values of inputs and outputs (constant inputs included) */
} cf_node_def;

typedef struct { int src_node, src_out, dst_node, dst_in; } cf_conn;
typedef struct { int kind, node, index; } cf_var;  /* indexed by value reference */

extern const char CF_MODEL_IDENTIFIER[];
extern const char CF_TOKEN[];
extern const int CF_NNODES;
extern const cf_node_def CF_NODES[];
extern const int CF_ORDER[];          /* step order of the nodes */
extern const int CF_NCONNS;
extern const cf_conn CF_CONNS[];      /* sorted by dst_node */
extern const int CF_NVARS;
extern const cf_var CF_VARS[];
extern const int CF_MASTER;           /* CF_GAUSS_SEIDEL or CF_JACOBI */

typedef void (*cf_log_fn)(void *inst, int status, const char *category, const char *message);

typedef enum { CF_INSTANTIATED, CF_INIT, CF_STEP, CF_TERMINATED, CF_FAILED } cf_mode;

typedef struct cf_instance {
    char *instance_name;
    void *env;                 /* the FMI layer's instance environment */
    void *layer_logger;
    cf_log_fn log;
    int logging_on;
    cf_mode mode;
    double time, start_time;
    double *mem;               /* parameters, inputs, outputs and work of every node */
    size_t nmem;
    int outputs_stale;         /* an input changed since the outputs were computed */
    cf_node *nodes;
    char err[1024];
} cf_instance;

typedef struct { double time; int outputs_stale; double mem[]; } cf_state;

cf_instance *cf_new(const char *instance_name, void *env, void *layer_logger, cf_log_fn log,
                    int logging_on);
void cf_free(cf_instance *c);
int cf_reset(cf_instance *c);
int cf_enter_init(cf_instance *c, double start_time);
int cf_exit_init(cf_instance *c);
int cf_get_real(cf_instance *c, unsigned vr, double *v);
int cf_set_real(cf_instance *c, unsigned vr, double v);
int cf_do_step(cf_instance *c, double t, double h);
size_t cf_state_size(const cf_instance *c);
void cf_state_get(const cf_instance *c, cf_state *s);
void cf_state_set(cf_instance *c, const cf_state *s);
void cf_logf(cf_instance *c, int status, const char *fmt, ...);

#endif

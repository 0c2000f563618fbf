/* The generic FMI 2.0 co-simulation layer over the crawlerfeed core (cf_core.h). */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "cf_core.h"

/* The message goes as the format string (environments that cannot read C varargs, such as
 * Python's ctypes, print it as it is), with '%' doubled so that it formats to itself. */
static void layer_log(void *inst, int status, const char *category, const char *message) {
    cf_instance *c = inst;
    const fmi2CallbackFunctions *cb = c->layer_logger;
    char buf[2400];
    size_t k = 0;
    for (const char *m = message; *m && k + 2 < sizeof buf; m++) {
        if (*m == '%') buf[k++] = '%';
        buf[k++] = *m;
    }
    buf[k] = 0;
    if (cb && cb->logger) cb->logger(c->env, c->instance_name, (fmi2Status)status, category, buf);
}

static void unsupported(void *inst, const char *f) {
    if (inst) cf_logf(inst, fmi2Error, "%s is not supported by this FMU", f);
}
#define cf_unsupported(f) unsupported((void *)c, f)
#define INST ((cf_instance *)c)

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    INST->logging_on = loggingOn;
    return fmi2OK;
}

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || !functions->logger) return NULL;
    /* keep a copy of the callbacks: the environment may not keep them alive */
    fmi2CallbackFunctions *cb = malloc(sizeof *cb);
    if (!cb) return NULL;
    *cb = *functions;
    if (fmuType != fmi2CoSimulation) {
        cb->logger(cb->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                   "this FMU supports co-simulation only");
        free(cb); return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, CF_TOKEN) != 0) {
        cb->logger(cb->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                   "the GUID does not match this FMU's modelDescription.xml");
        free(cb); return NULL;
    }
    cf_instance *inst = cf_new(instanceName, cb->componentEnvironment, cb, layer_log, loggingOn);
    if (!inst) { free(cb); return NULL; }
    return inst;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    free(INST->layer_logger);
    cf_free(INST);
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    INST->start_time = INST->time = startTime;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return (fmi2Status)cf_enter_init(INST, INST->start_time);
}
FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return (fmi2Status)cf_exit_init(INST); }
FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) { INST->mode = CF_TERMINATED; return fmi2OK; }
FMI2_Export fmi2Status fmi2Reset(fmi2Component c) { return (fmi2Status)cf_reset(INST); }

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    for (size_t i = 0; i < nvr; i++)
        if (cf_get_real(INST, vr[i], &value[i])) return fmi2Error;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    for (size_t i = 0; i < nvr; i++)
        if (cf_set_real(INST, vr[i], value[i])) return fmi2Error;
    return fmi2OK;
}
static fmi2Status no_vars(fmi2Component c, size_t nvr, const char *what) {
    if (nvr == 0) return fmi2OK;
    cf_logf(INST, fmi2Error, "this FMU has no %s variables", what);
    return fmi2Error;
}
FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr; (void)value; return no_vars(c, nvr, "Integer");
}
FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr; (void)value; return no_vars(c, nvr, "Boolean");
}
FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr; (void)value; return no_vars(c, nvr, "String");
}
FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr; (void)value; return no_vars(c, nvr, "Integer");
}
FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr; (void)value; return no_vars(c, nvr, "Boolean");
}
FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr; (void)value; return no_vars(c, nvr, "String");
}

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    if (!*FMUstate) *FMUstate = malloc(cf_state_size(INST));
    if (!*FMUstate) return fmi2Error;
    cf_state_get(INST, *FMUstate);
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    if (!FMUstate) return fmi2Error;
    cf_state_set(INST, FMUstate);
    if (INST->mode == CF_FAILED) INST->mode = CF_STEP;
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)c;
    if (FMUstate) { free(*FMUstate); *FMUstate = NULL; }
    return fmi2OK;
}
FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate; *size = cf_state_size(INST); return fmi2OK;
}
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    if (size != cf_state_size(INST)) return fmi2Error;
    memcpy(serializedState, FMUstate, size); return fmi2OK;
}
FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    if (size != cf_state_size(INST)) { cf_logf(INST, fmi2Error, "serialized state has the wrong size"); return fmi2Error; }
    if (!*FMUstate) *FMUstate = malloc(size);
    if (!*FMUstate) return fmi2Error;
    memcpy(*FMUstate, serializedState, size); return fmi2OK;
}

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)cf_do_step(INST, currentCommunicationPoint, communicationStepSize);
}
FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; *value = INST->mode == CF_FAILED ? fmi2Error : fmi2OK; return fmi2OK;
}
FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s == fmi2LastSuccessfulTime) { *value = INST->time; return fmi2OK; }
    return fmi2Discard;
}
FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}
FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    (void)c; return fmi2Discard;
}
FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c; (void)s; (void)value; return fmi2Discard;
}

/* not provided: model exchange, directional derivatives, input derivatives */
FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) { cf_unsupported("fmi2GetDirectionalDerivative"); return fmi2Error; }
FMI2_Export fmi2Status fmi2EnterEventMode(fmi2Component c) { cf_unsupported("fmi2EnterEventMode"); return fmi2Error; }
FMI2_Export fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* fmi2eventInfo) { cf_unsupported("fmi2NewDiscreteStates"); return fmi2Error; }
FMI2_Export fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { cf_unsupported("fmi2EnterContinuousTimeMode"); return fmi2Error; }
FMI2_Export fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint, fmi2Boolean* enterEventMode, fmi2Boolean* terminateSimulation) { cf_unsupported("fmi2CompletedIntegratorStep"); return fmi2Error; }
FMI2_Export fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { cf_unsupported("fmi2SetTime"); return fmi2Error; }
FMI2_Export fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) { cf_unsupported("fmi2SetContinuousStates"); return fmi2Error; }
FMI2_Export fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) { cf_unsupported("fmi2GetDerivatives"); return fmi2Error; }
FMI2_Export fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) { cf_unsupported("fmi2GetEventIndicators"); return fmi2Error; }
FMI2_Export fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) { cf_unsupported("fmi2GetContinuousStates"); return fmi2Error; }
FMI2_Export fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) { cf_unsupported("fmi2GetNominalsOfContinuousStates"); return fmi2Error; }
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], const fmi2Real value[]) { cf_unsupported("fmi2SetRealInputDerivatives"); return fmi2Error; }
FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], fmi2Real value[]) { cf_unsupported("fmi2GetRealOutputDerivatives"); return fmi2Error; }

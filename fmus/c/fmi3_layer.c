/* The generic FMI 3.0 co-simulation layer over the crawlerfeed core (cf_core.h). */
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "cf_core.h"

typedef struct { fmi3LogMessageCallback log; } layer3;

static void layer_log(void *inst, int status, const char *category, const char *message) {
    cf_instance *c = inst;
    const layer3 *l = c->layer_logger;
    if (l && l->log) l->log(c->env, (fmi3Status)status, category, message);
}

static void unsupported(void *inst, const char *f) {
    if (inst) cf_logf(inst, fmi3Error, "%s is not supported by this FMU", f);
}
#define cf_unsupported(f) unsupported((void *)instance, f)
#define INST ((cf_instance *)instance)

FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_Export fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                                           const fmi3String categories[]) {
    (void)nCategories; (void)categories;
    INST->logging_on = loggingOn;
    return fmi3OK;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
        fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
        fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
        fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
        fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
        size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
        fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (!instantiationToken || strcmp(instantiationToken, CF_TOKEN) != 0) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "the instantiation token does not match this FMU's modelDescription.xml");
        return NULL;
    }
    layer3 *l = malloc(sizeof *l);
    if (!l) return NULL;
    l->log = logMessage;
    cf_instance *inst = cf_new(instanceName, instanceEnvironment, l, layer_log, loggingOn);
    if (!inst) { free(l); return NULL; }
    return inst;
}

FMI3_Export fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
        fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
        fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
        fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
        fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
    return NULL;
}

FMI3_Export void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    free(INST->layer_logger);
    cf_free(INST);
}

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
        fmi3Float64 tolerance, fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    return (fmi3Status)cf_enter_init(INST, startTime);
}
FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { return (fmi3Status)cf_exit_init(INST); }
FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
FMI3_Export fmi3Status fmi3Terminate(fmi3Instance instance) { INST->mode = CF_TERMINATED; return fmi3OK; }
FMI3_Export fmi3Status fmi3Reset(fmi3Instance instance) { return (fmi3Status)cf_reset(INST); }
FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { (void)instance; return fmi3Error; }
FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { (void)instance; return fmi3Error; }

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
        size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    if (nValues != nValueReferences) { cf_logf(INST, fmi3Error, "fmi3GetFloat64: nValues != nValueReferences (no arrays)"); return fmi3Error; }
    for (size_t i = 0; i < nValueReferences; i++)
        if (cf_get_real(INST, valueReferences[i], &values[i])) return fmi3Error;
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
        size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    if (nValues != nValueReferences) { cf_logf(INST, fmi3Error, "fmi3SetFloat64: nValues != nValueReferences (no arrays)"); return fmi3Error; }
    for (size_t i = 0; i < nValueReferences; i++)
        if (cf_set_real(INST, valueReferences[i], values[i])) return fmi3Error;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    if (!*FMUState) *FMUState = malloc(cf_state_size(INST));
    if (!*FMUState) return fmi3Error;
    cf_state_get(INST, *FMUState);
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    if (!FMUState) return fmi3Error;
    cf_state_set(INST, FMUState);
    if (INST->mode == CF_FAILED) INST->mode = CF_STEP;
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)instance;
    if (FMUState) { free(*FMUState); *FMUState = NULL; }
    return fmi3OK;
}
FMI3_Export fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState; *size = cf_state_size(INST); return fmi3OK;
}
FMI3_Export fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    if (size != cf_state_size(INST)) return fmi3Error;
    memcpy(serializedState, FMUState, size); return fmi3OK;
}
FMI3_Export fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState) {
    if (size != cf_state_size(INST)) { cf_logf(INST, fmi3Error, "serialized state has the wrong size"); return fmi3Error; }
    *FMUState = malloc(size);
    if (!*FMUState) return fmi3Error;
    memcpy(*FMUState, serializedState, size); return fmi3OK;
}

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
        fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
        fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
        fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    fmi3Status st = (fmi3Status)cf_do_step(INST, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INST->time;
    return st;
}

/* not provided: other variable types, clocks, model exchange, derivatives */
FMI3_Export fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float32 values[], size_t nValues) { cf_unsupported("fmi3GetFloat32"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int8 values[], size_t nValues) { cf_unsupported("fmi3GetInt8"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt8 values[], size_t nValues) { cf_unsupported("fmi3GetUInt8"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int16 values[], size_t nValues) { cf_unsupported("fmi3GetInt16"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt16 values[], size_t nValues) { cf_unsupported("fmi3GetUInt16"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int32 values[], size_t nValues) { cf_unsupported("fmi3GetInt32"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt32 values[], size_t nValues) { cf_unsupported("fmi3GetUInt32"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int64 values[], size_t nValues) { cf_unsupported("fmi3GetInt64"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 values[], size_t nValues) { cf_unsupported("fmi3GetUInt64"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Boolean values[], size_t nValues) { cf_unsupported("fmi3GetBoolean"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3String values[], size_t nValues) { cf_unsupported("fmi3GetString"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, size_t valueSizes[], fmi3Binary values[], size_t nValues) { cf_unsupported("fmi3GetBinary"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[]) { cf_unsupported("fmi3GetClock"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float32 values[], size_t nValues) { cf_unsupported("fmi3SetFloat32"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int8 values[], size_t nValues) { cf_unsupported("fmi3SetInt8"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt8 values[], size_t nValues) { cf_unsupported("fmi3SetUInt8"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int16 values[], size_t nValues) { cf_unsupported("fmi3SetInt16"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt16 values[], size_t nValues) { cf_unsupported("fmi3SetUInt16"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int32 values[], size_t nValues) { cf_unsupported("fmi3SetInt32"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt32 values[], size_t nValues) { cf_unsupported("fmi3SetUInt32"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int64 values[], size_t nValues) { cf_unsupported("fmi3SetInt64"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 values[], size_t nValues) { cf_unsupported("fmi3SetUInt64"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Boolean values[], size_t nValues) { cf_unsupported("fmi3SetBoolean"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3String values[], size_t nValues) { cf_unsupported("fmi3SetString"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const size_t valueSizes[], const fmi3Binary values[], size_t nValues) { cf_unsupported("fmi3SetBinary"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Clock values[]) { cf_unsupported("fmi3SetClock"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference, size_t* nDependencies) { cf_unsupported("fmi3GetNumberOfVariableDependencies"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementIndicesOfDependent[], fmi3ValueReference independents[], size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[], size_t nDependencies) { cf_unsupported("fmi3GetVariableDependencies"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) { cf_unsupported("fmi3GetDirectionalDerivative"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) { cf_unsupported("fmi3GetAdjointDerivative"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) { cf_unsupported("fmi3GetIntervalDecimal"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) { cf_unsupported("fmi3GetIntervalFraction"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 shifts[]) { cf_unsupported("fmi3GetShiftDecimal"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) { cf_unsupported("fmi3GetShiftFraction"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float64 intervals[]) { cf_unsupported("fmi3SetIntervalDecimal"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) { cf_unsupported("fmi3SetIntervalFraction"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float64 shifts[]) { cf_unsupported("fmi3SetShiftDecimal"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) { cf_unsupported("fmi3SetShiftFraction"); return fmi3Error; }
FMI3_Export fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { cf_unsupported("fmi3EvaluateDiscreteStates"); return fmi3Error; }
FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate, fmi3Boolean* terminateSimulation, fmi3Boolean* nominalsOfContinuousStatesChanged, fmi3Boolean* valuesOfContinuousStatesChanged, fmi3Boolean* nextEventTimeDefined, fmi3Float64* nextEventTime) { cf_unsupported("fmi3UpdateDiscreteStates"); return fmi3Error; }
FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { cf_unsupported("fmi3EnterContinuousTimeMode"); return fmi3Error; }
FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* enterEventMode, fmi3Boolean* terminateSimulation) { cf_unsupported("fmi3CompletedIntegratorStep"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { cf_unsupported("fmi3SetTime"); return fmi3Error; }
FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates) { cf_unsupported("fmi3SetContinuousStates"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates) { cf_unsupported("fmi3GetContinuousStateDerivatives"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) { cf_unsupported("fmi3GetEventIndicators"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) { cf_unsupported("fmi3GetContinuousStates"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) { cf_unsupported("fmi3GetNominalsOfContinuousStates"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators) { cf_unsupported("fmi3GetNumberOfEventIndicators"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates) { cf_unsupported("fmi3GetNumberOfContinuousStates"); return fmi3Error; }
FMI3_Export fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) { cf_unsupported("fmi3GetOutputDerivatives"); return fmi3Error; }
FMI3_Export fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime) { cf_unsupported("fmi3ActivateModelPartition"); return fmi3Error; }

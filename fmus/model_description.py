"""modelDescription.xml for FMI 2.0 and FMI 3.0 from an FMU specification (FmuSpec).

An FmuSpec is what the exporter knows about the FMU: its variables (value reference, name,
causality, unit, start, direct dependencies), the C nodes it contains and how they are wired.
Variable layout: value reference 0 is the independent variable ``time``; for a whole diagram
1 is ``internal_step`` (the fixed step of its own master, a parameter); then tunable scalar
parameters (causality parameter, variability fixed: settable until initialisation ends),
structural scalar parameters (causality local, variability constant: fixed at export),
inputs, outputs.
"""

from __future__ import annotations

import datetime as _dt
import uuid
from dataclasses import dataclass, field

from crawlerfeed import __version__


def quoteattr(text: str) -> str:
    """xml.sax.saxutils.quoteattr, imported on first use: that module imports urllib.request,
    http and ssl (0.03-0.2 s), which every compiled run paid through this module."""
    from xml.sax.saxutils import quoteattr as quote

    return quote(text)


@dataclass
class FmuVar:
    vr: int
    name: str
    kind: str                  # "time" | "param" | "const" | "input" | "output" | "output_u" | "substep"
    node: int = 0              # C node index
    index: int = 0             # C parameter index, or port index
    unit: str | None = None
    start: float | None = None
    description: str = ""
    depends: tuple[int, ...] = ()   # outputs: value references of inputs with direct feedthrough
    min: float | None = None        # parameters: the declared numeric range (FMI min/max)
    max: float | None = None


def fmi_bounds(var) -> dict[str, float]:
    """FmuVar keyword arguments min/max of a declared block parameter (crawlerfeed.block.Variable).

    FMI bounds are inclusive numbers: a strict bound (> 0) is given as its value (min="0"; the C
    model's generated check refuses 0 itself), a bound naming another parameter is left out."""
    return {k: float(b) for k, b in (("min", var.min), ("max", var.max)) if isinstance(b, (int, float))}


def _bounds_attrs(v: FmuVar) -> str:
    return "".join(f' {k}="{_real(b)}"' for k, b in (("min", v.min), ("max", v.max)) if b is not None)


@dataclass
class CNode:
    name: str
    type_name: str             # Python block type
    cname: str                 # C model (cf_type_<cname>)
    source: str                # c/models/<source>
    packed: list               # [(C parameter name, value)]
    u0: list[float]
    y0: list[float]
    feedthrough: bool = False


@dataclass
class FmuSpec:
    model_name: str
    model_identifier: str
    description: str
    nodes: list[CNode]
    order: list[int]
    conns: list[tuple[int, int, int, int]]   # (src node, src out, dst node, dst in)
    variables: list[FmuVar]
    master: str = "gauss-seidel"
    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None
    internal_step: float | None = None   # whole diagrams: the fixed step of the FMU's own master
    token: str = field(default_factory=lambda: "{" + str(uuid.uuid4()) + "}")

    def by_kind(self, *kinds):
        return [v for v in self.variables if v.kind in kinds]


# -- units ------------------------------------------------------------------------------------
_BASE = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A", "[temperature]": "K",
         "[substance]": "mol", "[luminosity]": "cd"}


def base_unit(unit: str) -> dict[str, str]:
    """FMI BaseUnit attributes of a pint unit string (rad kept as its own base, as FMI does)."""
    from crawlerfeed.units import _REGISTRY  # here: pint costs 0.5-1.7 s that a compiled run need not pay

    u = _REGISTRY.parse_units(unit)
    rad = 0.0
    rest = _REGISTRY.parse_units("dimensionless")
    for name, exp in u._units.items():
        if name == "radian":
            rad += exp
        else:
            rest = rest * _REGISTRY.parse_units(name) ** exp
    q = _REGISTRY.Quantity(1.0, rest).to_base_units()
    attrs: dict[str, str] = {}
    for dim, exp in q.dimensionality.items():
        if dim not in _BASE:
            raise ValueError(f"unit {unit!r}: no FMI base unit for {dim}")
        attrs[_BASE[dim]] = _num_int(exp)
    if rad:
        attrs["rad"] = _num_int(rad)
    factor = float(q.magnitude)
    if factor != 1.0:
        attrs["factor"] = repr(factor)
    return attrs


def _num_int(x) -> str:
    f = float(x)
    if f != int(f):
        raise ValueError(f"non-integer unit exponent {x}")
    return str(int(f))


def _units_xml(spec: FmuSpec) -> list[str]:
    units = sorted({v.unit for v in spec.variables if v.unit})
    if not units:
        return []
    out = ["  <UnitDefinitions>"]
    for u in units:
        attrs = " ".join(f'{k}="{v}"' for k, v in base_unit(u).items())
        out.append(f"    <Unit name={quoteattr(u)}><BaseUnit {attrs}/></Unit>" if attrs else
                   f"    <Unit name={quoteattr(u)}><BaseUnit/></Unit>")
    out.append("  </UnitDefinitions>")
    return out


def _real(x: float) -> str:
    if x != x:
        return "NaN"
    if x == float("inf"):
        return "INF"
    if x == float("-inf"):
        return "-INF"
    return repr(float(x))


def _experiment(spec: FmuSpec) -> str:
    a = [f'startTime="{_real(spec.start_time)}"']
    if spec.stop_time is not None:
        a.append(f'stopTime="{_real(spec.stop_time)}"')
    if spec.step_size is not None:
        a.append(f'stepSize="{_real(spec.step_size)}"')
    return f"  <DefaultExperiment {' '.join(a)}/>"


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")


_CAUS = {"time": ("independent", "continuous", None), "param": ("parameter", "fixed", "exact"),
         "const": ("local", "constant", "exact"), "input": ("input", "continuous", None),
         "output": ("output", "continuous", "calculated"), "output_u": ("output", "continuous", "calculated"),
         "substep": ("parameter", "fixed", "exact")}


def fmi2_xml(spec: FmuSpec, source_files: list[str]) -> str:
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(spec.model_name)} '
         f'guid={quoteattr(spec.token)} description={quoteattr(spec.description)} '
         f'generationTool="crawlerfeed {__version__}" generationDateAndTime="{_now()}" '
         f'variableNamingConvention="structured" numberOfEventIndicators="0">',
         f'  <CoSimulation modelIdentifier="{spec.model_identifier}" canHandleVariableCommunicationStepSize="true" '
         f'canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">',
         "    <SourceFiles>"]
    L += [f'      <File name="{f}"/>' for f in source_files if f.endswith(".c")]
    L += ["    </SourceFiles>", "  </CoSimulation>"]
    L += _units_xml(spec)
    L.append(_experiment(spec))
    L.append("  <ModelVariables>")
    index = {}
    for i, v in enumerate(spec.variables, start=1):
        index[v.vr] = i
        caus, var, init = _CAUS[v.kind]
        attrs = f'name={quoteattr(v.name)} valueReference="{v.vr}" causality="{caus}" variability="{var}"'
        if init:
            attrs += f' initial="{init}"'
        if v.description:
            attrs += f" description={quoteattr(v.description)}"
        real = []
        if v.unit:
            real.append(f"unit={quoteattr(v.unit)}")
        if v.kind in ("param", "const", "input", "substep"):
            real.append(f'start="{_real(v.start if v.start is not None else 0.0)}"')
        L.append(f"    <ScalarVariable {attrs}><Real{(' ' + ' '.join(real)) if real else ''}{_bounds_attrs(v)}/>"
                 "</ScalarVariable>")
    L.append("  </ModelVariables>")
    L.append("  <ModelStructure>")
    outs = spec.by_kind("output", "output_u")
    params = [index[v.vr] for v in spec.by_kind("param")]
    if outs:
        L.append("    <Outputs>")
        for v in outs:
            deps = " ".join(str(index[d]) for d in v.depends)
            L.append(f'      <Unknown index="{index[v.vr]}" dependencies="{deps}"/>')
        L.append("    </Outputs>")
        L.append("    <InitialUnknowns>")
        for v in outs:
            deps = " ".join(str(i) for i in sorted(set(params) | {index[d] for d in v.depends}))
            L.append(f'      <Unknown index="{index[v.vr]}" dependencies="{deps}"/>')
        L.append("    </InitialUnknowns>")
    L.append("  </ModelStructure>")
    L.append("</fmiModelDescription>")
    return "\n".join(L) + "\n"


def fmi3_xml(spec: FmuSpec) -> str:
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         f'<fmiModelDescription fmiVersion="3.0" modelName={quoteattr(spec.model_name)} '
         f'instantiationToken={quoteattr(spec.token)} description={quoteattr(spec.description)} '
         f'generationTool="crawlerfeed {__version__}" generationDateAndTime="{_now()}" '
         f'variableNamingConvention="structured">',
         f'  <CoSimulation modelIdentifier="{spec.model_identifier}" canHandleVariableCommunicationStepSize="true" '
         f'canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="false" '
         f'providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>']
    L += _units_xml(spec)
    L.append(_experiment(spec))
    L.append("  <ModelVariables>")
    for v in spec.variables:
        caus, var, init = _CAUS[v.kind]
        attrs = f'name={quoteattr(v.name)} valueReference="{v.vr}" causality="{caus}" variability="{var}"'
        if init and v.kind != "output":
            attrs += f' initial="{init}"'
        if v.description:
            attrs += f" description={quoteattr(v.description)}"
        if v.unit:
            attrs += f" unit={quoteattr(v.unit)}"
        if v.kind in ("param", "const", "input", "substep"):
            attrs += f' start="{_real(v.start if v.start is not None else 0.0)}"'
        L.append(f"    <Float64 {attrs}{_bounds_attrs(v)}/>")
    L.append("  </ModelVariables>")
    L.append("  <ModelStructure>")
    params = [v.vr for v in spec.by_kind("param")]
    for v in spec.by_kind("output", "output_u"):
        deps = " ".join(str(d) for d in v.depends)
        kinds = " ".join("dependent" for _ in v.depends)
        L.append(f'    <Output valueReference="{v.vr}" dependencies="{deps}"'
                 + (f' dependenciesKind="{kinds}"' if v.depends else "") + "/>")
    for v in spec.by_kind("output", "output_u"):
        deps = sorted(set(params) | set(v.depends))
        L.append(f'    <InitialUnknown valueReference="{v.vr}" dependencies="{" ".join(map(str, deps))}"/>')
    L.append("  </ModelStructure>")
    L.append("</fmiModelDescription>")
    return "\n".join(L) + "\n"


def build_description_xml(model_identifier: str, source_files: list[str]) -> str:
    """sources/buildDescription.xml (FMI 3.0): how to compile the shipped C sources."""
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in source_files if f.endswith(".c"))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{model_identifier}">\n'
            '    <SourceFileSet language="C99">\n'
            f"{files}\n"
            "    </SourceFileSet>\n"
            '    <Library name="m"/>\n'
            "  </BuildConfiguration>\n</fmiBuildDescription>\n")

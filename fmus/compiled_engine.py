"""The compiled engine: a diagram's C models and the C master of the whole-diagram FMU,
run in-process (registered as the ``compiled`` entry of ``crawlerfeed.engines``).

The native nodes (block types with a C model, c_models.py) are packed as for the FMU
export, with the step tables computed by the Python blocks for the run's step, into a shared
library (cf_engine.c with the core, cf_linalg.c, the models and the generated cf_config.c),
cached by the SHA-256 of its sources, flags and compiler, and loaded with ctypes.

- All nodes native: ``cfe_run`` steps chunks of steps and writes the recorded rows into a
  numpy buffer; no Python call per step. Python runs between chunks (Ctrl-C, progress).
- The explicit coupling (extrapolation, node steps): compiled_explicit.CompiledExplicit,
  ``cfx_run`` of cf_explicit.c, every node native.
- Some nodes not native (FMU nodes, a block without a C model): the native nodes form
  *parts*, the maximal runs of native nodes in the execution order; each part is one block
  (CompiledPart) that the Python master steps beside the others, one C call per step. The
  order of every pair of connected nodes is kept, so Gauss-Seidel (which value a node sees,
  at t or at t + h) and Jacobi's refresh order are those of the flat diagram: a part is
  never reordered across an FMU node, it is split there.

Same results as the Python engine (tests/test_compiled_engine.py): the same algorithms,
master order, times t0 + k h and ZOH tables, compiled with -ffp-contract=off; only the
summation order of a dense matvec (numpy's BLAS against the C loop) differs, so the
answers agree to rounding, amplified by stick-slip over long runs.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import pickle
import time as _time
from functools import lru_cache
from pathlib import Path

import numpy as np

from crawlerfeed.block import BlockError
from crawlerfeed.diagram.coupling import coupling_of
from crawlerfeed.errors import UserError
from crawlerfeed.run import StepFailed, Strategy, run
from crawlerfeed.run.signals import locate

from .build import CFLAGS, cached_build, compile_shared, compiler, compiler_id, config_c, write_sources
from .c_models import C_DIR, C_MODELS, MODELS_DIR, ExportError, model_headers, pack
from .model_description import CNode, FmuSpec, FmuVar

ENGINE_SOURCES = ("cf_engine.c", "cf_linalg.c")   # cf_engine.c includes cf_core.c
ENGINE_FILES = ENGINE_SOURCES + ("cf_core.c", "cf_explicit.c", "cf_core.h", "cf_model.h", "cf_linalg.h", "cf_names.h")
OK, NON_FINITE, FAILED = 0, 1, 2                  # cfe_run / cfe_exchange status
INIT, STEP, OUTPUTS = 0, 1, 2                     # cfe_exchange actions
CHUNK = 20000                                     # steps per C call of a whole run


def available() -> str | None:
    """None when the engine can run here, else why not (no C compiler)."""
    try:
        compiler()
    except ExportError as exc:
        return str(exc)
    return None


_PACKED: dict[str, tuple] = {}


def _pack(block, step: float):
    """c_models.pack, remembered by the block's type, parameter values and the step: the
    step tables (scipy expm, 8 per motor loop) are the cost of packing, and the runs of a
    study mostly change one node's values."""
    try:
        key = hashlib.sha256(pickle.dumps((block.type_name, block.p, float(step)))).hexdigest()
    except Exception:  # a value that does not pickle: no memory
        return pack(block, step)
    if key not in _PACKED:
        if len(_PACKED) > 256:
            _PACKED.clear()
        _PACKED[key] = pack(block, step)
    return _PACKED[key]


def native_node(node, step: float):
    """The C node (CNode) of a diagram node for a run at `step`, or None when it has no C form
    (a node kind's file such as an FMU, a block type without a C model, or one whose C model
    refuses these parameters). Start values are the ports' declared ones (as export.node_of
    with a block not yet run), so that a Diagram already run by the Python engine packs the
    same."""
    block = node.block
    if node.fmu is not None or block.type_name not in C_MODELS:
        return None
    try:
        cm, packed = _pack(block, step)
    except ExportError:
        return None
    u0 = [float(v.start) for v in block.inputs]
    for name, value in node.constant_inputs.items():
        u0[block.input_index(name)] = float(value)
    return CNode(block.name, block.type_name, cm.cname, cm.source, packed, u0, [float(v.start) for v in block.outputs],
                 any(v.depends_on for v in block.outputs))


def part_spec(cnodes, conns, master: str) -> FmuSpec:
    """The FmuSpec of a compiled part (nodes in step order, internal connections): the
    generated C data only, with a fixed token so that equal parts hash equal."""
    return FmuSpec("engine", "cf_engine", "compiled engine", list(cnodes), list(range(len(cnodes))),
                   list(conns), [FmuVar(0, "time", "time")], master=master, token="{crawlerfeed-engine}")


def _key(cc: str, files: dict[str, Path | str], spec: FmuSpec, exact: bool) -> str:
    h = hashlib.sha256()
    h.update(compiler_id(cc).encode() + b"\0" + " ".join(CFLAGS).encode())
    for name in sorted(files):
        what = files[name]
        h.update(b"\0" + name.encode() + b"\0" + (what.encode() if isinstance(what, str) else what.read_bytes()))
    h.update(b"\0" + _structure(spec).encode())
    if exact:
        h.update(repr([(n.packed, n.u0, n.y0) for n in spec.nodes]).encode())
    return h.hexdigest()


def numbers(cnode) -> list[float]:
    """A node's numeric parameter values in the order of cf_config.c's values array."""
    out: list[float] = []
    for _, v in cnode.packed:
        if isinstance(v, list):
            out.extend(float(x) for x in v)
        elif not isinstance(v, str):
            out.append(float(v))
    return out


def _structure(spec: FmuSpec) -> str:
    """What a library is keyed by: the part without its numbers (which runs set), that is
    the node types, array lengths, strings, port counts, wiring and master."""
    def shape(v):
        return v if isinstance(v, str) else len(v) if isinstance(v, list) else "1"
    nodes = [(n.name, n.cname, n.source, [(k, shape(v)) for k, v in n.packed], len(n.u0), len(n.y0))
             for n in spec.nodes]
    return repr((nodes, spec.order, sorted(spec.conns), spec.master, spec.internal_step))


_LIBRARIES: dict = {}


def library(spec: FmuSpec, exact: bool = False) -> Path:
    """The shared library of a part, built once into the compile cache, keyed by the SHA-256
    of the sources, flags, compiler and the generated data of the part's structure (of all
    its values when `exact`: for values that need another memory layout).

    Found once per process for a structure (hashing the sources and generating the model
    headers cost ≈ 5-7 ms a run, most of a sweep point's set-up): asked again with the same
    structure, the same compiler and cache settings, and the library still there, the path
    found before is the answer."""
    memo = (_structure(spec), repr([(n.packed, n.u0, n.y0) for n in spec.nodes]) if exact else None,
            os.environ.get("CC"), os.environ.get("CRAWLERFEED_CC_CACHE"), os.environ.get("XDG_CACHE_HOME"))
    found = _LIBRARIES.get(memo)
    if found is not None and found.is_file():
        return found
    _LIBRARIES[memo] = path = _library(spec, exact)
    return path


def _library(spec: FmuSpec, exact: bool) -> Path:
    files: dict[str, Path | str] = {f: C_DIR / f for f in ENGINE_FILES}
    files.update(model_headers())   # hand-written and generated (<model>_params.h)
    for n in spec.nodes:
        files[n.source] = MODELS_DIR / n.source
    generator = Path(__file__).with_name("build.py").read_text()   # writes cf_config.c
    key = _key(compiler(), {**files, "build.py": generator}, spec, exact)

    def make(work: Path) -> Path:
        src = write_sources(work / "src", {**files, "cf_config.c": config_c(spec)})
        sources = list(ENGINE_SOURCES) + sorted({n.source for n in spec.nodes}) + ["cf_config.c"]
        compile_shared(src, sources, work / "lib.so")
        return work / "lib.so"

    # verified by content hash before it is loaded; the work folder removed on every path
    return cached_build(f"cf-engine-{'x' if exact else 's'}{key[:40]}.so", make, "crawlerfeed-engine-")


_P, _I, _D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
_SIGNATURES = {
    "cfe_new": (_P, []), "cfe_free": (None, [_P]), "cfe_message": (ctypes.c_char_p, [_P]),
    "cfe_init": (_I, [_P, _D]), "cfe_set_node": (_I, [_P, _I, _I, _P, _I, _P, _I, _P]), "cfe_read": (None, [_P, _I, _P, _P, _P, _P]),
    "cfe_run": (ctypes.c_long, [_P, ctypes.c_long, ctypes.c_long, ctypes.c_long, _D, _D, _I, _P, _P, _P, _P,
                                _P, _P]),
    "cfe_exchange": (_I, [_P, _I, _D, _D, _I, _P, _P, _P, _I, _P, _P, _P, _P]),
    "cfx_new": (_P, [_P, _I] + [_P] * 8), "cfx_free": (None, [_P]), "cfx_start": (None, [_P]),
    "cfx_run": (ctypes.c_long, [_P, ctypes.c_long, ctypes.c_long, ctypes.c_long, _D, _D, _I, _P, _P, _P, _P,
                                _P, _P]),
}


@lru_cache(maxsize=None)
def load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    for name, (res, args) in _SIGNATURES.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    return lib


class Instance:
    """One C instance of a part's library, and index arrays kept alive for its calls."""

    def __init__(self, spec: FmuSpec):
        self._keep: list[np.ndarray] = []
        self.lib, self.ptr = load(library(spec)), None
        if not self._create(spec):
            self.free()
            self.lib = load(library(spec, exact=True))
            self._create(spec)

    def _create(self, spec: FmuSpec) -> bool:
        """A new C instance with the values of `spec`; False when the library's layout
        does not fit them."""
        self.ptr = self.lib.cfe_new()
        if not self.ptr:
            raise UserError("compiled engine: out of memory creating the instance")
        fits = True
        for i, cn in enumerate(spec.nodes):
            args = []
            for values in (numbers(cn), cn.u0, cn.y0):
                arr = np.array(list(values) + [0.0], dtype=float)
                self._keep.append(arr)
                args += [len(values), arr.ctypes.data]
            fits &= self.lib.cfe_set_node(self.ptr, i, *args) == 0
        return fits

    def ports(self, refs) -> tuple[int, int, int, int]:
        """(count, node*, kind*, index*) of refs [(node, kind 0 input / 1 output, index)]."""
        arr = np.array(list(refs) or [(0, 0, 0)], dtype=np.intc).reshape(-1, 3).T.copy()
        self._keep.append(arr)
        return (len(refs),) + tuple(arr[i].ctypes.data for i in range(3))

    def message(self) -> str:
        return (self.lib.cfe_message(self.ptr) or b"").decode(errors="replace") or "a C model failed"

    def free(self) -> None:
        if self.ptr:
            self.lib.cfe_free(self.ptr)
            self.ptr = None


def c_signal(names: list[str], blocks, signal: str) -> tuple[int, int, int]:
    """(node index, kind 1 output / 0 input, port index) of "node.port" in a part: the
    engine's one signal reader (crawlerfeed.run.signals), whose kinds are cfe_read's."""
    return locate(names, blocks, signal)


def first_non_finite(names, blocks, values: np.ndarray, refs) -> str | None:
    for (i, kind, j), v in zip(refs, values):
        if kind == 1 and not math.isfinite(v):
            return f"{names[i]}.{blocks[i].outputs[j].name} = {v}"
    return None


def wall() -> float:
    return _time.perf_counter()


def connections_within(diagram, names: list[str]) -> list[tuple[int, int, int, int]]:
    """(src, src out, dst, dst in) of the connections between the nodes `names` (indices)."""
    index = {n: i for i, n in enumerate(names)}
    out = []
    for c in diagram.connections:
        if c.src in index and c.dst in index:
            src, dst = diagram.nodes[c.src].block, diagram.nodes[c.dst].block
            out.append((index[c.src], src.output_index(c.src_port), index[c.dst], dst.input_index(c.dst_port)))
    return out


class CompiledWhole(Strategy):
    """The whole diagram in C: ``cfe_run`` steps a chunk of steps and writes its rows into a
    numpy buffer, the kernel does the rest (rows, StopRun, interrupts between chunks,
    progress, meta). The C master tests every output after every step (CFE_NON_FINITE)."""

    bulk = True   # the chunk's rows go to the kernel as the numpy buffer they were written in

    def __init__(self, diagram, exp, record, coupling, names, cnodes):
        super().__init__(diagram, exp, record, coupling)
        self.names, self.blocks = list(names), [diagram.nodes[n].block for n in names]
        self.inst = Instance(part_spec(cnodes, connections_within(diagram, self.names), exp.master))
        refs = [c_signal(self.names, self.blocks, s) for s in self.record]
        self.ports = self.inst.ports(refs)
        self.loop_s = 0.0   # seconds inside cfe_run

    def initialize(self, t0: float) -> None:
        if self.inst.lib.cfe_init(self.inst.ptr, t0) != OK:
            raise BlockError(self.inst.message())

    def row(self) -> list[float]:
        values = np.empty(max(self.ports[0], 1))
        self.inst.lib.cfe_read(self.inst.ptr, *self.ports, values.ctypes.data)
        return values[:self.ports[0]].tolist()

    def _run(self, *args) -> int:
        """The C loop of one chunk (cfe_run's arguments after the instance)."""
        return self.inst.lib.cfe_run(self.inst.ptr, *args)

    def advance(self, k, kend, rec):
        exp, inst = self.exp, self.inst
        buf = np.empty(((kend - k) // exp.record_every + 1, self.ports[0] + 1))
        nrows, status = ctypes.c_long(0), ctypes.c_int(OK)
        w = wall()
        k = self._run(k, kend, exp.record_every, exp.start, exp.step, *self.ports,
                      buf.ctypes.data, ctypes.byref(nrows), ctypes.byref(status))
        self.loop_s += wall() - w
        rec(buf[:nrows.value])
        if status.value == NON_FINITE:
            return k + 1, True
        if status.value == FAILED:
            raise StepFailed(k, BlockError(inst.message()))
        return k, False

    def first_non_finite(self) -> str | None:
        refs = [(i, 1, j) for i, b in enumerate(self.blocks) for j in range(len(b.outputs))]
        n, node, kind, index = self.inst.ports(refs)
        values = np.empty(max(n, 1))
        self.inst.lib.cfe_read(self.inst.ptr, n, node, kind, index, values.ctypes.data)
        return first_non_finite(self.names, self.blocks, values, refs)

    def meta(self) -> dict:
        return {"engine": "compiled", "loop_s": self.loop_s, "compiled_parts": [list(self.names)]}

    def terminate(self, quiet: bool) -> None:
        self.inst.free()

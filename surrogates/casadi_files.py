"""Reading ``.casadi`` files (``casadi.Function.save``) without running code from them.

CasADi trusts the files it loads: an ``External`` function makes it dlopen the shared
library named in the file, a just-in-time compiled one is compiled (or its embedded binary
written to disk and loaded), solvers, integrators, interpolants and FMUs load plugins or
libraries by name, and a plain function's evaluation runs on the work-vector indices the file
records. ``load_function`` therefore never hands the file to CasADi: it reads it against a
whitelist, one ``SXFunction`` (a scalar expression graph, what ``BearingLaws.to_casadi`` and
``ReducedBearing.to_casadi`` export) of the arithmetic operations of ``casadi_math`` with no
embedded library, no options and no calls to other functions, every byte of the file
belonging to that grammar, and builds the same expressions anew with ``casadi.SX``. CasADi
then derives the evaluation itself, as for a function defined in Python.

The format (CasADi's ``SerializingStream``, protocol 3, not in debug mode) is a flat byte
stream written as two letters per byte ('a' + low nibble, 'a' + high nibble): little-endian
int32 / int64 / float64, bools and chars as one byte, strings as int32 length + bytes,
vectors and dicts as int64 count + items; shared objects (sparsity patterns, functions,
expression nodes) as 'd' + definition or 'r' + the int64 index of an earlier definition,
numbered in the order their definitions end. The member lists follow CasADi 3.6-3.8
(``FunctionInternal`` format versions up to 9, ``SXFunction`` up to 4).
"""

from __future__ import annotations

import struct
from pathlib import Path

from tpjb.errors import ConfigError
from tpjb.io import read_input, write_text

_CHECK, _PROTOCOL = 123456789012345, 3
_SERIALIZED_FUNCTION = 5
_U8, _I32, _I64, _F64 = (struct.Struct(f) for f in ("<B", "<i", "<q", "<d"))
_UNARY = ("ASSIGN NEG EXP LOG SQRT SQ TWICE SIN COS TAN ASIN ACOS ATAN FLOOR CEIL NOT ERF "
          "FABS SIGN INV SINH COSH TANH ASINH ACOSH ATANH ERFINV LOG1P EXPM1").split()
# OP_PRINTME is left out: it prints at every evaluation
_BINARY = ("ADD SUB MUL DIV POW CONSTPOW LT LE EQ NE AND OR COPYSIGN FMOD REMAINDER FMIN "
           "FMAX ATAN2 LIFT HYPOT IF_ELSE_ZERO").split()
CASADI_MAX_BYTES = 64 << 20  # a plant's exported functions are under 1 MB


class _Refused(Exception):
    pass


def load_function(path, where: str, allow_external: bool = False,
                  opt_in: str = "allow_external=True"):
    """The ``casadi.Function`` saved in ``path``, rebuilt from its expressions; a file that is
    not a plain SX expression graph is refused with a one-line ConfigError naming ``where``,
    the reason and ``opt_in`` (how the caller's user allows it).

    ``allow_external=True`` hands the file to ``casadi.Function.load`` unread: CasADi may then
    load and run the shared library or compiler the file names. Use it only for a file whose
    origin you trust."""
    import casadi

    path = Path(path)
    text = read_input(path, where, CASADI_MAX_BYTES)
    if allow_external:
        try:
            return casadi.Function.load(str(path))
        except RuntimeError as e:
            raise ConfigError(f"{where}: {path} is not a casadi Function "
                              f"({str(e).strip().splitlines()[-1]})") from None
    try:
        name, ins, outs, names_in, names_out = _Reader(_decode(text)).function_file()
    except _Refused as e:
        raise ConfigError(f"{where}: {path.name} refused: {e}; only plain SX expression "
                          f"graphs are read ({opt_in} loads any file, running the code it "
                          "names)") from None
    try:
        return casadi.Function(name, ins, outs, names_in, names_out)
    except RuntimeError as e:
        raise ConfigError(f"{where}: {path.name} does not make a function "
                          f"({str(e).strip().splitlines()[-1]})") from None


def save_function(f, path, what: str = "output") -> Path:
    """``f`` as ``casadi.Function.save`` writes it, through ``atomic_output`` (CasADi's own
    writer does not report a full disk)."""
    import casadi

    s = casadi.StringSerializer()
    s.pack(f)
    return write_text(path, s.encode(), what)


def _decode(text: bytes) -> bytes:
    import numpy as np

    text = text.rstrip(b"\n")
    if len(text) % 2 or text.translate(None, b"abcdefghijklmnop"):
        raise _Refused("not a casadi.Function.save file")
    pairs = np.frombuffer(text, np.uint8).reshape(-1, 2) - 97
    return (pairs[:, 0] | (pairs[:, 1] << 4)).astype(np.uint8).tobytes()


class _Reader:
    """A strict parser of one serialized SXFunction that builds its expressions; anything
    outside the grammar raises ``_Refused``."""

    def __init__(self, data: bytes):
        import casadi

        self.ca = casadi
        self.b, self.i = data, 0
        self.shared = []  # (kind, value) of every shared object, in CasADi's numbering
        self.unary = {getattr(casadi, "OP_" + n) for n in _UNARY}
        self.binary = {getattr(casadi, "OP_" + n) for n in _BINARY}
        nan, inf = float("nan"), float("inf")
        self.constants = {ord("1"): 1.0, ord("0"): 0.0, ord("n"): nan, ord("f"): -inf,
                          ord("F"): inf, ord("m"): -1.0}
        self.algorithm_ops = self.unary | self.binary | {
            casadi.OP_CONST, casadi.OP_INPUT, casadi.OP_OUTPUT}

    # -- primitives
    def take(self, n: int) -> bytes:
        i = self.i
        if i + n > len(self.b):
            raise _Refused("the file is truncated")
        self.i = i + n
        return self.b[i:i + n]

    def unpack(self, fmt: struct.Struct):
        i = self.i
        if i + fmt.size > len(self.b):
            raise _Refused("the file is truncated")
        self.i = i + fmt.size
        return fmt.unpack_from(self.b, i)[0]

    def char(self) -> int:
        return self.unpack(_U8)

    def bool(self) -> bool:
        v = self.unpack(_U8)
        if v > 1:
            raise _Refused(f"a flag reads {v}, not 0 or 1")
        return bool(v)

    def int32(self) -> int:
        return self.unpack(_I32)

    def int64(self) -> int:
        return self.unpack(_I64)

    def count(self) -> int:
        n = self.int64()
        if not 0 <= n <= len(self.b) - self.i:  # every item takes at least one byte
            raise _Refused(f"a count of {n} is out of range")
        return n

    def double(self) -> float:
        return self.unpack(_F64)

    def string(self) -> str:
        n = self.int32()
        if not 0 <= n <= len(self.b) - self.i:
            raise _Refused(f"a string length of {n} is out of range")
        try:
            return self.take(n).decode("utf-8")
        except UnicodeDecodeError:
            raise _Refused("a name is not UTF-8 text") from None

    def vector(self, item) -> list:
        return [item() for _ in range(self.count())]

    def version(self, what: str, lo: int, hi: int) -> int:
        v = self.int32()
        if not lo <= v <= hi:
            raise _Refused(f"{what} format version {v} is not one this reader knows "
                           f"({lo}..{hi})")
        return v

    def empty_dict(self, what: str) -> None:
        if self.count():
            raise _Refused(f"it carries {what}")

    def skip(self, *items) -> None:
        for item in items:
            item()

    # -- shared objects
    def definition(self, kinds):
        """(True, None) before a definition, else (False, (kind, value)) of the earlier
        object referred to, whose kind must be one of ``kinds`` (CasADi casts without
        checking)."""
        f = self.char()
        if f == ord("d"):
            return True, None
        if f != ord("r"):
            raise _Refused("a shared-object flag is invalid")
        k = self.int64()
        if not 0 <= k < len(self.shared) or self.shared[k][0] not in kinds:
            raise _Refused("an object reference is invalid")
        return False, self.shared[k]

    def sparsity(self):
        new, old = self.definition(("sparsity",))
        if not new:
            return old[1]
        v = self.vector(self.int64)
        if len(v) < 3 or v[0] < 0 or v[1] < 0:
            raise _Refused("a sparsity pattern is malformed")
        nrow, ncol = v[:2]
        if v[2] == 1 and len(v) == 3:  # dense, CasADi's shortcut
            if nrow * ncol > len(self.b):  # more nonzeros than the file could hold
                raise _Refused("a sparsity pattern is malformed")
        else:
            colind, rows = v[2:3 + ncol], v[3 + ncol:]
            if len(colind) != ncol + 1 or colind[0] != 0 or len(rows) != colind[-1] or any(
                    b < a for a, b in zip(colind, colind[1:])) or any(
                    not 0 <= r < nrow for r in rows) or any(
                    rows[k + 1] <= rows[k] for c in range(ncol)
                    for k in range(colind[c], colind[c + 1] - 1)):
                raise _Refused("a sparsity pattern is malformed")
        sp = self.ca.Sparsity.compressed(v)
        self.shared.append(("sparsity", sp))
        return sp

    def sx_matrix(self):
        sp = self.sparsity()
        n = self.count()
        if n != sp.nnz():
            raise _Refused("an expression's nonzeros do not match its sparsity")
        nz = [self.sx_elem() for _ in range(n)]
        return self.ca.SX(sp, self.ca.vertcat(*nz)) if nz else self.ca.SX(sp)

    def sx_elem(self):
        """One expression node, built after (depth first) the nodes it depends on:
        iteratively, as an expression graph can be far deeper than Python's recursion
        limit."""
        SX = self.ca.SX
        root = []
        stack = [(1, None, root)]  # (nodes to read, operation to build them with, results)
        while stack:
            n, op, args = stack[-1]
            if len(args) == n:
                stack.pop()
                if op is None:
                    continue
                node = SX.binary(op, *args) if op in self.binary else SX.unary(op, args[0])
                self.shared.append(("sx", node))
                stack[-1][2].append(node)
                continue
            new, old = self.definition(("sx",))
            if not new:
                args.append(old[1])
                continue
            op = self.int64()
            if op in self.binary or op in self.unary:
                stack.append((2 if op in self.binary else 1, op, []))
                continue
            if op == self.ca.OP_PARAMETER:
                node = SX.sym(self.string())
            elif op == self.ca.OP_CONST:
                kind = self.char()
                if kind == ord("r"):
                    node = SX(self.double())
                elif kind == ord("i"):
                    node = SX(self.int32())
                elif kind in self.constants:
                    node = SX(self.constants[kind])
                else:
                    raise _Refused("a constant is malformed")
            elif op == self.ca.OP_CALL:
                raise _Refused("it calls another function")
            else:
                raise _Refused(f"it holds operation {op}, which is not plain arithmetic")
            self.shared.append(("sx", node))
            args.append(node)
        return root[0]

    # -- the file
    def function_file(self):
        """(name, inputs, outputs, input names, output names) of the file's function."""
        if self.int64() != _CHECK:
            raise _Refused("not a casadi.Function.save file")
        if self.int64() != _PROTOCOL:
            raise _Refused("written by a CasADi with another serialization protocol")
        if self.bool():
            raise _Refused("written in debug mode")
        if self.char() != _SERIALIZED_FUNCTION:
            raise _Refused("it holds no function")
        try:
            f = self.function()
        except RecursionError:
            raise _Refused("its functions are nested too deeply") from None
        if f is None:
            raise _Refused("it holds no function")
        if self.i != len(self.b):
            raise _Refused("there is data after the function")
        return f

    def function(self):
        """A function slot: None if null, else an SXFunction's (name, inputs, outputs, input
        names, output names). Derivative and Jacobian functions a function carries are read
        the same way, and dropped."""
        new, old = self.definition(("null", "function"))
        if not new:
            return old[1]
        if self.bool():
            self.shared.append(("null", None))
            return None
        base = self.string()
        if base != "SXFunction":
            raise _Refused(f"it holds a {base[:40]!r} function, not an SXFunction")
        name, sp_in, sp_out, names_in, names_out = self.function_internal()
        self.version("XFunction", 1, 1)
        ins = self.vector(self.sx_matrix)
        self.sx_function()
        outs = self.vector(self.sx_matrix)
        if [x.sparsity() for x in ins] != sp_in or [x.sparsity() for x in outs] != sp_out:
            raise _Refused("its inputs or outputs do not match their declared sparsity")
        f = (name, ins, outs, names_in, names_out)
        self.shared.append(("function", f))
        return f

    def function_internal(self):
        """ProtoFunction and FunctionInternal members: the name, input and output
        sparsities and names. Options that change what the function computes, or that
        CasADi would act on when loading, are refused; the others do not carry over."""
        b, i64, s, d = self.bool, self.int64, self.string, self.double
        v = self.version("ProtoFunction", 1, 2)
        name = s()
        self.skip(*[b] * (3 + 2 * (v >= 2)))          # verbose .. error_on_fail
        v = self.version("FunctionInternal", 1, 9)
        diff_in, diff_out = self.vector(b), self.vector(b)
        sp_in, sp_out = self.vector(self.sparsity), self.vector(self.sparsity)
        names_in, names_out = self.vector(s), self.vector(s)
        if not len(diff_in) == len(sp_in) == len(names_in) or \
                not len(diff_out) == len(sp_out) == len(names_out):
            raise _Refused("its input and output lists disagree in length")
        self.skip(b, b)                                 # jit, jit_cleanup
        if v >= 2 and s() != "source":
            raise _Refused("it embeds or links a compiled library")
        self.skip(b, s)                                 # jit_temp_suffix, jit_base_name
        self.empty_dict("compiler options")
        if v >= 9:
            self.empty_dict("code generation options")
        self.skip(s, b)                                 # compiler_plugin, has_refcount
        if v >= 6:
            self.empty_dict("a cache")
        self.function()                                 # derivative_of
        self.skip(d, *[b] * 8, d, d, b, b, i64)         # jac_penalty .. max_num_dir
        if v < 3:
            b()                                         # regularity_check
        self.skip(b, d, s, b, b)                        # inputs_check .. print_out
        if v >= 7:
            b()                                         # print_canonical
        if v >= 4:
            i64()                                       # max_io
        self.skip(b, b, s, s)                           # dump_in .. dump_format
        for what in ("forward", "reverse") + ("jacobian", "derivative") * (v >= 5):
            self.empty_dict(f"{what} options")
        self.function()                                 # custom_jacobian
        if v >= 8:
            self.vector(self.function)                  # registered_functions
        self.skip(*[i64] * 8)                           # sz_arg_per .. sz_w_tmp
        return name, sp_in, sp_out, names_in, names_out

    def sx_function(self) -> None:
        """The SXFunction members: its evaluation, which the rebuilt function derives anew,
        and the nodes it names, which are built like every other."""
        v = self.version("SXFunction", 1, 4)
        n_instr = self.count()
        self.int64()                                    # worksize
        for _ in range(3):                              # free_vars, operations, constants
            for _ in range(self.count()):
                self.sx_elem()
        self.vector(self.double)                        # default_in
        if v >= 2:
            self.skip(*[self.int64] * 6)                # call_sz_arg .. call_sz_w_res
            if self.int64():
                raise _Refused("it calls another function")
            self.vector(self.bool)                      # copy_elision
        for _ in range(n_instr):
            op = self.int32()
            if op not in self.algorithm_ops:
                raise _Refused(f"it holds operation {op}, which is not plain arithmetic")
            self.take(12)                               # i0, i1, i2
        self.skip(self.bool)                            # live_variables
        if v >= 3:
            self.bool()                                 # print_instructions
        if v >= 4:
            self.bool()                                 # dump_trace

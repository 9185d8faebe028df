"""Time schedules such as ``m_l(t) = 20 + 5 cos(t)`` compiled to a tiny stack program.

An expression in ``t`` (numbers, ``t``, ``pi``, ``+ - * / **``, unary minus and
``sin cos tan exp log sqrt abs tanh``) is parsed once with :mod:`ast` into
postfix code that :func:`eval_program` evaluates in compiled code without
allocating, so the simulator can update a plant parameter at every RK4 stage.
"""

from __future__ import annotations

import ast
import math

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.errors import ConfigError

# Op codes of the postfix program (column 0), argument in column 1.
PUSH, TIME, ADD, SUB, MUL, DIV, POW, NEG = 0, 1, 2, 3, 4, 5, 6, 7
FUNCS = {"sin": 8, "cos": 9, "tan": 10, "exp": 11, "log": 12, "sqrt": 13, "abs": 14, "tanh": 15}
_BINOPS = {ast.Add: ADD, ast.Sub: SUB, ast.Mult: MUL, ast.Div: DIV, ast.Pow: POW}
#: Deepest stack an expression may need.
STACK = 32
#: Longest expression text accepted.
MAX_LENGTH = 2000


def compile_expression(text: str, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Compile an expression in ``t`` to ``(ops, consts)``.

    Parameters
    ----------
    text : str
        E.g. ``"20 + 5*cos(t)"``.
    field : str
        Dotted key for error messages.

    Returns
    -------
    ops : numpy.ndarray of int64, shape (m, 2)
        Postfix program.
    consts : numpy.ndarray of float64
        Constants referenced by ``PUSH``.
    """
    allowed = "numbers, t, pi, + - * / **, " + " ".join(FUNCS)
    if not isinstance(text, str):
        raise ConfigError(field, f"must be an expression string in t, got {text!r}", allowed)
    if len(text) > MAX_LENGTH:
        raise ConfigError(
            field, f"expression of {len(text)} characters is too long", f"at most {MAX_LENGTH} characters"
        )
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ConfigError(field, f"cannot parse {text!r}", allowed) from None
    except (RecursionError, MemoryError):
        raise ConfigError(field, "expression too deeply nested", allowed) from None
    ops: list[tuple[int, int]] = []
    consts: list[float] = []
    depth = [0, 0]

    def push(code: int, arg: int, delta: int) -> None:
        ops.append((code, arg))
        depth[0] += delta
        depth[1] = max(depth[1], depth[0])

    def emit(node: ast.AST) -> None:
        if (
            isinstance(node, ast.Constant)
            and isinstance(node.value, (int, float))
            and not isinstance(node.value, bool)
        ):
            consts.append(float(node.value))
            push(PUSH, len(consts) - 1, 1)
        elif isinstance(node, ast.Name) and node.id == "t":
            push(TIME, 0, 1)
        elif isinstance(node, ast.Name) and node.id == "pi":
            consts.append(math.pi)
            push(PUSH, len(consts) - 1, 1)
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            emit(node.left)
            emit(node.right)
            push(_BINOPS[type(node.op)], 0, -1)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            emit(node.operand)
            if isinstance(node.op, ast.USub):
                push(NEG, 0, 0)
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in FUNCS
            and len(node.args) == 1
            and not node.keywords
        ):
            emit(node.args[0])
            push(FUNCS[node.func.id], 0, 0)
        else:
            raise ConfigError(field, f"unsupported element {ast.unparse(node)!r} in {text!r}", allowed)

    try:
        emit(tree.body)
    except RecursionError:
        raise ConfigError(field, "expression too deeply nested", allowed) from None
    if depth[1] > STACK:
        raise ConfigError(field, f"expression too deeply nested ({depth[1]} > {STACK})")
    return np.asarray(ops, dtype=np.int64).reshape(-1, 2), np.asarray(consts, dtype=np.float64)


# error_model="numpy": 1/0 is inf and log(0) is -inf rather than an exception out of the
# compiled loop; the schedules are checked for such values before a run (uvms.sim.plant).
# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, error_model="numpy")
def eval_program(
    ops: np.ndarray, consts: np.ndarray, start: int, stop: int, t: float, stack: np.ndarray
) -> float:
    """Evaluate rows ``start:stop`` of ``ops`` at time ``t`` using ``stack`` as scratch."""
    sp = 0
    for r in range(start, stop):
        code = ops[r, 0]
        if code == 0:
            stack[sp] = consts[ops[r, 1]]
            sp += 1
        elif code == 1:
            stack[sp] = t
            sp += 1
        elif code <= 6:
            b = stack[sp - 1]
            a = stack[sp - 2]
            sp -= 1
            if code == 2:
                stack[sp - 1] = a + b
            elif code == 3:
                stack[sp - 1] = a - b
            elif code == 4:
                stack[sp - 1] = a * b
            elif code == 5:
                stack[sp - 1] = a / b
            else:
                stack[sp - 1] = a**b
        else:
            a = stack[sp - 1]
            if code == 7:
                a = -a
            elif code == 8:
                a = math.sin(a)
            elif code == 9:
                a = math.cos(a)
            elif code == 10:
                a = math.tan(a)
            elif code == 11:
                a = math.exp(a)
            elif code == 12:
                a = math.log(a)
            elif code == 13:
                a = math.sqrt(a)
            elif code == 14:
                a = abs(a)
            else:
                a = math.tanh(a)
            stack[sp - 1] = a
    return stack[0]


@nb.njit(cache=True, error_model="numpy")
def eval_on_grid(ops: np.ndarray, consts: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """Values of one compiled expression at every time of ``ts`` (a float64 array)."""
    stack = np.empty(STACK)
    out = np.empty(ts.shape[0])
    for i in range(ts.shape[0]):
        out[i] = eval_program(ops, consts, 0, ops.shape[0], ts[i], stack)
    return out


def pack_schedules(
    items: list[tuple[int, np.ndarray, np.ndarray]],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Concatenate programs for several parameters.

    Parameters
    ----------
    items : list of (param_index, ops, consts)

    Returns
    -------
    index : int64 (m,)
        Entry of ``p`` each schedule writes.
    bounds : int64 (m + 1,)
        Rows of ``ops`` of schedule ``j`` are ``bounds[j]:bounds[j+1]``.
    ops : int64 (rows, 2)
    consts : float64
    """
    index = np.array([it[0] for it in items], dtype=np.int64)
    all_ops, all_consts, bounds = [], [], [0]
    offset = 0
    for _, ops, consts in items:
        shifted = ops.copy()
        shifted[shifted[:, 0] == PUSH, 1] += offset
        all_ops.append(shifted)
        all_consts.append(consts)
        offset += consts.shape[0]
        bounds.append(bounds[-1] + ops.shape[0])
    ops_arr = np.concatenate(all_ops) if all_ops else np.zeros((0, 2), dtype=np.int64)
    consts_arr = np.concatenate(all_consts) if all_consts else np.zeros(0)
    return (
        index,
        np.asarray(bounds, dtype=np.int64),
        np.ascontiguousarray(ops_arr, dtype=np.int64),
        np.ascontiguousarray(consts_arr, dtype=np.float64),
    )

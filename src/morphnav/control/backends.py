"""Solver back-ends behind one small interface.

A back-end takes the problem (:class:`~morphnav.control.ocp.TrackingOCP`) once and then
solves it from a primal/dual initial guess, bounds and parameters:

``FusedRTIBackend`` (``SolverSettings(mode="rti", rti_impl="fused")``, the default)
    The real-time iteration of ``RTIBackend`` (same QP, same hpipm options, the same step
    to the last bit) in one compiled call per step: the QP data function and CasADi's
    hpipm interface, generated as C together (CasADi 3.8 generates C for its hpipm
    interface) and linked against the hpipm and BLASFEO libraries CasADi ships. hpipm's return
    flag and iteration count are kept by the generated code for Python to read (CasADi's
    generated interface would otherwise turn every flag but success into an evaluation
    error, losing the step of an inexact QP). Falls back on ``RTIBackend`` with a warning
    where that cannot be built (no hpipm headers or libraries, code not recognised).
``RTIBackend`` (``rti_impl="conic"``)
    The real-time iteration: one Gauss-Newton SQP step with CasADi's ``hpipm``, full step.
    One compiled function (:meth:`TrackingOCP.qp_function`: generated C, built once with
    gcc and cached on disk by :func:`morphnav.dynamics.compiled.compile_function`) writes
    the QP (Gauss-Newton Hessian, gradient, constraint Jacobian, bounds of the step) into
    the input buffers of ``casadi.conic('hpipm')`` with the OCP structure passed
    explicitly; both are called through ``Function.buffer()`` on preallocated NumPy
    arrays. This is the step ``sqpmethod`` with ``max_iter = 1`` computes (identical to
    rounding), without its second evaluation of the Jacobian at the new point and its
    per-call conversions.
``SqpRTIBackend`` (``rti_impl="sqpmethod"``)
    The same step through ``casadi.nlpsol('sqpmethod')`` (``qpsol = hpipm``, Gauss-Newton
    ``hess_lag``, ``max_iter = 1``, no line search), compiled ``jac_fg`` and ``hess_lag``.
``FatropBackend``
    fatrop (structure detection ``auto``), exact Hessian, iterated to convergence.
``IpoptBackend``
    IPOPT with MUMPS, exact Hessian, to convergence: the robust reference.

Each returns a :class:`SolveResult`. A back-end never raises on a numerical failure; it
reports ``success = False``.

Statuses (:attr:`SolveResult.status`; the solver's own text is kept in
:attr:`SolveResult.raw_status`):

``"rti"``
    RTI step applied: the QP was solved and the step is finite and within the bounds.
``"rti_inexact"``
    RTI step applied, but hpipm stopped at its iteration limit (``qp_max_iter``) before its
    tolerances; the step is finite and within the bounds.
``"solved"``
    A converged mode converged.
``"failed: <reason>"``
    Not applied: ``qp_min_step`` / ``qp_nan`` (hpipm's failure flags), ``non_finite_step``,
    ``step_out_of_bounds`` (a bound violated by more than ``step_bound_tol``, or an
    unbounded step), ``exception: <text>``, or the converged solver's status text.
"""

from __future__ import annotations

import ctypes
import re
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from morphnav.control.jitcache import jit_options
from morphnav.control.ocp import TrackingOCP
from morphnav.control.settings import SolverSettings
from morphnav.dynamics.compiled import CompilerMissing, compile_library, compiled_or_plain

__all__ = ["SolveResult", "Backend", "FusedRTIBackend", "RTIBackend", "SqpRTIBackend",
           "FatropBackend", "IpoptBackend", "make_backend", "HPIPM_STATUS"]

#: hpipm's return flags.
HPIPM_STATUS = {0: "success", 1: "max_iter", 2: "min_step", 3: "nan"}
_RAW = {k: f"hpipm: {v}" for k, v in HPIPM_STATUS.items()}
#: A step component beyond this is taken as unbounded (CasADi's hpipm interface replaces
#: infinite bounds by 1e8).
UNBOUNDED_STEP = 1e6


@dataclass
class SolveResult:
    """The outcome of one solve.

    Attributes
    ----------
    w : numpy.ndarray
        Primal solution (decision vector, stage-wise order).
    lam_g, lam_x : numpy.ndarray
        Multipliers of the constraints and of the variable bounds.
    success : bool
        The result may be applied (for RTI: the step is finite and bounded).
    status : str
        ``"rti"``, ``"rti_inexact"``, ``"solved"`` or ``"failed: <reason>"`` (see the module
        documentation).
    iterations : int
        Iterations taken (SQP iterations for RTI, interior-point iterations otherwise).
    wall_time : float
        Wall time of the solve (s), measured around the call.
    raw_status : str
        The solver's own status (``"hpipm: success"``, ``"hpipm: max_iter"``, ... for the
        RTI's QP; ``sqpmethod``/fatrop/IPOPT return status otherwise).
    qp_iterations : int
        RTI: hpipm's interior-point iterations (0 otherwise).
    """

    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    success: bool
    status: str
    iterations: int
    wall_time: float
    raw_status: str = ""
    qp_iterations: int = 0


class Backend:
    """Interface: ``solve(w0, lam_g0, lam_x0, lbw, ubw, P) -> SolveResult``."""

    name = "base"

    def __init__(self, ocp: TrackingOCP, settings: SolverSettings):
        self.ocp = ocp
        self.settings = settings
        self.lbg, self.ubg = ocp.constraint_bounds()

    def solve(self, w0, lam_g0, lam_x0, lbw, ubw, P) -> SolveResult:  # pragma: no cover
        """One solve of the OCP from a warm start.

        Parameters
        ----------
        w0 : ndarray, shape (n_w,)
            Initial guess of the stage-ordered variables ``[x0, u0, x1, ...]`` (SI).
        lam_g0, lam_x0 : ndarray
            Initial constraint and bound multipliers.
        lbw, ubw : ndarray, shape (n_w,)
            Variable bounds (x0 fixed through them), SI.
        P : ndarray
            Parameters: the moving points, segments and references of every stage.

        Returns
        -------
        SolveResult
            The new variables and multipliers, the status, iterations and wall time (s).
        """
        raise NotImplementedError

    def _call(self, solver, w0, lam_g0, lam_x0, lbw, ubw, P):
        t0 = time.perf_counter()
        try:
            out = solver(x0=w0, lam_g0=lam_g0, lam_x0=lam_x0, lbx=lbw, ubx=ubw,
                         lbg=self.lbg, ubg=self.ubg, p=P)
            err = None
        except RuntimeError as exc:  # evaluation errors (NaN in a function, ...)
            out, err = None, str(exc).splitlines()[-1][:200]
        wall = time.perf_counter() - t0
        if out is None:
            n = self.ocp.n_w
            nan = np.full(n, np.nan)
            return SolveResult(nan, np.full(self.ocp.n_g, np.nan), nan, False,
                               f"failed: exception: {err}", 0, wall, f"exception: {err}")
        st = solver.stats()
        w = np.asarray(out["x"]).ravel()
        raw = str(st.get("return_status", ""))
        return SolveResult(w, np.asarray(out["lam_g"]).ravel(), np.asarray(out["lam_x"]).ravel(),
                           bool(st.get("success", False)), raw, int(st.get("iter_count", 0)),
                           wall, raw)


def _hpipm_options(settings: SolverSettings) -> dict:
    tol = settings.qp_tol
    return {"iter_max": settings.qp_max_iter, "res_g_max": tol, "res_b_max": tol,
            "res_d_max": tol, "res_m_max": tol, "mode": settings.qp_mode, "warm_start": 0}


def _step_check(settings: SolverSettings, dw, lbx, ubx) -> str | None:
    """None if the step ``dw`` is finite and within ``[lbx, ubx]`` (tolerance
    ``step_bound_tol``), else the failure reason."""
    if not np.isfinite(dw).all():
        return "non_finite_step"
    tol = settings.step_bound_tol
    if (np.abs(dw).max(initial=0.0) > UNBOUNDED_STEP or (lbx - dw).max(initial=0.0) > tol
            or (dw - ubx).max(initial=0.0) > tol):
        return "step_out_of_bounds"
    return None


class _NnzBuffer:
    """A CasADi function called through ``Function.buffer()`` on preallocated arrays of
    the nonzeros of each input and output (sparse arguments included)."""

    def __init__(self, fun: ca.Function, inputs: dict | None = None):
        self.fun = fun
        self._buf, self._eval = fun.buffer()
        inputs = inputs or {}
        self.inputs = [inputs.get(fun.name_in(i), None) for i in range(fun.n_in())]
        for i in range(fun.n_in()):
            if self.inputs[i] is None:
                self.inputs[i] = np.zeros(fun.nnz_in(i))
            assert self.inputs[i].size == fun.nnz_in(i) and self.inputs[i].flags.c_contiguous
            self._buf.set_arg(i, memoryview(self.inputs[i]))
        self.outputs = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        for i, a in enumerate(self.outputs):
            self._buf.set_res(i, memoryview(a))

    def __call__(self) -> None:
        self._eval()


class RTIBackend(Backend):
    """The real-time iteration: one Gauss-Newton QP per call, built by one compiled
    function and solved by ``casadi.conic('hpipm')``, both through preallocated buffers.

    The QP data function's outputs are the very arrays bound as the conic's inputs, so a
    step is: copy ``w0``, ``P``, ``lbw``, ``ubw`` in; evaluate the QP data; solve the QP;
    ``w = w0 + dw``. ``iterations`` is 1 (one SQP iteration); hpipm's iterations are in
    ``qp_iterations``.
    """

    name = "rti"

    def __init__(self, ocp: TrackingOCP, settings: SolverSettings):
        super().__init__(ocp, settings)
        qpf = ocp.qp_function()
        self._qp = _NnzBuffer(compiled_or_plain(qpf))
        self.conic = _rti_conic(ocp, settings, qpf)
        # Called inside a one-node MX function. A buffer of the conic itself is wrong from
        # its second call on (CasADi 3.8's hpipm interface accumulates into its result
        # arrays and keeps per-memory state; measured: steps off by metres, zeroing the
        # outputs does not help); through the MX function every call is a fresh plain call
        # (same step as sqpmethod's to rounding, tested) at no measurable cost.
        names = qpf.name_out()
        sym = {n: ca.MX.sym(n, self.conic.sparsity_in(n)) for n in names}
        sol = self.conic(**sym)
        self._qp_solve = ca.Function("nmpc_qp_solve", [sym[n] for n in names],
                                     [sol["x"], sol["lam_a"], sol["lam_x"]], names,
                                     ["x", "lam_a", "lam_x"])
        data = dict(zip(names, self._qp.outputs, strict=True))
        self._sol = _NnzBuffer(self._qp_solve, data)
        q_in = self._qp.inputs
        self._w_in, self._lbw_in, self._ubw_in = q_in[0], q_in[2], q_in[3]
        # the parameter matrix as a (n_par, N+1) view of its column-major input buffer
        self._P_in = q_in[1].reshape((ocp.n_par, ocp.N + 1), order="F")
        assert np.shares_memory(self._P_in, q_in[1])
        self._dw, self._lam_a, self._lam_x = self._sol.outputs
        self._lbx, self._ubx = data["lbx"], data["ubx"]
        self._mem: int | None = None

    def _qp_stats(self) -> dict:
        # The conic's statistics live in the memory the wrapping MX function checked out
        # (not the default memory 0): find it once.
        if self._mem is None:
            for i in range(1, 8):
                try:
                    st = self.conic.stats(i)
                except RuntimeError:
                    continue
                self._mem = i
                return st
            return {}
        return self.conic.stats(self._mem)

    def solve(self, w0, lam_g0, lam_x0, lbw, ubw, P) -> SolveResult:
        t0 = time.perf_counter()
        np.copyto(self._w_in, w0)
        np.copyto(self._P_in, P)
        np.copyto(self._lbw_in, lbw)
        np.copyto(self._ubw_in, ubw)
        try:
            self._qp()
            self._sol()
            err = None
        except RuntimeError as exc:  # pragma: no cover - evaluation errors
            err = str(exc).splitlines()[-1][:200]
        dw = self._dw
        w = self._w_in + dw
        if err is not None:  # pragma: no cover
            n = self.ocp.n_w
            return SolveResult(np.full(n, np.nan), np.full(self.ocp.n_g, np.nan),
                               np.full(n, np.nan), False, f"failed: exception: {err}", 1,
                               time.perf_counter() - t0, f"exception: {err}")
        st = self._qp_stats()
        return _rti_result(self.settings, t0, w, dw, self._lbx, self._ubx, self._lam_a,
                           self._lam_x, int(st.get("return_status", -1)),
                           int(st.get("iter_count", 0)))


def _rti_result(settings, t0, w, dw, lbx, ubx, lam_a, lam_x, flag: int, qp_iter: int
                ) -> SolveResult:
    """The :class:`SolveResult` of an RTI step ``dw`` (``w = w0 + dw``) with hpipm's return
    ``flag`` (-1: unknown) and iterations; ``t0`` the step's start (``perf_counter``, s)."""
    reason = _step_check(settings, dw, lbx, ubx)
    if reason is None and flag in (2, 3):
        reason = f"qp_{HPIPM_STATUS[flag]}"
    if reason is None:  # flag 0 (or -1: statistics unavailable) is a solved QP
        status, ok = ("rti_inexact" if flag == 1 else "rti"), True
    else:
        status, ok = f"failed: {reason}", False
    raw = _RAW.get(flag, "hpipm: unknown")
    wall = time.perf_counter() - t0  # the whole step: copies, QP data, QP, checks
    return SolveResult(w, lam_a.copy(), lam_x.copy(), ok, status, 1, wall, raw, qp_iter)


def _hpipm_dir() -> Path:
    """CasADi's directory holding hpipm's headers (``include/``) and libraries."""
    d = Path(ca.__file__).parent
    if not (d / "include" / "hpipm_d_ocp_qp_ipm.h").is_file() or not list(d.glob("libhpipm.*")):
        raise RuntimeError(f"no hpipm headers or library in {d}")
    return d


def _hpipm_flags() -> list[str]:
    """Compiler arguments for C that calls hpipm: CasADi's shipped headers and libraries."""
    d = _hpipm_dir()
    return [f"-I{d / 'include'}", f"-L{d}", "-lhpipm", "-lblasfeo", f"-Wl,-rpath,{d}"]


# CasADi's generated hpipm call: every flag but success (max_iter too) is an evaluation error
_QP_FAIL = ("  casadi_hpipm_solve(&d, arg, res, iw, w);\n"
            "  if (d.return_status!=0) {\n    return -1;\n  }\n")
# ... and its solver options, copied over the ones hpipm made
_ARG_COPY = "    memcpy(&myarg, &p->hpipm_options, sizeof(struct d_ocp_qp_ipm_arg));\n"


def _unset_arg_fields(src: str) -> list[str]:
    """The fields of hpipm's ``d_ocp_qp_ipm_arg`` (from the header compiled against) that
    the generated code leaves unset: CasADi 3.8 generates the options of an older hpipm, so
    ``dual_gap_max``, ``lam0_min``, ``t0_min``, ``t0_init`` and ``update_fact_exit`` would be
    whatever was on the stack (measured: a different step, hpipm ``min_step``, on some
    first calls)."""
    header = (_hpipm_dir() / "include" / "hpipm_d_ocp_qp_ipm.h").read_text()
    body = re.search(r"struct d_ocp_qp_ipm_arg\s*\{(.*?)\};", header, re.S)
    if body is None:
        raise RuntimeError("hpipm's d_ocp_qp_ipm_arg not found in its header")
    fields = re.findall(r"^\s*(?:double|int|hpipm_size_t)\s+(\w+);", body.group(1), re.M)
    return [f for f in fields if f"p.hpipm_options.{f} =" not in src]


def _patch_hpipm_call(name: str):
    """A source patch for :func:`compile_library` of CasADi's generated hpipm call.

    - hpipm's return flag and iteration count are kept in a static array that the
      function ``<name>_qp_status()`` returns, and the solve completes whatever the flag
      (the caller judges it);
    - the solver options the generated code does not set take hpipm's defaults for the
      mode, as in CasADi's own interface (``d_ocp_qp_ipm_arg_set_default``).
    """
    def patch(src: str) -> str:
        if (src.count(_QP_FAIL) != 1 or src.count(_ARG_COPY) != 1
                or "#include <stdlib.h>\n" not in src):
            raise RuntimeError("CasADi's generated hpipm call not recognised")
        src = src.replace("#include <stdlib.h>\n",
                          "#include <stdlib.h>\nstatic int morphnav_qp_status[2];\n", 1)
        src = src.replace(_QP_FAIL, "  casadi_hpipm_solve(&d, arg, res, iw, w);\n"
                          "  morphnav_qp_status[0] = d.return_status;\n"
                          "  morphnav_qp_status[1] = d.iter_count;\n")
        keep = "".join(f"    myarg.{f} = dflt.{f};\n" for f in _unset_arg_fields(src))
        src = src.replace(_ARG_COPY, "    d_ocp_qp_ipm_arg_set_default((enum hpipm_mode) "
                          "p->hpipm_options.mode, &myarg);\n"
                          "    struct d_ocp_qp_ipm_arg dflt = myarg;\n" + _ARG_COPY + keep)
        return src + (f"\nCASADI_SYMBOL_EXPORT int* {name}_qp_status(void) "
                      "{ return morphnav_qp_status; }\n")
    return patch


def _rti_conic(ocp: TrackingOCP, settings: SolverSettings, qpf: ca.Function) -> ca.Function:
    """``casadi.conic('hpipm')`` for the QP of ``qpf`` with the OCP structure given."""
    st = ocp.structure()
    opts = {"N": st["N"], "nx": st["nx"], "nu": st["nu"], "ng": st["ng"],
            "hpipm": _hpipm_options(settings), "error_on_fail": False,
            "print_time": False, "print_problem": False}
    return ca.conic("nmpc_qp", "hpipm", {"h": qpf.sparsity_out("h"), "a": qpf.sparsity_out("a")},
                    opts)


class FusedRTIBackend(Backend):
    """The real-time iteration in one compiled call per step (see the module).

    ``(w0, P, lbw, ubw) -> (dw, lam_a, lam_x, lbx, ubx)``: the Gauss-Newton QP at ``w0``
    (:meth:`TrackingOCP.qp_function`) solved by hpipm, generated as one C function, built
    with gcc against CasADi's hpipm and BLASFEO, cached on disk and called through
    ``Function.buffer()``; hpipm's flag and iterations are read from the library (two
    integers: one process calls one step at a time). The step, its checks and statuses are
    those of :class:`RTIBackend` (tested to the last bit).

    Raises
    ------
    RuntimeError, CompilerMissing
        When the function cannot be built (:func:`make_backend` then uses
        :class:`RTIBackend`).
    """

    name = "rti"

    def __init__(self, ocp: TrackingOCP, settings: SolverSettings):
        super().__init__(ocp, settings)
        qpf = ocp.qp_function()
        conic = _rti_conic(ocp, settings, qpf)
        names = ["w", "p", "lbw", "ubw"]
        sym = [ca.MX.sym(n, qpf.sparsity_in(n)) for n in names]
        q = dict(zip(qpf.name_out(), qpf(*sym), strict=True))
        sol = conic(**q)
        fun = ca.Function("nmpc_rti_step", sym,
                          [sol["x"], sol["lam_a"], sol["lam_x"], q["lbx"], q["ubx"]],
                          names, ["dw", "lam_a", "lam_x", "lbx", "ubx"])
        lib = compile_library(fun, patch=_patch_hpipm_call(fun.name()), flags=_hpipm_flags())
        self._step = _NnzBuffer(ca.external(fun.name(), str(lib)))
        status = getattr(ctypes.CDLL(str(lib)), f"{fun.name()}_qp_status")
        status.restype = ctypes.POINTER(ctypes.c_int * 2)
        self._status = status().contents  # the library's own array (same handle as CasADi's)
        q_in = self._step.inputs
        self._w_in, self._lbw_in, self._ubw_in = q_in[0], q_in[2], q_in[3]
        self._P_in = q_in[1].reshape((ocp.n_par, ocp.N + 1), order="F")
        assert np.shares_memory(self._P_in, q_in[1])
        self._dw, self._lam_a, self._lam_x, self._lbx, self._ubx = self._step.outputs

    def solve(self, w0, lam_g0, lam_x0, lbw, ubw, P) -> SolveResult:
        t0 = time.perf_counter()
        np.copyto(self._w_in, w0)
        np.copyto(self._P_in, P)
        np.copyto(self._lbw_in, lbw)
        np.copyto(self._ubw_in, ubw)
        st = self._status
        st[0], st[1] = -1, 0
        self._step()
        if self._step._buf.ret() != 0:  # pragma: no cover - evaluation errors
            n = self.ocp.n_w
            return SolveResult(np.full(n, np.nan), np.full(self.ocp.n_g, np.nan),
                               np.full(n, np.nan), False, "failed: exception: evaluation",
                               1, time.perf_counter() - t0, "exception: evaluation")
        dw = self._dw
        return _rti_result(self.settings, t0, self._w_in + dw, dw, self._lbx, self._ubx,
                           self._lam_a, self._lam_x, st[0], st[1])


class SqpRTIBackend(Backend):
    """The same RTI step through ``sqpmethod`` + ``hpipm`` (one SQP iteration), compiled."""

    name = "rti"

    def __init__(self, ocp: TrackingOCP, settings: SolverSettings, *,
                 options: dict | None = None):
        super().__init__(ocp, settings)
        fn = ocp.functions()
        # The oracle stays symbolic (sqpmethod builds nlp_grad from it at set-up); every
        # function evaluated per step is given compiled.
        nlp = fn.nlp
        jac = compiled_or_plain(fn.jac_fg)
        hess = compiled_or_plain(fn.hess_gn)
        st = ocp.structure()
        opts = {
            "qpsol": "hpipm",
            "qpsol_options": {"N": st["N"], "nx": st["nx"], "nu": st["nu"],
                              "ng": st["ng"], "hpipm": _hpipm_options(settings),
                              "error_on_fail": False, "print_time": False,
                              "print_problem": False},
            "hess_lag": hess, "jac_fg": jac,
            "max_iter": 1, "max_iter_ls": 0, "print_header": False, "print_iteration": False,
            "print_status": False, "print_time": False, "error_on_fail": False,
            "calc_lam_p": False, "calc_f": False, "calc_g": False,
            "tol_pr": 1e-8, "tol_du": 1e-8,
        }
        opts |= options or {}
        self.solver = ca.nlpsol("nmpc_rti", "sqpmethod", nlp, opts)

    def solve(self, w0, lam_g0, lam_x0, lbw, ubw, P) -> SolveResult:
        res = self._call(self.solver, w0, lam_g0, lam_x0, lbw, ubw, P)
        if res.status.startswith("failed"):
            return res
        # One iteration is the design: hitting the iteration limit is a normal RTI step.
        ok_status = res.raw_status.lower() in ("maximum_iterations_exceeded", "solve_succeeded")
        dw = res.w - np.asarray(w0, dtype=float)
        reason = _step_check(self.settings, dw, np.asarray(lbw) - w0, np.asarray(ubw) - w0)
        if reason is None and not (res.success or ok_status):
            reason = res.raw_status or "unknown"
        res.success = reason is None
        res.status = "rti" if reason is None else f"failed: {reason}"
        return res


class _ConvergedBackend(Backend):
    plugin = ""
    gap_sign = 1.0

    def _options(self) -> dict:  # pragma: no cover
        raise NotImplementedError

    def __init__(self, ocp: TrackingOCP, settings: SolverSettings):
        super().__init__(ocp, settings)
        fn = ocp.functions(self.gap_sign)
        self._gap_mask = np.ones(ocp.n_g)
        per = ocp.nX + ocp.ng_stage
        for k in range(ocp.N):
            self._gap_mask[k * per:k * per + ocp.nX] = self.gap_sign
        opts = {"expand": True, "print_time": False, "error_on_fail": False,
                "calc_lam_p": False}
        if settings.jit:
            # Compiled: CasADi's JIT (gcc -O2) through the caching wrapper of
            # :mod:`.jitcache` (compiled once per problem, kept on disk). The problem stays an
            # MX graph of the SX stage functions (``expand=False``): the generated C holds
            # each stage function once, called in loops. Expanding the whole horizon to SX
            # with its exact Hessian gives ~40 MB of C that gcc takes minutes and > 4 GB to
            # compile (measured for N = 20 with filter states).
            opts |= {"expand": False} | jit_options("-O2")
        opts |= self._options()
        self.solver = ca.nlpsol(f"nmpc_{self.name}", self.plugin, fn.nlp, opts)

    def solve(self, w0, lam_g0, lam_x0, lbw, ubw, P) -> SolveResult:
        m = self._gap_mask  # multipliers are exchanged in the hpipm sign convention
        res = self._call(self.solver, w0, np.asarray(lam_g0) * m, lam_x0, lbw, ubw, P)
        res.lam_g = res.lam_g * m
        if res.status.startswith("failed"):
            return res
        res.success = res.success and bool(np.isfinite(res.w).all())
        res.status = "solved" if res.success else f"failed: {res.raw_status or 'non_finite'}"
        return res


class FatropBackend(_ConvergedBackend):
    """fatrop, exact Hessian, converged (structure detected from the stage-wise layout)."""

    name = "fatrop"
    plugin = "fatrop"
    gap_sign = -1.0     # fatrop detects gaps written as x_{k+1} - F(x_k, u_k)

    def _options(self) -> dict:
        s = self.settings
        lbg, ubg = self.ocp.constraint_bounds()
        return {"structure_detection": "auto", "equality": [bool(v) for v in lbg == ubg],
                "fatrop": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol}}


class IpoptBackend(_ConvergedBackend):
    """IPOPT with MUMPS, exact Hessian, converged: the robust reference."""

    name = "ipopt"
    plugin = "ipopt"

    def _options(self) -> dict:
        s = self.settings
        return {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": s.max_iter, "tol": s.tol,
                          "linear_solver": "mumps"}}


def make_backend(ocp: TrackingOCP, settings: SolverSettings) -> Backend:
    """The back-end named by ``settings.mode`` (``rti``, ``fatrop``, ``ipopt``; for
    ``rti``, ``settings.rti_impl`` picks :class:`FusedRTIBackend`, :class:`RTIBackend` or
    :class:`SqpRTIBackend`)."""
    if settings.mode == "rti":
        if settings.rti_impl == "fused":
            try:
                return FusedRTIBackend(ocp, settings)
            except (RuntimeError, CompilerMissing, OSError, AttributeError) as exc:
                warnings.warn(f"one-call RTI unavailable ({str(exc)[:200]}); using the "
                              "two-call RTI (rti_impl='conic')", stacklevel=2)
                return RTIBackend(ocp, settings)
        return (SqpRTIBackend if settings.rti_impl == "sqpmethod" else RTIBackend)(ocp, settings)
    cls = {"fatrop": FatropBackend, "ipopt": IpoptBackend}[settings.mode]
    return cls(ocp, settings)

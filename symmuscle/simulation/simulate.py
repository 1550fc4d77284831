"""The simulation loop: fixed steps of an implicit integrator on a model's DAE.

Per step, as in ArtiSynth: the model's controllers ``apply(t0, t1)`` (moving
driven points to their ``t1`` values, setting excitations), then the state
advances by one Newton solve, with forces evaluated at ``t1``.  Models without
Python controllers run in batches of steps entirely inside CasADi
(``Function.mapaccum``).  Outputs are evaluated once at the end, for all
samples, by the model's output function.
"""

from __future__ import annotations

import math
import sys
import time
from typing import TYPE_CHECKING

import numpy as np

from .integrators import Stepper
from .results import SimulationResult
from .units import model_units

if TYPE_CHECKING:
    from ..model import MechModel


class SimulationError(RuntimeError):
    """A step whose Newton solve did not converge, or whose residual or
    result is not finite (NaN or inf).

    ``time`` is the start of the failed step, ``state`` the model state there
    (``name -> value``), ``residual_norm`` the scaled residual left by Newton
    (NaN when it was not finite), ``step`` the failed step's ``(t0, t1)``, and
    ``result`` a :class:`SimulationResult` with the samples up to ``time``
    (every step before the failure, outputs included).
    """

    def __init__(self, message, time, state, residual_norm, step=None, result=None):
        super().__init__(message)
        self.time = time
        self.state = state
        self.residual_norm = residual_norm
        self.step = step
        self.result = result


class _StepFailure(Exception):
    """Internal: step ``k`` failed (turned into SimulationError with the results)."""

    def __init__(self, k, reason, norm):
        super().__init__(reason)
        self.k, self.reason, self.norm = k, reason, norm


def _non_finite(names, values) -> list:
    """The names whose values are NaN or infinite."""
    values = np.asarray(values, dtype=float).reshape(-1)
    if np.all(np.isfinite(values)):       # the usual case, checked once per step
        return []
    return [f"{name} = {value!r}" for name, value in zip(names, values.tolist())
            if not math.isfinite(value)]


def _step_times(t_final, h):
    if not (isinstance(t_final, (int, float)) and math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be in (0, inf), got {t_final!r}")
    if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
        raise ValueError(f"h must be in (0, inf), got {h!r}")
    n = max(1, math.ceil(t_final / h - 1e-9))
    times = np.arange(n + 1) * float(h)
    times[-1] = t_final
    return times


class Simulator:
    """A model's DAE and integrator, built once and run any number of times.

    ``Simulator(model, h=0.01, integrator="backward_euler", stages=None,
    tol=1e-10, max_iter=50, newton="exact", compiled=False, cache_dir=None)``
    (``newton``, ``compiled``, ``cache_dir``: see
    :class:`~symmuscle.simulation.integrators.Stepper`).  The initial state is the model's state when the
    simulator is built (:attr:`x0`); :meth:`run` writes the final state back
    into the model's components and fills its output probes.
    """

    #: steps per CasADi call when the model has no Python controllers
    BATCH = 100

    def __init__(self, model, h=0.01, integrator="backward_euler", stages=None, tol=1e-10,
                 max_iter=50, newton="exact", compiled=False, cache_dir=None):
        _step_times(1.0, h)
        self.model, self.h = model, float(h)
        start = time.perf_counter()
        self.dae = model.dae()
        self.stepper = Stepper(self.dae, integrator, stages, tol, max_iter, newton, compiled,
                               cache_dir)
        self._batches = {}
        if not model.controllers() and self.stepper.function is not None:
            self._batch(self.BATCH)
        self.build_time = time.perf_counter() - start
        self.x0 = self.dae.x0.copy()

    def run(self, t_final: float, progress: bool = False) -> SimulationResult:
        """Simulate from :attr:`x0` to ``t_final``.

        Raises ``ValueError`` if the initial state, the inputs or the
        parameters are not finite, and :class:`SimulationError` (carrying the
        results up to the failure) if a step fails.
        """
        times = _step_times(t_final, self.h)
        n = len(times) - 1
        dae, controllers = self.dae, self.model.controllers()
        states = np.zeros((n + 1, dae.states.size))
        inputs = np.zeros((n + 1, dae.inputs.size))
        parameters = np.zeros((n + 1, dae.parameters.size))
        states[0], inputs[0], parameters[0] = self.x0, dae.read_inputs(), dae.read_parameters()
        self._require_finite(states[0], inputs[0], parameters[0], "initial")
        report = _Progress(n, times[-1]) if progress else None
        self.stepper.reset()
        start = time.perf_counter()
        try:
            if controllers:
                self._run_with_controllers(times, states, inputs, parameters, controllers,
                                           report)
            else:
                self._run_batched(times, states, inputs, parameters, report)
            step_time = time.perf_counter() - start
            outputs = self._outputs(times, states, inputs, parameters)
            self._check_outputs(outputs, times)
        except _StepFailure as failure:
            raise self._failure(failure, times, states, inputs, parameters,
                                time.perf_counter() - start) from None
        return self._finish(times, states, inputs, parameters, step_time, n, outputs,
                            time.perf_counter() - start - step_time)

    def _finish(self, times, states, inputs, parameters, step_time, n_steps, outputs=None,
                output_time=0.0):
        """Write the last state back, evaluate the outputs (unless given), fill the probes."""
        dae = self.dae
        start = time.perf_counter()
        dae.write_state(states[-1])
        if outputs is None:
            outputs = self._outputs(times, states, inputs, parameters)
        self._write_driven_points(outputs)
        stats = {"integrator": self.stepper.integrator, "stages": self.stepper.stages,
                 "h": self.h, "n_steps": n_steps, "build_time": self.build_time,
                 "step_time": step_time,
                 "output_time": output_time + time.perf_counter() - start,
                 "newton": self.stepper.newton, **self.stepper.counts}
        result = SimulationResult(times, states, inputs, outputs, dae.state_names,
                                  dae.input_names, stats, model_units(self.model))
        for probe in self.model.output_probes():
            probe.record(result)
        return result

    def _non_finite_inputs(self, u, p) -> list:
        """The inputs and parameters that are NaN or infinite."""
        return _non_finite(self.dae.input_names, u) + _non_finite(self.dae.parameter_names, p)

    def _require_finite(self, x, u, p, when):
        bad = _non_finite(self.dae.state_names, x) + self._non_finite_inputs(u, p)
        if bad:
            raise ValueError(f"simulate: the {when} state, inputs and parameters must be finite "
                             f"numbers (in (-inf, inf)); got {', '.join(bad)}")

    def _failure(self, failure, times, states, inputs, parameters, step_time):
        """The SimulationError for failed step ``k``, with the results of steps 0..k-1."""
        k = failure.k
        t0, t1 = times[k], times[k + 1]
        state = dict(zip(self.dae.state_names, states[k].tolist()))
        result = self._finish(times[:k + 1], states[:k + 1], inputs[:k + 1],
                              parameters[:k + 1], step_time, k)
        message = (f"{self.stepper.integrator} step from t = {t0:.6g} to {t1:.6g} failed: "
                   f"{failure.reason}; the results up to t = {t0:.6g} are in the error's "
                   f"'result'; state at t = {t0:.6g}: {state}")
        return SimulationError(message, t0, state, failure.norm, (t0, t1), result)

    # -- the two loops -----------------------------------------------------------
    def _run_with_controllers(self, times, states, inputs, parameters, controllers, report):
        dae = self.dae
        for k in range(len(times) - 1):
            t0, t1 = times[k], times[k + 1]
            dae.write_state(states[k])
            for controller in controllers:
                controller.apply(t0, t1)
            inputs[k + 1], parameters[k + 1] = dae.read_inputs(), dae.read_parameters()
            self._check_inputs(k, inputs[k + 1], parameters[k + 1])
            states[k + 1] = self._step(k, times, states, inputs, parameters)
            if report:
                report(k + 1, t1)

    def _run_batched(self, times, states, inputs, parameters, report):
        n = len(times) - 1
        inputs[1:], parameters[1:] = inputs[0], parameters[0]
        if self.stepper.function is None:            # stepped in Python
            for k in range(n):
                states[k + 1] = self._step(k, times, states, inputs, parameters)
                if report:
                    report(k + 1, times[k + 1])
            return
        k = 0
        while k < n:
            count = min(self.BATCH, n - k)
            batch = self._batch(count)
            t0 = times[k:k + count]
            h = times[k + 1:k + count + 1] - t0
            p = parameters[k:k + count].T
            x, norms = batch(states[k], t0[None, :], h[None, :], inputs[k + 1:k + count + 1].T,
                             p, p)
            x, norms = np.asarray(x).T, np.asarray(norms).reshape(-1)
            done = count
            for j in range(count):
                if not self.stepper.converged(x[j], norms[j]):
                    # the batch went on from a failed step: redo it, then batch again
                    states[k + j + 1] = self._step(k + j, times, states, inputs, parameters)
                    done = j + 1
                    break
                states[k + j + 1] = x[j]
            k += done
            if report:
                report(k, times[k])

    def _step(self, k, times, states, inputs, parameters):
        """The state after step ``k``; exact Newton's failures are solved again
        by the simplified Newton (:meth:`Stepper.rescue`) before one is an error."""
        arguments = (states[k], times[k], times[k + 1] - times[k], inputs[k + 1],
                     parameters[k], parameters[k + 1])
        x1, norm = self.stepper(*arguments)
        if self.stepper.newton == "exact" and not self.stepper.converged(x1, norm):
            x1, norm = self.stepper.rescue(*arguments)
        self._check(norm, x1, k)
        return x1

    def _batch(self, count):
        if count not in self._batches:
            self._batches[count] = self.stepper.function.mapaccum(count)
        return self._batches[count]

    def _check_outputs(self, outputs, times):
        """Every output must be finite (a NaN driven point, say, can leave the
        residual finite); the first sample with a non-finite output fails the
        step that led to it."""
        bad = np.zeros(len(times), dtype=bool)
        for values in outputs.values():
            values = np.asarray(values).reshape(len(times), -1)
            bad |= ~np.all(np.isfinite(values), axis=1)
        if not bad.any():
            return
        k = int(np.argmax(bad))
        names = [name for name, values in outputs.items()
                 if not np.all(np.isfinite(np.asarray(values).reshape(len(times), -1)[k]))]
        if k == 0:
            raise ValueError(f"simulate: the initial outputs {names} are not finite "
                             "(check the initial state, prescribed motions and properties)")
        raise _StepFailure(k - 1, f"outputs at t = {times[k]:.6g} are not finite "
                           f"({', '.join(names[:5])}{' ...' if len(names) > 5 else ''})",
                           math.nan)

    def _check_inputs(self, k, u, p):
        """Inputs and parameters set by the controllers for step ``k`` must be finite."""
        bad = self._non_finite_inputs(u, p)
        if bad:
            raise _StepFailure(k, "the controllers set non-finite inputs or parameters "
                               f"({', '.join(bad)})", math.nan)

    def _check(self, norm, x1, k):
        """Step ``k`` converged: a finite residual within tolerance and a finite state."""
        tol, max_iter = self.stepper.tol, self.stepper.max_iter
        if not math.isfinite(norm):
            raise _StepFailure(k, "the residual is not finite (NaN or inf: check the inputs, "
                               "material properties and the state)", math.nan)
        bad = _non_finite(self.dae.state_names, x1)
        if bad:
            raise _StepFailure(k, f"the new state is not finite ({', '.join(bad)})", norm)
        if not norm <= tol:
            raise _StepFailure(k, f"Newton did not converge (scaled residual norm {norm:.3g} > "
                               f"tol {tol:.3g} after at most {max_iter} iterations)", norm)

    def _write_driven_points(self, outputs):
        """Leave symbolically driven particles at their final position and velocity."""
        for particle in self.model.particles():
            if particle.has_prescribed_motion():
                particle.set_position(outputs[f"{particle.name}.position"][-1])
                particle.set_velocity(outputs[f"{particle.name}.velocity"][-1])

    def _outputs(self, times, states, inputs, parameters) -> dict:
        dae = self.dae
        n, names = len(times), list(dae.outputs)
        values = dae.output_function(names).map(n)(
            np.zeros((dae.nx, n)), states.T, np.zeros((dae.nz, n)), inputs.T, parameters.T,
            times[None, :])
        values = values if isinstance(values, (list, tuple)) else [values]
        columns = [np.asarray(value).T for value in values]
        return {name: (column[:, 0] if column.shape[1] == 1 else column)
                for name, column in zip(names, columns)}


class _Progress:
    """Prints progress to stderr about every 10 % of the steps."""

    def __init__(self, n, t_final):
        self.n, self.t_final, self.start = n, t_final, time.perf_counter()
        self.every, self.next = max(1, n // 10), max(1, n // 10)

    def __call__(self, k, t):
        if k >= self.next or k == self.n:
            elapsed = time.perf_counter() - self.start
            print(f"  t = {t:.4g} / {self.t_final:.4g} s ({100 * k / self.n:.0f} %, "
                  f"{elapsed:.2f} s)", file=sys.stderr)
            self.next = k + self.every


def simulate(model: MechModel, t_final: float, h: float = 0.01, integrator: str = "backward_euler",
             *, stages: int | None = None, tol: float = 1e-10, max_iter: int = 50,
             newton: str = "exact", compiled: bool = False, cache_dir: str | None = None,
             progress: bool = False) -> SimulationResult:
    """Simulate ``model`` from its current state to ``t_final`` with fixed steps ``h``.

    ``integrator`` is ``"backward_euler"`` (ArtiSynth's default) or
    ``"radau_iia"`` (``stages`` stages, default 3, order 5).  Each step is one
    Newton solve of the discretized residual; a step that does not reach the
    residual tolerance ``tol`` (relative to each row's scale, see
    :func:`~symmuscle.simulation.integrators.build_step_function`), or whose
    residual or state is NaN or infinite, raises :class:`SimulationError` with
    the time, the state and the results computed so far (``error.result``).
    Non-finite initial states, inputs or parameters raise ``ValueError``.  A
    last shorter step ends exactly at ``t_final``.  With the default
    ``newton="exact"``, a step that Newton does not converge in (it can
    cycle at a kink of the residual, e.g. where a path changes sides of a
    wrap surface) is solved again by the simplified Newton before it is an
    error; ``result.stats["rescued_steps"]`` counts them.

    For heavy models (many wraps): ``newton="simplified"`` keeps the
    residual's Jacobian over Newton iterations and steps, and
    ``compiled=True`` (with it) runs generated C, cached in ``cache_dir``
    (see :class:`~symmuscle.simulation.integrators.Stepper`); the tolerance
    decides the result as before.
    """
    return Simulator(model, h, integrator, stages, tol, max_iter, newton, compiled,
                     cache_dir).run(t_final, progress)

"""Pinocchio-backed functions as CasADi Functions with exact Jacobians.

PyPI's ``pin`` has no ``pinocchio.casadi``; :class:`JacobianCallback` wraps
any function that returns its value together with its Jacobians, so that
CasADi's AD (and IPOPT) can use it like a native Function.
"""

from __future__ import annotations

from typing import Callable, Optional, Sequence

import casadi
import numpy as np

ValueAndJacobians = Callable[..., tuple[np.ndarray, Sequence[np.ndarray]]]


class JacobianCallback(casadi.Callback):
    """A CasADi Function y = f(x1, …, xn) whose Jacobian ∂y/∂xi comes with the value.

    Args:
        name: The Function's name.
        input_sizes: Sizes of the column-vector inputs.
        output_size: Size of the column-vector output.
        evaluate: evaluate(*inputs) → (y, [∂y/∂x1, …, ∂y/∂xn]) with numpy arrays.
        value: value(*inputs) → y alone, where it costs much less than ``evaluate`` (central
            differences): an evaluation without the Jacobian (IPOPT's line search) then calls it.
    """

    def __init__(
        self, name: str, input_sizes: Sequence[int], output_size: int, evaluate: ValueAndJacobians, value: Optional[Callable] = None
    ):
        casadi.Callback.__init__(self)
        self.input_sizes = list(input_sizes)
        self.output_size = output_size
        self._evaluate, self._value = evaluate, value
        self._cache_key = None
        self._cache_value = None
        self._value_cache: tuple = (None, None)  # (key, y) of the last value-only evaluation
        self._jacobian = None
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return len(self.input_sizes)

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return casadi.Sparsity.dense(self.input_sizes[i], 1)

    def get_sparsity_out(self, i):
        return casadi.Sparsity.dense(self.output_size, 1)

    def value_and_jacobians(self, *inputs):
        """Cached evaluate(): IPOPT asks for the value and the Jacobian at the same point."""
        arrays = [np.asarray(x, dtype=float).ravel() for x in inputs]
        key = b"".join(a.tobytes() for a in arrays)
        if key != self._cache_key:
            self._cache_value = self._evaluate(*arrays)
            self._cache_key = key
        return self._cache_value

    def value_of(self, *inputs) -> np.ndarray:
        """y alone: the cached evaluate()'s, else value()'s where given (cached too), else evaluate()'s."""
        arrays = [np.asarray(x, dtype=float).ravel() for x in inputs]
        key = b"".join(a.tobytes() for a in arrays)
        if key == self._cache_key or self._value is None:
            return self.value_and_jacobians(*arrays)[0]
        if key != self._value_cache[0]:
            self._value_cache = (key, np.asarray(self._value(*arrays), dtype=float))
        return self._value_cache[1]

    def has_eval_buffer(self):
        return True

    def eval_buffer(self, arg, res):
        """Copy-free evaluation on CasADi's own buffers (column-major nonzeros)."""
        if res[0] is not None:  # None: CasADi does not need this output
            np.frombuffer(res[0], dtype=float)[:] = self.value_of(*(np.frombuffer(a, dtype=float) for a in arg))
        return 0

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        owner = self

        class Jacobian(casadi.Callback):
            def __init__(self):
                casadi.Callback.__init__(self)
                self.construct(name, {"enable_fd": False})

            def get_n_in(self):
                return len(owner.input_sizes) + 1

            def get_n_out(self):
                return len(owner.input_sizes)

            def get_sparsity_in(self, i):
                size = owner.input_sizes[i] if i < len(owner.input_sizes) else owner.output_size
                return casadi.Sparsity.dense(size, 1)

            def get_sparsity_out(self, i):
                return casadi.Sparsity.dense(owner.output_size, owner.input_sizes[i])

            def has_eval_buffer(self):
                return True

            def eval_buffer(self, arg, res):
                inputs = [np.frombuffer(a, dtype=float) for a in arg[: len(owner.input_sizes)]]
                _, jacobians = owner.value_and_jacobians(*inputs)
                for buffer, jacobian in zip(res, jacobians):
                    if buffer is not None:  # None: CasADi does not need this block
                        np.frombuffer(buffer, dtype=float)[:] = np.ravel(jacobian, order="F")
                return 0

        self._jacobian = Jacobian()
        return self._jacobian

"""The compiled equilibrium functions, shared between materials of equal
properties, are safe when materials are solved from several threads."""

import math
import threading

import pytest

import symmuscle as sm
from symmuscle.materials import equilibrium

LENGTHS = [0.45 + 0.004 * k for k in range(200)]


def static_lengths(cls):
    material = cls(10.0, 0.5, 0.5, math.radians(20.0))
    return [material.compute_lm_with_constant_vm(l, 0.0, 0.8) for l in LENGTHS]


@pytest.mark.parametrize("cls", [sm.Millard2012AxialMuscle, sm.Thelen2003AxialMuscle])
def test_concurrent_solves_equal_serial_solves(cls):
    serial = static_lengths(cls)
    results, errors = {}, []
    start = threading.Barrier(6)

    def work(index):
        try:
            start.wait()
            results[index] = static_lengths(cls)
        except Exception as error:  # reported below
            errors.append(error)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    assert all(results[i] == serial for i in range(6))


def test_each_thread_has_its_own_cache():
    material = sm.Millard2012AxialMuscle(10.0, 0.5, 0.5, 0.3)
    material.compute_lm_with_constant_vm(0.9, 0.0, 1.0)
    main_cache = equilibrium._function_cache()
    seen = []
    thread = threading.Thread(target=lambda: seen.append(equilibrium._function_cache()))
    thread.start()
    thread.join()
    assert main_cache and seen[0] is not main_cache and seen[0] == {}

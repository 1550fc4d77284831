"""write_solution_sto places each variable on the solution's points by time
with a rounding tolerance: times that are not exactly representable and were
computed another way (0.05 * k against linspace) still meet."""

import numpy as np
import pytest

from symmuscle.opensim_io import read_storage
from symmuscle.opensim_io.trajectory import write_solution_sto


class Names:
    state_names = ["height.value"]
    input_names = ["mus.excitation"]


class TimedSolution:
    """What write_solution_sto reads of an ocp Solution: time, is_node, dae,
    time_of(name) and solution[name]; the state is on every point, the control
    on the nodes, with its times computed as 0.05 k (0.15000000000000002, ...)."""

    def __init__(self, control_times=None):
        self.time = np.linspace(0.0, 0.3, 7)
        self.is_node = np.array([True, False, True, False, True, False, True])
        self.dae = Names()
        self.values = {"height.value": np.cos(self.time),
                       "mus.excitation": np.array([0.1, 0.2, 0.3, 0.4])}
        self.control_times = 0.05 * np.array([0, 2, 4, 6]) if control_times is None \
            else control_times

    def time_of(self, name):
        return self.time if name == "height.value" else self.control_times

    def __getitem__(self, name):
        return self.values[name]


RENAME = {"height.value": "/jointset/slider/height/value", "mus.excitation": "/forceset/mus"}


def test_times_that_differ_by_rounding_meet(tmp_path):
    solution = TimedSolution()
    assert not np.all(np.isin(solution.control_times, solution.time))   # the float trap
    table = read_storage(write_solution_sto(tmp_path / "all.sto", solution, rename=RENAME,
                                            points="all"))
    np.testing.assert_array_equal(table.time, solution.time)
    np.testing.assert_array_equal(table["/jointset/slider/height/value"], np.cos(solution.time))
    control = table["/forceset/mus"]
    np.testing.assert_array_equal(control[::2], [0.1, 0.2, 0.3, 0.4])
    assert np.all(np.isnan(control[1::2]))
    nodes = read_storage(write_solution_sto(tmp_path / "nodes.sto", solution, rename=RENAME))
    np.testing.assert_array_equal(nodes["/forceset/mus"], [0.1, 0.2, 0.3, 0.4])


@pytest.mark.parametrize("times, message", [
    (np.array([0.0, 0.1, 0.2, 0.27]), "time 0.27 is not one of them"),
    (np.array([0.0, 0.1, 0.1, 0.3]), "two of its times fall on one point"),
])
def test_times_off_the_points_are_refused(tmp_path, times, message):
    with pytest.raises(ValueError, match=f"cannot place 'mus.excitation'.*{message}"):
        write_solution_sto(tmp_path / "bad.sto", TimedSolution(times), rename=RENAME)
    assert not (tmp_path / "bad.sto").exists()

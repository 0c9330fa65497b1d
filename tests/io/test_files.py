"""shipid's own files: a rudder-order sequence read from CSV (trial files: tests/test_trial.py)."""

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.io.files import read_rudder_sequence


def test_a_rudder_sequence_reads_from_csv(tmp_path):
    path = tmp_path / "orders.csv"
    path.write_text("t,delta_c_deg\n0,0\n10,-20\n60,20\n")
    sequence = read_rudder_sequence(path, execute_time=5.0)
    np.testing.assert_array_equal(sequence.time, [0.0, 10.0, 60.0])
    np.testing.assert_allclose(sequence.command, np.radians([0.0, -20.0, 20.0]))
    assert (sequence.execute_time, sequence.name) == (5.0, "orders")
    (tmp_path / "bad.csv").write_text("time,delta\n0,0\n")
    with pytest.raises(InputError, match=r"bad.csv: missing column\(s\) t, delta_c_deg"):
        read_rudder_sequence(tmp_path / "bad.csv")
    with pytest.raises(InputError, match="cannot be read"):
        read_rudder_sequence(tmp_path / "missing.csv")

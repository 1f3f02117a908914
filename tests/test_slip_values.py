"""tests/data/slip_reference.json (the sympy slip reference's values that the Rust test
generated/tests/slip_model.rs holds the generated slip model against) is what
reference/write_slip_values.py writes from the reference now."""
import json

import numpy as np

from reference import write_slip_values as W


def test_the_slip_values_file_is_the_reference_now():
    data = json.loads(W.OUT.read_text())
    stored = data["cases"] + data["loop_cases"]
    fresh = W.cases() + W.loop_cases()
    assert len(stored) == len(fresh)
    for k, (a, b) in enumerate(zip(stored, fresh)):
        assert a.keys() == b.keys(), k
        for key in a:
            if key == "params":
                assert a[key] == b[key], k
            else:
                np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-14, err_msg=f"case {k}: {key}")

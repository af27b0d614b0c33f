"""A real cluster: a Dask LocalCluster of two worker processes on this
machine runs a 40-run Monte Carlo, equal run for run, bit for bit, to the
same runs in Rust threads."""

from __future__ import annotations

import numpy as np
import distributed

import stewart


def monte_carlo(n: int) -> list[dict[str, object]]:
    # model error and sensor noise drawn per run, as examples/monte_carlo.py does
    return [
        {"duration": 0.2, "mismatch": 0.05, "mismatch_seed": k, "length_noise": 1e-6, "sensor_seed": k}
        for k in range(n)
    ]


def test_local_cluster_monte_carlo() -> None:
    runs = monte_carlo(40)
    local = stewart.simulate_many(runs)
    # no dashboard: it would need the optional bokeh and a free port
    with distributed.LocalCluster(  # type: ignore[no-untyped-call]
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:  # type: ignore[no-untyped-call]
        # the workers import the stewart installed in this environment
        versions = client.run(lambda: __import__("stewart").__version__)
        assert set(versions.values()) == {stewart.__version__} and len(versions) == 2
        remote = stewart.simulate_many(runs, executor=client.get_executor())
    assert len(remote) == len(local) == 40
    for k, (a, b) in enumerate(zip(local, remote)):
        assert isinstance(a, stewart.Run) and isinstance(b, stewart.Run), (k, a, b)
        assert a == b, k
        np.testing.assert_array_equal(a.position, b.position)
        assert a.summary()["rms_position_error_m"] == b.summary()["rms_position_error_m"]
    # the draws differ from run to run
    assert local[0] != local[1]

"""Flights on a Dask cluster: the unit of work is a pure function of plain data.

``flight_job(base_toml, scenario, overrides, seed) -> metrics`` builds its own
simulator from text, so it ships to any worker that can import ``tiltsitter``;
the results are the same numbers as the local thread pool's (each flight is
seeded by its own seed). ``DaskRunner`` plugs into ``Tuner.set_runner``.
"""
import re


def flight_job(base_toml, scenario, overrides, seed):
    """One flight: base file text, scenario dict, [(path, value)] (file units), seed -> metrics (METRIC_NAMES order)."""
    from tiltsitter._core import flight_metrics
    return flight_metrics(base_toml, scenario, [tuple(o) for o in overrides], int(seed))


_LOCAL = re.compile(r"local:([0-9]+)")  # ASCII digits (\d would take any script's digits)


def parse_address(text):
    """'local:N' (N >= 1 workers on this machine) or a scheduler address; raises ValueError naming the value."""
    m = _LOCAL.fullmatch(text)
    if m:
        n = int(m.group(1))
        if not 1 <= n <= 256:
            raise ValueError(f"--dask = {text!r}: local:N needs 1 <= N <= 256")
        return ("local", n)
    if text.startswith("local"):
        raise ValueError(f"--dask = {text!r}: must be local:N (N workers) or a scheduler address tcp://HOST:PORT")
    if not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/]+", text) and \
            not re.fullmatch(r"[\w.\-]+:[0-9]+", text):
        raise ValueError(f"--dask = {text!r}: must be local:N (N workers) or a scheduler address tcp://HOST:PORT")
    return ("remote", text)


class DaskRunner:
    """Runs the flight jobs of a Tuner on a Dask cluster (order of the results = order of the jobs)."""

    def __init__(self, address, sweep):
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:
            raise ValueError("--dask needs the 'distributed' package (pip install distributed)") from e
        kind, arg = parse_address(address)
        self._cluster = None
        if kind == "local":
            self._cluster = LocalCluster(n_workers=arg, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self.client = Client(self._cluster)
        else:
            self.client = Client(arg, timeout="20s")
        self.base_toml = sweep.base_toml
        self.scenarios = sweep.scenarios

    def __call__(self, jobs):
        n = len(jobs)
        futures = self.client.map(flight_job, [self.base_toml] * n,
                                  [self.scenarios[j["scenario"]] for j in jobs],
                                  [j["overrides"] for j in jobs], [j["seed"] for j in jobs], pure=False)
        return self.client.gather(futures)

    def close(self):
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()

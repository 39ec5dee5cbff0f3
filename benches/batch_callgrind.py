"""One run_batch of B maneuvers, for counting instructions per thread (docs/performance.md,
"Batch throughput"):

    python -c "import sailcore; sailcore.default_sail(3).save('/tmp/sail3.npz')"
    valgrind --tool=callgrind --separate-threads=yes python benches/batch_callgrind.py 16 1000 2

The worker threads' totals (`summary:` of each callgrind.out.<pid>-<thread> file) give the
work split; the longer thread's share is the instruction-count model of the speedup.
"""

import sys

import numpy as np

import sailcore

body = sailcore.ModalBody.load(sys.argv[4] if len(sys.argv) > 4 else "/tmp/sail3.npz")  # no FE run under valgrind
n_runs, t_end, n_threads = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
rng = np.random.default_rng(5)  # the states of benches/bench_python.py
states = [{"q": 0.05 * rng.standard_normal(body.n_modes), "omega": 1e-4 * rng.standard_normal(3)} for _ in range(n_runs)]
sim = sailcore.Simulator(body, loads=[sailcore.SolarPressure()])
out = sailcore.run_batch(sim, states, t_end, rtol=1e-8, atol=1e-10, t_eval=[t_end], n_threads=n_threads)
print("threads", out.n_threads, "nfev", sum(r.nfev for r in out), [r.nfev for r in out])

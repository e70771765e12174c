"""`dpdbridge bench`: throughput and memory of the periodic bulk liquid.

Builds a bulk liquid of the default model at rho = 6.05 with N particles, relaxes it
briefly, then times repeated chunks of steps and reports the median particle-steps per
second (machines are shared and noisy: the median of several chunks, not one timing).
Peak memory is the growth of the process's peak resident set over what it held before
the system was built, per particle.
"""

import platform
import resource
import time

import numba
import numpy as np

from . import scene as scenes
from .simulation import Simulation, set_threads

RHO = 6.05


def bench_scene(n, kernel, integrator, threads):
    L = (n / RHO) ** (1.0 / 3.0)
    text = f"""
[fluid]
density_kernel = "{kernel}"
[box]
size = [{L!r}, {L!r}, {L!r}]
[geometry]
kind = "bulk"
density = {RHO}
[run]
steps = 1
threads = {threads}
integrator = "{integrator}"
[output]
observables = []
"""
    return scenes.parse(text, origin="bench")


def _peak_rss_bytes():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def run(n, threads, kernel="warren", steps=0, integrator="shardlow", chunks=5, relax=50):
    threads = set_threads(threads)
    warm = Simulation(bench_scene(min(n, 2000), kernel, integrator, threads))
    warm.advance(3)  # compile every kernel before anything is timed or measured
    rss0 = _peak_rss_bytes()
    sim = Simulation(bench_scene(n, kernel, integrator, threads))
    n = sim.state.n
    sim.advance(relax)
    if steps <= 0:
        t = time.perf_counter()
        sim.advance(5)
        per_step = (time.perf_counter() - t) / 5
        steps = max(chunks, int(10.0 / per_step))
    per_chunk = max(1, steps // chunks)
    rates = []
    builds0 = sim.neighbours.builds
    for _ in range(chunks):
        t = time.perf_counter()
        sim.advance(per_chunk)
        rates.append(n * per_chunk / (time.perf_counter() - t))
    peak = _peak_rss_bytes()
    return {
        "particles": n,
        "threads": threads,
        "kernel": kernel,
        "integrator": integrator,
        "steps": per_chunk * chunks,
        "particle_steps_per_s": float(np.median(rates)),
        "particle_steps_per_s_chunks": [float(r) for r in rates],
        "neighbour_builds_per_step": (sim.neighbours.builds - builds0) / (per_chunk * chunks),
        "neighbours_per_particle": sim.neighbours.index.size / n,
        "peak_rss_bytes": peak,
        "bytes_per_particle": (peak - rss0) / n,
        "numba": numba.__version__,
        "cpu": platform.processor() or platform.machine(),
    }


def format_result(r):
    return (f"{r['particles']} particles, {r['threads']} thread(s), {r['kernel']} kernel, {r['integrator']}: "
            f"{r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s (median of {len(r['particle_steps_per_s_chunks'])} "
            f"chunks, {r['steps']} steps), {r['bytes_per_particle']:.0f} B/particle peak memory, "
            f"{r['neighbour_builds_per_step']:.2f} list builds/step")

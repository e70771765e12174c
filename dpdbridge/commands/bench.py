"""``dpdbridge bench``: throughput and memory of the periodic bulk liquid, and (--profile)
the cost of each kernel of the step.

Builds a bulk liquid of the default model at rho = 6.05 with N particles, relaxes it
briefly, then times repeated chunks of steps and reports the median particle-steps per
second (machines are shared and noisy: the median of several chunks, not one timing).
Peak memory is the growth of the process's peak resident set over what it held before
the system was built (after compilation), per particle.
"""

import json
import platform
import resource
import time

import numba
import numpy as np

from .. import kernels, scene as scenes
from ..simulation import Simulation, set_threads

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


def _status_bytes(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise OSError(field)


def _reset_peak_rss():
    """Start the peak-memory count afresh (Linux: clear_refs 5 resets VmHWM), so that
    compilation before the measurement does not hide it.  Returns the resident size."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return _status_bytes("VmRSS")
    except OSError:
        return _peak_rss_bytes()


def _peak_rss_bytes():
    try:
        return _status_bytes("VmHWM")
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def kernel_profile(sim, repeats=10):
    """Median ns per particle of one call of each kernel of the step, on the current state."""
    st, nl, ff, f = sim.state, sim.neighbours, sim.forcefield, sim.fluid
    rho = np.empty(st.n)
    force = np.empty_like(st.pos)
    vel = st.vel.copy()
    thermo = np.array([f.gamma, f.sigma, 10.0])
    common = (st.pos, st.vel, st.species, st.tag, nl, ff.box, ff.half, ff.A, f.r_c)
    calls = {
        "neighbour_list_build": lambda: nl.build(st.pos),
        "density_pass": lambda: kernels.local_density(st.pos, nl, ff.box, ff.half, f.r_d, ff.kernel_id, rho),
        "pair_forces": lambda: kernels.pair_pass(*common, rho, f.B, f.r_d, None, ff.key, 1, force, None, None, None,
                                                 None),
        "pair_forces_with_thermostat": lambda: kernels.pair_pass(*common, rho, f.B, f.r_d, thermo, ff.key, 1, force,
                                                                 None, None, None, None),
    }
    if sim.integrator.name == "shardlow" and f.thermostat:
        calls["shardlow_sweep"] = lambda: kernels.ou_sweep(nl, st.pos, vel, st.tag, f.r_c, f.gamma, f.kT, 0.01,
                                                           ff.key, 1)
    out = {}
    for name, call in calls.items():
        call()
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            call()
            times.append(time.perf_counter() - t)
        out[name] = float(np.median(times)) / st.n * 1e9
    return out


def run(n, threads, kernel="warren", steps=0, integrator="shardlow", chunks=5, relax=50, profile=False):
    threads = set_threads(threads)
    warm = Simulation(bench_scene(500, kernel, integrator, threads))
    warm.advance(3)  # compile every kernel before anything is timed or measured
    rss0 = _reset_peak_rss()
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
    result = {
        "particles": n,
        "threads": threads,
        "kernel": kernel,
        "integrator": integrator,
        "steps": per_chunk * chunks,
        "particle_steps_per_s": float(np.median(rates)),
        "particle_steps_per_s_chunks": [float(r) for r in rates],
        "neighbour_builds_per_step": (sim.neighbours.builds - builds0) / (per_chunk * chunks),
        "pairs_per_particle": sim.neighbours.pairs() / n,
        "peak_rss_bytes": peak,
        "bytes_per_particle": (peak - rss0) / n,
        "numba": numba.__version__,
        "cpu": platform.processor() or platform.machine(),
    }
    if profile:
        result["ns_per_particle"] = kernel_profile(sim)
    return result


def format_result(r):
    lines = [f"{r['particles']} particles, {r['threads']} thread(s), {r['kernel']} kernel, {r['integrator']}: "
            f"{r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s (median of {len(r['particle_steps_per_s_chunks'])} "
            f"chunks, {r['steps']} steps), {r['bytes_per_particle']:.0f} B/particle peak memory, "
            f"{r['neighbour_builds_per_step']:.2f} list builds/step"]
    for name, ns in r.get("ns_per_particle", {}).items():
        lines.append(f"  {name:28s} {ns:8.0f} ns/particle per call")
    return "\n".join(lines)


def main(args):
    result = run(args.particles, args.threads, args.kernel, args.steps, args.integrator, profile=args.profile)
    print(json.dumps(result, indent=2) if args.json else format_result(result))
    return 0

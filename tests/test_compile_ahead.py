"""The cold start's helper process (pardem.compile_ahead): it fills the Numba cache, a
failure only costs time, and a run is the same with or without it."""
import os
import subprocess
import sys
import textwrap

import pytest

from pardem import compile_ahead

from test_stepping import BED


def _python(script: str, cache, **env) -> subprocess.CompletedProcess:
    """Run `script` in a fresh interpreter on the Numba cache folder `cache`."""
    return subprocess.run([sys.executable, "-c", textwrap.dedent(script)],
                          env=dict(os.environ, NUMBA_CACHE_DIR=str(cache), **env),
                          capture_output=True, text=True, timeout=900)


def test_enabled_by_default_off_by_variable_and_under_a_multi_rank_launch(monkeypatch):
    for name in ("PARDEM_COMPILE_AHEAD", "OMPI_COMM_WORLD_SIZE", "PMI_SIZE"):
        monkeypatch.delenv(name, raising=False)
    assert compile_ahead.enabled()
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "1")
    assert compile_ahead.enabled()
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "2")
    assert not compile_ahead.enabled()
    monkeypatch.delenv("OMPI_COMM_WORLD_SIZE")
    monkeypatch.setenv("PARDEM_COMPILE_AHEAD", "0")
    assert not compile_ahead.enabled()


def test_something_that_is_not_a_numba_kernel_reads_as_cached():
    """NUMBA_DISABLE_JIT (plain functions): never a helper."""
    assert compile_ahead.is_cached(lambda: None, ())


def test_never_compiled_reads_the_cache_index(tmp_path):
    """True while no kernel of the list has an index file in the cache (what lets a
    helper start before the set-up), False once one has; no Numba kernel reads False."""
    result = _python("""
        import numpy as np
        from pardem.compile_ahead import never_compiled
        from pardem.dynamics.rotation import quat_multiply, quat_rotate
        assert never_compiled(quat_multiply, quat_rotate)
        quat_rotate(np.array([1.0, 0.0, 0.0, 0.0]), np.ones(3), np.zeros(3))
        assert not never_compiled(quat_multiply, quat_rotate)
        assert never_compiled(quat_multiply)
        assert not never_compiled(lambda: None)
        print("ok")
    """, tmp_path / "numba")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_a_helper_started_early_is_stopped_silently_when_nothing_is_left_to_compile(
        monkeypatch):
    """Simulation starts a helper before its set-up when no step kernel was ever
    cached (simulation.early_helper); if every kernel then turns out cached, the helper
    is stopped without a word and no helper is kept."""
    import pardem.simulation as simulation
    from pardem.compile_ahead import Helper
    from pardem.scene import parse_scene

    monkeypatch.setattr(simulation, "is_cached", lambda dispatcher, signature: True)
    sim = simulation.Simulation.__new__(simulation.Simulation)
    sim._set_up(parse_scene(BED.format(n=4.0)), None)
    early = Helper()
    notices = []
    assert sim._start_compile_ahead(None, notices.append, early) is None
    assert early._process.poll() is not None  # killed, not left running
    assert notices == []  # a cached step kernel: no cold-start notice


def test_the_helper_caches_a_kernel_for_this_process(tmp_path):
    result = _python("""
        import numpy as np
        from pardem.compile_ahead import Helper, argument_types, is_cached
        from pardem.dynamics.rotation import quat_multiply
        signature = argument_types((np.zeros(4), np.zeros(4), np.zeros(4)))
        assert not is_cached(quat_multiply, signature)
        helper = Helper()
        helper.send("quat", quat_multiply, signature)
        helper.end_of_jobs()
        helper.wait("quat")
        assert is_cached(quat_multiply, signature)  # before this process compiled it
        helper.close()
        assert not quat_multiply.signatures
        out = np.zeros(4)
        quat_multiply(np.array([0.0, 1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0, 0.0]), out)
        assert out.tolist() == [-1.0, 0.0, 0.0, 0.0]
        print("loaded from the cache:", quat_multiply.stats.cache_hits)
    """, tmp_path / "numba")
    assert result.returncode == 0, result.stderr
    assert "loaded from the cache: Counter({" in result.stdout  # a hit, not a compile
    assert result.stderr == ""


def test_a_failing_helper_is_reported_in_one_line_and_this_process_goes_on(tmp_path):
    """A job the helper cannot compile (here a signature its kernel does not accept):
    the wait ends, close() says so on stderr, and this process compiles what it needs."""
    result = _python("""
        import numpy as np
        from numba import types
        from pardem.compile_ahead import Helper, argument_types, is_cached
        from pardem.dynamics.rotation import quat_multiply
        helper = Helper()
        helper.send("bad", quat_multiply, (types.int64, types.int64, types.int64))
        helper.send("never", quat_multiply, argument_types((np.zeros(4),) * 3))
        helper.end_of_jobs()
        helper.wait("never")
        helper.close()
        out = np.zeros(4)
        quat_multiply(np.array([1.0, 0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0, 0.0]), out)
        assert out.tolist() == [1.0, 0.0, 0.0, 0.0]
        print("went on")
    """, tmp_path / "numba")
    assert result.returncode == 0, result.stderr
    assert "went on" in result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("pardem: the compile helper stopped (exit status 1: ")
    assert lines[0].endswith("the rest is compiled in this process")


RUN = """
    import hashlib
    import numpy as np
    from pardem.scene import parse_scene
    from pardem.simulation import Simulation
    sim = Simulation(parse_scene({scene!r}), notify=print)
    sim.step(3000)
    b = sim.bodies
    state = np.concatenate([b.position.ravel(), b.quaternion.ravel(), b.velocity.ravel(),
                            b.angular_momentum.ravel(), sim.pair_history.floats.ravel()])
    print(sim.stats.contacts, hashlib.sha256(state.tobytes()).hexdigest())
"""


def test_a_cold_start_with_the_helper_runs_as_one_without_it(tmp_path):
    """The same 3000 steps of 40 grains with n1 = 3.5, n2 = 2.5 (general elements: the
    solver's `plain` is a bool, which the helper compiles by solver_entry_signature;
    the plain grains' None is checked by tests/test_stepping.py's cold compiles) from two
    empty caches, one filled with the helper, one without it: the same state bit for
    bit, and every kernel compiled once (a general scene compiled the solver for a None
    `plain` too before contact.narrow.plain_path)."""
    from pardem.jit import cached_signatures
    from pardem.simulation import COLD_START_NOTICE

    script = RUN.format(scene=BED.format(n=3.5).replace("[3.5, 3.5]", "[3.5, 2.5]"))
    with_helper = _python(script, tmp_path / "with")
    without = _python(script, tmp_path / "without", PARDEM_COMPILE_AHEAD="0")
    assert with_helper.returncode == 0, with_helper.stderr
    assert without.returncode == 0, without.stderr
    assert with_helper.stderr == ""  # no helper failure reported
    notice, result = with_helper.stdout.strip().splitlines()
    assert notice == COLD_START_NOTICE  # told that the set-up includes the compile
    contacts, digest = result.split()
    assert int(contacts) > 0
    assert with_helper.stdout == without.stdout
    warm = _python(script, tmp_path / "with")  # no compile, no notice, the same run
    assert warm.returncode == 0, warm.stderr
    assert warm.stdout.strip() == result
    for cache in ("with", "without"):
        signatures = cached_signatures(tmp_path / cache)
        assert any("solve_element_pair_on" in name for name in signatures)
        assert any("narrow.midway_point_newton" in name for name in signatures)  # general
        assert not {name: s for name, s in signatures.items() if len(s) > 1}, cache
    assert set(cached_signatures(tmp_path / "with")) >= set(
        cached_signatures(tmp_path / "without"))
    assert len(digest) == 64

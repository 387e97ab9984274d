"""Processor-in-the-loop on the emulated Cortex-M4F (short horizon of `make pil`): the float
step functions on QEMU mps2-an386, in closed loop with the host plant over UART, match the
same controller code run on the host."""
import numpy as np
import pytest

from harness import pil

T_END = 0.5


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    d = tmp_path_factory.mktemp("pil")
    return pil.build_firmware(d), pil.Host(pil.build_host(d))


@pytest.mark.parametrize("name", pil.SCENARIOS)
def test_pil_matches_host_float_run(built, name):
    elf, host = built
    target = pil.Target(elf)
    try:
        r = pil.compare(name, target, host, T_END)
    finally:
        rc = target.close()
    assert rc == 0
    assert r["steps"] == int(T_END / 1e-3)
    assert r["status_mismatches"] == 0 and r["nonzero_status_steps"] == 0
    assert r["max_position_deviation_m"] <= pil.TOL
    assert r["last_call_ticks"] > 0 and r["calls"] == r["steps"]
    assert 500 < r["instructions_per_call_mean"] <= r["instructions_per_call_max"] < 20000


def test_pil_cycles_are_the_same_in_every_run(built):
    """-icount: two runs of the same scenario count the same SysTick ticks per call."""
    elf, host = built
    sums = []
    for _ in range(2):
        target = pil.Target(elf)
        try:
            r = pil.compare("circle", target, host, 0.05)
        finally:
            target.close()
        sums.append((r["ticks_sum"], r["ticks_max"], r["instructions_per_tick"]))
    assert sums[0] == sums[1], sums


def test_the_loop_moves_the_robot(built):
    """Guard against a comparison of two runs that do nothing: the torques act."""
    _, host = built
    a = pil.closed_loop("forward_parking", host, host, 0.2)
    assert np.abs(a["tau"]).max() > 1e-3
    assert np.abs(a["x"][-1, 3:] - a["x"][0, 3:]).max() > 1e-3


def test_bad_request_stops_the_firmware(built):
    elf, _ = built
    target = pil.Target(elf)
    target.proc.stdin.write(b"?")
    target.proc.stdin.close()
    assert target.proc.wait(timeout=30) != 0


def test_cli_rejects_bad_horizon():
    with pytest.raises(SystemExit) as e:
        pil.main(["--t-end", "0"])
    assert e.value.code == 2

"""Reliability, second round (issue 21 sections 2 and 3): no quiet wrong answers, and every
command stops when asked.

* a time step that cannot resolve the move or the mode that carries its residual is
  refused (resvib.solvers.resolution), for Newmark, RK4 and the pose-updated Newmark;
* every fit judges its answer against its target (calibrate, calibrate_model);
* modes below the resolvable limit, negative damping ratios, complex matrices, boolean
  numbers and zero counts are refused or labelled, never a quiet number;
* result documents are the same bytes on every run (timings only with --timings);
* SIGINT and SIGTERM stop IPOPT, CVODES and pool workers: 130 or 143, one line, no file.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from resvib import Chain, LinearModel
from resvib.calibrate import calibrate
from resvib.cli import main
from resvib.design import move
from resvib.errors import ResvibError, ResvibWarning
from resvib.solvers.resolution import PERIOD_ERROR, check_resolution, period_error

ROOT = Path(__file__).resolve().parents[1]
CHAIN = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200])
NOTATION = "[*,0,2t1h,2]"  # t_acc 1.040 s, t_dec 0.960 s on the chain (f1 1.042 Hz)

FRAME = """[frame]
nodes = { G = [0, 0, 0], O = [0, 0, 0], A = [0, 0, 0.5], B = [0.5, 0, 0.5] }
[[frame.sections]]
name = "s"
youngs_modulus = 210e9
shear_modulus = 80e9
density = 7850
shape = "tube"
dimensions = [0.02, 0.015]
[[frame.members]]
from = "O"
to = "A"
section = "s"
elements = 4
[[frame.members]]
from = "A"
to = "B"
section = "s"
elements = 4
[[frame.supports]]
node = "G"
[[frame.joints]]
base = "G"
moving = "O"
axis = [0, 0, 1]
stiffness = 1e4
[frame.sensor]
node = "B"
direction = [0, 1, 0]
[frame.damping]
mass = 0.0
stiffness = 0.001
"""


# ------------------------------------------------------------ resolution of a time step
@pytest.mark.parametrize("dt", [1.9, 3.0])
def test_a_step_longer_than_a_phase_is_refused(dt):
    """Newmark at 1.9 s (3 s) on the 2 s move reported 14.6 (21.8) times the exact RMS."""
    with pytest.raises(ResvibError) as caught:
        move(CHAIN, 0.05, NOTATION, method="newmark", dt=dt)
    message = str(caught.value)
    assert message.startswith(f"dt = {dt:g} s: cannot resolve the move")
    assert "dt <= 0.2399 s" in message  # a quarter of t_dec = 0.9597 s


@pytest.mark.parametrize("method", ["newmark", "rk4"])
def test_a_step_too_coarse_for_the_residual_mode_is_refused(method):
    largest = {"newmark": r"0\.0531", "rk4": r"0\.187"}[method]  # dt f1 = 0.0553, 0.1955
    with pytest.raises(ResvibError, match=rf"dt = 0.23 s: {method} cannot resolve the mode "
                       rf"at 1.042 Hz .* use dt <= {largest}\d* s, or method exact"):
        move(CHAIN, 0.05, NOTATION, method=method, dt=0.23)


def test_an_accepted_step_is_close_to_the_exact_answer():
    exact = move(CHAIN, 0.05, NOTATION).rms_displacement
    for dt in (0.05, 0.01):  # 0.05: just inside the period rule (dt f1 = 0.052)
        stepped = move(CHAIN, 0.05, NOTATION, method="newmark", dt=dt).rms_displacement
        assert abs(stepped / exact - 1) < 0.05


def test_the_period_error_is_the_schemes_own():
    # average acceleration: omega h / (2 arctan(omega h / 2)) - 1, exactly
    for wh in (0.1, 0.5, 1.0, 2.0):
        assert period_error("newmark", wh) == pytest.approx(wh / (2 * math.atan(wh / 2)) - 1,
                                                            rel=1e-9)
    # RK4: the phase of R(i omega h) = 1 + z + z^2/2 + z^3/6 + z^4/24
    z = 0.8j
    r = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    assert period_error("rk4", 0.8) == pytest.approx(0.8 / np.angle(r) - 1, rel=1e-9)
    assert period_error("newmark", 0.3, gamma=0.01) > period_error("newmark", 0.3)
    check_resolution("exact", 10.0, [0, 1], [100.0])  # the closed form needs no step
    check_resolution("newmark", 0.01, [0, 1], [PERIOD_ERROR])  # a slow mode: no bound


def test_a_pose_updated_step_longer_than_the_move_is_refused(capsys):
    """dt = 2 s > t_m = 1.5 s reported 96 times the closed form, exit 0."""
    status = main(["move", "thesis-robot", "--from", "0,0,0", "--to", "2,1,1", "--profile",
                   "[*,0,2t1h,1.5]", "--residual", "0.5", "--pose-model", "updated",
                   "--dt", "2"])
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err.startswith("resvib: error: --dt = 2 s: cannot resolve the move, whose "
                          "shortest phase lasts 0.1536 s")
    assert err.count("\n") == 1


# ------------------------------------------------------------------ fits judge themselves
def test_calibrate_refuses_a_root_that_is_a_jump():
    """Brent's method ends at the sign change of a frequency that jumps over the target."""
    def build(value: float) -> LinearModel:
        stiffness = value if value < 1.0 else 100.0 * value  # f1 jumps 0.16 -> 1.6 Hz
        return LinearModel([[1.0]], [[0.0]], [[stiffness]])

    with pytest.raises(ResvibError, match=r"frequency = 0.5 Hz: not reached; the search "
                       r"ended at 1 \(f_1 = (0.159|1.59)\d* Hz"):
        calibrate(build, 0.5, 0.5)
    good = calibrate(build, 0.5, 0.1)
    assert good.frequency_hz == pytest.approx(0.1, rel=1e-9)


def test_a_multi_parameter_fit_says_it_missed(capsys):
    status = main(["calibrate", "thesis-cantilever", "--parameter", "beam.youngs_modulus",
                   "--frequency", "0.01", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert status == 0
    assert data["reached"] is False
    assert abs(data["targets"][0]["residual"]) > 1


# ------------------------------------------------------------- modes, damping, numbers
def test_a_mode_below_the_direct_limit_is_resolved_not_zero():
    """Masses 1e-12 beside 1e12: the slow mode was reported as 0 Hz."""
    m1, m2, k1, k2 = 1e-12, 1e12, 600.0, 400.0
    chain = Chain([m1, m2], [1.5, 1.2], [k1, k2])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        modes = chain.linear_model().modes()
    a, b, c = m1 * m2, m1 * k2 + m2 * (k1 + k2), k1 * k2
    low = 2 * c / (b + math.sqrt(b * b - 4 * a * c))  # the stable root of the quadratic
    assert modes.natural_frequencies_hz[0] == pytest.approx(math.sqrt(low) / (2 * math.pi),
                                                            rel=1e-9)
    assert math.isnan(modes.damping_ratios[0])  # not resolvable: said, not made up
    assert any(issubclass(w.category, ResvibWarning)
               and "below the resolvable limit" in str(w.message) for w in seen)


def test_a_negative_damping_ratio_is_labelled():
    model = LinearModel(np.eye(2), np.diag([-0.1, 0.2]), np.diag([1.0, 4.0]))
    with pytest.warns(ResvibWarning, match=r"mode 1 \(0.159155 Hz\) has the damping ratio "
                      r"-0.05 < 0: C is not positive semidefinite"):
        model.modes()


def test_complex_matrices_are_refused():
    import scipy.sparse

    with pytest.raises(ResvibError, match="K: has complex entries"):
        LinearModel(np.eye(2), np.zeros((2, 2)), np.eye(2) * (1 + 0.01j))
    with pytest.raises(ResvibError, match="K: has complex entries"):
        LinearModel(scipy.sparse.eye(2, format="csr"), scipy.sparse.csr_matrix((2, 2)),
                    scipy.sparse.eye(2, dtype=complex, format="csr"))


@pytest.mark.parametrize("travel", [True, [True], np.bool_(False)])
def test_a_boolean_is_not_a_travel(travel):
    with pytest.raises(ResvibError, match="travel = .*: must be a number, not a boolean"):
        move(CHAIN, travel, NOTATION)


def test_modes_count_zero_is_refused(tmp_path, capsys):
    (tmp_path / "frame.toml").write_text(FRAME)
    assert main(["modes", str(tmp_path / "frame.toml"), "--count", "0"]) == 2
    assert capsys.readouterr().err == "resvib: error: --count = 0: must be at least 1\n"
    assert main(["modes", str(tmp_path / "frame.toml"), "--count", "1000"]) == 2
    assert "at most" in capsys.readouterr().err


# -------------------------------------------------------------- deterministic documents
def _twice(capsys, argv) -> tuple[str, str]:
    outs = []
    for _ in range(2):
        assert main(argv) == 0
        outs.append(capsys.readouterr().out)
    return outs[0], outs[1]


def test_place_json_is_the_same_bytes_on_every_run(capsys):
    argv = ["place", "thesis-cantilever", "--pid", "8,0.5,0.5", "--range", "0.1:0.5:3",
            "--json"]
    first, second = _twice(capsys, argv)
    assert first == second and "seconds" not in json.loads(first)
    assert main([*argv, "--timings"]) == 0
    assert json.loads(capsys.readouterr().out)["seconds"] > 0


def test_a_pose_updated_move_json_is_the_same_bytes_on_every_run(tmp_path, capsys):
    (tmp_path / "frame.toml").write_text(FRAME)
    argv = ["move", str(tmp_path / "frame.toml"), "--from", "0", "--to", "10", "--profile",
            "[*,0,2t1h,0.5]", "--pose-model", "updated", "--dt", "0.0015", "--residual",
            "0.1", "--json"]
    first, second = _twice(capsys, argv)
    assert first == second and "elapsed_s" not in first
    assert main([*argv, "--timings"]) == 0
    assert json.loads(capsys.readouterr().out)["updated"]["elapsed_s"] > 0


# ----------------------------------------------------------------------- stop when asked
def _console_script() -> list[str]:
    script = Path(sys.executable).with_name("resvib")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "_resvib_launcher"]


def _children(pid: int) -> set[int]:
    """The process's child processes (Linux /proc), empty where it cannot be read."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(p) for p in (task / "children").read_text().split()}
        except OSError:
            pass
    return found


def _alive(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "State:\tZ" not in status


_IPOPT = textwrap.dedent("""
    import signal, sys
    import casadi as ca
    from _resvib_launcher import interrupted, on_sigterm
    from resvib.parallel import interruptible
    from resvib.solvers.nlp import InterruptibleNLP

    signal.signal(signal.SIGINT, signal.default_int_handler)
    on_sigterm()
    n = 300
    x = ca.SX.sym("x", n)
    f = sum((1 - x[i]) ** 2 + 100 * (x[i + 1] - x[i] ** 2) ** 2 for i in range(n - 1))
    solver = InterruptibleNLP("s", {"x": x, "f": f}, {
        "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
        "ipopt.max_iter": 10**7, "ipopt.tol": 1e-300,
        "ipopt.hessian_approximation": "limited-memory"})
    try:
        with interruptible():
            print("solving", flush=True)
            for start in range(1000):  # a multi-start: each solve runs to max_iter
                solver(x0=[-1.2] * n)
    except KeyboardInterrupt as exc:
        sys.exit(interrupted(exc))
    sys.exit(0)
""")


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_ipopt_and_its_multi_start(sig, status):
    """CasADi turned the KeyboardInterrupt into its own warning and the next start ran
    (SIGINT and SIGTERM ignored, the process killed after 17 s): the iteration callback
    ends the solve and the loop stops, with the caller's exception and one line."""
    process = subprocess.Popen([sys.executable, "-c", _IPOPT], cwd=ROOT, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert process.stdout.readline() == "solving\n"
    time.sleep(0.5)  # inside IPOPT's iterations
    process.send_signal(sig)
    out, err = process.communicate(timeout=30)  # without the fix: never ends
    assert process.returncode == status, err
    stopped = "interrupted (SIGINT)" if sig == signal.SIGINT else "terminated (SIGTERM)"
    assert err == f"resvib: {stopped}; no file was written or changed\n"


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_ends_the_workers_of_a_parallel_run(tmp_path, sig, status):
    """SIGTERM during `reproduce all --workers 2` was ignored (the pool waited for its
    running reproductions): the workers are ended and the parent exits 143 (130)."""
    process = subprocess.Popen(
        [*_console_script(), "reproduce", "all", "--workers", "2", "--out",
         str(tmp_path / "report"), "--quiet"], cwd=tmp_path, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        env={**os.environ, "OMP_NUM_THREADS": "1"})
    end = time.monotonic() + 60
    workers: set[int] = set()
    while len(workers) < 2 and time.monotonic() < end and process.poll() is None:
        workers = _children(process.pid)
        time.sleep(0.05)
    assert len(workers) >= 2, "the pool never started"
    time.sleep(1.0)  # the workers are inside their reproductions
    process.send_signal(sig)
    out, err = process.communicate(timeout=30)  # a whole `reproduce all` takes minutes
    assert process.returncode == status, err
    assert err.startswith("resvib: ") and err.count("\n") == 1 and "Traceback" not in err
    assert not list(tmp_path.iterdir())
    deadline = time.monotonic() + 5
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in workers), "a worker outlived its parent"


_MID_SEND = textwrap.dedent("""
    import faulthandler, os, signal, sys, threading, time
    from resvib.parallel import executor, map_chunks

    faulthandler.register(signal.SIGUSR1, all_threads=True)  # the test's report of a hang
    # SIGINT as an interactive Python has it, also when the suite runs as a background job
    # (whose children start with SIGINT ignored, which the executor leaves ignored)
    signal.signal(signal.SIGINT, signal.default_int_handler)

    def _sending_payload(ident):
        # the frame of Connection._send with the payload: its 4-byte header is already in
        # the pipe, so the pool's manager thread is committed to reading the whole message
        frame = sys._current_frames().get(ident)
        while frame is not None:
            buf = frame.f_locals.get("buf") if frame.f_code.co_name == "_send" else None
            if buf is not None and len(buf) > 4096:
                return True
            frame = frame.f_back
        return False

    def big(action):
        ident = threading.get_ident()
        def watch():
            while not _sending_payload(ident):
                time.sleep(0.0002)
            os.kill(os.getpid(), getattr(signal, action))
        threading.Thread(target=watch, daemon=True).start()
        return bytes(32 << 20)

    if __name__ == "__main__":
        try:
            with executor(2) as pool:
                print("started", flush=True)
                for _ in map_chunks(big, [sys.argv[1]] * 4, executor=pool):
                    pass
        except KeyboardInterrupt:
            sys.exit(130)
        except RuntimeError as exc:
            print(type(exc).__name__, exc, file=sys.stderr)
            sys.exit(3)
        sys.exit(0)
""")


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return "?"


def test_a_worker_killed_while_it_sends_its_result_breaks_the_pool():
    """A worker killed (the out-of-memory killer's SIGKILL) in the middle of sending its
    result left half a message in the pool's result pipe: the manager thread waited for
    the rest for ever and the run hung. It ends with BrokenProcessPool, the workers gone."""
    process = subprocess.Popen([sys.executable, "-c", _MID_SEND, "SIGKILL"], cwd=ROOT,
                               text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        out, err = process.communicate(timeout=60)  # without the fix: never ends
    finally:
        process.kill()
    assert process.returncode == 3, err
    assert err.startswith("BrokenProcessPool a worker process died (exit code -9)"), err


def _hang_report(process: subprocess.Popen, workers: set[int]) -> str:
    """What a run that did not end after SIGINT was doing: its threads' stacks
    (faulthandler on SIGUSR1), and the state and kernel wait of it and its workers."""
    states = {pid: (_state(pid), _wchan(pid)) for pid in [process.pid, *sorted(workers)]}
    process.send_signal(signal.SIGUSR1)
    time.sleep(1.0)
    for pid in [process.pid, *workers]:  # a stopped worker holds the pipes open
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
    _, err = process.communicate(timeout=10)
    return f"the run did not end 30 s after SIGINT; (state, wchan) {states}; stderr:\n{err}"


def _wchan(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/wchan").read_text()
    except OSError:
        return "?"


def test_a_signal_ends_a_run_whose_worker_stopped_while_sending_its_result():
    """The signal tests' rare hang (`reproduce all --workers 2` went on past SIGINT in
    CI): a worker ended while it sent its result left the pool's manager thread reading
    half a message, and shutdown waited for it for ever. A worker stopped (SIGSTOP) in the
    middle of sending: SIGINT still ends the run, 130, and its workers."""
    process = subprocess.Popen([sys.executable, "-c", _MID_SEND, "SIGSTOP"], cwd=ROOT,
                               text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    workers: set[int] = set()
    try:
        assert process.stdout.readline() == "started\n"
        end = time.monotonic() + 60
        while time.monotonic() < end and not any(_state(p) == "T" for p in workers):
            workers = _children(process.pid)
            time.sleep(0.01)
        assert any(_state(p) == "T" for p in workers), "no worker stopped while sending"
        time.sleep(0.2)
        process.send_signal(signal.SIGINT)
        try:
            out, err = process.communicate(timeout=30)  # without the fix: never ends
        except subprocess.TimeoutExpired:
            pytest.fail(_hang_report(process, workers))
    finally:
        process.kill()
        for pid in workers:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
    assert process.returncode == 130, err
    deadline = time.monotonic() + 5
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in workers), "a worker outlived its parent"


def test_a_signal_while_the_workers_start_is_one_line(tmp_path):
    """SIGTERM the moment the first worker exists (its initialiser, the pool's start):
    143 and one line, not a traceback or exit 0."""
    process = subprocess.Popen(
        [*_console_script(), "reproduce", "all", "--workers", "2", "--quiet"],
        cwd=tmp_path, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        env={**os.environ, "OMP_NUM_THREADS": "1"})
    end = time.monotonic() + 60
    while not _children(process.pid) and time.monotonic() < end and process.poll() is None:
        time.sleep(0.002)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=30)
    assert process.returncode == 143, err
    assert err == "resvib: terminated (SIGTERM); no file was written or changed\n"
    assert not list(tmp_path.iterdir())

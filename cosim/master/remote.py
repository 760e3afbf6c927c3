"""One FMU instance in a process of its own, stepped while the master steps the others.

``process: own`` on an FMU of a scenario (docs/master-algorithm.md). Every
FMU of this project embeds Python, and all of them share the master's interpreter
and its lock when they run in its process: only separate processes step at once.

The process holds an ordinary ``Simulator`` (or ``Fmi3Simulator``); ``RemoteSimulator`` stands in
for it in the master as the same ``slave.Slave``, its ``RemoteAdapter`` a concurrent ``slave.Adapter``. Set-up, parameters, reads by name and
close go over a pipe as (call, arguments) and raise in the master the RunError they raised
in the process. The per-step exchange (inputs, fmi2DoStep, outputs) goes through
shared memory instead: a pipe round trip costs about 75 us on these machines (an
idle CPU's wake-up), as long as a step. The master writes time, step size and
inputs into a block of doubles and releases a semaphore; the process writes the
inputs into its FMU, steps, writes the outputs back into the block and releases
the reply semaphore. Each side polls its semaphore without blocking for up to
``SPIN_SECONDS``, yielding the core between polls, then blocks, so a long wait costs no CPU.
Spinning long pays only with a free core for each side: measured on the 2-core machine with
other work on it (a native case of the robustness envelope, the controller in its own process at
2e-4 s, the plant at 5e-5 s, 0.3 s of simulated time), two such runs at once took 11-12 s each
with 20 ms of plain polling, 3.7-4.1 s with 20 ms of polling that yields, 2.6 s blocking at once
and 2.3-2.5 s with 0.2 ms of polling that yields (one run alone: 3.1-3.4, 1.24, 1.38, 1.36 s).
The semaphores order the memory accesses on both sides. A failed step answers with a status word and its message
on the pipe.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import struct
from multiprocessing import shared_memory
from time import perf_counter, process_time
from typing import Sequence

from cosim.errors import RunError
from cosim.master.simulator import may_ask_to_end
from cosim.master.slave import Adapter, Slave

SPIN_SECONDS = 0.0002  # [s] of non-blocking polls of a semaphore before a blocking wait
_POLLS = 16  # polls between looks at the clock
_yield = os.sched_yield
_CONTROL, _STEP = 1.0, 2.0  # request kinds (the block's first double)
_TERMINATED = 2.0  # a step's reply status: done, and its FMU asks to end the simulation (1.0: failed)
_HEADER = struct.Struct("3d")  # the start of a request: kind, time, step size


def _layout(n_values: int) -> struct.Struct:
    """A message in the shared block: three doubles, then ``n_values``. The request (at the
    block's start): kind, time, step size, the inputs; the reply (after the request): status
    (0 ok), doStep and get/set seconds (sums), the outputs."""
    return struct.Struct(f"3d{n_values}d")


_ALIVE_CHECK = 1.0  # [s] between checks that the other process still runs, in a blocking wait
CLOSE_TIMEOUT = 30.0  # [s] for the FMU's fmi2Terminate and fmi2FreeInstance in its process


def _acquire(semaphore, alive) -> bool:
    """Take the semaphore: poll, then block in turns with checking ``alive()``; False if it died."""
    take = semaphore.acquire
    give_up = perf_counter() + SPIN_SECONDS
    while perf_counter() < give_up:
        for _ in range(_POLLS):
            if take(False):
                return True
            _yield()
    while not take(True, _ALIVE_CHECK):
        if not alive():
            return False
    return True


class RemoteSimulator(Slave):
    """A Simulator in a process of its own: the same calls, and ``adapter`` for the per-step exchange."""

    def __init__(self, instance_name: str, model_description, unzip_dir: str):
        """As ``Simulator``'s; the process reads the model description from ``unzip_dir``."""
        self.name = instance_name
        self.fmi_version = model_description.fmiVersion  # (its process holds the simulator of that version)
        self.messages: list[tuple[int, str]] = []  # the FMU's log, taken at close
        self.may_terminate = may_ask_to_end(model_description)
        self.terminated = False  # its FMU asked to end the simulation (the step's reply says so)
        context = multiprocessing.get_context("spawn")
        self._conn, child = context.Pipe()
        self._request, self._reply = context.Semaphore(0), context.Semaphore(0)
        self._block = None
        self._stepping = False  # a step begun and not yet awaited
        self._process = context.Process(target=_serve, name=f"cosim-{instance_name}", daemon=True,
                                        args=(child, self._request, self._reply, instance_name, unzip_dir))
        self._process.start()
        child.close()
        self._open = True
        try:
            self._answer("starting its process")
        except RunError:
            self._stop_process()
            raise

    # ---- control calls over the pipe --------------------------------------------
    def _alive(self) -> bool:
        return self._process.is_alive()

    def _ended(self, what: str) -> RunError:
        self._open = False
        self._process.join(1.0)
        return RunError(f"{self.name}: its process ended (exit code {self._process.exitcode}) {what}")

    def _answer(self, what: str, timeout: float = float("inf")):
        """The process's answer on the pipe; its RunError raised here."""
        deadline = perf_counter() + timeout
        while not self._conn.poll(_ALIVE_CHECK):
            if not self._alive():
                raise self._ended(what)
            if perf_counter() > deadline:
                raise RunError(f"{self.name}: no answer from its process within {timeout:g} s ({what})")
        try:
            kind, value = self._conn.recv()
        except EOFError:
            raise self._ended(what) from None
        if kind == "error":
            raise RunError(value)
        return value

    def _send(self, message) -> None:
        if self._block is not None:
            _HEADER.pack_into(self._block.buf, 0, _CONTROL, 0.0, 0.0)
        self._conn.send(message)
        self._request.release()

    def _call(self, call: str, *args, timeout: float = float("inf")):
        if not self._open:
            raise RunError(f"{self.name}: its process is not running ({call})")
        self._send((call, args))
        return self._answer(call, timeout)

    def setup(self, start_time: float) -> None:
        self._call("setup", start_time)

    def exit_initialization(self) -> None:
        self._call("exit_initialization")

    def set_values(self, values: dict[str, object]) -> None:
        self._call("set_values", values)

    def get_values(self, names: Sequence[str]) -> list:
        return self._call("get_values", list(names))

    def cpu_seconds(self) -> float:
        """The CPU time its process has used so far [s]."""
        return self._call("cpu_seconds")

    def adapter(self, input_names: list[str], output_names: list[str]) -> "RemoteAdapter":
        """The per-step exchange of these inputs and outputs (one per simulator)."""
        if self._block is not None:
            raise RunError(f"{self.name}: a remote simulator has one exchange")
        size = _layout(len(input_names)).size + _layout(len(output_names)).size
        self._block = shared_memory.SharedMemory(create=True, size=size)
        self._call("exchange", self._block.name, list(input_names), list(output_names))
        return RemoteAdapter(self, input_names, output_names)

    # ---- close --------------------------------------------------------------------
    def close(self) -> None:
        """Terminate and free the FMU in its process, take its log, end the process. A process
        still in a step (the run was stopped at once, by a second Ctrl-C) is ended unasked."""
        try:
            if self._open and not self._stepping:
                self.messages = self._call("close", timeout=CLOSE_TIMEOUT)
        finally:
            self._stop_process()

    def _stop_process(self) -> None:
        self._open = False
        if self._process.is_alive() and not self._stepping:
            try:
                self._send(None)  # end of service
            except OSError:
                pass
            self._process.join(5.0)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
        self._conn.close()
        if self._block is not None:
            self._block.close()
            self._block.unlink()
            self._block = None


class RemoteAdapter(Adapter):
    """A remote simulator seen by the algorithm: ``begin_step`` returns at once, ``end_step``
    waits for the outputs; write_inputs / step / read_outputs do both in turn."""

    concurrent = True

    def __init__(self, sim: RemoteSimulator, input_names: list[str], output_names: list[str]):
        self.name = sim.name
        self.simulator = sim
        self.input_names = input_names
        self.output_names = output_names
        self._request = _layout(len(input_names))
        self._reply = _layout(len(output_names))
        self._reply_at = self._request.size
        self._inputs: Sequence[float] = [0.0] * len(input_names)
        self._time = 0.0
        self.worker_seconds = (0.0, 0.0)  # (in doStep, in get/set) in the FMU's process
        self._outputs = None  # of the last step

    def begin_step(self, values: Sequence[float], time: float, step_size: float) -> None:
        self._time = time
        sim = self.simulator
        self._request.pack_into(sim._block.buf, 0, _STEP, time, step_size, *values)
        sim._stepping = True
        sim._request.release()

    def end_step(self) -> list[float]:
        sim = self.simulator
        if not _acquire(sim._reply, sim._alive):
            raise sim._ended(f"during the step from t={self._time:.9g} s")
        sim._stepping = False
        status, do_step, exchange, *outputs = self._reply.unpack_from(sim._block.buf, self._reply_at)
        self.worker_seconds = (do_step, exchange)
        if status == _TERMINATED:  # the step stands; the run ends after it (step_loop.StepLoop)
            sim.terminated = True
        elif status:  # the process sent the step's RunError on the pipe
            sim._answer(f"reporting the step from t={self._time:.9g} s")
        self._outputs = outputs
        return outputs

    def write_inputs(self, values: Sequence[float]) -> None:
        self._inputs = values

    def step(self, time: float, step_size: float) -> None:
        self.begin_step(self._inputs, time, step_size)
        self.end_step()

    def read_outputs(self) -> list[float]:
        """The outputs of the last step; before any, read by name (at initialisation)."""
        if self._outputs is None:
            return self.simulator.get_values(self.output_names) if self.output_names else []
        return list(self._outputs)


# ---- the FMU's process --------------------------------------------------------------
def _serve(conn, request, reply, instance_name: str, unzip_dir: str) -> None:
    """The process's loop: control calls and steps until the master says stop or is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the master stops the run, then closes us
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    from fmpy import read_model_description

    from cosim.master.simulators import simulator_for

    parent = os.getppid()
    try:
        sim = simulator_for(instance_name, read_model_description(unzip_dir), unzip_dir)
    except Exception as exc:  # noqa: BLE001 - reported in the master, named
        conn.send(("error", str(exc) if isinstance(exc, RunError)
                   else f"{instance_name}: {type(exc).__name__}: {exc}"))
        return
    conn.send(("ok", None))
    server = _Server(sim, conn, reply)
    try:
        while _acquire(request, lambda: os.getppid() == parent):
            if not server.serve():
                break
    finally:
        server.close()


class _Server:
    """What the FMU's process does for each request."""

    def __init__(self, sim, conn, reply):
        self.sim, self.conn, self.reply = sim, conn, reply
        self.block = None
        self.closed = False

    def serve(self) -> bool:
        """One request; False at the end of service."""
        if self.block is not None and _HEADER.unpack_from(self.block.buf, 0)[0] == _STEP:
            self._step()
            return True
        message = self.conn.recv()
        if message is None:
            return False
        call, args = message
        try:
            value = getattr(self, f"_call_{call}")(*args)
        except Exception as exc:  # noqa: BLE001 - reported in the master, named
            self.conn.send(("error", str(exc) if isinstance(exc, RunError)
                            else f"{self.sim.name}: {call} failed: {type(exc).__name__}: {exc}"))
        else:
            self.conn.send(("ok", value))
        return call != "close"

    def _call_setup(self, start_time):
        self.sim.setup(start_time)

    def _call_exit_initialization(self):
        self.sim.exit_initialization()

    def _call_set_values(self, values):
        self.sim.set_values(values)

    def _call_get_values(self, names):
        return [v if isinstance(v, (bool, int, str)) else float(v) for v in self.sim.get_values(names)]

    def _call_exchange(self, block_name, input_names, output_names):
        # (a spawned process shares the master's resource tracker, which the master's unlink tells)
        self.block = shared_memory.SharedMemory(name=block_name)
        self.writer = self.sim.batch(input_names, getter=False) if input_names else None
        self.reader = self.sim.batch(output_names, getter=True) if output_names else None
        self.request = _layout(len(input_names))
        self.reply_struct = _layout(len(output_names))
        self.seconds = [0.0, 0.0]

    def _call_cpu_seconds(self):
        return process_time()

    def _call_close(self):
        self.close()
        return self.sim.messages

    def _step(self) -> None:
        _, time, step_size, *inputs = self.request.unpack_from(self.block.buf, 0)
        clock, seconds, status, outputs = perf_counter, self.seconds, 0.0, ()
        started = clock()
        try:
            if self.writer is not None:
                self.writer.write(inputs)
            stepping = clock()
            self.sim.step(time, step_size)
            stepped = clock()
            outputs = self.reader.read() if self.reader is not None else ()
            seconds[0] += stepped - stepping
            seconds[1] += (stepping - started) + (clock() - stepped)
            status = _TERMINATED if self.sim.terminated else 0.0
        except RunError as exc:
            status, outputs = 1.0, (0.0,) * (self.reply_struct.size // 8 - 3)
            self.conn.send(("error", str(exc)))
        self.reply_struct.pack_into(self.block.buf, self.request.size, status, *seconds, *outputs)
        self.reply.release()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.sim.close()
        finally:
            if self.block is not None:
                self.block.close()

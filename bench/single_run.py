"""Benchmark: the single all-native run a user types, side by side with libcosim, Ecos and a bare C loop (issue 30).

One invocation, on the same three native FMUs of the paper scenario (``scenarios/paper-with-controller.yaml``,
35,000 steps of 1e-4 s), each engine in a process of its own, the engines in turn each round, medians:

- ``ours``: ``cosim run SCENARIO --native`` (the full 47-column CSV, as the scenario asks);
- ``ours-0.1``: the same with a row every 0.1 s;
- ``ours-empty``: the same with ``--stop-time 0.001`` (what a run costs besides its work);
- ``python``: ``python -c pass`` (the interpreter's own start, with its site folder);
- ``libcosim``: libcosimpy on our OSP export (``cosim export --format osp``), no observer;
- ``ecos``: ecospy on our SSP export (``cosim export --format ssp``), no listener. The SSP carries no
  input schedules (docs/third-party.md), so Ecos holds the inputs' first values: the same calls, a
  run that never changes rail;
- ``floor``: ``bench/floor_loop.c``, a C program making only the calls a Gauss-Seidel master must make
  (one fmi2SetReal, fmi2DoStep and one fmi2GetReal per FMU and step, the schedules as a table of
  changes), compiled here with -O2;
- ``ours-long``: ``ours`` to 35 s (``--long-stop-time``), once a round, for the peak memory against 3.5 s;
- with ``--python-stop-time T``: ``cosim run`` on the Python FMUs to T, and with ``--baseline SRC`` the
  same by the master in SRC (a source checkout, e.g. ``git archive main``), for "nothing slower".

Every figure of the Targets is a ratio of two engines of the same round (the machine is shared).
The children run with bytecode caching on (PYTHONDONTWRITEBYTECODE removed, a warm-up round not
counted): what an installed tool pays on its second run.

    python bench/single_run.py [--rounds 5] [--out results/bench-single] [--stop-time 3.5] [--long-stop-time 35]
                               [--python-stop-time 0.5 --baseline SRC]

prints the tables and writes ``single_run.json`` and ``single_run.md`` into the folder.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
PROJECT = BENCH.parent
SCENARIO = PROJECT / "scenarios" / "paper-with-controller.yaml"
STOP, STEP = 3.5, 1e-4  # [s] the scenario's stop time (--stop-time) and step
LONG_STOP = 35.0  # [s] the memory's long run (--long-stop-time)
TIME = "/usr/bin/time"  # GNU time (Debian's package time)
TARGETS = {"process_over_ecos": 1.0, "process_cpu_over_ecos_cpu": 1.0, "empty_process_s": 0.25,
           "empty_process_cpu_s": 0.25, "full_loop_over_sparse_loop": 1.3, "full_loop_cpu_over_sparse_loop_cpu": 1.3,
           "real_time_factor_stretch": 10.0}


# ---- the children: what runs in the timed processes of libcosim and Ecos ---------------------
def child_libcosim(osp: str, stop: float) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_osp_config_file(osp)
    manager = CosimManipulator.create_scenario_manager()
    execution.add_manipulator(manager)
    assert execution.load_scenario(manager, str(Path(osp) / "scenario.yaml"))
    assert execution.step(1)  # (libcosim initialises the FMUs here)
    started = time.perf_counter()
    assert execution.simulate_until(round(stop * 1e9))
    return {"loop": time.perf_counter() - started}


def child_ecos(ssp: str, stop: float) -> dict:
    import ctypes

    tbb = Path(sys.prefix) / "lib" / "libtbb.so.12"  # (ecospy's libecosc needs it loaded first)
    if tbb.exists():
        ctypes.CDLL(str(tbb), mode=ctypes.RTLD_GLOBAL)
    import ecospy

    with ecospy.EcosSimulation(ssp_path=ssp, step_size=STEP) as simulation:
        assert simulation.init(parameter_set="initialValues"), ecospy.EcosLib.get_last_error()
        started = time.perf_counter()
        simulation.step(round(stop / STEP))
        loop = time.perf_counter() - started
        simulation.terminate()
    return {"loop": loop}


# ---- the set-up (not timed) ---------------------------------------------------------------
def scenario_copy(work: Path, name: str, fmu_dir=None, interval=None, keep_build=True) -> Path:
    """A copy of the paper scenario in ``work`` (bench/scenario_copy.retarget) named ``name``."""
    import yaml

    from scenario_copy import retarget

    folder = work / name
    copy = retarget(SCENARIO, folder, fmu_dir)
    document = yaml.safe_load(copy.read_text())
    for spec in document["fmus"].values():
        if not keep_build:  # (paths that are not our build folders' own: nothing to build)
            spec.pop("build", None)
    if interval is not None:
        document["output"]["interval"] = interval
    copy.write_text(yaml.safe_dump(document, sort_keys=False))
    return copy


def floor_plan(scenario_path: Path, work: Path, stop: float) -> tuple[Path, Path]:
    """floor_loop compiled into ``work`` and its plan for ``scenario_path`` (native FMUs extracted there)."""
    from cosim.fmu.native_build import fmi_headers, find_compiler
    from cosim.master.fmi2 import extract, platform_folder
    from cosim.scenario.load import load_scenario
    from cosim.scenario.model import Overrides

    program = work / "floor_loop"
    subprocess.run([find_compiler(), "-std=c11", "-O2", "-Wall", "-Wextra", f"-I{fmi_headers()}",
                    str(BENCH / "floor_loop.c"), "-o", str(program), "-ldl"], check=True)
    scenario = load_scenario(scenario_path, Overrides(stop_time=stop))
    index = {name: k for k, name in enumerate(scenario.order)}
    lines = [f"steps {round((scenario.stop_ns - scenario.start_ns) / scenario.base_ns)} {scenario.base_ns / 1e9!r}"]
    folder, extension = platform_folder()
    for name in scenario.order:
        fmu = scenario.fmus[name]
        unzipped = Path(extract(str(fmu.path), str(work / f"fmu-{name}")))
        md = fmu.model_description
        library = unzipped / "binaries" / folder / (md.coSimulation.modelIdentifier + extension)
        lines.append(f"fmu {library} {(unzipped / 'resources').as_uri()} {md.guid} {name}")
    for name, fmu in scenario.fmus.items():
        for parameter, value in fmu.parameters.items():
            variable = fmu.variables[parameter]
            lines.append(f"param {index[name]} {variable.type[0].lower()} {variable.value_reference} {float(value)!r}")
    ticks = [k * scenario.base_ns / 1e9 for k in range(int(lines[0].split()[1]))]
    for signal in scenario.inputs:
        name, variable = signal.target
        vr = scenario.fmus[name].variables[variable].value_reference
        values = [float(signal.signal(t)) for t in ticks]
        lines.append(f"input {index[name]} {vr} {values[0]!r}")
        lines += [f"change {k} {index[name]} {vr} {v!r}" for k, v in enumerate(values) if k and v != values[k - 1]]
    for connection in scenario.connections:
        (source, output), (target, inp) = connection.source, connection.target
        lines.append(f"link {index[target]} {scenario.fmus[target].variables[inp].value_reference} "
                     f"{index[source]} {scenario.fmus[source].variables[output].value_reference}")
    changes = sorted((line for line in lines if line.startswith("change")), key=lambda line: int(line.split()[1]))
    plan = work / "floor.plan"
    plan.write_text("\n".join([line for line in lines if not line.startswith("change")] + changes) + "\n")
    return program, plan


def set_up(work: Path, python_stop: float | None, baseline: Path | None) -> dict:
    """The commands of every engine, name: (argv, environment changes, the result's metadata or None)."""
    cosim = [sys.executable, "-m", "cosim.cli", "run", "--quiet", "--force", "--native", "--stop-time", repr(STOP)]
    full = scenario_copy(work, "full")
    sparse = scenario_copy(work, "sparse", interval=0.1)
    # the exports take the native FMUs from fmus/native/ as they are: build them first (a fresh clone has none)
    subprocess.run([sys.executable, "-m", "cosim.cli", "build", "--native", "--out", str(PROJECT / "fmus")], check=True,
                   capture_output=True)
    native = scenario_copy(work, "export", fmu_dir=PROJECT / "fmus" / "native", keep_build=False)
    for kind in ("osp", "ssp"):
        subprocess.run([sys.executable, "-m", "cosim.cli", "export", str(native), "--format", kind,
                        "--out", str(work / kind)], check=True, capture_output=True)
    ssp = next((work / "ssp").glob("*.ssp"))
    program, plan = floor_plan(native, work, STOP)
    me = [sys.executable, str(Path(__file__).resolve()), "--child"]
    engines = {
        "ours": (cosim + [str(full), "--out", str(work / "full.csv")], {}, work / "full.meta.json"),
        "ours-0.1": (cosim + [str(sparse), "--out", str(work / "sparse.csv")], {}, work / "sparse.meta.json"),
        "ours-empty": (cosim[:-1] + ["0.001", str(full), "--out", str(work / "empty.csv")], {},
                       work / "empty.meta.json"),
        "python": ([sys.executable, "-c", "pass"], {}, None),
        "libcosim": (me + ["libcosim", str(work / "osp"), repr(STOP)], {}, None),
        "ecos": (me + ["ecos", str(ssp), repr(STOP)], {}, None),
        "floor": ([str(program), str(plan)], {}, None),
        "ours-long": (cosim[:-1] + [repr(LONG_STOP), str(full), "--out", str(work / "long.csv")], {},
                     work / "long.meta.json"),
    }
    if python_stop:
        plain = scenario_copy(work, "python", fmu_dir=PROJECT / "fmus", keep_build=False)
        run = [sys.executable, "-m", "cosim.cli", "run", "--quiet", "--force", str(plain), "--stop-time",
               repr(python_stop)]
        engines["python-fmus"] = (run + ["--out", str(work / "py.csv")], {}, work / "py.meta.json")
        if baseline:
            engines["python-fmus-baseline"] = (run + ["--out", str(work / "py-base.csv")],
                                               {"PYTHONPATH": str(baseline.resolve())}, work / "py-base.meta.json")
    return engines


# ---- timing -------------------------------------------------------------------------------
def timed(argv: list[str], changes: dict, meta: Path | None) -> dict:
    """The whole process's wall time and peak memory; the loop's wall time (our metadata's
    ``run_wall_time``, the child's own report, the floor's output)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (changes.get("PYTHONPATH"), str(BENCH), env.get("PYTHONPATH"))
                                        if p)
    started = time.perf_counter()
    # GNU time reports the peak memory: a child forked from this process would count this
    # process's memory in its own peak (Linux keeps the larger across exec)
    done = subprocess.run([TIME, "-f", "%M %U %S", *argv], env=env, cwd=PROJECT, capture_output=True, text=True)
    wall = time.perf_counter() - started
    out, err = done.stdout, done.stderr.strip().splitlines()
    if done.returncode != 0:
        raise RuntimeError(f"{argv[:6]}: {err[-2:]}")
    peak, user, system = err[-1].split()
    record = {"process": wall, "process_cpu": float(user) + float(system), "peak_rss_mib": int(peak) / 1024}
    if meta is not None:
        data = json.loads(meta.read_text())
        assert data["status"] == "completed", data.get("message")
        record.update(loop=data["run_wall_time"], loop_cpu=data["run_cpu_time"], loop_kind=data.get("loop"),
                      writer=data["csv_writer"]["kind"], writer_wait=data["csv_writer"]["wait_seconds"])
    elif out.strip():
        last = out.strip().splitlines()[-1]
        record["loop"] = json.loads(last)["loop"] if last.startswith("{") else float(last)
    return record


def rounds(engines: dict, n: int) -> dict:
    records = {name: [] for name in engines}
    for k in range(n + 1):  # round 0 warms the caches (bytecode, model facts, schema) and is not counted
        for name, command in engines.items():
            if name == "ours-long" and k == 0:
                continue
            record = timed(*command)
            if k:
                records[name].append(record)
    return records


def median(records: list[dict], key: str) -> float | None:
    values = [r[key] for r in records if r.get(key) is not None]
    return statistics.median(values) if values else None


def tables(records: dict) -> tuple[str, dict]:
    m = {name: {key: median(rs, key) for key in ("process", "process_cpu", "loop", "loop_cpu", "writer_wait",
                                                 "peak_rss_mib")}
         for name, rs in records.items()}
    steps = round(STOP / STEP)
    lines = ["| engine | whole process [s] | its CPU [s] | loop [s] | loop CPU [s] | loop per step [us] "
             "| RTF (process) | peak memory [MiB] |", "|---|---|---|---|---|---|---|---|"]
    for name, v in m.items():
        loop = v["loop"]
        simulated = {"ours-empty": 0.001, "ours-long": LONG_STOP, "python": None}.get(name, STOP)
        if name.startswith("python-fmus"):
            simulated = None
        process = v["process"]
        cells = [f"{process:.3f}", f"{v['process_cpu']:.2f}", "" if loop is None else f"{loop:.3f}",
                 "" if v["loop_cpu"] is None else f"{v['loop_cpu']:.3f}",
                 "" if loop is None or simulated != STOP else f"{loop / steps * 1e6:.2f}",
                 "" if not simulated else f"{simulated / process:.2f}", f"{v['peak_rss_mib']:.0f}"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    ratios = {"process_over_ecos": m["ours"]["process"] / m["ecos"]["process"],
              "process_cpu_over_ecos_cpu": m["ours"]["process_cpu"] / m["ecos"]["process_cpu"],
              "empty_process_s": m["ours-empty"]["process"],
              "empty_process_cpu_s": m["ours-empty"]["process_cpu"],
              "empty_over_python_start": m["ours-empty"]["process"] / m["python"]["process"],
              "full_loop_over_sparse_loop": m["ours"]["loop"] / m["ours-0.1"]["loop"],
              "full_loop_cpu_over_sparse_loop_cpu": m["ours"]["loop_cpu"] / m["ours-0.1"]["loop_cpu"],
              "full_loop_waiting_for_the_writer_s": m["ours"]["writer_wait"],
              "real_time_factor": STOP / m["ours"]["process"],
              "loop_over_floor": m["ours"]["loop"] / m["floor"]["loop"],
              "loop_over_libcosim_loop": m["ours"]["loop"] / m["libcosim"]["loop"],
              "loop_over_ecos_loop": m["ours"]["loop"] / m["ecos"]["loop"],
              "memory_long_over_short": m["ours-long"]["peak_rss_mib"] / m["ours"]["peak_rss_mib"]}
    if "python-fmus-baseline" in m:
        ratios["python_fmus_process_over_baseline"] = m["python-fmus"]["process"] / m["python-fmus-baseline"]["process"]
        ratios["python_fmus_loop_over_baseline"] = m["python-fmus"]["loop"] / m["python-fmus-baseline"]["loop"]
    lines += ["", "| ratio | measured | target |", "|---|---|---|"]
    lines += [f"| {key} | {value:.3f} | {TARGETS.get(key, '')} |" for key, value in ratios.items()]
    return "\n".join(lines), ratios


def main() -> None:
    global STOP, LONG_STOP
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        engine, path, stop = sys.argv[2:5]
        print(json.dumps({"libcosim": child_libcosim, "ecos": child_ecos}[engine](path, float(stop))))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--stop-time", type=float, default=STOP, help="[s] the runs' stop time")
    parser.add_argument("--long-stop-time", type=float, default=LONG_STOP, help="[s] the memory's long run")
    parser.add_argument("--out", type=Path, default=PROJECT / "results" / "bench-single")
    parser.add_argument("--python-stop-time", type=float, default=None)
    parser.add_argument("--baseline", type=Path, default=None, help="a source checkout to compare the Python run with")
    args = parser.parse_args()
    STOP, LONG_STOP = args.stop_time, args.long_stop_time
    sys.path.insert(0, str(BENCH))
    args.out.mkdir(parents=True, exist_ok=True)
    engines = set_up(args.out.resolve(), args.python_stop_time, args.baseline)
    records = rounds(engines, args.rounds)
    table, ratios = tables(records)
    print(table)
    (args.out / "single_run.json").write_text(json.dumps({"records": records, "ratios": ratios}, indent=1))
    (args.out / "single_run.md").write_text(table + "\n")


if __name__ == "__main__":
    main()

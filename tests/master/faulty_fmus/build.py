"""Build the faulty test FMUs with pythonfmu: ``build(out_dir) -> {name: path}``.

Each bundles ``torque_source.py``; the copies are identical, so the FMUs may share
the module pythonfmu imports first (cosim/fmu/fmu_build.py explains the clash).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
NAMES = ("ErrorAtTime", "NanOutput", "RaisesInStep", "SlowStep")


def build(out_dir: Path) -> dict[str, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        command = [sys.executable, "-m", "pythonfmu", "build", "-f", str(HERE / f"{name}.py"),
                   str(HERE / "torque_source.py"), "-d", str(out_dir), "--no-external-tool"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode:
            raise RuntimeError(f"building {name}.fmu failed:\n{done.stderr}")
    return {name: out_dir / f"{name}.fmu" for name in NAMES}


if __name__ == "__main__":
    for name, path in build(Path(sys.argv[1] if len(sys.argv) > 1 else "faulty-fmus")).items():
        print(path)

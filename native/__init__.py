"""The C sources of the native FMUs (installed as ``fmu_native``; built by ``cosim build --native``)."""

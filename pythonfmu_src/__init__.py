"""The FMU scripts and their shared shell support (installed as ``fmu_sources``)."""
